#include "isph/linsolve/pressure_solver.hpp"

#include "isph/core/error.hpp"

#include <algorithm>
#include <chrono>
#include <string>

namespace isph::linsolve
{

void warm_start(const PressureSystem& system, std::vector<Real>& x)
{
    x.assign(us(system.matrix.rows()), 0.0);
    const auto n = static_cast<Index>(system.unknown.size());
    for (Index i = 0; i < n; ++i)
        if (system.unknown[us(i)] >= 0)
            x[us(system.unknown[us(i)])] = system.pressure[us(i)];
}

SolverReport FreshSolver::solve(const PressureSystem& system, std::vector<Real>& x)
{
    return linsolve::solve(system.matrix, system.rhs, x, control_);
}

ReusingAmgSolver::ReusingAmgSolver(SolverControl control, int reuse_steps, int reuse_slack)
    : control_(std::move(control)), reuse_steps_(reuse_steps), reuse_slack_(reuse_slack)
{
}

SolverReport ReusingAmgSolver::solve(const PressureSystem& system, std::vector<Real>& x)
{
    // The AMG set-up costs about nine BiCGSTAB iterations (docs/linsolve.md, "Reuse across
    // steps") and the PPE changes little from one step to the next: the hierarchy is kept for up
    // to reuse_steps solves, its finest level re-pointed to the new matrix and its prolongator's
    // rows carried to the new unknowns by particle id.
    const auto a = system.matrix;
    const Index n = static_cast<Index>(system.unknown.size()), m = a.rows();
    const auto start = std::chrono::steady_clock::now();
    bool fresh = !amg_ || rebuild_next_;
    if (!fresh)
    {
        old_row_.assign(us(m), -1);
        Index unmapped = m;
        for (Index i = 0; i < n; ++i)
        {
            const Index row = system.unknown[us(i)];
            const auto id = system.id[us(i)];
            if (row < 0 || id < 0 || id >= static_cast<std::int64_t>(unknown_of_id_.size()))
                continue;
            old_row_[us(row)] = unknown_of_id_[static_cast<std::size_t>(id)];
            unmapped -= old_row_[us(row)] >= 0 ? 1 : 0;
        }
        // More than a tenth of new unknowns (a wave of wetting, bodies removed): rebuild.
        fresh = 10 * unmapped > m || !amg_->refresh_finest(a, old_row_);
    }
    auto build = [&]
    {
        amg_.reset(); // free the old hierarchy before the new one is built
        AmgOptions options;
        options.spectral_radius_iterations = control_.amg_spectral_radius_steps;
        amg_ = std::make_unique<AmgHierarchy>(a, options);
        age_ = 0;
    };
    if (fresh)
        build();
    double setup = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    auto report = linsolve::solve(a, system.rhs, x, control_, *amg_);
    if (!report.converged && !fresh)
    {
        // A kept hierarchy that no longer converges: build it afresh and solve again from the
        // warm start; the report counts both attempts' iterations and passes.
        const auto retry = std::chrono::steady_clock::now();
        build();
        fresh = true;
        setup += std::chrono::duration<double>(std::chrono::steady_clock::now() - retry).count();
        warm_start(system, x);
        auto second = linsolve::solve(a, system.rhs, x, control_, *amg_);
        second.iterations += report.iterations;
        second.matrix_traffic += report.matrix_traffic;
        report = second;
    }
    report.setup_seconds = setup;
    report.preconditioner_fresh = fresh;
    if (fresh)
        fresh_iterations_ = report.iterations;
    ++age_;
    last_iterations_ = report.iterations;
    rebuild_next_ = age_ >= reuse_steps_ || report.iterations > fresh_iterations_ + reuse_slack_;
    // Rows of the next step: each particle id's unknown now.
    std::int64_t max_id = -1;
    for (Index i = 0; i < n; ++i)
        max_id = std::max(max_id, system.id[us(i)]);
    unknown_of_id_.assign(static_cast<std::size_t>(max_id + 1), -1);
    for (Index i = 0; i < n; ++i)
        if (system.id[us(i)] >= 0)
            unknown_of_id_[static_cast<std::size_t>(system.id[us(i)])] = system.unknown[us(i)];
    return report;
}

PreconditionerView ReusingAmgSolver::preconditioner_view() const
{
    if (fresh_next_solve())
        return {};
    return {amg_.get(), age_, fresh_iterations_, last_iterations_, &unknown_of_id_};
}

void ReusingAmgSolver::restore(PreconditionerState state)
{
    if (!state.hierarchy)
    {
        amg_.reset();
        rebuild_next_ = true;
        return;
    }
    // The hierarchy is always built with the default options (solve).
    auto amg = std::make_unique<AmgHierarchy>(std::move(*state.hierarchy));
    // Every mapped unknown must be a row of the finest prolongator (else the next refresh
    // would fail mid-run rather than here, at the restart).
    const Index rows = amg->prolongator(0).rows;
    for (const Index u : state.unknown_of_id)
        if (u < -1 || u >= rows)
            throw InputError("the kept AMG hierarchy maps a particle to unknown " +
                             std::to_string(u) + ", outside its " + std::to_string(rows) + " rows");
    amg_ = std::move(amg);
    age_ = state.age;
    fresh_iterations_ = state.fresh_iterations;
    last_iterations_ = state.last_iterations;
    unknown_of_id_ = std::move(state.unknown_of_id);
    // The rule as after the last solve, with this run's settings (ppe.amg_reuse_steps and
    // amg_reuse_slack may change on a restart): unchanged settings keep the hierarchy.
    rebuild_next_ = age_ >= reuse_steps_ || last_iterations_ > fresh_iterations_ + reuse_slack_;
}

std::unique_ptr<PressureSolver> make_pressure_solver(const SolverControl& control, int reuse_steps,
                                                     int reuse_slack)
{
    if (reuse_steps > 1 && control.preconditioner == "amg")
        return std::make_unique<ReusingAmgSolver>(control, reuse_steps, reuse_slack);
    return std::make_unique<FreshSolver>(control);
}

} // namespace isph::linsolve
