// linsolve: smoothed-aggregation AMG (Vanek, Mandel & Brezina 1996), used as a preconditioner:
// strength graph -> greedy aggregation -> tentative prolongator P0 (piecewise constant) ->
// Jacobi-smoothed P = (I - omega D^-1 A) P0 -> Galerkin coarse operator A_c = P^T A P, until a
// level is small enough for a dense LU. One apply is a V(0,2)-cycle with a multicolour block
// Gauss-Seidel smoother. Why hand-written: see amg.hpp.
#include "isph/linsolve/amg.hpp"

#include "isph/core/block_buffer.hpp"
#include "isph/core/error.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <tuple>
#include <utility>

#ifdef _OPENMP
#include <omp.h>
#endif

/// Forces a lambda inline: without it GCC leaves the smoother's per-entry lambdas of the
/// diagonal-first path as calls, which makes that path slower than the general one.
#define ISPH_INLINE_LAMBDA __attribute__((always_inline))

namespace isph::linsolve
{
namespace
{

using ConstVector = std::span<const Real>;
using Vector = std::span<Real>;

/// Largest coarsest level factored densely; a level that cannot be coarsened further and is
/// larger than this is "solved" by smoothing sweeps instead.
constexpr Index dense_limit = 1500;
/// Sweeps of that fallback.
constexpr int fallback_sweeps = 20;

template <class F> void for_each_index(Index n, F&& f)
{
#pragma omp parallel for schedule(static) if (n >= parallel_min_work())
    for (Index i = 0; i < n; ++i)
        f(i);
}

Real safe_pivot(Real d)
{
    return (std::isfinite(d) && d != 0) ? d : Real(1);
}

/// This thread's number and its team's size (0 and 1 outside a parallel region).
std::pair<int, int> thread_in_team()
{
#ifdef _OPENMP
    return {omp_get_thread_num(), omp_get_num_threads()};
#else
    return {0, 1};
#endif
}

/// Boundaries of `threads` contiguous shares of the rows [0, rows): share t is
/// [b[t], b[t + 1]). Fixed by the counts alone, so each row's place is reproducible.
std::vector<Index> row_shares(Index rows, int threads)
{
    std::vector<Index> b(us(threads) + 1);
    for (int t = 0; t <= threads; ++t)
        b[us(t)] = rows * t / threads;
    return b;
}

/// Per-thread scratch of the row builders: for each column, the row that last touched it and
/// where that entry sits in the thread's buffer.
struct RowScratch
{
    std::vector<Index> mark, pos;
    // Blocks rather than growing vectors: a vector's doubling holds up to 3x the rows at the
    // set-up's memory peak (massif, 3D dam break).
    BlockBuffer<ColumnIndex> cols;
    BlockBuffer<Real> values;
};

/// A CSR matrix built row by row in one pass: row(i, scratch) appends row i's entries to
/// scratch.cols / scratch.values (to scratch.cols only for a pattern: with_values = false, the
/// result then has no values, as the strength graphs, which are only read for their columns). Each
/// thread builds a fixed contiguous share of the rows into its own buffers, which are then copied
/// into place, so the result does not depend on the thread count (a row is always computed by the
/// same code in the same order). One pass rather than count-then-fill, which runs every row's
/// loops twice.
template <class RowFn>
CsrMatrix build_rows(Index rows, Index columns, Index expected_work, RowFn&& row,
                     bool with_values = true)
{
    CsrMatrix c;
    c.rows = rows;
    c.columns = columns;
    c.offsets.assign(us(rows) + 1, 0);
    std::vector<Index> first_row;
#pragma omp parallel if (expected_work >= parallel_min_work())
    {
        const auto [thread, threads] = thread_in_team();
#pragma omp single
        first_row = row_shares(rows, threads);
        // On this thread's stack, not in a shared array: the vectors' end pointers change at every
        // push_back and would share cache lines between threads (cell_grid.cpp).
        RowScratch own;
        own.mark.assign(us(columns), -1);
        own.pos.assign(us(columns), 0);
        for (Index i = first_row[us(thread)]; i < first_row[us(thread) + 1]; ++i)
        {
            const Index before = static_cast<Index>(own.cols.size());
            row(i, own);
            c.offsets[us(i) + 1] = static_cast<Index>(own.cols.size()) - before;
        }
#pragma omp barrier
#pragma omp single
        {
            for (Index i = 0; i < rows; ++i)
                c.offsets[us(i) + 1] += c.offsets[us(i)];
            c.cols.resize(us(c.offsets.back()));
            if (with_values)
                c.values.resize(us(c.offsets.back()));
        }
        const Index at = c.offsets[us(first_row[us(thread)])];
        own.cols.copy_to(c.cols.data() + at);
        if (with_values)
            own.values.copy_to(c.values.data() + at);
    }
    return c;
}

/// C = A B (Gustavson, two passes; each row on one thread, entries in order of first
/// appearance, sums in storage order: thread-count independent). Two passes rather than
/// build_rows: the product is the largest matrix of the set-up, and counting first allocates it
/// exactly (build_rows' growing per-thread buffers hold up to 3x its size at the peak, massif on
/// the 3D dam break; on one thread the two forms cost the same time).
template <class MatrixA> CsrMatrix multiply_matrices(const MatrixA& a, const CsrMatrix& b)
{
    CsrMatrix c;
    c.rows = a.rows;
    c.columns = b.columns;
    c.offsets.assign(us(a.rows) + 1, 0);
#pragma omp parallel if (a.nonzeros() >= parallel_min_work())
    {
        std::vector<Index> mark(us(b.columns), -1);
#pragma omp for schedule(static)
        for (Index i = 0; i < a.rows; ++i)
        {
            Index count = 0;
            for (Index p = a.offsets[us(i)]; p < a.offsets[us(i) + 1]; ++p)
            {
                const Index k = a.cols[us(p)];
                for (Index q = b.offsets[us(k)]; q < b.offsets[us(k) + 1]; ++q)
                {
                    const Index j = b.cols[us(q)];
                    if (mark[us(j)] != i)
                    {
                        mark[us(j)] = i;
                        ++count;
                    }
                }
            }
            c.offsets[us(i) + 1] = count;
        }
    }
    for (Index i = 0; i < a.rows; ++i)
        c.offsets[us(i) + 1] += c.offsets[us(i)];
    c.cols.resize(us(c.offsets.back()));
    c.values.resize(us(c.offsets.back()));
#pragma omp parallel if (a.nonzeros() >= parallel_min_work())
    {
        // Each entry is summed in double (sum[j]) and rounded to the stored precision once.
        std::vector<Index> mark(us(b.columns), -1);
        std::vector<Real> sum(us(b.columns), 0.0);
#pragma omp for schedule(static)
        for (Index i = 0; i < a.rows; ++i)
        {
            Index next = c.offsets[us(i)];
            for (Index p = a.offsets[us(i)]; p < a.offsets[us(i) + 1]; ++p)
            {
                const Index k = a.cols[us(p)];
                const Real v = a.values[us(p)];
                for (Index q = b.offsets[us(k)]; q < b.offsets[us(k) + 1]; ++q)
                {
                    const Index j = b.cols[us(q)];
                    if (mark[us(j)] != i)
                    {
                        mark[us(j)] = i;
                        c.cols[us(next)] = static_cast<ColumnIndex>(j);
                        sum[us(j)] = v * b.values[us(q)];
                        ++next;
                    }
                    else
                        sum[us(j)] += v * b.values[us(q)];
                }
            }
            for (Index e = c.offsets[us(i)]; e < next; ++e)
                c.values[us(e)] = sum[us(c.cols[us(e)])];
        }
    }
    return c;
}

/// A^T, columns ascending in each row of the result. Counting sort with one histogram per
/// thread over a fixed contiguous share of A's rows: entries of column c from thread t's rows
/// go after those of threads < t, so the order is that of the sequential sort for any thread
/// count.
CsrMatrix transpose(const CsrMatrix& a)
{
    CsrMatrix t;
    t.rows = a.columns;
    t.columns = a.rows;
    t.offsets.assign(us(a.columns) + 1, 0);
    t.cols.resize(a.cols.size());
    const bool with_values = !a.values.empty(); // a pattern transposes to a pattern
    t.values.resize(a.values.size());
    std::vector<std::vector<Index>> next;
    std::vector<Index> first_row;
#pragma omp parallel if (a.nonzeros() >= parallel_min_work())
    {
        const auto [thread, threads] = thread_in_team();
#pragma omp single
        {
            next.resize(us(threads));
            first_row = row_shares(a.rows, threads);
        }
        std::vector<Index>& count = next[us(thread)];
        count.assign(us(a.columns), 0);
        for (Index r = first_row[us(thread)]; r < first_row[us(thread) + 1]; ++r)
            for (Index p = a.offsets[us(r)]; p < a.offsets[us(r) + 1]; ++p)
                ++count[us(a.cols[us(p)])];
#pragma omp barrier
#pragma omp single
        {
            // Start of (column c, thread k): all of columns < c, then threads < k of column c.
            Index total = 0;
            for (Index c = 0; c < a.columns; ++c)
            {
                t.offsets[us(c)] = total;
                for (int k = 0; k < threads; ++k)
                {
                    const Index n = next[us(k)][us(c)];
                    next[us(k)][us(c)] = total;
                    total += n;
                }
            }
            t.offsets[us(a.columns)] = total;
        }
        for (Index r = first_row[us(thread)]; r < first_row[us(thread) + 1]; ++r)
            for (Index p = a.offsets[us(r)]; p < a.offsets[us(r) + 1]; ++p)
            {
                const Index q = count[us(a.cols[us(p)])]++;
                t.cols[us(q)] = r;
                if (with_values)
                    t.values[us(q)] = a.values[us(p)];
            }
    }
    return t;
}

/// Symmetrised strength graph (no values, no diagonal): j ~ i if |a_ij| >= theta max_k|a_ik|
/// or the same holds in row j for i. Kept as the directed graph S and its transpose rather than
/// their union: the union would be one more copy of the graph at the set-up's memory peak (3D
/// dam break, massif), and visiting S's row, then S^T's, gives the union's neighbours in the same
/// order of first appearance (a repeat is a neighbour already seen, which the aggregation
/// treats alike), so the aggregates are unchanged.
struct StrengthGraph
{
    CsrMatrix s, st;

