// Free rigid bodies two-way coupled with the fluid (issue 25): a box of half the water's density
// floats at half its height with the fluid's vertical force equal to its weight; a box of twice
// the water's density sinks and rests on the bed without passing through it; a body on a
// support slides only when the horizontal load exceeds mu (W - F_uplift).
#include "run_helpers.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>

using namespace isph;

namespace
{

// Still water 0.30 m deep in a 0.8 m wide tank; a 0.2 m wide, 0.1 m high box centred at
// x = 0.4 m, its bottom at z = 0.27 m (a draft of 0.03 m, less than the 0.05 m at which it
// floats; at half the water's density a box twice as wide as high floats upright, a square one
// would roll).
const std::string box_case = R"(
[case]
name = "floating_box"
dimensions = 2
end_time = 3.0
[particles]
spacing = 0.01
[time]
cfl = 0.2
max_dt = 0.002
[boundary]
slip_ratio = 1.0
[[fluid_region]]
box = { min = [0.0, 0.0], max = [0.8, 0.3] }
around_obstacles = true
[[wall]]
name = "tank"
box = { min = [0.0, 0.0], max = [0.8, 0.6] }
side = "inside"
open_top = true
[[wall]]
name = "box"
box = { min = [0.30, 0.27], max = [0.50, 0.37] }
side = "outside"
motion = "free"
density = 500.0
[[gauge]]
name = "G"
x = 0.1
[output]
vtk_interval = 0
series_interval = 0.01
)";

/// Mean of the column's values at times in [t0, t1].
double mean_over(const std::vector<double>& t, const std::vector<double>& v, double t0, double t1)
{
    double sum = 0;
    int n = 0;
    for (std::size_t i = 0; i < t.size() && i < v.size(); ++i)
        if (t[i] >= t0 && t[i] <= t1)
        {
            sum += v[i];
            ++n;
        }
    return n > 0 ? sum / n : std::nan("");
}

/// A floating box's mean draft (the far gauge's level minus the box's bottom, its centre less
/// half its height) and mean fluid vertical force over [t0, t1].
struct Floating
{
    double draft = 0, fz = 0, level = 0, z_centre = 0;
};

Floating floating_over(const std::string& out, double half_height, const std::string& fz_column,
                       double t0, double t1)
{
    const auto bodies = physics_test::read_csv(out + "/bodies.csv");
    const auto gauges = physics_test::read_csv(out + "/gauges.csv");
    const auto forces = physics_test::read_csv(out + "/forces.csv");
    Floating f;
    f.z_centre = mean_over(bodies.at("time_s"), bodies.at("box_z_m"), t0, t1);
    f.level = mean_over(gauges.at("time_s"), gauges.at("G_level_m"), t0, t1);
    f.draft = f.level - (f.z_centre - half_height);
    f.fz = mean_over(forces.at("time_s"), forces.at(fz_column), t0, t1);
    return f;
}

} // namespace

TEST(FreeBody, BoxOfHalfTheWaterDensityFloatsAtHalfItsHeight)
{
    const std::string out = physics_test::run_case_text(box_case, "floating_box", {});
    // Over the last 1.5 s (about three heave periods).
    const Floating f = floating_over(out, 0.05, "box_fz_N_per_m", 1.5, 3.0);
    // Archimedes: draft = (rho_body / rho) * height = 0.05 m. Issue 25's tolerance: one particle
    // spacing (0.01 m), the resolution of the free surface and of the wall surface.
    EXPECT_NEAR(f.draft, 0.05, 0.01) << "level " << f.level << " m, box centre " << f.z_centre;
    // The fluid's vertical force on the box balances its weight, 500 * 0.02 * 9.81 = 98.1 N/m,
    // within 2 % (issue 25).
    EXPECT_NEAR(f.fz, 98.1, 0.02 * 98.1);
    const auto bodies = physics_test::read_csv(out + "/bodies.csv");
    // It floats upright: its rotation stays small (a box of this shape is stable in roll).
    const auto& rot = bodies.at("box_rot_y_rad");
    EXPECT_LT(std::abs(rot.back()), 0.05);
    const auto s = physics_test::summary_of(out);
    EXPECT_EQ(s["walls"]["max_fluid_particles_leaked"], 0);
}

TEST(FreeBody, BoxOfTwiceTheWaterDensitySinksAndRestsOnTheBed)
{
    const std::string out = physics_test::run_case_text(
        box_case, "sinking_box", {"wall.box.density=2000", "case.end_time=1.5"});
    const auto bodies = physics_test::read_csv(out + "/bodies.csv");
    const auto& z = bodies.at("box_z_m");
    ASSERT_FALSE(z.empty());
    // Its centre never goes below half its height above the bed (z = 0): the contact with the
    // bed holds it. Tolerance 1 mm: the contact engine's margin and the box's small tilt.
    const double lowest = *std::min_element(z.begin(), z.end());
    EXPECT_GE(lowest, 0.05 - 1e-3);
    // And it got there: at the end it rests on the bed (within 2 mm), at rest.
    EXPECT_NEAR(z.back(), 0.05, 2e-3);
    EXPECT_LT(std::abs(bodies.at("box_vz_m_s").back()), 0.01);
}

