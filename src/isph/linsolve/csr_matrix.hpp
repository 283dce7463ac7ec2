// linsolve: compressed sparse row matrix, the format the PPE is assembled in.
#pragma once

#include "isph/core/types.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace isph::linsolve
{

/// Loops with less work than this (entries touched) run on the calling thread only: waking the
/// OpenMP team costs more than the loop (measured 5-50 us per parallel region with a passive
/// wait policy, against ~1 ns per entry). Serial and parallel runs give the same bits (every
/// loop guarded by it is element- or row-wise, or sums fixed blocks).
constexpr Index parallel_min_work = 16384;

/// Column index of a CsrMatrix entry.
using ColumnIndex = std::int32_t;

/// Stored value of a CsrMatrix entry. Every product, sum and solve is done in Real (double)
/// whatever this is. Single precision was tried (session 7, docs/linsolve.md, "Precision of the
/// stored matrices"): the 2D headline's memory peak fell by 18 %, but with the AMG levels stored
/// in it too the model 2D Poisson problem took 13 instead of 12 iterations at 16x the unknowns
/// (the unit test's bound is 12), so it waits until the AMG levels can keep double while the PPE
/// matrix is single.
using MatrixValue = Real;

/// Square or rectangular sparse matrix in CSR form. Row r holds columns
/// cols[offsets[r] .. offsets[r+1]) with values in the same positions. Columns inside a row
/// need not be sorted, but each column appears at most once per row.
struct CsrMatrix
{
    Index rows = 0;
    Index columns = 0;
    std::vector<Index> offsets{0}; ///< size rows + 1
    /// Column indices in 32 bits: a matrix of one process (one MPI rank) has far fewer than
    /// 2^31 columns (solve() checks), and the PPE's passes are memory-bound, so 12 bytes per
    /// entry instead of 16 is a quarter less traffic and memory.
    std::vector<ColumnIndex> cols;
    std::vector<MatrixValue> values;

    Index nonzeros() const { return static_cast<Index>(cols.size()); }
};

/// Time and compulsory memory traffic of sparse-matrix passes (products, smoother sweeps,
/// triangular solves): bytes over seconds is the achieved bandwidth the benchmark compares with
/// STREAM (issue 4).
struct MatrixTraffic
{
    double seconds = 0;
    double bytes = 0;

    MatrixTraffic& operator+=(const MatrixTraffic& o)
    {
        seconds += o.seconds;
        bytes += o.bytes;
        return *this;
    }
};

/// Bytes a product y = A x must move at least: every stored entry (value and column index)
/// and the row offsets once, y written once and x read once (perfect reuse of x; the real
/// traffic is higher, so the bandwidth derived from it is a lower bound).
double product_bytes(const CsrMatrix& a);

/// y = A x (OpenMP over rows).
void multiply(const CsrMatrix& a, std::span<const Real> x, std::span<Real> y);

/// y = A x, with its time and product_bytes(a) added to traffic.
void multiply(const CsrMatrix& a, std::span<const Real> x, std::span<Real> y,
              MatrixTraffic& traffic);

} // namespace isph::linsolve
