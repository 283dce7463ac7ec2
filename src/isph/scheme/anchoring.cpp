#include "isph/scheme/anchoring.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cstddef>

namespace isph::scheme
{

Index free_unanchored_groups(const AnchorGraph& graph, std::span<const std::uint8_t> wall_known,
                             std::span<std::uint8_t> free_surface)
{
    // The groups are the connected components of the graph of the unknowns:
    // fluid pairs (fluid lists), fluid-wall pairs (fluid lists) and wall-fluid pairs (marker
    // lists). Found in the manner of Afforest (Sutton, Ben-Nun and Barak 2018):
    //  1. each unknown hooks to its smallest-index unknown neighbour (parallel, each particle
    //     writes only its own entry; parent <= self, so a forest), then one serial pass in index
    //     order points every particle at its root: the trees are parts of the components;
    //  2. the largest tree is set aside: its particles' pairs need no union, since every pair
    //     from it to another tree is listed on the other side as well (fluid lists are
    //     symmetric; fluid-wall and marker pairs are all visited);
    //  3. the pairs of the other trees are joined by a concurrent union-find: roots linked by
    //     compare-and-swap, the larger index under the smaller, so no cycle can form; finds
    //     halve paths with plain atomic stores, which only point a node further up its own tree
    //     (Anderson and Woll 1991; Jayanti and Tarjan 2016).
    // The groups, the only result, do not depend on the thread count or the order of the
    // unions. (A union of every pair instead costs two finds per pair and a compare-and-swap
    // per particle, a visible part of a 2D run; steps 1 and 2 leave the union-find only the pairs
    // of the trees other than the largest.)
    const Index nf = graph.n_fluid, n = graph.n_fluid + graph.n_wall;
    const auto& fluid_neighbors_ = graph.fluid_lists;
    const auto& fluid_wall_pairs_ = graph.fluid_wall_pairs;
    const auto& marker_neighbors_ = graph.marker_lists;
    std::vector<Index> parent(us(n));
    auto find = [&](Index a)
    {
        while (true)
        {
            const Index p = std::atomic_ref<Index>(parent[us(a)]).load(std::memory_order_relaxed);
            if (p == a)
                return a;
            const Index gp = std::atomic_ref<Index>(parent[us(p)]).load(std::memory_order_relaxed);
            if (gp != p)
                std::atomic_ref<Index>(parent[us(a)]).store(gp, std::memory_order_relaxed);
            a = gp;
        }
    };
    auto unite = [&](Index a, Index b)
    {
        while (true)
        {
            a = find(a);
            b = find(b);
            if (a == b)
                return;
            if (a < b)
                std::swap(a, b);
            Index expected = a; // link root a under b only if a is still a root
            if (std::atomic_ref<Index>(parent[us(a)])
                    .compare_exchange_weak(expected, b, std::memory_order_relaxed))
                return;
        }
    };
    auto known = [&](Index j)
    { return j < nf ? free_surface[us(j)] != 0 : wall_known[us(j - nf)] != 0; };
    std::vector<std::uint8_t> anchored(us(n), 0), root_anchored(us(n), 0);
    // 1. Hooks (and which fluid particles have a Dirichlet neighbour).
#pragma omp parallel
    {
#pragma omp for schedule(dynamic, 256) nowait
        for (Index i = 0; i < nf; ++i)
        {
            Index low = i;
            if (!known(i))
                for (Index a = fluid_neighbors_.offsets[us(i)];
                     a < fluid_neighbors_.offsets[us(i) + 1]; ++a)
                {
                    const Index j = fluid_neighbors_.indices[us(a)];
                    if (known(j))
                        anchored[us(i)] = 1;
                    else
                        low = std::min(low, j);
                }
            parent[us(i)] = low;
        }
#pragma omp for schedule(dynamic, 64)
        for (Index k = 0; k < graph.n_wall; ++k)
        {
            Index low = nf + k;
            if (!known(nf + k))
                for (Index a = marker_neighbors_.offsets[us(k)];
                     a < marker_neighbors_.offsets[us(k) + 1]; ++a)
                {
                    const Index j = marker_neighbors_.indices[us(a)];
                    if (j < nf && !known(j))
                        low = std::min(low, j);
                }
            parent[us(nf + k)] = low;
        }
    }
    // Serial, in index order: parent[i] <= i is a root already, so one pass flattens the forest
    // (a load and a store per particle). The largest tree is counted on the way.
    std::vector<Index> tree_size(us(n), 0);
    Index largest = 0;
    for (Index i = 0; i < n; ++i)
    {
        const Index root = parent[us(parent[us(i)])];
        parent[us(i)] = root;
        if (++tree_size[us(root)] > tree_size[us(largest)])
            largest = root;
    }
    tree_size = std::vector<Index>();
    const std::vector<Index> tree(parent); // the trees of step 1, while the unions change parent
    Index unanchored = 0;
#pragma omp parallel
    {
        // 3. Unions: every pair of a particle outside the largest tree, and every fluid-wall and
        // wall-fluid pair (listed on one side only).
#pragma omp for schedule(dynamic, 256) nowait
        for (Index i = 0; i < nf; ++i)
        {
            if (known(i) || tree[us(i)] == largest)
                continue;
            for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1];
                 ++a)
            {
                const Index j = fluid_neighbors_.indices[us(a)];
                if (!known(j) && j < nf)
                    unite(i, j);
            }
        }
#pragma omp for schedule(static) nowait
        for (std::size_t q = 0; q < fluid_wall_pairs_.size(); ++q)
        {
            const auto [i, j] = fluid_wall_pairs_[q];
            if (!known(i) && !known(j) && tree[us(i)] != tree[us(j)])
                unite(i, j);
        }
#pragma omp for schedule(dynamic, 64)
        for (Index k = 0; k < graph.n_wall; ++k)
        {
            if (known(nf + k))
                continue;
            for (Index a = marker_neighbors_.offsets[us(k)];
                 a < marker_neighbors_.offsets[us(k) + 1]; ++a)
            {
                const Index j = marker_neighbors_.indices[us(a)];
                if (j < nf && !known(j) && tree[us(j)] != tree[us(nf + k)])
                    unite(nf + k, j);
            }
        }
        // The implicit barrier has completed every union: the finds below see final trees.
#pragma omp for schedule(static)
        for (Index i = 0; i < n; ++i)
            if (anchored[us(i)])
                std::atomic_ref<std::uint8_t>(root_anchored[us(find(i))])
                    .store(1, std::memory_order_relaxed);
#pragma omp for schedule(static) reduction(+ : unanchored)
        for (Index i = 0; i < nf; ++i)
            if (!known(i) && !root_anchored[us(find(i))])
            {
                free_surface[us(i)] = 1;
                ++unanchored;
            }
    }
    return unanchored;
}

} // namespace isph::scheme
