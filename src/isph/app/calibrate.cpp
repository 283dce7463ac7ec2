// app: `isph calibrate` (see calibrate.hpp). The search is the Illinois variant of regula falsi:
// the secant through the two ends of the current bracket, and when the same end is kept twice
// in a row its function value is halved, which keeps the convergence superlinear where plain
// regula falsi would stall at one end.
#include "isph/app/calibrate.hpp"

#include "isph/app/simulation.hpp"
#include "isph/core/error.hpp"
#include "isph/io/case_file.hpp"
#include "isph/io/files.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

namespace isph::app
{
namespace
{

std::string trim(const std::string& s)
{
    const auto b = s.find_first_not_of(" \t");
    if (b == std::string::npos)
        return "";
    const auto e = s.find_last_not_of(" \t");
    return s.substr(b, e - b + 1);
}

bool parse_double(const std::string& text, double& value)
{
    const std::string t = trim(text);
    if (t.empty())
        return false;
    std::size_t used = 0;
    try
    {
        value = std::stod(t, &used);
    }
    catch (const std::exception&)
    {
        return false;
    }
    return used == t.size() && std::isfinite(value);
}

std::string format_value(double v)
{
    return fmt::format("{}", v);
}

/// One evaluated trial.
struct Trial
{
    int run = 0;
    double param = 0;
    double value = 0;
    double error = 0; ///< (value - target) / |target|
    double wall_s = 0;
    bool reused = false; ///< --resume: taken from an earlier search's run
};

/// A row of an earlier search's calibration.csv (--resume).
struct Recorded
{
    double param = 0;
    double value = 0;
};

class Search
{
public:
    explicit Search(const CalibrateOptions& o) : o_(o)
    {
        // Validate the case and the parameter key before any run: a bad key is exit 2 now,
        // not after the first run.
        const auto config = io::read_case_file(o_.case_file, with_param(o_.lower));
        io::read_case_file(o_.case_file, with_param(o_.upper));
        dir_ = o_.out_dir.empty() ? "out/calibrate_" + config.name : o_.out_dir;
        std::filesystem::create_directories(dir_);
        const std::string path = dir_ + "/calibration.csv";
        if (o_.resume && std::filesystem::exists(path))
        {
            read_recorded(path);
            return;
        }
        std::ofstream csv(path, std::ios::trunc);
        if (!csv)
            throw Error("cannot write " + path);
        csv << header << "\n";
    }

    const std::string& dir() const { return dir_; }

    std::vector<std::string> with_param(double value) const
    {
        auto overrides = o_.overrides;
        overrides.push_back(o_.param + "=" + format_value(value)); // last one wins
        return overrides;
    }

    Trial evaluate(double value)
    {
        Trial t;
        t.run = static_cast<int>(trials_.size());
        t.param = value;
        const auto config = io::read_case_file(o_.case_file, with_param(value));
        RunOptions run;
        run.out_dir = fmt::format("{}/run_{}", dir_, t.run);
        run.threads = o_.threads;
        run.quiet = o_.quiet;
        if (static_cast<std::size_t>(t.run) < recorded_.size())
            return replay(t, config, run.out_dir);
        const std::string checkpoint = run.out_dir + "/checkpoints/latest";
        if (o_.resume && std::filesystem::exists(checkpoint))
        {
            run.restart = checkpoint; // run_case refuses it if the case differs
            std::fprintf(stderr, "isph calibrate: run %d: %s = %s, continued from %s ...\n", t.run,
                         o_.param.c_str(), format_value(value).c_str(), checkpoint.c_str());
        }
        else
        {
            run.overwrite = true; // the calibration's own folder, run afresh
            std::fprintf(stderr, "isph calibrate: run %d: %s = %s ...\n", t.run, o_.param.c_str(),
                         format_value(value).c_str());
        }
        const auto start = std::chrono::steady_clock::now();
        try
        {
            run_case(config, run);
        }
        catch (const std::exception& e)
        {
            write_result("run_failed", fmt::format("run {} ({} = {}) failed: {}", t.run, o_.param,
                                                   format_value(value), e.what()));
            throw;
        }
        t.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        t.value = read_summary_value(run.out_dir + "/summary.json", o_.target_key);
        t.error = (t.value - o_.target) / std::abs(o_.target);
        std::fprintf(stderr,
                     "isph calibrate: run %d: %s = %s -> %s = %.6g (target %.6g, error %+.2f%%, "
                     "%.0f s)\n",
                     t.run, o_.param.c_str(), format_value(value).c_str(), o_.target_key.c_str(),
                     t.value, o_.target, 100 * t.error, t.wall_s);
        std::ofstream csv(dir_ + "/calibration.csv", std::ios::app);
        csv << fmt::format("{},{},{:.10g},{:.10g},{:.6g}\n", t.run, format_value(t.param), t.value,
                           o_.target, t.error);
        if (!csv)
            throw Error("cannot append to " + dir_ + "/calibration.csv");
        trials_.push_back(t);
        return t;
    }

