// free_unanchored_groups on graphs built by hand: a graph whose groups the hooks alone split
// (so the unions outside the largest tree must join them), and random graphs against a serial
// breadth-first search, on 1, 2 and 3 threads.
#include "isph/scheme/anchoring.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <deque>
#include <random>
#include <set>
#include <vector>

using namespace isph;

namespace
{

neighbors::NeighborList lists_of(const std::vector<std::vector<Index>>& adjacency)
{
    neighbors::NeighborList l;
    l.offsets = {0};
    for (const auto& row : adjacency)
    {
        for (const Index j : row)
            l.indices.push_back(static_cast<std::int32_t>(j));
        l.offsets.push_back(static_cast<Index>(l.indices.size()));
    }
    return l;
}

struct Graph
{
    Index nf = 0, nw = 0;
    std::vector<std::vector<Index>> fluid, marker; // fluid[i]: fluid and wall entries
    std::vector<std::uint8_t> free_surface, wall_known;
};

/// Serial reference: the groups by breadth-first search over the unknowns, anchored if one of
/// their fluid particles lists a known particle.
std::vector<std::uint8_t> reference(const Graph& g)
{
    const Index n = g.nf + g.nw;
    auto known = [&](Index j)
    { return j < g.nf ? g.free_surface[j] != 0 : g.wall_known[j - g.nf] != 0; };
    std::vector<std::vector<Index>> adjacent(static_cast<std::size_t>(n));
    for (Index i = 0; i < g.nf; ++i)
        for (const Index j : g.fluid[i])
        {
            adjacent[i].push_back(j);
            adjacent[j].push_back(i);
        }
    for (Index k = 0; k < g.nw; ++k)
        for (const Index j : g.marker[k])
            if (j < g.nf)
            {
                adjacent[g.nf + k].push_back(j);
                adjacent[j].push_back(g.nf + k);
            }
    std::vector<Index> group(static_cast<std::size_t>(n), -1);
    std::vector<std::uint8_t> anchored;
    for (Index s = 0; s < n; ++s)
    {
        if (known(s) || group[s] >= 0)
            continue;
        const Index id = static_cast<Index>(anchored.size());
        anchored.push_back(0);
        std::deque<Index> queue{s};
        group[s] = id;
        while (!queue.empty())
        {
            const Index i = queue.front();
            queue.pop_front();
            for (const Index j : adjacent[i])
                if (!known(j) && group[j] < 0)
                {
                    group[j] = id;
                    queue.push_back(j);
                }
        }
    }
    for (Index i = 0; i < g.nf; ++i)
        if (!known(i))
            for (const Index j : g.fluid[i])
                if (known(j))
                    anchored[group[i]] = 1;
    std::vector<std::uint8_t> expected = g.free_surface;
    for (Index i = 0; i < g.nf; ++i)
        if (!known(i) && !anchored[group[i]])
            expected[i] = 1;
    return expected;
}

std::vector<std::uint8_t> run(const Graph& g, Index* freed = nullptr)
{
    const auto fluid = lists_of(g.fluid), marker = lists_of(g.marker);
    std::vector<std::pair<Index, Index>> pairs;
    for (Index i = 0; i < g.nf; ++i)
        for (const Index j : g.fluid[i])
            if (j >= g.nf)
                pairs.emplace_back(i, j);
    std::vector<std::uint8_t> fs = g.free_surface;
    const Index n = scheme::free_unanchored_groups(
        scheme::AnchorGraph{g.nf, g.nw, fluid, pairs, marker}, g.wall_known, fs);
    if (freed)
        *freed = n;
    return fs;
}

} // namespace

