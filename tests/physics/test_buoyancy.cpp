// Issue 3, "proof that the force is right": the founding paper's inverted-trapezoid girder fully
// submerged in still water must feel its buoyancy rho g V upwards (within 2 %) and no net
// horizontal force (within 1 % of rho g V), in 2D and in 3D. The force is the one written to
// forces.csv, as in the flume runs: the surface integral -sum p n A over the girder's exact
// surface ([measure] force_method = "surface", the default; docs/theory.md, "Fluid force on a
// body") plus the other parts. SubmergedBoxPairForce2D tests the pair-sum method ("pairs").
// Measured with the default scheme: 2D girder -0.4 %, 2D box +0.01 %, 3D girder +0.24 %, 3D
// box +0.16 % (docs/validation.md).

#include "run_helpers.hpp"

#include <gtest/gtest.h>

#include <string>

using namespace isph;

namespace
{

// Girder section (x-z): deck 0.20 m wide at z = 0.16, bottom 0.12 m wide at z = 0.10, 0.06 m
// high, as in examples/nakao2011 (there 0.05 m above the bed); area (0.20 + 0.12) / 2 * 0.06.
constexpr double girder_area = 0.0096; // m^2

// The water is given as regions around the girder (a fluid region may not overlap a wall).
const char* girder_2d = R"(
[case]
name = "buoyancy_2d"
dimensions = 2
end_time = 1.0
[fluid]
gravity = [0.0, -9.81]
[particles]
spacing = 0.01
[time]
cfl = 0.2
max_dt = 0.002
[boundary]
slip_ratio = 1.0
[[fluid_region]]
box = { min = [0.0, 0.0], max = [0.4, 0.1] }
[[fluid_region]]
box = { min = [0.0, 0.16], max = [0.4, 0.3] }
[[fluid_region]]
polygon = [[0.0, 0.1], [0.14, 0.1], [0.1, 0.16], [0.0, 0.16]]
[[fluid_region]]
polygon = [[0.26, 0.1], [0.4, 0.1], [0.4, 0.16], [0.3, 0.16]]
[[wall]]
name = "tank"
box = { min = [0.0, 0.0], max = [0.4, 0.45] }
side = "inside"
open_top = true
[[wall]]
name = "girder"
polygon = [[0.1, 0.16], [0.3, 0.16], [0.26, 0.1], [0.14, 0.1]]
side = "outside"
measure_force = true
[output]
vtk_interval = 0.0
series_interval = 0.005
)";

// 3D: the same section extruded over 0.15 m of a 0.24 m wide tank (gaps of 0.045 m = 3 dp at
// both sides, so that the water closes around the ends as around the section).
const char* girder_3d = R"(
[case]
name = "buoyancy_3d"
dimensions = 3
end_time = 0.6
[fluid]
gravity = [0.0, 0.0, -9.81]
[particles]
spacing = 0.015
[time]
cfl = 0.2
max_dt = 0.004
[boundary]
slip_ratio = 1.0
[[fluid_region]]
box = { min = [0.0, 0.0, 0.0], max = [0.4, 0.24, 0.1] }
[[fluid_region]]
box = { min = [0.0, 0.0, 0.16], max = [0.4, 0.24, 0.3] }
[[fluid_region]]
box = { min = [0.0, 0.0, 0.1], max = [0.4, 0.045, 0.16] }
[[fluid_region]]
box = { min = [0.0, 0.195, 0.1], max = [0.4, 0.24, 0.16] }
[[fluid_region]]
polygon = [[0.0, 0.1], [0.14, 0.1], [0.1, 0.16], [0.0, 0.16]]
extrude = { axis = "y", from = 0.045, to = 0.195 }
[[fluid_region]]
polygon = [[0.26, 0.1], [0.4, 0.1], [0.4, 0.16], [0.3, 0.16]]
extrude = { axis = "y", from = 0.045, to = 0.195 }
[[wall]]
name = "tank"
box = { min = [0.0, 0.0, 0.0], max = [0.4, 0.24, 0.45] }
side = "inside"
open_top = true
[[wall]]
name = "girder"
polygon = [[0.1, 0.16], [0.3, 0.16], [0.26, 0.1], [0.14, 0.1]]
extrude = { axis = "y", from = 0.045, to = 0.195 }
side = "outside"
measure_force = true
[output]
vtk_interval = 0.0
series_interval = 0.01
)";

// A rectangular box in the girder's place (0.2 x 0.06 m, 90-degree corners): the part of the
// proof isph passes today (see the header for the girder).
const char* box_2d = R"(
[case]
name = "buoyancy_box_2d"
dimensions = 2
end_time = 1.0
[fluid]
gravity = [0.0, -9.81]
[particles]
spacing = 0.01
[time]
cfl = 0.2
max_dt = 0.002
[boundary]
slip_ratio = 1.0
[[fluid_region]]
box = { min = [0.0, 0.0], max = [0.4, 0.1] }
[[fluid_region]]
box = { min = [0.0, 0.16], max = [0.4, 0.3] }
[[fluid_region]]
box = { min = [0.0, 0.1], max = [0.1, 0.16] }
[[fluid_region]]
box = { min = [0.3, 0.1], max = [0.4, 0.16] }
[[wall]]
name = "tank"
box = { min = [0.0, 0.0], max = [0.4, 0.45] }
side = "inside"
open_top = true
[[wall]]
name = "girder"
box = { min = [0.1, 0.1], max = [0.3, 0.16] }
side = "outside"
measure_force = true
[output]
vtk_interval = 0.0
series_interval = 0.005
)";

