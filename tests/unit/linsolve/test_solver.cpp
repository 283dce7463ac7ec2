// Tests of linsolve: CSR product, BiCGSTAB/CG with none/jacobi/ilu0/amg, reports, determinism.
#include "isph/core/error.hpp"
#include "isph/linsolve/csr_matrix.hpp"
#include "isph/linsolve/solver.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

namespace
{

using isph::Index;
using isph::Real;
using isph::linsolve::CsrMatrix;
using isph::linsolve::SolverControl;
using isph::linsolve::SolverReport;

/// Appends one row (entries in the given, possibly unsorted, order).
void push_row(CsrMatrix& a, const std::vector<std::pair<Index, Real>>& entries)
{
    for (const auto& [c, v] : entries)
    {
        a.cols.push_back(c);
        a.values.push_back(v);
    }
    a.offsets.push_back(a.nonzeros());
    ++a.rows;
}

/// 2D convection-diffusion on an n x n interior grid with homogeneous Dirichlet boundaries
/// (eliminated), scaled by h^2, central differences: -lap u + c (u_x + u_y), gamma = c h / 2.
/// gamma = 0 is the five-point Poisson matrix (4 on the diagonal, -1 per neighbour). Rows are
/// stored diagonal first, so columns are unsorted.
CsrMatrix convection_diffusion_2d(Index n, Real gamma)
{
    CsrMatrix a;
    a.columns = n * n;
    for (Index j = 0; j < n; ++j)
        for (Index i = 0; i < n; ++i)
        {
            const Index row = j * n + i;
            std::vector<std::pair<Index, Real>> entries{{row, 4.0}};
            if (i > 0)
                entries.emplace_back(row - 1, -1.0 - gamma);
            if (i + 1 < n)
                entries.emplace_back(row + 1, -1.0 + gamma);
            if (j > 0)
                entries.emplace_back(row - n, -1.0 - gamma);
            if (j + 1 < n)
                entries.emplace_back(row + n, -1.0 + gamma);
            push_row(a, entries);
        }
    return a;
}

/// Five-point Poisson matrix on an n x n interior grid (symmetric positive definite).
CsrMatrix poisson_2d(Index n)
{
    return convection_diffusion_2d(n, 0.0);
}

/// Same matrix with the columns of every row sorted.
CsrMatrix sorted_copy(const CsrMatrix& a)
{
    CsrMatrix s;
    s.columns = a.columns;
    for (Index r = 0; r < a.rows; ++r)
    {
        std::vector<std::pair<Index, Real>> entries;
        for (Index p = a.offsets[r]; p < a.offsets[r + 1]; ++p)
            entries.emplace_back(a.cols[p], a.values[p]);
        std::sort(entries.begin(), entries.end());
        push_row(s, entries);
    }
    return s;
}

/// Smooth field plus a fixed pseudo-random perturbation, so every eigencomponent is present.
std::vector<Real> manufactured(Index n)
{
    std::mt19937 rng(12345);
    std::uniform_real_distribution<Real> noise(-0.5, 0.5);
    std::vector<Real> x(static_cast<std::size_t>(n));
    for (Index i = 0; i < n; ++i)
        x[i] = std::sin(0.01 * static_cast<Real>(i)) + 1.0 + noise(rng);
    return x;
}

std::vector<Real> times(const CsrMatrix& a, const std::vector<Real>& x)
{
    std::vector<Real> y(static_cast<std::size_t>(a.rows));
    isph::linsolve::multiply(a, x, y);
    return y;
}

Real norm(const std::vector<Real>& v)
{
    Real s = 0;
    for (const Real e : v)
        s += e * e;
    return std::sqrt(s);
}

Real relative_error(const std::vector<Real>& x, const std::vector<Real>& exact)
{
    std::vector<Real> d(x.size());
    for (std::size_t i = 0; i < x.size(); ++i)
        d[i] = x[i] - exact[i];
    return norm(d) / norm(exact);
}

/// Restores the OpenMP thread count at scope exit.
struct ThreadCountGuard
{
    int saved = omp_get_max_threads();
    ~ThreadCountGuard() { omp_set_num_threads(saved); }
};

struct Combo
{
    std::string method;
    std::string preconditioner;
};

std::string combo_name(const testing::TestParamInfo<Combo>& info)
{
    return info.param.method + "_" + info.param.preconditioner;
}

// --- multiply -------------------------------------------------------------------------------

TEST(CsrMultiply, MatchesDenseReferenceOnRandomSparseMatrix)
{
    for (const Index rows : {Index(37), Index(3001)}) // small, and large enough for all threads
    {
        const Index columns = rows + 16; // rectangular
        std::mt19937 rng(7);
        std::uniform_real_distribution<Real> value(-1.0, 1.0);
        std::bernoulli_distribution present(0.05);
        std::vector<Real> dense(static_cast<std::size_t>(rows * columns), 0.0);
        CsrMatrix a;
        a.columns = columns;
        for (Index r = 0; r < rows; ++r)
        {
            std::vector<std::pair<Index, Real>> entries;
            if (r % 5 != 3) // every fifth row empty
                for (Index c = 0; c < columns; ++c)
                    if (present(rng))
                    {
                        entries.emplace_back(c, value(rng));
                        dense[r * columns + c] = entries.back().second;
                    }
            std::shuffle(entries.begin(), entries.end(), rng); // unsorted columns
            push_row(a, entries);
        }
        std::vector<Real> x(static_cast<std::size_t>(columns));
        for (Real& e : x)
            e = value(rng);
        std::vector<Real> y(static_cast<std::size_t>(rows), 99.0);
        isph::linsolve::multiply(a, x, y);
        for (Index r = 0; r < rows; ++r)
        {
            Real ref = 0;
            Real scale = 0;
            for (Index c = 0; c < columns; ++c)
            {
                ref += dense[r * columns + c] * x[c];
                scale += std::abs(dense[r * columns + c] * x[c]);
            }
            // Only the summation order differs: a few ulps of the sum of magnitudes.
            EXPECT_NEAR(y[r], ref, 1e-14 * std::max(scale, 1.0)) << "row " << r;
            if (r % 5 == 3)
            {
                EXPECT_EQ(y[r], 0.0);
            }
        }
    }
}

TEST(CsrMultiply, FusedResidualAndMultiplyAddGiveTheBitsOfProductThenLoopOnAnyThreadCount)
{
    // residual() and multiply_add() fuse a product with a vector loop; both must
    // give exactly the bits of multiply() followed by that loop, and the work-balanced split of the
    // rows must not depend on the thread count. Rows of 0 to 60 entries, long ones clustered at the
    // start (an uneven split by rows), in double and single precision.
    const Index rows = 5003, columns = rows;
    std::mt19937 rng(13);
    std::uniform_real_distribution<Real> value(-1.0, 1.0);
    std::uniform_int_distribution<Index> column(0, columns - 1);
    CsrMatrix a;
    a.columns = columns;
    for (Index r = 0; r < rows; ++r)
    {
        std::vector<std::pair<Index, Real>> entries;
        const Index length = r < rows / 5 ? 60 : (r * 7) % 23;
        for (Index e = 0; e < length; ++e)
            entries.emplace_back(column(rng), value(rng));
        push_row(a, entries);
    }
    const auto single = isph::linsolve::convert_values<float>(a);
    std::vector<Real> x(static_cast<std::size_t>(columns)), b(static_cast<std::size_t>(rows)),
        y0(static_cast<std::size_t>(rows));
    for (Real& e : x)
        e = value(rng);
    for (Real& e : b)
        e = value(rng);
    for (Real& e : y0)
        e = value(rng);
    auto check = [&](const auto& m)
    {
        omp_set_num_threads(1);
        std::vector<Real> ax(static_cast<std::size_t>(rows));
        isph::linsolve::multiply(m, x, ax);
        for (const int threads : {1, 2, 3})
        {
            omp_set_num_threads(threads);
            isph::linsolve::MatrixTraffic traffic;
            std::vector<Real> product(static_cast<std::size_t>(rows));
            isph::linsolve::multiply(m, x, product);
            EXPECT_EQ(product, ax) << threads;
            std::vector<Real> r(static_cast<std::size_t>(rows));
            isph::linsolve::residual(m, b, x, r, traffic);
            std::vector<Real> y = y0;
            isph::linsolve::multiply_add(m, x, y, traffic);
            for (Index i = 0; i < rows; ++i)
            {
                const auto u = static_cast<std::size_t>(i);
                ASSERT_EQ(r[u], b[u] - ax[u]) << threads << " threads, row " << i;
                ASSERT_EQ(y[u], y0[u] + ax[u]) << threads << " threads, row " << i;
            }
            EXPECT_GT(traffic.bytes, 0.0);
        }
        std::vector<Real> short_b(static_cast<std::size_t>(rows - 1)),
            r(static_cast<std::size_t>(rows));
        isph::linsolve::MatrixTraffic traffic;
        EXPECT_THROW(isph::linsolve::residual(m, short_b, x, r, traffic), isph::InputError);
        std::vector<Real> short_y(static_cast<std::size_t>(rows - 1));
        EXPECT_THROW(isph::linsolve::multiply_add(m, x, short_y, traffic), isph::InputError);
    };
    check(a);
    check(single);
    omp_set_num_threads(2);
}

TEST(CsrMultiply, SizeMismatchThrows)
{
    const CsrMatrix a = poisson_2d(3);
    std::vector<Real> x(9), y(8);
    EXPECT_THROW(isph::linsolve::multiply(a, x, y), isph::InputError);
}

// --- every method x preconditioner on SPD Poisson --------------------------------------------

class PoissonCombo : public testing::TestWithParam<Combo>
{
};

TEST_P(PoissonCombo, SolvesManufacturedDiscreteSystem)
{
    // ||x - x*|| / ||x*|| <= cond_2(A) ||b - A x|| / ||b||. For the five-point matrix on an
    // n x n grid cond_2(A) = cot^2(pi / (2 (n + 1))) (= 389.6 for n = 30), so tolerance 1e-10
    // bounds the error by ~3.9e-8, well below the required 1e-6.
    const Index n = 30;
    const CsrMatrix a = poisson_2d(n);
    const std::vector<Real> exact = manufactured(a.rows);
    const std::vector<Real> b = times(a, exact);
    std::vector<Real> x(b.size(), 0.0);
    SolverControl control{GetParam().method, GetParam().preconditioner, 1e-10, 2000};
    const SolverReport report = isph::linsolve::solve(a, b, x, control);

    EXPECT_TRUE(report.converged);
    EXPECT_EQ(report.reason, "converged");
    EXPECT_GT(report.iterations, 0);
    EXPECT_EQ(report.initial_residual, 1.0); // x0 = 0, so r0 = b
    EXPECT_LE(report.final_residual, 1e-10);
    // The reported residual is the true ||b - A x|| / ||b|| of the returned x (solve() takes it
    // from the convergence check instead of forming it again). Recomputed here in another
    // summation order, each entry of b - A x may differ by at most 2 (k + 1) eps sum_j |a_ij x_j|
    // (k <= 5 entries a row, forward error of a sum), so the norms by at most that vector's norm.
    CsrMatrix abs_a = a;
    for (Real& v : abs_a.values)
        v = std::abs(v);
    std::vector<Real> abs_x(x.size());
    for (std::size_t i = 0; i < x.size(); ++i)
        abs_x[i] = std::abs(x[i]);
    const std::vector<Real> ax = times(a, x), abs_ax = times(abs_a, abs_x);
    Real r2 = 0, b2 = 0, e2 = 0;
    for (std::size_t i = 0; i < b.size(); ++i)
    {
        r2 += (b[i] - ax[i]) * (b[i] - ax[i]);
        b2 += b[i] * b[i];
        e2 += abs_ax[i] * abs_ax[i];
    }
    const Real rounding = 12 * std::numeric_limits<Real>::epsilon() * std::sqrt(e2 / b2);
    EXPECT_NEAR(report.final_residual, std::sqrt(r2 / b2), rounding);
    const Real cond = std::pow(1.0 / std::tan(std::numbers::pi / (2.0 * (n + 1))), 2);
    const Real error = relative_error(x, exact);
    EXPECT_LE(error, cond * report.final_residual * (1 + 1e-6));
    EXPECT_LT(error, 1e-6);
}

TEST_P(PoissonCombo, WarmStartFromExactSolutionConvergesImmediately)
{
    const CsrMatrix a = poisson_2d(20);
    const std::vector<Real> exact = manufactured(a.rows);
    const std::vector<Real> b = times(a, exact);
    std::vector<Real> x = exact;
    SolverControl control{GetParam().method, GetParam().preconditioner, 1e-10, 2000};
    const SolverReport report = isph::linsolve::solve(a, b, x, control);
    EXPECT_TRUE(report.converged);
    EXPECT_EQ(report.reason, "converged");
    EXPECT_LE(report.iterations, 1);
    EXPECT_LE(report.initial_residual, 1e-10);
    EXPECT_LE(report.final_residual, 1e-10);
    EXPECT_LT(relative_error(x, exact), 1e-12);
}

TEST_P(PoissonCombo, ZeroRhsGivesZeroSolution)
{
    const CsrMatrix a = poisson_2d(10);
    const std::vector<Real> b(static_cast<std::size_t>(a.rows), 0.0);
    std::vector<Real> x = manufactured(a.rows); // nonzero initial guess must be discarded
    SolverControl control{GetParam().method, GetParam().preconditioner, 1e-10, 2000};
    const SolverReport report = isph::linsolve::solve(a, b, x, control);
    EXPECT_TRUE(report.converged);
    EXPECT_EQ(report.reason, "zero_rhs");
    EXPECT_EQ(report.iterations, 0);
    EXPECT_EQ(report.final_residual, 0.0);
    for (const Real e : x)
        EXPECT_EQ(e, 0.0);
}

TEST_P(PoissonCombo, NanInMatrixReportsNonFiniteWithoutHanging)
{
    CsrMatrix a = poisson_2d(10);
    a.values[57] = std::numeric_limits<Real>::quiet_NaN();
    const std::vector<Real> b(static_cast<std::size_t>(a.rows), 1.0);
    std::vector<Real> x(b.size(), 0.0);
    // No iteration cap to lean on: the NaN itself must stop the solver.
    SolverControl control{GetParam().method, GetParam().preconditioner, 1e-10,
                          std::numeric_limits<int>::max()};
    const SolverReport report = isph::linsolve::solve(a, b, x, control);
    EXPECT_FALSE(report.converged);
    EXPECT_EQ(report.reason, "non_finite");
    EXPECT_LE(report.iterations, 1);
}

TEST_P(PoissonCombo, NanInRhsOrInitialGuessReportsNonFinite)
{
    const CsrMatrix a = poisson_2d(10);
    SolverControl control{GetParam().method, GetParam().preconditioner, 1e-10, 2000};
    {
        std::vector<Real> b(static_cast<std::size_t>(a.rows), 1.0);
        b[3] = std::numeric_limits<Real>::quiet_NaN();
        std::vector<Real> x(b.size(), 0.0);
        const SolverReport report = isph::linsolve::solve(a, b, x, control);
        EXPECT_EQ(report.reason, "non_finite");
        EXPECT_FALSE(report.converged);
    }
    {
        const std::vector<Real> b(static_cast<std::size_t>(a.rows), 1.0);
        std::vector<Real> x(b.size(), 0.0);
        x[5] = std::numeric_limits<Real>::infinity();
        const SolverReport report = isph::linsolve::solve(a, b, x, control);
        EXPECT_EQ(report.reason, "non_finite");
        EXPECT_FALSE(report.converged);
    }
}

INSTANTIATE_TEST_SUITE_P(AllCombos, PoissonCombo,
                         testing::Values(Combo{"bicgstab", "none"}, Combo{"bicgstab", "jacobi"},
                                         Combo{"bicgstab", "ilu0"}, Combo{"bicgstab", "amg"},
                                         Combo{"cg", "none"}, Combo{"cg", "jacobi"},
                                         Combo{"cg", "ilu0"}, Combo{"cg", "amg"},
                                         Combo{"gmres", "none"}, Combo{"gmres", "jacobi"},
                                         Combo{"gmres", "ilu0"}, Combo{"gmres", "amg"}),
                         combo_name);

// --- nonsymmetric ---------------------------------------------------------------------------

class ConvectionDiffusion : public testing::TestWithParam<Combo>
{
};

TEST_P(ConvectionDiffusion, BicgstabSolvesNonsymmetricSystem)
{
    const CsrMatrix a = convection_diffusion_2d(30, 0.4); // cell Peclet 0.8
    bool symmetric = true;
    const CsrMatrix s = sorted_copy(a);
    for (Index p = s.offsets[0]; p < s.offsets[1]; ++p)
        if (s.cols[p] == 1)
            symmetric = s.values[p] == s.values[s.offsets[1]]; // a_01 vs a_10
    ASSERT_FALSE(symmetric);

    const std::vector<Real> exact = manufactured(a.rows);
    const std::vector<Real> b = times(a, exact);
    std::vector<Real> x(b.size(), 0.0);
    SolverControl control{GetParam().method, GetParam().preconditioner, 1e-10, 2000};
    const SolverReport report = isph::linsolve::solve(a, b, x, control);
    EXPECT_TRUE(report.converged);
    EXPECT_EQ(report.reason, "converged");
    EXPECT_LE(report.final_residual, 1e-10);
    // The matrix is diagonally dominant and better conditioned than the Poisson one above.
    EXPECT_LT(relative_error(x, exact), 1e-6);
}

INSTANTIATE_TEST_SUITE_P(Bicgstab, ConvectionDiffusion,
                         testing::Values(Combo{"bicgstab", "ilu0"}, Combo{"bicgstab", "jacobi"},
                                         Combo{"bicgstab", "amg"}, Combo{"gmres", "ilu0"},
                                         Combo{"gmres", "jacobi"}, Combo{"gmres", "amg"}),
                         combo_name);

// --- reports --------------------------------------------------------------------------------

TEST(Solver, MaxIterationsReportsNotConverged)
{
    const CsrMatrix a = poisson_2d(50);
    const std::vector<Real> b = times(a, manufactured(a.rows));
    for (const std::string method : {"bicgstab", "cg", "gmres"})
    {
        std::vector<Real> x(b.size(), 0.0);
        SolverControl control{method, "none", 1e-12, 2};
        const SolverReport report = isph::linsolve::solve(a, b, x, control);
        EXPECT_FALSE(report.converged) << method;
        EXPECT_EQ(report.reason, "max_iterations") << method;
        EXPECT_EQ(report.iterations, 2) << method;
        EXPECT_TRUE(std::isfinite(report.final_residual)) << method;
        EXPECT_GT(report.final_residual, 1e-12) << method;
        EXPECT_LT(report.final_residual, report.initial_residual) << method;
    }
}

TEST(Solver, StopsOnTheRoundOffFloor)
{
    // Rows scaled 1e6 against a smooth solution near 1e4 (the PPE's situation at rest): b = A x*
    // is small against |A| |x*|, and a tolerance of 1e-15 lies below what the true residual can
    // show. Each method must stop with "round_off_floor" (not run to max_iterations), its
    // residual within the rounding bound gamma_6 || |b| + |A| |x| || (5-entry rows; Higham 2002,
    // section 3.5) computed here independently, and its solution within cond(A) times that
    // residual of x* (cond = cot^2(pi / (2 (n + 1))), the 1.01 for the bound's own rounding).
    const Index n = 40;
    CsrMatrix a = poisson_2d(n);
    for (auto& v : a.values)
        v *= 1e6;
    std::vector<Real> exact(static_cast<std::size_t>(a.rows));
    for (Index i = 0; i < a.rows; ++i)
        exact[i] = 1e4 * (1 + 0.1 * std::sin(0.05 * static_cast<Real>(i)));
    const std::vector<Real> b = times(a, exact);
    const Real cond = std::pow(1.0 / std::tan(std::numbers::pi / (2.0 * (n + 1))), 2);
    for (const std::string method : {"bicgstab", "cg", "gmres"})
    {
        std::vector<Real> x(b.size(), 0.0);
        const SolverControl control{method, "ilu0", 1e-15, 1000};
        const SolverReport report = isph::linsolve::solve(a, b, x, control);
        EXPECT_TRUE(report.converged) << method;
        EXPECT_EQ(report.reason, "round_off_floor") << method;
        EXPECT_LT(report.iterations, control.max_iterations) << method;
        EXPECT_GT(report.final_residual, 1e-15) << method;
        std::vector<Real> bound(b.size());
        for (Index r = 0; r < a.rows; ++r)
        {
            bound[r] = std::abs(b[r]);
            for (Index p = a.offsets[r]; p < a.offsets[r + 1]; ++p)
                bound[r] += std::abs(a.values[p]) * std::abs(x[a.cols[p]]);
        }
        const Real u = std::numeric_limits<Real>::epsilon() / 2;
        const Real floor = 6 * u / (1 - 6 * u) * norm(bound) / norm(b);
        EXPECT_LE(report.final_residual, floor) << method;
        EXPECT_LE(relative_error(x, exact), 1.01 * cond * report.final_residual) << method;
    }
}

TEST(Solver, BreakdownIsReported)
{
    // [[0, 1], [1, 0]] with b = e0: p . A p = 0 (cg) and r0 . A r0 = 0 (bicgstab).
    CsrMatrix a;
    a.columns = 2;
    push_row(a, {{1, 1.0}});
    push_row(a, {{0, 1.0}});
    const std::vector<Real> b{1.0, 0.0};
    for (const std::string method : {"bicgstab", "cg"})
    {
        std::vector<Real> x(2, 0.0);
        const SolverReport report = isph::linsolve::solve(a, b, x, {method, "none", 1e-10, 100});
        EXPECT_FALSE(report.converged) << method;
        EXPECT_EQ(report.reason, "breakdown") << method;
    }
}

TEST(Solver, Ilu0ZeroPivotFallsBackToJacobi)
{
    // Poisson 10 x 10 with two bad ILU(0) pivots. Row 1: a_11 = 1/4 gives
    // u_11 = a_11 - l_10 u_01 = 1/4 - (-1/4)(-1) = 0 exactly. Row 99: no diagonal entry stored.
    // Both rows fall back to Jacobi instead of dividing by zero.
    const CsrMatrix poisson = poisson_2d(10);
    CsrMatrix a;
    a.columns = poisson.columns;
    for (Index r = 0; r < poisson.rows; ++r)
    {
        std::vector<std::pair<Index, Real>> entries;
        for (Index p = poisson.offsets[r]; p < poisson.offsets[r + 1]; ++p)
            if (!(r == 99 && poisson.cols[p] == 99))
                entries.emplace_back(poisson.cols[p],
                                     r == 1 && poisson.cols[p] == 1 ? 0.25 : poisson.values[p]);
        push_row(a, entries);
    }
    const std::vector<Real> exact = manufactured(a.rows);
    const std::vector<Real> b = times(a, exact);
    std::vector<Real> x(b.size(), 0.0);
    SolverReport report;
    EXPECT_NO_THROW(report = isph::linsolve::solve(a, b, x, {"bicgstab", "ilu0", 1e-12, 1000}));
    EXPECT_TRUE(report.converged) << report.reason;
    EXPECT_TRUE(std::isfinite(report.final_residual));
    EXPECT_LT(relative_error(x, exact), 1e-8);
}

TEST(Solver, Ilu0IndependentOfColumnOrderWithinRows)
{
    const CsrMatrix unsorted = convection_diffusion_2d(25, 0.3);
    const CsrMatrix sorted = sorted_copy(unsorted);
    const std::vector<Real> b = times(sorted, manufactured(sorted.rows));
    std::vector<Real> x_unsorted(b.size(), 0.0), x_sorted(b.size(), 0.0);
    const SolverControl control{"bicgstab", "ilu0", 1e-10, 2000};
    const SolverReport ru = isph::linsolve::solve(unsorted, b, x_unsorted, control);
    const SolverReport rs = isph::linsolve::solve(sorted, b, x_sorted, control);
    ASSERT_TRUE(ru.converged);
    ASSERT_TRUE(rs.converged);
    // Same factors; only the rounding of A x differs with the storage order.
    EXPECT_LE(std::abs(ru.iterations - rs.iterations), 1);
    EXPECT_LT(relative_error(x_unsorted, x_sorted), 1e-8);
}

TEST(Solver, BadInputThrowsInputError)
{
    const CsrMatrix a = poisson_2d(4);
    std::vector<Real> b(16, 1.0), x(16, 0.0);
    try
    {
        isph::linsolve::solve(a, b, x, {"minres", "ilu0", 1e-8, 10});
        FAIL() << "no throw for unknown method";
    }
    catch (const isph::InputError& e)
    {
        const std::string what = e.what();
        EXPECT_NE(what.find("minres"), std::string::npos) << what;
        EXPECT_NE(what.find("bicgstab"), std::string::npos) << what;
        EXPECT_NE(what.find("gmres"), std::string::npos) << what;
        EXPECT_NE(what.find("cg"), std::string::npos) << what;
    }
    try
    {
        isph::linsolve::solve(a, b, x, {"cg", "ilu", 1e-8, 10});
        FAIL() << "no throw for unknown preconditioner";
    }
    catch (const isph::InputError& e)
    {
        const std::string what = e.what();
        for (const char* name : {"none", "jacobi", "ilu0", "amg"})
            EXPECT_NE(what.find(name), std::string::npos) << what;
    }
    std::vector<Real> short_b(15, 1.0), short_x(15, 0.0);
    EXPECT_THROW(isph::linsolve::solve(a, short_b, x, {}), isph::InputError);
    EXPECT_THROW(isph::linsolve::solve(a, b, short_x, {}), isph::InputError);
    CsrMatrix rectangular = a;
    rectangular.columns = 17;
    EXPECT_THROW(isph::linsolve::solve(rectangular, b, x, {}), isph::InputError);
    CsrMatrix bad_column = a;
    bad_column.cols[3] = 16;
    EXPECT_THROW(isph::linsolve::solve(bad_column, b, x, {}), isph::InputError);
    EXPECT_THROW(isph::linsolve::solve(a, b, x, {"cg", "none", -1.0, 10}), isph::InputError);
    EXPECT_THROW(isph::linsolve::solve(a, b, x, {"cg", "none", 1e-8, -1}), isph::InputError);
}

// --- determinism ----------------------------------------------------------------------------

TEST(Solver, BitIdenticalForAnyThreadCount)
{
    ThreadCountGuard guard;
    // 100 x 100 = 10000 unknowns: three reduction blocks (the last one partial), so the
    // threads really split the dot products.
    const CsrMatrix poisson = poisson_2d(100);
    const CsrMatrix convection = convection_diffusion_2d(100, 0.4);
    struct Case
    {
        const CsrMatrix* a;
        Combo combo;
    };
    const std::vector<Case> cases{
        {&poisson, {"cg", "none"}},          {&poisson, {"cg", "jacobi"}},
        {&poisson, {"cg", "ilu0"}},          {&poisson, {"cg", "amg"}},
        {&convection, {"bicgstab", "none"}}, {&convection, {"bicgstab", "jacobi"}},
        {&convection, {"bicgstab", "ilu0"}}, {&convection, {"bicgstab", "amg"}},
        {&convection, {"gmres", "jacobi"}},  {&convection, {"gmres", "amg"}}};
    for (const Case& c : cases)
    {
        const std::vector<Real> b = times(*c.a, manufactured(c.a->rows));
        const SolverControl control{c.combo.method, c.combo.preconditioner, 1e-10, 5000};
        std::vector<std::vector<Real>> xs;
        std::vector<SolverReport> reports;
        for (const int threads : {1, 2, 3})
        {
            omp_set_num_threads(threads);
            std::vector<Real> x(b.size(), 0.0);
            reports.push_back(isph::linsolve::solve(*c.a, b, x, control));
            xs.push_back(x);
        }
        const std::string name = c.combo.method + "+" + c.combo.preconditioner;
        ASSERT_TRUE(reports[0].converged) << name;
        for (std::size_t k = 1; k < xs.size(); ++k)
        {
            EXPECT_EQ(reports[k].iterations, reports[0].iterations) << name;
            EXPECT_EQ(
                std::memcmp(&reports[k].final_residual, &reports[0].final_residual, sizeof(Real)),
                0)
                << name;
            EXPECT_EQ(std::memcmp(xs[k].data(), xs[0].data(), xs[0].size() * sizeof(Real)), 0)
                << name << ": x differs between 1 and " << k + 1 << " threads";
        }
    }
}

} // namespace
