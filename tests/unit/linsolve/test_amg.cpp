// Tests of the AMG preconditioner: BiCGSTAB + amg solves 2D and 3D Poisson problems with
// Dirichlet rows to the analytic solution, and its iteration count stays nearly flat under grid
// refinement (issue 4: finer grid within 1.5x of the coarser one).
#include "isph/core/error.hpp"
#include "isph/linsolve/amg.hpp"
#include "isph/linsolve/solver.hpp"

#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace
{

using isph::Index;
using isph::Real;
using isph::linsolve::CsrMatrix;
using isph::linsolve::SolverControl;
using isph::linsolve::SolverReport;

/// Analytic solution: exp(x) sin(y) is harmonic, so -lap u = -2 * dims from the quadratic term.
Real exact_u(Real x, Real y, Real z)
{
    return std::exp(x) * std::sin(y) + x * x + y * y + z * z;
}

struct Problem
{
    CsrMatrix a;
    std::vector<Real> b;
    std::vector<Real> u; ///< analytic solution at the nodes
};

/// -lap u = f on the unit square (dims 2) or cube (dims 3), m intervals a side, second-order
/// finite differences. Every node is an unknown; boundary nodes are Dirichlet rows
/// (1 on the diagonal, u on the right-hand side) that the interior rows reference, so A is
/// nonsymmetric and its rows are scaled 1/h^2 (interior) and 1 (Dirichlet) as in the PPE
/// (fluid rows ~1/dp^2, wall rows ~1). Interior rows are stored diagonal first.
Problem poisson(int dims, Index m)
{
    const Real h = 1.0 / static_cast<Real>(m);
    const Index side = m + 1;
    const Index nz = dims == 3 ? side : 1;
    const Index n = side * side * nz;
    Problem p;
    p.a.rows = p.a.columns = n;
    p.b.resize(static_cast<std::size_t>(n));
    p.u.resize(static_cast<std::size_t>(n));
    const Real f = -2.0 * dims; // -lap(x^2 + y^2 [+ z^2]); exp(x) sin(y) contributes 0
    for (Index k = 0; k < nz; ++k)
        for (Index j = 0; j < side; ++j)
            for (Index i = 0; i < side; ++i)
            {
                const Index row = (k * side + j) * side + i;
                const Real x = i * h, y = j * h, z = dims == 3 ? k * h : 0.0;
                p.u[row] = exact_u(x, y, z);
                const bool boundary =
                    i == 0 || j == 0 || i == m || j == m || (dims == 3 && (k == 0 || k == m));
                if (boundary)
                {
                    p.a.cols.push_back(row);
                    p.a.values.push_back(1.0);
                    p.b[row] = p.u[row];
                }
                else
                {
                    const Real c = 1.0 / (h * h);
                    p.a.cols.push_back(row);
                    p.a.values.push_back(2.0 * dims * c);
                    std::vector<Index> neighbours{row - 1, row + 1, row - side, row + side};
                    if (dims == 3)
                    {
                        neighbours.push_back(row - side * side);
                        neighbours.push_back(row + side * side);
                    }
                    for (const Index q : neighbours)
                    {
                        p.a.cols.push_back(q);
                        p.a.values.push_back(-c);
                    }
                    p.b[row] = f;
                }
                p.a.offsets.push_back(static_cast<Index>(p.a.cols.size()));
            }
    return p;
}

Real max_error(const std::vector<Real>& x, const std::vector<Real>& u)
{
    Real e = 0;
    for (std::size_t i = 0; i < x.size(); ++i)
        e = std::max(e, std::abs(x[i] - u[i]));
    return e;
}

/// Relative residual the solves stop at (the round-off floor of the 2D problem at m = 256, with
/// rows scaled 4/h^2 = 2.6e5, is near 1e-11).
constexpr Real tolerance = 1e-10;

/// ||b||_2
Real norm(const std::vector<Real>& b)
{
    Real s = 0;
    for (const Real v : b)
        s += v * v;
    return std::sqrt(s);
}

/// Solves with BiCGSTAB + AMG from zero; returns the report, x in `x`.
SolverReport solve(const Problem& p, std::vector<Real>& x)
{
    x.assign(p.b.size(), 0.0);
    return isph::linsolve::solve(p.a, p.b, x, SolverControl{"bicgstab", "amg", tolerance, 500});
}

// Tolerances on the error against the analytic solution. The five/seven-point scheme has
// truncation error tau <= h^2/12 (max|u_xxxx| + max|u_yyyy| [+ max|u_zzzz|]) on the unit
// square/cube: u_xxxx = exp(x) sin(y) <= e sin(1) = 2.29, |u_yyyy| likewise <= 2.29, the
// quadratic term adds nothing, so tau <= 0.382 h^2. By the discrete maximum principle the error
// is at most tau * max w, -lap_h w = 1 with w = 0 on the boundary, and w <= x (1 - x) / 2 <= 1/8
// (that comparison function satisfies -lap_h = 1 exactly in 2D and 3D): discretisation error
// <= 0.048 h^2. The solver's residual r adds A^-1 r, at most (1/8 + 1) ||r||_inf (interior rows
// through the same bound, Dirichlet rows passed on with factor 1) <= 1.125 tolerance ||b||_2.
// We test |error| <= 0.048 h^2 + 1.125 tolerance ||b||_2, and that the error falls like h^2.
TEST(Amg, Poisson2dWithDirichletRowsMatchesAnalyticSolution)
{
    std::vector<int> iterations;
    std::vector<Real> errors;
    for (const Index m : {64, 256})
    {
        const Problem p = poisson(2, m);
        std::vector<Real> x;
        const SolverReport r = solve(p, x);
        ASSERT_TRUE(r.converged) << r.reason << ", m = " << m;
        const Real h = 1.0 / static_cast<Real>(m);
        const Real error = max_error(x, p.u);
        EXPECT_LE(error, 0.048 * h * h + 1.125 * tolerance * norm(p.b)) << "m = " << m;
        iterations.push_back(r.iterations);
        errors.push_back(error);
    }
    EXPECT_GT(errors[0] / errors[1], 3.0 * 3.0); // h / 4: second order gives ~16
    std::printf("amg 2D: %d -> %d iterations\n", iterations[0], iterations[1]);
    // Issue 4's criterion: 16x the unknowns, iterations within 1.5x.
    EXPECT_LE(iterations[1], 1.5 * iterations[0])
        << iterations[0] << " -> " << iterations[1] << " iterations";
}

TEST(Amg, Poisson3dWithDirichletRowsMatchesAnalyticSolution)
{
    std::vector<int> iterations;
    std::vector<Real> errors;
    for (const Index m : {16, 32})
    {
        const Problem p = poisson(3, m);
        std::vector<Real> x;
        const SolverReport r = solve(p, x);
        ASSERT_TRUE(r.converged) << r.reason << ", m = " << m;
        const Real h = 1.0 / static_cast<Real>(m);
        const Real error = max_error(x, p.u);
        EXPECT_LE(error, 0.048 * h * h + 1.125 * tolerance * norm(p.b)) << "m = " << m;
        iterations.push_back(r.iterations);
        errors.push_back(error);
    }
    EXPECT_GT(errors[0] / errors[1], 3.0);
    std::printf("amg 3D: %d -> %d iterations\n", iterations[0], iterations[1]);
    // 8x the unknowns, iterations within 1.5x.
    EXPECT_LE(iterations[1], 1.5 * iterations[0])
        << iterations[0] << " -> " << iterations[1] << " iterations";
}

TEST(Amg, HierarchyCoarsensToADenseLevel)
{
    const Problem p = poisson(2, 128);
    const isph::linsolve::AmgHierarchy amg(p.a);
    const auto rows = amg.level_rows();
    ASSERT_GE(rows.size(), 2u);
    EXPECT_EQ(rows.front(), p.a.rows);
    for (std::size_t k = 1; k < rows.size(); ++k)
        EXPECT_LT(rows[k], rows[k - 1]);
    EXPECT_LE(rows.back(), 1500);
    EXPECT_LT(amg.operator_complexity(), 3.0);
}

/// Graph Laplacian of the m x m grid with the dense stencil w(d) = exp(-|d|^2), |dx|, |dy| <= 2
/// (24 neighbours, weights falling off like the SPH Laplacian's), zero row sums (a Neumann
/// problem), diagonal first as the PPE stores it. periodic: the grid wraps round, so the matrix is
/// circulant and the spectrum of D^-1 A is the stencil's symbol, 1 - sum_d w(d) cos(theta . d) /
/// sum_d w(d) at theta = 2 pi (p, q) / m, while the Gershgorin bound of D^-1 A is exactly 2.
CsrMatrix dense_laplacian(Index m, bool periodic)
{
    CsrMatrix a;
    a.rows = a.columns = m * m;
    for (Index y = 0; y < m; ++y)
        for (Index x = 0; x < m; ++x)
        {
            Real diagonal = 0;
            std::vector<std::pair<Index, Real>> row;
            for (Index dy = -2; dy <= 2; ++dy)
                for (Index dx = -2; dx <= 2; ++dx)
                {
                    Index xx = x + dx, yy = y + dy;
                    if (periodic)
                    {
                        xx = (xx + m) % m;
                        yy = (yy + m) % m;
                    }
                    if ((dx == 0 && dy == 0) || xx < 0 || yy < 0 || xx >= m || yy >= m)
                        continue;
                    const Real w = std::exp(-static_cast<Real>(dx * dx + dy * dy));
                    row.emplace_back(yy * m + xx, -w);
                    diagonal += w;
                }
            a.cols.push_back(y * m + x);
            a.values.push_back(diagonal);
            for (const auto& [c, v] : row)
            {
                a.cols.push_back(c);
                a.values.push_back(v);
            }
            a.offsets.push_back(static_cast<Index>(a.cols.size()));
        }
    return a;
}

// Truncating P must keep each row's sum (so P interpolates constants exactly). For a matrix
// with zero row sums (a Neumann graph Laplacian with a 25-point stencil whose weights fall off
// like the SPH Laplacian's, exp(-r^2), so that P has small entries to drop) P 1 = (I - omega D^-1
// A) 1 = 1, so A_c 1 = P^T A P 1 = 0: the coarse operator's row sums vanish to round-off with
// truncation as without, and truncation makes the hierarchy no denser.
TEST(Amg, TruncatedProlongatorKeepsConstantsExact)
{
    const CsrMatrix a = dense_laplacian(64, false);
    isph::linsolve::AmgOptions whole;
    whole.truncation = 0;
    // A threshold that drops entries of this stencil's P (with omega from the estimated rho its
    // smallest entries lie above the default 0.1 of the row's largest).
    isph::linsolve::AmgOptions truncated;
    truncated.truncation = 0.3;
    const isph::linsolve::AmgHierarchy h0(a, whole), h1(a, truncated);
    ASSERT_GE(h1.levels(), 2);
    const CsrMatrix& coarse = *h1.level_operator(1).as_double();
    Real worst = 0, scale = 0;
    for (Index i = 0; i < coarse.rows; ++i)
    {
        Real sum = 0;
        for (Index p = coarse.offsets[i]; p < coarse.offsets[i + 1]; ++p)
        {
            sum += coarse.values[p];
            scale = std::max(scale, std::abs(coarse.values[p]));
        }
        worst = std::max(worst, std::abs(sum));
    }
    EXPECT_LE(worst, 1e-12 * scale) << "coarse row sums with truncation";
    EXPECT_LE(h1.operator_complexity(), h0.operator_complexity());
    EXPECT_LT(h1.level_operator(1).nonzeros(), h0.level_operator(1).nonzeros());
}

// The prolongator is smoothed with omega = (4/3) / rho(D^-1 A) (Vanek, Mandel & Brezina 1996).
// On a dense stencil the Gershgorin bound (2 here) lies far above rho, so the hierarchy estimates
// rho by Arnoldi steps. Against the symbol's exact maximum: the matrix is symmetric with a
// constant diagonal, so D^-1 A is symmetric and its Ritz values lie inside its spectrum (the
// estimate cannot exceed rho); 12 steps must come within 2 % below it. The 2 % is a bound on
// the damping's error well inside what was measured: on the replayed 3D PPE systems, omega from
// 12 to 24 Arnoldi steps (rho 1.55-1.61) all take 3-7 iterations fewer from zero than the
// Gershgorin bound's omega, a third to a half smaller (docs/linsolve.md, "The smoothing's omega").
TEST(Amg, SpectralRadiusEstimateMatchesTheStencilsSymbol)
{
    const Index m = 64;
    const CsrMatrix a = dense_laplacian(m, true);
    Real rho = 0, weights = 0;
    for (Index dy = -2; dy <= 2; ++dy)
        for (Index dx = -2; dx <= 2; ++dx)
            if (dx != 0 || dy != 0)
                weights += std::exp(-static_cast<Real>(dx * dx + dy * dy));
    for (Index p = 0; p < m; ++p)
        for (Index q = 0; q < m; ++q)
        {
            Real symbol = 0;
            for (Index dy = -2; dy <= 2; ++dy)
                for (Index dx = -2; dx <= 2; ++dx)
                    if (dx != 0 || dy != 0)
                        symbol += std::exp(-static_cast<Real>(dx * dx + dy * dy)) *
                                  std::cos(2 * M_PI * static_cast<Real>(p * dx + q * dy) /
                                           static_cast<Real>(m));
            rho = std::max(rho, 1 - symbol / weights);
        }
    ASSERT_LT(rho, 1.9) << "the stencil must be one whose Gershgorin bound is loose";
    const isph::linsolve::AmgHierarchy amg(a);
    ASSERT_GE(amg.levels(), 2);
    const Real estimate = amg.smoothing_spectral_radius(0);
    std::printf("rho(D^-1 A): estimate %.5f, exact %.5f, Gershgorin bound 2\n", estimate, rho);
    EXPECT_LE(estimate, rho * (1 + 1e-12));
    EXPECT_GE(estimate, 0.98 * rho);
    isph::linsolve::AmgOptions gershgorin;
    gershgorin.spectral_radius_iterations = 0;
    EXPECT_DOUBLE_EQ(isph::linsolve::AmgHierarchy(a, gershgorin).smoothing_spectral_radius(0), 2.0);
}

TEST(Amg, MatrixWithoutOffDiagonalsIsSolvedExactly)
{
    // Every row isolated (no strong neighbours): one level, the dense coarse solve.
    CsrMatrix a;
    a.rows = a.columns = 10;
    for (Index i = 0; i < 10; ++i)
    {
        a.cols.push_back(i);
        a.values.push_back(static_cast<Real>(i + 1));
        a.offsets.push_back(i + 1);
    }
    std::vector<Real> b(10, 1.0), x(10, 0.0);
    const SolverReport r =
        isph::linsolve::solve(a, b, x, SolverControl{"bicgstab", "amg", 1e-12, 10});
    EXPECT_TRUE(r.converged);
    EXPECT_LE(r.iterations, 1);
    for (Index i = 0; i < 10; ++i)
        EXPECT_NEAR(x[i], 1.0 / static_cast<Real>(i + 1), 1e-14);
}

} // namespace

