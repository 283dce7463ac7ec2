// The PETSc backend of the pressure solve (petsc_solver.hpp), linked into `isph_petsc` only.
// PETSc is initialised by the first solver made (MPI with it, as a singleton when the binary
// was not started by mpirun) and finalised at exit. The matrix goes to PETSc through the COO
// interface (MatSetPreallocationCOO / MatSetValuesCOO), which is the one a distributed matrix
// will use too.
#include "isph/core/build_info.hpp"
#include "isph/core/error.hpp"
#include "isph/linsolve/petsc_solver.hpp"

#include <petscksp.h>

#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <string>
#include <vector>

namespace isph
{

namespace
{

void check(PetscErrorCode code, const std::string& call)
{
    if (code == 0)
        return;
    const char* text = nullptr;
    PetscErrorMessage(code, &text, nullptr);
    throw Error(fmt::format("PETSc: {} failed (error {}: {})", call, static_cast<int>(code),
                            text != nullptr ? text : "no message"));
}

/// PETSc for the whole process: initialised once, finalised when the process exits (after
/// every solver, which the run owns, is gone).
class PetscSession
{
public:
    static void ensure() { static PetscSession session; }
    ~PetscSession()
    {
        if (started_)
            PetscFinalize();
    }

private:
    PetscSession()
    {
        // isph handles SIGTERM and SIGHUP itself (a checkpoint, then stop): PETSc's handler
        // would turn them into an abort.
        check(PetscOptionsSetValue(nullptr, "-no_signal_handler", nullptr), "PetscOptionsSetValue");
        check(PetscInitializeNoArguments(), "PetscInitializeNoArguments");
        started_ = true;
        // Errors come back as codes (an isph::Error with the call named), not as PETSc's
        // printed trace.
        check(PetscPushErrorHandler(PetscReturnErrorHandler, nullptr), "PetscPushErrorHandler");
    }
    bool started_ = false;
};

/// Sets a PETSc option unless the user's options (case key, PETSC_OPTIONS) already did.
void default_option(const char* name, const char* value)
{
    PetscBool set = PETSC_FALSE;
    check(PetscOptionsHasName(nullptr, nullptr, name, &set), "PetscOptionsHasName");
    if (!set)
        check(PetscOptionsSetValue(nullptr, name, value), "PetscOptionsSetValue");
}

class PetscPressureSolver final : public linsolve::PressureSolver
{
public:
    explicit PetscPressureSolver(const linsolve::PetscSettings& s) : settings_(s)
    {
        PetscSession::ensure();
        check(PetscOptionsInsertString(nullptr, s.options.c_str()), "PetscOptionsInsertString");
        if (s.pc == "hypre")
        {
            // BoomerAMG as measured best on the model problem (docs/linsolve.md): HMIS
            // coarsening, extended+i interpolation of at most 4 entries a row, one level of
            // aggressive coarsening, strength threshold 0.25.
            default_option("-pc_hypre_boomeramg_coarsen_type", "HMIS");
            default_option("-pc_hypre_boomeramg_interp_type", "ext+i");
            default_option("-pc_hypre_boomeramg_P_max", "4");
            default_option("-pc_hypre_boomeramg_agg_nl", "1");
            default_option("-pc_hypre_boomeramg_strong_threshold", "0.25");
        }
        check(KSPCreate(PETSC_COMM_WORLD, &ksp_), "KSPCreate");
        check(KSPSetType(ksp_, s.ksp.c_str()), "KSPSetType(" + s.ksp + ")");
        PC pc = nullptr;
        check(KSPGetPC(ksp_, &pc), "KSPGetPC");
        check(PCSetType(pc, s.pc.c_str()), "PCSetType(" + s.pc + ")");
        if (s.pc == "hypre")
            check(PCHYPRESetType(pc, "boomeramg"), "PCHYPRESetType");
        // Right preconditioning with the unpreconditioned norm: the stopping test is on
        // ||b - A x|| / ||b||, the built-in solvers' test.
        check(KSPSetPCSide(ksp_, PC_RIGHT), "KSPSetPCSide");
        check(KSPSetNormType(ksp_, KSP_NORM_UNPRECONDITIONED), "KSPSetNormType");
        check(KSPSetInitialGuessNonzero(ksp_, PETSC_TRUE), "KSPSetInitialGuessNonzero");
        check(KSPSetTolerances(ksp_, s.tolerance, 0.0, PETSC_DEFAULT, s.max_iterations),
              "KSPSetTolerances");
        check(KSPSetFromOptions(ksp_), "KSPSetFromOptions");
    }
    ~PetscPressureSolver() override { KSPDestroy(&ksp_); }
    PetscPressureSolver(const PetscPressureSolver&) = delete;
    PetscPressureSolver& operator=(const PetscPressureSolver&) = delete;

