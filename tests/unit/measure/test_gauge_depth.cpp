// The gauges' water depth (level above the bed) and their arrival by depth (measure::
// gauge_depth, measure::DepthArrival) on hand-built particle sets: a still column's depth, the
// interpolation between samples, and a bore whose physical depth profile is the same at two
// spacings arriving at the same time, where the front rule's arrival depends on the spacing.
#include "isph/measure/gauges.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

using namespace isph;

namespace
{

constexpr Real nan_value = std::numeric_limits<Real>::quiet_NaN();

/// Columns of width dp over [x_lo, x_hi): column c (centre x_c) holds round(depth(x_c) / dp)
/// particles at z = bed + (k + 1/2) dp, each of volume dp^2 (mass rho dp^2, density rho).
template <class Profile>
particles::ParticleSet<2> water(Real dp, Real x_lo, Real x_hi, Real bed, Profile depth)
{
    std::vector<Vec<2>> points;
    for (int c = 0; x_lo + (c + 0.5) * dp < x_hi; ++c)
    {
        const Real x = x_lo + (c + 0.5) * dp;
        const long layers = std::lround(std::max<Real>(0, depth(x)) / dp);
        for (long k = 0; k < layers; ++k)
            points.emplace_back(x, bed + (static_cast<Real>(k) + 0.5) * dp);
    }
    particles::ParticleSet<2> ps;
    ps.resize(static_cast<Index>(points.size()), 0);
    for (std::size_t i = 0; i < points.size(); ++i)
    {
        ps.position[i] = points[i];
        ps.density[i] = 1000;
        ps.mass[i] = 1000 * dp * dp;
    }
    return ps;
}

/// gauge_level at x for sets of spacing dp, h = 1.3 dp (Wendland C2), scanning [z_lo, z_hi].
class Gauge
{
public:
    explicit Gauge(Real dp)
        : dp_(dp), kernel_(sph::KernelType::wendland_c2, 1.3 * dp),
          grid_(Vec<2>(-0.1, -0.1), Vec<2>(0.9, 0.5), kernel_.support())
    {
    }
    Real level(const particles::ParticleSet<2>& ps, Real x, Real z_lo, Real z_hi)
    {
        grid_.bin(std::span<const Vec<2>>(ps.position.data(), ps.position.size()));
        return measure::gauge_level<2>(ps, grid_, kernel_, x, 0, z_lo, z_hi, dp_);
    }

private:
    Real dp_;
    sph::Kernel<2> kernel_;
    neighbors::CellGrid<2> grid_;
};

} // namespace

TEST(GaugeDepth, StillColumnAboveARaisedBed)
{
    // 8 cm of water on a bed at z = 0.03 m, at dp = 0.01 m. The colour's 1/2 crossing lies
    // within 0.01 dp of the top of the lattice (0.005 dp below it, found with a scan step of
    // 1e-6 m), and the level is the highest scan point (step dp/4) at or below the crossing:
    // the depth is 0.08 m within [-dp/4 - 0.01 dp, +0.01 dp].
    const Real dp = 0.01, bed = 0.03;
    const auto ps = water(dp, 0.0, 0.4, bed, [](Real) { return 0.08; });
    Gauge gauge(dp);
    const Real level = gauge.level(ps, 0.2, -0.0137, 0.4137); // scan grid off the surface
    const Real depth = measure::gauge_depth(level, bed);
    EXPECT_LE(depth, 0.08 + 0.01 * dp);
    EXPECT_GE(depth, 0.08 - 0.26 * dp);
    // Dry: depth 0; no bed (the line in a solid): NaN; a level below the bed: 0.
    EXPECT_EQ(measure::gauge_depth(nan_value, bed), 0.0);
    EXPECT_TRUE(std::isnan(measure::gauge_depth(0.1, nan_value)));
    EXPECT_EQ(measure::gauge_depth(0.02, bed), 0.0);
    EXPECT_TRUE(std::isnan(gauge.level(ps, 0.6, -0.0137, 0.4137))); // beyond the water
}

