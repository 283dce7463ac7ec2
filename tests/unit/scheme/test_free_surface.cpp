// Free-surface detection (IsphScheme::detect_free_surface): the density criterion and the
// position divergence. A chain of particles at half a spacing, the shape of a thin jet, has a
// summation density above rho_0 but a one-dimensional support: the density criterion misses it,
// the position divergence (D = 2 with a full support, 1.15 for the chain) finds it.
#include "isph/app/setup.hpp"
#include "isph/io/case_file.hpp"
#include "isph/scheme/isph_scheme.hpp"
#include "scheme_test_support.hpp"

#include <gtest/gtest.h>

using namespace isph;

namespace
{

// A 0.2 x 0.1 m block on the bed of a tall tank; 13 of its particles are moved into a
// horizontal chain 0.5 m above the bed, far from the block and the walls.
const char* tank = R"(
[case]
name = "free_surface"
dimensions = 2
end_time = 0.01
[particles]
spacing = 0.01
[time]
dt = 0.001
[[fluid_region]]
box = { min = [0.0, 0.0], max = [0.2, 0.1] }
[[wall]]
name = "tank"
box = { min = [0.0, 0.0], max = [0.6, 1.0] }
side = "inside"
)";

struct Chain
{
    std::vector<std::uint8_t> flag; ///< free_surface of the chain's particles, left to right
    double middle_density_ratio = 0;
};

Chain detect(Real divergence_limit)
{
    const Real dp = 0.01;
    auto setup = app::build_setup<2>(io::parse_case_string(tank, "free_surface.toml"));
    auto p = test::basic_parameters<2>(setup, dp, 1.2 * dp);
    p.kernel = sph::KernelType::cubic_spline;
    p.free_surface_divergence = divergence_limit;
    scheme::IsphScheme<2> scheme(p, setup.bodies);
    auto& ps = setup.ps;
    test::set_rest_mass_and_density(ps, scheme, p.rho_0);
    for (int k = 0; k < 13; ++k) // the block's first particles: any 13 of them
        ps.position[static_cast<std::size_t>(k)] = Vec<2>(0.3 + 0.5 * dp * (k - 6), 0.5);
    scheme.update_neighbors(ps); // sorts the fluid: the chain is found again by position
    scheme.compute_density(ps);
    scheme.detect_free_surface(ps);
    Chain c;
    for (int k = 0; k < 13; ++k)
        for (Index i = 0; i < ps.n_fluid; ++i)
            if ((ps.position[static_cast<std::size_t>(i)] - Vec<2>(0.3 + 0.5 * dp * (k - 6), 0.5))
                    .norm() < 1e-12)
            {
                c.flag.push_back(ps.free_surface[static_cast<std::size_t>(i)]);
                if (k == 6)
                    c.middle_density_ratio = ps.density[static_cast<std::size_t>(i)] / p.rho_0;
            }
    return c;
}

} // namespace

TEST(FreeSurface, ThinChainIsFoundByThePositionDivergenceNotByTheDensity)
{
    const Chain density_only = detect(0.0);
    ASSERT_EQ(density_only.flag.size(), 13u);
    // The precondition that makes the test mean something: the chain reads as dense as the
    // bulk (1.14 rho_0 in the middle by the lattice sums of the cubic spline at h = 1.2 dp).
    EXPECT_GT(density_only.middle_density_ratio, 0.95);
    EXPECT_EQ(density_only.flag[6], 0) << "the density criterion alone flags the chain's middle";
    const Chain both = detect(0.75);
    ASSERT_EQ(both.flag.size(), 13u);
    for (std::size_t k = 0; k < both.flag.size(); ++k)
        EXPECT_EQ(both.flag[k], 1) << "chain particle " << k;
}

TEST(FreeSurface, FullSupportIsNotFlaggedByThePositionDivergence)
{
    // The block's interior (a full lattice support, div(r) = 2) stays off the surface with the
    // divergence criterion on; its top row is on it by the density.
    const Real dp = 0.01;
    auto setup = app::build_setup<2>(io::parse_case_string(tank, "free_surface.toml"));
    auto p = test::basic_parameters<2>(setup, dp, 1.2 * dp);
    p.kernel = sph::KernelType::cubic_spline;
    scheme::IsphScheme<2> scheme(p, setup.bodies);
    auto& ps = setup.ps;
    test::set_rest_mass_and_density(ps, scheme, p.rho_0);
    scheme.update_neighbors(ps);
    scheme.compute_density(ps);
    scheme.detect_free_surface(ps);
    int interior_flagged = 0, top_flagged = 0, top = 0;
    for (Index i = 0; i < ps.n_fluid; ++i)
    {
        const Vec<2>& x = ps.position[static_cast<std::size_t>(i)];
        const bool flagged = ps.free_surface[static_cast<std::size_t>(i)] != 0;
        if (x[1] > 0.09)
        {
            ++top;
            top_flagged += flagged ? 1 : 0;
        }
        else if (x[1] < 0.07 && x[0] > 0.03 && x[0] < 0.17)
            interior_flagged += flagged ? 1 : 0;
    }
    EXPECT_EQ(interior_flagged, 0);
    EXPECT_EQ(top_flagged, top);
}
