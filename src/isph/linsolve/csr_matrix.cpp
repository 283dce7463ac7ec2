// linsolve: CSR matrix-vector product.
#include "isph/linsolve/csr_matrix.hpp"

#include <chrono>

#include "isph/core/error.hpp"

#include <string>

namespace isph::linsolve
{

template <class Value>
void multiply(const BasicCsrMatrix<Value>& a, std::span<const Real> x, std::span<Real> y)
{
    // O(1) shape checks only: this runs every Krylov iteration. solve() validates the structure.
    if (static_cast<Index>(x.size()) != a.columns || static_cast<Index>(y.size()) != a.rows ||
        static_cast<Index>(a.offsets.size()) != a.rows + 1)
        throw InputError("csr multiply: matrix is " + std::to_string(a.rows) + " x " +
                         std::to_string(a.columns) + " with " + std::to_string(a.offsets.size()) +
                         " offsets, x has " + std::to_string(x.size()) + " entries, y has " +
                         std::to_string(y.size()));

    const Index* offsets = a.offsets.data();
    const ColumnIndex* cols = a.cols.data();
    const Value* values = a.values.data();
    const Real* xs = x.data();
    Real* ys = y.data();
    const Index rows = a.rows;
    // Each row is summed by one thread in a fixed order: the result is thread-count independent.
    // Four partial sums (entries 4k, 4k+1, 4k+2, 4k+3) instead of one: a single running sum makes
    // every entry wait for the previous addition (4 cycles), and the compiler may not reorder it
    // without -ffast-math; measured on the 2D PPE, a product 2.1x faster (docs/benchmarks.md).
#pragma omp parallel for schedule(static) if (a.nonzeros() >= parallel_min_work)
    for (Index r = 0; r < rows; ++r)
    {
        Real s0 = 0, s1 = 0, s2 = 0, s3 = 0;
        const Index last = offsets[r + 1];
        Index p = offsets[r];
        for (; p + 4 <= last; p += 4)
        {
            s0 += values[p] * xs[cols[p]];
            s1 += values[p + 1] * xs[cols[p + 1]];
            s2 += values[p + 2] * xs[cols[p + 2]];
            s3 += values[p + 3] * xs[cols[p + 3]];
        }
        for (; p < last; ++p)
            s0 += values[p] * xs[cols[p]];
        ys[r] = (s0 + s1) + (s2 + s3);
    }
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

template double product_bytes(const CsrMatrix&);
template double product_bytes(const CsrMatrixSingle&);
template void multiply(const CsrMatrix&, std::span<const Real>, std::span<Real>);
template void multiply(const CsrMatrixSingle&, std::span<const Real>, std::span<Real>);
template void multiply(const CsrMatrix&, std::span<const Real>, std::span<Real>, MatrixTraffic&);
template void multiply(const CsrMatrixSingle&, std::span<const Real>, std::span<Real>,
                       MatrixTraffic&);

} // namespace isph::linsolve
