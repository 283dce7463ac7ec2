// Tests of the case-file reader: valid 2D/3D cases, located errors, --set overrides, the
// resolved case (round trip) and its hash.
#include "isph/core/error.hpp"
#include "isph/io/case_file.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace
{

using isph::InputError;
using isph::io::CaseConfig;
using isph::io::parse_case_string;
using isph::io::WallSpec;

const std::string dambreak = R"([case]
name = "dambreak"
dimensions = 2
end_time = 1.0
[fluid]
density = 1000.0
kinematic_viscosity = 1.0e-6
gravity = [0.0, -9.81]
[particles]
spacing = 0.01
smoothing_ratio = 1.3
kernel = "wendland_c2"
[time]
dt = 0.001
[ppe]
relaxation = 0.01
free_surface_threshold = 0.95
tolerance = 1.0e-8
max_iterations = 2000
[boundary]
slip_ratio = 0.8
wall_layers = 3
[[fluid_region]]
box = { min = [0.0, 0.0], max = [0.6, 0.3] }
[[wall]]
name = "tank"
box = { min = [0.0, 0.0], max = [1.6, 0.6] }
side = "inside"
slip_ratio = 1.0
[[wall]]
name = "block"
polygon = [[1.0, 0.0], [1.1, 0.0], [1.1, 0.1], [1.0, 0.1]]
side = "outside"
measure_force = true
[[gauge]]
name = "G1"
x = 0.3
[[probe]]
name = "P1"
position = [1.6, 0.015]
[output]
vtk_interval = 0.02
series_interval = 0.001
)";

const std::string bore3d = R"(# 3D bore on a girder
[case]
name = "bore-girder_3d"
dimensions = 3
start_time = 0.5
end_time = 4

[fluid]
gravity = [0.0, 0.0, -9.81]
smagorinsky_constant = 0.12

[particles]
spacing = 0.02
smoothing_ratio = 1.5
kernel = "cubic_spline"

[time]
cfl = 0.2
max_dt = 5e-4
min_dt = 1e-6
viscous_number = 0.1

[ppe]
relaxation = 0.05
preconditioner = "jacobi"
pressure_gradient = "difference"
tolerance = 1e-6
max_iterations = 500
wall_free_surface = false
gradient_reference_density = true
consistent_laplacian = true
relaxation_full_support = true

[shifting]
enabled = true
coefficient = 1.5
max_shift = 0.2

[collision]
distance = 0.5

[boundary]
wall_layers = 4

[[fluid_region]]
box = { min = [0.0, 0.0, 0.0], max = [2.0, 0.6, 0.4] }

[[fluid_region]]
polygon = [[2.0, 0.0], [3.0, 0.0], [2.0, 0.2]]
extrude = { axis = "y", from = 0.0, to = 0.6 }

[[wall]]
name = "flume"
box = { min = [0.0, 0.0, 0.0], max = [10.0, 0.6, 1.0] }
side = "inside"
open_top = true

[[wall]]
name = "gate"
box = { min = [2.0, 0.0, 0.0], max = [2.04, 0.6, 1.0] }
side = "outside"
remove_at = 0.5
slip_ratio = 0

[[wall]]
name = "girder"
polygon = [[6.0, 0.3], [6.5, 0.3], [6.5, 0.4], [6.0, 0.4]]
extrude = { from = 0.1, to = 0.5 }
side = "outside"
measure_force = true
moment_point = [6.25, 0.3, 0.35]

[[gauge]]
name = "G1"
x = 4.0
y = 0.3

[[probe]]
name = "P1"
position = [6.0, 0.3, 0.35]

[measure]
filter_cutoff_hz = 20
filter_order = 4
front_min_depth = 0.01
front_origin_x = 2.04

[output]
vtk_interval = 0
series_interval = 0.002
write_markers = true
)";

/// 1-based line of the n-th (from 1) line containing `needle`.
long line_of(const std::string& text, const std::string& needle, int nth = 1)
{
    long line = 1;
    std::size_t start = 0;
    while (start <= text.size())
    {
        const std::size_t end = text.find('\n', start);
        const std::string l =
            text.substr(start, end == std::string::npos ? std::string::npos : end - start);
        if (l.find(needle) != std::string::npos && --nth == 0)
            return line;
        if (end == std::string::npos)
            break;
        start = end + 1;
        ++line;
    }
    ADD_FAILURE() << "line '" << needle << "' not found";
    return -1;
}

/// `text` with the first `from` replaced by `to`.
std::string replace(std::string text, const std::string& from, const std::string& to)
{
    const std::size_t pos = text.find(from);
    if (pos == std::string::npos)
    {
        ADD_FAILURE() << "'" << from << "' not found";
        return text;
    }
    return text.replace(pos, from.size(), to);
}

/// The InputError that parsing `text` must throw.
InputError error_of(const std::string& text, const std::vector<std::string>& overrides = {})
{
    try
    {
        parse_case_string(text, "case.toml", overrides);
    }
    catch (const InputError& e)
    {
        return e;
    }
    ADD_FAILURE() << "no InputError thrown";
    return InputError("none");
}

/// The error names case.toml, `line` and `key`, in the fields and in the message.
void expect_located(const InputError& e, long line, const std::string& key)
{
    const std::string what = e.what();
    EXPECT_EQ(e.file(), "case.toml") << what;
    EXPECT_EQ(e.line(), line) << what;
    EXPECT_EQ(e.key(), key) << what;
    EXPECT_NE(what.find("case.toml:" + std::to_string(line) + ": "), std::string::npos) << what;
    EXPECT_NE(what.find("key '" + key + "'"), std::string::npos) << what;
}

bool has(const InputError& e, const std::string& part)
{
    return std::string(e.what()).find(part) != std::string::npos;
}

