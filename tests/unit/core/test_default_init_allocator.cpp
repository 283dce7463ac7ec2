// core: UninitializedVector (default_init_allocator.hpp).
#include "isph/core/default_init_allocator.hpp"

#include <gtest/gtest.h>

#include <numeric>

TEST(UninitializedVector, BehavesAsAVectorWhereverAValueIsGiven)
{
    // Only resize() without a value differs from std::vector (it leaves the entries unwritten,
    // which no test can read); every way of giving values must still give them.
    isph::UninitializedVector<double> v(3, 1.5);
    EXPECT_EQ(v, (isph::UninitializedVector<double>{1.5, 1.5, 1.5}));
    v.push_back(2.5);
    v.resize(6, -1.0);
    EXPECT_EQ(v, (isph::UninitializedVector<double>{1.5, 1.5, 1.5, 2.5, -1.0, -1.0}));
    v.resize(100); // unwritten entries, written next
    std::iota(v.begin(), v.end(), 0.0);
    EXPECT_EQ(v[99], 99.0);
    const isph::UninitializedVector<double> copy = v;
    EXPECT_EQ(copy, v);
    isph::UninitializedVector<double> moved = std::move(v);
    EXPECT_EQ(moved[42], 42.0);
    moved.assign({4.0, 5.0});
    EXPECT_EQ(moved.size(), 2u);
    EXPECT_EQ(moved.back(), 5.0);
    // Growth keeps the entries already there (the relocation copies them).
    isph::UninitializedVector<int> grow;
    for (int i = 0; i < 10000; ++i)
        grow.push_back(i);
    EXPECT_EQ(std::accumulate(grow.begin(), grow.end(), 0L), 10000L * 9999 / 2);
}
