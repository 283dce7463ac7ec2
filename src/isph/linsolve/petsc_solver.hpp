// linsolve: the PETSc backend of the pressure solve (ppe.backend = "petsc", docs/cluster.md):
// a PETSc KSP (BiCGSTAB by default; the PPE matrix is not symmetric) preconditioned by hypre's
// BoomerAMG, with PETSc's own -ksp_* / -pc_* options passed through. Built into `isph_petsc`
// when Debian's petsc-dev is installed (petsc_backend.cpp); `isph` links petsc_stub.cpp instead
// and stays free of MPI.
#pragma once

#include "isph/linsolve/pressure_solver.hpp"

#include <memory>
#include <string>

namespace isph::linsolve
{

/// The backend's settings (case keys ppe.petsc_*, ppe.tolerance, ppe.max_iterations).
struct PetscSettings
{
    std::string ksp = "bcgs"; ///< KSPType: "bcgs", "bcgsl", "gmres", "fgmres"
    std::string pc = "hypre"; ///< PCType: "hypre" (BoomerAMG), "gamg", "jacobi", "ilu", "none"
    /// PETSc options ("-pc_hypre_boomeramg_strong_threshold 0.5 -ksp_monitor"), applied after the
    /// backend's defaults, so they override them; PETSC_OPTIONS in the environment is read too.
    std::string options;
    Real tolerance = 1e-8; ///< stop when ||b - A x|| <= tolerance ||b|| (unpreconditioned)
    int max_iterations = 2000;
};

/// A PressureSolver on PETSc. The matrix's pattern changes every step (the particles move), so
/// the matrix and the preconditioner are built afresh each solve and a checkpoint holds nothing
/// of it. Throws isph::Error when this binary was built without the backend
/// (build::petsc_backend() is false) or PETSc refuses the settings.
std::unique_ptr<PressureSolver> make_petsc_pressure_solver(const PetscSettings& settings);

} // namespace isph::linsolve