/// Field-by-field equality (SourceRef: key only, lines differ between files).
void expect_same(const CaseConfig& a, const CaseConfig& b)
{
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.dimensions, b.dimensions);
    EXPECT_EQ(a.start_time, b.start_time);
    EXPECT_EQ(a.end_time, b.end_time);
    EXPECT_EQ(a.density, b.density);
    EXPECT_EQ(a.kinematic_viscosity, b.kinematic_viscosity);
    EXPECT_EQ(a.gravity, b.gravity);
    EXPECT_EQ(a.smagorinsky_constant, b.smagorinsky_constant);
    EXPECT_EQ(a.spacing, b.spacing);
    EXPECT_EQ(a.smoothing_ratio, b.smoothing_ratio);
    EXPECT_EQ(a.kernel, b.kernel);
    EXPECT_EQ(a.dt, b.dt);
    EXPECT_EQ(a.cfl, b.cfl);
    EXPECT_EQ(a.max_dt, b.max_dt);
    EXPECT_EQ(a.min_dt, b.min_dt);
    EXPECT_EQ(a.viscous_number, b.viscous_number);
    EXPECT_EQ(a.relaxation, b.relaxation);
    EXPECT_EQ(a.free_surface_threshold, b.free_surface_threshold);
    EXPECT_EQ(a.tolerance, b.tolerance);
    EXPECT_EQ(a.max_iterations, b.max_iterations);
    EXPECT_EQ(a.solver, b.solver);
    EXPECT_EQ(a.preconditioner, b.preconditioner);
    EXPECT_EQ(a.pressure_gradient, b.pressure_gradient);
    EXPECT_EQ(a.wall_free_surface, b.wall_free_surface);
    EXPECT_EQ(a.gradient_reference_density, b.gradient_reference_density);
    EXPECT_EQ(a.consistent_laplacian, b.consistent_laplacian);
    EXPECT_EQ(a.relaxation_full_support, b.relaxation_full_support);
    EXPECT_EQ(a.shifting, b.shifting);
    EXPECT_EQ(a.shifting_coefficient, b.shifting_coefficient);
    EXPECT_EQ(a.shifting_max, b.shifting_max);
    EXPECT_EQ(a.slip_ratio, b.slip_ratio);
    EXPECT_EQ(a.wall_layers, b.wall_layers);
    const auto same_box = [](const auto& x, const auto& y)
    {
        ASSERT_EQ(x.has_value(), y.has_value());
        if (x)
        {
            EXPECT_EQ(x->min, y->min);
            EXPECT_EQ(x->max, y->max);
        }
    };
    const auto same_polygon = [](const auto& x, const auto& y)
    {
        ASSERT_EQ(x.has_value(), y.has_value());
        if (x)
        {
            EXPECT_EQ(x->vertices, y->vertices);
            EXPECT_EQ(x->extruded, y->extruded);
            EXPECT_EQ(x->extrude_from, y->extrude_from);
            EXPECT_EQ(x->extrude_to, y->extrude_to);
        }
    };
    ASSERT_EQ(a.fluid_regions.size(), b.fluid_regions.size());
    for (std::size_t i = 0; i < a.fluid_regions.size(); ++i)
    {
        same_box(a.fluid_regions[i].box, b.fluid_regions[i].box);
        same_polygon(a.fluid_regions[i].polygon, b.fluid_regions[i].polygon);
        EXPECT_EQ(a.fluid_regions[i].source.key, b.fluid_regions[i].source.key);
    }
    ASSERT_EQ(a.walls.size(), b.walls.size());
    for (std::size_t i = 0; i < a.walls.size(); ++i)
    {
        const WallSpec& x = a.walls[i];
        const WallSpec& y = b.walls[i];
        EXPECT_EQ(x.name, y.name);
        same_box(x.box, y.box);
        same_polygon(x.polygon, y.polygon);
        EXPECT_EQ(x.side, y.side);
        EXPECT_EQ(x.open_top, y.open_top);
        EXPECT_EQ(x.slip_ratio, y.slip_ratio);
        EXPECT_EQ(x.measure_force, y.measure_force);
        EXPECT_EQ(x.moment_point, y.moment_point);
        EXPECT_EQ(x.remove_at, y.remove_at);
        EXPECT_EQ(x.source.key, y.source.key);
    }
    ASSERT_EQ(a.gauges.size(), b.gauges.size());
    for (std::size_t i = 0; i < a.gauges.size(); ++i)
    {
        EXPECT_EQ(a.gauges[i].name, b.gauges[i].name);
        EXPECT_EQ(a.gauges[i].x, b.gauges[i].x);
        EXPECT_EQ(a.gauges[i].y, b.gauges[i].y);
        EXPECT_EQ(a.gauges[i].arrival_depth, b.gauges[i].arrival_depth);
        EXPECT_EQ(a.gauges[i].source.key, b.gauges[i].source.key);
    }
    ASSERT_EQ(a.probes.size(), b.probes.size());
    for (std::size_t i = 0; i < a.probes.size(); ++i)
    {
        EXPECT_EQ(a.probes[i].name, b.probes[i].name);
        EXPECT_EQ(a.probes[i].position, b.probes[i].position);
        EXPECT_EQ(a.probes[i].source.key, b.probes[i].source.key);
    }
    EXPECT_EQ(a.filter_cutoff_hz, b.filter_cutoff_hz);
    EXPECT_EQ(a.filter_order, b.filter_order);
    EXPECT_EQ(a.front_min_depth, b.front_min_depth);
    EXPECT_EQ(a.front_origin_x, b.front_origin_x);
    EXPECT_EQ(a.vtk_interval, b.vtk_interval);
    EXPECT_EQ(a.series_interval, b.series_interval);
    EXPECT_EQ(a.write_markers, b.write_markers);
}

using A3 = std::array<double, 3>;
using V2 = std::array<double, 2>;

// ---- valid cases ----

