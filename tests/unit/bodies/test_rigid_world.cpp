// RigidWorld (Bullet): free motion in vacuum, friction on an incline and under a push with
// uplift, a drop onto the bed, a stopper's capacity, the support reaction and bit-identical
// restart.
#include "isph/bodies/rigid_world.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using isph::Real;
using isph::bodies::Mat3;
using isph::bodies::Quaternion;
using isph::bodies::RigidBodySpec;
using isph::bodies::RigidState;
using isph::bodies::RigidWorld;
using isph::bodies::SupportSpec;
using isph::bodies::Vec3;

namespace
{
constexpr Real g = 9.81;
constexpr Real deg = std::numbers::pi / 180;

/// A box of full sides `size` centred at `centre`, rotated by `rotation` (world), mass m. Planar:
/// the caller's slab convention, y in [-0.5, 0.5] (size.y() is then ignored).
RigidBodySpec box(bool planar, const Vec3& centre, Vec3 size, Real m, Real friction,
                  const Quaternion& rotation = Quaternion::Identity())
{
    if (planar)
        size.y() = 1;
    RigidBodySpec s;
    s.name = "box";
    s.mass = m;
    s.centre_of_mass = centre;
    s.friction = friction;
    const Mat3 r = rotation.toRotationMatrix();
    const Vec3 sq = size.cwiseProduct(size);
    const Vec3 d(sq.y() + sq.z(), sq.x() + sq.z(), sq.x() + sq.y());
    s.inertia = r * (m / 12 * d).asDiagonal() * r.transpose();
    for (int c = 0; c < 8; ++c)
    {
        const Vec3 corner(c & 1 ? 0.5 : -0.5, c & 2 ? 0.5 : -0.5, c & 4 ? 0.5 : -0.5);
        s.hull.push_back(centre + r * corner.cwiseProduct(size));
    }
    return s;
}

SupportSpec support(const Vec3& centre, const Vec3& half, Real friction, Real capacity = 0)
{
    SupportSpec s;
    s.name = "support";
    s.centre = centre;
    s.half_extent = half;
    s.friction = friction;
    s.capacity = capacity;
    return s;
}

/// World angular momentum about the centre of mass: R I0 R^T omega, I0 the inertia at set-up.
Vec3 angular_momentum(const Mat3& inertia0, const RigidState& s)
{
    const Mat3 r = s.orientation.toRotationMatrix();
    return r * inertia0 * r.transpose() * s.angular_velocity;
}

/// The lowest z of a body's hull (set-up points moved by the state).
Real lowest(const RigidBodySpec& spec, const RigidState& s)
{
    Real z = 1e30;
    for (const Vec3& p : spec.hull)
        z = std::min(z, (s.centre_of_mass + s.orientation * (p - spec.centre_of_mass)).z());
    return z;
}

/// A block 0.1 m long, 0.05 m high (3D: 0.1 m wide) resting on a horizontal support whose top is
/// z = 0, under gravity `gravity`; returns the block's x displacement after `t` s.
Real slide(bool planar, const Vec3& gravity, Real mu, Real t, const Vec3& load = Vec3::Zero(),
           int* fallbacks = nullptr)
{
    RigidWorld w(planar, gravity);
    const RigidBodySpec b = box(planar, Vec3(0, 0, 0.025), Vec3(0.1, 0.1, 0.05), 2.0, 1.0);
    w.add_body(b);
    w.add_support(0, support(Vec3(0, 0, -0.05), Vec3(1.0, 0.5, 0.05), mu));
    w.set_load(0, load, Vec3::Zero());
    const Real dt = 1e-3;
    const int n = static_cast<int>(std::lround(t / dt));
    for (int i = 0; i < n; ++i)
        w.advance(dt, 5);
    if (fallbacks)
        *fallbacks = w.solver_fallbacks();
    return w.state(0).centre_of_mass.x();
}
} // namespace

