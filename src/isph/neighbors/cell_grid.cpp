#include "isph/neighbors/cell_grid.hpp"

#include "isph/core/block_buffer.hpp"
#include "isph/core/threads.hpp"

#include <omp.h>

#include "isph/core/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <utility>

namespace isph::neighbors
{

template <int Dim>
CellGrid<Dim>::CellGrid(const Vec<Dim>& lo, const Vec<Dim>& hi, Real cell_size)
    : lo_(lo), hi_(hi), cell_size_(cell_size)
{
    cell_count_ = 1;
    for (int d = 0; d < Dim; ++d)
    {
        dims_[d] = std::max<Index>(1, static_cast<Index>(std::ceil((hi[d] - lo[d]) / cell_size)));
        cell_count_ *= dims_[d];
    }
    if (cell_count_ > std::numeric_limits<std::int32_t>::max())
        throw Error(fmt::format("the cell grid has {} cells, more than the {} it can index; "
                                "the domain is too large for the particle spacing",
                                cell_count_, std::numeric_limits<std::int32_t>::max()));
    // Z order: interleave the bits of the cell coordinates (x lowest) and rank the cells by
    // the interleaved code. The code of a non-power-of-two grid has gaps; the ranks do not.
    auto code = [&](Index c)
    {
        std::uint64_t z = 0;
        for (int d = 0; d < Dim; ++d)
        {
            const auto k = static_cast<std::uint64_t>(c % dims_[d]);
            c /= dims_[d];
            for (int bit = 0; bit < 63 / Dim; ++bit)
                z |= ((k >> bit) & 1u) << (bit * Dim + d);
        }
        return z;
    };
    std::vector<std::pair<std::uint64_t, std::int32_t>> keyed(
        static_cast<std::size_t>(cell_count_));
    for (Index c = 0; c < cell_count_; ++c)
        keyed[static_cast<std::size_t>(c)] = {code(c), static_cast<std::int32_t>(c)};
    std::sort(keyed.begin(), keyed.end());
    z_rank_.resize(static_cast<std::size_t>(cell_count_));
    for (std::size_t r = 0; r < keyed.size(); ++r)
        z_rank_[static_cast<std::size_t>(keyed[r].second)] = static_cast<std::int32_t>(r);
}

template <int Dim> Index CellGrid<Dim>::cell_of(const Vec<Dim>& x) const
{
    Index c = 0;
    for (int d = Dim - 1; d >= 0; --d)
        c = c * dims_[d] + clamp_coordinate(x[d], d);
    return c;
}

template <int Dim> bool CellGrid<Dim>::contains(const Vec<Dim>& x) const
{
    for (int d = 0; d < Dim; ++d)
        if (!(x[d] >= lo_[d] && x[d] <= hi_[d]))
            return false;
    return true;
}

namespace
{

/// Loops over fewer items than this run on the calling thread (core/threads.hpp).
std::size_t parallel_min_items()
{
    return static_cast<std::size_t>(parallel_min_work());
}
/// The same for the list builder, counted in queries: each query tests the points of 3^Dim
/// cells (about 60 in 2D, 200 in 3D at h = 1.3 dp), so a few hundred queries are already more
/// work than waking the team costs. At 16 384 (parallel_min_work() where idle threads sleep) the
/// wall markers' list of the 2D flume at dp 0.005 m (5 652 queries) would be built on one thread.
constexpr std::size_t parallel_min_queries = 512;

/// Stable counting sort of the items 0..n-1 by key[a] in [0, key_count): order[pos] = item and
/// start[c] = position of the first item of key c (start has key_count + 1 entries). Each
/// thread counts and scatters one contiguous chunk of items with its own histogram, and the
/// histograms are laid out key-major, thread-minor: the result is the serial one for any
/// thread count. Hand-written rather than std::stable_sort: O(N + keys), and the bucket starts
/// are the cell list itself.
void stable_counting_sort(std::span<const Index> key, Index key_count, std::vector<Index>* start,
                          std::vector<Index>& order)
{
    // All four passes are parallel: the histograms are zeroed by their own threads and the
    // exclusive scan over (key, thread) runs in contiguous key ranges, one per thread, offset by
    // the ranges' totals. A serial scan would grow with the cell count, which can far exceed the
    // particle count (the flume's long, mostly dry grid has 700 000 cells). The positions are
    // those of the serial sort.
    const std::size_t n = key.size(), keys = static_cast<std::size_t>(key_count);
    if (start)
        start->resize(keys + 1);
    order.resize(n);
    const int threads = std::max(n, keys) < parallel_min_items() ? 1 : omp_get_max_threads();
    // Not value-initialised: each thread zeroes its own histogram.
    const auto count =
        std::make_unique_for_overwrite<Index[]>(keys * static_cast<std::size_t>(threads));
    std::vector<Index> range_base(static_cast<std::size_t>(threads) + 1, 0);
    Index* const starts = start ? start->data() : nullptr;
#pragma omp parallel num_threads(threads)
    {
        const auto t = static_cast<std::size_t>(omp_get_thread_num());
        const auto nt = static_cast<std::size_t>(omp_get_num_threads());
        const std::size_t begin = n * t / nt, end = n * (t + 1) / nt;
        Index* const mine = count.get() + t * keys;
        std::fill(mine, mine + keys, Index(0));
        for (std::size_t a = begin; a < end; ++a)
            ++mine[static_cast<std::size_t>(key[a])];
#pragma omp barrier
        // This thread's keys [k0, k1): their items over all threads, then their offsets.
        const std::size_t k0 = keys * t / nt, k1 = keys * (t + 1) / nt;
        Index total = 0;
        for (std::size_t c = k0; c < k1; ++c)
            for (std::size_t u = 0; u < nt; ++u)
                total += count[u * keys + c];
        range_base[t + 1] = total;
#pragma omp barrier
#pragma omp single
        for (std::size_t u = 1; u <= nt; ++u)
            range_base[u] += range_base[u - 1];
        Index run = range_base[t];
        for (std::size_t c = k0; c < k1; ++c)
        {
            if (starts)
                starts[c] = run;
            for (std::size_t u = 0; u < nt; ++u)
            {
                const Index items = count[u * keys + c];
                count[u * keys + c] = run;
                run += items;
            }
        }
        if (starts && t + 1 == nt)
            starts[keys] = run;
#pragma omp barrier
        for (std::size_t a = begin; a < end; ++a)
            order[static_cast<std::size_t>(mine[static_cast<std::size_t>(key[a])]++)] =
                static_cast<Index>(a);
    }
}

} // namespace

template <int Dim>
std::vector<Index> CellGrid<Dim>::sort_order(std::span<const Vec<Dim>> points) const
{
    // Counting sort: stable, O(N + cells); keeps memory order = space order.
    const auto n = points.size();
    const auto cell = std::make_unique_for_overwrite<Index[]>(n); // every entry written below
#pragma omp parallel for schedule(static) if (n >= parallel_min_items())
    for (std::size_t a = 0; a < n; ++a)
        cell[a] = z_rank_[static_cast<std::size_t>(cell_of(points[a]))];
    std::vector<Index> order;
    stable_counting_sort(std::span<const Index>(cell.get(), n), cell_count_, nullptr, order);
    return order;
}

template <int Dim> void CellGrid<Dim>::bin(std::span<const Vec<Dim>> points)
{
    points_ = points;
    const auto n = points.size();
    const auto cell = std::make_unique_for_overwrite<Index[]>(n); // every entry written below
#pragma omp parallel for schedule(static) if (n >= parallel_min_items())
    for (std::size_t a = 0; a < n; ++a)
        cell[a] = cell_of(points[a]);
    stable_counting_sort(std::span<const Index>(cell.get(), n), cell_count_, &cell_start_, binned_);
    binned_points_.resize(n);
#pragma omp parallel for schedule(static) if (n >= parallel_min_items())
    for (std::size_t a = 0; a < n; ++a)
        binned_points_[a] = points[static_cast<std::size_t>(binned_[a])];
}

template <int Dim>
NeighborList build_neighbor_list(const CellGrid<Dim>& grid, std::span<const Vec<Dim>> queries,
                                 Real radius, Index skip_self_offset, NeighborList previous)
{
    // Each thread fills the lists of one contiguous chunk of queries, first into its share of
    // the reused storage, then (past the share's end) into its own scratch blocks. Once the
    // chunk bases are known the shares are closed up in place (or, after an overflow, all is
    // copied to new storage once); the list is identical for any thread count.
    using std::size_t;
    const Index n = static_cast<Index>(queries.size());
    NeighborList list;
    list.indices = std::move(previous.indices);
    const std::vector<Index> old_offsets = std::move(previous.offsets);
    list.offsets.assign(static_cast<size_t>(n) + 1, 0);
    list.indices.resize(list.indices.capacity()); // value-initialises only the headroom
    const size_t capacity = list.indices.size();
    const int threads = static_cast<size_t>(n) < parallel_min_queries ? 1 : omp_get_max_threads();
    std::vector<size_t> share(static_cast<size_t>(threads) + 1, 0);
    std::vector<Index> chunk_base(static_cast<size_t>(threads) + 1, 0);
    bool overflowed = false;
    std::vector<std::int32_t> moved; // new storage, only after an overflow
#pragma omp parallel num_threads(threads)
    {
        const int t = omp_get_thread_num();
        const int nt = omp_get_num_threads();
        const Index begin = n * t / nt, end = n * (t + 1) / nt;
#pragma omp single
        {
            // Shares in proportion to the old list's entries over each chunk of queries (by
            // query count if the number of queries changed).
            const bool same = old_offsets.size() == static_cast<size_t>(n) + 1 &&
                              !old_offsets.empty() && old_offsets.back() > 0;
            for (int u = 1; u < nt; ++u)
            {
                const Index at = n * u / nt;
                const double fraction =
                    same ? static_cast<double>(old_offsets[static_cast<size_t>(at)]) /
                               static_cast<double>(old_offsets.back())
                         : (n > 0 ? static_cast<double>(at) / static_cast<double>(n) : 0.0);
                share[static_cast<size_t>(u)] = std::min(
                    capacity, static_cast<size_t>(fraction * static_cast<double>(capacity)));
            }
            share[static_cast<size_t>(nt)] = capacity;
        }
        // Locals on this thread's stack: kept side by side in a shared array, the threads' end
        // pointers, written at every entry, would share a cache line, which the two cores then
        // pass back and forth at every entry. Blocks, not a growing vector, for the overflow: a
        // vector's doubling holds up to 3x the list at the memory peak.
        std::int32_t* const own = list.indices.data() + share[static_cast<size_t>(t)];
        const size_t own_size = share[static_cast<size_t>(t) + 1] - share[static_cast<size_t>(t)];
        size_t count = 0;
        BlockBuffer<std::int32_t> overflow;
        std::vector<std::int32_t> found; // one query's neighbours (collect_near sizes it)
        for (Index q = begin; q < end; ++q)
        {
            const Index self = skip_self_offset >= 0 ? q + skip_self_offset : -1;
            // Straight into the share while all candidates fit (the usual case), else into
            // `found` and from there into the share's end and the overflow blocks: collecting
            // into `found` every time would add a copy of every entry of the list.
            bool direct = false;
            const Index k =
                grid.collect_near_into(queries[static_cast<size_t>(q)], radius, self,
                                       [&](Index bound)
                                       {
                                           direct = count + static_cast<size_t>(bound) <= own_size;
                                           if (direct)
                                               return own + count;
                                           if (found.size() < static_cast<size_t>(bound))
                                               found.resize(static_cast<size_t>(bound));
                                           return found.data();
                                       });
            const auto ku = static_cast<size_t>(k);
            if (!direct && count + ku <= own_size)
                std::copy(found.begin(), found.begin() + k, own + count);
            else if (!direct)
                for (size_t e = 0; e < ku; ++e)
                {
                    if (count + e < own_size)
                        own[count + e] = found[e];
                    else
                        overflow.push_back(found[e]);
                }
            count += ku;
            list.offsets[static_cast<size_t>(q) + 1] = k;
        }
        chunk_base[static_cast<size_t>(t) + 1] = static_cast<Index>(count);
        if (overflow.size() > 0)
        {
#pragma omp atomic write
            overflowed = true;
        }
#pragma omp barrier
#pragma omp single
        {
            for (size_t u = 1; u < chunk_base.size(); ++u)
                chunk_base[u] += chunk_base[u - 1];
            if (overflowed)
            {
                // Headroom for the next steps' growth, so that the overflow is not repeated.
                const auto total = static_cast<size_t>(chunk_base.back());
                moved.reserve(total + total / 20);
                moved.resize(total);
            }
        }
        Index run = chunk_base[static_cast<size_t>(t)];
        for (Index q = begin; q < end; ++q)
        {
            run += list.offsets[static_cast<size_t>(q) + 1];
            list.offsets[static_cast<size_t>(q) + 1] = run;
        }
        if (overflowed)
        {
            std::int32_t* const to = moved.data() + chunk_base[static_cast<size_t>(t)];
            const size_t in_share = std::min(count, own_size);
            std::copy(own, own + in_share, to);
            overflow.copy_to(to + in_share);
        }
    }
    if (overflowed)
        list.indices = std::move(moved);
    else
    {
        // Close up the shares in thread order: no share overflowed, so each chunk's base is at
        // most its share's start and the move goes down, never over a later share.
        for (size_t u = 1; u + 1 < share.size() && u + 1 < chunk_base.size(); ++u)
        {
            const size_t from = share[u];
            const auto to = static_cast<size_t>(chunk_base[u]);
            const auto size = static_cast<size_t>(chunk_base[u + 1]) - to;
            if (from != to && size > 0)
                std::memmove(list.indices.data() + to, list.indices.data() + from,
                             size * sizeof(std::int32_t));
        }
        list.indices.resize(static_cast<size_t>(chunk_base.back()));
    }
    return list;
}

template <int Dim>
NeighborList brute_force_neighbor_list(std::span<const Vec<Dim>> points,
                                       std::span<const Vec<Dim>> queries, Real radius,
                                       Index skip_self_offset)
{
    NeighborList list;
    list.offsets.assign(queries.size() + 1, 0);
    for (std::size_t q = 0; q < queries.size(); ++q)
    {
        for (std::size_t j = 0; j < points.size(); ++j)
        {
            if (skip_self_offset >= 0 &&
                static_cast<Index>(j) == static_cast<Index>(q) + skip_self_offset)
                continue;
            if ((queries[q] - points[j]).squaredNorm() < radius * radius)
                list.indices.push_back(static_cast<std::int32_t>(j));
        }
        list.offsets[q + 1] = static_cast<Index>(list.indices.size());
    }
    return list;
}

template class CellGrid<2>;
template class CellGrid<3>;
template NeighborList build_neighbor_list<2>(const CellGrid<2>&, std::span<const Vec<2>>, Real,
                                             Index, NeighborList);
template NeighborList build_neighbor_list<3>(const CellGrid<3>&, std::span<const Vec<3>>, Real,
                                             Index, NeighborList);
template NeighborList brute_force_neighbor_list<2>(std::span<const Vec<2>>, std::span<const Vec<2>>,
                                                   Real, Index);
template NeighborList brute_force_neighbor_list<3>(std::span<const Vec<3>>, std::span<const Vec<3>>,
                                                   Real, Index);

} // namespace isph::neighbors
