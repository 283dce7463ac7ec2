// neighbors: uniform cell-linked list (cell size >= search radius) and CSR neighbour lists.
#pragma once

#include "isph/core/types.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

namespace isph::neighbors
{

/// Full neighbour list in CSR form: neighbours of query i are
/// indices[offsets[i] .. offsets[i+1]) (self excluded, no cap).
struct NeighborList
{
    std::vector<Index> offsets{0};
    std::vector<std::int32_t> indices;

    Index count(Index i) const
    {
        return offsets[static_cast<std::size_t>(i) + 1] - offsets[static_cast<std::size_t>(i)];
    }
};

/// Uniform grid over a box; points outside are clamped into the border cells (the caller keeps
/// particles inside the domain, see scheme's domain check).
template <int Dim> class CellGrid
{
public:
    CellGrid() = default;
    CellGrid(const Vec<Dim>& lo, const Vec<Dim>& hi, Real cell_size);

    /// Linear cell index of a point (x fastest).
    Index cell_of(const Vec<Dim>& x) const;
    Index cell_count() const { return cell_count_; }
    Real cell_size() const { return cell_size_; }
    const Vec<Dim>& lo() const { return lo_; }
    const Vec<Dim>& hi() const { return hi_; }
    /// True if x lies inside [lo, hi].
    bool contains(const Vec<Dim>& x) const;

    /// Counting-sort permutation of points[begin, end) by cell, the cells in Z (Morton) order
    /// of their coordinates: entry a is the offset (from begin) of the point that goes to
    /// position a. Stable within a cell. Z order keeps a particle's neighbours near it in
    /// memory in every direction (the linear x-fastest order puts the row above a whole grid
    /// row away), which the PPE's block Gauss-Seidel smoother and the caches need.
    std::vector<Index> sort_order(std::span<const Vec<Dim>> points) const;
    /// Position of linear cell c in the Z order (a permutation of 0 .. cell_count - 1).
    Index z_rank(Index c) const { return z_rank_[static_cast<std::size_t>(c)]; }

    /// Bin all points (each block may already be sorted; the bins are rebuilt from scratch).
    void bin(std::span<const Vec<Dim>> points);

    /// Call f(j, r_ij, r) for every binned point j with |x - x_j| < radius (radius <= cell size),
    /// r_ij = x - x_j. Includes j == the query itself if it was binned; callers skip it.
    template <class F> void for_each_near(const Vec<Dim>& x, Real radius, F&& f) const
    {
        std::array<Index, 3> c{0, 0, 0};
        for (int d = 0; d < Dim; ++d)
            c[d] = clamp_coordinate(x[d], d);
        const Real r2max = radius * radius;
        const Index zlo = Dim == 3 ? c[2] - 1 : 0, zhi = Dim == 3 ? c[2] + 1 : 0;
        for (Index cz = zlo; cz <= zhi; ++cz)
        {
            if (Dim == 3 && (cz < 0 || cz >= dims_[2]))
                continue;
            for (Index cy = c[1] - 1; cy <= c[1] + 1; ++cy)
            {
                if (cy < 0 || cy >= dims_[1])
                    continue;
                const Index x0 = std::max<Index>(c[0] - 1, 0);
                const Index x1 = std::min<Index>(c[0] + 1, dims_[0] - 1);
                const Index row = (cz * dims_[1] + cy) * dims_[0];
                // Cells x0..x1 of one row are contiguous in the binned list.
                const Index begin = cell_start_[static_cast<std::size_t>(row + x0)];
                const Index end = cell_start_[static_cast<std::size_t>(row + x1 + 1)];
                for (Index a = begin; a < end; ++a)
                {
                    const Index j = binned_[static_cast<std::size_t>(a)];
                    const Vec<Dim> r_ij = x - points_[static_cast<std::size_t>(j)];
                    const Real r2 = r_ij.squaredNorm();
                    if (r2 < r2max)
                        f(j, r_ij, std::sqrt(r2));
                }
            }
        }
    }

    /// Appends to `out` every binned point j != skip with |x - x_j| < radius (radius <= cell
    /// size), in the order for_each_near visits them, and returns how many. The list builder's
    /// fast path: every candidate is written and the count advanced by the test's outcome, with
    /// no branch on it (a third of the candidates pass, irregularly, so a branch on the test, as
    /// in for_each_near, is mispredicted at about that rate). `out` grows to hold all candidates
    /// of the 3^Dim cells before the loop. Its cell walk repeats for_each_near's on purpose:
    /// built on a shared helper returning the cells' runs, the neighbour phase is markedly
    /// slower.
    Index collect_near(const Vec<Dim>& x, Real radius, Index skip,
                       std::vector<std::int32_t>& out) const
    {
        return collect_near_into(x, radius, skip,
                                 [&out](Index bound)
                                 {
                                     if (out.size() < static_cast<std::size_t>(bound))
                                         out.resize(static_cast<std::size_t>(bound));
                                     return out.data();
                                 });
    }
    /// The same, written where reserve(bound) says: a pointer with room for `bound` entries, the
    /// candidates of the cells (the list builder passes its own storage when the bound fits, so
    /// the neighbours are written once, not collected and copied).
    template <class Reserve>
    Index collect_near_into(const Vec<Dim>& x, Real radius, Index skip, Reserve&& reserve) const
    {
        std::array<Index, 3> c{0, 0, 0};
        for (int d = 0; d < Dim; ++d)
            c[d] = clamp_coordinate(x[d], d);
        const Real r2max = radius * radius;
        // The runs of binned points of the (up to) 3^(Dim-1) rows of cells around x.
        std::array<Index, 9> run_begin{}, run_end{};
        int runs = 0;
        Index bound = 0;
        const Index zlo = Dim == 3 ? c[2] - 1 : 0, zhi = Dim == 3 ? c[2] + 1 : 0;
        for (Index cz = zlo; cz <= zhi; ++cz)
        {
            if (Dim == 3 && (cz < 0 || cz >= dims_[2]))
                continue;
            for (Index cy = c[1] - 1; cy <= c[1] + 1; ++cy)
            {
                if (cy < 0 || cy >= dims_[1])
                    continue;
                const Index x0 = std::max<Index>(c[0] - 1, 0);
                const Index x1 = std::min<Index>(c[0] + 1, dims_[0] - 1);
                const Index row = (cz * dims_[1] + cy) * dims_[0];
                run_begin[static_cast<std::size_t>(runs)] =
                    cell_start_[static_cast<std::size_t>(row + x0)];
                run_end[static_cast<std::size_t>(runs)] =
                    cell_start_[static_cast<std::size_t>(row + x1 + 1)];
                bound += run_end[static_cast<std::size_t>(runs)] -
                         run_begin[static_cast<std::size_t>(runs)];
                ++runs;
            }
        }
        std::int32_t* const dst = reserve(bound);
        const Index* const binned = binned_.data();
        const Vec<Dim>* const points = binned_points_.data();
        Index count = 0;
        for (int k = 0; k < runs; ++k)
            for (Index a = run_begin[static_cast<std::size_t>(k)];
                 a < run_end[static_cast<std::size_t>(k)]; ++a)
            {
                const Index j = binned[a];
                const Real r2 = (x - points[a]).squaredNorm();
                dst[count] = static_cast<std::int32_t>(j);
                count += static_cast<Index>((r2 < r2max) & (j != skip));
            }
        return count;
    }

private:
    Index clamp_coordinate(Real v, int d) const
    {
        Index k = static_cast<Index>(std::floor((v - lo_[d]) / cell_size_));
        return std::clamp<Index>(k, 0, dims_[d] - 1);
    }

    Vec<Dim> lo_ = Vec<Dim>::Zero();
    Vec<Dim> hi_ = Vec<Dim>::Zero();
    Real cell_size_ = 1;
    std::array<Index, 3> dims_{1, 1, 1};
    Index cell_count_ = 1;
    std::vector<std::int32_t> z_rank_{0}; ///< Z-order position of each linear cell
    std::vector<Index> cell_start_;       ///< size cell_count + 1
    std::vector<Index> binned_;           ///< point indices ordered by cell
    std::span<const Vec<Dim>> points_;    ///< the binned points (not owned)
    /// Their positions at bin() in binned order: the list builder reads its candidates
    /// contiguously instead of through binned_ (for_each_near reads the live points_).
    std::vector<Vec<Dim>> binned_points_;
};

/// Neighbour lists of the query points `queries` among the binned points of `grid` within
/// `radius`. If `skip_self_offset` >= 0, binned point (q + skip_self_offset) is skipped for
/// query q (queries are the binned points themselves). OpenMP over queries; the result does not
/// depend on the thread count.
///
/// `previous`, if given, is a list to be replaced (the last step's, stale once the points have
/// moved): the new list is written into its storage in place, each thread into a share sized
/// by the old list's counts over the same queries, and the shares are then closed up. So a
/// rebuild needs no second copy of the list as long as the new one fits in the old one's
/// capacity (5 % headroom is reserved); otherwise the entries past a thread's share go to
/// scratch blocks and the list is copied to new storage once.
template <int Dim>
NeighborList build_neighbor_list(const CellGrid<Dim>& grid, std::span<const Vec<Dim>> queries,
                                 Real radius, Index skip_self_offset, NeighborList previous = {});

/// Reference O(N^2) neighbour list for tests, same conventions, each list sorted ascending.
template <int Dim>
NeighborList brute_force_neighbor_list(std::span<const Vec<Dim>> points,
                                       std::span<const Vec<Dim>> queries, Real radius,
                                       Index skip_self_offset);

} // namespace isph::neighbors
