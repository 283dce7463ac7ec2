// Unit tests of io/files: atomic writes, folder creation, number formatting, CsvWriter.
#include "isph/io/files.hpp"

#include "isph/core/error.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include <unistd.h>

namespace fs = std::filesystem;
using isph::io::CsvWriter;

namespace
{

/// A fresh folder per test, removed afterwards.
class FilesTest : public ::testing::Test
{
protected:
    void SetUp() override
    {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        dir_ = fs::temp_directory_path() /
               ("isph_files_" + std::to_string(::getpid()) + "_" + info->name());
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override
    {
        std::error_code ec;
        fs::remove_all(dir_, ec);
    }
    std::string file(const std::string& name) const { return (dir_ / name).string(); }
    /// Names of the entries of the test folder holding ".tmp.".
    std::vector<std::string> temporaries() const
    {
        std::vector<std::string> found;
        for (const auto& entry : fs::directory_iterator(dir_))
            if (entry.path().filename().string().find(".tmp.") != std::string::npos)
                found.push_back(entry.path().filename().string());
        return found;
    }
    fs::path dir_;
};

std::string read_text(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

/// Expect `f` to throw isph::Error with `needle` in its message.
template <typename F> void expect_error_containing(F&& f, const std::string& needle)
{
    try
    {
        f();
        ADD_FAILURE() << "no isph::Error thrown; expected one mentioning " << needle;
    }
    catch (const isph::Error& e)
    {
        EXPECT_NE(std::string(e.what()).find(needle), std::string::npos)
            << "message: " << e.what() << "\nshould contain: " << needle;
    }
}

} // namespace

TEST_F(FilesTest, WriteFileAtomicCreatesAndOverwrites)
{
    const std::string path = file("out.txt");
    isph::io::write_file_atomic(path, "first version, rather long\n");
    EXPECT_EQ(read_text(path), "first version, rather long\n");
    isph::io::write_file_atomic(path, "second\n");
    EXPECT_EQ(read_text(path), "second\n");
    isph::io::write_file_atomic(path, "");
    EXPECT_EQ(read_text(path), "");
    EXPECT_TRUE(temporaries().empty());
}

TEST_F(FilesTest, WriteFileAtomicKeepsBinaryBytes)
{
    const std::string path = file("bytes.bin");
    const std::string content("a\0b\r\n\xff", 6);
    isph::io::write_file_atomic(path, content);
    EXPECT_EQ(read_text(path), content);
}

TEST_F(FilesTest, WriteFileAtomicMissingFolderThrowsNamingPath)
{
    const std::string path = file("no_such_folder/out.txt");
    expect_error_containing([&] { isph::io::write_file_atomic(path, "x"); }, path);
    EXPECT_FALSE(fs::exists(file("no_such_folder")));
}

TEST_F(FilesTest, WriteFileAtomicFailedRenameRemovesTemporary)
{
    // The target is a non-empty folder: the temporary is written, the rename fails.
    const std::string path = file("target");
    fs::create_directories(fs::path(path) / "inside");
    expect_error_containing([&] { isph::io::write_file_atomic(path, "x"); }, path);
    EXPECT_TRUE(temporaries().empty());
    EXPECT_TRUE(fs::is_directory(path));
}

TEST_F(FilesTest, MakeDirectoriesCreatesNestedAndIsIdempotent)
{
    const std::string path = file("a/b/c");
    isph::io::make_directories(path);
    EXPECT_TRUE(fs::is_directory(path));
    isph::io::make_directories(path);
    EXPECT_TRUE(fs::is_directory(path));
    EXPECT_NO_THROW(isph::io::make_directories(""));
}

TEST_F(FilesTest, MakeDirectoriesThrowsNamingPath)
{
    isph::io::write_file_atomic(file("plain"), "x");
    const std::string below = file("plain/sub");
    expect_error_containing([&] { isph::io::make_directories(below); }, below);
    const std::string itself = file("plain");
    expect_error_containing([&] { isph::io::make_directories(itself); }, itself);
}

TEST(FormatNumber, MatchesPrintfPrecision9)
{
    const double values[] = {0.0,
                             -0.0,
                             1.0,
                             -2.5,
                             0.1,
                             1.0 / 3.0,
                             1e-10,
                             123456789,
                             1.5e300,
                             4.9e-324,
                             2.0 / 3.0e7,
                             1234567890.0,
                             std::numeric_limits<double>::max()};
    for (const double v : values)
    {
        char expected[64];
        std::snprintf(expected, sizeof(expected), "%.9g", v);
        EXPECT_EQ(isph::io::format_number(v), expected) << v;
    }
    EXPECT_EQ(isph::io::format_number(std::numeric_limits<double>::quiet_NaN()), "nan");
    EXPECT_EQ(isph::io::format_number(-std::numeric_limits<double>::quiet_NaN()), "nan");
    EXPECT_EQ(isph::io::format_number(std::numeric_limits<double>::infinity()), "inf");
    EXPECT_EQ(isph::io::format_number(-std::numeric_limits<double>::infinity()), "-inf");
}

TEST_F(FilesTest, CsvWriterWritesExpectedText)
{
    const std::string path = file("series.csv");
    {
        CsvWriter csv(path, {"case: dam break", "two\nlines"}, {"t [s]", "E [J]", "n [-]"});
        EXPECT_EQ(csv.path(), path);
        EXPECT_EQ(csv.columns(), 3u);
        csv.row({0.0, 1.5, 3});
        csv.row({0.1, std::nan(""), -2});
        csv.row({1e-10, 1.0 / 3.0, 1234567890.0});
        csv.flush();
        EXPECT_EQ(read_text(path), "# case: dam break\n"
                                   "# two\n"
                                   "# lines\n"
                                   "t [s],E [J],n [-]\n"
                                   "0,1.5,3\n"
                                   "0.1,nan,-2\n"
                                   "1e-10,0.333333333,1.23456789e+09\n");
        csv.row({2, 3, 4}); // flushed by the destructor
    }
    EXPECT_EQ(read_text(path).substr(read_text(path).size() - 6), "2,3,4\n");
}

TEST_F(FilesTest, CsvWriterTruncatesExistingFile)
{
    const std::string path = file("series.csv");
    isph::io::write_file_atomic(path, "old content that must go\n1,2,3\n");
    {
        CsvWriter csv(path, {}, {"x"});
        csv.row({7});
    }
    EXPECT_EQ(read_text(path), "x\n7\n");
}

TEST_F(FilesTest, CsvWriterWrongRowSizeThrows)
{
    const std::string path = file("series.csv");
    CsvWriter csv(path, {}, {"a", "b"});
    expect_error_containing([&] { csv.row({1.0}); }, path);
    expect_error_containing([&] { csv.row({1.0, 2.0, 3.0}); }, "3 values");
    EXPECT_THROW(csv.row({}), isph::Error);
    csv.row({1, 2});
    csv.flush();
    EXPECT_EQ(read_text(path), "a,b\n1,2\n");
}

TEST_F(FilesTest, CsvWriterRejectsBadColumns)
{
    const std::string path = file("series.csv");
    EXPECT_THROW(CsvWriter(path, {}, {}), isph::Error);
    EXPECT_THROW(CsvWriter(path, {}, {"a,b"}), isph::Error);
    EXPECT_THROW(CsvWriter(path, {}, {"a", ""}), isph::Error);
    EXPECT_THROW(CsvWriter(path, {}, {"a\nb"}), isph::Error);
}

TEST_F(FilesTest, CsvWriterMissingFolderThrowsNamingPath)
{
    const std::string path = file("no_such_folder/series.csv");
    expect_error_containing([&] { CsvWriter csv(path, {}, {"a"}); }, path);
}

TEST(CsvWriter, FullDiskThrowsNamingPath)
{
    // /dev/full accepts the open and fails every write with ENOSPC.
    if (!fs::exists("/dev/full"))
        GTEST_SKIP() << "no /dev/full on this system";
    expect_error_containing(
        []
        {
            CsvWriter csv("/dev/full", {"comment"}, {"a", "b"});
            for (int i = 0; i < 100000; ++i)
                csv.row({1.0 * i, 2.0 * i});
            csv.flush();
        },
        "/dev/full");
}

TEST_F(FilesTest, TemporaryNamesAreHiddenAndRecognised)
{
    EXPECT_TRUE(isph::io::is_temporary_name(".summary.json.tmp.1234"));
    EXPECT_FALSE(isph::io::is_temporary_name("summary.json.tmp.1234")); // not hidden
    EXPECT_FALSE(isph::io::is_temporary_name(".summary.json.tmp."));    // no pid
    EXPECT_FALSE(isph::io::is_temporary_name(".summary.json.tmp.12a"));
    EXPECT_FALSE(isph::io::is_temporary_name("series.csv"));
}

TEST_F(FilesTest, StaleTemporariesAreRemovedAndNothingElse)
{
    // What a kill -9 during write_file_atomic leaves: the hidden temporary beside the target.
    std::ofstream(file(".frame.vtu.tmp.999")) << "half a fra";
    std::ofstream(file("frame.vtu")) << "complete";
    std::ofstream(file(".hidden_user_file")) << "keep";
    EXPECT_EQ(isph::io::remove_stale_temporaries(dir_.string()), 1);
    EXPECT_TRUE(temporaries().empty());
    EXPECT_TRUE(fs::exists(file("frame.vtu")));
    EXPECT_TRUE(fs::exists(file(".hidden_user_file")));
    EXPECT_EQ(isph::io::remove_stale_temporaries(file("no_such_folder")), 0);
}

TEST_F(FilesTest, CsvRowsReachTheFileOnlyWholeOnFlush)
{
    const std::string path = file("rows.csv");
    CsvWriter csv(path, {"c"}, {"a_m", "b_s"});
    const auto header = read_text(path);
    csv.row({1.0, 2.0});
    EXPECT_EQ(read_text(path), header) << "a row must wait for flush()";
    csv.flush();
    EXPECT_EQ(read_text(path), header + "1,2\n");
    EXPECT_EQ(csv.bytes_written(), static_cast<long>(header.size() + 4));
}

TEST_F(FilesTest, CsvFlushOnAFullDiskNamesThePath)
{
    // /dev/full accepts open() and fails every write with ENOSPC, like a full disk.
    if (!fs::exists("/dev/full"))
        GTEST_SKIP() << "/dev/full not available";
    expect_error_containing([] { CsvWriter csv("/dev/full", {}, {"a_m"}); }, "/dev/full");
    expect_error_containing([] { CsvWriter csv("/dev/full", {}, {"a_m"}); },
                            "No space left on device");
}

TEST_F(FilesTest, CsvResumeKeepsTheRowsUpToTheCheckpointAndAppends)
{
    const std::string path = file("resume.csv");
    long at = 0;
    {
        CsvWriter csv(path, {"c"}, {"a_m", "b_s"});
        csv.row({1.0, 2.0});
        at = csv.bytes_written();
        csv.row({3.0, 4.0}); // written after the checkpoint: dropped on resume
    }
    {
        CsvWriter csv(path, {"c"}, {"a_m", "b_s"}, at);
        csv.row({5.0, 6.0});
    }
    EXPECT_EQ(read_text(path), "# c\na_m,b_s\n1,2\n5,6\n");
}

TEST_F(FilesTest, CsvResumeRefusesAFileWithOtherColumns)
{
    // A checkpoint of a build that wrote other columns: appending would put rows of another
    // width under the old header.
    const std::string path = file("other.csv");
    long at = 0;
    {
        CsvWriter csv(path, {"c"}, {"a_m", "b_s"});
        csv.row({1.0, 2.0});
        at = csv.bytes_written();
    }
    expect_error_containing(
        [&] {
            CsvWriter csv(path, {"c"}, {"a_m", "b_s", "c_Pa"}, at);
        },
        "its header row is 'a_m,b_s', this build writes 'a_m,b_s,c_Pa'");
    EXPECT_EQ(read_text(path), "# c\na_m,b_s\n1,2\n") << "a refused resume leaves the file";
}