TEST(Amg, DiagonalFirstSmootherGivesTheGeneralPathsBits)
{
    // Rows that start with their diagonal are smoothed without the per-entry diagonal test,
    // each entry kept in the same partial sum: the V-cycle must be bit-identical to the general
    // path's. Rows of 1 to 9 entries (a random subset of the 8 neighbours on a grid) cover
    // every remainder of the four-way sums in both sweep directions.
    const Index n = 90;
    CsrMatrix a;
    a.rows = a.columns = n * n;
    std::uint32_t state = 12345;
    auto next = [&]
    {
        state = state * 1664525u + 1013904223u;
        return static_cast<Real>(state >> 8) / static_cast<Real>(1u << 24);
    };
    for (Index j = 0; j < n; ++j)
        for (Index i = 0; i < n; ++i)
        {
            const Index row = j * n + i;
            std::vector<std::pair<Index, Real>> off;
            for (Index dj = -1; dj <= 1; ++dj)
                for (Index di = -1; di <= 1; ++di)
                    if ((di != 0 || dj != 0) && i + di >= 0 && i + di < n && j + dj >= 0 &&
                        j + dj < n && next() < 0.7)
                        off.emplace_back((j + dj) * n + i + di, -0.5 - next());
            Real diagonal = 1e-3;
            for (const auto& e : off)
                diagonal -= e.second;
            a.cols.push_back(static_cast<isph::linsolve::ColumnIndex>(row));
            a.values.push_back(diagonal);
            for (const auto& [c, v] : off)
            {
                a.cols.push_back(static_cast<isph::linsolve::ColumnIndex>(c));
                a.values.push_back(v);
            }
            a.offsets.push_back(a.nonzeros());
        }
    std::vector<Real> r(static_cast<std::size_t>(a.rows));
    for (auto& v : r)
        v = next() - 0.5;
    // The default cycle (backward sweeps only) and cycles with forward pre-sweeps from zero and
    // from a non-zero iterate (the second pre-sweep).
    for (const auto& [pre, post] : {std::pair{0, 2}, std::pair{1, 1}, std::pair{2, 1}})
    {
        SCOPED_TRACE(::testing::Message() << pre << " + " << post << " sweeps");
        isph::linsolve::AmgOptions options;
        options.pre_sweeps = pre;
        options.post_sweeps = post;
        isph::linsolve::AmgOptions general = options;
        general.diagonal_first_path = false;
        const isph::linsolve::AmgHierarchy fast(a, options), slow(a, general);
        ASSERT_GE(fast.levels(), 2);
        std::vector<Real> z_fast(r.size()), z_slow(r.size());
        fast.apply(r, z_fast);
        slow.apply(r, z_slow);
        EXPECT_EQ(z_fast, z_slow);
        // And through a whole solve (sweeps from non-zero iterates).
        std::vector<Real> x_fast(r.size(), 0.0), x_slow(r.size(), 0.0);
        const SolverControl control{"bicgstab", "amg", 1e-10, 200};
        const auto rf = isph::linsolve::solve(a, r, x_fast, control, fast);
        const auto rs = isph::linsolve::solve(a, r, x_slow, control, slow);
        EXPECT_TRUE(rf.converged);
        EXPECT_EQ(rf.iterations, rs.iterations);
        EXPECT_EQ(x_fast, x_slow);
    }
}

