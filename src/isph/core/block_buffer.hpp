// core: an append-only buffer of fixed-size blocks, for per-thread scratch whose final size is
// not known in advance (neighbour lists, AMG rows).
#pragma once

#include <algorithm>
#include <cstddef>
#include <memory>
#include <vector>

namespace isph
{

/// Growing a std::vector by push_back doubles its capacity and copies: at the moment of the copy
/// the old and the new storage are both held, up to 3x the entries, and the capacity left over can
/// be as large as the entries. This buffer grows by one block of 2^16 entries at a time and never
/// copies, so it holds at most the entries plus one block (massif on the 3D dam break: the
/// per-thread neighbour buffers held 2x the list at the peak). std::deque would do the same, but
/// its block size is fixed by the library (512 bytes in libstdc++), far too small here.
template <class T> class BlockBuffer
{
public:
    static constexpr std::size_t block_bits = 16;
    static constexpr std::size_t block_size = std::size_t{1} << block_bits;

    std::size_t size() const { return size_; }

    void push_back(const T& v)
    {
        if ((size_ & (block_size - 1)) == 0 && (size_ >> block_bits) == blocks_.size())
            blocks_.push_back(std::make_unique_for_overwrite<T[]>(block_size));
        (*this)[size_] = v;
        ++size_;
    }

    T& operator[](std::size_t i) { return blocks_[i >> block_bits][i & (block_size - 1)]; }
    const T& operator[](std::size_t i) const
    {
        return blocks_[i >> block_bits][i & (block_size - 1)];
    }

    /// Drop the entries from n on (n <= size()); the blocks are kept for reuse.
    void truncate(std::size_t n) { size_ = std::min(size_, n); }

    /// Copy entries [0, size()) to out, in order (converted to U).
    template <class U> void copy_to(U* out) const
    {
        for (std::size_t b = 0, done = 0; done < size_; ++b)
        {
            const std::size_t count = std::min(block_size, size_ - done);
            std::copy(blocks_[b].get(), blocks_[b].get() + count, out + done);
            done += count;
        }
    }

private:
    std::vector<std::unique_ptr<T[]>> blocks_;
    std::size_t size_ = 0;
};

} // namespace isph
