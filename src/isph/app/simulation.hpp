// app: a simulation built from a CaseConfig: particle set-up, time loop, measurement, output.
#pragma once

#include "isph/core/error.hpp"
#include "isph/io/case_config.hpp"

#include <optional>
#include <string>

namespace isph::app
{

/// Options of `isph run` beyond the case file.
struct RunOptions
{
    std::string out_dir; ///< output folder (default out/<case name>)
    int threads = 0;     ///< 0: OpenMP default
    bool quiet = false;  ///< no progress line
    std::string restart; ///< checkpoint file, or checkpoints/ folder or its `latest` file
    bool skip_memory_check = false; ///< run even if the estimate exceeds available memory
    /// Clear a non-empty output folder first (it must hold an isph run). Without it a fresh run
    /// (no restart) into a non-empty folder is refused.
    bool overwrite = false;
};

/// The run was stopped by SIGINT/SIGTERM after writing a checkpoint (exit status 5).
class RunStopped : public Error
{
public:
    using Error::Error;
};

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

/// Run the case to its end time, writing every output into the output folder, which the run
/// locks (io::FolderLock). Throws InputError (bad case; folder in use, not empty without
/// `overwrite`, or not creatable: exit 2), RunAborted (exit 3) or Error (I/O, exit 4).
void run_case(const io::CaseConfig& config, const RunOptions& options);

} // namespace isph::app
