// The PETSc backend's entry points in a binary built without it (`isph`; petsc_solver.hpp).
#include "isph/core/build_info.hpp"
#include "isph/core/error.hpp"
#include "isph/linsolve/petsc_solver.hpp"

namespace isph
{

bool build::petsc_backend()
{
    return false;
}

std::string build::petsc_version()
{
    return {};
}

std::unique_ptr<linsolve::PressureSolver>
linsolve::make_petsc_pressure_solver(const linsolve::PetscSettings&)
{
    throw Error("ppe.backend = \"petsc\": this binary is built without the PETSc backend; run "
                "isph_petsc (built when Debian's petsc-dev is installed, docs/cluster.md)");
}

} // namespace isph