    bool within(const Trial& t) const { return std::abs(t.error) <= o_.tolerance; }

    static constexpr const char* header = "run,param_value,target_value,target,error";

    /// --resume: the rows of an earlier search's calibration.csv.
    void read_recorded(const std::string& path)
    {
        std::ifstream in(path);
        std::string line;
        if (!std::getline(in, line) || trim(line) != header)
            throw InputError(path, 1, "",
                             fmt::format("--resume: not a calibration.csv (expected the header "
                                         "'{}')",
                                         header));
        int line_no = 1;
        while (std::getline(in, line))
        {
            ++line_no;
            if (trim(line).empty())
                continue;
            std::stringstream fields(line);
            std::string f[5];
            int n = 0;
            while (n < 5 && std::getline(fields, f[n], ','))
                ++n;
            Recorded r;
            double run = 0;
            if (n != 5 || !parse_double(f[0], run) || !parse_double(f[1], r.param) ||
                !parse_double(f[2], r.value) || run != static_cast<double>(recorded_.size()))
                throw InputError(path, line_no, "",
                                 fmt::format("--resume: row '{}' is not run {} of the search "
                                             "(run,param_value,target_value,target,error)",
                                             line, recorded_.size()));
            recorded_.push_back(r);
        }
    }

    /// --resume: trial t again from its recorded row, if it is the same run.
    Trial replay(Trial t, const io::CaseConfig& config, const std::string& run_dir)
    {
        const Recorded& r = recorded_[static_cast<std::size_t>(t.run)];
        const std::string csv = dir_ + "/calibration.csv";
        if (std::abs(r.param - t.param) > 1e-9 * std::max(1.0, std::abs(t.param)))
            throw InputError(csv, t.run + 2, "",
                             fmt::format("--resume: run {} was made with {} = {}, but the search "
                                         "now asks for {}: the case, --set, --range or --target "
                                         "differ from the recorded search; use another --out",
                                         t.run, o_.param, format_value(r.param),
                                         format_value(t.param)));
        const std::string summary = run_dir + "/summary.json";
        std::ifstream in(summary);
        nlohmann::json j;
        try
        {
            in >> j;
        }
        catch (const std::exception&)
        {
            throw InputError(summary, 0, "",
                             fmt::format("--resume: run {} is listed in {} but its summary.json "
                                         "cannot be read",
                                         t.run, csv));
        }
        const std::string hash = io::case_hash(config);
        if (j.value("case_hash", std::string()) != hash)
            throw InputError(summary, 0, "case_hash",
                             fmt::format("--resume: run {} was made from another case (hash {}, "
                                         "now {}: a different case file, --set or isph version "
                                         "defaults); use another --out",
                                         t.run, j.value("case_hash", std::string("none")), hash));
        t.value = read_summary_value(summary, o_.target_key);
        t.error = (t.value - o_.target) / std::abs(o_.target);
        t.reused = true;
        std::fprintf(stderr,
                     "isph calibrate: run %d: %s = %s -> %s = %.6g (target %.6g, error %+.2f%%), "
                     "reused from %s\n",
                     t.run, o_.param.c_str(), format_value(t.param).c_str(), o_.target_key.c_str(),
                     t.value, o_.target, 100 * t.error, run_dir.c_str());
        trials_.push_back(t);
        return t;
    }

