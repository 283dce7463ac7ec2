// Tests of the single-precision matrix path (CsrMatrixSingle, ppe.matrix_precision): every
// product and solve reads the float values into double, the AMG's coarse levels stay double.
#include "isph/linsolve/amg.hpp"
#include "isph/linsolve/csr_matrix.hpp"
#include "isph/linsolve/solver.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

namespace
{

using isph::Index;
using isph::Real;
using isph::linsolve::CsrMatrix;
using isph::linsolve::CsrMatrixSingle;
using isph::linsolve::SolverControl;

/// Five-point Poisson matrix on an n x n interior grid (Dirichlet boundaries eliminated),
/// times `scale`; diagonal first in each row.
CsrMatrix poisson_2d(Index n, Real scale)
{
    CsrMatrix a;
    a.rows = a.columns = n * n;
    for (Index j = 0; j < n; ++j)
        for (Index i = 0; i < n; ++i)
        {
            const Index row = j * n + i;
            auto put = [&](Index c, Real v)
            {
                a.cols.push_back(static_cast<isph::linsolve::ColumnIndex>(c));
                a.values.push_back(v * scale);
            };
            put(row, 4.0);
            if (i > 0)
                put(row - 1, -1.0);
            if (i + 1 < n)
                put(row + 1, -1.0);
            if (j > 0)
                put(row - n, -1.0);
            if (j + 1 < n)
                put(row + n, -1.0);
            a.offsets.push_back(a.nonzeros());
        }
    return a;
}

std::vector<Real> smooth_field(Index rows)
{
    std::vector<Real> x(static_cast<std::size_t>(rows));
    for (Index i = 0; i < rows; ++i)
        x[static_cast<std::size_t>(i)] = std::sin(0.37 * static_cast<Real>(i)) + 0.5;
    return x;
}

Real relative_difference(const std::vector<Real>& x, const std::vector<Real>& y)
{
    Real d = 0, n = 0;
    for (std::size_t i = 0; i < x.size(); ++i)
    {
        d += (x[i] - y[i]) * (x[i] - y[i]);
        n += y[i] * y[i];
    }
    return std::sqrt(d / n);
}

TEST(MatrixPrecision, ExactlyRepresentableMatrixGivesTheSameBits)
{
    // The Poisson entries 4 and -1 are exact in float: the single-precision matrix is the same
    // operator, and since every product and sum is done in double in the same order, products,
    // AMG hierarchy and solution must be bit-identical to the double path's.
    const CsrMatrix a = poisson_2d(40, 1.0);
    const CsrMatrixSingle s = isph::linsolve::convert_values<float>(a);
    const std::vector<Real> x = smooth_field(a.rows);
    std::vector<Real> ya(x.size()), ys(x.size());
    isph::linsolve::multiply(a, x, ya);
    isph::linsolve::multiply(s, x, ys);
    EXPECT_EQ(ya, ys);
    EXPECT_DOUBLE_EQ(isph::linsolve::product_bytes(s),
                     isph::linsolve::product_bytes(a) - 4.0 * static_cast<Real>(a.nonzeros()));

    for (const std::string preconditioner : {"jacobi", "ilu0", "amg"})
    {
        SolverControl control{"bicgstab", preconditioner, 1e-10, 500};
        std::vector<Real> xa(x.size(), 0.0), xs(x.size(), 0.0);
        const auto ra = isph::linsolve::solve(a, ya, xa, control);
        const auto rs = isph::linsolve::solve(s, ya, xs, control);
        EXPECT_TRUE(ra.converged) << preconditioner;
        EXPECT_EQ(ra.iterations, rs.iterations) << preconditioner;
        EXPECT_EQ(xa, xs) << preconditioner;
    }
    const isph::linsolve::AmgHierarchy ha(a), hs(s);
    EXPECT_EQ(ha.level_rows(), hs.level_rows());
    ASSERT_GE(hs.levels(), 2);
    EXPECT_EQ(hs.level_operator(0).as_single(), &s);
    ASSERT_NE(hs.level_operator(1).as_double(), nullptr); // coarse levels stay double
    EXPECT_EQ(ha.level_operator(1).as_double()->values, hs.level_operator(1).as_double()->values);
}

TEST(MatrixPrecision, RoundedMatrixSolutionWithinThePerturbationBound)
{
    // Scaled by 1/3 the entries are not exact in float: the stored matrix is A + dA with
    // |dA_ij| <= 2^-24 |A_ij| (rounding to nearest), dA symmetric like A. So
    // ||dA||_2 <= ||dA||_inf <= 2^-24 ||A||_inf = 2^-24 * 8/3, while
    // ||A||_2 = lambda_max = 4/3 (1 + cos(pi / (n + 1))): eta = ||dA|| / ||A|| is at most
    // 2^-24 * 2 / (1 + cos(pi / (n + 1))). Perturbation theory bounds the change of the exact
    // solution by cond eta / (1 - cond eta), cond = cot^2(pi / (2 (n + 1))); each solve adds at
    // most cond * its final residual (the 1.01 covers cond(A + dA) > cond(A), by < 2 cond eta).
    // The difference must also be non-zero: the two matrices do differ.
    const Index n = 30;
    const CsrMatrix a = poisson_2d(n, 1.0 / 3.0);
    const CsrMatrixSingle s = isph::linsolve::convert_values<float>(a);
    const std::vector<Real> exact = smooth_field(a.rows);
    std::vector<Real> b(exact.size());
    isph::linsolve::multiply(a, exact, b);
    const Real tolerance = 1e-12;
    SolverControl control{"bicgstab", "amg", tolerance, 500};
    std::vector<Real> xa(b.size(), 0.0), xs(b.size(), 0.0);
    const auto ra = isph::linsolve::solve(a, b, xa, control);
    const auto rs = isph::linsolve::solve(s, b, xs, control);
    ASSERT_TRUE(ra.converged);
    ASSERT_TRUE(rs.converged);
    // The same hierarchy class on a nearly equal operator: at most one iteration apart.
    EXPECT_LE(std::abs(ra.iterations - rs.iterations), 1);
    const Real pi = std::numbers::pi;
    const Real cond = std::pow(1.0 / std::tan(pi / (2.0 * (n + 1))), 2);
    const Real eta = std::ldexp(1.0, -24) * 2 / (1 + std::cos(pi / (n + 1)));
    const Real bound =
        cond * eta / (1 - cond * eta) + 1.01 * cond * (ra.final_residual + rs.final_residual);
    const Real diff = relative_difference(xs, xa);
    EXPECT_LE(diff, bound);
    EXPECT_GT(diff, 0.0);
    EXPECT_LE(relative_difference(xa, exact), cond * ra.final_residual * (1 + 1e-6));
}

TEST(MatrixPrecision, RefreshKeepsTheFinestPrecision)
{
    // A hierarchy built on a double matrix refreshed to a single one (and back) uses the new
    // matrix in place, and the solve through it converges as a fresh one does.
    const CsrMatrix a = poisson_2d(32, 1.0 / 3.0);
    const CsrMatrixSingle s = isph::linsolve::convert_values<float>(a);
    isph::linsolve::AmgHierarchy h(a);
    std::vector<Index> identity(static_cast<std::size_t>(a.rows));
    for (Index i = 0; i < a.rows; ++i)
        identity[static_cast<std::size_t>(i)] = i;
    ASSERT_TRUE(h.refresh_finest(s, identity));
    EXPECT_EQ(h.level_operator(0).as_single(), &s);
    const std::vector<Real> b = smooth_field(a.rows);
    SolverControl control{"bicgstab", "amg", 1e-10, 500};
    std::vector<Real> x_kept(b.size(), 0.0), x_fresh(b.size(), 0.0);
    const auto kept = isph::linsolve::solve(s, b, x_kept, control, h);
    const auto fresh = isph::linsolve::solve(s, b, x_fresh, control);
    EXPECT_TRUE(kept.converged);
    EXPECT_TRUE(fresh.converged);
    // The kept coarse levels come from A, the fresh ones from its rounding (6e-8 relative):
    // nearly the same preconditioner, so at most one iteration apart.
    EXPECT_LE(std::abs(kept.iterations - fresh.iterations), 1);
    ASSERT_TRUE(h.refresh_finest(a, identity));
    EXPECT_EQ(h.level_operator(0).as_double(), &a);
}

} // namespace
