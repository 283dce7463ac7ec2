// scheme: the solve of the pressure Poisson equation and the pressures it gives the particles.
#include "isph/scheme/isph_scheme.hpp"

#include "isph/core/error.hpp"
#include "isph/linsolve/system_io.hpp"
#include "isph/scheme/scheme_detail.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fmt/format.h>
#include <limits>
#include <string>

namespace isph::scheme
{

template <int Dim>
linsolve::SolverReport IsphScheme<Dim>::solve_ppe(particles::ParticleSet<Dim>& ps)
{
    detail::PhaseTimer timer(seconds_[ppe_solve]);
    const Index n = ps.size();
    // Warm start from the current pressures.
    auto warm_start = [&]
    {
        x_.assign(us(ppe_matrix().rows()), 0.0);
        for (Index i = 0; i < n; ++i)
            if (unknown_[us(i)] >= 0)
                x_[us(unknown_[us(i)])] = ps.pressure[us(i)];
    };
    warm_start();
    dump_ppe();
    linsolve::SolverReport report;
    if (parameters_.amg_reuse_steps > 1 && parameters_.solver.preconditioner == "amg")
        report = solve_ppe_reusing_amg(ps, warm_start);
    else
        report = linsolve::solve(ppe_matrix(), rhs_, x_, parameters_.solver);
    for (Index i = 0; i < n; ++i)
        ps.pressure[us(i)] = unknown_[us(i)] >= 0 ? x_[us(unknown_[us(i)])] : 0.0;
    if (parameters_.clamp_negative_pressure)
        for (Index i = 0; i < n; ++i)
            ps.pressure[us(i)] = std::max<Real>(ps.pressure[us(i)], 0.0);
    return report;
}

template <int Dim>
template <class WarmStart>
linsolve::SolverReport IsphScheme<Dim>::solve_ppe_reusing_amg(particles::ParticleSet<Dim>& ps,
                                                              WarmStart&& warm_start)
{
    // The AMG set-up costs about nine BiCGSTAB iterations (docs/linsolve.md, "Reuse across
    // steps") and the PPE changes little from one step to the next: the hierarchy is kept for up to
    // amg_reuse_steps solves, its finest level re-pointed to the new matrix and its prolongator's
    // rows carried to the new unknowns by particle id (docs/linsolve.md, "Reuse across steps").
    // Every decision depends only on the run's state, so results are thread-count independent; a
    // checkpoint holds the kept hierarchy (preconditioner_view), so a restart is exact.
    const Index n = ps.size(), m = ppe_matrix().rows();
    const auto start = std::chrono::steady_clock::now();
    bool fresh = !amg_ || amg_rebuild_next_;
    if (!fresh)
    {
        amg_old_row_.assign(us(m), -1);
        Index unmapped = m;
        for (Index i = 0; i < n; ++i)
        {
            const Index row = unknown_[us(i)];
            const auto id = ps.id[us(i)];
            if (row < 0 || id < 0 || id >= static_cast<std::int64_t>(unknown_of_id_.size()))
                continue;
            amg_old_row_[us(row)] = unknown_of_id_[static_cast<std::size_t>(id)];
            unmapped -= amg_old_row_[us(row)] >= 0 ? 1 : 0;
        }
        // More than a tenth of new unknowns (a wave of wetting, bodies removed): rebuild.
        fresh = 10 * unmapped > m || !amg_->refresh_finest(ppe_matrix(), amg_old_row_);
    }
    auto build = [&]
    {
        amg_.reset(); // free the old hierarchy before the new one is built
        amg_ = std::make_unique<linsolve::AmgHierarchy>(ppe_matrix());
        amg_age_ = 0;
    };
    if (fresh)
        build();
    double setup = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    auto report = linsolve::solve(ppe_matrix(), rhs_, x_, parameters_.solver, *amg_);
    if (!report.converged && !fresh)
    {
        // A kept hierarchy that no longer converges: build it afresh and solve again from the
        // warm start; the report counts both attempts' iterations and passes.
        const auto retry = std::chrono::steady_clock::now();
        build();
        fresh = true;
        setup += std::chrono::duration<double>(std::chrono::steady_clock::now() - retry).count();
        warm_start();
        auto second = linsolve::solve(ppe_matrix(), rhs_, x_, parameters_.solver, *amg_);
        second.iterations += report.iterations;
        second.matrix_traffic += report.matrix_traffic;
        report = second;
    }
    report.setup_seconds = setup;
    report.preconditioner_fresh = fresh;
    if (fresh)
        amg_fresh_iterations_ = report.iterations;
    ++amg_age_;
    amg_last_iterations_ = report.iterations;
    amg_rebuild_next_ = amg_age_ >= parameters_.amg_reuse_steps ||
                        report.iterations > amg_fresh_iterations_ + parameters_.amg_reuse_slack;
    // Rows of the next step: each particle id's unknown now.
    std::int64_t max_id = -1;
    for (Index i = 0; i < n; ++i)
        max_id = std::max(max_id, ps.id[us(i)]);
    unknown_of_id_.assign(static_cast<std::size_t>(max_id + 1), -1);
    for (Index i = 0; i < n; ++i)
        if (ps.id[us(i)] >= 0)
            unknown_of_id_[static_cast<std::size_t>(ps.id[us(i)])] = unknown_[us(i)];
    return report;
}

template <int Dim> void IsphScheme<Dim>::restore_preconditioner_state(PreconditionerState state)
{
    if (!state.hierarchy)
    {
        amg_.reset();
        amg_rebuild_next_ = true;
        return;
    }
    // The hierarchy is always built with the default options (solve_ppe_reusing_amg).
    auto amg = std::make_unique<linsolve::AmgHierarchy>(std::move(*state.hierarchy));
    // Every mapped unknown must be a row of the finest prolongator (else the next refresh
    // would fail mid-run rather than here, at the restart).
    const Index rows = amg->prolongator(0).rows;
    for (const Index u : state.unknown_of_id)
        if (u < -1 || u >= rows)
            throw InputError("the kept AMG hierarchy maps a particle to unknown " +
                             std::to_string(u) + ", outside its " + std::to_string(rows) + " rows");
    amg_ = std::move(amg);
    amg_age_ = state.age;
    amg_fresh_iterations_ = state.fresh_iterations;
    amg_last_iterations_ = state.last_iterations;
    unknown_of_id_ = std::move(state.unknown_of_id);
    // The rule as after the last solve, with this run's settings (ppe.amg_reuse_steps and
    // amg_reuse_slack may change on a restart): unchanged settings keep the hierarchy.
    amg_rebuild_next_ = amg_age_ >= parameters_.amg_reuse_steps ||
                        amg_last_iterations_ > amg_fresh_iterations_ + parameters_.amg_reuse_slack;
}

template <int Dim> void IsphScheme<Dim>::dump_ppe()
{
    // Debug and benchmark aid (bench/ppe_solvers replays the files): with ISPH_DUMP_PPE=DIR set,
    // the system of solve number k (1-based) is written to DIR/ppe_<k>.bin, for k in
    // ISPH_DUMP_PPE_STEPS=FIRST-LAST if that is set, else for every solve.
    ++ppe_solves_;
    const char* dir = std::getenv("ISPH_DUMP_PPE");
    if (dir == nullptr || *dir == 0)
        return;
    long first = 1, last = std::numeric_limits<long>::max();
    if (const char* steps = std::getenv("ISPH_DUMP_PPE_STEPS"))
        if (std::sscanf(steps, "%ld-%ld", &first, &last) == 1)
            last = first;
    if (ppe_solves_ < first || ppe_solves_ > last)
        return;
    linsolve::write_system(fmt::format("{}/ppe_{}.bin", dir, ppe_solves_), ppe_matrix(), rhs_, x_);
}

template linsolve::SolverReport IsphScheme<2>::solve_ppe(particles::ParticleSet<2>&);
template void IsphScheme<2>::restore_preconditioner_state(PreconditionerState);
template void IsphScheme<2>::dump_ppe();
template linsolve::SolverReport IsphScheme<3>::solve_ppe(particles::ParticleSet<3>&);
template void IsphScheme<3>::restore_preconditioner_state(PreconditionerState);
template void IsphScheme<3>::dump_ppe();

} // namespace isph::scheme
