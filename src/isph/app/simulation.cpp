// app: one run of a case: the time loop of docs/theory.md's algorithm, with its outputs,
// checks, checkpoints and signals; the parts live in run_outputs, run_checks, checkpointer and
// run_summary.
#include "isph/app/simulation.hpp"

#include "isph/app/case_to_scheme.hpp"
#include "isph/app/checkpointer.hpp"
#include "isph/app/run_checks.hpp"
#include "isph/app/run_outputs.hpp"
#include "isph/app/run_state.hpp"
#include "isph/app/run_summary.hpp"
#include "isph/app/setup.hpp"
#include "isph/core/error.hpp"
#include "isph/io/case_file.hpp"
#include "isph/io/files.hpp"
#include "isph/scheme/isph_scheme.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>

namespace isph::app
{
namespace
{

/// The next output time after `t` on the grid start + k * interval that `next` lies on. An
/// interval far below the time step (or below the resolution of t) gives the time just past t:
/// one output per step, never a loop of ~(t - next) / interval additions.
Real next_output_time(Real next, Real t, Real interval)
{
    const Real eps = 1e-9 * interval;
    if (t - next < 1e3 * interval && next + interval > next)
    {
        while (next <= t + eps)
            next += interval;
        if (next > t + eps)
            return next;
    }
    return std::nextafter(t + eps, std::numeric_limits<Real>::infinity());
}

/// True when t has reached the output time `next` of an output every `interval`.
bool due(Real t, Real next, Real interval)
{
    return t >= next - 1e-9 * interval;
}

/// The first SIGINT / SIGTERM / SIGHUP (a closed terminal, a lost ssh session) asks the run to
/// stop after the current step with a checkpoint;
/// the handler then restores the default action, so a second signal stops at once (every file
/// is written atomically or append-only, so none is left corrupt).
std::atomic<int> stop_requested{0};

extern "C" void request_stop(int signal_number)
{
    stop_requested.store(signal_number);
    std::signal(signal_number, SIG_DFL);
}

void install_signal_handlers()
{
    stop_requested.store(0);
    std::signal(SIGINT, request_stop);
    std::signal(SIGTERM, request_stop);
    std::signal(SIGHUP, request_stop);
}

int stop_signal()
{
    return stop_requested.load();
}

double seconds_since(std::chrono::steady_clock::time_point start)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

/// Everything of one run.
template <int Dim> class Run
{
public:
    Run(const io::CaseConfig& config, const RunOptions& options)
        : config_(config), options_(options),
          out_(options.out_dir.empty() ? "out/" + config.name : options.out_dir),
          setup_(build_setup<Dim>(config)),
          scheme_(parameters_of<Dim>(config, setup_),
                  bodies::BodySet<Dim>(std::move(setup_.bodies), std::move(setup_.rigid_world),
                                       setup_.rigid_substeps)),
          outputs_(config_, setup_, scheme_, out_), checks_(config_, setup_),
          checkpointer_(config_, out_), progress_(config_, options.quiet)
    {
        if (config.ppe_backend == "petsc")
            scheme_.set_pressure_solver(
                linsolve::make_petsc_pressure_solver(petsc_settings(config)));
        if (!options.skip_memory_check)
            check_memory_fits(config, estimate_from_setup<Dim>(config, setup_));
        auto& ps = setup_.ps;
        for (Index i = 0; i < ps.size(); ++i)
        {
            ps.mass[us(i)] = scheme_.particle_mass();
            ps.density[us(i)] = config.density;
        }
        // Walls are sorted by cell once (they move only rigidly).
        const auto order = scheme_.grid().sort_order(
            std::span<const Vec<Dim>>(ps.position.data() + ps.n_fluid, us(ps.n_wall)));
        ps.permute_wall(order);
        stats_.initial_mass = ps.n_fluid * scheme_.particle_mass();
        stats_.initial_fluid = ps.n_fluid;
    }

    /// Run to the end time. An I/O failure (disk full, folder gone) stops the run with the
    /// path and errno text, and names the last good checkpoint to continue from.
    void execute()
    {
        try
        {
            run();
        }
        catch (const InputError&)
        {
            throw;
        }
        catch (const RunAborted&)
        {
            throw;
        }
        catch (const RunStopped&)
        {
            throw;
        }
        catch (const Error& e)
        {
            std::string where = "no checkpoint was written yet";
            std::ifstream latest(out_ + "/checkpoints/latest");
            std::string name;
            if (latest >> name)
                where = fmt::format("the last good checkpoint is {0}/checkpoints/{1}; free space "
                                    "and continue with --restart {0}/checkpoints/latest",
                                    out_, name);
            throw Error(fmt::format("{} (run stopped at step {}, t = {:.6g} s; {})", e.what(),
                                    clock_.steps, clock_.t, where));
        }
    }

private:
    /// The run, from its start (or checkpoint) to its end time.
    void run()
    {
        open_folder();
        if (options_.restart.empty())
            start();
        else
            resume();
        install_signal_handlers();
        while (clock_.t < config_.end_time - 1e-12)
        {
            const Real dt = next_time_step();
            const scheme::StepReport<Dim> report = advance(dt);
            check(report);
            write_outputs_due(dt, report);
            checkpoint_due();
            progress_.print(clock_, setup_.ps.n_fluid, false);
        }
        finish();
    }

    /// The output folder's sub-folders, without the temporaries a killed run left
    /// (".<name>.tmp.<pid>", never a complete file).
    void open_folder()
    {
        io::make_directories(out_);
        for (const char* sub : {"", "/vtk", "/checkpoints"})
            io::remove_stale_temporaries(out_ + sub);
        wall_start_ = std::chrono::steady_clock::now();
        last_checkpoint_wall_ = wall_start_;
        progress_.start(wall_start_);
    }

    /// A fresh run: the resolved case, the initial state measured and written.
    void start()
    {
        auto& ps = setup_.ps;
        io::write_file_atomic(out_ + "/case.resolved.toml", io::resolved_case_toml(config_));
        outputs_.open_series(nullptr);
        clock_.t = config_.start_time;
        clock_.first_time = clock_.t;
        // Prescribed bodies where their motion has them at the start time.
        scheme_.place_bodies(ps, clock_.t, true);
        // Initial state: neighbours and density for the first measurement.
        scheme_.update_neighbors(ps);
        scheme_.compute_density(ps);
        scheme_.detect_free_surface(ps);
        measure(0.0, linsolve::SolverReport{}, {});
        outputs_.write_frame(clock_.t);
        clock_.next_series = clock_.t + config_.series_interval;
        clock_.next_vtk = clock_.t + config_.vtk_interval;
        clock_.next_checkpoint = clock_.t + config_.checkpoint_interval;
    }

    /// A restart. case.resolved.toml is written once the checkpoint is accepted: a refused
    /// one leaves the folder as the run that wrote the checkpoint left it.
    void resume()
    {
        checkpointer_.restore(options_.restart, parts(), options_.quiet);
        // The checkpoint holds the wall particles where they are; the bodies' displacements
        // (surface elements, exact shapes) follow from their laws at its time.
        scheme_.place_bodies(setup_.ps, clock_.t, false);
        io::write_file_atomic(out_ + "/case.resolved.toml", io::resolved_case_toml(config_));
    }

    /// The step's dt: the case's (fixed or adaptive), landing on the end time exactly without a
    /// sliver of a last step: ISPH pressure scales like 1/dt, so a tiny final step gives a
    /// spurious pressure (and force) spike. With less than two steps left, take half the
    /// remainder, then the rest (>= dt / 2).
    Real next_time_step()
    {
        Real dt = time_step<Dim>(config_, scheme_.parameters().h, clock_.max_speed);
        const Real remaining = config_.end_time - clock_.t;
        if (remaining <= dt * (1 + 1e-9))
            dt = remaining;
        else if (remaining < 2 * dt)
            dt = 0.5 * remaining;
        if (const auto failure = checks_.check_time_step(dt, clock_.max_speed))
            abort_run(*failure);
        return dt;
    }

    /// One step of the scheme (docs/theory.md, "One time step"), from a saved last good state.
    scheme::StepReport<Dim> advance(Real dt)
    {
        last_good_.save(setup_.ps, clock_, stats_, scheme_);
        scheme::StepReport<Dim> report;
        try
        {
            report = scheme_.step(setup_.ps, clock_.t, dt);
        }
        catch (const RunAborted& e)
        {
            abort_run(CheckFailure{e.check(), e.what(), {}});
        }
        clock_.t += dt;
        ++clock_.steps;
        clock_.max_speed = report.max_speed;
        // A solve accepted on the residual's rounding floor (docs/linsolve.md) is said once and
        // counted in summary.json.
        if (stats_.record(report) && !options_.quiet)
            std::fprintf(stderr,
                         "\nisph: note: at step %ld the PPE residual (%.3g of ||b||) stayed "
                         "above ppe.tolerance within its own round-off, and was accepted "
                         "(ppe.round_off_floor_solves in summary.json counts such solves)\n",
                         clock_.steps, report.solver.final_residual);
        return report;
    }

    /// The every-step checks (docs/running.md); a failure aborts the run.
    void check(const scheme::StepReport<Dim>&)
    {
        if (const auto failure = checks_.check_state(setup_.ps, stats_))
            abort_run(*failure);
    }

    /// A sample of the series, gauges, probes and loads, and the leak count.
    void measure(Real dt, const linsolve::SolverReport& solver,
                 const std::vector<bodies::BodyLoad<Dim>>& loads)
    {
        outputs_.measure(clock_.t, dt, solver, loads, stats_.correction_energy_total);
        checks_.count_leaks(clock_.t, setup_.ps, scheme_.bodies(), options_.quiet);
    }

    /// The series rows every series_interval, the frames every vtk_interval, and both at the
    /// end time.
    void write_outputs_due(Real dt, const scheme::StepReport<Dim>& report)
    {
        const bool at_end = clock_.t >= config_.end_time - 1e-12;
        if (due(clock_.t, clock_.next_series, config_.series_interval) || at_end)
        {
            double& slot = scheme_.phase_seconds()[scheme::measurement];
            const double t0 = omp_get_wtime();
            measure(dt, report.solver, report.loads);
            // Whole rows reach the files every series interval (one write(2) each), so a
            // kill -9 loses at most the rows of one interval, whatever vtk_interval is.
            outputs_.flush_series();
            slot += omp_get_wtime() - t0;
            clock_.next_series =
                next_output_time(clock_.next_series, clock_.t, config_.series_interval);
        }
        if (config_.vtk_interval > 0 &&
            (due(clock_.t, clock_.next_vtk, config_.vtk_interval) || at_end))
        {
            double& slot = scheme_.phase_seconds()[scheme::output];
            const double t0 = omp_get_wtime();
            outputs_.write_frame(clock_.t);
            outputs_.write_forces();
            outputs_.flush_series();
            slot += omp_get_wtime() - t0;
            clock_.next_vtk = next_output_time(clock_.next_vtk, clock_.t, config_.vtk_interval);
        }
    }

    /// A checkpoint every checkpoint_interval of simulated time or checkpoint_wall_interval of
    /// wall time, and on a stop signal, after which the run stops. Written after any step: the
    /// checkpoint holds the kept AMG hierarchy, so a restart continues with the same bits.
    void checkpoint_due()
    {
        const auto now = std::chrono::steady_clock::now();
        const bool by_time = config_.checkpoint_interval > 0 &&
                             due(clock_.t, clock_.next_checkpoint, config_.checkpoint_interval);
        const bool by_wall = config_.checkpoint_wall_interval > 0 &&
                             std::chrono::duration<double>(now - last_checkpoint_wall_).count() >=
                                 config_.checkpoint_wall_interval;
        const bool stopping = stop_signal() != 0;
        if (by_time || by_wall || stopping)
        {
            outputs_.write_forces(); // forces.csv is current at every checkpoint, frames or not
            checkpointer_.write(parts());
            last_checkpoint_wall_ = now;
            if (config_.checkpoint_interval > 0)
                clock_.next_checkpoint =
                    next_output_time(clock_.next_checkpoint, clock_.t, config_.checkpoint_interval);
        }
        if (stopping)
        {
            outputs_.write_forces();
            outputs_.flush_series();
            summary("stopped", fmt::format("signal {}", stop_signal()));
            throw RunStopped(fmt::format(
                "stopped by signal {} at step {}, t = {:.6g} s; checkpoint {}/checkpoints/"
                "latest; continue with --restart {}/checkpoints/latest",
                stop_signal(), clock_.steps, clock_.t, out_, out_));
        }
    }

    /// The end time reached: the last rows, forces.csv, the end state's checkpoint (so a longer
    /// end_time can continue from it) and the summary.
    void finish()
    {
        progress_.print(clock_, setup_.ps.n_fluid, true);
        outputs_.write_forces();
        outputs_.flush_series();
        if (config_.checkpoint_interval > 0 || config_.checkpoint_wall_interval > 0)
            checkpointer_.write(parts());
        const std::string leak = checks_.leak_reason();
        if (!leak.empty() && !options_.quiet)
            std::fprintf(stderr, "isph: warning: %s\n", leak.c_str());
        summary(leak.empty() ? "completed" : "completed_with_leaks", leak);
    }

    void summary(const std::string& status, const std::string& reason)
    {
        write_summary<Dim>(config_, parts(), out_, clock_.steps, clock_.t,
                           seconds_since(wall_start_), status, reason);
    }

    RunParts<Dim> parts()
    {
        return RunParts<Dim>{setup_, scheme_, clock_, stats_, outputs_, checks_};
    }

    /// Stop on a failed check. Keep what was written; dump the state that failed for inspection
    /// in ParaView (with the offending particles flagged), then a checkpoint of the last good
    /// step, and a summary that says the run aborted and why.
    [[noreturn]] void abort_run(const CheckFailure& failure)
    {
        const long step = clock_.steps;
        const Real t = clock_.t;
        std::string kept = fmt::format("state written to {}/abort_{}.vtu", out_, step);
        try
        {
            outputs_.write_forces();
            outputs_.flush_series();
            std::vector<std::uint8_t> none;
            if (failure.offending.empty())
                none.assign(us(setup_.ps.size()), 0);
            outputs_.write_particles_vtu(out_ + fmt::format("/abort_{}.vtu", step),
                                         failure.offending.empty() ? &none : &failure.offending);
        }
        catch (const std::exception& e)
        {
            kept = fmt::format("abort_{}.vtu not written: {}", step, e.what());
        }
        try
        {
            if (last_good_.valid)
            {
                last_good_.swap_with(setup_.ps, clock_, stats_, scheme_);
                checkpointer_.write(parts(), false);
                last_good_.swap_with(setup_.ps, clock_, stats_, scheme_);
                kept += fmt::format("; checkpoint of the last good step {} (t = {:.6g} s): "
                                    "--restart {}/checkpoints/latest",
                                    last_good_.steps, last_good_.t, out_);
            }
        }
        catch (const std::exception& e)
        {
            kept += fmt::format("; no checkpoint of the last good step: {}", e.what());
        }
        try
        {
            write_summary<Dim>(config_, parts(), out_, step, t, seconds_since(wall_start_),
                               "aborted",
                               fmt::format("{}: at step {}, t = {:.6g} s: {}", failure.check, step,
                                           t, failure.diagnosis));
        }
        catch (const std::exception& e)
        {
            kept += fmt::format("; summary.json not written: {}", e.what());
        }
        throw RunAborted(failure.check, fmt::format("at step {}, t = {:.6g} s: {} ({})", step, t,
                                                    failure.diagnosis, kept));
    }

    io::CaseConfig config_;
    RunOptions options_;
    std::string out_;
    Setup<Dim> setup_;
    scheme::IsphScheme<Dim> scheme_;
    RunClock clock_;
    RunStatistics stats_;
    RunOutputs<Dim> outputs_;
    RunChecks<Dim> checks_;
    Checkpointer<Dim> checkpointer_;
    ProgressLine progress_;
    LastGood<Dim> last_good_;
    std::chrono::steady_clock::time_point wall_start_ = std::chrono::steady_clock::now();
    std::chrono::steady_clock::time_point last_checkpoint_wall_;
};

} // namespace

namespace
{
/// Create and lock the output folder; a fresh run (no restart) needs it empty, or `overwrite`
/// and a folder that holds an isph run, which is then cleared. Mixing two runs' rows in one
/// folder, or an old run's files beside a new run's, would be silent corruption.
io::FolderLock prepare_output_folder(const std::string& out, const RunOptions& options)
{
    if (options.overwrite && !options.restart.empty())
        throw InputError("--overwrite", 0, "",
                         "--overwrite clears the output folder and --restart continues in it; "
                         "give one of them");
    try
    {
        io::make_directories(out);
    }
    catch (const Error& e)
    {
        throw InputError("--out", 0, "", e.what());
    }
    io::FolderLock lock(out);
    if (!options.restart.empty())
        return lock;
    const auto entries = io::folder_entries(out);
    if (entries.empty())
        return lock;
    std::string listed;
    for (size_t k = 0; k < entries.size() && k < 6; ++k)
        listed += (k ? ", " : "") + entries[k];
    if (entries.size() > 6)
        listed += fmt::format(" and {} more", entries.size() - 6);
    if (!options.overwrite)
        throw InputError("--out", 0, "",
                         fmt::format("output folder {} is not empty ({}); give --overwrite to "
                                     "clear it, --restart to continue its run, or another --out",
                                     out, listed));
    const bool is_run_folder = std::any_of(entries.begin(), entries.end(),
                                           [](const std::string& n) {
                                               return n == "case.resolved.toml" ||
                                                      n == "summary.json" || n == "series.csv";
                                           });
    if (!is_run_folder)
        throw InputError(
            "--out", 0, "",
            fmt::format("--overwrite: {} does not hold an isph run (no "
                        "case.resolved.toml, summary.json or series.csv; it holds {}); "
                        "isph clears only its own output folders",
                        out, listed));
    io::clear_folder(out);
    return lock;
}
} // namespace

void run_case(const io::CaseConfig& config, const RunOptions& options)
{
    const std::string out = options.out_dir.empty() ? "out/" + config.name : options.out_dir;
    const io::FolderLock lock = prepare_output_folder(out, options);
    if (options.threads > 0)
        omp_set_num_threads(options.threads);
    if (!options.skip_memory_check)
        check_memory_before_setup(config);
    if (config.dimensions == 2)
    {
        Run<2> run(config, options);
        run.execute();
    }
    else
    {
        Run<3> run(config, options);
        run.execute();
    }
}

} // namespace isph::app
