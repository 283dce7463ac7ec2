// linsolve: the solver interface (SolverControl in, SolverReport out) and the built-in Krylov
// methods. A PETSc/hypre backend for MPI runs plugs in behind the same solve().
#pragma once

#include "isph/linsolve/amg.hpp"
#include "isph/linsolve/csr_matrix.hpp"

#include <span>
#include <string>

namespace isph::linsolve
{

/// What to solve with and when to stop.
struct SolverControl
{
    std::string method = "bicgstab";    ///< "bicgstab" | "cg" (cg only for symmetric matrices)
    std::string preconditioner = "amg"; ///< "none" | "jacobi" | "ilu0" | "amg"
    Real tolerance = 1e-8;              ///< stop when ||b - A x|| <= tolerance * ||b||
    int max_iterations = 2000;
    /// amg: Arnoldi steps estimating each level's spectral radius of D^-1 A for the smoothed
    /// prolongator (AmgOptions::spectral_radius_iterations; 0: the Gershgorin bound)
    int amg_spectral_radius_steps = AmgOptions{}.spectral_radius_iterations;
};

/// What happened. Logged every step and written to series.csv by the caller.
struct SolverReport
{
    int iterations = 0;
    Real initial_residual = 0; ///< ||b - A x0|| / ||b||
    Real final_residual = 0;   ///< ||b - A x|| / ||b|| (true residual, recomputed at the end)
    bool converged = false;
    /// "converged", "round_off_floor" (converged: the true residual is above tolerance * ||b||
    /// but within its own rounding, so more iterations cannot lower it), "max_iterations",
    /// "breakdown", "non_finite", ...
    std::string reason;
    double setup_seconds = 0; ///< wall time spent building the preconditioner (part of solve())
    bool preconditioner_fresh = true; ///< false: a kept AMG hierarchy was reused (refreshed)
    /// Sparse-matrix passes of the solve (Krylov products, residuals, preconditioner sweeps):
    /// their wall time and compulsory bytes (csr_matrix.hpp).
    MatrixTraffic matrix_traffic;
};

/// Solve A x = b (A of either stored precision); x holds the initial guess on entry (warm start)
/// and the solution on exit. Throws isph::InputError for an unknown method/preconditioner name or
/// mismatched sizes; never throws for non-convergence (the report says so, the caller decides). If
/// ||b|| == 0 the solution is x = 0, converged in 0 iterations.
SolverReport solve(CsrMatrixRef a, std::span<const Real> b, std::span<Real> x,
                   const SolverControl& control);

/// The same with the caller's AMG hierarchy as the preconditioner (control.preconditioner is
/// not used): built from A, or from an earlier matrix of the same problem and refreshed to A
/// (AmgHierarchy::refresh_finest). The set-up time is then the caller's.
SolverReport solve(CsrMatrixRef a, std::span<const Real> b, std::span<Real> x,
                   const SolverControl& control, const AmgHierarchy& amg);

} // namespace isph::linsolve