TEST(CaseFile, DamBreak2D)
{
    const CaseConfig c = parse_case_string(dambreak, "case.toml");
    EXPECT_EQ(c.file, "case.toml");
    EXPECT_EQ(c.name, "dambreak");
    EXPECT_EQ(c.dimensions, 2);
    EXPECT_EQ(c.start_time, 0.0);
    EXPECT_EQ(c.end_time, 1.0);
    EXPECT_EQ(c.density, 1000.0);
    EXPECT_EQ(c.kinematic_viscosity, 1.0e-6);
    EXPECT_EQ(c.gravity, (A3{0.0, -9.81, 0.0}));
    EXPECT_EQ(c.smagorinsky_constant, 0.0);
    EXPECT_EQ(c.spacing, 0.01);
    EXPECT_EQ(c.smoothing_ratio, 1.3);
    EXPECT_EQ(c.kernel, "wendland_c2");
    ASSERT_TRUE(c.dt.has_value());
    EXPECT_EQ(*c.dt, 0.001);
    EXPECT_FALSE(c.cfl.has_value());
    EXPECT_EQ(c.min_dt, 1e-7);
    EXPECT_EQ(c.viscous_number, 0.125);
    EXPECT_EQ(c.relaxation, 0.01);
    EXPECT_EQ(c.free_surface_threshold, 0.95);
    EXPECT_EQ(c.tolerance, 1e-8);
    EXPECT_EQ(c.max_iterations, 2000);
    EXPECT_EQ(c.solver, "bicgstab");
    EXPECT_EQ(c.preconditioner, "amg");
    EXPECT_EQ(c.matrix_precision, "single");
    EXPECT_EQ(c.pressure_gradient, "symmetric");
    EXPECT_EQ(c.free_surface_condition, "physical");
    EXPECT_EQ(c.free_surface_offset, 0.5);
    EXPECT_EQ(c.free_surface_divergence, 0.75);
    EXPECT_TRUE(c.wall_free_surface);
    EXPECT_TRUE(c.gradient_reference_density);
    EXPECT_TRUE(c.consistent_laplacian);
    EXPECT_FALSE(c.relaxation_full_support);
    EXPECT_EQ(c.collision_distance, 0.0);
    EXPECT_FALSE(c.shifting);
    EXPECT_EQ(c.shifting_coefficient, 2.0);
    EXPECT_EQ(c.shifting_max, 0.1);
    EXPECT_EQ(c.slip_ratio, 0.8);
    EXPECT_EQ(c.wall_layers, 3);
    EXPECT_EQ(c.wall_guard, 0.25);

    ASSERT_EQ(c.fluid_regions.size(), 1u);
    ASSERT_TRUE(c.fluid_regions[0].box.has_value());
    EXPECT_FALSE(c.fluid_regions[0].polygon.has_value());
    EXPECT_EQ(c.fluid_regions[0].box->min, (A3{0.0, 0.0, 0.0}));
    EXPECT_EQ(c.fluid_regions[0].box->max, (A3{0.6, 0.3, 0.0}));
    EXPECT_EQ(c.fluid_regions[0].source.file, "case.toml");
    EXPECT_EQ(c.fluid_regions[0].source.line, line_of(dambreak, "[[fluid_region]]"));
    EXPECT_EQ(c.fluid_regions[0].source.key, "fluid_region[0]");

    ASSERT_EQ(c.walls.size(), 2u);
    const WallSpec& tank = c.walls[0];
    EXPECT_EQ(tank.name, "tank");
    ASSERT_TRUE(tank.box.has_value());
    EXPECT_EQ(tank.box->max, (A3{1.6, 0.6, 0.0}));
    EXPECT_EQ(tank.side, WallSpec::Side::inside);
    EXPECT_FALSE(tank.open_top);
    EXPECT_EQ(tank.slip_ratio, 1.0);
    EXPECT_FALSE(tank.measure_force);
    EXPECT_FALSE(tank.moment_point.has_value());
    EXPECT_EQ(tank.remove_at, -1.0);
    EXPECT_EQ(tank.source.line, line_of(dambreak, "[[wall]]", 1));
    EXPECT_EQ(tank.source.key, "wall[0]");
    const WallSpec& block = c.walls[1];
    EXPECT_EQ(block.name, "block");
    EXPECT_FALSE(block.box.has_value());
    ASSERT_TRUE(block.polygon.has_value());
    EXPECT_EQ(block.polygon->vertices,
              (std::vector<V2>{{1.0, 0.0}, {1.1, 0.0}, {1.1, 0.1}, {1.0, 0.1}}));
    EXPECT_FALSE(block.polygon->extruded);
    EXPECT_EQ(block.side, WallSpec::Side::outside);
    EXPECT_EQ(block.slip_ratio, -1.0);
    EXPECT_TRUE(block.measure_force);
    EXPECT_EQ(block.source.line, line_of(dambreak, "[[wall]]", 2));
    EXPECT_EQ(block.source.key, "wall[1]");

    ASSERT_EQ(c.gauges.size(), 1u);
    EXPECT_EQ(c.gauges[0].name, "G1");
    EXPECT_EQ(c.gauges[0].x, 0.3);
    EXPECT_EQ(c.gauges[0].arrival_depth, 0.005);
    EXPECT_EQ(c.gauges[0].source.key, "gauge[0]");
    EXPECT_EQ(c.gauges[0].source.line, line_of(dambreak, "[[gauge]]"));
    ASSERT_EQ(c.probes.size(), 1u);
    EXPECT_EQ(c.probes[0].name, "P1");
    EXPECT_EQ(c.probes[0].position, (A3{1.6, 0.015, 0.0}));
    EXPECT_EQ(c.probes[0].source.key, "probe[0]");

    EXPECT_EQ(c.filter_cutoff_hz, 15.0);
    EXPECT_EQ(c.filter_order, 2);
    EXPECT_EQ(c.front_min_depth, -1.0);
    EXPECT_FALSE(c.front_origin_x.has_value());
    EXPECT_EQ(c.vtk_interval, 0.02);
    EXPECT_EQ(c.series_interval, 0.001);
    EXPECT_FALSE(c.write_markers);
}

TEST(CaseFile, Bore3D)
{
    const CaseConfig c = parse_case_string(bore3d, "bore.toml");
    EXPECT_EQ(c.name, "bore-girder_3d");
    EXPECT_EQ(c.dimensions, 3);
    EXPECT_EQ(c.start_time, 0.5);
    EXPECT_EQ(c.end_time, 4.0);
    EXPECT_EQ(c.gravity, (A3{0.0, 0.0, -9.81}));
    EXPECT_EQ(c.smagorinsky_constant, 0.12);
    EXPECT_EQ(c.spacing, 0.02);
    EXPECT_EQ(c.smoothing_ratio, 1.5);
    EXPECT_EQ(c.kernel, "cubic_spline");
    EXPECT_FALSE(c.dt.has_value());
    ASSERT_TRUE(c.cfl.has_value());
    EXPECT_EQ(*c.cfl, 0.2);
    EXPECT_EQ(c.max_dt, 5e-4);
    EXPECT_EQ(c.min_dt, 1e-6);
    EXPECT_EQ(c.viscous_number, 0.1);
    EXPECT_EQ(c.relaxation, 0.05);
    EXPECT_EQ(c.preconditioner, "jacobi");
    EXPECT_EQ(c.pressure_gradient, "difference");
    EXPECT_FALSE(c.wall_free_surface);
    EXPECT_TRUE(c.gradient_reference_density);
    EXPECT_TRUE(c.consistent_laplacian);
    EXPECT_TRUE(c.relaxation_full_support);
    EXPECT_TRUE(c.shifting);
    EXPECT_EQ(c.shifting_coefficient, 1.5);
    EXPECT_EQ(c.shifting_max, 0.2);
    EXPECT_EQ(c.collision_distance, 0.5);
    EXPECT_EQ(c.tolerance, 1e-6);
    EXPECT_EQ(c.max_iterations, 500);
    EXPECT_EQ(c.slip_ratio, 0.8);
    EXPECT_EQ(c.wall_layers, 4);

    ASSERT_EQ(c.fluid_regions.size(), 2u);
    EXPECT_EQ(c.fluid_regions[0].box->max, (A3{2.0, 0.6, 0.4}));
    ASSERT_TRUE(c.fluid_regions[1].polygon.has_value());
    EXPECT_TRUE(c.fluid_regions[1].polygon->extruded);
    EXPECT_EQ(c.fluid_regions[1].polygon->extrude_from, 0.0);
    EXPECT_EQ(c.fluid_regions[1].polygon->extrude_to, 0.6);
    EXPECT_EQ(c.fluid_regions[1].source.file, "bore.toml");
    EXPECT_EQ(c.fluid_regions[1].source.line, line_of(bore3d, "[[fluid_region]]", 2));

    ASSERT_EQ(c.walls.size(), 3u);
    EXPECT_TRUE(c.walls[0].open_top);
    EXPECT_EQ(c.walls[0].box->min, (A3{0.0, 0.0, 0.0}));
    EXPECT_EQ(c.walls[0].box->max, (A3{10.0, 0.6, 1.0}));
    EXPECT_EQ(c.walls[1].name, "gate");
    EXPECT_EQ(c.walls[1].remove_at, 0.5);
    EXPECT_EQ(c.walls[1].slip_ratio, 0.0);
    const WallSpec& girder = c.walls[2];
    ASSERT_TRUE(girder.polygon.has_value());
    EXPECT_TRUE(girder.polygon->extruded);
    EXPECT_EQ(girder.polygon->extrude_from, 0.1);
    EXPECT_EQ(girder.polygon->extrude_to, 0.5);
    EXPECT_TRUE(girder.measure_force);
    ASSERT_TRUE(girder.moment_point.has_value());
    EXPECT_EQ(*girder.moment_point, (A3{6.25, 0.3, 0.35}));
    EXPECT_EQ(girder.source.key, "wall[2]");
    EXPECT_EQ(girder.source.line, line_of(bore3d, "[[wall]]", 3));

    ASSERT_EQ(c.gauges.size(), 1u);
    EXPECT_EQ(c.gauges[0].x, 4.0);
    EXPECT_EQ(c.gauges[0].y, 0.3);
    EXPECT_EQ(c.probes[0].position, (A3{6.0, 0.3, 0.35}));
    EXPECT_EQ(c.filter_cutoff_hz, 20.0);
    EXPECT_EQ(c.filter_order, 4);
    EXPECT_EQ(c.front_min_depth, 0.01);
    ASSERT_TRUE(c.front_origin_x.has_value());
    EXPECT_EQ(*c.front_origin_x, 2.04);
    EXPECT_EQ(c.vtk_interval, 0.0);
    EXPECT_EQ(c.series_interval, 0.002);
    EXPECT_TRUE(c.write_markers);
}