/// The 5-point Laplacian on the interior nodes of an m x m grid (Dirichlet values eliminated):
/// symmetric positive definite, rows stored diagonal first.
CsrMatrix interior_laplacian(Index m)
{
    const Index side = m - 1;
    CsrMatrix a;
    a.rows = a.columns = side * side;
    for (Index j = 0; j < side; ++j)
        for (Index i = 0; i < side; ++i)
        {
            const Index row = j * side + i;
            a.cols.push_back(static_cast<isph::linsolve::ColumnIndex>(row));
            a.values.push_back(4.0);
            for (const auto& [di, dj] :
                 {std::pair{-1, 0}, std::pair{1, 0}, std::pair{0, -1}, std::pair{0, 1}})
                if (i + di >= 0 && i + di < side && j + dj >= 0 && j + dj < side)
                {
                    a.cols.push_back(
                        static_cast<isph::linsolve::ColumnIndex>(row + dj * side + di));
                    a.values.push_back(-1.0);
                }
            a.offsets.push_back(a.nonzeros());
        }
    return a;
}

TEST(Amg, CycleWithOneSweepEachSideIsSymmetricAndTheDefaultIsNot)
{
    // CG needs a symmetric preconditioner. With a forward block Gauss-Seidel sweep before the
    // coarse correction and a backward one after it, the post-smoother is the pre-smoother's
    // adjoint for a symmetric A, and R = P^T, so <M u, v> = <u, M v> up to rounding. Each inner
    // product sums n = 10^4 terms whose magnitudes add to about 2.1e3 while the product is about
    // 64, so its rounding is at most n eps 2.1e3 / 64 = 4e-11 relative: 1e-10 allows that. The
    // V(1,1) cycle measured 0 (the two products came out bit-equal); the default V(0,2) cycle
    // 7.5e-2, so its bound, 1e-3, still fails only a cycle that has become symmetric.
    const CsrMatrix a = interior_laplacian(101);
    const auto n = static_cast<std::size_t>(a.rows);
    std::vector<Real> u(n), v(n), mu(n), mv(n);
    std::uint32_t state = 7;
    for (std::size_t i = 0; i < n; ++i)
    {
        state = state * 1664525u + 1013904223u;
        u[i] = static_cast<Real>(state >> 8) / static_cast<Real>(1u << 24) - 0.5;
        state = state * 1664525u + 1013904223u;
        v[i] = static_cast<Real>(state >> 8) / static_cast<Real>(1u << 24) - 0.5;
    }
    auto asymmetry = [&](const isph::linsolve::AmgHierarchy& h)
    {
        h.apply(u, mu);
        h.apply(v, mv);
        Real mu_v = 0, u_mv = 0;
        for (std::size_t i = 0; i < n; ++i)
        {
            mu_v += mu[i] * v[i];
            u_mv += u[i] * mv[i];
        }
        return std::abs(mu_v - u_mv) / std::max(std::abs(mu_v), std::abs(u_mv));
    };
    isph::linsolve::AmgOptions one_each_side;
    one_each_side.pre_sweeps = one_each_side.post_sweeps = 1;
    const isph::linsolve::AmgHierarchy symmetric(a, one_each_side), standard(a);
    ASSERT_GE(symmetric.levels(), 3);
    EXPECT_TRUE(symmetric.symmetric());
    EXPECT_FALSE(standard.symmetric());
    EXPECT_LT(asymmetry(symmetric), 1e-10);
    EXPECT_GT(asymmetry(standard), 1e-3);

    // solve() builds the symmetric cycle for CG itself, and refuses a caller's hierarchy whose
    // cycle is not symmetric, naming the option.
    std::vector<Real> b(n, 1.0), x(n, 0.0);
    const SolverControl cg{"cg", "amg", 1e-10, 200};
    const auto report = isph::linsolve::solve(a, b, x, cg);
    EXPECT_TRUE(report.converged) << report.reason;
    EXPECT_LT(report.iterations, 30);
    x.assign(n, 0.0);
    EXPECT_TRUE(isph::linsolve::solve(a, b, x, cg, symmetric).converged);
    try
    {
        isph::linsolve::solve(a, b, x, cg, standard);
        ADD_FAILURE() << "CG with a non-symmetric cycle was accepted";
    }
    catch (const isph::InputError& e)
    {
        EXPECT_NE(std::string(e.what()).find("pre_sweeps"), std::string::npos) << e.what();
    }
}

