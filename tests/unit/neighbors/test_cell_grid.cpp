// Neighbour search equals brute force on random and lattice sets, including cell edges.
#include "isph/neighbors/cell_grid.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <random>
#include <type_traits>
#include <utility>

using namespace isph;

namespace
{

template <int Dim>
void expect_equal_to_brute_force(const std::vector<Vec<Dim>>& pts, Real radius, Vec<Dim> lo,
                                 Vec<Dim> hi)
{
    neighbors::CellGrid<Dim> grid(lo, hi, radius);
    grid.bin(pts);
    auto fast = neighbors::build_neighbor_list<Dim>(grid, pts, radius, 0);
    auto slow = neighbors::brute_force_neighbor_list<Dim>(pts, pts, radius, 0);
    ASSERT_EQ(fast.offsets, slow.offsets);
    for (std::size_t q = 0; q + 1 < fast.offsets.size(); ++q)
    {
        std::vector<std::int32_t> a(fast.indices.begin() + fast.offsets[q],
                                    fast.indices.begin() + fast.offsets[q + 1]);
        std::vector<std::int32_t> b(slow.indices.begin() + slow.offsets[q],
                                    slow.indices.begin() + slow.offsets[q + 1]);
        std::sort(a.begin(), a.end());
        ASSERT_EQ(a, b) << "query " << q;
    }
}

/// The sort order, the binning and the list on 2 and 3 threads equal those on one thread (set
/// back to one at the end); returns the one-thread order and list.
std::pair<std::vector<Index>, neighbors::NeighborList>
expect_thread_independent(const neighbors::CellGrid<2>& grid, const std::vector<Vec<2>>& p,
                          Real radius)
{
    omp_set_num_threads(1);
    auto order_one = grid.sort_order(p);
    neighbors::CellGrid<2> grid_one = grid;
    grid_one.bin(p);
    auto list_one = neighbors::build_neighbor_list<2>(grid_one, p, radius, 0);
    for (int threads : {2, 3})
    {
        omp_set_num_threads(threads);
        EXPECT_EQ(grid.sort_order(p), order_one) << threads;
        neighbors::CellGrid<2> g = grid;
        g.bin(p);
        const auto list = neighbors::build_neighbor_list<2>(g, p, radius, 0);
        EXPECT_EQ(list.offsets, list_one.offsets) << threads;
        EXPECT_EQ(list.indices, list_one.indices) << threads;
    }
    omp_set_num_threads(1);
    return {std::move(order_one), std::move(list_one)};
}

} // namespace

TEST(CellGrid, RandomPoints2DAnd3D)
{
    std::mt19937 rng(42);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<Vec<2>> p2(1500);
    for (auto& p : p2)
        p = Vec<2>(u(rng), 0.5 * u(rng));
    expect_equal_to_brute_force<2>(p2, 0.05, Vec<2>(0, 0), Vec<2>(1, 0.5));
    std::vector<Vec<3>> p3(1500);
    for (auto& p : p3)
        p = Vec<3>(u(rng), u(rng), u(rng));
    expect_equal_to_brute_force<3>(p3, 0.11, Vec<3>(0, 0, 0), Vec<3>(1, 1, 1));
}

TEST(CellGrid, LatticeOnCellEdges)
{
    // Points exactly on cell boundaries and at exactly the radius (excluded: r < radius).
    std::vector<Vec<2>> p;
    for (int i = 0; i < 20; ++i)
        for (int j = 0; j < 10; ++j)
            p.emplace_back(0.05 * i, 0.05 * j);
    expect_equal_to_brute_force<2>(p, 0.1, Vec<2>(0, 0), Vec<2>(0.95, 0.45));
}