TEST(CaseFile, MinimalCaseTakesDefaults)
{
    const std::string text = R"([case]
name = "min"
dimensions = 3
end_time = 1
[particles]
spacing = 0.05
[time]
cfl = 0.3
[[fluid_region]]
box = { min = [0, 0, 0], max = [1, 1, 1] }
[[wall]]
name = "tank"
box = { min = [0, 0, 0], max = [2, 1, 2] }
side = "inside"
)";
    const CaseConfig c = parse_case_string(text, "min.toml");
    EXPECT_EQ(c.gravity, (A3{0.0, 0.0, -9.81}));
    EXPECT_EQ(c.density, 1000.0);
    EXPECT_EQ(c.max_dt, 1e-3);
    EXPECT_EQ(c.kernel, "cubic_spline");
    EXPECT_EQ(c.smoothing_ratio, 1.3); // 3D default (2D: 1.2, CaseFile.DefaultSmoothingRatio)
    EXPECT_EQ(c.force_method, "surface");
    EXPECT_EQ(c.preconditioner, "amg");
    EXPECT_EQ(c.amg_reuse_steps, 16);
    EXPECT_EQ(c.amg_reuse_slack, 4);
    EXPECT_EQ(c.amg_spectral_radius_steps, 12);
    EXPECT_EQ(c.wall_layers, 3);
    EXPECT_TRUE(c.gauges.empty());
    EXPECT_TRUE(c.probes.empty());
}

TEST(CaseFile, ReadsFileAndReportsMissingFile)
{
    const auto dir = std::filesystem::temp_directory_path() /
                     ("isph_case_file_test_" +
                      std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
    std::filesystem::create_directories(dir);
    const std::string path = (dir / "dambreak.toml").string();
    {
        std::ofstream out(path);
        out << dambreak;
    }
    const CaseConfig c = isph::io::read_case_file(path, {"boundary.slip_ratio=0.5"});
    EXPECT_EQ(c.file, path);
    EXPECT_EQ(c.walls[1].source.file, path);
    EXPECT_EQ(c.slip_ratio, 0.5);
    std::filesystem::remove_all(dir);
    try
    {
        isph::io::read_case_file(path);
        FAIL() << "no InputError";
    }
    catch (const InputError& e)
    {
        EXPECT_EQ(e.file(), path);
        EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos);
    }
}

// ---- errors ----

TEST(CaseFileError, MalformedToml)
{
    const std::string text = replace(dambreak, "spacing = 0.01", "spacing = 0.01 0.02");
    const InputError e = error_of(text);
    EXPECT_EQ(e.file(), "case.toml");
    EXPECT_EQ(e.line(), line_of(text, "spacing ="));
    EXPECT_TRUE(has(e, "case.toml:" + std::to_string(e.line()) + ": malformed TOML")) << e.what();

    const std::string unclosed = replace(dambreak, "[ppe]", "[ppe");
    EXPECT_EQ(error_of(unclosed).line(), line_of(unclosed, "[ppe"));
}

TEST(CaseFileError, WrongType)
{
    {
        const std::string text = replace(dambreak, "spacing = 0.01", "spacing = \"small\"");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "spacing"), "particles.spacing");
        EXPECT_TRUE(has(e, "expected a number (float or integer), found a string \"small\""))
            << e.what();
    }
    {
        const std::string text = replace(dambreak, "dimensions = 2", "dimensions = 2.0");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "dimensions"), "case.dimensions");
        EXPECT_TRUE(has(e, "expected an integer, found a float 2.0")) << e.what();
    }
    {
        const std::string text =
            replace(dambreak, "max_iterations = 2000", "max_iterations = 2000.5");
        expect_located(error_of(text), line_of(text, "max_iterations"), "ppe.max_iterations");
    }
    {
        const std::string text = replace(dambreak, "measure_force = true", "measure_force = 1");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "measure_force"), "wall[1].measure_force");
        EXPECT_TRUE(has(e, "expected a boolean")) << e.what();
    }
    {
        const std::string text = replace(dambreak, "max_iterations = 2000",
                                         "max_iterations = 2000\nconsistent_laplacian = \"yes\"");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "consistent_laplacian"), "ppe.consistent_laplacian");
        EXPECT_TRUE(has(e, "expected a boolean")) << e.what();
    }
    {
        // [wall] written as a plain table.
        const std::string text = R"([case]
name = "x"
dimensions = 2
end_time = 1
[particles]
spacing = 0.01
[time]
dt = 0.001
[[fluid_region]]
box = { min = [0, 0], max = [1, 1] }
[wall]
name = "tank"
)";
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "[wall]"), "wall");
        EXPECT_TRUE(has(e, "write [[wall]], not [wall]")) << e.what();
    }
    // Integers are fine where a float is expected.
    const CaseConfig c =
        parse_case_string(replace(dambreak, "end_time = 1.0", "end_time = 2"), "case.toml");
    EXPECT_EQ(c.end_time, 2.0);
}