TEST(Amg, SmootherIsGaussSeidelInColourOrderOnAnyThreadCount)
{
    // The smoother sweeps its blocks of rows colour by colour, the blocks of a colour at once:
    // no two blocks of a colour may be coupled, and the sweep must then be the serial
    // Gauss-Seidel sweep in the order colour, block, row (backward: the exact reverse). The 5-point
    // Laplacian on 100 x 100 nodes, with symmetric long-range couplings added (row i with row
    // i + 3 331 for every 97th i) so that the blocks need more than two colours. One level
    // (max_levels = 1, too large for the dense solve), so an apply is the fallback's 20
    // alternating sweeps from zero.
    CsrMatrix a;
    {
        const CsrMatrix grid = interior_laplacian(101);
        const Index n = grid.rows;
        std::vector<std::vector<std::pair<Index, Real>>> rows(static_cast<std::size_t>(n));
        for (Index i = 0; i < n; ++i)
            for (Index p = grid.offsets[i]; p < grid.offsets[i + 1]; ++p)
                rows[static_cast<std::size_t>(i)].emplace_back(grid.cols[p], grid.values[p]);
        for (Index i = 0; i + 3331 < n; i += 97)
        {
            rows[static_cast<std::size_t>(i)].emplace_back(i + 3331, -0.25);
            rows[static_cast<std::size_t>(i)].front().second += 0.25;
            rows[static_cast<std::size_t>(i + 3331)].emplace_back(i, -0.25);
            rows[static_cast<std::size_t>(i + 3331)].front().second += 0.25;
        }
        a.rows = a.columns = n;
        for (const auto& r : rows)
        {
            for (const auto& [c, v] : r)
            {
                a.cols.push_back(static_cast<isph::linsolve::ColumnIndex>(c));
                a.values.push_back(v);
            }
            a.offsets.push_back(a.nonzeros());
        }
    }
    // Every row starts with its diagonal (as the PPE's do), so the hierarchy takes 1/a_ii from
    // each row's first entry (inverse_diagonal's fast path) and sweeps by the diagonal-first
    // path, while the reference below finds a_ii by its column: the comparison checks both.
    for (Index i = 0; i < a.rows; ++i)
        ASSERT_EQ(a.cols[a.offsets[i]], i) << "row " << i;
    const auto n = static_cast<std::size_t>(a.rows);
    std::vector<Real> b(n);
    std::uint32_t state = 11;
    for (auto& v : b)
    {
        state = state * 1664525u + 1013904223u;
        v = static_cast<Real>(state >> 8) / static_cast<Real>(1u << 24) - 0.5;
    }
    isph::linsolve::AmgOptions one_level;
    one_level.max_levels = 1;
    std::vector<Real> first;
    for (const int threads : {1, 2, 3})
    {
        omp_set_num_threads(threads);
        const isph::linsolve::AmgHierarchy h(a, one_level);
        ASSERT_EQ(h.levels(), 1);
        const auto [order, start] = h.smoother_colours(0);
        const Index block = h.smoother_block_rows_of_level(0);
        ASSERT_EQ(block, isph::linsolve::AmgHierarchy::smoother_block_rows(a.rows));
        const Index blocks = (a.rows + block - 1) / block;
        ASSERT_EQ(static_cast<Index>(order.size()), blocks);
        EXPECT_GE(start.size(), 4u) << "at least three colours";
        // The team really shares the sweeps (else the thread counts below would all be one).
        EXPECT_EQ(h.sweeps_in_parallel(0), threads > 1) << threads << " threads";
        // Uncoupled within a colour.
        std::vector<Index> colour(static_cast<std::size_t>(blocks), -1);
        for (std::size_t c = 0; c + 1 < start.size(); ++c)
            for (Index e = start[c]; e < start[c + 1]; ++e)
                colour[static_cast<std::size_t>(order[static_cast<std::size_t>(e)])] =
                    static_cast<Index>(c);
        for (Index i = 0; i < a.rows; ++i)
            for (Index p = a.offsets[i]; p < a.offsets[i + 1]; ++p)
            {
                if (a.cols[p] / block != i / block)
                {
                    ASSERT_NE(colour[static_cast<std::size_t>(i / block)],
                              colour[static_cast<std::size_t>(a.cols[p] / block)])
                        << "rows " << i << " and " << a.cols[p];
                }
            }
        // The serial reference: rows in the given order, each updated from the current values;
        // 20 sweeps from zero, alternating forward and backward, as the fallback does.
        auto gauss_seidel = [&](const std::vector<Index>& forward)
        {
            std::vector<Real> xs(n, 0.0);
            for (int sweep = 0; sweep < 20; ++sweep)
                for (std::size_t s = 0; s < forward.size(); ++s)
                {
                    const Index i = sweep % 2 == 1 ? forward[forward.size() - 1 - s] : forward[s];
                    Real sum = b[static_cast<std::size_t>(i)], diagonal = 0;
                    for (Index p = a.offsets[i]; p < a.offsets[i + 1]; ++p)
                        if (a.cols[p] == i)
                            diagonal = a.values[p];
                        else
                            sum -= a.values[p] * xs[static_cast<std::size_t>(a.cols[p])];
                    xs[static_cast<std::size_t>(i)] = sum / diagonal;
                }
            return xs;
        };
        std::vector<Index> colour_order, row_order;
        for (const Index q : order)
            for (Index i = q * block; i < std::min(a.rows, (q + 1) * block); ++i)
                colour_order.push_back(i);
        for (Index i = 0; i < a.rows; ++i)
            row_order.push_back(i);
        const std::vector<Real> expected = gauss_seidel(colour_order);
        const std::vector<Real> in_row_order = gauss_seidel(row_order);
        std::vector<Real> z(n);
        h.apply(b, z);
        auto largest_difference = [&](const std::vector<Real>& u)
        {
            Real worst = 0;
            for (std::size_t i = 0; i < n; ++i)
                worst = std::max(worst, std::abs(u[i] - expected[i]));
            return worst;
        };
        Real scale = 0;
        for (const Real v : expected)
            scale = std::max(scale, std::abs(v));
        // Only the rounding differs: four partial sums of a row against one, and the product with
        // 1/a_ii against the division. Each update rounds a few terms whose magnitudes add to at
        // most 2 |a_ii| max |x| (diagonal dominance), so it differs by a few eps of max |x|, and
        // the sweeps, contractions, carry such differences without growing them: 20 sweeps of
        // about 5 eps each are 2e-14 of max |x|; 1e-13 allows that. Measured: 3.3e-16 (1.5 eps).
        EXPECT_LT(largest_difference(z), 1e-13 * scale) << threads << " threads";
        // The check can fail: the same sweeps in plain row order (another Gauss-Seidel order, not
        // converged after 20 sweeps) end far from the colour order's iterate (measured 6.4e-2
        // of max |x|).
        EXPECT_GT(largest_difference(in_row_order), 1e-4 * scale);
        EXPECT_GT(scale, 0.1); // moved from zero: max |b_i| / a_ii is about 0.5 / 4.5
        if (threads == 1)
            first = z;
        else
            EXPECT_EQ(z, first) << threads << " threads against 1";
    }
    omp_set_num_threads(2);
}

