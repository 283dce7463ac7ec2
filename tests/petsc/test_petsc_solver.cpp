// The PETSc pressure backend (linsolve/petsc_solver.hpp) on a model problem with the PPE's
// traits: a 2D five-point Laplacian on an n x n grid with Dirichlet rows on one side (the free
// surface) and a non-symmetric upwind term (the wall rows make the PPE matrix non-symmetric).
// Its solution against the built-in BiCGSTAB + AMG, its iteration counts against the grid size,
// the warm start, a zero right-hand side, and settings PETSc refuses.
#include "isph/core/build_info.hpp"
#include "isph/core/error.hpp"
#include "isph/linsolve/petsc_solver.hpp"
#include "isph/linsolve/solver.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

using namespace isph;

namespace
{

struct Problem
{
    linsolve::CsrMatrix a;
    std::vector<Real> b;
};

/// -Laplace(p) + c dp/dx on the unit square's n x n interior points, p = 0 beyond the top row
/// (Dirichlet), zero normal derivative on the other sides; b = 1.
Problem model(int n, Real c)
{
    Problem p;
    const Real h = 1.0 / n;
    p.a.rows = p.a.columns = static_cast<Index>(n) * n;
    p.a.offsets.assign(1, 0);
    auto at = [n](int i, int j) { return static_cast<linsolve::ColumnIndex>(j * n + i); };
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
        {
            Real diagonal = 0;
            std::vector<std::pair<linsolve::ColumnIndex, Real>> row;
            auto link = [&](int ii, int jj, Real w)
            {
                row.emplace_back(at(ii, jj), -w);
                diagonal += w;
            };
            const Real w = 1 / (h * h), up = c / h;
            if (i > 0)
                link(i - 1, j, w + up); // upwind: the x-derivative from the left neighbour
            if (i < n - 1)
                link(i + 1, j, w);
            if (j > 0)
                link(i, j - 1, w);
            if (j < n - 1)
                link(i, j + 1, w);
            else
                diagonal += 2 * w; // p = 0 half a cell above the top row
            row.emplace_back(at(i, j), diagonal);
            std::sort(row.begin(), row.end());
            for (const auto& [col, v] : row)
            {
                p.a.cols.push_back(col);
                p.a.values.push_back(v);
            }
            p.a.offsets.push_back(static_cast<Index>(p.a.cols.size()));
        }
    p.b.assign(static_cast<std::size_t>(p.a.rows), 1.0);
    return p;
}

linsolve::SolverReport petsc_solve(const Problem& p, std::vector<Real>& x,
                                   const linsolve::PetscSettings& settings = {})
{
    auto solver = linsolve::make_petsc_pressure_solver(settings);
    const linsolve::PressureSystem system{linsolve::CsrMatrixRef(p.a), p.b, {}, {}, {}};
    return solver->solve(system, x);
}

} // namespace

TEST(PetscBackend, IsBuiltIntoThisBinary)
{
    EXPECT_TRUE(build::petsc_backend());
    EXPECT_EQ(build::petsc_version().rfind("PETSc 3.", 0), 0u) << build::petsc_version();
}

TEST(PetscBackend, MatchesTheBuiltInSolverOnTheModelProblem)
{
    const Problem p = model(64, 5.0);
    std::vector<Real> x_petsc(p.b.size(), 0.0), x_builtin(p.b.size(), 0.0);
    const auto r = petsc_solve(p, x_petsc);
    ASSERT_TRUE(r.converged) << r.reason;
    EXPECT_EQ(r.reason, "converged");
    // The stopping test is on the true residual: the report's own recomputed residual.
    EXPECT_LE(r.final_residual, 1e-8 * 1.01);
    linsolve::SolverControl control;
    const auto rb = linsolve::solve(linsolve::CsrMatrixRef(p.a), p.b, x_builtin, control);
    ASSERT_TRUE(rb.converged);
    // Both solutions lie within tolerance * cond(A) of the exact one; their difference,
    // relative to the solution, is far below the solver tolerance's effect on the pressure
    // (1e-8 of ||b|| in residual; the model's condition number is ~1e3): 1e-5 relative.
    Real diff = 0, size = 0;
    for (std::size_t k = 0; k < x_petsc.size(); ++k)
    {
        diff = std::max(diff, std::abs(x_petsc[k] - x_builtin[k]));
        size = std::max(size, std::abs(x_builtin[k]));
    }
    EXPECT_LT(diff, 1e-5 * size);
    std::printf("PETSc bcgs + BoomerAMG: %d iterations; built-in: %d\n", r.iterations,
                rb.iterations);
}

TEST(PetscBackend, BoomerAmgIterationsStayNearlyFlatWithTheGrid)
{
    // An AMG-preconditioned solve needs about as many iterations at 16x the unknowns (the
    // solver notes' model problem: 14 -> 15 from 22 500 to 360 000 unknowns); Jacobi would
    // need 4x more. Allowed: at most 1.5x, the bound that still tells AMG from a one-level
    // method.
    std::vector<int> iterations;
    for (const int n : {32, 128})
    {
        const Problem p = model(n, 5.0);
        std::vector<Real> x(p.b.size(), 0.0);
        const auto r = petsc_solve(p, x);
        ASSERT_TRUE(r.converged) << r.reason;
        iterations.push_back(r.iterations);
    }
    std::printf("iterations at 32^2 and 128^2 unknowns: %d, %d\n", iterations[0], iterations[1]);
    EXPECT_LE(iterations[1], 1.5 * iterations[0] + 1);
}

TEST(PetscBackend, WarmStartAndZeroRightHandSide)
{
    const Problem p = model(32, 5.0);
    std::vector<Real> x(p.b.size(), 0.0);
    ASSERT_TRUE(petsc_solve(p, x).converged);
    // From its own solution the initial residual is already below the tolerance.
    const auto again = petsc_solve(p, x);
    EXPECT_LE(again.initial_residual, 1e-8 * 1.01);
    EXPECT_EQ(again.iterations, 0);
    Problem zero = p;
    std::fill(zero.b.begin(), zero.b.end(), 0.0);
    std::vector<Real> z(p.b.size(), 1.0);
    const auto r = petsc_solve(zero, z);
    EXPECT_TRUE(r.converged);
    for (const Real v : z)
        EXPECT_EQ(v, 0.0);
}

TEST(PetscBackend, RefusedSettingsAreErrors)
{
    const Problem p = model(8, 0.0);
    std::vector<Real> x(p.b.size(), 0.0);
    linsolve::PetscSettings s;
    s.ksp = "no_such_method";
    EXPECT_THROW(petsc_solve(p, x, s), Error);
}