TEST(CaseFileError, OutOfRange)
{
    {
        const std::string text = replace(dambreak, "spacing = 0.01", "spacing = -0.01");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "spacing"), "particles.spacing");
        EXPECT_EQ(std::string(e.what()),
                  "case.toml:" + std::to_string(line_of(text, "spacing")) +
                      ": key 'particles.spacing': value -0.01 is out of range: must be > 0 (m)");
    }
    {
        const std::string text = replace(dambreak, "slip_ratio = 1.0", "slip_ratio = 1.5");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "slip_ratio = 1.5"), "wall[0].slip_ratio");
        EXPECT_TRUE(has(e, "value 1.5 is out of range: must be in [0, 1]")) << e.what();
    }
    {
        // A collision distance of a whole spacing would act on the lattice at rest.
        const std::string text = dambreak + "\n[collision]\ndistance = 1.0\n";
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "distance = 1.0"), "collision.distance");
        EXPECT_TRUE(has(e, "value 1.0 is out of range: must be in [0, 1) (dp)")) << e.what();
    }
    {
        const std::string text = replace(dambreak, "wall_layers = 3", "wall_layers = 9");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "wall_layers"), "boundary.wall_layers");
        EXPECT_TRUE(has(e, "[1, 8]")) << e.what();
    }
    {
        const std::string text = replace(dambreak, "max_iterations = 2000",
                                         "max_iterations = 2000\namg_reuse_steps = 0");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "amg_reuse_steps = 0"), "ppe.amg_reuse_steps");
        EXPECT_TRUE(has(e, "[1, 100]")) << e.what();
    }
    {
        const std::string text = replace(dambreak, "max_iterations = 2000",
                                         "max_iterations = 2000\namg_reuse_slack = -1");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "amg_reuse_slack = -1"), "ppe.amg_reuse_slack");
        EXPECT_TRUE(has(e, "[0, 1000]")) << e.what();
    }
    {
        const std::string text = replace(dambreak, "max_iterations = 2000",
                                         "max_iterations = 2000\namg_spectral_radius_steps = 201");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "amg_spectral_radius_steps = 201"),
                       "ppe.amg_spectral_radius_steps");
        EXPECT_TRUE(has(e, "[0, 200]")) << e.what();
    }
    {
        const std::string text = replace(dambreak, "end_time = 1.0", "end_time = 0.0");
        expect_located(error_of(text), line_of(text, "end_time"), "case.end_time");
    }
    {
        const std::string text = replace(dambreak, "dimensions = 2", "dimensions = 4");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "dimensions"), "case.dimensions");
        EXPECT_TRUE(has(e, "must be 2 or 3")) << e.what();
    }
    {
        const std::string text =
            replace(dambreak, "kernel = \"wendland_c2\"", "kernel = \"cubic-spline\"");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "kernel"), "particles.kernel");
        EXPECT_TRUE(has(e, "\"wendland_c2\" | \"cubic_spline\"")) << e.what();
        EXPECT_TRUE(has(e, "did you mean 'cubic_spline'?")) << e.what();
    }
    {
        const std::string text = replace(dambreak, "relaxation = 0.01",
                                         "relaxation = 0.01\nmatrix_precision = \"half\"");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "matrix_precision"), "ppe.matrix_precision");
        EXPECT_TRUE(has(e, "\"single\" | \"double\"")) << e.what();
    }
    {
        const std::string text = replace(dambreak, "max = [0.6, 0.3]", "max = [0.6, 0.0]");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "max = [0.6, 0.0]"), "fluid_region[0].box.max");
        EXPECT_TRUE(has(e, "min must be < max")) << e.what();
    }
    {
        const std::string text = replace(dambreak, "name = \"dambreak\"", "name = \"dam break\"");
        expect_located(error_of(text), line_of(text, "dam break"), "case.name");
    }
    {
        const std::string text = replace(dambreak, "x = 0.3", "x = nan");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "x = nan"), "gauge[0].x");
        EXPECT_TRUE(has(e, "not a finite number")) << e.what();
    }
}

TEST(CaseFileError, UnknownKeySuggestsNearest)
{
    {
        const std::string text = replace(dambreak, "density = 1000.0", "densty = 1000.0");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "densty"), "fluid.densty");
        EXPECT_TRUE(has(e, "unknown key 'fluid.densty' — did you mean 'density'?")) << e.what();
    }
    {
        const std::string text = replace(dambreak, "[fluid]", "[fluids]");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "[fluids]"), "fluids");
        EXPECT_TRUE(has(e, "unknown table 'fluids' — did you mean 'fluid'?")) << e.what();
    }
    {
        const std::string text = replace(dambreak, "measure_force = true", "mesure_force = true");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "mesure_force"), "wall[1].mesure_force");
        EXPECT_TRUE(has(e, "did you mean 'measure_force'?")) << e.what();
    }
    {
        const std::string text = replace(dambreak, "max = [0.6, 0.3]", "mx = [0.6, 0.3]");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "mx ="), "fluid_region[0].box.mx");
        EXPECT_TRUE(has(e, "did you mean 'max'?")) << e.what();
    }
    {
        // A key of another table is pointed there.
        const std::string text = replace(dambreak, "kernel = \"wendland_c2\"", "dt = 0.001");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "dt = 0.001", 1), "particles.dt");
        EXPECT_TRUE(has(e, "'dt' belongs in [time]")) << e.what();
    }
    {
        // The first unknown key by line is reported, with the count of the others.
        std::string text = replace(dambreak, "wall_layers = 3", "wall_layer = 3");
        text = replace(text, "gravity =", "gravty =");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "gravty"), "fluid.gravty");
        EXPECT_TRUE(has(e, "1 more unknown key")) << e.what();
    }
}

TEST(CaseFileError, MissingRequiredKey)
{
    {
        const std::string text = replace(dambreak, "spacing = 0.01\n", "");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "[particles]"), "particles.spacing");
        EXPECT_TRUE(has(e, "missing required key")) << e.what();
        EXPECT_TRUE(has(e, "> 0 (m)")) << e.what();
    }
    {
        const std::string text = replace(dambreak, "name = \"block\"\n", "");
        expect_located(error_of(text), line_of(text, "[[wall]]", 2), "wall[1].name");
    }
    {
        const std::string text = replace(dambreak, "side = \"inside\"\n", "");
        expect_located(error_of(text), line_of(text, "[[wall]]", 1), "wall[0].side");
    }
    {
        const std::string text =
            replace(dambreak, "box = { min = [0.0, 0.0], max = [0.6, 0.3] }\n", "");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "[[fluid_region]]"), "fluid_region[0].box");
        EXPECT_TRUE(has(e, "exactly one of 'box'")) << e.what();
    }
    {
        const std::string text = replace(dambreak,
                                         "[[fluid_region]]\nbox = { min = [0.0, 0.0], "
                                         "max = [0.6, 0.3] }\n",
                                         "");
        const InputError e = error_of(text);
        EXPECT_EQ(e.key(), "fluid_region");
        EXPECT_TRUE(has(e, "at least one [[fluid_region]]")) << e.what();
    }
}