// Free motion: Bullet's semi-implicit Euler integrates a zero force exactly (v unchanged), so
// linear momentum is exact. The rotation uses the implicit gyroscopic term (one Newton step of
// backward Euler in the body frame per sub-step), whose error in L is O(h |omega|) over the run
// and dissipative: with h = 1e-4 s and |omega| = 3.7 rad/s over 1 s of a tumbling box, the
// measured drift is 6.4e-5 of |L|; 5e-4 allows for other set-ups of the same order. The inertia is
// given rotated (not diagonal) to exercise the principal-axes frame.
TEST(RigidWorld, VacuumConservesMomentum3D)
{
    RigidWorld w(false, Vec3::Zero());
    const Quaternion rot(Eigen::AngleAxis<Real>(0.4, Vec3(1, 2, 3).normalized()));
    const RigidBodySpec b = box(false, Vec3(0.1, 0.2, 0.3), Vec3(0.3, 0.2, 0.1), 1.5, 0.5, rot);
    w.add_body(b);
    RigidState s0 = w.state(0);
    EXPECT_EQ(s0.orientation.coeffs(), Quaternion::Identity().coeffs());
    EXPECT_EQ(s0.centre_of_mass, b.centre_of_mass);
    s0.velocity = Vec3(0.1, -0.2, 0.3);
    s0.angular_velocity = Vec3(1, 2, 3);
    w.set_state(0, s0);
    const Vec3 l0 = angular_momentum(b.inertia, s0);
    Real drift = 0;
    for (int i = 0; i < 1000; ++i)
    {
        w.advance(1e-3, 10);
        drift = std::max(drift, (angular_momentum(b.inertia, w.state(0)) - l0).norm() / l0.norm());
    }
    const RigidState s = w.state(0);
    EXPECT_EQ(s.velocity, s0.velocity);
    EXPECT_NEAR((s.centre_of_mass - b.centre_of_mass - s0.velocity).norm(), 0, 1e-12);
    EXPECT_LT(drift, 5e-4);
    RecordProperty("angular_momentum_drift", std::to_string(drift));
    std::printf("3D vacuum: max relative drift of L over 1 s: %.3e\n", drift);
    EXPECT_EQ(w.solver_fallbacks(), 0);
}

// Planar: the rotation is about y alone, a principal axis, so there is no gyroscopic term and
// omega_y, like the velocity, is kept exactly.
TEST(RigidWorld, VacuumConservesMomentumPlanar)
{
    RigidWorld w(true, Vec3::Zero());
    w.add_body(box(true, Vec3(0.5, 0, 0.2), Vec3(0.1, 1, 0.05), 5, 0.5));
    RigidState s0 = w.state(0);
    s0.velocity = Vec3(0.3, 0, -0.1);
    s0.angular_velocity = Vec3(0, 2.5, 0);
    w.set_state(0, s0);
    for (int i = 0; i < 200; ++i)
        w.advance(1e-3, 5);
    const RigidState s = w.state(0);
    EXPECT_EQ(s.velocity, s0.velocity);
    EXPECT_EQ(s.angular_velocity, s0.angular_velocity);
    // The rotation angle is omega t (rounding only).
    const Eigen::AngleAxis<Real> aa(s.orientation);
    EXPECT_NEAR(aa.angle() * aa.axis().y(), 0.5, 1e-12);
}

// Incline (gravity tilted by theta over a horizontal support), mu = 0.5. Sticking (tan 20° <
// mu): the contact holds the block exactly (the LCP's friction is a hard bound), so 1e-4 m over
// 1 s only allows for the position correction of the first sub-steps. Sliding (35°): with the
// exact LCP the friction is mu N from the first sub-step; x = a h^2 n(n+1)/2 under semi-implicit
// Euler differs from a t^2/2 by 1/n = 4e-4 at n = 2500 sub-steps (the measured error): 1 %
// leaves margin for the contact's settling.
class RigidWorldIncline : public ::testing::TestWithParam<bool>
{
};

