// The markers' weights are found once per step (IsphScheme::interpolate_markers with u^n) and
// applied again with u* and p: the result must be the one of finding everything again, to the
// bit, for every kind of marker (dry above the water, on the free surface, with the air point
// near it, and wet below).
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
}
