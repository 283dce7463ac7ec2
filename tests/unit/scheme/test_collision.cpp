// The collision step (docs/theory.md, "Particle collision"): approaching pairs closer than
// collision_distance * dp lose their approach velocity along the line of centres, momentum is
// conserved, separating or distant pairs are untouched, a wall collision is a load on the body
// (its collision part). The wall guard's velocity change is a load too (its guard part).
#include "isph/app/setup.hpp"
#include "isph/io/case_file.hpp"
#include "isph/scheme/isph_scheme.hpp"
#include "scheme_test_support.hpp"

#include <gtest/gtest.h>

using namespace isph;

namespace
{

// A 2D box of still water, 0.2 x 0.1 m at dp = 0.01 m, bed and side walls.
const char* box = R"(
[case]
name = "collision"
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
box = { min = [0.0, 0.0], max = [0.2, 0.3] }
side = "inside"
open_top = true
measure_force = true
)";

/// The collision step is off by default: these tests switch it on at its documented 0.8 dp.
scheme::SchemeParameters<2> collision_parameters(const app::Setup<2>& setup)
{
    auto p = test::basic_parameters<2>(setup, 0.01, 0.013);
    p.collision_distance = 0.8;
    // The scheme these tests check: Wendland C2 at h = 1.3 dp, no gravity.
    p.kernel = sph::KernelType::wendland_c2;
    p.gravity = Vec<2>::Zero();
    return p;
}

struct Fixture
{
    app::Setup<2> setup;
    scheme::IsphScheme<2> scheme;
    Fixture()
        : setup(app::build_setup<2>(io::parse_case_string(box, "collision.toml"))),
          scheme(collision_parameters(setup), setup.bodies)
    {
        for (auto& m : setup.ps.mass)
            m = scheme.particle_mass();
    }
    /// Index of the fluid particle nearest to x.
    Index nearest(const Vec<2>& x) const
    {
        Index best = 0;
        for (Index i = 1; i < setup.ps.n_fluid; ++i)
            if ((setup.ps.position[static_cast<std::size_t>(i)] - x).norm() <
                (setup.ps.position[static_cast<std::size_t>(best)] - x).norm())
                best = i;
        return best;
    }
};

Vec<2> momentum(const particles::ParticleSet<2>& ps)
{
    Vec<2> sum = Vec<2>::Zero();
    for (Index i = 0; i < ps.n_fluid; ++i)
        sum += ps.mass[static_cast<std::size_t>(i)] * ps.velocity[static_cast<std::size_t>(i)];
    return sum;
}

} // namespace

TEST(Collision, LatticeAtRestAndMovingLatticeAreUntouched)
{
    // Every pair of a lattice is dp apart, beyond 0.8 dp: nothing collides, whatever the motion.
    Fixture f;
    auto& ps = f.setup.ps;
    f.scheme.update_neighbors(ps); // sorts the particles: velocities are set after it
    for (Index i = 0; i < ps.n_fluid; ++i)
        ps.velocity[static_cast<std::size_t>(i)] = Vec<2>(0.3 * static_cast<double>(i % 7), -0.5);
    const auto before = ps.velocity;
    f.scheme.collide_particles(ps, 0.001);
    EXPECT_EQ(ps.velocity, before);
}

TEST(Collision, ApproachingPairLosesItsApproachVelocityAndKeepsMomentum)
{
    Fixture f;
    auto& ps = f.setup.ps;
    // Particle b moved from its lattice site to half a spacing from a (no third particle is then
    // within 0.8 dp of either), approaching with relative normal speed 2 m/s and a tangential
    // part that must survive.
    const Index a = f.nearest(Vec<2>(0.105, 0.055)), b = f.nearest(Vec<2>(0.115, 0.055));
    const Vec<2> e(1.0, 0.0), t(0.0, 1.0);
    const Vec<2> centre = ps.position[static_cast<std::size_t>(a)];
    ps.position[static_cast<std::size_t>(b)] = centre + 0.005 * e;
    ps.velocity[static_cast<std::size_t>(a)] = 1.0 * e + 0.4 * t;  // towards b
    ps.velocity[static_cast<std::size_t>(b)] = -1.0 * e - 0.1 * t; // towards a
    const Vec<2> p0 = momentum(ps);
    f.scheme.update_neighbors(ps);
    const Index ia = f.nearest(centre), ib = f.nearest(centre + 0.005 * e); // after the sort
    f.scheme.collide_particles(ps, 0.001);
    const Vec<2> ua = ps.velocity[static_cast<std::size_t>(ia)],
                 ub = ps.velocity[static_cast<std::size_t>(ib)];
    // Perfectly inelastic along e: both end with the mean normal velocity (0), tangential kept.
    EXPECT_NEAR(ua.dot(e), 0.0, 1e-12);
    EXPECT_NEAR(ub.dot(e), 0.0, 1e-12);
    EXPECT_NEAR(ua.dot(t), 0.4, 1e-12);
    EXPECT_NEAR(ub.dot(t), -0.1, 1e-12);
    EXPECT_LT((momentum(ps) - p0).norm(), 1e-15);
    // The same pair moving apart is left alone.
    ps.velocity[static_cast<std::size_t>(ia)] = -1.0 * e;
    ps.velocity[static_cast<std::size_t>(ib)] = 1.0 * e;
    f.scheme.collide_particles(ps, 0.001);
    EXPECT_EQ(ps.velocity[static_cast<std::size_t>(ia)], Vec<2>(-1.0 * e));
    EXPECT_EQ(ps.velocity[static_cast<std::size_t>(ib)], Vec<2>(1.0 * e));
}