TEST_P(RigidWorldIncline, SticksBelowAndSlidesAboveFrictionAngle)
{
    const bool planar = GetParam();
    const Real mu = 0.5;
    for (Real theta_deg : {20.0, 35.0})
    {
        const Real th = theta_deg * deg;
        const Vec3 gravity(g * std::sin(th), 0, -g * std::cos(th));
        int fallbacks = -1;
        if (std::tan(th) < mu)
        {
            const Real x = slide(planar, gravity, mu, 1.0, Vec3::Zero(), &fallbacks);
            EXPECT_LT(std::abs(x), 1e-4) << theta_deg;
            std::printf("%s incline %.0f deg: displacement over 1 s %.3e m\n", planar ? "2D" : "3D",
                        theta_deg, x);
        }
        else
        {
            const Real t = 0.5;
            const Real x = slide(planar, gravity, mu, t, Vec3::Zero(), &fallbacks);
            const Real a = 2 * x / (t * t);
            const Real a_exact = g * (std::sin(th) - mu * std::cos(th));
            EXPECT_NEAR(a / a_exact, 1, 0.01) << theta_deg;
            std::printf("%s incline %.0f deg: a = %.6f, exact %.6f (error %.2e)\n",
                        planar ? "2D" : "3D", theta_deg, a, a_exact, a / a_exact - 1);
        }
        EXPECT_EQ(fallbacks, 0);
    }
}

INSTANTIATE_TEST_SUITE_P(RigidWorld, RigidWorldIncline, ::testing::Values(true, false));

// A push Fx against friction with an uplift Fz: the block moves when Fx > mu (W - Fz). At 3 %
// below, the exact LCP holds it (1e-4 m over 0.5 s as above); at 3 % above it accelerates at
// (Fx - mu (W - Fz)) / m, 0.124 m/s^2, 15 mm in 0.5 s: more than half that is asked (the bound
// is tested, not the rate).
TEST(RigidWorld, PushWithUpliftMovesOnlyAboveFriction)
{
    for (bool planar : {true, false})
    {
        const Real m = 2.0, mu = 0.6, w_ = m * g, fz = 0.3 * w_;
        const Real limit = mu * (w_ - fz);
        const Real stick = slide(planar, Vec3(0, 0, -g), mu, 0.5, Vec3(0.97 * limit, 0, fz));
        const Real go = slide(planar, Vec3(0, 0, -g), mu, 0.5, Vec3(1.03 * limit, 0, fz));
        const Real expected = 0.5 * (0.03 * limit / m) * 0.25;
        EXPECT_LT(std::abs(stick), 1e-4) << planar;
        EXPECT_GT(go, 0.5 * expected) << planar;
        std::printf("%s push: 0.97 limit moves %.3e m, 1.03 limit %.4e m (free slide %.4e)\n",
                    planar ? "2D" : "3D", stick, go, expected);
    }
}

// A box dropped 0.05 m onto the bed (1 m/s at impact): with h = 1e-4 s it overlaps the bed by at
// most v h = 1e-4 m in the sub-step of impact before the contact exists (the polyhedral contact
// needs an overlap), and the position correction then removes it; restitution 0, so it stays.
// 2e-4 m bounds the overlap during the fall and the gap at rest.
TEST(RigidWorld, DropOntoBedComesToRest)
{
    RigidWorld w(false, Vec3(0, 0, -g));
    const Real bed = 0.1;
    const RigidBodySpec b =
        box(false, Vec3(0.2, 0, bed + 0.05 + 0.03), Vec3(0.1, 0.08, 0.06), 0.8, 0.5);
    w.add_body(b);
    w.add_bed(bed);
    Real deepest = 1e30;
    for (int i = 0; i < 500; ++i)
    {
        w.advance(1e-3, 10);
        deepest = std::min(deepest, lowest(b, w.state(0)) - bed);
    }
    const RigidState s = w.state(0);
    const Real gap = lowest(b, s) - bed;
    EXPECT_GT(deepest, -2e-4);
    EXPECT_LT(std::abs(gap), 2e-4);
    EXPECT_LT(s.velocity.norm(), 1e-3);
    std::printf("drop: deepest overlap %.3e m, gap at rest %.3e m, speed %.2e m/s\n", -deepest, gap,
                s.velocity.norm());
    EXPECT_EQ(w.solver_fallbacks(), 0);
}