TEST(CellGrid, ZOrderRanksArePermutationAndVisitQuadrantsFirst)
{
    // Z order on a grid of 6 x 5 cells (not powers of two): the ranks are a permutation of the
    // cells, the first four are the 2 x 2 cells at the origin in the order (0,0), (1,0), (0,1),
    // (1,1), the next four the 2 x 2 cells to their right, and every aligned 4 x 4 quadrant
    // that lies inside the grid is one contiguous run of 16 ranks.
    const neighbors::CellGrid<2> grid(Vec<2>(0, 0), Vec<2>(0.6, 0.5), 0.1);
    ASSERT_EQ(grid.cell_count(), 30);
    auto cell = [](int ix, int iy) { return static_cast<Index>(iy * 6 + ix); };
    std::vector<Index> ranks;
    for (Index c = 0; c < grid.cell_count(); ++c)
        ranks.push_back(grid.z_rank(c));
    std::sort(ranks.begin(), ranks.end());
    for (Index r = 0; r < grid.cell_count(); ++r)
        EXPECT_EQ(ranks[static_cast<std::size_t>(r)], r);
    EXPECT_EQ(grid.z_rank(cell(0, 0)), 0);
    EXPECT_EQ(grid.z_rank(cell(1, 0)), 1);
    EXPECT_EQ(grid.z_rank(cell(0, 1)), 2);
    EXPECT_EQ(grid.z_rank(cell(1, 1)), 3);
    EXPECT_EQ(grid.z_rank(cell(2, 0)), 4);
    EXPECT_EQ(grid.z_rank(cell(3, 1)), 7);
    Index lo = grid.cell_count(), hi = -1;
    for (int iy = 0; iy < 4; ++iy)
        for (int ix = 0; ix < 4; ++ix)
        {
            lo = std::min(lo, grid.z_rank(cell(ix, iy)));
            hi = std::max(hi, grid.z_rank(cell(ix, iy)));
        }
    EXPECT_EQ(lo, 0);
    EXPECT_EQ(hi, 15);
    // 3D: the first eight ranks are the 2 x 2 x 2 cells at the origin, x fastest, then y, z.
    const neighbors::CellGrid<3> grid3(Vec<3>(0, 0, 0), Vec<3>(0.5, 0.3, 0.7), 0.1);
    for (int iz = 0; iz < 2; ++iz)
        for (int iy = 0; iy < 2; ++iy)
            for (int ix = 0; ix < 2; ++ix)
                EXPECT_EQ(grid3.z_rank((iz * 3 + iy) * 5 + ix), ix + 2 * iy + 4 * iz);
}

TEST(CellGrid, SortOrderGroupsCellsAndListIsThreadIndependent)
{
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<Vec<3>> p(3000);
    for (auto& x : p)
        x = Vec<3>(u(rng), u(rng), u(rng));
    neighbors::CellGrid<3> grid(Vec<3>(0, 0, 0), Vec<3>(1, 1, 1), 0.1);
    const auto order = grid.sort_order(p);
    for (std::size_t a = 1; a < order.size(); ++a)
        EXPECT_LE(grid.z_rank(grid.cell_of(p[order[a - 1]])),
                  grid.z_rank(grid.cell_of(p[order[a]])));
    grid.bin(p);
    omp_set_num_threads(1);
    const auto one = neighbors::build_neighbor_list<3>(grid, p, 0.1, 0);
    omp_set_num_threads(2);
    const auto two = neighbors::build_neighbor_list<3>(grid, p, 0.1, 0);
    EXPECT_EQ(one.offsets, two.offsets);
    EXPECT_EQ(one.indices, two.indices);
}

TEST(CellGrid, LargeSetsSortAndListTheSameOnAnyThreadCount)
{
    // Above the serial threshold (16384 items) the counting sort, the binning and the list run
    // in per-thread chunks; their results must equal the serial ones bit for bit, also for a
    // thread count that does not divide the work evenly, and the sort must be stable.
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<Vec<2>> p(40001);
    for (auto& x : p)
        x = Vec<2>(u(rng), u(rng));
    const neighbors::CellGrid<2> grid(Vec<2>(0, 0), Vec<2>(1, 1), 0.02);
    const auto [order_one, list_one] = expect_thread_independent(grid, p, 0.02);
    for (std::size_t a = 1; a < order_one.size(); ++a)
    {
        const auto c0 = grid.z_rank(grid.cell_of(p[order_one[a - 1]])),
                   c1 = grid.z_rank(grid.cell_of(p[order_one[a]]));
        ASSERT_TRUE(c0 < c1 || (c0 == c1 && order_one[a - 1] < order_one[a])) << a;
    }
    const auto brute = neighbors::brute_force_neighbor_list<2>(p, std::span(p).first(500), 0.02, 0);
    for (std::size_t q = 0; q < 500; ++q)
    {
        std::vector<std::int32_t> a(list_one.indices.begin() + list_one.offsets[q],
                                    list_one.indices.begin() + list_one.offsets[q + 1]);
        std::vector<std::int32_t> b(brute.indices.begin() + brute.offsets[q],
                                    brute.indices.begin() + brute.offsets[q + 1]);
        std::sort(a.begin(), a.end());
        EXPECT_EQ(a, b) << q;
    }
}

