// scheme: the solve of the pressure Poisson equation through the pressure solver
// (linsolve::PressureSolver) and the pressures it gives the particles.
#include "isph/scheme/isph_scheme.hpp"

#include "isph/linsolve/system_io.hpp"
#include "isph/scheme/scheme_detail.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fmt/format.h>
#include <limits>

namespace isph::scheme
{

template <int Dim>
linsolve::SolverReport IsphScheme<Dim>::solve_ppe(particles::ParticleSet<Dim>& ps)
{
    detail::PhaseTimer timer(seconds_[ppe_solve]);
    const Index n = ps.size();
    // Warm started from the current pressures; the solver keeps what it reuses across steps.
    const linsolve::PressureSystem system{ppe_matrix(), rhs_, unknown_, ps.id, ps.pressure};
    linsolve::warm_start(system, x_);
    dump_ppe();
    const linsolve::SolverReport report = pressure_solver_->solve(system, x_);
    for (Index i = 0; i < n; ++i)
        ps.pressure[us(i)] = unknown_[us(i)] >= 0 ? x_[us(unknown_[us(i)])] : 0.0;
    if (parameters_.clamp_negative_pressure)
        for (Index i = 0; i < n; ++i)
            ps.pressure[us(i)] = std::max<Real>(ps.pressure[us(i)], 0.0);
    return report;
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
template void IsphScheme<2>::dump_ppe();
template linsolve::SolverReport IsphScheme<3>::solve_ppe(particles::ParticleSet<3>&);
template void IsphScheme<3>::dump_ppe();

} // namespace isph::scheme