TEST(GaugeDepth, ArrivalInterpolatesBetweenSamples)
{
    measure::DepthArrival a;
    a.sample(0.0, 0.0, 0.005);
    a.sample(0.1, 0.002, 0.005);
    EXPECT_TRUE(std::isnan(a.arrival_time));
    a.sample(0.2, 0.008, 0.005); // 0.005 is half-way from 0.002 to 0.008
    EXPECT_DOUBLE_EQ(a.arrival_time, 0.15);
    a.sample(0.3, 0.0, 0.005); // later samples change nothing
    a.sample(0.4, 0.1, 0.005);
    EXPECT_DOUBLE_EQ(a.arrival_time, 0.15);

    // A first sample already at the threshold is the arrival; a dry one (depth 0) before it
    // is interpolated from; a sample without a bed (NaN) is none.
    measure::DepthArrival first;
    first.sample(0.5, 0.01, 0.005);
    EXPECT_DOUBLE_EQ(first.arrival_time, 0.5);
    measure::DepthArrival no_bed;
    no_bed.sample(0.0, nan_value, 0.005);
    no_bed.sample(0.1, 0.01, 0.005);
    EXPECT_DOUBLE_EQ(no_bed.arrival_time, 0.1);

    // After a restart from a checkpoint without this state, a first sample already at the
    // threshold arrived at an unknown time: no arrival, ever; one below it starts afresh.
    measure::DepthArrival unknown;
    unknown.history_unknown = true;
    unknown.sample(1.0, 0.01, 0.005);
    EXPECT_TRUE(unknown.missed);
    unknown.sample(1.1, 0.0, 0.005);
    unknown.sample(1.2, 0.01, 0.005);
    EXPECT_TRUE(std::isnan(unknown.arrival_time));
    measure::DepthArrival resumed;
    resumed.history_unknown = true;
    resumed.sample(1.0, 0.0, 0.005);
    resumed.sample(1.1, 0.01, 0.005);
    EXPECT_DOUBLE_EQ(resumed.arrival_time, 1.05);
    EXPECT_FALSE(resumed.missed);
}

TEST(GaugeDepth, ArrivalByDepthDoesNotDependOnTheSpacing)
{
    // A bore on a flat bed at z = 0: its tip at x_f(t) = 0.3 + U t, its depth rising behind the
    // tip with slope s up to H, h(x, t) = min(H, s (x_f(t) - x)). The same profile is built at
    // dp = 0.01 and 0.005 m (columns of whole particles) and sampled every 0.5 ms; the gauge at
    // x_g = 0.5 m must see the depth A = 0.03 m at t* = (x_g - 0.3 + A / s) / U = 0.26 s.
    const Real U = 1.0, s = 0.5, H = 0.1, A = 0.03, x_g = 0.5;
    const Real expected = (x_g - 0.3 + A / s) / U;
    struct Arrivals
    {
        Real depth_rule = nan_value, front_rule = nan_value;
    };
    const auto arrivals = [&](Real dp)
    {
        Gauge gauge(dp);
        measure::DepthArrival by_depth;
        Arrivals out;
        Real previous_front = nan_value, previous_t = 0;
        for (int k = 300; k <= 600; ++k) // t from 0.15 to 0.3 s, both arrivals inside
        {
            const Real t = 0.0005 * k;
            const Real tip = 0.3 + U * t;
            const auto ps =
                water(dp, 0.2, 0.8, 0.0,
                      [&](Real x) { return x < tip ? std::min(H, s * (tip - x)) : 0.0; });
            // Scan from an arbitrary height, as in a run (the domain's top): the scan grid is
            // not aligned with A.
            const Real level = gauge.level(ps, x_g, -0.0411, 0.3389);
            by_depth.sample(t, measure::gauge_depth(level, 0.0), A);
            // The front rule: the front (wet columns of >= 2 dp) reaching x_g, interpolated.
            const Real front = measure::front_position<2>(ps, dp, 2 * dp, 0.2);
            if (std::isnan(out.front_rule) && front >= x_g)
                out.front_rule = std::isnan(previous_front)
                                     ? t
                                     : previous_t + (t - previous_t) * (x_g - previous_front) /
                                                        (front - previous_front);
            previous_front = front;
            previous_t = t;
        }
        out.depth_rule = by_depth.arrival_time;
        return out;
    };
    const Arrivals coarse = arrivals(0.01), fine = arrivals(0.005);
    // Tolerance. The level is the highest scan point (step dp/4) with colour >= 1/2, so it lies
    // up to dp/4 below the surface: the depth reaches A up to (dp/4) / (dh/dt) later, dh/dt =
    // s U at the gauge; 5 ms at dp = 0.01 m, 2.5 ms at 0.005 m. 1 ms more covers the discrete
    // colour's error on the staircase of whole-particle columns and the 0.5 ms sampling (the
    // runs measured 0.26511 and 0.26222 s). The two spacings then agree within 6 ms.
    const auto late_by_at_most = [&](Real dp) { return 0.25 * dp / (s * U) + 0.001; };
    ASSERT_FALSE(std::isnan(coarse.depth_rule));
    ASSERT_FALSE(std::isnan(fine.depth_rule));
    EXPECT_GE(coarse.depth_rule, expected - 0.001);
    EXPECT_LE(coarse.depth_rule, expected + late_by_at_most(0.01));
    EXPECT_GE(fine.depth_rule, expected - 0.001);
    EXPECT_LE(fine.depth_rule, expected + late_by_at_most(0.005));
    const Real tolerance = late_by_at_most(0.01);
    EXPECT_LE(std::abs(coarse.depth_rule - fine.depth_rule), tolerance);
    // The front rule's depth is 2 dp: halving dp moves its arrival by dp / (s U) = 20 ms (17.5
    // measured: the front is a column's largest x), beyond the tolerance.
    ASSERT_FALSE(std::isnan(coarse.front_rule));
    ASSERT_FALSE(std::isnan(fine.front_rule));
    EXPECT_GT(std::abs(coarse.front_rule - fine.front_rule), 2 * tolerance);
}
