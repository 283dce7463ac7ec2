// The markers' weights are found once per step (IsphScheme::interpolate_markers with u^n) and
// applied again with u* and p: the result must be the one of finding everything again, to the
// bit, for every kind of marker (dry above the water, on the free surface, with the air point
// near it, and wet below; the test counts each kind).
#include "isph/app/setup.hpp"
#include "isph/io/case_file.hpp"
#include "isph/scheme/isph_scheme.hpp"
#include "scheme_test_support.hpp"

#include <gtest/gtest.h>

using namespace isph;

namespace
{

// A tank 0.6 m wide and 0.4 m high, water 0.25 m deep: its walls hold markers of every kind.
const char* half_tank = R"(
[case]
name = "marker_reuse"
dimensions = 2
end_time = 0.01
[particles]
spacing = 0.01
[time]
dt = 0.001
[[fluid_region]]
box = { min = [0.0, 0.0], max = [0.6, 0.25] }
[[wall]]
name = "tank"
box = { min = [0.0, 0.0], max = [0.6, 0.4] }
side = "inside"
)";

} // namespace

TEST(MarkerReuse, KeptWeightsGiveTheMarkersOfAFreshInterpolation)
{
    const auto config = io::parse_case_string(half_tank, "marker_reuse.toml");
    auto setup = app::build_setup<2>(config);
    auto p = test::basic_parameters<2>(setup, 0.01, 0.013);
    // On a still lattice the band of markers with an air share above 0.02 and a density above
    // the default 0.95 rho_0 holds no marker (counted below); a lower threshold widens it, so that
    // all four kinds of marker occur.
    p.free_surface_threshold = 0.8;
    scheme::IsphScheme<2> scheme(p, setup.bodies);
    auto& ps = setup.ps;
    const auto us = [](Index i) { return static_cast<std::size_t>(i); };
    for (Index i = 0; i < ps.size(); ++i)
    {
        ps.mass[us(i)] = scheme.particle_mass();
        // A hydrostatic pressure and a shear flow, so that p and u* vary over each support.
        const Vec<2>& x = ps.position[us(i)];
        ps.pressure[us(i)] = i < ps.n_fluid ? 1000.0 * 9.81 * (0.25 - x.y()) : 0.0;
        ps.velocity[us(i)] = i < ps.n_fluid ? Vec<2>(0.5 * x.y(), 0.1 * x.x()) : Vec<2>::Zero();
    }
    const double dt = 0.001;
    scheme.update_neighbors(ps);
    scheme.compute_density(ps);
    scheme.detect_free_surface(ps);
    scheme.interpolate_markers(ps, false);
    scheme.predict_velocity(ps, dt);
    scheme.interpolate_markers(ps, true); // the kept weights
    const auto kept_pressure = ps.marker_pressure;
    const auto kept_velocity = ps.marker_velocity;
    const auto kept_known = scheme.wall_known();
    std::vector<Vec<2>> kept_wall_u(ps.velocity_star.begin() + ps.n_fluid, ps.velocity_star.end());
    scheme.interpolate_markers(ps, true); // the pressure replaced some weights: found afresh
    Index known = 0, wet = 0;
    for (Index k = 0; k < ps.n_wall; ++k)
    {
        ASSERT_EQ(ps.marker_pressure[us(k)], kept_pressure[us(k)]) << "marker " << k;
        ASSERT_EQ(ps.marker_velocity[us(k)], kept_velocity[us(k)]) << "marker " << k;
        ASSERT_EQ(ps.velocity_star[us(ps.n_fluid + k)], kept_wall_u[us(k)]) << "marker " << k;
        ASSERT_EQ(scheme.wall_known()[us(k)], kept_known[us(k)]) << "marker " << k;
        known += kept_known[us(k)];
        wet += kept_pressure[us(k)] > 0 ? 1 : 0;
    }
    // Both kinds are there: markers with p = 0 given (dry, free surface) and wet ones.
    EXPECT_GT(known, 100);
    EXPECT_GT(wet, 100);
    // And the markers whose pressure weights differ from their velocity weights, those the
    // second call had to weigh afresh: wet (fluid share >= marker_min_support), not on the free
    // surface by density, with an air share above marker_air_min_share. Counted by brute force
    // over all particles, not through the scheme's lists.
    Index air = 0, surface = 0;
    for (Index k = 0; k < ps.n_wall; ++k)
    {
        double fluid_share = 0, share = 0, density = 0;
        for (Index j = 0; j < ps.size(); ++j)
        {
            const double w = scheme.kernel().value((ps.position[us(j)] - ps.marker[us(k)]).norm());
            const double v = ps.mass[us(j)] / ps.density[us(j)];
            share += v * w;
            fluid_share += j < ps.n_fluid ? v * w : 0.0;
            density += ps.mass[us(j)] * w;
        }
        if (fluid_share < p.marker_min_support)
            continue;
        if (density < p.free_surface_threshold * p.rho_0)
            ++surface;
        else if (1.0 - share > p.marker_air_min_share)
            ++air;
    }
    EXPECT_GT(surface, 0);
    EXPECT_GT(air, 0);
}
