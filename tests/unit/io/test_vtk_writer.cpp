// Unit tests of io/vtk_writer: files are read back by VTK itself (read_vtu.py, python3-vtk9).
#include "isph/io/vtk_writer.hpp"

#include "isph/core/error.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include <sys/wait.h>
#include <unistd.h>

#ifndef ISPH_SOURCE_DIR
#error "ISPH_SOURCE_DIR must be defined (tests/CMakeLists.txt does it)"
#endif

namespace fs = std::filesystem;
using isph::io::PvdSeries;
using isph::io::VtkField;
using isph::io::write_vtu;

namespace
{

/// The interpreter with Debian's python3-vtk9 (not whatever python3 is first on PATH).
constexpr const char* python = "/usr/bin/python3";
/// read_vtu.py's exit status when vtk cannot be imported.
constexpr int no_vtk_status = 77;

std::string shell_quote(const std::string& s)
{
    std::string out = "'";
    for (const char c : s)
        out += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return out + "'";
}

struct ReaderResult
{
    int status = -1; ///< exit status of read_vtu.py; 127 if the shell found no interpreter
    std::string output;
};

/// Run read_vtu.py on `path` and collect its standard output (VTK's errors go to stderr,
/// which `quiet` discards).
ReaderResult run_reader(const std::string& path, bool quiet = false)
{
    const std::string script = std::string(ISPH_SOURCE_DIR) + "/tests/unit/io/read_vtu.py";
    const std::string command = shell_quote(python) + " " + shell_quote(script) + " " +
                                shell_quote(path) + (quiet ? " 2>/dev/null" : "");
    ReaderResult result;
    std::FILE* pipe = ::popen(command.c_str(), "r");
    if (pipe == nullptr)
        return result;
    char buffer[4096];
    std::size_t n = 0;
    while ((n = std::fread(buffer, 1, sizeof(buffer), pipe)) > 0)
        result.output.append(buffer, n);
    const int status = ::pclose(pipe);
    result.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return result;
}

/// Skip the current test when the reader cannot run (no /usr/bin/python3 or no vtk module).
#define SKIP_WITHOUT_VTK(result)                                                                   \
    do                                                                                             \
    {                                                                                              \
        if ((result).status == no_vtk_status || (result).status == 127)                            \
            GTEST_SKIP() << "/usr/bin/python3 cannot import vtk (install python3-vtk9); "          \
                            "VTK read-back not checked";                                           \
    } while (false)

/// The records of read_vtu.py's output: each line split at tabs.
std::vector<std::vector<std::string>> records(const std::string& output)
{
    std::vector<std::vector<std::string>> lines;
    std::istringstream in(output);
    std::string line;
    while (std::getline(in, line))
    {
        std::vector<std::string> fields;
        std::size_t begin = 0;
        while (true)
        {
            const std::size_t end = line.find('\t', begin);
            fields.push_back(line.substr(begin, end - begin));
            if (end == std::string::npos)
                break;
            begin = end + 1;
        }
        lines.push_back(fields);
    }
    return lines;
}

/// What VTK read from one .vtu file.
struct VtuSummary
{
    long points = -1;
    double point_sum = 0, point_weighted = 0;
    long cells = -1, vertex_cells = -1;
    long own_point_cells = -1; ///< cells whose single point is the point of their own index
    struct Array
    {
        int components = 0;
        double sum = 0, weighted = 0;
    };
    std::map<std::string, Array> arrays;
    std::vector<std::string> array_order;
};

/// Parse the records of one or more datasets; `datasets` receives the .pvd entries if any.
std::vector<VtuSummary> parse(const std::string& output,
                              std::vector<std::pair<double, std::string>>* datasets = nullptr)
{
    std::vector<VtuSummary> summaries;
    for (const auto& r : records(output))
    {
        if (r[0] == "dataset" && r.size() == 3 && datasets != nullptr)
            datasets->emplace_back(std::strtod(r[1].c_str(), nullptr), r[2]);
        else if (r[0] == "points" && r.size() == 4)
        {
            summaries.emplace_back();
            summaries.back().points = std::stol(r[1]);
            summaries.back().point_sum = std::strtod(r[2].c_str(), nullptr);
            summaries.back().point_weighted = std::strtod(r[3].c_str(), nullptr);
        }
        else if (r[0] == "cells" && r.size() == 4 && !summaries.empty())
        {
            summaries.back().cells = std::stol(r[1]);
            summaries.back().vertex_cells = std::stol(r[2]);
            summaries.back().own_point_cells = std::stol(r[3]);
        }
        else if (r[0] == "array" && r.size() == 5 && !summaries.empty())
        {
            VtuSummary::Array a{std::stoi(r[2]), std::strtod(r[3].c_str(), nullptr),
                                std::strtod(r[4].c_str(), nullptr)};
            summaries.back().arrays[r[1]] = a;
            summaries.back().array_order.push_back(r[1]);
        }
    }
    return summaries;
}

/// Plain and weighted (sum of (k + 1) * v[k]) sums, in the order read_vtu.py uses.
template <typename T> std::pair<double, double> sums(const std::vector<T>& values)
{
    double sum = 0, weighted = 0;
    for (std::size_t k = 0; k < values.size(); ++k)
    {
        sum += double(values[k]);
        weighted += double(k + 1) * double(values[k]);
    }
    return {sum, weighted};
}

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

/// A fresh folder per test, removed afterwards.
class VtkWriterTest : public ::testing::Test
{
protected:
    void SetUp() override
    {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        dir_ = fs::temp_directory_path() /
               ("isph_vtk_" + std::to_string(::getpid()) + "_" + info->name());
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override
    {
        std::error_code ec;
        fs::remove_all(dir_, ec);
    }
    std::string file(const std::string& name) const { return (dir_ / name).string(); }
    bool has_temporaries() const
    {
        for (const auto& entry : fs::directory_iterator(dir_))
            if (entry.path().filename().string().find(".tmp.") != std::string::npos)
                return true;
        return false;
    }
    fs::path dir_;
};

/// Five points with a float64 velocity, a uint8 kind and an int32 id.
struct KnownData
{
    std::vector<double> points{0.0, 0.0,  0.0,  0.5, 0.0,  -0.25, 1.0,  2.0,
                               3.0, -1.5, 0.75, 4.0, 10.0, 20.0,  -30.0};
    std::vector<VtkField> fields{
        {"velocity",
         3,
         {1.0, -2.0, 0.5, 3.25, 0.0, 1e-3, -7.0, 8.5, 2.0, 0.125, 0.25, -0.375, 6.0, 5.0, 4.0},
         {},
         {}},
        {"kind", 1, {}, {}, {0, 1, 1, 0, 1}},
        {"id", 1, {}, {10, -20, 30, 400000, 5}, {}},
        {"pressure [Pa] & more", 1, {101325.0, 0.0, -5.5, 1e5, 3.0}, {}, {}},
    };
};

} // namespace

TEST_F(VtkWriterTest, KnownDataReadsBackThroughVtk)
{
    const KnownData data;
    const std::string path = file("particles.vtu");
    write_vtu(path, data.points, data.fields);
    EXPECT_FALSE(has_temporaries());

    const ReaderResult result = run_reader(path);
    SKIP_WITHOUT_VTK(result);
    ASSERT_EQ(result.status, 0) << result.output;
    const auto summaries = parse(result.output);
    ASSERT_EQ(summaries.size(), 1u) << result.output;
    const VtuSummary& s = summaries[0];

    EXPECT_EQ(s.points, 5);
    const auto [point_sum, point_weighted] = sums(data.points);
    EXPECT_DOUBLE_EQ(s.point_sum, point_sum);
    EXPECT_DOUBLE_EQ(s.point_weighted, point_weighted);
    EXPECT_EQ(s.cells, 5);
    EXPECT_EQ(s.vertex_cells, 5);
    EXPECT_EQ(s.own_point_cells, 5); // cell i is vertex i (connectivity and offsets distinct)

    ASSERT_EQ(s.array_order,
              (std::vector<std::string>{"velocity", "kind", "id", "pressure [Pa] & more"}));
    const auto check = [&](const std::string& name, int components, std::pair<double, double> e)
    {
        ASSERT_TRUE(s.arrays.count(name)) << name;
        const auto& a = s.arrays.at(name);
        EXPECT_EQ(a.components, components) << name;
        EXPECT_DOUBLE_EQ(a.sum, e.first) << name;
        EXPECT_DOUBLE_EQ(a.weighted, e.second) << name;
    };
    check("velocity", 3, sums(data.fields[0].float64));
    check("kind", 1, sums(data.fields[1].uint8));
    check("id", 1, sums(data.fields[2].int32));
    check("pressure [Pa] & more", 1, sums(data.fields[3].float64));
}

TEST_F(VtkWriterTest, FileLayout)
{
    const KnownData data;
    const std::string path = file("particles.vtu");
    write_vtu(path, data.points, data.fields);
    const std::string text = read_text(path);
    EXPECT_EQ(text.rfind("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" "
                         "version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">",
                         0),
              0u);
    EXPECT_NE(text.find("<Piece NumberOfPoints=\"5\" NumberOfCells=\"5\">"), std::string::npos);
    EXPECT_NE(text.find("<DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" "
                        "format=\"appended\" offset=\"0\"/>"),
              std::string::npos);
    EXPECT_NE(text.find("<DataArray type=\"UInt8\" Name=\"kind\""), std::string::npos);
    EXPECT_NE(text.find("<DataArray type=\"Int32\" Name=\"id\""), std::string::npos);
    EXPECT_NE(text.find("Name=\"pressure [Pa] &amp; more\""), std::string::npos);
    EXPECT_NE(text.find("<AppendedData encoding=\"raw\">\n_"), std::string::npos);
    EXPECT_TRUE(text.ends_with("\n</AppendedData>\n</VTKFile>\n"));

    // The first block: a UInt64 byte count (5 points x 3 x 8 bytes), then the velocity.
    const std::size_t start = text.find("encoding=\"raw\">\n_") + 17;
    std::uint64_t bytes = 0;
    std::memcpy(&bytes, text.data() + start, sizeof(bytes));
    EXPECT_EQ(bytes, 5u * 3u * 8u);
    double first = 0;
    std::memcpy(&first, text.data() + start + 8, sizeof(first));
    EXPECT_EQ(first, data.fields[0].float64[0]);
}

TEST_F(VtkWriterTest, ZeroPointsIsAValidFile)
{
    const std::string path = file("empty.vtu");
    write_vtu(path, {}, {{"velocity", 3, {}, {}, {}}, {"kind", 1, {}, {}, {}}});
    const ReaderResult result = run_reader(path);
    SKIP_WITHOUT_VTK(result);
    ASSERT_EQ(result.status, 0) << result.output;
    const auto summaries = parse(result.output);
    ASSERT_EQ(summaries.size(), 1u) << result.output;
    EXPECT_EQ(summaries[0].points, 0);
    EXPECT_EQ(summaries[0].cells, 0);
}

TEST_F(VtkWriterTest, NoFieldsIsAValidFile)
{
    const std::string path = file("bare.vtu");
    write_vtu(path, {1.0, 2.0, 3.0}, {});
    const ReaderResult result = run_reader(path);
    SKIP_WITHOUT_VTK(result);
    ASSERT_EQ(result.status, 0) << result.output;
    const auto summaries = parse(result.output);
    ASSERT_EQ(summaries.size(), 1u) << result.output;
    EXPECT_EQ(summaries[0].points, 1);
    EXPECT_DOUBLE_EQ(summaries[0].point_sum, 6.0);
    EXPECT_TRUE(summaries[0].arrays.empty());
}

TEST_F(VtkWriterTest, OverwritesAtomically)
{
    const KnownData data;
    const std::string path = file("particles.vtu");
    write_vtu(path, data.points, data.fields);
    write_vtu(path, {1.0, 2.0, 3.0}, {{"id", 1, {}, {42}, {}}});
    EXPECT_FALSE(has_temporaries());
    const std::string text = read_text(path);
    EXPECT_NE(text.find("NumberOfPoints=\"1\""), std::string::npos);
    EXPECT_EQ(text.find("velocity"), std::string::npos);
}

TEST_F(VtkWriterTest, BadFieldsThrowNamingTheField)
{
    const std::string path = file("bad.vtu");
    const std::vector<double> points{0, 0, 0, 1, 1, 1};
    const auto throws = [&](const VtkField& field)
    { expect_error_containing([&] { write_vtu(path, points, {field}); }, "'" + field.name + "'"); };
    throws({"short_velocity", 3, {1, 2, 3, 4, 5}, {}, {}});
    throws({"long_kind", 1, {}, {}, {0, 1, 2}});
    throws({"empty_id", 1, {}, {}, {}});
    throws({"two_vectors", 1, {1, 2}, {3, 4}, {}});
    throws({"no_components", 0, {}, {}, {}});
    throws({"", 1, {1, 2}, {}, {}});
    expect_error_containing(
        [&] {
            write_vtu(path, points, {{"p", 1, {1, 2}, {}, {}}, {"p", 1, {3, 4}, {}, {}}});
        },
        "'p'");
    expect_error_containing([&] { write_vtu(path, {0, 0, 0, 1}, {}); }, path);
    EXPECT_FALSE(fs::exists(path));
    EXPECT_FALSE(has_temporaries());
}

TEST_F(VtkWriterTest, MissingFolderThrowsNamingPath)
{
    const std::string path = file("no_such_folder/particles.vtu");
    expect_error_containing([&] { write_vtu(path, {0, 0, 0}, {}); }, path);
}

TEST_F(VtkWriterTest, PvdSeriesTextAndReadBack)
{
    const KnownData data;
    write_vtu(file("out_0000.vtu"), data.points, data.fields);
    write_vtu(file("out_0001.vtu"), {1.0, 2.0, 3.0}, {{"id", 1, {}, {7}, {}}});

    PvdSeries series(file("out.pvd"));
    EXPECT_EQ(series.path(), file("out.pvd"));
    series.add(0.0, "out_0000.vtu");
    series.add(0.1 + 1.0 / 3.0, "out_0001.vtu");
    EXPECT_FALSE(has_temporaries());
    EXPECT_EQ(read_text(series.path()),
              "<?xml version=\"1.0\"?>\n"
              "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
              "<Collection>\n"
              "<DataSet timestep=\"0\" group=\"\" part=\"0\" file=\"out_0000.vtu\"/>\n"
              "<DataSet timestep=\"0.433333333\" group=\"\" part=\"0\" file=\"out_0001.vtu\"/>\n"
              "</Collection>\n"
              "</VTKFile>\n");

    const ReaderResult result = run_reader(series.path());
    SKIP_WITHOUT_VTK(result);
    ASSERT_EQ(result.status, 0) << result.output;
    std::vector<std::pair<double, std::string>> datasets;
    const auto summaries = parse(result.output, &datasets);
    ASSERT_EQ(datasets.size(), 2u) << result.output;
    EXPECT_EQ(datasets[0], std::make_pair(0.0, std::string("out_0000.vtu")));
    EXPECT_DOUBLE_EQ(datasets[1].first, 0.433333333);
    EXPECT_EQ(datasets[1].second, "out_0001.vtu");
    ASSERT_EQ(summaries.size(), 2u) << result.output;
    EXPECT_EQ(summaries[0].points, 5);
    EXPECT_EQ(summaries[1].points, 1);
    EXPECT_DOUBLE_EQ(summaries[1].arrays.at("id").sum, 7.0);
}

TEST_F(VtkWriterTest, PvdSeriesRejectsNonFiniteTimeAndMissingFolder)
{
    PvdSeries series(file("out.pvd"));
    series.add(1.0, "a.vtu");
    EXPECT_THROW(series.add(std::numeric_limits<double>::quiet_NaN(), "b.vtu"), isph::Error);
    EXPECT_THROW(series.add(std::numeric_limits<double>::infinity(), "b.vtu"), isph::Error);
    EXPECT_EQ(read_text(series.path()).find("b.vtu"), std::string::npos);

    PvdSeries lost(file("no_such_folder/out.pvd"));
    expect_error_containing([&] { lost.add(0.0, "a.vtu"); }, lost.path());
}

TEST_F(VtkWriterTest, ReaderDetectsCorruptFiles)
{
    // Guards the guard: read_vtu.py must fail on a broken file, not print zeros.
    const std::string broken = file("broken.vtu");
    {
        std::ofstream out(broken);
        out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\">"
               "<UnstructuredGrid><Piece NumberOfPoints=\"3\"";
    }
    const ReaderResult result = run_reader(broken, true);
    SKIP_WITHOUT_VTK(result);
    EXPECT_NE(result.status, 0) << result.output;

    // A valid file cut inside the appended data.
    const KnownData data;
    const std::string full = file("full.vtu");
    write_vtu(full, data.points, data.fields);
    const std::string text = read_text(full);
    const std::string cut = file("cut.vtu");
    {
        std::ofstream out(cut, std::ios::binary);
        out << text.substr(0, text.find("encoding=\"raw\">\n_") + 17 + 40);
    }
    EXPECT_NE(run_reader(cut, true).status, 0);
    EXPECT_NE(run_reader(file("missing.vtu"), true).status, 0);
}
