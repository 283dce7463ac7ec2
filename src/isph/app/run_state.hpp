// app: the run's clock (time, step, output times) and the statistics summary.json reports.
#pragma once

#include "isph/core/types.hpp"
#include "isph/linsolve/csr_matrix.hpp"
#include "isph/scheme/isph_scheme.hpp"

#include <algorithm>
#include <cstdint>

namespace isph::app
{

template <int Dim> struct Setup;
template <int Dim> class RunOutputs;
template <int Dim> class RunChecks;

/// Where the run is: its time and step, the next output times, and the span this process covers.
struct RunClock
{
    Real t = 0;         ///< s
    long steps = 0;     ///< steps since start_time
    Real max_speed = 0; ///< m/s, largest fluid speed after the last step (the next step's CFL)
    Real next_series = 0, next_vtk = 0, next_checkpoint = 0; ///< s, next output times
    long first_step = 0; ///< the step this process started from (a restart's checkpoint)
    Real first_time = 0; ///< s, and its time
};

/// Totals over the run's steps (summary.json; the first group is checkpointed).
struct RunStatistics
{
    std::int64_t removed_total = 0;     ///< fluid particles that left the domain
    std::int64_t initial_fluid = 0;     ///< fluid particles at the start
    Real initial_mass = 0;              ///< kg (2D: per metre)
    std::int64_t collisions_total = 0;  ///< close approaching pairs corrected (docs/theory.md)
    double correction_energy_total = 0; ///< J, sum of StepReport::correction_energy
    std::int64_t ppe_iterations_sum = 0;
    int ppe_iterations_max = 0;
    std::int64_t ppe_preconditioner_builds = 0; ///< PPE solves that built their preconditioner
    // This process only (not checkpointed):
    linsolve::MatrixTraffic ppe_traffic; ///< PPE matrix passes
    double ppe_setup_seconds = 0;        ///< preconditioner set-ups
    std::int64_t ppe_floor_solves = 0;   ///< PPE solves accepted on the residual's round-off floor
    /// Sums over this process's steps of the work counts (StepReport): particles, PPE unknowns
    /// and entries, neighbour-list entries.
    double work_fluid = 0, work_wall = 0, work_ppe_unknowns = 0, work_ppe_nonzeros = 0;
    double work_fluid_neighbors = 0, work_marker_neighbors = 0;

    /// Add one step's report; true when it is the first solve accepted on the round-off floor.
    template <int Dim> bool record(const scheme::StepReport<Dim>& report)
    {
        removed_total += report.removed_particles;
        collisions_total += report.collisions;
        correction_energy_total += report.correction_energy;
        ppe_iterations_sum += report.solver.iterations;
        ppe_preconditioner_builds += report.solver.preconditioner_fresh ? 1 : 0;
        ppe_iterations_max = std::max(ppe_iterations_max, report.solver.iterations);
        ppe_traffic += report.solver.matrix_traffic;
        ppe_setup_seconds += report.solver.setup_seconds;
        work_fluid += static_cast<double>(report.fluid_particles);
        work_wall += static_cast<double>(report.wall_particles);
        work_ppe_unknowns += static_cast<double>(report.ppe_unknowns);
        work_ppe_nonzeros += static_cast<double>(report.ppe_nonzeros);
        work_fluid_neighbors += static_cast<double>(report.fluid_neighbor_entries);
        work_marker_neighbors += static_cast<double>(report.marker_neighbor_entries);
        return report.solver.reason == "round_off_floor" && ppe_floor_solves++ == 0;
    }
};

/// The parts of a run, as the checkpoint and the summary read them.
template <int Dim> struct RunParts
{
    Setup<Dim>& setup;
    scheme::IsphScheme<Dim>& scheme;
    RunClock& clock;
    RunStatistics& stats;
    RunOutputs<Dim>& outputs;
    RunChecks<Dim>& checks;
};

} // namespace isph::app