    const Trial& best() const
    {
        const Trial* b = &trials_.front();
        for (const auto& t : trials_)
            if (std::abs(t.error) < std::abs(b->error))
                b = &t;
        return *b;
    }

    void write_result(const std::string& status, const std::string& message) const
    {
        nlohmann::json j;
        j["case"] = o_.case_file;
        j["overrides"] = o_.overrides;
        j["param"] = o_.param;
        j["target_key"] = o_.target_key;
        j["target"] = o_.target;
        j["tolerance"] = o_.tolerance;
        j["range"] = {o_.lower, o_.upper};
        j["max_runs"] = o_.max_runs;
        j["method"] = "illinois (modified regula falsi), both ends of the range first";
        j["resumed"] = o_.resume;
        j["status"] = status;
        j["message"] = message;
        if (!trials_.empty())
        {
            const auto& b = best();
            j["param_value"] = b.param;
            j["target_value"] = b.value;
            j["relative_error"] = b.error;
            j["best_run"] = b.run;
        }
        j["runs"] = trials_.size();
        nlohmann::json list = nlohmann::json::array();
        for (const auto& t : trials_)
            list.push_back({{"run", t.run},
                            {"param_value", t.param},
                            {"target_value", t.value},
                            {"error", t.error},
                            {"wall_time_s", t.wall_s},
                            {"reused", t.reused},
                            {"dir", fmt::format("run_{}", t.run)}});
        j["trials"] = list;
        io::write_file_atomic(dir_ + "/calibration.json", j.dump(2) + "\n");
    }

private:
    const CalibrateOptions& o_;
    std::string dir_;
    std::vector<Trial> trials_;
    std::vector<Recorded> recorded_;
};

} // namespace

void parse_target(const std::string& text, CalibrateOptions& options)
{
    const auto eq = text.rfind('=');
    double value = 0;
    if (eq == std::string::npos || trim(text.substr(0, eq)).empty() ||
        !parse_double(text.substr(eq + 1), value))
        throw InputError(fmt::format("--target '{}': expected KEY=VALUE, e.g. "
                                     "gauges.G1.mean_front_speed_m_s=2.20",
                                     text));
    if (value == 0)
        throw InputError(fmt::format("--target '{}': the target must be non-zero (the tolerance "
                                     "is on the relative error)",
                                     text));
    options.target_key = trim(text.substr(0, eq));
    options.target = value;
}

void parse_range(const std::string& text, CalibrateOptions& options)
{
    const auto comma = text.find(',');
    double a = 0, b = 0;
    if (comma == std::string::npos || !parse_double(text.substr(0, comma), a) ||
        !parse_double(text.substr(comma + 1), b) || !(a < b))
        throw InputError(
            fmt::format("--range '{}': expected LOWER,UPPER with LOWER < UPPER, e.g. 0,1", text));
    options.lower = a;
    options.upper = b;
}

double read_summary_value(const std::string& summary_path, const std::string& dotted_key)
{
    std::ifstream in(summary_path);
    if (!in)
        throw Error("cannot read " + summary_path);
    nlohmann::json j;
    try
    {
        in >> j;
    }
    catch (const std::exception& e)
    {
        throw Error(fmt::format("{}: not valid JSON: {}", summary_path, e.what()));
    }
    const nlohmann::json* node = &j;
    std::stringstream parts(dotted_key);
    std::string part, walked;
    while (std::getline(parts, part, '.'))
    {
        walked += (walked.empty() ? "" : ".") + part;
        if (!node->is_object() || !node->contains(part))
            throw InputError(fmt::format("--target: key '{}' not found in {} (missing '{}')",
                                         dotted_key, summary_path, walked));
        node = &(*node)[part];
    }
    if (!node->is_number())
        throw InputError(fmt::format(
            "--target: key '{}' in {} is {}, not a number{}", dotted_key, summary_path,
            node->dump(),
            node->is_null() ? " (for a gauge: did the front reach it before end_time?)" : ""));
    return node->get<double>();
}

int calibrate(const CalibrateOptions& o)
{
    if (o.max_runs < 2)
        throw InputError("--max-runs must be at least 2 (both ends of the range are run first)");
    if (!(o.tolerance > 0))
        throw InputError("--tolerance must be > 0");
    Search s(o);
    auto done = [&](const Trial& t)
    {
        const auto msg = fmt::format("converged: {} = {} gives {} = {:.6g} (target {:.6g}, "
                                     "error {:+.2f}%) after {} runs",
                                     o.param, format_value(t.param), o.target_key, t.value,
                                     o.target, 100 * t.error, t.run + 1);
        s.write_result("converged", msg);
        std::fprintf(stderr, "isph calibrate: %s; results in %s\n", msg.c_str(), s.dir().c_str());
        return 0;
    };

    Trial a = s.evaluate(o.lower);
    if (s.within(a))
        return done(a);
    Trial b = s.evaluate(o.upper);
    if (s.within(b))
        return done(b);
    double fa = a.value - o.target, fb = b.value - o.target;
    if (fa * fb > 0)
    {
        const auto msg = fmt::format(
            "the target {} = {:.6g} is not bracketed by the range: {} = {} gives {:.6g}, {} = {} "
            "gives {:.6g} (both {} the target); widen --range or check the target",
            o.target_key, o.target, o.param, format_value(o.lower), a.value, o.param,
            format_value(o.upper), b.value, fa > 0 ? "above" : "below");
        s.write_result("not_bracketed", msg);
        std::fprintf(stderr, "isph calibrate: error: %s\n", msg.c_str());
        return 2;
    }

    // Illinois: the bracket [a, b] always has f(a) and f(b) of opposite signs; fa and fb are
    // the (possibly halved) function values used by the secant.
    int kept = 0; // +1: a was kept last time, -1: b was kept last time
    for (int run = 2; run < o.max_runs; ++run)
    {
        double c = (a.param * fb - b.param * fa) / (fb - fa);
        const double width = std::abs(b.param - a.param);
        // Guard: stay strictly inside the bracket (a secant landing on an end teaches nothing).
        const double lo = std::min(a.param, b.param) + 1e-3 * width;
        const double hi = std::max(a.param, b.param) - 1e-3 * width;
        if (!(c >= lo && c <= hi))
            c = 0.5 * (a.param + b.param);
        Trial t = s.evaluate(c);
        if (s.within(t))
            return done(t);
        const double fc = t.value - o.target;
        if (fc * fb > 0) // replaces b; a kept
        {
            b = t;
            fb = fc;
            if (kept == +1)
                fa *= 0.5;
            kept = +1;
        }
        else // replaces a; b kept
        {
            a = t;
            fa = fc;
            if (kept == -1)
                fb *= 0.5;
            kept = -1;
        }
    }
    const auto& best = s.best();
    const auto msg = fmt::format(
        "not converged within --max-runs {}: best {} = {} gives {} = {:.6g} (target {:.6g}, "
        "error {:+.2f}%, tolerance {:.2f}%); bracket [{}, {}]",
        o.max_runs, o.param, format_value(best.param), o.target_key, best.value, o.target,
        100 * best.error, 100 * o.tolerance, format_value(std::min(a.param, b.param)),
        format_value(std::max(a.param, b.param)));
    s.write_result("not_converged", msg);
    std::fprintf(stderr, "isph calibrate: %s; results in %s\n", msg.c_str(), s.dir().c_str());
    return 3;
}

} // namespace isph::app
