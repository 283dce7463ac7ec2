// linsolve: CSR matrix-vector product.
#include "isph/linsolve/csr_matrix.hpp"

#include <chrono>
#include <utility>

#include <omp.h>

#include "isph/core/error.hpp"

#include <string>

namespace isph::linsolve
{

std::pair<Index, Index> balanced_rows(const Index* offsets, Index rows, int thread, int threads)
{
    const Index work = offsets[rows] + rows;
    auto start = [&](int t)
    {
        if (t <= 0)
            return Index(0);
        if (t >= threads)
            return rows;
        const Index target = work / threads * t + work % threads * t / threads;
        // First row r with offsets[r] + r >= target (offsets + index is increasing).
        Index lo = 0, hi = rows;
        while (lo < hi)
        {
            const Index mid = lo + (hi - lo) / 2;
            if (offsets[mid] + mid < target)
                lo = mid + 1;
            else
                hi = mid;
        }
        return lo;
    };
    return {start(thread), start(thread + 1)};
}

namespace
{

/// finish(r, (A x)_r) for every row r. Each row is summed by one thread in a fixed order: the
/// result is thread-count independent. Four partial sums (entries 4k, 4k+1, 4k+2, 4k+3)
/// instead of one: a single running sum makes every entry wait for the previous addition (4
/// cycles), and the compiler may not reorder it without -ffast-math; the four sums make the
/// product about twice as fast on the 2D PPE.
template <class Value, class Finish>
void for_each_row_product(const BasicCsrMatrix<Value>& a, std::span<const Real> x, Finish&& finish)
{
#pragma omp parallel if (a.nonzeros() >= parallel_min_work())
    {
        // Addresses read inside the region, so that they stay in registers (cf. amg.cpp's
        // smoother).
        const Index* const offsets = a.offsets.data();
        const ColumnIndex* const cols = a.cols.data();
        const Value* const values = a.values.data();
        const Real* const xs = x.data();
#ifdef _OPENMP
        const auto [first, last] =
            balanced_rows(offsets, a.rows, omp_get_thread_num(), omp_get_num_threads());
#else
        const auto [first, last] = balanced_rows(offsets, a.rows, 0, 1);
#endif
        for (Index r = first; r < last; ++r)
        {
            Real s0 = 0, s1 = 0, s2 = 0, s3 = 0;
            const Index end = offsets[r + 1];
            Index p = offsets[r];
            for (; p + 4 <= end; p += 4)
            {
                s0 += values[p] * xs[cols[p]];
                s1 += values[p + 1] * xs[cols[p + 1]];
                s2 += values[p + 2] * xs[cols[p + 2]];
                s3 += values[p + 3] * xs[cols[p + 3]];
            }
            for (; p < end; ++p)
                s0 += values[p] * xs[cols[p]];
            finish(r, (s0 + s1) + (s2 + s3));
        }
    }
}

template <class Value>
void check_product_shape(const char* what, const BasicCsrMatrix<Value>& a, std::size_t x_size,
                         std::size_t y_size)
{
    // O(1) shape checks only: this runs every Krylov iteration. solve() validates the structure.
    if (static_cast<Index>(x_size) != a.columns || static_cast<Index>(y_size) != a.rows ||
        static_cast<Index>(a.offsets.size()) != a.rows + 1)
        throw InputError(std::string("csr ") + what + ": matrix is " + std::to_string(a.rows) +
                         " x " + std::to_string(a.columns) + " with " +
                         std::to_string(a.offsets.size()) + " offsets, x has " +
                         std::to_string(x_size) + " entries, y has " + std::to_string(y_size));
}

} // namespace

template <class Value>
void multiply(const BasicCsrMatrix<Value>& a, std::span<const Real> x, std::span<Real> y)
{
    check_product_shape("multiply", a, x.size(), y.size());
    Real* const ys = y.data();
    for_each_row_product(a, x, [ys](Index r, Real ax) { ys[r] = ax; });
}

template <class Value>
void residual(const BasicCsrMatrix<Value>& a, std::span<const Real> b, std::span<const Real> x,
              std::span<Real> r, MatrixTraffic& traffic)
{
    check_product_shape("residual", a, x.size(), r.size());
    if (b.size() != r.size())
        throw InputError("csr residual: b has " + std::to_string(b.size()) + " entries, r has " +
                         std::to_string(r.size()));
    const auto start = std::chrono::steady_clock::now();
    const Real* const bs = b.data();
    Real* const rs = r.data();
    for_each_row_product(a, x, [bs, rs](Index i, Real ax) { rs[i] = bs[i] - ax; });
    traffic.seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    traffic.bytes += product_bytes(a) + static_cast<double>(a.rows) * sizeof(Real);
}

template <class Value>
void multiply_add(const BasicCsrMatrix<Value>& a, std::span<const Real> x, std::span<Real> y,
                  MatrixTraffic& traffic)
{
    check_product_shape("multiply_add", a, x.size(), y.size());
    const auto start = std::chrono::steady_clock::now();
    Real* const ys = y.data();
    for_each_row_product(a, x, [ys](Index r, Real ax) { ys[r] += ax; });
    traffic.seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    traffic.bytes += product_bytes(a) + static_cast<double>(a.rows) * sizeof(Real);
}

template <class Value> double product_bytes(const BasicCsrMatrix<Value>& a)
{
    return static_cast<double>(a.nonzeros()) * (sizeof(Value) + sizeof(ColumnIndex)) +
           static_cast<double>(a.rows + 1) * sizeof(Index) +
           static_cast<double>(a.rows + a.columns) * sizeof(Real);
}

template <class Value>
void multiply(const BasicCsrMatrix<Value>& a, std::span<const Real> x, std::span<Real> y,
              MatrixTraffic& traffic)
{
    const auto start = std::chrono::steady_clock::now();
    multiply(a, x, y);
    traffic.seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    traffic.bytes += product_bytes(a);
}

double product_bytes(CsrMatrixRef a)
{
    return a.visit([](const auto& m) { return product_bytes(m); });
}

void multiply(CsrMatrixRef a, std::span<const Real> x, std::span<Real> y)
{
    a.visit([&](const auto& m) { multiply(m, x, y); });
}

void multiply(CsrMatrixRef a, std::span<const Real> x, std::span<Real> y, MatrixTraffic& traffic)
{
    a.visit([&](const auto& m) { multiply(m, x, y, traffic); });
}

void residual(CsrMatrixRef a, std::span<const Real> b, std::span<const Real> x, std::span<Real> r,
              MatrixTraffic& traffic)
{
    a.visit([&](const auto& m) { residual(m, b, x, r, traffic); });
}

template double product_bytes(const CsrMatrix&);
template double product_bytes(const CsrMatrixSingle&);
template void multiply(const CsrMatrix&, std::span<const Real>, std::span<Real>);
template void multiply(const CsrMatrixSingle&, std::span<const Real>, std::span<Real>);
template void multiply(const CsrMatrix&, std::span<const Real>, std::span<Real>, MatrixTraffic&);
template void multiply(const CsrMatrixSingle&, std::span<const Real>, std::span<Real>,
                       MatrixTraffic&);
template void residual(const CsrMatrix&, std::span<const Real>, std::span<const Real>,
                       std::span<Real>, MatrixTraffic&);
template void residual(const CsrMatrixSingle&, std::span<const Real>, std::span<const Real>,
                       std::span<Real>, MatrixTraffic&);
template void multiply_add(const CsrMatrix&, std::span<const Real>, std::span<Real>,
                           MatrixTraffic&);
template void multiply_add(const CsrMatrixSingle&, std::span<const Real>, std::span<Real>,
                           MatrixTraffic&);

} // namespace isph::linsolve
