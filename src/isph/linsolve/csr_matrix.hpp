// linsolve: compressed sparse row matrix, the format the PPE is assembled in.
#pragma once

#include "isph/core/default_init_allocator.hpp"
#include "isph/core/threads.hpp"
#include "isph/core/types.hpp"

#include <cstdint>
#include <span>
#include <utility>
#include <variant>
#include <vector>

namespace isph::linsolve
{

/// Loops with less work than parallel_min_work() (entries touched) run on the calling thread
/// only (core/threads.hpp says how it was chosen).
using isph::parallel_min_work;

/// Column index of a CSR matrix entry.
using ColumnIndex = std::int32_t;

/// Square or rectangular sparse matrix in CSR form with entries stored as Value. Row r holds
/// columns cols[offsets[r] .. offsets[r+1]) with values in the same positions. Columns inside a
/// row need not be sorted, but each column appears at most once per row. Every product, sum and
/// solve reads the stored values into Real (double), whatever Value is.
template <class Value> struct BasicCsrMatrix
{
    using value_type = Value;
    Index rows = 0;
    Index columns = 0;
    std::vector<Index> offsets{0}; ///< size rows + 1
    /// Column indices in 32 bits: a matrix of one process (one MPI rank) has far fewer than
    /// 2^31 columns (solve() checks), and the PPE's passes are memory-bound, so 12 bytes per
    /// entry instead of 16 is a quarter less traffic and memory.
    /// Both are UninitializedVector: resize() writes nothing, and the code that sizes them writes
    /// every entry (in parallel) before any is read.
    UninitializedVector<ColumnIndex> cols;
    UninitializedVector<Value> values;

    Index nonzeros() const { return static_cast<Index>(cols.size()); }
};

/// Double-precision values: the AMG levels, the tests' model problems, replayed systems.
using CsrMatrix = BasicCsrMatrix<Real>;
/// Single-precision values: the PPE matrix by default (case key ppe.matrix_precision). Its
/// entries are SPH sums of kernel terms, themselves accurate to far less than float's 6e-8;
/// stored in 4 bytes instead of 8, an entry takes 8 bytes instead of 12, a third less memory
/// and traffic (docs/linsolve.md, "Precision of the stored matrices").
using CsrMatrixSingle = BasicCsrMatrix<float>;

/// A read-only reference to a CSR matrix of either precision, for the solvers and the AMG's
/// finest level, which only read the matrix. Implicit from both matrix types; the matrix must
/// outlive the reference.
class CsrMatrixRef
{
public:
    CsrMatrixRef(const CsrMatrix& a) : m_(&a) {}       // implicit by design
    CsrMatrixRef(const CsrMatrixSingle& a) : m_(&a) {} // implicit by design

    /// f(matrix) on the matrix in its own type (templated code reads the stored values as
    /// they are, without a copy).
    template <class F> decltype(auto) visit(F&& f) const
    {
        return std::visit([&](const auto* m) -> decltype(auto) { return f(*m); }, m_);
    }
    Index rows() const
    {
        return visit([](const auto& m) { return m.rows; });
    }
    Index columns() const
    {
        return visit([](const auto& m) { return m.columns; });
    }
    Index nonzeros() const
    {
        return visit([](const auto& m) { return m.nonzeros(); });
    }
    /// The matrix if its values are double, else nullptr.
    const CsrMatrix* as_double() const
    {
        const auto* p = std::get_if<const CsrMatrix*>(&m_);
        return p ? *p : nullptr;
    }
    /// The matrix if its values are single, else nullptr.
    const CsrMatrixSingle* as_single() const
    {
        const auto* p = std::get_if<const CsrMatrixSingle*>(&m_);
        return p ? *p : nullptr;
    }

private:
    std::variant<const CsrMatrix*, const CsrMatrixSingle*> m_;
};

/// Rows [first, last) of this thread's share: contiguous, with about equal work, counting a
/// row as its entries plus one (the PPE's wall rows, all at the end, are about half as long
/// as its fluid rows: with equal row counts the first thread spent a fifth longer in the
/// products than the second, in a profile of the 2D flume at dp 0.0025 m).
/// Fixed by the counts alone (the same split in every pass over the same matrix; amg.cpp's
/// smoother gives each thread the blocks of its share).
std::pair<Index, Index> balanced_rows(const Index* offsets, Index rows, int thread, int threads);

/// Time and compulsory memory traffic of sparse-matrix passes (products, smoother sweeps,
/// triangular solves): bytes over seconds is the achieved bandwidth the benchmark compares with
/// STREAM (issue 4).
/// The sweeps (AMG smoother, ILU(0) triangular solves) are also counted on their own: each row
/// there waits for the rows before it, so they are bound by that chain, not by the memory
/// system; the products are all passes minus the sweeps (summary.json reports both).
struct MatrixTraffic
{
    double seconds = 0;
    double bytes = 0;
    double sweep_seconds = 0; ///< of `seconds`, in sweeps
    double sweep_bytes = 0;   ///< of `bytes`, moved by sweeps

