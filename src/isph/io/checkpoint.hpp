// io: versioned binary checkpoint container. Knows nothing of the scheme: the run stores named
// byte blobs (particle fields, counters, histories) and gets them back by name.
//
// Layout (little-endian): magic "ISPHCKPT", u32 format version, u32 dimensions, i64 step,
// f64 time, u64 fluid count, u64 wall count, u32 case-hash length + bytes, u32 blob count, then
// per blob: u32 name length + name, u64 size + bytes; finally u64 FNV-1a checksum of everything
// before it. Written atomically (temporary file + rename).
#pragma once

#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <type_traits>
#include <vector>

namespace isph::io
{

/// Current checkpoint format version; a file of another version is refused by name, except
/// the older ones from oldest_readable_checkpoint_version on, whose blobs are a subset.
/// 1: first format. 2: the case hash in the header covers [checks] and
/// output.checkpoint_keep (a version-1 file would otherwise be refused as "case differs").
/// 3: may hold the kept AMG hierarchy (blobs amg_*), so a checkpoint no longer waits for a step
/// that builds it afresh; a version-3 file is refused by the binaries that wrote version 2,
/// which would ignore the hierarchy and continue with other bits.
/// 4: the gauges' arrival by depth (blobs gauge_depth_*) and force rows with the collision and
/// guard parts; versions 2 and 3 read with those parts unknown.
inline constexpr std::uint32_t checkpoint_format_version = 4;
inline constexpr std::uint32_t oldest_readable_checkpoint_version = 2;

/// Header fields of a checkpoint.
struct CheckpointHeader
{
    std::uint32_t version = checkpoint_format_version;
    std::uint32_t dimensions = 2;
    std::int64_t step = 0;
    double time = 0;
    std::uint64_t fluid = 0;
    std::uint64_t wall = 0;
    std::string case_hash;
};

/// A checkpoint in memory: header and named blobs.
class Checkpoint
{
public:
    CheckpointHeader header;

    /// Store a vector of trivially copyable values under `name` (any allocator).
    template <class T, class Allocator>
    void put(const std::string& name, const std::vector<T, Allocator>& values)
    {
        static_assert(std::is_trivially_copyable_v<T>);
        const char* begin = reinterpret_cast<const char*>(values.data());
        blobs_[name].assign(begin, begin + values.size() * sizeof(T));
    }
    /// Store one trivially copyable value.
    template <class T> void put_value(const std::string& name, const T& value)
    {
        put(name, std::vector<T>{value});
    }
    /// Read back a vector; throws isph::Error naming the blob if absent or of the wrong size.
    template <class T> std::vector<T> get(const std::string& name) const
    {
        static_assert(std::is_trivially_copyable_v<T>);
        const auto& blob = find(name);
        if (blob.size() % sizeof(T) != 0)
            bad_size(name);
        std::vector<T> values(blob.size() / sizeof(T));
        if (!values.empty())
            std::memcpy(values.data(), blob.data(), blob.size());
        return values;
    }
    /// Read back one value.
    template <class T> T get_value(const std::string& name) const
    {
        const auto v = get<T>(name);
        if (v.size() != 1)
            bad_size(name);
        return v[0];
    }
    bool has(const std::string& name) const { return blobs_.count(name) != 0; }

    /// Write to `path` atomically. Throws isph::Error naming the path.
    void write(const std::string& path) const;
    /// Read from `path`. Throws isph::InputError naming the path for a truncated, foreign or
    /// corrupt file, or one of another format version (both versions named).
    static Checkpoint read(const std::string& path);

private:
    const std::vector<char>& find(const std::string& name) const;
    [[noreturn]] static void bad_size(const std::string& name);
    std::map<std::string, std::vector<char>> blobs_;
};

} // namespace isph::io
