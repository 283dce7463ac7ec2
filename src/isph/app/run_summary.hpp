// app: a run's report: summary.json (status, particles, gauges, peak loads, timings, build) and
// the progress line on stderr.
#pragma once

#include "isph/app/run_state.hpp"
#include "isph/io/case_config.hpp"

#include <chrono>
#include <string>

namespace isph::app
{

/// summary.json in `out`; `status` is "completed", "completed_with_leaks", "stopped" (by a
/// signal) or "aborted" (a failed check), `reason` says why for all but the first. `steps` and
/// `t` are the run's, `wall` (s) this process's span.
template <int Dim>
void write_summary(const io::CaseConfig& config, const RunParts<Dim>& run, const std::string& out,
                   long steps, Real t, double wall, const std::string& status,
                   const std::string& reason);

/// The progress line: time, share done, steps, this process's rate and ETA; every 0.5 s on a
/// terminal, every 10 s into a file.
class ProgressLine
{
public:
    ProgressLine(const io::CaseConfig& config, bool quiet) : config_(config), quiet_(quiet) {}
    void start(std::chrono::steady_clock::time_point now) { start_ = last_ = now; }
    void print(const RunClock& clock, Index fluid_particles, bool final);

private:
    const io::CaseConfig& config_;
    bool quiet_;
    std::chrono::steady_clock::time_point start_, last_;
};

} // namespace isph::app
