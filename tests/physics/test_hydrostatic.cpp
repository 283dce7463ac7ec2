// Hydrostatic tank, 2D and 3D: settled pressure against p = rho g (H - z), the force on a side
// wall against rho g H^2 / 2 per unit width, no particle inside a wall; and the still lattice as
// a near fixed point of one projection step (the wall condition's hydrostatic consistency).
#include "hydrostatic_tank.hpp"
#include "run_helpers.hpp"

#include "isph/app/setup.hpp"
#include "isph/scheme/isph_scheme.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

using namespace isph;
using namespace physics_test::tank;

namespace
{

const char* tank_3d = R"(
[case]
name = "hydrostatic_3d"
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
box = { min = [0.0, 0.0, 0.0], max = [0.3, 0.12, 0.3] }
[[wall]]
name = "right_wall"
box = { min = [0.3, -0.05, -0.05], max = [0.4, 0.17, 0.5] }
side = "outside"
measure_force = true
[[wall]]
name = "tank"
box = { min = [0.0, 0.0, 0.0], max = [0.3, 0.12, 0.4] }
side = "inside"
open_top = true
[[probe]]
name = "z06"
position = [0.15, 0.06, 0.06]
[[probe]]
name = "z14"
position = [0.15, 0.06, 0.14]
[output]
vtk_interval = 0.0
series_interval = 0.01
)";

/// Issue 2's still-water criterion: 1 % of sqrt(g H).
const double still_speed_bound = 0.01 * std::sqrt(9.81 * 0.3);

/// The still-water set (docs/theory.md, "The still-water set"): the corrected gradient, p = 0 on
/// the surface particles, the collision step, Wendland C2 at h = 1.3 dp. Its lattice at rest is
/// a fixed point of the step; its discrete surface lies dp/2 below the filled height.
const std::vector<std::string> still_water_set{"ppe.pressure_gradient=\"corrected\"",
                                               "ppe.free_surface_condition=\"particle\"",
                                               "ppe.free_surface_divergence=0",
                                               "ppe.relaxation_full_support=true",
                                               "collision.distance=0.8",
                                               "particles.kernel=\"wendland_c2\"",
                                               "particles.smoothing_ratio=1.3"};

/// The hybrid scheme (symmetric gradient in the bulk, corrected at the surface particles, p = 0
/// on them, no collision, Wendland C2 at h = 1.3 dp).
const std::vector<std::string> hybrid_scheme{
    "ppe.pressure_gradient=hybrid",   "ppe.gradient_reference_density=false",
    "ppe.consistent_laplacian=false", "ppe.relaxation_full_support=false",
    "collision.distance=0",           "ppe.free_surface_condition=\"particle\"",
    "ppe.free_surface_divergence=0",  "particles.kernel=\"wendland_c2\"",
    "particles.smoothing_ratio=1.3"};

} // namespace

TEST(Hydrostatic, Tank2DPressureProfileAndWallForce)
{
    const std::string out = physics_test::run_case_text(tank_2d, "hydrostatic_2d");
    expect_still_tank_2d(out);
    // The default scheme's symmetric gradient breaks the lattice up (docs/theory.md, "Kernel"):
    // the water is not still to issue 2's 1 % of sqrt(g H) (0.017 m/s; the still-water set
    // below is). Measured 0.077 m/s at most over 0.6-1.0 s; a bound of twice that catches a
    // relapse to the Wendland kernel's lattice mode (0.13-0.16 m/s at h = 1.3 dp).
    const double vmax = settled_max_speed(out, 0.6);
    RecordProperty("max_speed_settled_m_s", std::to_string(vmax));
    EXPECT_LT(vmax, 0.15);
}

TEST(Hydrostatic, Tank2DAfterARandomDisturbance)
{
    // Issue 24: the same tank started with a random velocity of up to 0.01 m/s per component.
    // Measured: probes within 1 % and the side-wall force 1.1 % low over 0.6-1.0 s; the motion
    // does not decay below the scheme's own noise (0.08-0.10 m/s at most). The bound here is
    // 1.5 % of rho g H (the issue's 1 % is not met by the force, docs/validation.md): it fails a
    // disturbance that the scheme amplifies, as the still-water set does (0.2 m/s, wall force
    // off by several per cent).
    const std::string out = physics_test::run_case_text(tank_2d, "hydrostatic_2d_disturbed",
                                                        {"particles.velocity_jitter=0.01"});
    const double rho = 1000, g = 9.81, depth = 0.3;
    expect_hydrostatic_probes(out, depth, probes_2d, 0.6, 1.0, 0.015);
    const auto forces = physics_test::read_csv(out + "/forces.csv");
    const double fx =
        physics_test::time_mean(forces.at("time_s"), forces.at("right_wall_fx_N_per_m"), 0.6, 1.0);
    const double exact = 0.5 * rho * g * depth * depth;
    std::printf("side wall after the disturbance: %.2f N/m against %.2f N/m (%+.2f %%)\n", fx,
                exact, 100 * (fx - exact) / exact);
    EXPECT_NEAR(fx, exact, 0.015 * exact);
    EXPECT_LT(settled_max_speed(out, 0.6), 0.15);
}

