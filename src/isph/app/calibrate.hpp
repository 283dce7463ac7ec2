// app: `isph calibrate`: a bracketing root search over full runs for the value of one case key
// (e.g. boundary.slip_ratio) that makes one summary.json quantity hit a target value.
#pragma once

#include <string>
#include <vector>

namespace isph::app
{

/// Options of `isph calibrate`.
struct CalibrateOptions
{
    std::string case_file;              ///< case file (TOML)
    std::vector<std::string> overrides; ///< --set key=value, applied before the parameter
    std::string param;                  ///< dotted case key to vary, e.g. boundary.slip_ratio
    std::string target_key; ///< dotted summary.json path, e.g. gauges.G1.mean_front_speed_m_s
    double target = 0;      ///< value the target key must reach
    double lower = 0;       ///< search range of the parameter
    double upper = 1;
    double tolerance = 0.02; ///< on |value - target| / |target|
    int max_runs = 8;        ///< runs in all, the two ends of the range included
    std::string out_dir;     ///< output folder (default out/calibrate_<case name>)
    int threads = 0;         ///< OpenMP threads of each run (0: default)
    bool quiet = false;      ///< no progress line within a run
    /// Continue the search recorded in out_dir: runs listed in calibration.csv are reused (their
    /// parameter value and case must match what the search asks for), and an unfinished run
    /// with a checkpoint is continued from it.
    bool resume = false;
};

/// Parse "key=value" (the --target option) into options.target_key and options.target.
/// Throws InputError if it is malformed.
void parse_target(const std::string& text, CalibrateOptions& options);

/// Parse "a,b" (the --range option) into options.lower and options.upper (a < b).
/// Throws InputError if it is malformed.
void parse_range(const std::string& text, CalibrateOptions& options);

/// Read a dotted path (e.g. gauges.G1.mean_front_speed_m_s) from a summary.json file as a
/// number. Throws InputError if the key is missing or not a number.
double read_summary_value(const std::string& summary_path, const std::string& dotted_key);

/// Run the search: evaluate both ends of the range, then Illinois (modified regula falsi)
/// steps until the relative error of the target is within tolerance or max_runs is used up.
/// Writes DIR/run_<k>/ (each run's outputs), DIR/calibration.csv (one row per run, appended as
/// it finishes) and DIR/calibration.json (the result). Returns the exit status:
/// 0 converged; 2 bad input, or the target is not bracketed by the range (message on stderr);
/// 3 not converged within max_runs (best run reported). With options.resume, the trials already
/// in DIR/calibration.csv are replayed instead of run (InputError if one does not match the
/// search). Throws InputError / RunAborted / Error
/// from the runs themselves (exit 2 / 3 / 4 in main).
int calibrate(const CalibrateOptions& options);

} // namespace isph::app