TEST(AnchoringGraph, GroupsSplitByTheHooksAreJoined)
{
    // Fluid 0..5 form one group: 0-2, 2-1, 1-3, 3-5, 5-4. Each particle hooks to its smallest
    // neighbour, so 0 (with 2), 1 (with 3 and 5) and 4 are the roots of three trees. Particle 6
    // is on the free surface and neighbours only 4, so the group is anchored through 4's tree
    // alone: nothing may be freed. Without the unions outside the largest tree, the trees of 0
    // and 1 would be (checked: the test then fails).
    Graph g;
    g.nf = 7;
    g.fluid = {{2}, {2, 3}, {0, 1}, {1, 5}, {5, 6}, {3, 4}, {4}};
    g.free_surface = {0, 0, 0, 0, 0, 0, 1};
    for (const int threads : {1, 2, 3})
    {
        omp_set_num_threads(threads);
        Index freed = -1;
        const auto got = run(g, &freed);
        EXPECT_EQ(got, g.free_surface) << threads << " threads";
        EXPECT_EQ(freed, 0) << threads << " threads";
        EXPECT_EQ(got, reference(g)) << threads << " threads";
    }
    // The same group without its Dirichlet neighbour: all six go on the free surface.
    g.fluid[4] = {5};
    g.fluid[6] = {};
    g.free_surface[6] = 0;
    Index freed = -1;
    const auto got = run(g, &freed);
    EXPECT_EQ(freed, 7); // 6 is now a group of its own, also without a Dirichlet value
    EXPECT_EQ(got, std::vector<std::uint8_t>(7, 1));
    omp_set_num_threads(2);
}

TEST(AnchoringGraph, RandomGraphsMatchTheSerialSearchOnAnyThreadCount)
{
    // Sparse random graphs of 3 000 fluid and 600 wall particles: fluid pairs between nearby
    // indices (as the cell order gives them) and a few far ones, fluid-wall and marker pairs, a
    // few known particles; sparse enough to fall into many groups, some anchored, some not.
    std::mt19937 rng(2026);
    Index total_changed = 0;
    for (int trial = 0; trial < 20; ++trial)
    {
        Graph g;
        g.nf = 3000;
        g.nw = 600;
        g.fluid.assign(static_cast<std::size_t>(g.nf), {});
        g.marker.assign(static_cast<std::size_t>(g.nw), {});
        std::set<std::pair<Index, Index>> fluid_pairs;
        std::uniform_int_distribution<Index> near(1, 30), any(0, g.nf - 1), wall(0, g.nw - 1);
        std::uniform_real_distribution<double> u(0, 1);
        const double density = 0.2 + 0.02 * trial; // pairs per fluid particle, all sparse
        for (Index i = 0; i < g.nf; ++i)
        {
            if (u(rng) < density)
            {
                const Index j = std::min<Index>(g.nf - 1, i + near(rng));
                if (j != i)
                    fluid_pairs.emplace(i, j);
            }
            if (u(rng) < 0.01)
            {
                const Index j = any(rng);
                if (j != i)
                    fluid_pairs.emplace(std::min(i, j), std::max(i, j));
            }
            if (u(rng) < 0.05)
                g.fluid[i].push_back(g.nf + wall(rng));
        }
        for (const auto& [i, j] : fluid_pairs)
        {
            g.fluid[i].push_back(j);
            g.fluid[j].push_back(i);
        }
        for (Index k = 0; k < g.nw; ++k)
            if (u(rng) < 0.5)
                g.marker[k].push_back(any(rng));
        g.free_surface.assign(static_cast<std::size_t>(g.nf), 0);
        g.wall_known.assign(static_cast<std::size_t>(g.nw), 0);
        for (auto& f : g.free_surface)
            f = u(rng) < 0.01 ? 1 : 0;
        for (auto& w : g.wall_known)
            w = u(rng) < 0.05 ? 1 : 0;
        const auto expected = reference(g);
        Index changed = 0;
        for (Index i = 0; i < g.nf; ++i)
            changed += expected[i] != g.free_surface[i] ? 1 : 0;
        total_changed += changed;
        for (const int threads : {1, 2, 3})
        {
            omp_set_num_threads(threads);
            EXPECT_EQ(run(g), expected) << "trial " << trial << ", " << threads << " threads";
        }
    }
    // The graphs must have had unanchored groups for the comparison to mean anything.
    EXPECT_GT(total_changed, 1000); // measured: 57 345 over the 20 trials

    omp_set_num_threads(2);
}
