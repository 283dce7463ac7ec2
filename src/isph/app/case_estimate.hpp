// app: what `isph check` and `isph explain` report of a case before it runs: particle counts,
// derived values, the memory estimate and whether it fits.
#pragma once

#include "isph/app/setup.hpp"
#include "isph/io/case_config.hpp"

#include <optional>
#include <string>

namespace isph::app
{

/// What `isph check` reports (particle counts, derived values, memory estimate).
struct CaseEstimate
{
    long fluid_particles = 0;
    long wall_particles = 0;
    double h = 0;
    double dt = 0; ///< fixed dt, or the adaptive cap at rest
    double particle_mass = 0;
    double memory_bytes = 0;
    std::optional<double> available_bytes; ///< memory available now (empty: unknown)
    double steps_estimate = 0;             ///< a double: end_time / dt can exceed any integer type
};

/// Build the particles (no time stepping) and estimate counts and memory. Throws InputError for
/// geometry errors (fluid in a wall, empty fluid) and, with `check_memory`, for a case whose
/// fluid alone cannot fit in the memory available (before building any particle).
CaseEstimate estimate_case(const io::CaseConfig& config, bool check_memory = false);

/// Throw InputError (naming particles.spacing, with the numbers and the spacing that would
/// fit) when the estimate exceeds the memory available now.
void check_memory_fits(const io::CaseConfig& config, const CaseEstimate& estimate);

/// A one-paragraph plain-English summary of the case (`isph explain`).
std::string explain_case(const io::CaseConfig& config, const CaseEstimate& estimate);

/// Refuse at once (InputError naming particles.spacing) a case whose fluid alone, estimated
/// from the regions' volumes before any particle is made, would not fit in memory.
void check_memory_before_setup(const io::CaseConfig& config);

/// The estimate of a case whose particles are built.
template <int Dim>
CaseEstimate estimate_from_setup(const io::CaseConfig& config, const Setup<Dim>& setup);

} // namespace isph::app
