// Checkpoint container: round trip, and refusal of truncated, corrupt, foreign and
// other-version files with a clear InputError.
#include "isph/core/error.hpp"
#include "isph/io/checkpoint.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

using isph::io::Checkpoint;

namespace
{

std::string temp_path(const std::string& name)
{
    return (std::filesystem::temp_directory_path() / ("isph_ckpt_" + name)).string();
}

std::string read_all(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_all(const std::string& path, const std::string& bytes)
{
    std::ofstream(path, std::ios::binary) << bytes;
}

Checkpoint sample()
{
    Checkpoint c;
    c.header.dimensions = 3;
    c.header.step = 1234;
    c.header.time = 0.5;
    c.header.fluid = 2;
    c.header.wall = 1;
    c.header.case_hash = "0123456789abcdef";
    c.put("x", std::vector<double>{1.0, -2.5, 3.25e-9});
    c.put("kind", std::vector<std::uint8_t>{0, 0, 1});
    c.put_value("counter", std::int64_t{42});
    return c;
}

} // namespace

TEST(Checkpoint, RoundTripIsExact)
{
    const auto path = temp_path("roundtrip.bin");
    sample().write(path);
    const auto c = Checkpoint::read(path);
    EXPECT_EQ(c.header.step, 1234);
    EXPECT_EQ(c.header.time, 0.5);
    EXPECT_EQ(c.header.case_hash, "0123456789abcdef");
    EXPECT_EQ(c.get<double>("x"), (std::vector<double>{1.0, -2.5, 3.25e-9}));
    EXPECT_EQ(c.get<std::uint8_t>("kind"), (std::vector<std::uint8_t>{0, 0, 1}));
    EXPECT_EQ(c.get_value<std::int64_t>("counter"), 42);
    EXPECT_THROW(c.get<double>("missing"), isph::Error);
    std::filesystem::remove(path);
}

TEST(Checkpoint, RefusesBrokenFiles)
{
    const auto path = temp_path("broken.bin");
    sample().write(path);
    const std::string good = read_all(path);
    auto message = [&](const std::string& bytes)
    {
        write_all(path, bytes);
        try
        {
            Checkpoint::read(path);
        }
        catch (const isph::InputError& e)
        {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    EXPECT_NE(message(good.substr(0, good.size() / 2)).find("truncated"), std::string::npos);
    std::string flipped = good;
    flipped[flipped.size() / 2] ^= 0x5a;
    EXPECT_NE(message(flipped).find("checksum"), std::string::npos);
    // Bytes appended after the checksum (a concatenated or half-overwritten file) are refused.
    EXPECT_NE(message(good + "garbage").find("7 bytes after its checksum"), std::string::npos);
    EXPECT_NE(message("[case]\nname = \"x\"\n").find("not an isph checkpoint"), std::string::npos);
    std::string other = good;
    other[8] = 7; // format version field (little-endian u32 after the 8-byte magic)
    const std::string m = message(other);
    EXPECT_NE(m.find("version 7"), std::string::npos) << m;
    EXPECT_NE(m.find("version " + std::to_string(isph::io::checkpoint_format_version)),
              std::string::npos)
        << m;
    EXPECT_NE(message(good).find("no error"), std::string::npos);
    std::filesystem::remove(path);
}

// Versions 2 (before the kept AMG hierarchy could be stored) and 3 (before the gauges' depth
// arrival and the collision / guard load parts) are still read: their blobs are subsets of
// version 4's. Version 1 and versions above the current one are refused.
TEST(Checkpoint, ReadsThePreviousVersionsAndRefusesOlderOrNewer)
{
    ASSERT_EQ(isph::io::checkpoint_format_version, 4u);
    const auto path = temp_path("versions.bin");
    for (const std::uint32_t version : {2u, 3u, 4u})
    {
        auto c = sample();
        c.header.version = version;
        c.write(path);
        const auto back = Checkpoint::read(path);
        EXPECT_EQ(back.header.version, version);
        EXPECT_EQ(back.get_value<std::int64_t>("counter"), 42);
    }
    for (const std::uint32_t version : {1u, isph::io::checkpoint_format_version + 1})
    {
        auto c = sample();
        c.header.version = version;
        c.write(path);
        EXPECT_THROW(Checkpoint::read(path), isph::InputError) << "version " << version;
    }
    std::filesystem::remove(path);
}
