// Prescribed wall motion laws: displacement, velocity and acceleration against their closed
// forms, and velocity as the derivative of displacement (central differences).
#include "isph/bodies/motion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

using isph::Real;
using Motion = isph::bodies::PrescribedMotion<2>;
using V = isph::Vec<2>;

namespace
{
constexpr Real never = std::numeric_limits<Real>::infinity();

/// Central difference of d at t with step e: matches velocity_at to O(e^2) where d is smooth.
V derivative(const Motion& m, Real t, Real e)
{
    return (m.displacement(t + e) - m.displacement(t - e)) / (2 * e);
}
} // namespace

TEST(PrescribedMotion, ConstantVelocityWithinItsWindow)
{
    Motion m;
    m.velocity = V(0, 1.5);
    m.start_time = 0.1;
    m.end_time = 0.5;
    EXPECT_EQ(m.displacement(0.0), V::Zero());
    EXPECT_EQ(m.velocity_at(0.05), V::Zero());
    EXPECT_NEAR(m.displacement(0.3)[1], 0.3, 1e-15);
    EXPECT_EQ(m.velocity_at(0.3), V(0, 1.5));
    EXPECT_NEAR(m.displacement(0.9)[1], 0.6, 1e-15); // at rest where the law left it
    EXPECT_EQ(m.velocity_at(0.9), V::Zero());
    EXPECT_EQ(m.acceleration_at(0.3), V::Zero());
}

TEST(PrescribedMotion, TableIsPiecewiseLinear)
{
    Motion m;
    m.law = Motion::Law::table;
    m.times = {0.0, 0.2, 0.6};
    m.displacements = {V(0, 0), V(0, 0.1), V(0.2, 0.1)};
    m.start_time = 0.0;
    m.end_time = 0.6;
    EXPECT_NEAR(m.displacement(0.1)[1], 0.05, 1e-15);
    EXPECT_NEAR(m.displacement(0.4)[0], 0.1, 1e-15);
    EXPECT_EQ(m.displacement(1.0), V(0.2, 0.1));
    EXPECT_NEAR(m.velocity_at(0.1)[1], 0.5, 1e-13);
    EXPECT_NEAR(m.velocity_at(0.2)[0], 0.5, 1e-13); // at a row: the next segment's slope
    EXPECT_EQ(m.velocity_at(0.7), V::Zero());
    for (Real t : {0.05, 0.15, 0.3, 0.55})
        EXPECT_NEAR((derivative(m, t, 1e-6) - m.velocity_at(t)).norm(), 0, 1e-8) << t;
}

TEST(PrescribedMotion, SinusoidStartsAtRestPositionAndIsSmooth)
{
    Motion m;
    m.law = Motion::Law::sinusoid;
    m.amplitude = V(0.05, 0);
    m.period = 2.0;
    m.phase = 0.3;
    m.start_time = 0.5;
    m.end_time = never;
    EXPECT_EQ(m.displacement(0.5), V::Zero());
    const Real w = std::numbers::pi; // 2 pi / period
    const Real t = 1.2;
    EXPECT_NEAR(m.displacement(t)[0], 0.05 * (std::sin(w * 0.7 + 0.3) - std::sin(0.3)), 1e-15);
    EXPECT_NEAR(m.velocity_at(t)[0], 0.05 * w * std::cos(w * 0.7 + 0.3), 1e-15);
    EXPECT_NEAR(m.acceleration_at(t)[0], -0.05 * w * w * std::sin(w * 0.7 + 0.3), 1e-15);
    // Central differences: error ~ e^2 |d'''| / 6 ~ 1e-12 at e = 1e-5.
    EXPECT_NEAR((derivative(m, t, 1e-5) - m.velocity_at(t)).norm(), 0, 1e-9);
}
