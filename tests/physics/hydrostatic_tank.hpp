// The 2D hydrostatic tank of tests/physics/test_hydrostatic.cpp and its checks, shared with the
// PETSc backend's tests (tests/petsc/): still water 0.3 m deep in a 0.6 m tank, probes in the
// column and on the right wall, the right wall's force.
#pragma once

#include "run_helpers.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

namespace isph::physics_test::tank
{

inline const char* tank_2d = R"(
[case]
name = "hydrostatic_2d"
dimensions = 2
end_time = 1.0
[fluid]
density = 1000.0
kinematic_viscosity = 1.0e-6
gravity = [0.0, -9.81]
[particles]
spacing = 0.01
[time]
cfl = 0.2
max_dt = 0.002
[ppe]
relaxation = 0.05
[boundary]
slip_ratio = 1.0
[[fluid_region]]
box = { min = [0.0, 0.0], max = [0.6, 0.3] }
[[wall]]
name = "right_wall"
box = { min = [0.6, -0.05], max = [0.7, 0.5] }
side = "outside"
measure_force = true
[[wall]]
name = "tank"
box = { min = [0.0, 0.0], max = [0.6, 0.5] }
side = "inside"
open_top = true
[[probe]]
name = "z03"
position = [0.3, 0.03]
[[probe]]
name = "z09"
position = [0.3, 0.09]
[[probe]]
name = "z15"
position = [0.3, 0.15]
[[probe]]
name = "z21"
position = [0.3, 0.21]
[[probe]]
name = "w03"
position = [0.6, 0.03]
wall = "right_wall"
[[probe]]
name = "w15"
position = [0.6, 0.15]
wall = "right_wall"
[output]
vtk_interval = 0.5
series_interval = 0.005
)";

/// Settled probe pressures (mean over [t0, t1]) against rho g (depth - z), within `bound` of
/// rho g depth.
inline void
expect_hydrostatic_probes(const std::string& out, double depth,
                          const std::vector<std::pair<std::string, double>>& probe_heights,
                          double t0, double t1, double bound)
{
    const auto probes = physics_test::read_csv(out + "/probes.csv");
    const auto& t = probes.at("time_s");
    const double rho = 1000, g = 9.81;
    for (const auto& [name, z] : probe_heights)
    {
        const double p = physics_test::time_mean(t, probes.at(name), t0, t1);
        std::printf("%s: %.1f Pa against %.1f Pa (%+.2f %% of rho g H)\n", name.c_str(), p,
                    rho * g * (depth - z), 100 * (p - rho * g * (depth - z)) / (rho * g * depth));
        EXPECT_NEAR(p, rho * g * (depth - z), bound * rho * g * depth) << name;
    }
}

/// Largest max_speed_m_s of series.csv at or after t0.
inline double settled_max_speed(const std::string& out, double t0)
{
    const auto series = physics_test::read_csv(out + "/series.csv");
    double vmax = 0;
    for (std::size_t k = 0; k < series.at("time_s").size(); ++k)
        if (series.at("time_s")[k] >= t0)
            vmax = std::max(vmax, series.at("max_speed_m_s")[k]);
    return vmax;
}

inline const std::vector<std::pair<std::string, double>> probes_2d{
    {"z03_Pa", 0.03}, {"z09_Pa", 0.09}, {"z15_Pa", 0.15}, {"z21_Pa", 0.21}};

/// The 2D tank's settled state with the default scheme: probes and side-wall force against the
/// filled depth H = 0.3 m itself (the free-surface condition sits on the physical surface).
inline void expect_still_tank_2d(const std::string& out)
{
    const double rho = 1000, g = 9.81, depth = 0.3;
    // Issue 24: within 1 % of rho g H over the lower 80 % of the column (measured: within 0.1 %,
    // settled over 0.6-1.0 s; the start-up transient of a lattice start decays within ~0.3 s,
    // about two gravity-wave periods of the tank's first mode).
    expect_hydrostatic_probes(out, depth, probes_2d, 0.6, 1.0, 0.01);
    // The same on the side wall's surface (wall probes, the pressure the surface force method
    // integrates): within 1 % of rho g H.
    expect_hydrostatic_probes(out, depth, {{"w03_Pa", 0.03}, {"w15_Pa", 0.15}}, 0.6, 1.0, 0.01);
    // Force on the right wall: rho g H^2 / 2 per metre of width within 1 % (issue 24).
    const auto forces = physics_test::read_csv(out + "/forces.csv");
    const double fx =
        physics_test::time_mean(forces.at("time_s"), forces.at("right_wall_fx_N_per_m"), 0.6, 1.0);
    const double exact = 0.5 * rho * g * depth * depth;
    std::printf("side wall: %.2f N/m against %.2f N/m (%+.2f %%)\n", fx, exact,
                100 * (fx - exact) / exact);
    EXPECT_NEAR(fx, exact, 0.01 * exact);
    std::ifstream in(out + "/summary.json");
    const auto summary = nlohmann::json::parse(in);
    EXPECT_EQ(summary["walls"]["max_fluid_particles_inside"].get<long>(), 0);
    EXPECT_EQ(summary["particles"]["removed_out_of_domain"].get<long>(), 0);
    // Mass is conserved exactly: no particle is created or removed.
    EXPECT_EQ(summary["mass"]["relative_change"].get<double>(), 0.0);
}

} // namespace isph::physics_test::tank