TEST(Amg, SweepsOnOneThreadWhereTheColoursCannotBeShared)
{
    // A banded matrix (half-bandwidth 20, 41 entries a row: every size here is above the
    // parallel threshold, core/threads.hpp). Its 512-row blocks couple only with their
    // neighbours, so they take two colours, alternating: B blocks give two colours of B / 2.
    // On two threads a colour's critical path is ceil(B / 4) blocks; the team shares the sweep
    // only where the two colours' paths together are at most 1/1.75 of the blocks.
    auto banded = [](Index rows)
    {
        CsrMatrix a;
        a.rows = a.columns = rows;
        for (Index i = 0; i < rows; ++i)
        {
            a.cols.push_back(static_cast<isph::linsolve::ColumnIndex>(i));
            a.values.push_back(41.0);
            for (Index j = std::max<Index>(0, i - 20); j <= std::min(rows - 1, i + 20); ++j)
                if (j != i)
                {
                    a.cols.push_back(static_cast<isph::linsolve::ColumnIndex>(j));
                    a.values.push_back(-1.0);
                }
            a.offsets.push_back(a.nonzeros());
        }
        return a;
    };
    isph::linsolve::AmgOptions one_level;
    one_level.max_levels = 1;
    const int before = omp_get_max_threads();
    omp_set_num_threads(2);
    struct Case
    {
        Index rows, blocks;
        bool shared;
    };
    // Levels of fewer than 4 096 rows are cut in 128-row blocks, larger ones in up to 512.
    // 2 blocks: one per colour, the second thread idle (a coarse level of the 2D dam break);
    // 6 blocks: paths 2 + 2 of 6, 1.5x at best (the 2D flume's level 1: 24.4 against 23.6 us,
    // no gain measured); 8 blocks: 2 + 2 of 8; 40 blocks: 10 + 10 of 40.
    for (const Case c :
         {Case{256, 2, false}, Case{768, 6, false}, Case{1024, 8, true}, Case{40 * 512, 40, true}})
    {
        const CsrMatrix a = banded(c.rows);
        ASSERT_GE(a.nonzeros(), isph::parallel_min_work());
        const isph::linsolve::AmgHierarchy h(a, one_level);
        const auto [order, start] = h.smoother_colours(0);
        ASSERT_EQ(static_cast<Index>(order.size()), c.blocks) << c.rows << " rows";
        ASSERT_EQ(start.size(), 3u) << c.blocks << " blocks: two colours";
        EXPECT_EQ(h.sweeps_in_parallel(0), c.shared) << c.blocks << " blocks";
    }
    // One thread never shares.
    omp_set_num_threads(1);
    const CsrMatrix a = banded(40 * 512);
    EXPECT_FALSE(isph::linsolve::AmgHierarchy(a, one_level).sweeps_in_parallel(0));
    omp_set_num_threads(before);
}