    linsolve::SolverReport solve(const linsolve::PressureSystem& system,
                                 std::vector<Real>& x) override
    {
        linsolve::SolverReport report;
        const auto a = system.matrix;
        const Index n = a.rows();
        if (static_cast<Index>(system.rhs.size()) != n || static_cast<Index>(x.size()) != n)
            throw InputError("PETSc pressure solve: matrix, right-hand side and solution sizes "
                             "differ");
        if (n > std::numeric_limits<PetscInt>::max())
            throw Error(fmt::format("PETSc pressure solve: {} unknowns exceed this PETSc's "
                                    "32-bit indices",
                                    n));
        const Real b_norm = norm(system.rhs);
        residual_.resize(us(n));
        if (!(b_norm > 0))
        {
            std::fill(x.begin(), x.end(), 0.0);
            report.converged = true;
            report.reason = "converged";
            return report;
        }
        report.initial_residual = residual_norm(a, system.rhs, x) / b_norm;

        // The matrix in COO form (row, column, value per entry).
        const Index nnz = a.nonzeros();
        coo_rows_.resize(us(nnz));
        coo_cols_.resize(us(nnz));
        coo_values_.resize(us(nnz));
        a.visit(
            [&](const auto& m)
            {
                for (Index i = 0; i < n; ++i)
                    for (Index k = m.offsets[us(i)]; k < m.offsets[us(i) + 1]; ++k)
                    {
                        coo_rows_[us(k)] = static_cast<PetscInt>(i);
                        coo_cols_[us(k)] = static_cast<PetscInt>(m.cols[us(k)]);
                        coo_values_[us(k)] = static_cast<PetscScalar>(m.values[us(k)]);
                    }
            });
        ::Mat matrix = nullptr;
        ::Vec b = nullptr, solution = nullptr;
        try
        {
            check(MatCreate(PETSC_COMM_WORLD, &matrix), "MatCreate");
            check(MatSetSizes(matrix, static_cast<PetscInt>(n), static_cast<PetscInt>(n),
                              PETSC_DETERMINE, PETSC_DETERMINE),
                  "MatSetSizes");
            check(MatSetType(matrix, MATAIJ), "MatSetType");
            check(MatSetPreallocationCOO(matrix, static_cast<PetscCount>(nnz), coo_rows_.data(),
                                         coo_cols_.data()),
                  "MatSetPreallocationCOO");
            check(MatSetValuesCOO(matrix, coo_values_.data(), INSERT_VALUES), "MatSetValuesCOO");
            // The vectors wrap isph's arrays: no copy in or out.
            check(VecCreateMPIWithArray(PETSC_COMM_WORLD, 1, static_cast<PetscInt>(n), PETSC_DECIDE,
                                        system.rhs.data(), &b),
                  "VecCreateMPIWithArray");
            check(VecCreateMPIWithArray(PETSC_COMM_WORLD, 1, static_cast<PetscInt>(n), PETSC_DECIDE,
                                        x.data(), &solution),
                  "VecCreateMPIWithArray");
            // The unknowns change from step to step (particles move, wet, dry): the KSP drops
            // what it holds of the last matrix (its type and options stay).
            check(KSPReset(ksp_), "KSPReset");
            check(KSPSetOperators(ksp_, matrix, matrix), "KSPSetOperators");
            const auto start = std::chrono::steady_clock::now();
            check(KSPSetUp(ksp_), "KSPSetUp");
            report.setup_seconds =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            check(KSPSolve(ksp_, b, solution), "KSPSolve");
            PetscInt iterations = 0;
            check(KSPGetIterationNumber(ksp_, &iterations), "KSPGetIterationNumber");
            KSPConvergedReason reason = KSP_CONVERGED_ITERATING;
            check(KSPGetConvergedReason(ksp_, &reason), "KSPGetConvergedReason");
            report.iterations = static_cast<int>(iterations);
            report.converged = reason > 0;
            report.reason = report.converged ? "converged"
                            : reason == KSP_DIVERGED_ITS
                                ? "max_iterations"
                                : fmt::format("petsc_{}", KSPConvergedReasons[reason]);
        }
        catch (...)
        {
            VecDestroy(&solution);
            VecDestroy(&b);
            MatDestroy(&matrix);
            throw;
        }
        VecDestroy(&solution);
        VecDestroy(&b);
        MatDestroy(&matrix);
        // The true residual with isph's own matrix, as the built-in solvers report it.
        report.final_residual = residual_norm(a, system.rhs, x) / b_norm;
        if (!std::isfinite(report.final_residual))
        {
            report.converged = false;
            report.reason = "non_finite";
        }
        return report;
    }
    bool fresh_next_solve() const override { return true; }
    linsolve::PreconditionerView preconditioner_view() const override { return {}; }
    void restore(linsolve::PreconditionerState) override {}

private:
    static Real norm(std::span<const Real> v)
    {
        Real s = 0;
        for (const Real e : v)
            s += e * e;
        return std::sqrt(s);
    }
    Real residual_norm(linsolve::CsrMatrixRef a, std::span<const Real> b, std::span<const Real> x)
    {
        linsolve::MatrixTraffic traffic;
        linsolve::residual(a, b, x, residual_, traffic);
        return norm(residual_);
    }

    linsolve::PetscSettings settings_;
    KSP ksp_ = nullptr;
    std::vector<PetscInt> coo_rows_, coo_cols_;
    std::vector<PetscScalar> coo_values_;
    std::vector<Real> residual_;
};

} // namespace

bool build::petsc_backend()
{
    return true;
}

std::string build::petsc_version()
{
    return fmt::format("PETSc {}.{}.{}", PETSC_VERSION_MAJOR, PETSC_VERSION_MINOR,
                       PETSC_VERSION_SUBMINOR);
}

std::unique_ptr<linsolve::PressureSolver>
linsolve::make_petsc_pressure_solver(const linsolve::PetscSettings& settings)
{
    return std::make_unique<PetscPressureSolver>(settings);
}

} // namespace isph