TEST(Hydrostatic, Tank2DStillWaterSetStaysStill)
{
    // Issue 2's criterion with the still-water set: max speed below 1 % of sqrt(g H) after
    // settling; the lattice at rest is a fixed point of that scheme (docs/theory.md). Measured
    // 0.0010 m/s (the corner particles' slow drift). Its surface is the top particle layer's
    // centres, dp/2 below the filled height; issue 2's bound of 2 % of rho g depth.
    const std::string out =
        physics_test::run_case_text(tank_2d, "hydrostatic_2d_still_set", still_water_set);
    expect_hydrostatic_probes(out, 0.3 - 0.5 * 0.01, probes_2d, 0.6, 1.0, 0.02);
    const double vmax = settled_max_speed(out, 0.6);
    RecordProperty("max_speed_settled_m_s", std::to_string(vmax));
    EXPECT_LT(vmax, still_speed_bound);
}

TEST(Hydrostatic, Tank3DPressureProfile)
{
    const std::string out = physics_test::run_case_text(tank_3d, "hydrostatic_3d");
    const double rho = 1000, g = 9.81, depth = 0.3; // the filled depth
    // Issue 24: within 1 % of rho g H (measured -0.3 % over 0.3-0.6 s).
    expect_hydrostatic_probes(out, depth, {{"z06_Pa", 0.06}, {"z14_Pa", 0.14}}, 0.3, 0.6, 0.01);
    // Force on the measured side wall rho g H^2 / 2 times the tank's width (0.12 m) within 1 %
    // (measured -0.8 %).
    const auto forces = physics_test::read_csv(out + "/forces.csv");
    const double fx =
        physics_test::time_mean(forces.at("time_s"), forces.at("right_wall_fx_N"), 0.3, 0.6);
    const double exact = 0.5 * rho * g * depth * depth * 0.12;
    RecordProperty("wall_fx_over_exact", std::to_string(fx / exact));
    std::printf("3D side wall: %.3f N against %.3f N (%+.2f %%)\n", fx, exact,
                100 * (fx - exact) / exact);
    EXPECT_NEAR(fx, exact, 0.01 * exact);
    // Relapse guard, as in 2D: measured 0.22 m/s at most (the 3D lattice breaks up faster).
    EXPECT_LT(settled_max_speed(out, 0.3), 0.4);
    std::ifstream in(out + "/summary.json");
    const auto summary = nlohmann::json::parse(in);
    EXPECT_EQ(summary["walls"]["max_fluid_particles_inside"].get<long>(), 0);
}

TEST(Hydrostatic, Tank3DStillWaterSetStaysStill)
{
    // Issue 2's criterion in 3D with the still-water set (measured 0.0004 m/s).
    const std::string out =
        physics_test::run_case_text(tank_3d, "hydrostatic_3d_still_set", still_water_set);
    expect_hydrostatic_probes(out, 0.3 - 0.5 * 0.015, {{"z06_Pa", 0.06}, {"z14_Pa", 0.14}}, 0.3,
                              0.6, 0.02);
    EXPECT_LT(settled_max_speed(out, 0.3), still_speed_bound);
}

