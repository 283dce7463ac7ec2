// linsolve: the built-in Krylov solvers (BiCGSTAB, CG) and preconditioners (none, Jacobi,
// ILU(0), smoothed-aggregation AMG in amg.cpp).
//
// Hand-written rather than Eigen's iterative solvers for two reasons:
//  - every reduction must be deterministic and independent of the OpenMP thread count: dot
//    products sum fixed blocks of `reduction_block` entries in parallel into a per-block array,
//    then add the block partials in order on one thread. Element-wise updates and the CSR
//    product are per-entry/per-row and so are thread-count independent by construction;
//  - the SolverReport (iterations, residuals relative to ||b||, true final residual, reason
//    strings) must mean exactly what the planned PETSc backend will report.
// All work vectors are allocated once per solve() call, never inside the iteration loop.
#include "isph/linsolve/solver.hpp"

#include "isph/core/error.hpp"
#include "isph/linsolve/amg.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace isph::linsolve
{
namespace
{

using ConstVector = std::span<const Real>;
using Vector = std::span<Real>;

/// Entries per dot-product block; fixed so that the summation order never depends on threads.
constexpr Index reduction_block = 4096;
/// ILU(0) pivot |u_ii| must exceed this times the largest finite |a_ij| of row i.
constexpr Real pivot_threshold = 1e-12;

enum class Method
{
    bicgstab,
    cg,
    gmres,
};

/// Krylov vectors kept by GMRES before it restarts (memory (restart + 1) n values).
constexpr int gmres_restart = 30;

enum class PreconditionerKind
{
    none,
    jacobi,
    ilu0,
    amg,
};

enum class Reason
{
    converged,
    round_off_floor, ///< converged: the true residual is above target but at its rounding floor
    max_iterations,
    breakdown,
    non_finite,
};

/// Result of one Krylov run, before the final true residual is recomputed.
struct Outcome
{
    int iterations = 0;
    Reason reason = Reason::max_iterations;
};

/// Method enum from its name; throws InputError listing the valid names.
Method parse_method(const std::string& name)
{
    if (name == "bicgstab")
        return Method::bicgstab;
    if (name == "cg")
        return Method::cg;
    if (name == "gmres")
        return Method::gmres;
    throw InputError("linear solver: unknown method '" + name + "' (valid: bicgstab, cg, gmres)");
}

/// Preconditioner enum from its name; throws InputError listing the valid names.
PreconditionerKind parse_preconditioner(const std::string& name)
{
    if (name == "none")
        return PreconditionerKind::none;
    if (name == "jacobi")
        return PreconditionerKind::jacobi;
    if (name == "ilu0")
        return PreconditionerKind::ilu0;
    if (name == "amg")
        return PreconditionerKind::amg;
    throw InputError("linear solver: unknown preconditioner '" + name +
                     "' (valid: none, jacobi, ilu0, amg)");
}

/// Report string of a reason.
std::string reason_name(Reason reason)
{
    switch (reason)
    {
    case Reason::converged:
        return "converged";
    case Reason::round_off_floor:
        return "round_off_floor";
    case Reason::max_iterations:
        return "max_iterations";
    case Reason::breakdown:
        return "breakdown";
    case Reason::non_finite:
        return "non_finite";
    }
    return "unknown";
}

/// Throws InputError unless the control values are usable.
void check_control(const SolverControl& control)
{
    if (!(control.tolerance >= 0) || !std::isfinite(control.tolerance))
        throw InputError("linear solver: tolerance " + std::to_string(control.tolerance) +
                         " must be finite and >= 0");
    if (control.max_iterations < 0)
        throw InputError("linear solver: max_iterations " + std::to_string(control.max_iterations) +
                         " must be >= 0");
}

/// Throws InputError unless A is a well-formed square CSR matrix matching b and x.
template <class Value>
void check_system(const BasicCsrMatrix<Value>& a, ConstVector b, ConstVector x)
{
    const auto str = [](auto v) { return std::to_string(v); };
    if (a.columns > std::numeric_limits<ColumnIndex>::max())
        throw InputError("linear solver: matrix has " + str(a.columns) +
                         " columns, more than 32-bit column indices address");
    if (a.rows < 0 || a.rows != a.columns)
        throw InputError("linear solver: matrix is " + str(a.rows) + " x " + str(a.columns) +
                         ", must be square");
    if (static_cast<Index>(a.offsets.size()) != a.rows + 1)
        throw InputError("linear solver: matrix has " + str(a.offsets.size()) +
                         " offsets, expected rows + 1 = " + str(a.rows + 1));
    if (a.cols.size() != a.values.size())
        throw InputError("linear solver: matrix has " + str(a.cols.size()) +
                         " column indices but " + str(a.values.size()) + " values");
    if (a.offsets.front() != 0 || a.offsets.back() != a.nonzeros())
        throw InputError("linear solver: matrix offsets must run from 0 to nonzeros = " +
                         str(a.nonzeros()));
    for (Index r = 0; r < a.rows; ++r)
        if (a.offsets[r] > a.offsets[r + 1])
            throw InputError("linear solver: matrix offsets decrease at row " + str(r));
    for (const Index c : a.cols)
        if (c < 0 || c >= a.columns)
            throw InputError("linear solver: column index " + str(c) + " outside [0, " +
                             str(a.columns) + ")");
    if (static_cast<Index>(b.size()) != a.rows)
        throw InputError("linear solver: b has " + str(b.size()) + " entries, matrix has " +
                         str(a.rows) + " rows");
    if (static_cast<Index>(x.size()) != a.rows)
        throw InputError("linear solver: x has " + str(x.size()) + " entries, matrix has " +
                         str(a.rows) + " rows");
}

/// Applies f(i) for i in [0, n), OpenMP static schedule (element-wise, so deterministic).
template <class F> void for_each_index(Index n, F&& f)
{
#pragma omp parallel for schedule(static) if (n >= parallel_min_work())
    for (Index i = 0; i < n; ++i)
        f(i);
}

/// Deterministic dot products: fixed-size blocks summed in parallel into a per-block array,
/// block partials then added in order on one thread. Same bits for any thread count.
///
/// The blocks are shared among the threads as contiguous runs, the rows balanced_rows gives each
/// thread in the products over `split_offsets` (a matrix's row offsets, the one being solved),
/// so that a thread's vector passes touch the entries its products and its AMG smoother wrote,
/// which stay in its own cache (docs/linsolve.md, "Determinism"). Which thread sums a block does
/// not change its bits.
class Reducer
{
public:
    /// Allocates the per-block partials for vectors of n entries; split_offsets of n + 1
    /// entries, or empty for equal block counts.
    explicit Reducer(Index n, std::span<const Index> split_offsets = {})
        : n_(n), blocks_((n + reduction_block - 1) / reduction_block),
          split_(split_offsets.size() == static_cast<std::size_t>(n) + 1 ? split_offsets.data()
                                                                         : nullptr)
    {
    }

    /// One pass over the vectors: f(i) for every i, in index order within each block, does
    /// the pass's element-wise updates and returns K terms (std::array<Real, K>); each of the K
    /// sums is formed exactly as dot() forms it (four partial sums per block, the blocks'
    /// partials added in order), so a fused pass has the bits of separate ones.
    template <std::size_t K, class F> std::array<Real, K> sums(F&& f)
    {
        partials_.resize(static_cast<std::size_t>(blocks_) * K);
        Real* const partials = partials_.data();
        for_blocks(
            [&](Index k, Index begin, Index end)
            {
                std::array<Real, K> s0{}, s1{}, s2{}, s3{};
                Index i = begin;
                for (; i + 4 <= end; i += 4)
                {
                    const std::array<Real, K> t0 = f(i), t1 = f(i + 1), t2 = f(i + 2),
                                              t3 = f(i + 3);
                    for (std::size_t c = 0; c < K; ++c)
                    {
                        s0[c] += t0[c];
                        s1[c] += t1[c];
                        s2[c] += t2[c];
                        s3[c] += t3[c];
                    }
                }
                for (; i < end; ++i)
                {
                    const std::array<Real, K> t = f(i);
                    for (std::size_t c = 0; c < K; ++c)
                        s0[c] += t[c];
                }
                for (std::size_t c = 0; c < K; ++c)
                    partials[static_cast<std::size_t>(k) * K + c] =
                        (s0[c] + s1[c]) + (s2[c] + s3[c]);
            });
        std::array<Real, K> total{};
        for (Index k = 0; k < blocks_; ++k)
            for (std::size_t c = 0; c < K; ++c)
                total[c] += partials[static_cast<std::size_t>(k) * K + c];
        return total;
    }

    /// f(i) for every i (an element-wise update), on the same threads' shares as sums().
    template <class F> void for_each(F&& f)
    {
        for_blocks(
            [&](Index, Index begin, Index end)
            {
                for (Index i = begin; i < end; ++i)
                    f(i);
            });
    }

    /// u . v
    Real dot(ConstVector u, ConstVector v)
    {
        const Real* us = u.data();
        const Real* vs = v.data();
        return sums<1>([us, vs](Index i) { return std::array<Real, 1>{us[i] * vs[i]}; })[0];
    }

    /// ||u||_2
    Real norm(ConstVector u) { return std::sqrt(dot(u, u)); }

private:
    /// body(k, begin, end) for every block k = [begin, end), each thread a contiguous run.
    template <class Body> void for_blocks(Body&& body)
    {
        const Index n = n_;
        const Index blocks = blocks_;
        const Index* const split = split_;
#pragma omp parallel if (n >= parallel_min_work())
        {
#ifdef _OPENMP
            const int thread = omp_get_thread_num(), threads = omp_get_num_threads();
#else
            const int thread = 0, threads = 1;
#endif
            auto block_at = [&](int t)
            {
                if (t <= 0)
                    return Index(0);
                if (t >= threads)
                    return blocks;
                if (split == nullptr)
                    return blocks * t / threads;
                const Index r = balanced_rows(split, n, t, threads).first;
                return std::min(blocks, (r + reduction_block / 2) / reduction_block);
            };
            const Index last = block_at(thread + 1);
            for (Index k = block_at(thread); k < last; ++k)
            {
                const Index begin = k * reduction_block;
                body(k, begin, std::min(begin + reduction_block, n));
            }
        }
    }

    Index n_;
    Index blocks_;
    const Index* split_;
    std::vector<Real> partials_;
};

/// Jacobi pivot of a row: its diagonal if finite and nonzero, else 1 (that row left unscaled).
Real jacobi_pivot(Real diagonal)
{
    return (std::isfinite(diagonal) && diagonal != 0) ? diagonal : Real(1);
}

/// z = M^-1 r for M = I, diag(A), the ILU(0) factors L U of A or one AMG V-cycle.
class Preconditioner
{
public:
    /// Builds M from A (A already validated by check_system). symmetric: M must be symmetric
    /// for a symmetric A (CG), so the AMG takes one sweep on each side of its coarse correction.
    Preconditioner(PreconditionerKind kind, CsrMatrixRef a, bool symmetric, int rho_steps)
        : kind_(kind), n_(a.rows())
    {
        if (kind_ == PreconditionerKind::jacobi)
            a.visit([&](const auto& m) { build_jacobi(m); });
        else if (kind_ == PreconditionerKind::ilu0)
            a.visit([&](const auto& m) { build_ilu0(m); });
        else if (kind_ == PreconditionerKind::amg)
        {
            AmgOptions options;
            options.spectral_radius_iterations = rho_steps;
            if (symmetric)
                options.pre_sweeps = options.post_sweeps = 1;
            amg_ = std::make_unique<AmgHierarchy>(a, options);
        }
    }

    /// M = the caller's AMG hierarchy (kept across solves; it must be built for, or refreshed
    /// to, the matrix being solved).
    explicit Preconditioner(const AmgHierarchy& amg)
        : kind_(PreconditionerKind::amg), n_(amg.level_operator(0).rows()), external_amg_(&amg)
    {
    }

    /// z = M^-1 r (r and z must not overlap).
    void apply(ConstVector r, Vector z) const
    {
        switch (kind_)
        {
        case PreconditionerKind::none:
            for_each_index(n_, [&](Index i) { z[i] = r[i]; });
            break;
        case PreconditionerKind::jacobi:
            for_each_index(n_, [&](Index i) { z[i] = inv_diag_[i] * r[i]; });
            break;
        case PreconditionerKind::ilu0:
        {
            const auto start = std::chrono::steady_clock::now();
            apply_ilu0(r, z);
            // The factors once (values, columns, offsets and the two split positions), r read,
            // z written and read back, 1/u_ii read. Two triangular sweeps.
            ilu_traffic_.add_sweep(
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
                static_cast<double>(values_.size()) * (sizeof(Real) + sizeof(Index)) +
                    static_cast<double>(n_) * (3 * sizeof(Index) + 4 * sizeof(Real)));
            break;
        }
        case PreconditionerKind::amg:
            (external_amg_ ? external_amg_ : amg_.get())->apply(r, z);
            break;
        }
    }

    /// Time and compulsory bytes of the sparse passes of all applies so far (ILU(0), AMG).
    MatrixTraffic traffic() const
    {
        if (external_amg_)
            return external_amg_->traffic();
        return amg_ ? amg_->traffic() : ilu_traffic_;
    }

private:
    template <class Value> void build_jacobi(const BasicCsrMatrix<Value>& a)
    {
        inv_diag_.resize(static_cast<std::size_t>(n_));
        for_each_index(n_,
                       [&](Index r)
                       {
                           Real diagonal = 0; // duplicates summed, as multiply() does
                           for (Index p = a.offsets[r]; p < a.offsets[r + 1]; ++p)
                               if (a.cols[p] == r)
                                   diagonal += a.values[p];
                           inv_diag_[r] = 1 / jacobi_pivot(diagonal);
                       });
    }

    // ILU(0): factors L (unit lower, strict lower part) and U (upper part incl. diagonal) stored
    // in one copy of A with columns sorted per row (duplicates summed), on A's sparsity pattern.
    // IKJ elimination. Zero/tiny/non-finite pivot in row i (|u_ii| <= pivot_threshold * max|a_ij|,
    // or no diagonal entry): no throw, row i of the factors is replaced by the Jacobi row, i.e.
    // its L and U off-diagonals are zeroed and u_ii = jacobi_pivot(a_ii), so row i of M = L U
    // is a_ii e_i^T as in Jacobi. For a symmetric A without fallback rows M = L D L^T is
    // symmetric (ILU(0) = IC(0)), so cg + ilu0 is valid there. The factors are double whatever
    // A stores.
    template <class Value> void build_ilu0(const BasicCsrMatrix<Value>& a)
    {
        const auto n = static_cast<std::size_t>(n_);
        offsets_.assign(n + 1, 0);
        cols_.reserve(a.cols.size());
        values_.reserve(a.values.size());
        lower_end_.resize(n);
        upper_begin_.resize(n);
        inv_diag_.resize(n);
        std::vector<Index> diag_pos(n, -1);
        std::vector<Real> diagonal(n, 0);
        std::vector<Real> row_scale(n, 0);
        std::vector<Index> order;

        for (Index r = 0; r < n_; ++r)
        {
            order.resize(static_cast<std::size_t>(a.offsets[r + 1] - a.offsets[r]));
            for (std::size_t k = 0; k < order.size(); ++k)
                order[k] = a.offsets[r] + static_cast<Index>(k);
            std::sort(order.begin(), order.end(),
                      [&](Index p, Index q) { return a.cols[p] < a.cols[q]; });
            for (const Index p : order)
            {
                if (static_cast<Index>(cols_.size()) > offsets_[r] && cols_.back() == a.cols[p])
                    values_.back() += a.values[p];
                else
                {
                    cols_.push_back(a.cols[p]);
                    values_.push_back(a.values[p]);
                }
            }
            offsets_[r + 1] = static_cast<Index>(cols_.size());
            const auto first = cols_.begin() + offsets_[r];
            const auto last = cols_.begin() + offsets_[r + 1];
            lower_end_[r] = std::lower_bound(first, last, r) - cols_.begin();
            upper_begin_[r] = std::upper_bound(first, last, r) - cols_.begin();
            if (lower_end_[r] < upper_begin_[r])
            {
                diag_pos[r] = lower_end_[r];
                diagonal[r] = values_[diag_pos[r]];
            }
            for (Index p = offsets_[r]; p < offsets_[r + 1]; ++p)
                if (std::isfinite(values_[p]))
                    row_scale[r] = std::max(row_scale[r], std::abs(values_[p]));
        }

        std::vector<Index> marker(n, -1); // column -> position in the current row, or -1
        for (Index i = 0; i < n_; ++i)
        {
            for (Index p = offsets_[i]; p < offsets_[i + 1]; ++p)
                marker[cols_[p]] = p;
            for (Index p = offsets_[i]; p < lower_end_[i]; ++p)
            {
                const Index k = cols_[p];
                const Real l = values_[p] * inv_diag_[k];
                values_[p] = l;
                for (Index q = upper_begin_[k]; q < offsets_[k + 1]; ++q)
                {
                    const Index m = marker[cols_[q]];
                    if (m >= 0)
                        values_[m] -= l * values_[q];
                }
            }
            for (Index p = offsets_[i]; p < offsets_[i + 1]; ++p)
                marker[cols_[p]] = -1;

            const Real pivot = diag_pos[i] >= 0 ? values_[diag_pos[i]] : Real(0);
            if (std::isfinite(pivot) && std::abs(pivot) > pivot_threshold * row_scale[i])
                inv_diag_[i] = 1 / pivot;
            else
            {
                // Jacobi fallback for this row (see above).
                const Real d = jacobi_pivot(diagonal[i]);
                for (Index p = offsets_[i]; p < offsets_[i + 1]; ++p)
                    values_[p] = 0;
                if (diag_pos[i] >= 0)
                    values_[diag_pos[i]] = d;
                inv_diag_[i] = 1 / d;
            }
        }
    }

    // Forward (L y = r) then backward (U z = y) substitution; sequential, hence deterministic.
    void apply_ilu0(ConstVector r, Vector z) const
    {
        for (Index i = 0; i < n_; ++i)
        {
            Real sum = r[i];
            for (Index p = offsets_[i]; p < lower_end_[i]; ++p)
                sum -= values_[p] * z[cols_[p]];
            z[i] = sum;
        }
        for (Index i = n_ - 1; i >= 0; --i)
        {
            Real sum = z[i];
            for (Index p = upper_begin_[i]; p < offsets_[i + 1]; ++p)
                sum -= values_[p] * z[cols_[p]];
            z[i] = sum * inv_diag_[i];
        }
    }

    PreconditionerKind kind_;
    Index n_;
    std::vector<Real> inv_diag_; ///< Jacobi: 1/a_ii; ILU(0): 1/u_ii
    std::vector<Index> offsets_;
    std::vector<Index> cols_;                    ///< sorted per row
    std::vector<Index> lower_end_;               ///< first position with col >= row
    std::vector<Index> upper_begin_;             ///< first position with col > row
    std::vector<Real> values_;                   ///< L below the diagonal, U on and above
    std::unique_ptr<AmgHierarchy> amg_;          ///< amg: the smoothed-aggregation hierarchy of A
    const AmgHierarchy* external_amg_ = nullptr; ///< or the caller's (not owned)
    mutable MatrixTraffic ilu_traffic_;
};

/// Common state of a Krylov run. r holds b - A x0 on entry; target = tolerance * ||b||.
struct Krylov
{
    CsrMatrixRef a;
    ConstVector b;
    Vector x;
    Vector r;
    const Preconditioner& m;
    Reducer& reducer;
    Real target;
    int max_iterations;
    MatrixTraffic& traffic;      ///< of the Krylov products (the preconditioner keeps its own)
    bool at_floor = false;       ///< confirmed on the round-off floor, not on target
    std::vector<Real> scratch{}; ///< |b| + |A| |x| for the floor (allocated on first use)
};

/// Round-off floor of the true residual at x: r = b - A x computed in floating point differs
/// from the exact one by at most gamma_(k+1) (|b| + |A| |x|) componentwise, k the longest row
/// and gamma_n = n u / (1 - n u), u = 2^-53 (Higham, Accuracy and Stability of Numerical
/// Algorithms, 2nd ed., section 3.1, eq. 3.4 and section 3.5). A residual below the 2-norm of
/// that bound cannot be told from zero. x then has a normwise backward error
/// ||r|| / (||A|| ||x|| + ||b||) (Higham, theorem 7.1) of at most gamma_(k+1) || |A| || / ||A||:
/// of the order of 1e-15 for the PPE's 22-entry rows, far below the 6e-8 of the matrix's own
/// single-precision storage. Row by row in a fixed order and a block-wise norm: thread-count
/// independent.
Real rounding_floor(Krylov& k)
{
    return k.a.visit(
        [&](const auto& a)
        {
            k.scratch.resize(static_cast<std::size_t>(a.rows));
            Index longest = 0;
            for (Index i = 0; i < a.rows; ++i)
                longest = std::max(longest, a.offsets[i + 1] - a.offsets[i]);
            for_each_index(a.rows,
                           [&](Index i)
                           {
                               Real sum = std::abs(k.b[i]);
                               for (Index p = a.offsets[i]; p < a.offsets[i + 1]; ++p)
                                   sum += std::abs(Real(a.values[p])) * std::abs(k.x[a.cols[p]]);
                               k.scratch[static_cast<std::size_t>(i)] = sum;
                           });
            const Real n_u =
                static_cast<Real>(longest + 1) * std::numeric_limits<Real>::epsilon() / 2;
            return n_u / (1 - n_u) * k.reducer.norm(k.scratch);
        });
}

/// True residual check once the recursive one says converged: r = b - A x (residual
/// replacement) and true if ||r|| <= target, or if ||r|| is on the round-off floor (sets
/// at_floor: the recursion has converged and the true residual is rounding, which more
/// iterations cannot reduce). Sets non_finite if ||r|| is not finite.
bool confirm(Krylov& k, bool& non_finite)
{
    residual(k.a, k.b, k.x, k.r, k.traffic);
    const Real norm = k.reducer.norm(k.r);
    non_finite = !std::isfinite(norm);
    if (norm <= k.target)
        return true;
    if (!non_finite && norm <= rounding_floor(k))
    {
        k.at_floor = true;
        return true;
    }
    return false;
}

/// van der Vorst BiCGSTAB, right-preconditioned (A M^-1 u = b, x = M^-1 u): the recursive
/// residual r is the unpreconditioned residual, so the stopping test is directly on ||b - A x||.
/// After a failed true-residual confirmation the method restarts from the true residual.
Outcome run_bicgstab(Krylov& k)
{
    const std::size_t n = k.x.size();
    std::vector<Real> r_hat(n), p(n), v(n), p_hat(n), s(n), s_hat(n), t(n);
    Vector r = k.r;
    Vector x = k.x;
    Reducer& red = k.reducer;
    Real rho_old = 1;
    Real alpha = 1;
    Real omega = 1;
    // r_hat . r of the next iteration, formed in the pass that updates r (NaN: not formed).
    Real rho_next = std::numeric_limits<Real>::quiet_NaN();
    bool restart = true;
    bool non_finite = false;

    // The vector passes are fused where one reads what the one before wrote (s and ||s||; t . t
    // and t . s; x, r, ||r|| and the next r_hat . r): fewer passes over the vectors and fewer
    // parallel regions, each sum formed as a separate dot() forms it, so the bits are those of
    // the unfused method (docs/linsolve.md, "Determinism").
    for (int it = 1; it <= k.max_iterations; ++it)
    {
        if (restart)
            std::copy(r.begin(), r.end(), r_hat.begin());
        const Real rho = restart || std::isnan(rho_next) ? red.dot(r_hat, r) : rho_next;
        if (!std::isfinite(rho))
            return {it - 1, Reason::non_finite};
        if (rho == 0)
            return {it - 1, Reason::breakdown};
        if (restart)
        {
            red.for_each([&](Index i) { p[i] = r[i]; });
            restart = false;
        }
        else
        {
            const Real beta = (rho / rho_old) * (alpha / omega);
            red.for_each([&](Index i) { p[i] = r[i] + beta * (p[i] - omega * v[i]); });
        }
        k.m.apply(p, p_hat);
        multiply(k.a, p_hat, v, k.traffic);
        const Real r_hat_v = red.dot(r_hat, v);
        if (!std::isfinite(r_hat_v))
            return {it - 1, Reason::non_finite};
        if (r_hat_v == 0)
            return {it - 1, Reason::breakdown};
        alpha = rho / r_hat_v;
        const Real s_norm = std::sqrt(red.sums<1>(
            [&](Index i)
            {
                s[i] = r[i] - alpha * v[i];
                return std::array<Real, 1>{s[i] * s[i]};
            })[0]);
        if (!std::isfinite(s_norm))
            return {it - 1, Reason::non_finite};
        if (s_norm <= k.target)
        {
            // Converged at the half step: x += alpha p_hat.
            red.for_each([&](Index i) { x[i] += alpha * p_hat[i]; });
            if (confirm(k, non_finite))
                return {it, Reason::converged};
            if (non_finite)
                return {it, Reason::non_finite};
            restart = true;
            continue;
        }
        k.m.apply(s, s_hat);
        multiply(k.a, s_hat, t, k.traffic);
        const auto [t_t, t_s] = red.sums<2>(
            [&](Index i) {
                return std::array<Real, 2>{t[i] * t[i], t[i] * s[i]};
            });
        if (!std::isfinite(t_t) || !std::isfinite(t_s))
            return {it - 1, Reason::non_finite};
        if (t_t == 0)
        {
            // Keep the half-step progress before giving up.
            red.for_each([&](Index i) { x[i] += alpha * p_hat[i]; });
            std::copy(s.begin(), s.end(), r.begin());
            return {it, Reason::breakdown};
        }
        omega = t_s / t_t;
        const auto [r_r, r_hat_r] = red.sums<2>(
            [&](Index i)
            {
                x[i] += alpha * p_hat[i] + omega * s_hat[i];
                r[i] = s[i] - omega * t[i];
                return std::array<Real, 2>{r[i] * r[i], r_hat[i] * r[i]};
            });
        const Real r_norm = std::sqrt(r_r);
        rho_next = r_hat_r;
        if (!std::isfinite(r_norm))
            return {it, Reason::non_finite};
        if (r_norm <= k.target)
        {
            if (confirm(k, non_finite))
                return {it, Reason::converged};
            if (non_finite)
                return {it, Reason::non_finite};
            restart = true;
            continue;
        }
        if (omega == 0)
            return {it, Reason::breakdown};
        rho_old = rho;
    }
    return {k.max_iterations, Reason::max_iterations};
}

/// Restarted GMRES(m) (Saad & Schultz 1986), right-preconditioned (A M^-1 u = b, x = M^-1 u),
/// modified Gram-Schmidt Arnoldi with Givens rotations. One preconditioner apply per iteration
/// (BiCGSTAB needs two), plus one per restart cycle to map the correction back (x += M^-1 V y),
/// so that only the m + 1 Arnoldi vectors are stored, not the m preconditioned ones as well.
/// The Givens residual estimate is the unpreconditioned ||b - A x||; convergence is confirmed
/// on the true residual, and a failed confirmation restarts from it.
Outcome run_gmres(Krylov& k)
{
    const std::size_t n = k.x.size();
    const Index rows = k.a.rows();
    const int m = gmres_restart;
    const auto mu = static_cast<std::size_t>(m);
    std::vector<std::vector<Real>> v(mu + 1, std::vector<Real>(n));
    std::vector<Real> w(n), z(n);
    std::vector<Real> h((mu + 1) * mu, 0); // column j of the Hessenberg matrix at h[j (m + 1)]
    std::vector<Real> cs(mu), sn(mu), g(mu + 1), y(mu);
    Vector r = k.r;
    Vector x = k.x;
    bool non_finite = false;
    int it = 0;
    auto hess = [&](int i, int j) -> Real&
    { return h[static_cast<std::size_t>(j) * (mu + 1) + static_cast<std::size_t>(i)]; };

    while (it < k.max_iterations)
    {
        const Real beta = k.reducer.norm(r);
        if (!std::isfinite(beta))
            return {it, Reason::non_finite};
        if (beta == 0)
            return {it, Reason::converged};
        for_each_index(rows, [&](Index i) { v[0][i] = r[i] / beta; });
        std::fill(g.begin(), g.end(), Real(0));
        g[0] = beta;
        int j = 0;
        bool small = false;
        for (; j < m && it < k.max_iterations; ++j)
        {
            ++it;
            const auto ju = static_cast<std::size_t>(j);
            k.m.apply(v[ju], z);
            multiply(k.a, z, w, k.traffic);
            for (int i = 0; i <= j; ++i)
            {
                const auto& vi = v[static_cast<std::size_t>(i)];
                const Real hij = k.reducer.dot(w, vi);
                hess(i, j) = hij;
                for_each_index(rows, [&](Index q) { w[q] -= hij * vi[q]; });
            }
            const Real h_next = k.reducer.norm(w);
            if (!std::isfinite(h_next))
                return {it, Reason::non_finite};
            hess(j + 1, j) = h_next;
            for (int i = 0; i < j; ++i)
            {
                const auto iu = static_cast<std::size_t>(i);
                const Real a = hess(i, j), b = hess(i + 1, j);
                hess(i, j) = cs[iu] * a + sn[iu] * b;
                hess(i + 1, j) = -sn[iu] * a + cs[iu] * b;
            }
            const Real a = hess(j, j), b = hess(j + 1, j);
            const Real d = std::hypot(a, b);
            if (d == 0)
                return {it, Reason::breakdown};
            cs[ju] = a / d;
            sn[ju] = b / d;
            hess(j, j) = d;
            hess(j + 1, j) = 0;
            g[ju + 1] = -sn[ju] * g[ju];
            g[ju] = cs[ju] * g[ju];
            if (std::abs(g[ju + 1]) <= k.target || h_next == 0)
            {
                small = true;
                ++j;
                break;
            }
            for_each_index(rows, [&](Index q) { v[ju + 1][q] = w[q] / h_next; });
        }
        // y = H^-1 g (upper triangular j x j), then x += M^-1 (V y).
        for (int i = j - 1; i >= 0; --i)
        {
            Real sum = g[static_cast<std::size_t>(i)];
            for (int q = i + 1; q < j; ++q)
                sum -= hess(i, q) * y[static_cast<std::size_t>(q)];
            y[static_cast<std::size_t>(i)] = sum / hess(i, i);
        }
        for_each_index(rows,
                       [&](Index q)
                       {
                           Real sum = 0;
                           for (int i = 0; i < j; ++i)
                               sum += y[static_cast<std::size_t>(i)] *
                                      v[static_cast<std::size_t>(i)][q];
                           w[q] = sum;
                       });
        k.m.apply(w, z);
        for_each_index(rows, [&](Index q) { x[q] += z[q]; });
        if (confirm(k, non_finite)) // r = b - A x either way
            return {it, Reason::converged};
        if (non_finite)
            return {it, Reason::non_finite};
        (void)small; // not converged on the true residual: restart from it
    }
    return {k.max_iterations, Reason::max_iterations};
}

/// Preconditioned conjugate gradients (A and M symmetric positive definite). After a failed
/// true-residual confirmation the method restarts from the true residual.
Outcome run_cg(Krylov& k)
{
    const std::size_t n = k.x.size();
    const Index rows = k.a.rows();
    std::vector<Real> z(n), p(n), q(n);
    Vector r = k.r;
    Vector x = k.x;
    Real r_z = 0;
    bool restart = true;
    bool non_finite = false;

    for (int it = 1; it <= k.max_iterations; ++it)
    {
        if (restart)
        {
            k.m.apply(r, z);
            r_z = k.reducer.dot(r, z);
            if (!std::isfinite(r_z))
                return {it - 1, Reason::non_finite};
            if (r_z == 0)
                return {it - 1, Reason::breakdown};
            for_each_index(rows, [&](Index i) { p[i] = z[i]; });
            restart = false;
        }
        multiply(k.a, p, q, k.traffic);
        const Real p_q = k.reducer.dot(p, q);
        if (!std::isfinite(p_q))
            return {it - 1, Reason::non_finite};
        if (p_q == 0)
            return {it - 1, Reason::breakdown};
        const Real alpha = r_z / p_q;
        for_each_index(rows,
                       [&](Index i)
                       {
                           x[i] += alpha * p[i];
                           r[i] -= alpha * q[i];
                       });
        const Real r_norm = k.reducer.norm(r);
        if (!std::isfinite(r_norm))
            return {it, Reason::non_finite};
        if (r_norm <= k.target)
        {
            if (confirm(k, non_finite))
                return {it, Reason::converged};
            if (non_finite)
                return {it, Reason::non_finite};
            restart = true;
            continue;
        }
        k.m.apply(r, z);
        const Real r_z_new = k.reducer.dot(r, z);
        if (!std::isfinite(r_z_new))
            return {it, Reason::non_finite};
        if (r_z_new == 0)
            return {it, Reason::breakdown};
        const Real beta = r_z_new / r_z;
        r_z = r_z_new;
        for_each_index(rows, [&](Index i) { p[i] = z[i] + beta * p[i]; });
    }
    return {k.max_iterations, Reason::max_iterations};
}

} // namespace

namespace
{

/// The solve, with M built here from A (amg == nullptr) or the caller's AMG hierarchy.
SolverReport solve_with(CsrMatrixRef a, std::span<const Real> b, std::span<Real> x,
                        const SolverControl& control, const AmgHierarchy* amg)
{
    const Method method = parse_method(control.method);
    const PreconditionerKind kind = parse_preconditioner(control.preconditioner);
    check_control(control);
    a.visit([&](const auto& m) { check_system(m, b, x); });
    if (amg && method == Method::cg && !amg->symmetric())
        throw InputError("solve: CG needs a symmetric preconditioner, and the AMG hierarchy given "
                         "has a V-cycle that is not (AmgOptions::pre_sweeps must equal "
                         "post_sweeps)");
    if (amg && amg->level_operator(0).rows() != a.rows())
        throw InputError("solve: the AMG hierarchy has " +
                         std::to_string(amg->level_operator(0).rows()) + " rows, the matrix " +
                         std::to_string(a.rows()));

    SolverReport report;
    const MatrixTraffic traffic_before = amg ? amg->traffic() : MatrixTraffic{};
    Reducer reducer(a.rows(),
                    a.visit([](const auto& m) { return std::span<const Index>(m.offsets); }));
    const Real b_norm = reducer.norm(b);
    if (b_norm == 0)
    {
        std::fill(x.begin(), x.end(), Real(0));
        report.converged = true;
        report.reason = "zero_rhs";
        return report;
    }

    std::vector<Real> r(x.size());
    MatrixTraffic traffic;
    residual(a, b, x, r, traffic);
    const Real r0_norm = reducer.norm(r);
    report.initial_residual = r0_norm / b_norm;
    const Real target = control.tolerance * b_norm;

    Outcome outcome;
    if (!std::isfinite(b_norm) || !std::isfinite(r0_norm))
        outcome = {0, Reason::non_finite};
    else if (r0_norm <= target)
        outcome = {0, Reason::converged};
    else if (control.max_iterations == 0)
        outcome = {0, Reason::max_iterations};
    else
    {
        const auto start = std::chrono::steady_clock::now();
        const Preconditioner m =
            amg ? Preconditioner(*amg)
                : Preconditioner(kind, a, method == Method::cg, control.amg_spectral_radius_steps);
        report.setup_seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        Krylov k{a, b, x, r, m, reducer, target, control.max_iterations, traffic};
        outcome = method == Method::cg      ? run_cg(k)
                  : method == Method::gmres ? run_gmres(k)
                                            : run_bicgstab(k);
        if (outcome.reason == Reason::converged && k.at_floor)
            outcome.reason = Reason::round_off_floor;
        MatrixTraffic preconditioner_traffic = m.traffic();
        if (amg) // a kept hierarchy counts all its applies: only this solve's are added
        {
            preconditioner_traffic -= traffic_before;
        }
        traffic += preconditioner_traffic;
    }

    // True residual at the end. Every converged exit leaves it in r already (the confirmation,
    // the initial residual, or GMRES's restart residual), so it is formed again only after the
    // other exits, where r may be the recursive residual.
    report.converged =
        outcome.reason == Reason::converged || outcome.reason == Reason::round_off_floor;
    if (!report.converged)
        residual(a, b, x, r, traffic);
    report.final_residual = reducer.norm(r) / b_norm;
    report.matrix_traffic = traffic;
    report.iterations = outcome.iterations;
    report.reason = reason_name(outcome.reason);
    return report;
}

} // namespace

SolverReport solve(CsrMatrixRef a, std::span<const Real> b, std::span<Real> x,
                   const SolverControl& control)
{
    return solve_with(a, b, x, control, nullptr);
}

SolverReport solve(CsrMatrixRef a, std::span<const Real> b, std::span<Real> x,
                   const SolverControl& control, const AmgHierarchy& amg)
{
    return solve_with(a, b, x, control, &amg);
}

} // namespace isph::linsolve
