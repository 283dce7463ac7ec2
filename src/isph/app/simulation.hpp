// app: a simulation built from a CaseConfig: particle set-up, time loop, measurement, output.
#pragma once

#include "isph/app/case_estimate.hpp"
#include "isph/core/error.hpp"
#include "isph/io/case_config.hpp"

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

/// Run the case to its end time, writing every output into the output folder, which the run
/// locks (io::FolderLock). Throws InputError (bad case; folder in use, not empty without
/// `overwrite`, or not creatable: exit 2), RunAborted (exit 3) or Error (I/O, exit 4).
void run_case(const io::CaseConfig& config, const RunOptions& options);

} // namespace isph::app
