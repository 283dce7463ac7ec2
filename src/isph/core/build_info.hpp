// core: what the binary was built from (git_describe generated at build time by
// cmake/git_describe.cmake) and with (the PETSc backend or not).
#pragma once

#include <string>

namespace isph::build
{

/// `git describe --always --dirty --tags` of the source tree when the binary was built.
const char* git_describe();

/// True in a binary with the PETSc pressure backend (`isph_petsc`, ppe.backend = "petsc");
/// defined by the variant linked in (linsolve/petsc_backend.cpp or petsc_stub.cpp).
bool petsc_backend();
/// "PETSc 3.18.5" in such a binary, else empty.
std::string petsc_version();

} // namespace isph::build
