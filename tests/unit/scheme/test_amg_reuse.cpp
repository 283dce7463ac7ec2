// The AMG hierarchy's reuse across steps (linsolve::ReusingAmgSolver, through IsphScheme): when a
// kept hierarchy is rebuilt (ppe.amg_reuse_steps, ppe.amg_reuse_slack; docs/linsolve.md).
#include "isph/app/setup.hpp"
#include "isph/io/case_file.hpp"
#include "isph/scheme/isph_scheme.hpp"
#include "scheme_test_support.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <vector>

using namespace isph;

namespace
{

// A 0.4 m x 0.6 m column released in a 1.2 m tank: 600 fluid particles and their wet walls,
// enough unknowns (above AmgOptions::max_coarse) for a hierarchy of several levels (one level
// is never kept).
const char* collapse = R"(
[case]
name = "reuse"
dimensions = 2
end_time = 0.1
[particles]
spacing = 0.02
[time]
dt = 0.002
[[fluid_region]]
box = { min = [0.0, 0.0], max = [0.4, 0.6] }
[[wall]]
name = "tank"
box = { min = [0.0, 0.0], max = [1.2, 0.8] }
side = "inside"
open_top = true
)";

struct Solve
{
    int iterations;
    bool fresh;
};

/// The PPE solves of `steps` steps of the collapse with the given reuse settings.
std::vector<Solve> solves(int reuse_steps, int reuse_slack, int steps)
{
    const auto config = io::parse_case_string(collapse, "reuse.toml");
    auto setup = app::build_setup<2>(config);
    auto p = test::basic_parameters<2>(setup, 0.02, 0.026);
    p.gravity = Vec<2>(0.0, -9.81);
    p.solver.preconditioner = "amg";
    p.amg_reuse_steps = reuse_steps;
    p.amg_reuse_slack = reuse_slack;
    // The rule is tested on a sequence whose iteration counts vary enough to take the slack:
    // the corrected gradient with the Dirichlet p = 0 on the surface particles gives that in
    // 48 ms of this collapse; the default scheme's counts stay flat there.
    p.pressure_gradient = scheme::SchemeParameters<2>::PressureGradient::corrected;
    p.physical_free_surface = false;
    p.free_surface_divergence = 0;
    p.collision_distance = 0.8;
    // The sequence the rule is tested on: Wendland C2, alpha 0.01, no density relaxation next
    // to the free surface.
    p.kernel = sph::KernelType::wendland_c2;
    p.alpha_relax = 0.01;
    p.relaxation_full_support_only = true;
    // Prolongators smoothed with rho's Gershgorin bound: with the Arnoldi estimate (the default)
    // a refreshed hierarchy keeps its fresh iteration count through this sequence, and the slack
    // would never be taken.
    p.solver.amg_spectral_radius_steps = 0;
    scheme::IsphScheme<2> scheme(p, setup.bodies);
    auto& ps = setup.ps;
    for (auto& m : ps.mass)
        m = scheme.particle_mass();
    std::vector<Solve> out;
    Real t = 0;
    for (int s = 0; s < steps; ++s)
    {
        const auto report = scheme.step(ps, t, 0.002);
        t += 0.002;
        EXPECT_TRUE(report.solver.converged) << "step " << s;
        out.push_back({report.solver.iterations, report.solver.preconditioner_fresh});
    }
    return out;
}

/// Checks the rule on a sequence of solves, solve by solve, from the iteration counts alone:
/// the first builds; after it, solve k builds afresh exactly when the hierarchy has served
/// reuse_steps solves or solve k - 1 took more than `slack` iterations above the solve that
/// built it. (The rule's other two causes, a tenth of the unknowns new and a kept hierarchy
/// that fails to converge, do not occur in the first 48 ms of this collapse: a build they caused
/// would show here as a solve built against the prediction.) Returns the number of builds.
int check_rule(const std::vector<Solve>& s, int reuse_steps, int slack)
{
    EXPECT_TRUE(s.front().fresh);
    int builds = 0, age = 0, fresh_iterations = 0;
    for (std::size_t k = 0; k < s.size(); ++k)
    {
        if (k > 0)
        {
            const bool expected =
                age >= reuse_steps || s[k - 1].iterations > fresh_iterations + slack;
            EXPECT_EQ(s[k].fresh, expected)
                << "solve " << k << ": age " << age << ", previous solve " << s[k - 1].iterations
                << " iterations against " << fresh_iterations << " + slack " << slack;
        }
        if (s[k].fresh)
        {
            ++builds;
            age = 0;
            fresh_iterations = s[k].iterations;
        }
        ++age;
    }
    return builds;
}

TEST(SchemeAmgReuse, HierarchyIsKeptWithinItsAgeAndSlackAndRebuiltBeyond)
{
    constexpr int steps = 24;
    // A slack no solve reaches: only the age decides (no wave of new unknowns in 48 ms of the
    // collapse), so exactly every 4th solve builds.
    const auto by_age = solves(4, 1000, steps);
    EXPECT_EQ(check_rule(by_age, 4, 1000), steps / 4);
    for (std::size_t k = 0; k < by_age.size(); ++k)
        EXPECT_EQ(by_age[k].fresh, k % 4 == 0) << "solve " << k;
    // No slack: any solve above the fresh count rebuilds. The collapse must take such a solve at
    // least once (measured: 7 builds against the age's 6), else this run would not exercise the
    // slack at all.
    const auto strict = solves(4, 0, steps);
    const int strict_builds = check_rule(strict, 4, 0);
    EXPECT_GT(strict_builds, steps / 4);
    std::printf("amg reuse: %d builds in %d solves by age, %d with no slack\n", steps / 4, steps,
                strict_builds);
    // amg_reuse_steps = 1 builds at every solve.
    const auto every = solves(1, 4, 6);
    EXPECT_EQ(check_rule(every, 1, 4), 6);
}

} // namespace
