#include "isph/core/block_buffer.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

namespace
{

using isph::BlockBuffer;

// Entries across several block boundaries come back in order, by index and by copy_to.
TEST(BlockBuffer, KeepsOrderAcrossBlocks)
{
    BlockBuffer<std::int32_t> b;
    const std::size_t n = 3 * BlockBuffer<std::int32_t>::block_size + 17;
    for (std::size_t i = 0; i < n; ++i)
        b.push_back(static_cast<std::int32_t>(7 * i + 1));
    ASSERT_EQ(b.size(), n);
    for (std::size_t i : {std::size_t{0}, BlockBuffer<std::int32_t>::block_size - 1,
                          BlockBuffer<std::int32_t>::block_size, n - 1})
        EXPECT_EQ(b[i], static_cast<std::int32_t>(7 * i + 1)) << "index " << i;
    std::vector<std::int32_t> out(n, -1);
    b.copy_to(out.data());
    for (std::size_t i = 0; i < n; ++i)
        ASSERT_EQ(out[i], static_cast<std::int32_t>(7 * i + 1)) << "index " << i;
}

// truncate drops the tail; later entries are written where the dropped ones were, also when
// the cut lies in an earlier block than the last one.
TEST(BlockBuffer, TruncateThenAppend)
{
    BlockBuffer<double> b;
    const std::size_t block = BlockBuffer<double>::block_size;
    for (std::size_t i = 0; i < block + 10; ++i)
        b.push_back(1.0);
    b.truncate(block - 2);
    EXPECT_EQ(b.size(), block - 2);
    for (int i = 0; i < 5; ++i)
        b.push_back(2.0);
    ASSERT_EQ(b.size(), block + 3);
    EXPECT_EQ(b[block - 3], 1.0);
    EXPECT_EQ(b[block - 2], 2.0);
    EXPECT_EQ(b[block + 2], 2.0);
    b.truncate(10 * block); // beyond the size: no change
    EXPECT_EQ(b.size(), block + 3);
    std::vector<double> out(b.size());
    b.copy_to(out.data());
    EXPECT_EQ(out.back(), 2.0);
    EXPECT_EQ(out[block - 3], 1.0);
}

TEST(BlockBuffer, EmptyCopiesNothing)
{
    BlockBuffer<int> b;
    int sentinel = 42;
    b.copy_to(&sentinel);
    EXPECT_EQ(b.size(), 0u);
    EXPECT_EQ(sentinel, 42);
}

} // namespace