TEST(CaseFileError, TimeStepNeedsExactlyOneOfDtAndCfl)
{
    {
        const std::string text = replace(dambreak, "dt = 0.001\n", "dt = 0.001\ncfl = 0.2\n");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "cfl = 0.2"), "time.cfl");
        EXPECT_TRUE(has(e, "exactly one of 'time.dt'")) << e.what();
    }
    {
        const std::string text = replace(dambreak, "dt = 0.001\n", "");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "[time]"), "time.dt");
        EXPECT_TRUE(has(e, "time.cfl")) << e.what();
    }
    {
        const std::string text = replace(dambreak, "dt = 0.001\n", "dt = 0.001\nmax_dt = 0.01\n");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "max_dt"), "time.max_dt");
        EXPECT_TRUE(has(e, "only valid with 'time.cfl'")) << e.what();
    }
}

TEST(CaseFileError, DuplicateNames)
{
    {
        const std::string text = replace(dambreak, "name = \"block\"", "name = \"tank\"");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "name = \"tank\"", 2), "wall[1].name");
        EXPECT_TRUE(has(e, "duplicate wall name \"tank\" (already used by wall[0])")) << e.what();
    }
    {
        const std::string text = dambreak + "[[gauge]]\nname = \"G1\"\nx = 0.5\n";
        expect_located(error_of(text), line_of(text, "name = \"G1\"", 2), "gauge[1].name");
    }
    {
        const std::string text = dambreak + "[[probe]]\nname = \"P1\"\nposition = [0.5, 0.1]\n";
        expect_located(error_of(text), line_of(text, "name = \"P1\"", 2), "probe[1].name");
    }
}

TEST(CaseFileError, WrongArraySize)
{
    {
        const std::string text =
            replace(dambreak, "gravity = [0.0, -9.81]", "gravity = [0.0, 0.0, -9.81]");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "gravity"), "fluid.gravity");
        EXPECT_TRUE(has(e, "wrong array size: expected 2 numbers [x, z]")) << e.what();
    }
    {
        const std::string text =
            replace(dambreak, "position = [1.6, 0.015]", "position = [1.6, 0.0, 0.015]");
        expect_located(error_of(text), line_of(text, "position"), "probe[0].position");
    }
    {
        const std::string text = replace(bore3d, "max = [2.0, 0.6, 0.4]", "max = [2.0, 0.4]");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "max = [2.0, 0.4]"), "fluid_region[0].box.max");
        EXPECT_TRUE(has(e, "expected 3 numbers [x, y, z]")) << e.what();
    }
    {
        const std::string text =
            replace(dambreak, "[[1.0, 0.0], [1.1, 0.0],", "[[1.0, 0.0], [1.1, 0.0, 0.0],");
        expect_located(error_of(text), line_of(text, "polygon"), "wall[1].polygon[1]");
    }
}

TEST(CaseFileError, PolygonNeedsExtrudeIn3D)
{
    const std::string text = replace(bore3d, "extrude = { from = 0.1, to = 0.5 }\n", "");
    const InputError e = error_of(text);
    expect_located(e, line_of(text, "polygon = [[6.0"), "wall[2].extrude");
    EXPECT_TRUE(has(e, "a polygon in 3D needs extrude")) << e.what();

    const std::string bad_axis = replace(bore3d, "extrude = { from = 0.1, to = 0.5 }",
                                         "extrude = { axis = \"x\", from = 0.1, to = 0.5 }");
    expect_located(error_of(bad_axis), line_of(bad_axis, "axis = \"x\""), "wall[2].extrude.axis");

    const std::string reversed =
        replace(bore3d, "extrude = { from = 0.1, to = 0.5 }", "extrude = { from = 0.5, to = 0.1 }");
    expect_located(error_of(reversed), line_of(reversed, "from = 0.5"), "wall[2].extrude.to");

    const std::string in_2d = replace(dambreak, "side = \"outside\"",
                                      "side = \"outside\"\nextrude = { from = 0.0, to = 1.0 }");
    const InputError e2 = error_of(in_2d);
    expect_located(e2, line_of(in_2d, "extrude"), "wall[1].extrude");
    EXPECT_TRUE(has(e2, "only valid in 3D")) << e2.what();
}

TEST(CaseFileError, GaugeYOnlyIn3D)
{
    const std::string text = replace(dambreak, "x = 0.3", "x = 0.3\ny = 0.1");
    const InputError e = error_of(text);
    expect_located(e, line_of(text, "y = 0.1"), "gauge[0].y");
    EXPECT_TRUE(has(e, "only valid in 3D")) << e.what();

    const std::string no_y = replace(bore3d, "y = 0.3\n", "");
    expect_located(error_of(no_y), line_of(no_y, "[[gauge]]"), "gauge[0].y");
}

TEST(CaseFileError, GaugeArrivalDepthBelowTheDomainHeight)
{
    // The dam break's geometry spans z = 0 .. 0.6 m (the tank): valid (0, 0.6) m.
    for (const std::string value : {"0.0", "-0.01", "0.6", "1"})
    {
        const std::string text = replace(dambreak, "x = 0.3", "x = 0.3\narrival_depth = " + value);
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "arrival_depth"), "gauge[0].arrival_depth");
        EXPECT_TRUE(
            has(e, "is out of range: must be in (0, 0.6) (m; the domain's height is 0.6 m)"))
            << e.what();
    }
    const InputError s = error_of(dambreak, {"gauge.G1.arrival_depth=0.75"});
    EXPECT_EQ(s.file(), "case.toml");
    EXPECT_EQ(s.key(), "gauge[0].arrival_depth");
    EXPECT_TRUE(has(s, "value 0.75 is out of range")) << s.what();
    EXPECT_TRUE(has(s, "(from --set 'gauge.G1.arrival_depth=0.75')")) << s.what();
    const InputError t = error_of(dambreak, {"gauge[0].arrival_depth=\"deep\""});
    EXPECT_TRUE(has(t, "wrong type")) << t.what();
}

TEST(CaseFileError, ShapeAndSideRules)
{
    {
        const std::string text =
            replace(dambreak, "side = \"outside\"",
                    "side = \"outside\"\nbox = { min = [0, 0], max = [1, 1] }");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "polygon"), "wall[1].polygon");
        EXPECT_TRUE(has(e, "found both")) << e.what();
    }
    {
        const std::string text =
            replace(dambreak, "side = \"outside\"", "side = \"outside\"\nopen_top = true");
        expect_located(error_of(text), line_of(text, "open_top"), "wall[1].open_top");
    }
    {
        const std::string text =
            replace(dambreak, "polygon = [[1.0, 0.0], [1.1, 0.0], [1.1, 0.1], [1.0, 0.1]]",
                    "polygon = [[1.0, 0.0], [1.1, 0.0]]");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "polygon"), "wall[1].polygon");
        EXPECT_TRUE(has(e, "at least 3 vertices")) << e.what();
    }
    {
        const std::string text =
            replace(dambreak, "polygon = [[1.0, 0.0], [1.1, 0.0], [1.1, 0.1], [1.0, 0.1]]",
                    "polygon = [[1.0, 0.0], [1.1, 0.0], [1.2, 0.0]]");
        EXPECT_TRUE(has(error_of(text), "zero area"));
    }
    {
        // A symmetric bow-tie: zero signed area, but the fault is its crossing edges, and the
        // message names the file, line and key.
        const std::string text =
            replace(dambreak, "polygon = [[1.0, 0.0], [1.1, 0.0], [1.1, 0.1], [1.0, 0.1]]",
                    "polygon = [[1.0, 0.0], [1.1, 0.1], [1.1, 0.0], [1.0, 0.1]]");
        const InputError e = error_of(text);
        expect_located(e, line_of(text, "polygon"), "wall[1].polygon");
        EXPECT_TRUE(has(e, "edges 0 and 2")) << e.what();
        EXPECT_TRUE(has(e, "intersect; the polygon must be simple")) << e.what();
        EXPECT_FALSE(has(e, "zero area")) << e.what();
    }
}