    /// A row without strong connections of its own (a Dirichlet row: diagonal only) is
    /// isolated: left to the smoother, which solves it exactly. Aggregated with its neighbours it
    /// would tie the coarse correction to a value the row already fixes.
    bool isolated(Index i) const { return s.offsets[us(i)] == s.offsets[us(i) + 1]; }

    /// f(j) for each non-isolated neighbour j of a non-isolated row i, in the union's order
    /// (repeats possible); stops early when f returns false.
    template <class F> void for_each_neighbour(Index i, F&& f) const
    {
        if (isolated(i))
            return;
        for (const CsrMatrix* m : {&s, &st})
            for (Index p = m->offsets[us(i)]; p < m->offsets[us(i) + 1]; ++p)
            {
                const Index j = m->cols[us(p)];
                if (!isolated(j) && !f(j))
                    return;
            }
    }

    bool has_neighbour(Index i) const
    {
        bool any = false;
        for_each_neighbour(i,
                           [&](Index)
                           {
                               any = true;
                               return false;
                           });
        return any;
    }
};

template <class Matrix> StrengthGraph strength_graph(const Matrix& a, Real theta)
{
    // Directed strong connections (a pattern: no values).
    StrengthGraph g;
    g.s = build_rows(
        a.rows, a.rows, a.nonzeros(),
        [&](Index i, RowScratch& out)
        {
            Real max_off = 0;
            for (Index p = a.offsets[us(i)]; p < a.offsets[us(i) + 1]; ++p)
                if (a.cols[us(p)] != i && std::isfinite(a.values[us(p)]))
                    max_off = std::max(max_off, static_cast<Real>(std::abs(a.values[us(p)])));
            for (Index p = a.offsets[us(i)]; p < a.offsets[us(i) + 1]; ++p)
            {
                const Real v = std::abs(a.values[us(p)]);
                if (a.cols[us(p)] != i && v > 0 && v >= theta * max_off)
                {
                    out.cols.push_back(a.cols[us(p)]);
                }
            }
        },
        false);
    g.st = transpose(g.s);
    return g;
}

/// Greedy aggregation (Vanek et al. 1996, passes 1 and 2) on the strength graph, in row order.
/// Returns the aggregate of each row, -1 for an isolated row (no strong neighbour: left to the
/// smoother, its row of P is empty), and the number of aggregates.
Index aggregate(const StrengthGraph& g, std::vector<Index>& agg)
{
    const Index n = g.s.rows;
    constexpr Index free = -1, isolated = -2;
    agg.assign(us(n), free);
    Index count = 0;
    for (Index i = 0; i < n; ++i)
    {
        if (!g.has_neighbour(i))
        {
            agg[us(i)] = isolated;
            continue;
        }
        if (agg[us(i)] != free)
            continue;
        bool all_free = true;
        g.for_each_neighbour(i,
                             [&](Index j)
                             {
                                 all_free = agg[us(j)] == free;
                                 return all_free;
                             });
        if (!all_free)
            continue;
        agg[us(i)] = count;
        g.for_each_neighbour(i,
                             [&](Index j)
                             {
                                 agg[us(j)] = count;
                                 return true;
                             });
        ++count;
    }
    // Pass 2: a free row joins the aggregate of its first neighbour aggregated in pass 1 (every
    // free row has one, else pass 1 would have made it a root; the fallback is a singleton).
    const std::vector<Index> first = agg;
    for (Index i = 0; i < n; ++i)
    {
        if (agg[us(i)] != free)
            continue;
        g.for_each_neighbour(i,
                             [&](Index j)
                             {
                                 if (first[us(j)] < 0)
                                     return true;
                                 agg[us(i)] = first[us(j)];
                                 return false;
                             });
        if (agg[us(i)] == free)
            agg[us(i)] = count++;
    }
    for (Index i = 0; i < n; ++i)
        if (agg[us(i)] == isolated)
            agg[us(i)] = -1;
    return count;
}

/// Gershgorin bound of the spectral radius of D^-1 A: max_i sum_j |a_ij| / |a_ii|.
template <class Matrix> Real gershgorin_bound(const Matrix& a, const std::vector<Real>& inv_diag)
{
    Real rho = 0; // a maximum: the same for any order of evaluation
#pragma omp parallel for schedule(static)                                                          \
    reduction(max                                                                                  \
              : rho) if (a.nonzeros() >= parallel_min_work())
    for (Index i = 0; i < a.rows; ++i)
    {
        Real sum = 0;
        for (Index p = a.offsets[us(i)]; p < a.offsets[us(i) + 1]; ++p)
            if (std::isfinite(a.values[us(p)]))
                sum += std::abs(a.values[us(p)]);
        rho = std::max(rho, sum * std::abs(inv_diag[us(i)]));
    }
    return rho;
}

/// Sum of f(i) over [0, n) in fixed blocks of rows, each summed in row order, the blocks' sums
/// then added in block order: the same bits for any thread count.
template <class F> Real deterministic_sum(Index n, Index work, F&& f)
{
    constexpr Index block = 4096;
    const Index blocks = (n + block - 1) / block;
    std::vector<Real> partial(us(blocks), 0.0);
#pragma omp parallel for schedule(static) if (work >= parallel_min_work())
    for (Index q = 0; q < blocks; ++q)
    {
        Real sum = 0;
        for (Index i = q * block; i < std::min(n, (q + 1) * block); ++i)
            sum += f(i);
        partial[us(q)] = sum;
    }
    Real total = 0;
    for (const Real v : partial)
        total += v;
    return total;
}

/// Estimate of the spectral radius of D^-1 A: the largest modulus of the Ritz values of
/// `steps` Arnoldi steps (modified Gram-Schmidt) from a fixed start vector with every entry
/// non-zero (a hash of the row index in [0.5, 1.5) with alternating sign, so that both smooth and
/// oscillating modes are in it). Arnoldi rather than the power method: on the PPE matrices the
/// power iterate is still 5 % low after 30 products (1.53 against 1.61 on a 3D system of 0.8 M
/// rows), Arnoldi's largest Ritz value 4 % low after 12 steps and 1 % after 16 (docs/linsolve.md,
/// "AMG"); omega is insensitive to a few per cent of rho. Capped
/// by the Gershgorin bound. Same bits for any thread count (row-wise products, deterministic_sum;
/// the small Hessenberg problem is solved on the calling thread by Eigen). The Arnoldi loop is
/// written here rather than taken from an eigensolver library (ARPACK, Spectra) because the
/// hierarchy must not depend on the thread count, which needs these fixed-block reductions.
template <class Matrix>
Real arnoldi_spectral_radius(const Matrix& a, const std::vector<Real>& inv_diag, int steps,
                             Real bound)
{
    const Index n = a.rows;
    const int m = static_cast<int>(std::min<Index>(steps, n));
    if (m <= 0)
        return bound;
    auto dot = [&](const std::vector<Real>& x, const std::vector<Real>& y)
    { return deterministic_sum(n, n, [&](Index i) { return x[us(i)] * y[us(i)]; }); };
    std::vector<std::vector<Real>> basis(us(m) + 1);
    basis[0].resize(us(n));
    for (Index i = 0; i < n; ++i)
    {
        const auto hash = (static_cast<std::uint64_t>(i) * 2654435761u) % 1024u;
        basis[0][us(i)] = (0.5 + static_cast<Real>(hash) / 1024.0) * ((i & 1) != 0 ? -1.0 : 1.0);
    }
    const Real start = std::sqrt(dot(basis[0], basis[0]));
    for (auto& v : basis[0])
        v /= start;
    Eigen::MatrixXd h = Eigen::MatrixXd::Zero(m + 1, m);
    int done = 0;
    for (int k = 0; k < m; ++k)
    {
        auto& w = basis[us(k) + 1];
        w.resize(us(n));
        const auto& v = basis[us(k)];
#pragma omp parallel for schedule(static) if (a.nonzeros() >= parallel_min_work())
        for (Index i = 0; i < n; ++i)
        {
            Real sum = 0;
            for (Index p = a.offsets[us(i)]; p < a.offsets[us(i) + 1]; ++p)
                sum += static_cast<Real>(a.values[us(p)]) * v[us(a.cols[us(p)])];
            w[us(i)] = inv_diag[us(i)] * sum;
        }
        for (int j = 0; j <= k; ++j)
        {
            const Real hjk = dot(w, basis[us(j)]);
            h(j, k) = hjk;
            const auto& vj = basis[us(j)];
            for_each_index(n, [&](Index i) { w[us(i)] -= hjk * vj[us(i)]; });
        }
        const Real norm = std::sqrt(dot(w, w));
        h(k + 1, k) = norm;
        done = k + 1;
        if (!(norm > 1e-12 * std::abs(h(k, k))) || !std::isfinite(norm))
            break; // an invariant subspace: its Ritz values are eigenvalues
        for_each_index(n, [&](Index i) { w[us(i)] /= norm; });
    }
    const Eigen::MatrixXd square = h.topLeftCorner(done, done);
    const Eigen::EigenSolver<Eigen::MatrixXd> ritz(square, false);
    if (ritz.info() != Eigen::Success)
        return bound;
    const Real rho = ritz.eigenvalues().cwiseAbs().maxCoeff();
    // The eigenvalues of D^-1 A average tr(D^-1 A) / n = 1 (unit diagonal), so rho >= 1: a
    // smaller estimate (a start vector nearly orthogonal to the top modes) is raised to 1.
    return std::isfinite(rho) ? std::clamp(rho, std::min<Real>(1, bound), bound) : bound;
}

/// Smoothed prolongator P = (I - omega D^-1 A) P0, P0 the aggregate indicator (rows of
/// isolated nodes of P0 are empty). omega = weight / rho, rho the spectral radius of D^-1 A (an
/// estimate: arnoldi_spectral_radius, or the Gershgorin bound).
template <class Matrix>
CsrMatrix smoothed_prolongator(const Matrix& a, const std::vector<Real>& inv_diag,
                               const std::vector<Index>& agg, Index aggregates, Real weight,
                               Real tau, Real rho)
{
    const Real omega = rho > 0 ? weight / rho : 0;
    return build_rows(a.rows, aggregates, a.nonzeros(),
                      [&](Index i, RowScratch& s)
                      {
                          auto add = [&](Index c, Real v)
                          {
                              if (s.mark[us(c)] != i)
                              {
                                  s.mark[us(c)] = i;
                                  s.pos[us(c)] = static_cast<Index>(s.cols.size());
                                  s.cols.push_back(static_cast<ColumnIndex>(c));
                                  s.values.push_back(v);
                              }
                              else
                                  s.values[us(s.pos[us(c)])] += v;
                          };
                          const std::size_t start = s.cols.size();
                          if (agg[us(i)] >= 0)
                              add(agg[us(i)], 1.0);
                          const Real w = omega * inv_diag[us(i)];
                          for (Index q = a.offsets[us(i)]; q < a.offsets[us(i) + 1]; ++q)
                          {
                              const Index c = agg[us(a.cols[us(q)])];
                              if (c >= 0)
                                  add(c, -w * a.values[us(q)]);
                          }
                          // Truncation (Stueben 2001, sec. 7.2.4): entries below tau max_j |p_ij|
                          // are dropped and the kept ones scaled to keep the row sum, so P
                          // still interpolates constants exactly. It thins P, R and the coarse
                          // operators: the Galerkin product is most of the set-up in 3D.
                          if (tau > 0 && s.cols.size() > start)
                          {
                              Real big = 0, sum = 0, kept = 0;
                              for (std::size_t e = start; e < s.cols.size(); ++e)
                              {
                                  big = std::max(big, std::abs(s.values[e]));
                                  sum += s.values[e];
                              }
                              std::size_t to = start;
                              for (std::size_t e = start; e < s.cols.size(); ++e)
                                  if (std::abs(s.values[e]) >= tau * big)
                                  {
                                      s.cols[to] = s.cols[e];
                                      s.values[to] = s.values[e];
                                      kept += s.values[e];
                                      ++to;
                                  }
                              s.cols.truncate(to);
                              s.values.truncate(to);
                              if (kept != 0)
                                  for (std::size_t e = start; e < to; ++e)
                                      s.values[e] *= sum / kept;
                          }
                      });
}

double seconds_since(std::chrono::steady_clock::time_point& t)
{
    const auto now = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(now - t).count();
    t = now;
    return s;
}

/// True if every row's first entry is its diagonal (the smoother's fast path).
template <class Matrix> bool diagonal_first(const Matrix& a)
{
    for (Index i = 0; i < a.rows; ++i)
        if (a.offsets[us(i)] == a.offsets[us(i) + 1] || a.cols[us(a.offsets[us(i)])] != i)
            return false;
    return true;
}

/// 1 / a_ii per row. `first` (diagonal_first(a)): every row's diagonal is its first entry, the
/// only one of its column (columns are unique per row), so it is read there, not searched for:
/// the same value (0 + a_ii is a_ii exactly) for much less than the search costs (the pass runs at
/// every refresh of a kept hierarchy).
template <class Matrix> std::vector<Real> inverse_diagonal(const Matrix& a, bool first)
{
    std::vector<Real> d(us(a.rows));
    if (first)
    {
        for_each_index(a.rows,
                       [&](Index i)
                       {
                           const Real diagonal = a.values[us(a.offsets[us(i)])];
                           d[us(i)] = 1 / safe_pivot(diagonal);
                       });
        return d;
    }
    for_each_index(a.rows,
                   [&](Index i)
                   {
                       Real diagonal = 0;
                       for (Index p = a.offsets[us(i)]; p < a.offsets[us(i) + 1]; ++p)
                           if (a.cols[us(p)] == i)
                               diagonal += a.values[us(p)];
                       d[us(i)] = 1 / safe_pivot(diagonal);
                   });
    return d;
}

/// The smoother's schedule of one level (colour_blocks): the blocks colour by colour and where
/// each colour starts; for each block, the 8-row groups of x outside it that its rows read
/// (remote_lines[remote_offsets[q] .. remote_offsets[q + 1]), prefetched by the sweep).
struct SweepSchedule
{
    std::vector<Index> block_order, colour_start;
    std::vector<Index> remote_offsets;
    std::vector<ColumnIndex> remote_lines;
};

/// The smoother's blocks coloured so that no two blocks of a colour are coupled (neither reads
/// a row of the other): greedy, in block order, each block taking the smallest colour none of
/// its lower-numbered neighbours has. Returns the blocks colour by colour (ascending within a
/// colour), where each colour starts, and each block's remote lines. Depends on the pattern of
/// A alone, so it is the same for any thread count. One pass over the entries (their block
/// couplings, per block in parallel); the colouring itself is over the blocks, a few hundred per
/// 10^5 rows.
template <class Matrix> SweepSchedule colour_blocks(const Matrix& a, Index block_rows)
{
    const Index n = a.rows, blocks = (n + block_rows - 1) / block_rows;
    // block_rows is a power of two (AmgHierarchy::smoother_block_rows).
    const int block_shift = std::countr_zero(static_cast<std::uint64_t>(block_rows));
    // reads[q]: the other blocks whose rows block q's rows read, each once; remote[q]: the
    // first row of each 8-row group (a cache line of x, if x is line-aligned) outside block q
    // that its rows read, each once, in order of first appearance.
    std::vector<std::vector<Index>> reads(us(blocks));
    std::vector<std::vector<ColumnIndex>> remote(us(blocks));
#pragma omp parallel if (a.nonzeros() >= parallel_min_work())
    {
        std::vector<Index> seen(us(blocks), -1);
        std::vector<Index> seen_line(us(n / 8 + 1), -1);
#pragma omp for schedule(dynamic, 4)
        for (Index q = 0; q < blocks; ++q)
        {
            const Index first = q * block_rows, end = std::min(n, first + block_rows);
            for (Index p = a.offsets[us(first)]; p < a.offsets[us(end)]; ++p)
            {
                const Index j = static_cast<Index>(a.cols[us(p)]);
                if (j >= first && j < end)
                    continue;
                // A shift, not a division: a 64-bit division by the run-time block size per
                // entry is a large part of the cost of refreshing a kept hierarchy.
                const Index other = j >> block_shift;
                if (seen[us(other)] != q)
                {
                    seen[us(other)] = q;
                    reads[us(q)].push_back(other);
                }
                if (seen_line[us(j / 8)] != q)
                {
                    seen_line[us(j / 8)] = q;
                    remote[us(q)].push_back(static_cast<ColumnIndex>(j / 8 * 8));
                }
            }
        }
    }
    // Couplings either way: q reads o, or o reads q.
    std::vector<std::vector<Index>> coupled(us(blocks));
    for (Index q = 0; q < blocks; ++q)
        for (const Index o : reads[us(q)])
        {
            coupled[us(q)].push_back(o);
            coupled[us(o)].push_back(q);
        }
    std::vector<Index> colour(us(blocks), -1);
    std::vector<Index> taken; // taken[c] == q: colour c is a lower neighbour's of block q
    Index colours = 0;
    for (Index q = 0; q < blocks; ++q)
    {
        for (const Index o : coupled[us(q)])
            if (o < q)
            {
                const Index c = colour[us(o)];
                if (static_cast<Index>(taken.size()) <= c)
                    taken.resize(us(c) + 1, -1);
                taken[us(c)] = q;
            }
        Index c = 0;
        while (c < static_cast<Index>(taken.size()) && taken[us(c)] == q)
            ++c;
        colour[us(q)] = c;
        colours = std::max(colours, c + 1);
    }
    std::vector<Index> start(us(colours) + 1, 0), order(us(blocks));
    for (Index q = 0; q < blocks; ++q)
        ++start[us(colour[us(q)]) + 1];
    for (Index c = 0; c < colours; ++c)
        start[us(c) + 1] += start[us(c)];
    std::vector<Index> at(start.begin(), start.end() - 1);
    for (Index q = 0; q < blocks; ++q)
        order[us(at[us(colour[us(q)])]++)] = q;
    SweepSchedule schedule{std::move(order), std::move(start), {}, {}};
    schedule.remote_offsets.assign(us(blocks) + 1, 0);
    for (Index q = 0; q < blocks; ++q)
        schedule.remote_offsets[us(q) + 1] =
            schedule.remote_offsets[us(q)] + static_cast<Index>(remote[us(q)].size());
    schedule.remote_lines.reserve(us(schedule.remote_offsets.back()));
    for (const auto& lines : remote)
        schedule.remote_lines.insert(schedule.remote_lines.end(), lines.begin(), lines.end());
    return schedule;
}

/// Moves a schedule into its level (AmgHierarchy::Level, private: deduced here).
template <class Level> void install(Level& l, SweepSchedule&& schedule)
{
    l.block_order = std::move(schedule.block_order);
    l.colour_start = std::move(schedule.colour_start);
    l.remote_offsets = std::move(schedule.remote_offsets);
    l.remote_lines = std::move(schedule.remote_lines);
}

} // namespace

AmgHierarchy::AmgHierarchy(CsrMatrixRef a, const AmgOptions& options)
    : options_(options), fine_nonzeros_(a.nonzeros())
{
    if (a.rows() != a.columns())
        throw InputError("amg: matrix is " + std::to_string(a.rows()) + " x " +
                         std::to_string(a.columns()) + ", must be square");
    levels_.reserve(us(options_.max_levels));
    levels_.emplace_back();
    levels_.back().a = a;
    auto clock = std::chrono::steady_clock::now();
    while (true)
    {
        Level& l = levels_.back();
        set_up_smoother(l, levels_.size() > 1);
        const Index n = l.a->rows();
        times_.coarse += seconds_since(clock);
        if (n <= options_.max_coarse || static_cast<int>(levels_.size()) >= options_.max_levels)
            break;
        std::vector<Index> agg;
        const Index aggregates = aggregate(
            l.a->visit([&](const auto& m) { return strength_graph(m, options_.strength); }), agg);
        times_.aggregation += seconds_since(clock);
        if (aggregates == 0 || aggregates > n - n / 10) // no coarsening left
            break;
        l.smoothing_rho = l.a->visit(
            [&](const auto& m)
            {
                const Real bound = gershgorin_bound(m, l.inv_diag);
                return options_.spectral_radius_iterations > 0
                           ? arnoldi_spectral_radius(m, l.inv_diag,
                                                     options_.spectral_radius_iterations, bound)
                           : bound;
            });
        l.p = l.a->visit(
            [&](const auto& m)
            {
                return smoothed_prolongator(m, l.inv_diag, agg, aggregates,
                                            options_.prolongation_weight, options_.truncation,
                                            l.smoothing_rho);
            });
        l.r = transpose(l.p);
        times_.prolongator += seconds_since(clock);
        CsrMatrix coarse = multiply_matrices(
            l.r, l.a->visit([&](const auto& m) { return multiply_matrices(m, l.p); }));
        times_.galerkin += seconds_since(clock);
        levels_.emplace_back();
        levels_.back().a_owned = std::move(coarse);
        levels_.back().a = levels_.back().a_owned;
    }
    if (levels_.back().a->rows() <= dense_limit)
        factor_coarse(*levels_.back().a);
    times_.coarse += seconds_since(clock);
}

void AmgHierarchy::set_up_smoother(Level& l, bool coarse) const
{
    const bool first = l.a->visit([](const auto& m) { return diagonal_first(m); });
    l.inv_diag = l.a->visit([&](const auto& m) { return inverse_diagonal(m, first); });
    l.diagonal_first = options_.diagonal_first_path && first;
    l.block_rows = smoother_block_rows(l.a->rows());
    install(l, l.a->visit([&](const auto& m) { return colour_blocks(m, l.block_rows); }));
    const auto n = us(l.a->rows());
    l.res.resize(n);
    if (coarse) // the finest level's right-hand side and iterate are the caller's
    {
        l.x.resize(n);
        l.b.resize(n);
    }
}

AmgHierarchy::AmgHierarchy(AmgState state, const AmgOptions& options) : options_(options)
{
    const std::size_t coarse = state.coarse_operators.size();
    if (coarse == 0 || state.prolongators.size() != coarse)
        throw InputError("amg restore: " + std::to_string(coarse) + " coarse operators and " +
                         std::to_string(state.prolongators.size()) +
                         " prolongators; need as many of each, at least one");
    auto check_shape = [](const CsrMatrix& m, const char* what, std::size_t k)
    {
        if (m.offsets.size() != us(m.rows) + 1 || m.offsets.front() != 0 ||
            m.cols.size() != us(m.offsets.back()) || m.values.size() != m.cols.size() ||
            !std::is_sorted(m.offsets.begin(), m.offsets.end()))
            throw InputError(std::string("amg restore: ") + what + " " + std::to_string(k) +
                             " is not a consistent CSR matrix");
        for (const ColumnIndex c : m.cols)
            if (c < 0 || c >= m.columns)
                throw InputError(std::string("amg restore: ") + what + " " + std::to_string(k) +
                                 " has a column outside its " + std::to_string(m.columns));
    };
    for (std::size_t k = 0; k < coarse; ++k)
    {
        const CsrMatrix& a = state.coarse_operators[k];
        const CsrMatrix& p = state.prolongators[k];
        check_shape(a, "coarse operator", k + 1);
        check_shape(p, "prolongator", k);
        if (a.rows != a.columns || p.columns != a.rows ||
            (k > 0 && p.rows != state.coarse_operators[k - 1].rows))
            throw InputError("amg restore: the shapes of level " + std::to_string(k) + " and " +
                             std::to_string(k + 1) + " do not match");
    }
    levels_.reserve(coarse + 1);
    levels_.emplace_back(); // the finest: its matrix comes with refresh_finest
    for (std::size_t k = 0; k < coarse; ++k)
    {
        levels_.back().p = std::move(state.prolongators[k]);
        levels_.back().r = transpose(levels_.back().p);
        levels_.emplace_back();
        Level& l = levels_.back();
        l.a_owned = std::move(state.coarse_operators[k]);
        l.a = l.a_owned;
        set_up_smoother(l, true);
    }
    if (levels_.back().a->rows() <= dense_limit)
        factor_coarse(*levels_.back().a);
}

AmgState AmgHierarchy::state() const
{
    AmgState s;
    for (int k = 0; k + 1 < levels(); ++k)
    {
        s.prolongators.push_back(prolongator(k));
        s.coarse_operators.push_back(coarse_operator(k + 1));
    }
    return s;
}

const CsrMatrix& AmgHierarchy::coarse_operator(int k) const
{
    if (k < 1 || k >= levels())
        throw InputError("amg: no coarse level " + std::to_string(k) + " (levels 1 to " +
                         std::to_string(levels() - 1) + ")");
    return levels_[us(k)].a_owned;
}

const CsrMatrix& AmgHierarchy::prolongator(int k) const
{
    if (k < 0 || k + 1 >= levels())
        throw InputError("amg: no prolongator of level " + std::to_string(k) + " (levels 0 to " +
                         std::to_string(levels() - 2) + ")");
    return levels_[us(k)].p;
}

bool AmgHierarchy::refresh_finest(CsrMatrixRef a_ref, std::span<const Index> old_row)
{
    if (levels_.size() < 2)
        return false;
    struct Shape // the new matrix's shape; its values are read through a_ref
    {
        Index rows, columns;
    } a{a_ref.rows(), a_ref.columns()};
    if (a.rows != a.columns || static_cast<Index>(old_row.size()) != a.rows)
        throw InputError("amg refresh: matrix is " + std::to_string(a.rows) + " x " +
                         std::to_string(a.columns) + " with " + std::to_string(old_row.size()) +
                         " row mappings, must be square with one mapping per row");
    auto clock = std::chrono::steady_clock::now();
    Level& l = levels_.front();
    const CsrMatrix& p_old = l.p;
    for (const Index r : old_row)
        if (r >= p_old.rows)
            throw InputError("amg refresh: row mapping " + std::to_string(r) +
                             " is beyond the old matrix's " + std::to_string(p_old.rows) + " rows");
    // Gather the prolongator's rows in the new numbering (row by row, so thread-count
    // independent), then its transpose.
    CsrMatrix p;
    p.rows = a.rows;
    p.columns = p_old.columns;
    p.offsets.assign(us(a.rows) + 1, 0);
    for_each_index(a.rows,
                   [&](Index i)
                   {
                       const Index r = old_row[us(i)];
                       p.offsets[us(i) + 1] =
                           r < 0 ? 0 : p_old.offsets[us(r) + 1] - p_old.offsets[us(r)];
                   });
    for (Index i = 0; i < a.rows; ++i)
        p.offsets[us(i) + 1] += p.offsets[us(i)];
    p.cols.resize(us(p.offsets.back()));
    p.values.resize(us(p.offsets.back()));
    for_each_index(a.rows,
                   [&](Index i)
                   {
                       const Index r = old_row[us(i)];
                       if (r < 0)
                           return;
                       const auto from = p_old.offsets[us(r)], to = p_old.offsets[us(r) + 1];
                       std::copy(p_old.cols.begin() + from, p_old.cols.begin() + to,
                                 p.cols.begin() + p.offsets[us(i)]);
                       std::copy(p_old.values.begin() + from, p_old.values.begin() + to,
                                 p.values.begin() + p.offsets[us(i)]);
                   });
    l.p = std::move(p);
    l.r = transpose(l.p);
    l.a = a_ref;
    // Diagonals, block size and colouring of the new matrix, as a build sets them up (the
    // residual scratch is written before it is read, so its old values do not matter).
    set_up_smoother(l, false);
    fine_nonzeros_ = a_ref.nonzeros();
    times_.prolongator += seconds_since(clock);
    return true;
}

std::vector<Index> AmgHierarchy::level_rows() const
{
    std::vector<Index> rows;
    for (const auto& l : levels_)
        rows.push_back(l.a ? l.a->rows() : l.p.rows); // a restored finest level: P's rows
    return rows;
}

Real AmgHierarchy::operator_complexity() const
{
    Real total = 0;
    for (const auto& l : levels_)
        total += static_cast<Real>(l.a->nonzeros());
    return fine_nonzeros_ > 0 ? total / static_cast<Real>(fine_nonzeros_) : 1;
}

void AmgHierarchy::factor_coarse(CsrMatrixRef a_ref)
{
    const Index n = a_ref.rows();
    coarse_n_ = n;
    lu_.assign(us(n * n), 0.0);
    pivot_.resize(us(n));
    a_ref.visit(
        [&](const auto& a)
        {
            for (Index i = 0; i < n; ++i)
                for (Index p = a.offsets[us(i)]; p < a.offsets[us(i) + 1]; ++p)
                    lu_[us(i * n + a.cols[us(p)])] += a.values[us(p)];
        });
    Real scale = 0;
    for (const Real v : lu_)
        scale = std::max(scale, std::isfinite(v) ? std::abs(v) : Real(0));
    for (Index k = 0; k < n; ++k)
    {
        Index best = k;
        for (Index i = k + 1; i < n; ++i)
            if (std::abs(lu_[us(i * n + k)]) > std::abs(lu_[us(best * n + k)]))
                best = i;
        pivot_[us(k)] = best;
        if (best != k)
            for (Index j = 0; j < n; ++j)
                std::swap(lu_[us(k * n + j)], lu_[us(best * n + j)]);
        Real& d = lu_[us(k * n + k)];
        // A (numerically) singular coarse operator: keep going with a regularised pivot; the
        // V-cycle is then a poorer but still fixed linear preconditioner.
        if (!(std::abs(d) > 1e-14 * scale))
            d = scale > 0 ? scale : Real(1);
        const Real inv = 1 / d;
        for (Index i = k + 1; i < n; ++i)
        {
            Real& l = lu_[us(i * n + k)];
            if (l == 0)
                continue;
            l *= inv;
            for (Index j = k + 1; j < n; ++j)
                lu_[us(i * n + j)] -= l * lu_[us(k * n + j)];
        }
    }
}

void AmgHierarchy::solve_coarse(ConstVector b, Vector x) const
{
    const Index n = coarse_n_;
    std::copy(b.begin(), b.end(), x.begin());
    for (Index k = 0; k < n; ++k)
        if (pivot_[us(k)] != k)
            std::swap(x[us(k)], x[us(pivot_[us(k)])]);
    for (Index i = 0; i < n; ++i)
    {
        Real sum = x[us(i)];
        for (Index j = 0; j < i; ++j)
            sum -= lu_[us(i * n + j)] * x[us(j)];
        x[us(i)] = sum;
    }
    for (Index i = n - 1; i >= 0; --i)
    {
        Real sum = x[us(i)];
        for (Index j = i + 1; j < n; ++j)
            sum -= lu_[us(i * n + j)] * x[us(j)];
        x[us(i)] = sum / lu_[us(i * n + i)];
    }
}

Index AmgHierarchy::smoother_block_rows(Index rows)
{
    // Blocks of one colour are uncoupled and swept at once, each in place and in row order.
    // 512 rows on large levels; smaller levels get smaller blocks, so that their colours hold
    // enough blocks for the threads to share (sweep_pays_in_parallel). In 512-row blocks the 2D
    // flume's finest level at dp 0.01 m (6 567 rows) has 13 blocks in 5 colours and is swept on
    // one thread; in 128-row blocks (52, 6 colours) two threads share it and the V-cycle is
    // faster (docs/linsolve.md, "AMG").
    Index block = 512;
    while (block > 128 && rows < 32 * block)
        block /= 2;
    return block;
}

bool AmgHierarchy::sweep_pays_in_parallel(const Level& l)
{
#ifdef _OPENMP
    const Index threads = omp_get_max_threads();
#else
    const Index threads = 1;
#endif
    // The sweep's critical path, in blocks: each colour takes as long as its largest share.
    // A coarse level of a few blocks per colour leaves threads idle at every colour's barrier,
    // and the threads' x values then cross between caches: the 2D dam break's level 1 (6 blocks
    // in 5 colours) sweeps slower on two threads than on one (docs/linsolve.md, "AMG"). In
    // parallel only where the path is at most 1/1.75 of the blocks (level 1 of the 2D flume,
    // 2 colours of 3 blocks, 1.5x by the count, gains nothing on two threads). Either way the
    // same bits.
    const Index colours = static_cast<Index>(l.colour_start.size()) - 1;
    Index path = 0;
    for (Index c = 0; c < colours; ++c)
        path += (l.colour_start[us(c) + 1] - l.colour_start[us(c)] + threads - 1) / threads;
    const Index blocks = static_cast<Index>(l.block_order.size());
    return threads > 1 && 4 * blocks >= 7 * path;
}

void AmgHierarchy::smooth(const Level& l, ConstVector b, Vector x, bool backward,
                          SweepStart start) const
{
    l.a->visit([&](const auto& a) { smooth_with(a, l, b, x, backward, start); });
}

template <class Matrix>
void AmgHierarchy::smooth_with(const Matrix& a, const Level& l, ConstVector b, Vector x,
                               bool backward, SweepStart start) const
{
    const Index n = a.rows;
    const auto clock = std::chrono::steady_clock::now();
    const Index colours = static_cast<Index>(l.colour_start.size()) - 1;
    // Multicolour block Gauss-Seidel: the colours one after the other (backward: in reverse),
    // the blocks of a colour at once, each swept in place. Blocks of a colour are uncoupled, so
    // every row reads the current values of all its columns: a true Gauss-Seidel sweep in the
    // order colour, block, row, whatever the thread count, and the backward sweep is the exact
    // reverse of the forward one (so V(1,1) is symmetric). Multicolour rather than all blocks at
    // once regardless of coupling (block Jacobi between blocks): that form reads the other
    // blocks' values from a copy made before the sweep, and choosing per entry between the copy
    // and x makes its sweep far costlier than a product on one thread (docs/linsolve.md, "AMG",
    // "Why multicolour"). Each thread takes the same share of every colour's blocks (its fraction
    // of them, in block order), so the rows a thread writes stay near the rows the products give
    // it (balanced_rows) and in its own cache.
#pragma omp parallel if (a.nonzeros() >= parallel_min_work() && sweep_pays_in_parallel(l))
    {
        const auto [thread, threads] = thread_in_team();
        if (start == SweepStart::zero)
        {
            const auto [from, to] = balanced_rows(a.offsets.data(), n, thread, threads);
            std::fill(x.begin() + from, x.begin() + to, Real(0));
#pragma omp barrier
        }
        for (Index step = 0; step < colours; ++step)
        {
            const Index c = backward ? colours - 1 - step : step;
            const Index colour_first = l.colour_start[us(c)];
            const Index count = l.colour_start[us(c) + 1] - colour_first;
            const Index mine_begin = colour_first + count * thread / threads;
            const Index mine_end = colour_first + count * (thread + 1) / threads;
            for (Index e = mine_begin; e < mine_end; ++e)
            {
                const Index k = l.block_order[us(backward ? mine_end - 1 - (e - mine_begin) : e)];
                // The arrays' addresses are read here, inside the parallel loop: read from the
                // enclosing frame, GCC reloaded them for every entry.
                const Index* const offsets = a.offsets.data();
                const ColumnIndex* const cols = a.cols.data();
                const auto* const values = a.values.data();
                const Real* const inv_diag = l.inv_diag.data();
                const Real* const bs = b.data();
                Real* const xs = x.data();
                const Index begin = k * l.block_rows;
                const Index size = std::min(l.block_rows, n - begin);
                // With other threads, the x values this block reads outside itself were mostly
                // written by the previous colours, some by another thread: each such cache line
                // is a transfer between cores (bench/core_transfer.cpp measures one), which the
                // sweep's chain of rows cannot hide. Asked for all at once at the block's start,
                // they arrive together (a hint only: the loads below read whatever x holds then).
                // It shortens the sweep when the cores are far apart and changes nothing when
                // they are near (docs/linsolve.md, "AMG").
                if (threads > 1)
                    for (Index e = l.remote_offsets[us(k)]; e < l.remote_offsets[us(k) + 1]; ++e)
                        __builtin_prefetch(xs + l.remote_lines[us(e)]);
                // Four partial sums (in a fixed order, so deterministic) shorten each row's chain
                // of additions. The backward sweep also walks each row's entries backwards: memory
                // is then read in one descending stream, which the hardware prefetcher follows
                // (rows descending with entries ascending are several times slower on the 3D
                // PPE). The four sums are named scalars, not an array indexed by position: an
                // indexed array stays in memory and chains every entry through a store and a
                // reload.
                auto term = [&](Index i, Index p)
                {
                    const Index j = cols[p];
                    return j == i ? Real(0) : values[p] * xs[j];
                };
                auto row = [&](Index i, bool descending)
                {
                    Real s0 = bs[i], s1 = 0, s2 = 0, s3 = 0;
                    const Index first = offsets[i], last = offsets[i + 1];
                    if (descending)
                    {
                        Index p = last - 1;
                        for (; p - 3 >= first; p -= 4)
                        {
                            s0 -= term(i, p);
                            s1 -= term(i, p - 1);
                            s2 -= term(i, p - 2);
                            s3 -= term(i, p - 3);
                        }
                        for (; p >= first; --p)
                            s0 -= term(i, p);
                    }
                    else
                    {
                        Index p = first;
                        for (; p + 4 <= last; p += 4)
                        {
                            s0 -= term(i, p);
                            s1 -= term(i, p + 1);
                            s2 -= term(i, p + 2);
                            s3 -= term(i, p + 3);
                        }
                        for (; p < last; ++p)
                            s0 -= term(i, p);
                    }
                    xs[i] = ((s0 + s1) + (s2 + s3)) * inv_diag[i];
                };
                // Rows whose diagonal is their first entry (the PPE assembles them so): the same
                // sums without the diagonal's test, each entry in the same partial sum as in row(),
                // which adds an exact 0 for the diagonal, so the bits are the same. The test and
                // select per entry are a sizeable part of a V-cycle on the PPE (docs/linsolve.md,
                // "AMG").
                auto off_diagonal = [&](Index p) ISPH_INLINE_LAMBDA
                { return values[p] * xs[cols[p]]; };
                auto row_diagonal_first = [&](Index i, bool descending) ISPH_INLINE_LAMBDA
                {
                    Real s0 = bs[i], s1 = 0, s2 = 0, s3 = 0;
                    const Index first = offsets[i], last = offsets[i + 1];
                    if (descending)
                    {
                        Index p = last - 1;
                        for (; p - 3 > first; p -= 4)
                        {
                            s0 -= off_diagonal(p);
                            s1 -= off_diagonal(p - 1);
                            s2 -= off_diagonal(p - 2);
                            s3 -= off_diagonal(p - 3);
                        }
                        if (p - 3 == first) // row()'s last group: p, p-1, p-2 and the diagonal
                        {
                            s0 -= off_diagonal(p);
                            s1 -= off_diagonal(p - 1);
                            s2 -= off_diagonal(p - 2);
                        }
                        else
                            for (; p > first; --p)
                                s0 -= off_diagonal(p);
                    }
                    // row()'s first group: the diagonal, then s1, s2, s3
                    else if (last - first >= 4)
                    {
                        s1 -= off_diagonal(first + 1);
                        s2 -= off_diagonal(first + 2);
                        s3 -= off_diagonal(first + 3);
                        Index p = first + 4;
                        for (; p + 4 <= last; p += 4)
                        {
                            s0 -= off_diagonal(p);
                            s1 -= off_diagonal(p + 1);
                            s2 -= off_diagonal(p + 2);
                            s3 -= off_diagonal(p + 3);
                        }
                        for (; p < last; ++p)
                            s0 -= off_diagonal(p);
                    }
                    else
                        for (Index p = first + 1; p < last; ++p)
                            s0 -= off_diagonal(p);
                    xs[i] = ((s0 + s1) + (s2 + s3)) * inv_diag[i];
                };
                const Index end = begin + size;
                if (l.diagonal_first)
                {
                    if (backward)
                        for (Index i = end - 1; i >= begin; --i)
                            row_diagonal_first(i, true);
                    else
                        for (Index i = begin; i < end; ++i)
                            row_diagonal_first(i, false);
                }
                else if (backward)
                    for (Index i = end - 1; i >= begin; --i)
                        row(i, true);
                else
                    for (Index i = begin; i < end; ++i)
                        row(i, false);
            }
            // The next colour reads what this one wrote.
#pragma omp barrier
        }
    }
    // A product's bytes, plus b and 1/a_ii read (and x written first for a start from zero).
    traffic_.add_sweep(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - clock).count(),
        product_bytes(a) +
            static_cast<double>(n) * (start == SweepStart::zero ? 3 : 2) * sizeof(Real));
}