TEST(Collision, WallCollisionStopsTheApproachAndLoadsTheWall)
{
    Fixture f;
    auto& ps = f.setup.ps;
    // A bed-row particle pushed to 0.25 dp above the bed surface (0.75 dp from the wall particle
    // below it, inside 0.8 dp) moving down at 1 m/s.
    const Index i = f.nearest(Vec<2>(0.105, 0.005));
    ps.position[static_cast<std::size_t>(i)][1] = 0.0025;
    ps.velocity[static_cast<std::size_t>(i)] = Vec<2>(0.2, -1.0);
    const Vec<2> x = ps.position[static_cast<std::size_t>(i)];
    f.scheme.update_neighbors(ps);
    const Index k = f.nearest(x);
    const Real m = ps.mass[static_cast<std::size_t>(k)];
    f.scheme.collide_particles(ps, 0.001);
    const Vec<2> u = ps.velocity[static_cast<std::size_t>(k)];
    // Only the wall particle straight below is within 0.8 dp (the next ones are 1.25 dp off):
    // the vertical approach is removed, the slip along the bed stays.
    EXPECT_NEAR(u[1], 0.0, 1e-12);
    EXPECT_NEAR(u[0], 0.2, 1e-12);
    // Load on the tank: the impulse m * 1 m/s over dt, downwards (2D: per metre of width), in
    // the collision part alone.
    const auto& load = f.scheme.loads().at(0);
    EXPECT_NEAR(load.collision_force[1], -m * 1.0 / 0.001, 1e-9 * m / 0.001);
    EXPECT_NEAR(load.collision_force[0], 0.0, 1e-9 * m / 0.001);
    EXPECT_EQ(load.pressure_force, Vec<2>::Zero());
    EXPECT_EQ(load.guard_force, Vec<2>::Zero());
    EXPECT_EQ(load.force(), load.collision_force);
    EXPECT_EQ(load.moment_y(), load.collision_moment_y);
    EXPECT_NE(load.collision_moment_y, 0.0);
}

TEST(Collision, WallGuardHoldsAParticleOffTheBedAndLoadsTheWall)
{
    Fixture f;
    auto& ps = f.setup.ps;
    f.scheme.update_neighbors(ps);
    // A bed-row particle (0.5 dp above the bed surface) moving down at 8 m/s would cross the
    // bed in dt = 1 ms; the guard holds it at 0.25 dp and removes its downward velocity. A
    // second one moving up is left alone.
    const Index i = f.nearest(Vec<2>(0.105, 0.005)), other = f.nearest(Vec<2>(0.145, 0.005));
    const std::size_t u = static_cast<std::size_t>(i);
    ps.velocity[u] = Vec<2>(0.3, -8.0);
    ps.velocity[static_cast<std::size_t>(other)] = Vec<2>(0.0, 1.0);
    const Vec<2> before = ps.velocity[u];
    const Real m = ps.mass[u], dt = 0.001;
    f.scheme.move_particles(ps, dt);
    EXPECT_NEAR(ps.position[u][1], 0.25 * 0.01, 1e-15);
    EXPECT_EQ(ps.velocity[u], Vec<2>(0.3, 0.0));
    // The momentum the fluid particle lost, -m du / dt, is the tank's guard load; the particle's
    // move is no momentum exchange. Moment about the tank's centroid (0.1, 0.15) from the wall
    // particle below, (0.105, -0.005): my = r_z F_x - r_x F_z.
    const auto& load = f.scheme.loads().at(0);
    const Vec<2> expected = -m * (ps.velocity[u] - before) / dt;
    EXPECT_NEAR(load.guard_force[0], 0.0, 1e-12 * m / dt);
    EXPECT_NEAR(load.guard_force[1], expected[1], 1e-12 * m * 8.0 / dt);
    EXPECT_LT(load.guard_force[1], 0.0); // pushed down onto the bed
    EXPECT_NEAR(load.guard_moment_y, -(0.105 - 0.1) * expected[1], 1e-12 * m * 8.0 / dt);
    EXPECT_EQ(load.collision_force, Vec<2>::Zero());
    EXPECT_EQ(load.force(), load.guard_force);
    EXPECT_EQ(load.moment_y(), load.guard_moment_y);
}