// ---- overrides ----

TEST(CaseFileOverride, TopLevelKeys)
{
    const CaseConfig c = parse_case_string(
        dambreak, "case.toml",
        {"boundary.slip_ratio=0.5", "particles.kernel=cubic_spline", "case.name=\"other\"",
         "time.dt = 2e-4", "fluid.gravity=[0.0, -9.8]", "output.write_markers=true",
         "ppe.max_iterations=100", "ppe.max_iterations=300"});
    EXPECT_EQ(c.slip_ratio, 0.5);
    EXPECT_EQ(c.kernel, "cubic_spline");
    EXPECT_EQ(c.name, "other");
    EXPECT_EQ(*c.dt, 2e-4);
    EXPECT_EQ(c.gravity, (A3{0.0, -9.8, 0.0}));
    EXPECT_TRUE(c.write_markers);
    EXPECT_EQ(c.max_iterations, 300); // the last one wins
}

TEST(CaseFileOverride, CreatesAbsentTablesAndKeys)
{
    const std::string text =
        replace(dambreak, "[boundary]\nslip_ratio = 0.8\nwall_layers = 3\n", "");
    const CaseConfig c = parse_case_string(
        text, "case.toml",
        {"boundary.slip_ratio=0.6", "measure.front_origin_x=0.6", "wall[1].remove_at=0.25"});
    EXPECT_EQ(c.slip_ratio, 0.6);
    EXPECT_EQ(c.wall_layers, 3);
    EXPECT_EQ(*c.front_origin_x, 0.6);
    EXPECT_EQ(c.walls[1].remove_at, 0.25);
}

TEST(CaseFileOverride, IndexedAndNamedElements)
{
    const CaseConfig c = parse_case_string(
        dambreak, "case.toml",
        {"wall[1].slip_ratio=0.25", "wall.tank.slip_ratio=0.5", "wall[0].box.max=[2.0, 0.7]",
         "gauge.G1.x=0.45", "probe[0].position=[1.5, 0.02]", "fluid_region[0].box.max=[0.5, 0.2]",
         "wall.block.side=inside", "gauge.G1.arrival_depth=0.01"});
    EXPECT_EQ(c.walls[1].slip_ratio, 0.25);
    EXPECT_EQ(c.walls[0].slip_ratio, 0.5);
    EXPECT_EQ(c.walls[0].box->max, (A3{2.0, 0.7, 0.0}));
    EXPECT_EQ(c.walls[0].box->min, (A3{0.0, 0.0, 0.0}));
    EXPECT_EQ(c.gauges[0].x, 0.45);
    EXPECT_EQ(c.gauges[0].arrival_depth, 0.01);
    EXPECT_EQ(c.probes[0].position, (A3{1.5, 0.02, 0.0}));
    EXPECT_EQ(c.fluid_regions[0].box->max, (A3{0.5, 0.2, 0.0}));
    EXPECT_EQ(c.walls[1].side, WallSpec::Side::inside);
}

TEST(CaseFileOverride, UnknownOrBadTargetsFail)
{
    {
        const InputError e = error_of(dambreak, {"fluid.densty=1000"});
        EXPECT_EQ(e.file(), "--set");
        EXPECT_EQ(e.key(), "fluid.densty");
        EXPECT_TRUE(has(e, "did you mean 'density'?")) << e.what();
        EXPECT_TRUE(has(e, "--set 'fluid.densty=1000'")) << e.what();
    }
    {
        const InputError e = error_of(dambreak, {"fluids.density=1000"});
        EXPECT_EQ(e.file(), "--set");
        EXPECT_TRUE(has(e, "did you mean 'fluid'?")) << e.what();
    }
    {
        const InputError e = error_of(dambreak, {"wall[7].slip_ratio=1"});
        EXPECT_EQ(e.file(), "--set");
        EXPECT_TRUE(has(e, "no wall[7]: the case has 2 [[wall]] tables")) << e.what();
    }
    {
        const InputError e = error_of(dambreak, {"wall.gate.slip_ratio=1"});
        EXPECT_TRUE(has(e, "no [[wall]] named 'gate' (names: tank, block)")) << e.what();
    }
    EXPECT_TRUE(has(error_of(dambreak, {"wall.tank.slip=1"}), "did you mean 'slip_ratio'?"));
    EXPECT_TRUE(has(error_of(dambreak, {"wall.slip_ratio=1"}), "array of tables"));
    EXPECT_TRUE(has(error_of(dambreak, {"boundary.slip_ratio"}), "expected key=value"));
    EXPECT_TRUE(has(error_of(dambreak, {"boundary..slip_ratio=1"}), "malformed key"));
    EXPECT_TRUE(has(error_of(dambreak, {"fluid.gravity[1]=-9.8"}), "cannot index"));
    EXPECT_TRUE(has(error_of(dambreak, {"boundary=1"}), "name a key inside the table"));
}

TEST(CaseFileOverride, InvalidValueSaysItCameFromSet)
{
    const InputError e = error_of(dambreak, {"boundary.slip_ratio=2"});
    EXPECT_EQ(e.file(), "case.toml");
    EXPECT_EQ(e.line(), 0);
    EXPECT_EQ(e.key(), "boundary.slip_ratio");
    EXPECT_TRUE(has(e, "value 2 is out of range: must be in [0, 1]")) << e.what();
    EXPECT_TRUE(has(e, "(from --set 'boundary.slip_ratio=2')")) << e.what();

    const InputError t = error_of(dambreak, {"wall.tank.measure_force=yes"});
    EXPECT_EQ(t.key(), "wall[0].measure_force");
    EXPECT_TRUE(has(t, "expected a boolean")) << t.what();
    EXPECT_TRUE(has(t, "--set")) << t.what();

    // A 2D override value into a 3D case.
    const InputError s = error_of(bore3d, {"probe.P1.position=[1, 2]"});
    EXPECT_EQ(s.key(), "probe[0].position");
    EXPECT_TRUE(has(s, "--set")) << s.what();
}

// ---- resolved case and hash ----