TEST(Amg, SweepPrefetchListsEveryGroupOfXABlockReadsOutsideItself)
{
    // The prefetch list of each block against a brute-force one: the distinct 8-row groups of
    // the columns its rows hold outside the block. On the 5-point Laplacian of 100 x 100 nodes
    // (40 blocks of 256 rows, each reading the grid rows above and below it) and with 1 and 2
    // threads building the lists.
    const CsrMatrix a = interior_laplacian(101);
    const Index block = isph::linsolve::AmgHierarchy::smoother_block_rows(a.rows);
    const Index blocks = (a.rows + block - 1) / block;
    isph::linsolve::AmgOptions one_level;
    one_level.max_levels = 1;
    const int before = omp_get_max_threads();
    std::size_t listed = 0;
    for (const int threads : {1, 2})
    {
        omp_set_num_threads(threads);
        const isph::linsolve::AmgHierarchy h(a, one_level);
        for (Index q = 0; q < blocks; ++q)
        {
            std::set<Index> expected;
            for (Index i = q * block; i < std::min(a.rows, (q + 1) * block); ++i)
                for (Index p = a.offsets[i]; p < a.offsets[i + 1]; ++p)
                    if (a.cols[p] / block != q)
                        expected.insert(a.cols[p] / 8 * 8);
            const auto lines = h.smoother_remote_lines(0, q);
            const std::set<Index> got(lines.begin(), lines.end());
            EXPECT_EQ(got, expected) << "block " << q << ", " << threads << " threads";
            EXPECT_EQ(lines.size(), got.size()) << "block " << q << ": a group listed twice";
            listed += lines.size();
        }
    }
    EXPECT_GT(listed, 0u);
    omp_set_num_threads(before);
}