const char* box_3d = R"(
[case]
name = "buoyancy_box_3d"
dimensions = 3
end_time = 0.6
[fluid]
gravity = [0.0, 0.0, -9.81]
[particles]
spacing = 0.015
[time]
cfl = 0.2
max_dt = 0.004
[boundary]
slip_ratio = 1.0
[[fluid_region]]
box = { min = [0.0, 0.0, 0.0], max = [0.42, 0.24, 0.105] }
[[fluid_region]]
box = { min = [0.0, 0.0, 0.165], max = [0.42, 0.24, 0.3] }
[[fluid_region]]
box = { min = [0.0, 0.0, 0.105], max = [0.105, 0.24, 0.165] }
[[fluid_region]]
box = { min = [0.315, 0.0, 0.105], max = [0.42, 0.24, 0.165] }
[[fluid_region]]
box = { min = [0.105, 0.0, 0.105], max = [0.315, 0.045, 0.165] }
[[fluid_region]]
box = { min = [0.105, 0.195, 0.105], max = [0.315, 0.24, 0.165] }
[[wall]]
name = "tank"
box = { min = [0.0, 0.0, 0.0], max = [0.42, 0.24, 0.45] }
side = "inside"
open_top = true
[[wall]]
name = "girder"
box = { min = [0.105, 0.045, 0.105], max = [0.315, 0.195, 0.165] }
side = "outside"
measure_force = true
[output]
vtk_interval = 0.0
series_interval = 0.01
)";

struct Settled
{
    double fx = 0, fz = 0;
};

Settled settled_force(const std::string& out, const std::string& unit, double t0, double t1)
{
    const auto f = physics_test::read_csv(out + "/forces.csv");
    const auto& t = f.at("time_s");
    return {physics_test::time_mean(t, f.at("girder_fx_" + unit), t0, t1),
            physics_test::time_mean(t, f.at("girder_fz_" + unit), t0, t1)};
}

} // namespace

TEST(Buoyancy, SubmergedGirder2D)
{
    const std::string out = physics_test::run_case_text(girder_2d, "buoyancy_2d");
    // Settled: the last 0.4 s, as for the still tank (docs/validation.md).
    const Settled f = settled_force(out, "N_per_m", 0.6, 1.0);
    const double buoyancy = 1000 * 9.81 * girder_area; // N per metre of width
    RecordProperty("fz_over_rho_g_V", std::to_string(f.fz / buoyancy));
    RecordProperty("fx_over_rho_g_V", std::to_string(f.fx / buoyancy));
    // Issue 3: vertical force rho g V within 2 %, horizontal within 1 % of rho g V.
    // Measured: 93.82 against 94.18 N/m (-0.4 %), F_x -0.07 N/m.
    EXPECT_NEAR(f.fz, buoyancy, 0.02 * buoyancy);
    EXPECT_NEAR(f.fx, 0.0, 0.01 * buoyancy);
}

TEST(Buoyancy, SubmergedGirder3D)
{
    const std::string out = physics_test::run_case_text(girder_3d, "buoyancy_3d");
    const Settled f = settled_force(out, "N", 0.3, 0.6);
    const double buoyancy = 1000 * 9.81 * girder_area * 0.15; // N
    RecordProperty("fz_over_rho_g_V", std::to_string(f.fz / buoyancy));
    RecordProperty("fx_over_rho_g_V", std::to_string(f.fx / buoyancy));
    EXPECT_NEAR(f.fz, buoyancy, 0.02 * buoyancy);
    EXPECT_NEAR(f.fx, 0.0, 0.01 * buoyancy);
}

TEST(Buoyancy, SubmergedBox2D)
{
    const std::string out = physics_test::run_case_text(box_2d, "buoyancy_box_2d");
    const Settled f = settled_force(out, "N_per_m", 0.6, 1.0);
    const double buoyancy = 1000 * 9.81 * 0.2 * 0.06; // N per metre of width
    RecordProperty("fz_over_rho_g_V", std::to_string(f.fz / buoyancy));
    // Issue 3's bounds: vertical rho g V within 2 %, horizontal within 1 % of rho g V.
    // Measured: 117.73 against 117.72 N/m (+0.01 %), F_x -0.03 N/m.
    EXPECT_NEAR(f.fz, buoyancy, 0.02 * buoyancy);
    EXPECT_NEAR(f.fx, 0.0, 0.01 * buoyancy);
}

TEST(Buoyancy, SubmergedBoxPairForce2D)
{
    // The pair-sum force (the fluid-wall momentum exchange of the symmetric gradient): measured
    // +0.06 % here; on the 3D girder's slanted faces it reads +5 % (docs/theory.md, "Fluid
    // force on a body"), which is why the surface integral stays the default.
    const std::string out = physics_test::run_case_text(box_2d, "buoyancy_box_pairs_2d",
                                                        {"measure.force_method=\"pairs\""});
    const Settled f = settled_force(out, "N_per_m", 0.6, 1.0);
    const double buoyancy = 1000 * 9.81 * 0.2 * 0.06; // N per metre of width
    EXPECT_NEAR(f.fz, buoyancy, 0.02 * buoyancy);
    EXPECT_NEAR(f.fx, 0.0, 0.01 * buoyancy);
}

TEST(Buoyancy, SubmergedBox3D)
{
    const std::string out = physics_test::run_case_text(box_3d, "buoyancy_box_3d");
    const Settled f = settled_force(out, "N", 0.3, 0.6);
    const double buoyancy = 1000 * 9.81 * 0.21 * 0.15 * 0.06; // N
    RecordProperty("fz_over_rho_g_V", std::to_string(f.fz / buoyancy));
    EXPECT_NEAR(f.fz, buoyancy, 0.02 * buoyancy);
    EXPECT_NEAR(f.fx, 0.0, 0.01 * buoyancy);
}