TEST(FreeBody, BoxFloatsAtHalfItsHeightIn3D)
{
    // The 3D code path (6 degrees of freedom, the quaternion, the full moment): a 0.2 x 0.2 m
    // box 0.1 m high of 500 kg/m^3 in water 0.30 m deep, released at a draft of 0.03 m, at a
    // coarse dp of 0.02 m (10 x 10 x 5 wall lattice sites across the box).
    const std::string box_3d = R"(
[case]
name = "floating_box_3d"
dimensions = 3
end_time = 1.2
[particles]
spacing = 0.02
[time]
cfl = 0.2
max_dt = 0.004
[boundary]
slip_ratio = 1.0
[[fluid_region]]
box = { min = [0.0, 0.0, 0.0], max = [0.8, 0.6, 0.3] }
around_obstacles = true
[[wall]]
name = "tank"
box = { min = [0.0, 0.0, 0.0], max = [0.8, 0.6, 0.45] }
side = "inside"
open_top = true
[[wall]]
name = "box"
box = { min = [0.3, 0.2, 0.27], max = [0.5, 0.4, 0.37] }
side = "outside"
motion = "free"
density = 500.0
[[gauge]]
name = "G"
x = 0.1
y = 0.3
[output]
vtk_interval = 0
series_interval = 0.01
)";
    const std::string out = physics_test::run_case_text(box_3d, "floating_box_3d", {});
    // Over the last 0.6 s (about two heave periods).
    const Floating f = floating_over(out, 0.05, "box_fz_N", 0.6, 1.2);
    // Archimedes: 0.05 m, within one particle spacing (0.02 m here; issue 25).
    EXPECT_NEAR(f.draft, 0.05, 0.02) << "level " << f.level << " m, box centre " << f.z_centre;
    // Weight 500 * 0.004 * 9.81 = 19.62 N, balanced within 2 %.
    EXPECT_NEAR(f.fz, 19.62, 0.02 * 19.62);
    const auto bodies = physics_test::read_csv(out + "/bodies.csv");
    // Upright: the quaternion stays near the identity (|q_w| = cos(angle / 2) > 0.999: the
    // rotation angle is below 5 degrees), and it does not drift across the tank.
    EXPECT_GT(std::abs(bodies.at("box_qw").back()), 0.999);
    EXPECT_NEAR(bodies.at("box_x_m").back(), 0.4, 0.05);
    EXPECT_NEAR(bodies.at("box_y_m").back(), 0.3, 0.05);
    EXPECT_EQ(physics_test::summary_of(out)["walls"]["max_fluid_particles_leaked"], 0);
}

TEST(FreeBody, SlidesWhenTheLoadExceedsFrictionTimesWeightLessUplift)
{
    // A 0.1 x 0.05 m box of 500 kg/m^3 (W = 24.525 N/m) on the bed, mu = 0.4 (mu W = 9.81 N/m),
    // holds back water 0.04 m deep (hydrostatic push about 7.8 N/m) that a piston starts to
    // push at 0.05 m/s. The quasi-static washout criterion (e.g. Kosa's analyses of the 2011
    // bridge washouts): it slides once F_x > mu (W - F_z), F_x, F_z the fluid's load of the
    // same run. A row per step (series_interval below dt): the row of the step in which the box
    // first moves must have the load above the threshold, and none before it (the load that
    // moves the body is the step's pressure and viscous parts and the guard part of the step
    // before).
    const std::string slide_case = R"(
[case]
name = "pushed_box"
dimensions = 2
end_time = 0.5
[particles]
spacing = 0.005
[time]
cfl = 0.2
max_dt = 0.002
[[fluid_region]]
box = { min = [0.05, 0.0], max = [0.35, 0.04] }
[[wall]]
name = "tank"
box = { min = [0.0, 0.0], max = [0.8, 0.3] }
side = "inside"
open_top = true
[[wall]]
name = "piston"
box = { min = [0.02, 0.0], max = [0.05, 0.2] }
side = "outside"
motion = "prescribed"
motion_law = "constant_velocity"
motion_velocity = [0.05, 0.0]
motion_start = 0.05
[[wall]]
name = "box"
box = { min = [0.35, 0.0], max = [0.45, 0.05] }
side = "outside"
motion = "free"
density = 500.0
friction = 0.4
[output]
vtk_interval = 0
series_interval = 1e-5
)";
    const std::string out = physics_test::run_case_text(slide_case, "pushed_box", {});
    const auto bodies = physics_test::read_csv(out + "/bodies.csv");
    const auto forces = physics_test::read_csv(out + "/forces.csv");
    const auto& x = bodies.at("box_x_m");
    const auto& fx = forces.at("box_fx_N_per_m");
    const auto& fz = forces.at("box_fz_N_per_m");
    const auto& gx = forces.at("box_fx_guard_N_per_m");
    const auto& gz = forces.at("box_fz_guard_N_per_m");
    ASSERT_EQ(x.size(), fx.size());
    const double weight = 500 * 0.005 * 9.81, mu = 0.4;
    // Moved: 1e-10 m, above the contact solver's creep while stuck (1e-12 m/s) and below the
    // slide of a step whose load exceeds the threshold by 0.004 N/m or more.
    std::size_t onset = 0;
    for (std::size_t k = 1; k < x.size() && onset == 0; ++k)
        if (std::abs(x[k] - x[0]) > 1e-10)
            onset = k;
    ASSERT_GT(onset, 1u) << "the box never slid, or moved in the first step";
    const auto excess = [&](std::size_t k)
    {
        const double f_x = fx[k] - gx[k] + gx[k - 1], f_z = fz[k] - gz[k] + gz[k - 1];
        return f_x - mu * (weight - f_z);
    };
    EXPECT_GT(excess(onset), 0) << "moved at t = " << bodies.at("time_s")[onset] << " s";
    double worst_before = -1e300;
    for (std::size_t k = 1; k < onset; ++k)
        worst_before = std::max(worst_before, excess(k));
    EXPECT_LT(worst_before, 0.004) << "the load exceeded mu (W - F_z) before the box moved";
    // And the box was loaded near its threshold before it moved (the test is not of a sudden
    // impact): within a quarter of mu W.
    EXPECT_GT(worst_before, -0.25 * mu * weight);
}