TEST(CaseFileResolved, RoundTrip2D)
{
    const CaseConfig a = parse_case_string(dambreak, "case.toml");
    const std::string text = isph::io::resolved_case_toml(a);
    const CaseConfig b = parse_case_string(text, "resolved.toml");
    expect_same(a, b);
    EXPECT_EQ(isph::io::resolved_case_toml(b), text);
    EXPECT_NE(text.find("[time]\ndt = 0.001\n"), std::string::npos) << text;
    EXPECT_EQ(text.find("cfl"), std::string::npos) << text;
    EXPECT_EQ(text.find("max_dt"), std::string::npos) << text;
    EXPECT_NE(text.find("preconditioner = \"amg\""), std::string::npos) << text;
    // A gauge's arrival_depth is written only when it is not the default 0.005 m.
    EXPECT_EQ(text.find("arrival_depth"), std::string::npos) << text;
    const CaseConfig deep =
        parse_case_string(dambreak, "case.toml", {"gauge[0].arrival_depth=0.02"});
    const std::string deep_text = isph::io::resolved_case_toml(deep);
    EXPECT_NE(deep_text.find("x = 0.3\narrival_depth = 0.02\n"), std::string::npos) << deep_text;
    expect_same(deep, parse_case_string(deep_text, "resolved.toml"));
}

TEST(CaseFileResolved, RoundTrip3D)
{
    const CaseConfig a = parse_case_string(bore3d, "bore.toml",
                                           {"fluid.kinematic_viscosity=1.0000000000000002e-6",
                                            "particles.spacing=0.30000000000000004",
                                            "wall.flume.moment_point=[0.1, 0.2, 0.3]"});
    const std::string text = isph::io::resolved_case_toml(a);
    const CaseConfig b = parse_case_string(text, "resolved.toml");
    expect_same(a, b);
    EXPECT_EQ(b.kinematic_viscosity, 1.0000000000000002e-6);
    EXPECT_EQ(b.spacing, 0.1 + 0.2);
    EXPECT_EQ(isph::io::resolved_case_toml(b), text);
    EXPECT_NE(text.find("cfl = 0.2\nmax_dt = 0.0005\n"), std::string::npos) << text;
    EXPECT_EQ(text.find("dt = "), text.find("max_dt = ") + 4) << text; // no fixed dt
}

std::string fnv1a(const std::string& s)
{
    std::uint64_t h = 14695981039346656037ULL;
    for (unsigned char ch : s)
        h = (h ^ ch) * 1099511628211ULL;
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
    return buf;
}

TEST(CaseFile, DefaultSmoothingRatioDependsOnTheDimension)
{
    // 2D 1.2, 3D 1.3 (docs/theory.md, "Kernel"); a given value is kept in either.
    EXPECT_EQ(isph::io::default_smoothing_ratio(2), 1.2);
    EXPECT_EQ(isph::io::default_smoothing_ratio(3), 1.3);
    const std::string two_d = replace(dambreak, "smoothing_ratio = 1.3\n", "");
    EXPECT_EQ(parse_case_string(two_d, "case.toml").smoothing_ratio, 1.2);
    EXPECT_EQ(parse_case_string(dambreak, "case.toml").smoothing_ratio, 1.3);
}

TEST(CaseFileResolved, HashIsStableAndChangesWithValues)
{
    const CaseConfig a = parse_case_string(dambreak, "case.toml");
    const std::string h = isph::io::case_hash(a);
    ASSERT_EQ(h.size(), 16u);
    EXPECT_EQ(h.find_first_not_of("0123456789abcdef"), std::string::npos);
    EXPECT_EQ(h, fnv1a(isph::io::resolved_case_toml(a)));
    // Pinned: a change here means old checkpoints and summaries no longer match. It changes
    // with the scheme's defaults, on purpose: a checkpoint of another scheme must not resume
    // under this one (the energy-consistent scheme's keys, docs/theory.md).
    EXPECT_EQ(h, "99d6bb681e5542e3");
    // A case that says matrix_precision = "double" hashes differently from the default single
    // precision.
    const CaseConfig precise =
        parse_case_string(dambreak, "case.toml", {"ppe.matrix_precision=\"double\""});
    EXPECT_EQ(precise.matrix_precision, "double");
    EXPECT_EQ(isph::io::case_hash(precise), "adc8f8f1bce3f686");
    EXPECT_EQ(isph::io::resolved_case_toml(precise).find("matrix_precision"), std::string::npos);
    EXPECT_EQ(h, isph::io::case_hash(parse_case_string(dambreak, "elsewhere/case.toml")));
    // Spelling a default explicitly does not change the case.
    EXPECT_EQ(h, isph::io::case_hash(
                     parse_case_string(dambreak, "case.toml", {"fluid.smagorinsky_constant=0"})));
    EXPECT_NE(h, isph::io::case_hash(
                     parse_case_string(dambreak, "case.toml", {"boundary.slip_ratio=0.7"})));
    EXPECT_NE(h, isph::io::case_hash(
                     parse_case_string(dambreak, "case.toml", {"wall.block.slip_ratio=0.8"})));
    // A gauge's arrival_depth at its default keeps the hash of the cases written before the
    // key existed (the pinned value above); another value changes it, also for a restart.
    EXPECT_EQ(h, isph::io::case_hash(
                     parse_case_string(dambreak, "case.toml", {"gauge.G1.arrival_depth=0.005"})));
    const CaseConfig deep =
        parse_case_string(dambreak, "case.toml", {"gauge.G1.arrival_depth=0.01"});
    EXPECT_NE(h, isph::io::case_hash(deep));
    EXPECT_NE(isph::io::restart_hash(a), isph::io::restart_hash(deep));
    // ppe.amg_reuse_steps is part of the case (written when not the default) but may change on
    // a restart: it changes the pressure only within the solver tolerance.
    const CaseConfig reuse = parse_case_string(dambreak, "case.toml", {"ppe.amg_reuse_steps=1"});
    EXPECT_EQ(reuse.amg_reuse_steps, 1);
    EXPECT_NE(h, isph::io::case_hash(reuse));
    EXPECT_EQ(isph::io::restart_hash(a), isph::io::restart_hash(reuse));
    // So may ppe.amg_reuse_slack, for the same reason.
    const CaseConfig slack = parse_case_string(dambreak, "case.toml", {"ppe.amg_reuse_slack=0"});
    EXPECT_EQ(slack.amg_reuse_slack, 0);
    EXPECT_NE(h, isph::io::case_hash(slack));
    EXPECT_EQ(isph::io::restart_hash(a), isph::io::restart_hash(slack));
    // So may ppe.amg_spectral_radius_steps: it shapes the preconditioner, not the system.
    const CaseConfig rho =
        parse_case_string(dambreak, "case.toml", {"ppe.amg_spectral_radius_steps=0"});
    EXPECT_EQ(rho.amg_spectral_radius_steps, 0);
    EXPECT_NE(h, isph::io::case_hash(rho));
    EXPECT_EQ(isph::io::restart_hash(a), isph::io::restart_hash(rho));
}

} // namespace
