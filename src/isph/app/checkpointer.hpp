// app: checkpoints of a run (docs/running.md, "Restarts"): everything needed to continue
// bit-identically, written atomically with a `latest` pointer and pruned to
// output.checkpoint_keep; and the restore that refuses a checkpoint of another case.
#pragma once

#include "isph/app/run_checks.hpp"
#include "isph/app/run_outputs.hpp"
#include "isph/app/run_state.hpp"
#include "isph/app/setup.hpp"
#include "isph/io/case_config.hpp"
#include "isph/scheme/isph_scheme.hpp"

#include <string>

namespace isph::app
{

template <int Dim> class Checkpointer
{
public:
    Checkpointer(const io::CaseConfig& config, std::string out);

    /// checkpoints/checkpoint_<step>.bin and checkpoints/latest. `with_preconditioner` false
    /// leaves out the kept AMG hierarchy (the abort's checkpoint of the last good step: the
    /// hierarchy is the failed step's).
    void write(const RunParts<Dim>& run, bool with_preconditioner = true);
    /// Resume from a checkpoint file or from a checkpoints/latest pointer (or its folder).
    /// Throws InputError when the checkpoint is of another case or dimension, or ends after
    /// case.end_time.
    void restore(const std::string& where, const RunParts<Dim>& run, bool quiet);

private:
    /// Keep the newest output.checkpoint_keep checkpoints (by step), and always `current`.
    void prune(const std::string& current);

    const io::CaseConfig& config_;
    std::string out_;
};

} // namespace isph::app