// A stopper (capacity 60 N/m) beside a frictionless bearing: a 40 N/m push is held by the
// stopper alone (its normal force is the push, within the 0.5 % of the reaction test), a 90 N/m
// push breaks it within the first sub-steps and the block then moves freely.
TEST(RigidWorld, StopperHoldsBelowCapacityAndBreaksAbove)
{
    for (Real push : {40.0, 90.0})
    {
        RigidWorld w(true, Vec3(0, 0, -g));
        w.add_body(box(true, Vec3(0, 0, 0.025), Vec3(0.1, 1, 0.05), 2, 0.5));
        w.add_support(0, support(Vec3(0, 0, -0.05), Vec3(1, 0.5, 0.05), 0.0));
        w.add_support(0, support(Vec3(0.06, 0, 0.02), Vec3(0.01, 0.5, 0.02), 0.0, 60));
        w.set_load(0, Vec3(push, 0, 0), Vec3::Zero());
        for (int i = 0; i < 200; ++i)
            w.advance(1e-3, 5);
        const auto& c = w.supports(0);
        const Real x = w.state(0).centre_of_mass.x();
        if (push < 60)
        {
            EXPECT_FALSE(c[1].broken);
            EXPECT_TRUE(c[1].touching);
            EXPECT_LT(std::abs(x), 1e-4);
            EXPECT_NEAR(c[1].normal_force.x(), -push, 0.005 * push);
        }
        else
        {
            EXPECT_TRUE(c[1].broken);
            EXPECT_FALSE(c[1].touching);
            EXPECT_GT(x, 0.1); // about push / m t^2 / 2 = 0.9 m
        }
        std::printf("stopper push %.0f: broken %d, x %.4e m, stopper force %.4f N\n", push,
                    int(c[1].broken), x, c[1].normal_force.x());
    }
}

// A block resting on one support: the mean normal force over an advance is its weight (the
// exact LCP balances gravity in every sub-step once the contact has settled), to 0.5 %.
TEST(RigidWorld, RestingReactionIsTheWeight)
{
    for (bool planar : {true, false})
    {
        RigidWorld w(planar, Vec3(0, 0, -g));
        const Real m = 3.0;
        w.add_body(box(planar, Vec3(0.3, 0, 0.025), Vec3(0.1, 0.1, 0.05), m, 0.5));
        w.add_support(0, support(Vec3(0.3, 0, -0.05), Vec3(0.2, 0.2, 0.05), 0.5));
        for (int i = 0; i < 50; ++i)
            w.advance(1e-3, 5);
        const auto& c = w.supports(0)[0];
        EXPECT_TRUE(c.touching);
        EXPECT_FALSE(c.broken);
        EXPECT_NEAR(c.normal_force.z() / (m * g), 1, 0.005) << planar;
        EXPECT_LT(c.tangential_force.norm(), 1e-6 * m * g) << planar;
        std::printf("%s reaction: N / W - 1 = %.3e, |T| = %.2e N\n", planar ? "2D" : "3D",
                    c.normal_force.z() / (m * g) - 1, c.tangential_force.norm());
        EXPECT_EQ(w.solver_fallbacks(), 0);
    }
}

// A block resting on a support under a horizontal load below mu W and a moment below the
// tipping moment W b / 2 stays put, 2D and 3D: the moment must not make it creep (an applied
// torque Bullet's friction rows do not see would slide it at h M r / I).
TEST(RigidWorld, RestingUnderAMomentDoesNotCreep)
{
    for (bool planar : {true, false})
    {
        RigidWorld w(planar, Vec3(0, 0, -g));
        const Real m = 2.5, mu = 0.4;
        w.add_body(box(planar, Vec3(0.4, 0, 0.025), Vec3(0.1, 0.1, 0.05), m, mu));
        w.add_support(0, support(Vec3(0.4, 0, -0.05), Vec3(0.2, 0.2, 0.05), mu));
        // 0.9 mu W horizontally and a quarter of the tipping moment m g 0.05, for 1 s.
        for (int i = 0; i < 500; ++i)
        {
            w.set_load(0, Vec3(0.9 * mu * m * g, 0, 0), Vec3(0, -0.25 * m * g * 0.05, 0));
            w.advance(2e-3, 20);
        }
        const RigidState s = w.state(0);
        // The contact solver's creep while stuck is 1e-12 m/s (its regularisation).
        EXPECT_LT(std::abs(s.centre_of_mass.x() - 0.4), 1e-9) << planar;
        EXPECT_LT(std::abs(s.centre_of_mass.z() - 0.025), 1e-9) << planar;
        EXPECT_EQ(w.solver_fallbacks(), 0);
    }
}

