// The scheme's own defaults (scheme::SchemeParameters, used by code that builds a scheme
// without a case) are the defaults a case file gets: a case with no optional key, mapped by
// app::parameters_of, gives the default SchemeParameters in every field a case key sets.
#include "isph/app/case_to_scheme.hpp"
#include "isph/app/setup.hpp"
#include "isph/io/case_file.hpp"

#include <gtest/gtest.h>

#include <string>

using namespace isph;

namespace
{

std::string minimal_case(int dims)
{
    const std::string box = dims == 2 ? "min = [0.0, 0.0], max = [0.2, 0.1]"
                                      : "min = [0.0, 0.0, 0.0], max = [0.2, 0.1, 0.1]";
    const std::string tank = dims == 2 ? "min = [0.0, 0.0], max = [0.4, 0.3]"
                                       : "min = [0.0, 0.0, 0.0], max = [0.4, 0.2, 0.3]";
    return "[case]\nname = \"defaults\"\ndimensions = " + std::to_string(dims) +
           "\nend_time = 0.1\n[particles]\nspacing = 0.02\n[time]\ncfl = 0.2\n"
           "[[fluid_region]]\nbox = { " +
           box + " }\n[[wall]]\nname = \"tank\"\nbox = { " + tank + " }\nside = \"inside\"\n";
}

template <int Dim> void expect_case_defaults_are_the_scheme_defaults()
{
    const auto config = io::parse_case_string(minimal_case(Dim), "defaults.toml");
    const auto setup = app::build_setup<Dim>(config);
    const auto p = app::parameters_of<Dim>(config, setup);
    const scheme::SchemeParameters<Dim> d;
    EXPECT_EQ(p.rho_0, d.rho_0);
    EXPECT_EQ(p.nu, d.nu);
    EXPECT_EQ(p.smagorinsky_constant, d.smagorinsky_constant);
    EXPECT_EQ(p.kernel, d.kernel);
    EXPECT_EQ(p.alpha_relax, d.alpha_relax);
    EXPECT_EQ(p.clamp_negative_pressure, d.clamp_negative_pressure);
    EXPECT_EQ(p.wall_free_surface, d.wall_free_surface);
    EXPECT_EQ(p.gradient_rho_0, d.gradient_rho_0);
    EXPECT_EQ(p.consistent_laplacian, d.consistent_laplacian);
    EXPECT_EQ(p.relaxation_full_support_only, d.relaxation_full_support_only);
    EXPECT_EQ(p.free_surface_threshold, d.free_surface_threshold);
    EXPECT_EQ(p.free_surface_divergence, d.free_surface_divergence);
    EXPECT_EQ(p.physical_free_surface, d.physical_free_surface);
    EXPECT_EQ(p.free_surface_offset, d.free_surface_offset);
    EXPECT_EQ(p.wall_min_distance, d.wall_min_distance);
    EXPECT_EQ(p.pressure_gradient, d.pressure_gradient);
    EXPECT_EQ(p.collision_distance, d.collision_distance);
    EXPECT_EQ(p.surface_force, d.surface_force);
    EXPECT_EQ(p.shifting, d.shifting);
    EXPECT_EQ(p.shifting_coefficient, d.shifting_coefficient);
    EXPECT_EQ(p.shifting_max, d.shifting_max);
    EXPECT_EQ(p.solver.method, d.solver.method);
    EXPECT_EQ(p.solver.preconditioner, d.solver.preconditioner);
    EXPECT_EQ(p.solver.tolerance, d.solver.tolerance);
    EXPECT_EQ(p.solver.max_iterations, d.solver.max_iterations);
    EXPECT_EQ(p.amg_reuse_steps, d.amg_reuse_steps);
    EXPECT_EQ(p.amg_reuse_slack, d.amg_reuse_slack);
    EXPECT_EQ(p.single_precision_matrix, d.single_precision_matrix);
}

} // namespace

TEST(CaseToScheme, CaseDefaultsAreTheSchemeDefaults2D)
{
    expect_case_defaults_are_the_scheme_defaults<2>();
}

TEST(CaseToScheme, CaseDefaultsAreTheSchemeDefaults3D)
{
    expect_case_defaults_are_the_scheme_defaults<3>();
    // The default smoothing ratio of SchemeParameters (h / dp) is the 3D case default.
    const auto config = io::parse_case_string(minimal_case(3), "defaults.toml");
    const scheme::SchemeParameters<3> d;
    EXPECT_DOUBLE_EQ(config.smoothing_ratio, d.h / d.dp);
}