// The smoother's sweeps are counted on their own in the traffic (issue 4's STREAM target is for
// the products; a sweep is bound by its chain of rows). With no pre-sweep and two post-sweeps,
// a cycle sweeps every level above the dense one twice from x as it is: each sweep moves the
// level's product bytes plus b and 1/a_ii. With one sweep each side the first starts from zero
// and also writes x. The rest of the traffic (restrictions, prolongations, residuals) is the
// products', and every figure is exact arithmetic on the sizes.
TEST(Amg, TrafficCountsTheSweepsApartFromTheProducts)
{
    const Problem p = poisson(2, 64);
    for (const int pre : {0, 1})
    {
        isph::linsolve::AmgOptions options;
        options.pre_sweeps = pre;
        options.post_sweeps = pre == 0 ? 2 : 1;
        const isph::linsolve::AmgHierarchy h(p.a, options);
        ASSERT_GE(h.levels(), 2);
        std::vector<Real> z(p.b.size());
        const int cycles = 3;
        for (int c = 0; c < cycles; ++c)
            h.apply(p.b, z);
        double sweep_bytes = 0;
        for (int k = 0; k + 1 < h.levels(); ++k)
        {
            const double n = static_cast<double>(h.level_operator(k).rows());
            const double product = isph::linsolve::product_bytes(h.level_operator(k));
            sweep_bytes +=
                pre == 0 ? 2 * (product + 2 * n * sizeof(Real))
                         : (product + 3 * n * sizeof(Real)) + (product + 2 * n * sizeof(Real));
        }
        // The coarsest level here is solved by the dense LU (no sweeps), as asserted.
        ASSERT_LE(h.level_rows().back(), 1500);
        const auto& t = h.traffic();
        EXPECT_DOUBLE_EQ(t.sweep_bytes, cycles * sweep_bytes) << pre << " pre-sweeps";
        EXPECT_GT(t.product_pass_bytes(), 0.0);
        EXPECT_GT(t.sweep_seconds, 0.0);
        EXPECT_GT(t.product_pass_seconds(), 0.0);
        EXPECT_DOUBLE_EQ(t.sweep_bytes + t.product_pass_bytes(), t.bytes);
    }
}