TEST(Hydrostatic, LatticeAtRestIsNearlyAFixedPointOfOneStep)
{
    // One projection step from the initial lattice at rest (no particle moved): with the
    // linear-consistent marker weights and the flux form of the wall rows (docs/theory.md) the
    // PPE must return the hydrostatic pressure, walls included, and the corrector must cancel
    // gravity, also in the first rows above the bed and next to the side walls. Before these two
    // changes the same step gave 1.55 x the hydrostatic pressure at the bed and an upward
    // acceleration of 5.5 m/s^2 in the bulk: rest was no fixed point of the scheme.
    const char* tank = R"(
[case]
name = "still_lattice"
dimensions = 2
end_time = 0.002
[fluid]
gravity = [0.0, -9.81]
[particles]
spacing = 0.01
[time]
dt = 0.002
[ppe]
relaxation = 0.05
[[fluid_region]]
box = { min = [0.0, 0.0], max = [0.6, 0.3] }
[[wall]]
name = "tank"
box = { min = [0.0, 0.0], max = [0.6, 0.5] }
side = "inside"
open_top = true
slip_ratio = 1.0
)";
    const auto config = io::parse_case_string(tank, "still_lattice.toml");
    auto setup = app::build_setup<2>(config);
    scheme::SchemeParameters<2> p;
    p.gravity = Vec<2>(0.0, -9.81);
    p.dp = 0.01;
    p.kernel = sph::KernelType::cubic_spline; // the case defaults: cubic spline, h = 1.2 dp
    p.h = 0.012;
    p.alpha_relax = 0.05;
    p.relaxation_full_support_only = false;
    p.alpha_relax = 0.05;
    p.relaxation_reference_dt = 0.002;
    p.solver.tolerance = 1e-10;
    p.domain_lo = setup.domain_lo;
    p.domain_hi = setup.domain_hi;
    scheme::IsphScheme<2> scheme(p, setup.bodies);
    auto& ps = setup.ps;
    for (Index i = 0; i < ps.size(); ++i)
    {
        ps.mass[static_cast<std::size_t>(i)] = scheme.particle_mass();
        ps.density[static_cast<std::size_t>(i)] = p.rho_0;
    }
    const Real dt = 0.002;
    scheme.update_neighbors(ps);
    scheme.compute_density(ps);
    scheme.detect_free_surface(ps);
    scheme.interpolate_markers(ps, false);
    scheme.predict_velocity(ps, dt);
    scheme.interpolate_markers(ps, true);
    scheme.assemble_ppe(ps, dt);
    ASSERT_TRUE(scheme.solve_ppe(ps).converged);
    scheme.correct_velocity(ps, dt);
    const double rho_g = 1000 * 9.81, surface = 0.3; // the physical surface, H
    double worst_acc = 0, worst_fluid_p = 0, worst_wall_p = 0;
    for (Index i = 0; i < ps.size(); ++i)
    {
        const auto ui = static_cast<std::size_t>(i);
        const Vec<2>& x = ps.position[ui];
        // Below the top four rows (the surface rows' truncated support is the free surface's
        // business, not the wall's).
        if (x[1] > surface - 0.035)
            continue;
        const double error = std::abs(ps.pressure[ui] - rho_g * (surface - x[1]));
        if (i < ps.n_fluid)
        {
            worst_acc = std::max(worst_acc, ps.velocity[ui].norm() / dt);
            worst_fluid_p = std::max(worst_fluid_p, error);
        }
        else if (ps.marker_support[ui - static_cast<std::size_t>(ps.n_fluid)] >= 0.1)
            worst_wall_p = std::max(worst_wall_p, error);
    }
    std::printf("still lattice, one step: max |a| = %.4f m/s^2 (fluid, below the top 4 rows), "
                "max |p - rho g (H - z)| = %.1f Pa (fluid), %.1f Pa (wet walls)\n",
                worst_acc, worst_fluid_p, worst_wall_p);
    // Measured 0.086 m/s^2 (0.9 % of g), 8.8 Pa (fluid) and 8.9 Pa (walls) against the filled
    // depth: no wall-specific error. Bounds: 2 % of g for the acceleration (the residual the
    // surface rows leave in the PPE; 5.5 m/s^2 without the flux form of the wall rows); 1 % of
    // rho g H (29 Pa) for the pressure, fluid and walls alike.
    EXPECT_LT(worst_acc, 0.02 * 9.81);
    EXPECT_LT(worst_fluid_p, 0.01 * rho_g * 0.3);
    EXPECT_LT(worst_wall_p, 0.01 * rho_g * 0.3);
}

TEST(Hydrostatic, Tank2DHybridGradientKeepsItsLatticeMode)
{
    // The hybrid scheme with Wendland C2 at h = 1.3 dp (hybrid_scheme) stays selectable; this
    // records why the default kernel is the cubic spline at h = 1.2 dp (docs/theory.md,
    // "Kernel"): the symmetric form's pairwise repulsion ~ p makes Wendland's square lattice
    // dynamically unstable (alternate rows sliding along x, growing at ~30/s at the bed); the
    // settled maximum is 0.2-0.33 m/s, 12-19 times issue 2's bound. Bound 0.40 m/s: a blow-up
    // fails it, the saturated level does not.
    const std::string out =
        physics_test::run_case_text(tank_2d, "hydrostatic_2d_hybrid", hybrid_scheme);
    expect_hydrostatic_probes(out, 0.3 - 0.5 * 0.01, probes_2d, 0.6, 1.0, 0.02);
    const double vmax = settled_max_speed(out, 0.6);
    RecordProperty("max_speed_settled_m_s", std::to_string(vmax));
    EXPECT_LT(vmax, 0.40);
    EXPECT_GT(vmax, still_speed_bound) << "the hybrid form's lattice mode is gone: revisit the "
                                          "defaults and docs/theory.md";
}
