// linsolve: a linear system (A, b, initial guess) to and from a binary file, so that the PPE of a
// real run can be replayed by bench/ppe_solvers (ISPH_DUMP_PPE, docs/linsolve.md).
#pragma once

#include "isph/linsolve/csr_matrix.hpp"

#include <string>
#include <vector>

namespace isph::linsolve
{

struct LinearSystem
{
    CsrMatrix a;
    std::vector<Real> b;
    std::vector<Real> x0; ///< initial guess (the warm start the run used)
};

/// Writes magic "ISPHSYS1", int64 rows, int64 non-zeros, offsets, cols (int64), values, b, x0
/// (doubles; single-precision values are widened, exactly), native byte order. Throws
/// isph::Error on failure.
void write_system(const std::string& path, CsrMatrixRef a, const std::vector<Real>& b,
                  const std::vector<Real>& x0);

/// Reads what write_system wrote. Throws isph::Error for a missing or malformed file.
LinearSystem read_system(const std::string& path);

} // namespace isph::linsolve