TEST(Amg, SmallLevelsAreCutInSmallerSmootherBlocks)
{
    // 512-row blocks from 16 384 rows up; below, halved while a level would have fewer than 32
    // blocks, down to 128 rows. The 2D flume's finest level at dp 0.01 m (6 567 rows) gets 128
    // (52 blocks), the 2D dam break's at 0.01 m (20 616 rows) keeps 512.
    using isph::linsolve::AmgHierarchy;
    EXPECT_EQ(AmgHierarchy::smoother_block_rows(1'000'000), 512);
    EXPECT_EQ(AmgHierarchy::smoother_block_rows(20'616), 512);
    EXPECT_EQ(AmgHierarchy::smoother_block_rows(16'384), 512);
    EXPECT_EQ(AmgHierarchy::smoother_block_rows(16'383), 256);
    EXPECT_EQ(AmgHierarchy::smoother_block_rows(8'192), 256);
    EXPECT_EQ(AmgHierarchy::smoother_block_rows(6'567), 128);
    EXPECT_EQ(AmgHierarchy::smoother_block_rows(4'096), 128);
    EXPECT_EQ(AmgHierarchy::smoother_block_rows(100), 128);
    EXPECT_EQ(AmgHierarchy::smoother_block_rows(1), 128);
    // What the hierarchy uses on each level.
    const CsrMatrix a = interior_laplacian(151); // 22 500 rows
    const AmgHierarchy h(a);
    ASSERT_GE(h.levels(), 2);
    for (int k = 0; k + 1 < h.levels(); ++k)
    {
        const Index rows = h.level_operator(k).rows();
        const Index block = h.smoother_block_rows_of_level(k);
        EXPECT_EQ(block, AmgHierarchy::smoother_block_rows(rows)) << "level " << k;
        EXPECT_EQ(static_cast<Index>(h.smoother_colours(k).first.size()),
                  (rows + block - 1) / block)
            << "level " << k;
    }
}
