// linsolve: the pressure solver of the scheme, one PPE solve per time step behind an interface
// (PressureSolver) that also owns what a backend keeps between steps and its checkpoint state.
// The built-in backends: a fresh solve each step (FreshSolver) and BiCGSTAB with an AMG
// hierarchy kept across steps (ReusingAmgSolver, docs/linsolve.md, "Reuse across steps"). A
// PETSc backend for MPI runs plugs in behind the same interface.
#pragma once

#include "isph/linsolve/amg.hpp"
#include "isph/linsolve/solver.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

namespace isph::linsolve
{

/// One step's pressure Poisson equation as the scheme hands it over: the matrix and right-hand
/// side, and per particle its unknown (-1: its pressure is known), its id (stable across steps:
/// maps a kept preconditioner's rows to the new unknowns) and its current pressure.
struct PressureSystem
{
    CsrMatrixRef matrix;
    std::span<const Real> rhs;
    std::span<const Index> unknown;
    std::span<const std::int64_t> id;
    std::span<const Real> pressure;
};

/// The warm start: x sized to the unknowns, each unknown's entry its particle's current pressure.
void warm_start(const PressureSystem& system, std::vector<Real>& x);

/// A kept AMG hierarchy and what its reuse rule counts, by reference, for a checkpoint (no copy
/// of the hierarchy at the memory peak): restored into a new solver (PressureSolver::restore),
/// the next solves give the same bits as here. Null where the next solve builds afresh (nothing
/// else is then needed).
struct PreconditionerView
{
    const AmgHierarchy* hierarchy = nullptr;
    int age = 0;                                       ///< solves since the hierarchy was built
    int fresh_iterations = 0;                          ///< iterations of the solve that built it
    int last_iterations = 0;                           ///< iterations of the last solve
    const std::vector<Index>* unknown_of_id = nullptr; ///< each particle id's unknown
};

/// What a checkpoint gives back: the view's contents, the hierarchy as AmgState (empty: the next
/// solve builds afresh).
struct PreconditionerState
{
    std::optional<AmgState> hierarchy;
    int age = 0, fresh_iterations = 0, last_iterations = 0;
    std::vector<Index> unknown_of_id;
};

/// The solve of each step's PPE.
class PressureSolver
{
public:
    virtual ~PressureSolver() = default;
    /// Solves system.matrix x = system.rhs; x holds the warm start on entry (warm_start) and the
    /// solution on exit. Never throws for non-convergence: the report says so.
    virtual SolverReport solve(const PressureSystem& system, std::vector<Real>& x) = 0;
    /// True if the next solve builds its preconditioner afresh, so that the state after this step
    /// depends on nothing the solver keeps between steps.
    virtual bool fresh_next_solve() const = 0;
    /// What a checkpoint stores (empty where fresh_next_solve()).
    virtual PreconditionerView preconditioner_view() const = 0;
    /// Takes over a state read from a checkpoint (throws InputError for an inconsistent one). A
    /// backend that keeps nothing between steps ignores it.
    virtual void restore(PreconditionerState state) = 0;
};

/// linsolve::solve with the control's method and preconditioner, set up afresh every step.
class FreshSolver final : public PressureSolver
{
public:
    explicit FreshSolver(SolverControl control) : control_(std::move(control)) {}
    SolverReport solve(const PressureSystem& system, std::vector<Real>& x) override;
    bool fresh_next_solve() const override { return true; }
    PreconditionerView preconditioner_view() const override { return {}; }
    void restore(PreconditionerState) override {}

private:
    SolverControl control_;
};

/// The control's Krylov method preconditioned by an AMG hierarchy kept for up to reuse_steps
/// solves: a kept one is refreshed to the new matrix (AmgHierarchy::refresh_finest, its finest
/// prolongator's rows carried to the new unknowns by particle id) and built afresh early when its
/// solve took more than reuse_slack iterations above the fresh one's, when more than a tenth of
/// the unknowns are new, or when a solve with it does not converge (docs/linsolve.md, "Reuse
/// across steps"). Every decision depends only on the run's state, so the results are
/// thread-count independent, and a checkpoint holds the kept hierarchy, so a restart is exact.
class ReusingAmgSolver final : public PressureSolver
{
public:
    ReusingAmgSolver(SolverControl control, int reuse_steps, int reuse_slack);
    SolverReport solve(const PressureSystem& system, std::vector<Real>& x) override;
    bool fresh_next_solve() const override { return !amg_ || rebuild_next_; }
    PreconditionerView preconditioner_view() const override;
    void restore(PreconditionerState state) override;

private:
    SolverControl control_;
    int reuse_steps_ = 16;
    int reuse_slack_ = 4;
    std::unique_ptr<AmgHierarchy> amg_;
    bool rebuild_next_ = true;
    int age_ = 0;              ///< solves since the hierarchy was built
    int fresh_iterations_ = 0; ///< iterations of the solve that built it
    int last_iterations_ = 0;  ///< iterations of the last solve
    /// Unknown of each particle id at the last solve (-1: none): maps the kept hierarchy's rows
    /// to the next step's unknowns.
    std::vector<Index> unknown_of_id_;
    std::vector<Index> old_row_; ///< scratch: new unknown -> old unknown
};

/// The built-in backend for these settings: ReusingAmgSolver with the "amg" preconditioner and
/// reuse_steps > 1, else FreshSolver.
std::unique_ptr<PressureSolver> make_pressure_solver(const SolverControl& control, int reuse_steps,
                                                     int reuse_slack);

} // namespace isph::linsolve