// A container wall (add_wall) stops a block pushed along the bed into it, 2D and 3D: the block
// ends against the wall's face, not through it.
TEST(RigidWorld, AContainerWallStopsABlock)
{
    for (bool planar : {true, false})
    {
        RigidWorld w(planar, Vec3(0, 0, -g));
        const Real m = 2.0, mu = 0.3;
        w.add_body(box(planar, Vec3(0.3, 0, 0.025), Vec3(0.1, 0.1, 0.05), m, mu));
        w.add_bed(0.0);
        w.add_wall(Vec3(0.55, 0, 0.25), Vec3(0.05, 0.5, 0.25)); // its face at x = 0.5
        Real furthest = 0;
        for (int i = 0; i < 500; ++i)
        {
            w.set_load(0, Vec3(2 * mu * m * g, 0, 0), Vec3::Zero());
            w.advance(2e-3, 20);
            furthest = std::max(furthest, w.state(0).centre_of_mass.x());
        }
        // The block's front face (x + 0.05) at the wall's face (0.5) within the contact's
        // overlap at impact (v h: under 1e-4 m here).
        EXPECT_NEAR(w.state(0).centre_of_mass.x(), 0.45, 1e-4) << planar;
        EXPECT_LT(furthest, 0.45 + 1e-4) << planar;
        // Against the wall and the bed at once Dantzig's pivoting fails on some sub-steps and
        // the solve falls back to Bullet's iterative one (docs/bodies.md); reported, not held.
        std::printf("%s block against a wall: %d of 10000 sub-steps fell back\n",
                    planar ? "2D" : "3D", w.solver_fallbacks());
    }
}

// Restart: world B, built from the same specs and given A's state and broken flags after N/2
// advances, reproduces A's remaining advances bit for bit (a fresh Bullet world per advance:
// nothing else carries over). The block is rotated (its inertia is not diagonal), slides under a
// load and a moment on one support, with a second support it breaks on.
TEST(RigidWorld, RestartIsBitIdentical)
{
    const Quaternion rot(Eigen::AngleAxis<Real>(0.5, Vec3::UnitZ()));
    auto build = [&](RigidWorld& w)
    {
        w.add_body(box(false, Vec3(0, 0, 0.025), Vec3(0.1, 0.06, 0.05), 2, 0.5, rot));
        w.add_support(0, support(Vec3(0, 0, -0.05), Vec3(1, 1, 0.05), 0.4));
        w.add_support(0, support(Vec3(0.07, 0, 0.02), Vec3(0.01, 0.2, 0.02), 0.3, 3));
        w.add_bed(-0.2);
        w.set_load(0, Vec3(12, 1, 2), Vec3(0, 0, 0.05));
    };
    RigidWorld a(false, Vec3(0, 0, -g));
    build(a);
    const int n = 60;
    RigidState half;
    std::vector<bool> broken;
    for (int i = 0; i < n; ++i)
    {
        if (i == n / 2)
        {
            half = a.state(0);
            for (const auto& c : a.supports(0))
                broken.push_back(c.broken);
        }
        a.advance(2e-3, 4);
    }
    RigidWorld b(false, Vec3(0, 0, -g));
    build(b);
    b.set_state(0, half);
    b.set_broken(0, broken);
    for (int i = n / 2; i < n; ++i)
        b.advance(2e-3, 4);
    const RigidState sa = a.state(0), sb = b.state(0);
    EXPECT_EQ(sa.centre_of_mass, sb.centre_of_mass);
    EXPECT_EQ(sa.orientation.coeffs(), sb.orientation.coeffs());
    EXPECT_EQ(sa.velocity, sb.velocity);
    EXPECT_EQ(sa.angular_velocity, sb.angular_velocity);
    for (std::size_t k = 0; k < 2; ++k)
    {
        EXPECT_EQ(a.supports(0)[k].broken, b.supports(0)[k].broken);
        EXPECT_EQ(a.supports(0)[k].normal_force, b.supports(0)[k].normal_force);
        EXPECT_EQ(a.supports(0)[k].tangential_force, b.supports(0)[k].tangential_force);
    }
    // The run did something: the block slid and the stopper broke.
    EXPECT_GT(sa.velocity.norm(), 0.01);
    EXPECT_TRUE(a.supports(0)[1].broken);
    std::printf("restart: x = %.6f m, stopper broken %d\n", sa.centre_of_mass.x(),
                int(a.supports(0)[1].broken));
}