TEST(CellGrid, ListRebuiltInThePreviousListsStorage)
{
    // A rebuild into the previous list's storage (the time loop's path) gives the same list as
    // a fresh build, on 1, 2 and 3 threads, whether the new list fits in that storage (the
    // points moved a little: written in place, the per-thread shares closed up) or not (twice
    // the points: the shares overflow and the list is copied to new storage).
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<Vec<2>> p(30000);
    for (auto& x : p)
        x = Vec<2>(u(rng), u(rng));
    std::vector<Vec<2>> moved = p;
    std::normal_distribution<double> jiggle(0.0, 0.002);
    for (auto& x : moved)
        x = (x + Vec<2>(jiggle(rng), jiggle(rng))).cwiseMax(0.0).cwiseMin(1.0);
    std::vector<Vec<2>> more = p;
    for (std::size_t a = 0; a < p.size(); ++a)
        more.push_back(Vec<2>(u(rng), u(rng)));
    for (int threads : {1, 2, 3})
    {
        omp_set_num_threads(threads);
        neighbors::CellGrid<2> grid(Vec<2>(0, 0), Vec<2>(1, 1), 0.02);
        grid.bin(p);
        auto list = neighbors::build_neighbor_list<2>(grid, p, 0.02, 0);
        for (const auto* pts : {&moved, &more, &p})
        {
            neighbors::CellGrid<2> g(Vec<2>(0, 0), Vec<2>(1, 1), 0.02);
            g.bin(*pts);
            const auto fresh = neighbors::build_neighbor_list<2>(g, *pts, 0.02, 0);
            const auto* storage = list.indices.data();
            const bool fits = fresh.indices.size() <= list.indices.capacity();
            list = neighbors::build_neighbor_list<2>(g, *pts, 0.02, 0, std::move(list));
            EXPECT_EQ(list.offsets, fresh.offsets) << threads;
            EXPECT_EQ(list.indices, fresh.indices) << threads;
            if (fits && threads == 1)
            {
                EXPECT_EQ(list.indices.data(), storage) << "rebuilt in place";
            }
        }
    }
    omp_set_num_threads(1);
}

TEST(CellGrid, CollectNearVisitsWhatForEachNearVisitsInItsOrder)
{
    // The list builder's branch-free path must give the visitor's neighbours, in its order
    // (the PPE's summation order depends on it), without the skipped point.
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    auto check = [&](auto dim_tag, Real radius)
    {
        constexpr int Dim = decltype(dim_tag)::value;
        std::vector<Vec<Dim>> p(3000);
        for (auto& x : p)
            for (int d = 0; d < Dim; ++d)
                x[d] = u(rng);
        neighbors::CellGrid<Dim> grid(Vec<Dim>::Zero(), Vec<Dim>::Ones(), radius);
        grid.bin(p);
        std::vector<std::int32_t> found;
        for (std::size_t q = 0; q < p.size(); q += 7)
        {
            const auto skip = static_cast<Index>(q);
            std::vector<std::int32_t> visited;
            grid.for_each_near(p[q], radius,
                               [&](Index j, const Vec<Dim>&, Real)
                               {
                                   if (j != skip)
                                       visited.push_back(static_cast<std::int32_t>(j));
                               });
            const Index k = grid.collect_near(p[q], radius, skip, found);
            ASSERT_EQ(std::vector<std::int32_t>(found.begin(), found.begin() + k), visited)
                << Dim << "D query " << q;
        }
    };
    check(std::integral_constant<int, 2>{}, 0.04);
    check(std::integral_constant<int, 3>{}, 0.12);
}

TEST(CellGrid, SortWithFarMoreCellsThanPointsIsThreadIndependent)
{
    // A long, mostly empty grid (the flume's dry domain): the counting sort's scan over the
    // cells runs in per-thread key ranges; order and cell starts must be the serial ones.
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<Vec<2>> p(3000);
    for (auto& x : p)
        x = Vec<2>(20.0 * u(rng), 0.1 * u(rng));
    const neighbors::CellGrid<2> grid(Vec<2>(0, 0), Vec<2>(20, 1), 0.005); // 800 000 cells
    const auto list_one = expect_thread_independent(grid, p, 0.005).second;
    const auto brute = neighbors::brute_force_neighbor_list<2>(p, p, 0.005, 0);
    ASSERT_EQ(list_one.offsets, brute.offsets);
}