void AmgHierarchy::cycle(std::size_t k, ConstVector b, Vector x) const
{
    const Level& l = levels_[k];
    const Index n = l.a->rows();
    if (k + 1 == levels_.size())
    {
        if (coarse_n_ == n)
            solve_coarse(b, x);
        else
            for (int s = 0; s < fallback_sweeps; ++s)
                smooth(l, b, x, s % 2 == 1, s == 0 ? SweepStart::zero : SweepStart::as_is);
        return;
    }
    for (int s = 0; s < options_.pre_sweeps; ++s)
        smooth(l, b, x, false, s == 0 ? SweepStart::zero : SweepStart::as_is);
    const Level& c = levels_[k + 1];
    if (options_.pre_sweeps == 0)
    {
        // x = 0, so the residual is b itself: restricted without the product b - A 0, and x =
        // P e_c is set rather than added to zeros (the same values, two passes over A and x
        // fewer per level and cycle).
        multiply(l.r, b, c.b, traffic_);
        cycle(k + 1, c.b, c.x);
        multiply(l.p, c.x, x, traffic_);
    }
    else
    {
        // Fused passes, the same bits as a product followed by a vector loop: res = b - A x,
        // and x += P e_c.
        residual(*l.a, b, x, l.res, traffic_);
        multiply(l.r, l.res, c.b, traffic_);
        cycle(k + 1, c.b, c.x);
        multiply_add(l.p, c.x, x, traffic_);
    }
    for (int s = 0; s < options_.post_sweeps; ++s)
        smooth(l, b, x, true, SweepStart::as_is);
}

const AmgHierarchy::Level& AmgHierarchy::level_with_matrix(int k) const
{
    const Level& l = levels_.at(us(k));
    if (!l.a)
        throw InputError("amg: a restored hierarchy has no finest matrix until refresh_finest()");
    return l;
}

void AmgHierarchy::apply(ConstVector r, Vector z) const
{
    level_with_matrix(0);
    cycle(0, r, z);
}

} // namespace isph::linsolve
