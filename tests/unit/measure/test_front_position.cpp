// measure::front_position on hand-built particle sets: wet columns, the one-dry-bin bridge,
// spray beyond a gap, the choice of the starting bin, 3D x-y columns, and no wet column (NaN).
#include "isph/measure/gauges.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using namespace isph;

namespace
{

constexpr Real dp = 0.01;

/// A 2D fluid block of `depth` particles stacked at each x in xs (y = (k + 0.5) dp).
particles::ParticleSet<2> columns_2d(const std::vector<Real>& xs, const std::vector<int>& depth)
{
    particles::ParticleSet<2> ps;
    int n = 0;
    for (int d : depth)
        n += d;
    ps.resize(n, 0);
    std::size_t i = 0;
    for (std::size_t c = 0; c < xs.size(); ++c)
        for (int k = 0; k < depth[c]; ++k)
            ps.position[i++] = Vec<2>(xs[c], (k + 0.5) * dp);
    return ps;
}

} // namespace

TEST(FrontPosition, LargestXOfTheLastWetBinOfTheBulk)
{
    // Bins 0..4 wet (depth 3 >= 2 dp), bin 5 dry, bin 6 wet (one dry bin is bridged), bins 7-8
    // dry, bin 9 wet (a gap of two dry bins ends the bulk: spray).
    const std::vector<Real> xs = {0.005, 0.015, 0.025, 0.035, 0.045, 0.055, 0.0651, 0.095};
    const auto ps = columns_2d(xs, {3, 3, 3, 3, 3, 1, 3, 5});
    EXPECT_DOUBLE_EQ(measure::front_position<2>(ps, dp, 2 * dp, 0.0), 0.0651);
    // Starting downstream of the gap, the bulk is bin 9 alone.
    EXPECT_DOUBLE_EQ(measure::front_position<2>(ps, dp, 2 * dp, 0.1), 0.095);
}

TEST(FrontPosition, ThinLayerIsNotWet)
{
    // Depth 1 everywhere: below min_depth = 2 dp, so no wet bin.
    const auto ps = columns_2d({0.005, 0.015}, {1, 1});
    EXPECT_TRUE(std::isnan(measure::front_position<2>(ps, dp, 2 * dp, 0.0)));
    // Exactly min_depth (count * dp == min_depth) is wet.
    EXPECT_DOUBLE_EQ(measure::front_position<2>(ps, dp, dp, 0.0), 0.015);
}

TEST(FrontPosition, NearestWetBinToTheStartOnBothSides)
{
    // Wet bins at x bins -5 and 5 (negative coordinates too); start at bin 0 is equally far
    // from both: the smaller bin is taken, and its bulk ends there (bin 5 is beyond a gap).
    const auto ps = columns_2d({-0.045, 0.055}, {2, 2});
    EXPECT_DOUBLE_EQ(measure::front_position<2>(ps, dp, 2 * dp, 0.005), -0.045);
    EXPECT_DOUBLE_EQ(measure::front_position<2>(ps, dp, 2 * dp, 0.04), 0.055);
}

TEST(FrontPosition, ThreeDimensionalColumnsAreXYColumns)
{
    // In 3D a bin is wet when one of its x-y columns is deep enough; particles spread over
    // several y columns of the same x bin do not add up.
    particles::ParticleSet<3> ps;
    ps.resize(6, 0);
    // x bin 0: two particles in one y column (wet at min_depth 2 dp).
    ps.position[0] = Vec<3>(0.005, 0.005, 0.005);
    ps.position[1] = Vec<3>(0.006, 0.005, 0.015);
    // x bin 1: two particles in two different y columns (not wet).
    ps.position[2] = Vec<3>(0.015, 0.005, 0.005);
    ps.position[3] = Vec<3>(0.016, 0.025, 0.005);
    // x bin 2: two in one y column (wet; bin 1 is a one-bin gap, bridged).
    ps.position[4] = Vec<3>(0.025, 0.035, 0.005);
    ps.position[5] = Vec<3>(0.027, 0.035, 0.015);
    EXPECT_DOUBLE_EQ(measure::front_position<3>(ps, dp, 2 * dp, 0.0), 0.027);
    particles::ParticleSet<3> empty;
    EXPECT_TRUE(std::isnan(measure::front_position<3>(empty, dp, 2 * dp, 0.0)));
}
