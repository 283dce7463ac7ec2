#include "isph/io/checkpoint.hpp"

#include "isph/core/error.hpp"
#include "isph/io/files.hpp"

#include <fmt/format.h>

#include <fstream>
#include <iterator>
#include <string_view>
#include <vector>

namespace isph::io
{
namespace
{

constexpr char magic[8] = {'I', 'S', 'P', 'H', 'C', 'K', 'P', 'T'};

constexpr std::uint64_t fnv1a_basis = 1469598103934665603ull;

/// FNV-1a over data, continuing from hash h (so a file's parts can be hashed one after another).
std::uint64_t fnv1a(const char* data, std::size_t n, std::uint64_t h = fnv1a_basis)
{
    for (std::size_t i = 0; i < n; ++i)
    {
        h ^= static_cast<unsigned char>(data[i]);
        h *= 1099511628211ull;
    }
    return h;
}

template <class T> void append(std::string& out, const T& v)
{
    out.append(reinterpret_cast<const char*>(&v), sizeof(T));
}

/// Bounds-checked reader over the file's bytes.
class Reader
{
public:
    Reader(const std::string& bytes, const std::string& path) : bytes_(bytes), path_(path) {}
    template <class T> T take()
    {
        need(sizeof(T));
        T v;
        std::memcpy(&v, bytes_.data() + pos_, sizeof(T));
        pos_ += sizeof(T);
        return v;
    }
    std::string take_string(std::size_t n)
    {
        need(n);
        std::string s = bytes_.substr(pos_, n);
        pos_ += n;
        return s;
    }
    std::size_t position() const { return pos_; }

private:
    void need(std::size_t n)
    {
        if (pos_ + n > bytes_.size())
            throw InputError(path_, 0, "",
                             "truncated checkpoint (ends at byte " + std::to_string(bytes_.size()) +
                                 ")");
    }
    const std::string& bytes_;
    const std::string& path_;
    std::size_t pos_ = 0;
};

} // namespace

void Checkpoint::write(const std::string& path) const
{
    // The file is written as a sequence of parts (the small headers, and the blobs in place),
    // not assembled in one string: at a million particles that string would be one more copy of
    // the whole state, grown by doubling, at the run's memory peak.
    std::vector<std::string> heads; // header, then each blob's name and size
    heads.reserve(blobs_.size() + 2);
    std::string head(magic, sizeof(magic));
    append(head, header.version);
    append(head, header.dimensions);
    append(head, header.step);
    append(head, header.time);
    append(head, header.fluid);
    append(head, header.wall);
    append(head, static_cast<std::uint32_t>(header.case_hash.size()));
    head += header.case_hash;
    append(head, static_cast<std::uint32_t>(blobs_.size()));
    heads.push_back(std::move(head));
    for (const auto& [name, blob] : blobs_)
    {
        std::string h;
        append(h, static_cast<std::uint32_t>(name.size()));
        h += name;
        append(h, static_cast<std::uint64_t>(blob.size()));
        heads.push_back(std::move(h));
    }
    std::vector<std::string_view> parts;
    parts.reserve(2 * blobs_.size() + 2);
    parts.emplace_back(heads[0]);
    std::size_t b = 1;
    for (const auto& entry : blobs_)
    {
        parts.emplace_back(heads[b++]);
        parts.emplace_back(entry.second.data(), entry.second.size());
    }
    std::uint64_t checksum = fnv1a_basis;
    for (const std::string_view part : parts)
        checksum = fnv1a(part.data(), part.size(), checksum);
    std::string tail;
    append(tail, checksum);
    parts.emplace_back(tail);
    write_file_atomic(path, parts);
}

Checkpoint Checkpoint::read(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    if (!in)
        throw InputError(path, 0, "", "cannot open checkpoint");
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (bytes.size() < sizeof(magic) || bytes.compare(0, sizeof(magic), magic, sizeof(magic)) != 0)
        throw InputError(path, 0, "", "not an isph checkpoint (no ISPHCKPT signature)");
    Reader r(bytes, path);
    r.take_string(sizeof(magic));
    Checkpoint c;
    c.header.version = r.take<std::uint32_t>();
    if (c.header.version < oldest_readable_checkpoint_version ||
        c.header.version > checkpoint_format_version)
        throw InputError(path, 0, "",
                         fmt::format("checkpoint format version {} cannot be read by this isph, "
                                     "which reads version {} (and versions {} to {})",
                                     c.header.version, checkpoint_format_version,
                                     oldest_readable_checkpoint_version,
                                     checkpoint_format_version - 1));
    c.header.dimensions = r.take<std::uint32_t>();
    c.header.step = r.take<std::int64_t>();
    c.header.time = r.take<double>();
    c.header.fluid = r.take<std::uint64_t>();
    c.header.wall = r.take<std::uint64_t>();
    c.header.case_hash = r.take_string(r.take<std::uint32_t>());
    const auto count = r.take<std::uint32_t>();
    for (std::uint32_t b = 0; b < count; ++b)
    {
        const std::string name = r.take_string(r.take<std::uint32_t>());
        const auto size = r.take<std::uint64_t>();
        const std::string data = r.take_string(static_cast<std::size_t>(size));
        c.blobs_[name].assign(data.begin(), data.end());
    }
    const std::size_t body = r.position();
    const auto checksum = r.take<std::uint64_t>();
    if (checksum != fnv1a(bytes.data(), body))
        throw InputError(path, 0, "", "corrupt checkpoint (checksum mismatch)");
    if (r.position() != bytes.size())
        throw InputError(path, 0, "",
                         "corrupt checkpoint (" + std::to_string(bytes.size() - r.position()) +
                             " bytes after its checksum; a checkpoint ends at its checksum)");
    return c;
}

const std::vector<char>& Checkpoint::find(const std::string& name) const
{
    const auto it = blobs_.find(name);
    if (it == blobs_.end())
        throw Error("checkpoint has no field '" + name + "'");
    return it->second;
}

void Checkpoint::bad_size(const std::string& name)
{
    throw Error("checkpoint field '" + name + "' has the wrong size");
}

} // namespace isph::io