    MatrixTraffic& operator+=(const MatrixTraffic& o)
    {
        seconds += o.seconds;
        bytes += o.bytes;
        sweep_seconds += o.sweep_seconds;
        sweep_bytes += o.sweep_bytes;
        return *this;
    }
    MatrixTraffic& operator-=(const MatrixTraffic& o)
    {
        seconds -= o.seconds;
        bytes -= o.bytes;
        sweep_seconds -= o.sweep_seconds;
        sweep_bytes -= o.sweep_bytes;
        return *this;
    }
    /// A sweep's time and bytes, added to the totals and to the sweeps' share.
    void add_sweep(double pass_seconds, double pass_bytes)
    {
        seconds += pass_seconds;
        bytes += pass_bytes;
        sweep_seconds += pass_seconds;
        sweep_bytes += pass_bytes;
    }
    double product_pass_seconds() const { return seconds - sweep_seconds; }
    double product_pass_bytes() const { return bytes - sweep_bytes; }
};

/// Bytes a product y = A x must move at least: every stored entry (value and column index)
/// and the row offsets once, y written once and x read once (perfect reuse of x; the real
/// traffic is higher, so the bandwidth derived from it is a lower bound). The templates here
/// are defined for Value = Real and float (csr_matrix.cpp).
template <class Value> double product_bytes(const BasicCsrMatrix<Value>& a);
double product_bytes(CsrMatrixRef a);

/// y = A x (OpenMP over rows, each thread a contiguous share of about equal entries).
template <class Value>
void multiply(const BasicCsrMatrix<Value>& a, std::span<const Real> x, std::span<Real> y);
void multiply(CsrMatrixRef a, std::span<const Real> x, std::span<Real> y);

/// y = A x, with its time and product_bytes(a) added to traffic.
template <class Value>
void multiply(const BasicCsrMatrix<Value>& a, std::span<const Real> x, std::span<Real> y,
              MatrixTraffic& traffic);
void multiply(CsrMatrixRef a, std::span<const Real> x, std::span<Real> y, MatrixTraffic& traffic);

/// r = b - A x in one pass (the bits of multiply, then b - y), with its time and bytes added to
/// traffic.
template <class Value>
void residual(const BasicCsrMatrix<Value>& a, std::span<const Real> b, std::span<const Real> x,
              std::span<Real> r, MatrixTraffic& traffic);
void residual(CsrMatrixRef a, std::span<const Real> b, std::span<const Real> x, std::span<Real> r,
              MatrixTraffic& traffic);

/// y += A x in one pass (the bits of multiply into a temporary, then y += it), with its time
/// and bytes added to traffic.
template <class Value>
void multiply_add(const BasicCsrMatrix<Value>& a, std::span<const Real> x, std::span<Real> y,
                  MatrixTraffic& traffic);

/// The same matrix with its values converted to To (exact from float to double).
template <class To, class From> BasicCsrMatrix<To> convert_values(const BasicCsrMatrix<From>& a)
{
    BasicCsrMatrix<To> c;
    c.rows = a.rows;
    c.columns = a.columns;
    c.offsets = a.offsets;
    c.cols = a.cols;
    c.values.assign(a.values.begin(), a.values.end());
    return c;
}

} // namespace isph::linsolve
