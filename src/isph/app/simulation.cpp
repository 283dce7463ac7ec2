#include "isph/app/simulation.hpp"

#include "isph/app/resources.hpp"
#include "isph/app/setup.hpp"
#include "isph/core/build_info.hpp"
#include "isph/core/error.hpp"
#include "isph/core/threads.hpp"
#include "isph/io/case_file.hpp"
#include "isph/io/checkpoint.hpp"
#include "isph/io/files.hpp"
#include "isph/io/vtk_writer.hpp"
#include "isph/measure/gauges.hpp"
#include "isph/measure/lowpass_filter.hpp"
#include "isph/scheme/isph_scheme.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib> // std::getenv
#include <filesystem>
#include <fstream>
#include <limits>

namespace isph::app
{
namespace
{

using std::size_t;
constexpr Real nan_value = std::numeric_limits<Real>::quiet_NaN();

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

template <int Dim> Vec<Dim> gravity_of(const io::CaseConfig& c)
{
    Vec<Dim> g;
    for (int d = 0; d < Dim; ++d)
        g[d] = c.gravity[static_cast<size_t>(d)];
    return g;
}

template <int Dim>
scheme::SchemeParameters<Dim> parameters_of(const io::CaseConfig& c, const Setup<Dim>& s)
{
    scheme::SchemeParameters<Dim> p;
    p.rho_0 = c.density;
    p.nu = c.kinematic_viscosity;
    p.smagorinsky_constant = c.smagorinsky_constant;
    p.gravity = gravity_of<Dim>(c);
    p.dp = c.spacing;
    p.h = c.smoothing_ratio * c.spacing;
    p.kernel = sph::kernel_type_from_name(c.kernel);
    p.alpha_relax = c.relaxation;
    p.clamp_negative_pressure = c.clamp_negative_pressure;
    p.wall_free_surface = c.wall_free_surface;
    p.gradient_rho_0 = c.gradient_reference_density;
    p.consistent_laplacian = c.consistent_laplacian;
    p.relaxation_full_support_only = c.relaxation_full_support;
    p.relaxation_reference_dt = c.dt ? *c.dt : c.max_dt;
    p.free_surface_threshold = c.free_surface_threshold;
    p.free_surface_divergence = c.free_surface_divergence;
    p.physical_free_surface = c.free_surface_condition == "physical";
    p.free_surface_offset = c.free_surface_offset;
    p.wall_min_distance = c.wall_guard;
    using PG = typename scheme::SchemeParameters<Dim>::PressureGradient;
    p.pressure_gradient = c.pressure_gradient == "symmetric"    ? PG::symmetric
                          : c.pressure_gradient == "difference" ? PG::difference
                          : c.pressure_gradient == "corrected"  ? PG::corrected
                                                                : PG::hybrid;
    p.collision_distance = c.collision_distance;
    p.surface_force = c.force_method == "surface";
    p.shifting = c.shifting;
    p.shifting_coefficient = c.shifting_coefficient;
    p.shifting_max = c.shifting_max;
    p.solver.method = c.solver;
    p.solver.preconditioner = c.preconditioner;
    p.solver.tolerance = c.tolerance;
    p.solver.max_iterations = c.max_iterations;
    p.amg_reuse_steps = c.amg_reuse_steps;
    p.amg_reuse_slack = c.amg_reuse_slack;
    p.single_precision_matrix = c.matrix_precision == "single";
    p.domain_lo = s.domain_lo;
    p.domain_hi = s.domain_hi;
    return p;
}

/// Time step: fixed, or adaptive from the CFL, viscous and gravity limits (docs/theory.md).
template <int Dim> Real time_step(const io::CaseConfig& c, Real h, Real max_speed)
{
    if (c.dt)
        return *c.dt;
    const Real cfl = *c.cfl;
    Real dt = c.max_dt;
    if (max_speed > 0)
        dt = std::min(dt, cfl * h / max_speed);
    if (c.kinematic_viscosity > 0)
        dt = std::min(dt, c.viscous_number * h * h / c.kinematic_viscosity);
    Real g = 0;
    for (int d = 0; d < Dim; ++d)
        g += c.gravity[static_cast<size_t>(d)] * c.gravity[static_cast<size_t>(d)];
    g = std::sqrt(g);
    if (g > 0)
        dt = std::min(dt, cfl * std::sqrt(h / g));
    return dt;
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

/// Append ",<value>" to a CSV line.
void append_field(std::string& text, double value)
{
    text.push_back(',');
    text.append(io::format_number(value));
}

template <int Dim>
CaseEstimate estimate_from_setup(const io::CaseConfig& config, const Setup<Dim>& setup);

/// Everything of one run.
template <int Dim> class Run
{
public:
    Run(const io::CaseConfig& config, const RunOptions& options)
        : config_(config), options_(options), setup_(build_setup<Dim>(config)),
          scheme_(parameters_of<Dim>(config, setup_), setup_.bodies)
    {
        out_ = options.out_dir.empty() ? "out/" + config.name : options.out_dir;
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
        initial_mass_ = ps.n_fluid * scheme_.particle_mass();
        initial_fluid_ = ps.n_fluid;
        for (Index i = 0; i < ps.n_fluid; ++i)
            initial_speed_ = std::max(initial_speed_, ps.velocity[us(i)].norm());
        measure_grid_ = neighbors::CellGrid<Dim>(setup_.domain_lo, setup_.domain_hi,
                                                 scheme_.kernel().support());
    }

    /// Run to the end time. An I/O failure (disk full, folder gone) stops the run with the
    /// path and errno text, and names the last good checkpoint to continue from.
    void execute()
    {
        try
        {
            execute_unguarded();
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
                                    steps_, t_, where));
        }
    }

    void execute_unguarded()
    {
        io::make_directories(out_);
        // Temporaries a killed run left (".<name>.tmp.<pid>", never a complete file).
        for (const char* sub : {"", "/vtk", "/checkpoints"})
            io::remove_stale_temporaries(out_ + sub);
        const auto wall_start = std::chrono::steady_clock::now();
        wall_start_ = wall_start;
        auto& ps = setup_.ps;
        // case.resolved.toml is written once the restart (if any) is accepted: a refused one
        // leaves the folder as the run that wrote the checkpoint left it.
        if (!options_.restart.empty())
        {
            restore(options_.restart);
            io::write_file_atomic(out_ + "/case.resolved.toml", io::resolved_case_toml(config_));
        }
        else
        {
            io::write_file_atomic(out_ + "/case.resolved.toml", io::resolved_case_toml(config_));
            open_series(nullptr);
            t_ = config_.start_time;
            first_time_ = t_;
            // Initial state: neighbours and density for the first measurement.
            scheme_.update_neighbors(ps);
            scheme_.compute_density(ps);
            scheme_.detect_free_surface(ps);
            measure(t_, 0.0, linsolve::SolverReport{}, {});
            write_frame(t_);
            next_series_ = t_ + config_.series_interval;
            next_vtk_ = t_ + config_.vtk_interval;
            next_checkpoint_ = t_ + config_.checkpoint_interval;
        }
        const Real end = config_.end_time;
        last_progress_ = wall_start;
        last_checkpoint_wall_ = wall_start;
        install_signal_handlers();
        while (t_ < end - 1e-12)
        {
            Real dt = time_step<Dim>(config_, scheme_.parameters().h, max_speed_);
            // Land on the end time exactly without a sliver of a last step: ISPH pressure scales
            // like 1/dt, so a tiny final step gives a spurious pressure (and force) spike. With
            // less than two steps left, take half the remainder, then the rest (>= dt / 2).
            const Real remaining = end - t_;
            if (remaining <= dt * (1 + 1e-9))
                dt = remaining;
            else if (remaining < 2 * dt)
                dt = 0.5 * remaining;
            if (config_.cfl && dt < config_.min_dt)
                abort_run(steps_, t_, "time_step_collapse",
                          fmt::format("the adaptive time step {:.3e} s fell below min_dt = {:.3e} "
                                      "s (max speed {:.3g} m/s); likely cause: a particle shot "
                                      "out by a pressure spike",
                                      dt, config_.min_dt, max_speed_));
            save_last_good();
            scheme::StepReport<Dim> report;
            try
            {
                report = scheme_.step(ps, t_, dt);
            }
            catch (const RunAborted& e)
            {
                abort_run(steps_, t_, e.check(), e.what());
            }
            t_ += dt;
            ++steps_;
            for (size_t b = 0; b < setup_.bodies.size(); ++b)
                setup_.bodies[b].removed = scheme_.bodies()[b].removed;
            removed_total_ += report.removed_particles;
            collisions_total_ += report.collisions;
            correction_energy_total_ += report.correction_energy;
            max_speed_ = report.max_speed;
            ppe_iterations_sum_ += report.solver.iterations;
            ppe_preconditioner_builds_ += report.solver.preconditioner_fresh ? 1 : 0;
            ppe_iterations_max_ = std::max(ppe_iterations_max_, report.solver.iterations);
            ppe_traffic_ += report.solver.matrix_traffic;
            ppe_setup_seconds_ += report.solver.setup_seconds;
            if (report.solver.reason == "round_off_floor")
            {
                // Accepted on the residual's rounding floor (docs/linsolve.md): said once, counted
                // in summary.json.
                if (ppe_floor_solves_++ == 0 && !options_.quiet)
                    std::fprintf(
                        stderr,
                        "\nisph: note: at step %ld the PPE residual (%.3g of ||b||) stayed "
                        "above ppe.tolerance within its own round-off, and was accepted "
                        "(ppe.round_off_floor_solves in summary.json counts such solves)\n",
                        steps_, report.solver.final_residual);
            }
            check_state(steps_, t_, report);
            if (t_ >= next_series_ - 1e-9 * config_.series_interval || t_ >= end - 1e-12)
            {
                double& slot = scheme_.phase_seconds()[scheme::measurement];
                const double t0 = omp_get_wtime();
                measure(t_, dt, report.solver, report.loads);
                // Whole rows reach the files every series interval (one write(2) each), so a
                // kill -9 loses at most the rows of one interval, whatever vtk_interval is.
                flush_series();
                slot += omp_get_wtime() - t0;
                next_series_ = next_output_time(next_series_, t_, config_.series_interval);
            }
            if (config_.vtk_interval > 0 &&
                (t_ >= next_vtk_ - 1e-9 * config_.vtk_interval || t_ >= end - 1e-12))
            {
                double& slot = scheme_.phase_seconds()[scheme::output];
                const double t0 = omp_get_wtime();
                write_frame(t_);
                write_forces();
                flush_series();
                slot += omp_get_wtime() - t0;
                next_vtk_ = next_output_time(next_vtk_, t_, config_.vtk_interval);
            }
            const auto now = std::chrono::steady_clock::now();
            const bool by_time = config_.checkpoint_interval > 0 &&
                                 t_ >= next_checkpoint_ - 1e-9 * config_.checkpoint_interval;
            const bool by_wall =
                config_.checkpoint_wall_interval > 0 &&
                std::chrono::duration<double>(now - last_checkpoint_wall_).count() >=
                    config_.checkpoint_wall_interval;
            const bool stopping = stop_signal() != 0;
            // Written after any step: the checkpoint holds the kept AMG hierarchy, so a restart
            // continues with the same bits.
            if (by_time || by_wall || stopping)
            {
                write_forces(); // forces.csv is current at every checkpoint, frames or not
                write_checkpoint();
                last_checkpoint_wall_ = now;
                if (config_.checkpoint_interval > 0)
                    next_checkpoint_ =
                        next_output_time(next_checkpoint_, t_, config_.checkpoint_interval);
            }
            if (stopping)
            {
                write_forces();
                flush_series();
                write_summary(steps_, t_, elapsed(wall_start), "stopped",
                              fmt::format("signal {}", stop_signal()));
                throw RunStopped(fmt::format(
                    "stopped by signal {} at step {}, t = {:.6g} s; checkpoint {}/checkpoints/"
                    "latest; continue with --restart {}/checkpoints/latest",
                    stop_signal(), steps_, t_, out_, out_));
            }
            progress(t_, steps_, wall_start, false);
        }
        progress(t_, steps_, wall_start, true);
        write_forces();
        flush_series();
        if (config_.checkpoint_interval > 0 || config_.checkpoint_wall_interval > 0)
            write_checkpoint(); // the end state, so a longer end_time can continue from it
        if (leaked_ > 0)
        {
            const std::string reason = fmt::format(
                "up to {} fluid particle(s) lay more than dp/2 inside {} (walls."
                "max_fluid_particles_leaked): water leaked through a wall; the loads and levels "
                "near it are not to be trusted",
                leaked_, leaked_wall_.empty() ? "a wall" : "wall '" + leaked_wall_ + "'");
            if (!options_.quiet)
                std::fprintf(stderr, "isph: warning: %s\n", reason.c_str());
            write_summary(steps_, t_, elapsed(wall_start), "completed_with_leaks", reason);
        }
        else
            write_summary(steps_, t_, elapsed(wall_start), "completed", "");
    }

private:
    static double elapsed(std::chrono::steady_clock::time_point start)
    {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }

    /// Checkpoint blobs of one field; vector fields are stored as their Dim doubles per particle.
    template <class T>
    static void put_field(io::Checkpoint& c, const std::string& name, const std::vector<T>& v)
    {
        if constexpr (std::is_same_v<T, Vec<Dim>>)
        {
            std::vector<double> flat(v.size() * Dim);
            for (size_t i = 0; i < v.size(); ++i)
                for (int d = 0; d < Dim; ++d)
                    flat[i * Dim + static_cast<size_t>(d)] = v[i][d];
            c.put(name, flat);
        }
        else
            c.put(name, v);
    }
    template <class T>
    static void get_field(const io::Checkpoint& c, const std::string& name, std::vector<T>& v)
    {
        if constexpr (std::is_same_v<T, Vec<Dim>>)
        {
            const auto flat = c.get<double>(name);
            v.resize(flat.size() / Dim);
            for (size_t i = 0; i < v.size(); ++i)
                for (int d = 0; d < Dim; ++d)
                    v[i][d] = flat[i * Dim + static_cast<size_t>(d)];
        }
        else
            v = c.get<T>(name);
    }

    /// Everything needed to continue bit-identically (docs/running.md). `with_preconditioner`
    /// false leaves out the kept AMG hierarchy (the abort's checkpoint of the last good step:
    /// the hierarchy is the failed step's).
    void write_checkpoint(bool with_preconditioner = true)
    {
        const auto& ps = setup_.ps;
        io::Checkpoint c;
        c.header.dimensions = Dim;
        c.header.step = steps_;
        c.header.time = t_;
        c.header.fluid = static_cast<std::uint64_t>(ps.n_fluid);
        c.header.wall = static_cast<std::uint64_t>(ps.n_wall);
        c.header.case_hash = io::restart_hash(config_);
        // The hashed text itself, so that a refused restart names the keys that differ.
        const std::string restart_case = io::restart_case_toml(config_);
        c.put("restart_case", std::vector<char>(restart_case.begin(), restart_case.end()));
        auto& mps = const_cast<particles::ParticleSet<Dim>&>(ps);
        int field = 0;
        mps.for_each_particle_field([&](auto& v)
                                    { put_field(c, "particle_" + std::to_string(field++), v); });
        field = 0;
        mps.for_each_wall_field([&](auto& v)
                                { put_field(c, "wall_" + std::to_string(field++), v); });
        std::vector<std::uint8_t> removed;
        for (const auto& b : scheme_.bodies())
            removed.push_back(b.removed ? 1 : 0);
        c.put("bodies_removed", removed);
        c.put("arrival", front_arrival_);
        // The gauges' arrival by depth (format 4): arrival, previous sample time and depth per
        // gauge, and the two flags (bit 0 history unknown, bit 1 missed).
        std::vector<double> depth_state;
        std::vector<std::uint8_t> depth_flags;
        for (const auto& a : depth_arrival_)
        {
            depth_state.insert(depth_state.end(),
                               {a.arrival_time, a.previous_time, a.previous_depth});
            depth_flags.push_back(
                static_cast<std::uint8_t>((a.history_unknown ? 1 : 0) | (a.missed ? 2 : 0)));
        }
        c.put("gauge_depth_state", depth_state);
        c.put("gauge_depth_flags", depth_flags);
        c.put("force_times", force_times_);
        std::vector<double> flat;
        for (const auto& row : force_values_)
            flat.insert(flat.end(), row.begin(), row.end());
        c.put("force_values", flat);
        c.put_value("force_row_size", force_values_.empty()
                                          ? std::uint64_t{0}
                                          : std::uint64_t{force_values_[0].size()});
        c.put("frame_times", frame_times_);
        c.put_value("correction_energy", correction_energy_total_);
        c.put("scalars",
              std::vector<double>{max_speed_, next_series_, next_vtk_, next_checkpoint_,
                                  previous_front_, previous_time_, final_front_, initial_mass_});
        c.put("counters",
              std::vector<std::int64_t>{static_cast<std::int64_t>(frame_), ppe_iterations_sum_,
                                        static_cast<std::int64_t>(ppe_iterations_max_),
                                        removed_total_, initial_fluid_, leaks_, collisions_total_,
                                        ppe_preconditioner_builds_, leaked_});
        c.put("csv_bytes",
              std::vector<std::int64_t>{series_->bytes_written(), gauges_->bytes_written(),
                                        probes_->bytes_written()});
        // The AMG hierarchy kept for the next step (format version 3): with it a checkpoint
        // can be written after any step and still restart to the same bits.
        const auto pre = with_preconditioner
                             ? scheme_.preconditioner_view()
                             : typename scheme::IsphScheme<Dim>::PreconditionerView{};
        if (pre.hierarchy)
        {
            const auto& h = *pre.hierarchy;
            c.put("amg_counters",
                  std::vector<std::int64_t>{pre.age, pre.fresh_iterations, pre.last_iterations,
                                            static_cast<std::int64_t>(h.levels() - 1)});
            c.put("amg_unknown_of_id", *pre.unknown_of_id);
            auto put_matrix = [&](const std::string& name, const linsolve::CsrMatrix& m)
            {
                c.put(name + "_shape", std::vector<std::int64_t>{m.rows, m.columns});
                c.put(name + "_offsets", m.offsets);
                c.put(name + "_cols", m.cols);
                c.put(name + "_values", m.values);
            };
            for (int k = 0; k + 1 < h.levels(); ++k)
            {
                put_matrix(fmt::format("amg_operator_{}", k + 1), h.coarse_operator(k + 1));
                put_matrix(fmt::format("amg_prolongator_{}", k), h.prolongator(k));
            }
        }
        io::make_directories(out_ + "/checkpoints");
        const std::string name = fmt::format("checkpoint_{:09d}.bin", steps_);
        c.write(out_ + "/checkpoints/" + name);
        // `latest` names the newest complete checkpoint (written after it, atomically).
        io::write_file_atomic(out_ + "/checkpoints/latest", name + "\n");
        prune_checkpoints(name);
    }

    /// Keep the newest output.checkpoint_keep checkpoints (by step), and always `current`.
    void prune_checkpoints(const std::string& current)
    {
        if (config_.checkpoint_keep <= 0)
            return;
        // checkpoint_<step>.bin, the step zero-padded to at least 9 digits (checkpoint_name).
        std::vector<std::pair<long long, std::string>> steps_and_names;
        std::error_code ec;
        const std::string prefix = "checkpoint_", suffix = ".bin";
        for (const auto& e : std::filesystem::directory_iterator(out_ + "/checkpoints", ec))
        {
            const std::string f = e.path().filename().string();
            if (f == current || f.size() <= prefix.size() + suffix.size() ||
                f.rfind(prefix, 0) != 0 || !f.ends_with(suffix))
                continue;
            const std::string digits =
                f.substr(prefix.size(), f.size() - prefix.size() - suffix.size());
            if (digits.find_first_not_of("0123456789") != std::string::npos)
                continue;
            steps_and_names.emplace_back(std::stoll(digits), f);
        }
        std::sort(steps_and_names.begin(), steps_and_names.end()); // oldest first
        const size_t keep = us(config_.checkpoint_keep) - 1;       // `current` is one of them
        for (size_t i = 0; i + keep < steps_and_names.size(); ++i)
            std::filesystem::remove(out_ + "/checkpoints/" + steps_and_names[i].second, ec);
    }

    /// Resume from a checkpoint file or from a checkpoints/latest pointer.
    void restore(const std::string& where)
    {
        std::string path = where;
        if (std::filesystem::is_directory(path))
            path += "/latest";
        if (std::filesystem::path(path).filename() == "latest")
        {
            std::ifstream in(path);
            std::string name;
            if (!(in >> name))
                throw InputError(path, 0, "", "cannot read the name of the latest checkpoint");
            path = (std::filesystem::path(path).parent_path() / name).string();
        }
        const auto c = io::Checkpoint::read(path);
        if (c.header.dimensions != static_cast<std::uint32_t>(Dim))
            throw InputError(
                path, 0, "",
                fmt::format("checkpoint is {}D, the case is {}D", c.header.dimensions, Dim));
        if (c.header.case_hash != io::restart_hash(config_))
        {
            std::string keys;
            if (c.has("restart_case"))
            {
                const auto text = c.get<char>("restart_case");
                const auto diff = io::differing_keys(std::string(text.begin(), text.end()),
                                                     io::restart_case_toml(config_));
                for (size_t k = 0; k < diff.size() && k < 12; ++k)
                    keys += "\n  " + diff[k];
                if (diff.size() > 12)
                    keys += fmt::format("\n  ... and {} more", diff.size() - 12);
            }
            throw InputError(
                path, 0, "",
                "the case differs from the one that wrote this checkpoint (restart hash " +
                    io::restart_hash(config_) + " against " + c.header.case_hash +
                    "); only case.end_time, output.vtk_interval, output.write_markers, "
                    "output.checkpoint_*, time.dt, time.cfl, time.max_dt, time.min_dt, "
                    "ppe.max_iterations, ppe.amg_reuse_steps, ppe.amg_reuse_slack and checks.* "
                    "may change on a restart (docs/running.md)" +
                    (keys.empty() ? std::string()
                                  : "; keys that differ (checkpoint -> case):" + keys));
        }
        // An end time equal to the checkpoint's (a finished run continued) has nothing to do.
        if (!(config_.end_time >= c.header.time))
            throw InputError(config_.end_time_source.file, config_.end_time_source.line,
                             "case.end_time",
                             fmt::format("end_time = {:.9g} s is before the checkpoint's time "
                                         "t = {:.9g} s ({}); give a later end time to continue",
                                         config_.end_time, c.header.time, path));
        auto& ps = setup_.ps;
        ps.resize(static_cast<Index>(c.header.fluid), static_cast<Index>(c.header.wall));
        int field = 0;
        ps.for_each_particle_field([&](auto& v)
                                   { get_field(c, "particle_" + std::to_string(field++), v); });
        field = 0;
        ps.for_each_wall_field([&](auto& v)
                               { get_field(c, "wall_" + std::to_string(field++), v); });
        const auto removed = c.get<std::uint8_t>("bodies_removed");
        for (size_t b = 0; b < removed.size() && b < setup_.bodies.size(); ++b)
        {
            scheme_.bodies()[b].removed = removed[b] != 0;
            setup_.bodies[b].removed = removed[b] != 0;
        }
        front_arrival_ = c.get<Real>("arrival");
        if (front_arrival_.size() != config_.gauges.size())
            throw InputError(path, 0, "", "the checkpoint's gauge arrivals are malformed");
        depth_arrival_.assign(config_.gauges.size(), measure::DepthArrival{});
        if (c.has("gauge_depth_state"))
        {
            const auto state = c.get<double>("gauge_depth_state");
            const auto flags = c.get<std::uint8_t>("gauge_depth_flags");
            if (state.size() != 3 * depth_arrival_.size() || flags.size() != depth_arrival_.size())
                throw InputError(path, 0, "", "the checkpoint's gauge depth state is malformed");
            for (size_t g = 0; g < depth_arrival_.size(); ++g)
            {
                auto& a = depth_arrival_[g];
                a.arrival_time = state[3 * g];
                a.previous_time = state[3 * g + 1];
                a.previous_depth = state[3 * g + 2];
                a.history_unknown = (flags[g] & 1) != 0;
                a.missed = (flags[g] & 2) != 0;
            }
        }
        else // format 2 and 3: the samples before the checkpoint are unknown
            for (auto& a : depth_arrival_)
                a.history_unknown = true;
        force_times_ = c.get<double>("force_times");
        const auto flat = c.get<double>("force_values");
        const auto row = static_cast<size_t>(c.get_value<std::uint64_t>("force_row_size"));
        // Rows of format 2 and 3 lack the collision and guard parts: they read as NaN.
        const size_t bodies = measured_bodies(), per_body = force_values_per_body();
        const size_t old_per_body = static_cast<size_t>(3 * Dim + 1);
        if (row != 0 && row != bodies * per_body && row != bodies * old_per_body)
            throw InputError(path, 0, "", "the checkpoint's force history is malformed");
        force_values_.clear();
        for (size_t r = 0; row > 0 && r < force_times_.size(); ++r)
        {
            const auto begin = flat.begin() + static_cast<std::ptrdiff_t>(r * row);
            if (row == bodies * per_body)
            {
                force_values_.emplace_back(begin, begin + static_cast<std::ptrdiff_t>(row));
                continue;
            }
            std::vector<double> values;
            for (size_t b = 0; b < bodies; ++b)
            {
                const auto part = begin + static_cast<std::ptrdiff_t>(b * old_per_body);
                values.insert(values.end(), part, part + static_cast<std::ptrdiff_t>(old_per_body));
                values.insert(values.end(), per_body - old_per_body, nan_value);
            }
            force_values_.push_back(std::move(values));
        }
        frame_times_ = c.get<double>("frame_times");
        correction_energy_total_ =
            c.has("correction_energy") ? c.get_value<double>("correction_energy") : 0.0;
        const auto sc = c.get<double>("scalars");
        max_speed_ = sc[0];
        next_series_ = sc[1];
        next_vtk_ = sc[2];
        next_checkpoint_ = sc[3];
        previous_front_ = sc[4];
        previous_time_ = sc[5];
        final_front_ = sc[6];
        initial_mass_ = sc[7];
        const auto ct = c.get<std::int64_t>("counters");
        frame_ = static_cast<int>(ct[0]);
        ppe_iterations_sum_ = ct[1];
        ppe_iterations_max_ = static_cast<int>(ct[2]);
        removed_total_ = ct[3];
        initial_fluid_ = ct[4];
        leaks_ = ct[5];
        collisions_total_ = ct.size() > 6 ? ct[6] : 0; // checkpoints before the collision step
        // Checkpoints before AMG reuse built the preconditioner at every step.
        ppe_preconditioner_builds_ =
            ct.size() > 7 ? ct[7] : static_cast<std::int64_t>(c.header.step);
        leaked_ = ct.size() > 8 ? ct[8] : 0; // checkpoints before the leak count
        t_ = c.header.time;
        steps_ = c.header.step;
        first_time_ = t_;
        first_step_ = steps_;
        const auto bytes = c.get<std::int64_t>("csv_bytes");
        open_series(&bytes);
        // A kept AMG hierarchy, if the checkpoint has one (version 3 written before a step
        // that reuses it; version 2 files were written only before a fresh build).
        typename scheme::IsphScheme<Dim>::PreconditionerState pre;
        if (c.has("amg_counters"))
        {
            const auto counters = c.get<std::int64_t>("amg_counters");
            if (counters.size() != 4 || counters[3] < 1 || counters[3] > 64)
                throw InputError(path, 0, "", "the checkpoint's AMG hierarchy is malformed");
            pre.age = static_cast<int>(counters[0]);
            pre.fresh_iterations = static_cast<int>(counters[1]);
            pre.last_iterations = static_cast<int>(counters[2]);
            pre.unknown_of_id = c.get<Index>("amg_unknown_of_id");
            auto get_matrix = [&](const std::string& name)
            {
                linsolve::CsrMatrix m;
                const auto shape = c.get<std::int64_t>(name + "_shape");
                if (shape.size() != 2)
                    throw InputError(path, 0, "",
                                     "the checkpoint's AMG matrix " + name + " is malformed");
                m.rows = shape[0];
                m.columns = shape[1];
                m.offsets = c.get<Index>(name + "_offsets");
                const auto cols = c.get<linsolve::ColumnIndex>(name + "_cols");
                const auto values = c.get<Real>(name + "_values");
                m.cols.assign(cols.begin(), cols.end());
                m.values.assign(values.begin(), values.end());
                return m;
            };
            linsolve::AmgState h;
            for (std::int64_t k = 0; k < counters[3]; ++k)
            {
                h.coarse_operators.push_back(get_matrix(fmt::format("amg_operator_{}", k + 1)));
                h.prolongators.push_back(get_matrix(fmt::format("amg_prolongator_{}", k)));
            }
            pre.hierarchy = std::move(h);
            try
            {
                scheme_.restore_preconditioner_state(std::move(pre));
            }
            catch (const InputError& e)
            {
                throw InputError(path, 0, "", e.what());
            }
        }
        else
            scheme_.restore_preconditioner_state({});
        // The .pvd lists the frames written before the checkpoint; later ones are rewritten.
        pvd_ = std::make_unique<io::PvdSeries>(out_ + "/particles.pvd");
        for (int f = 0; f < frame_ && f < static_cast<int>(frame_times_.size()); ++f)
            pvd_->add(frame_times_[static_cast<size_t>(f)],
                      fmt::format("vtk/particles_{:06d}.vtu", f));
        if (!options_.quiet)
            std::fprintf(stderr, "isph: restarting from %s (step %ld, t = %.6g s)\n", path.c_str(),
                         static_cast<long>(steps_), t_);
    }

    void open_series(const std::vector<std::int64_t>* resume)
    {
        auto at = [&](size_t k) { return resume ? static_cast<long>((*resume)[k]) : -1L; };
        const std::string per = Dim == 2 ? " (2D: per metre of width)" : "";
        series_ = std::make_unique<io::CsvWriter>(
            out_ + "/series.csv",
            std::vector<std::string>{
                "isph series: one row per series_interval" + per,
                "front_x_m: leading edge of the water connected to the bulk",
                fmt::format("potential_energy_J: -sum m g.(x - x_datum), datum z = {:.9g} m (the "
                            "lowest wall surface)",
                            setup_.datum_z),
                "correction_energy_J: change of kinetic + potential energy made since the start "
                "by the wall guard, collision and shifting steps (<= 0: they only remove "
                "energy)"},
            std::vector<std::string>{"time_s", "dt_s", "ppe_iterations", "ppe_residual",
                                     "kinetic_energy_J", "fluid_volume_m3", "max_speed_m_s",
                                     "front_x_m", "free_surface_particles", "fluid_particles",
                                     "potential_energy_J", "correction_energy_J"},
            at(0));
        std::vector<std::string> gauge_cols{"time_s"};
        for (const auto& g : config_.gauges)
            gauge_cols.push_back(g.name + "_level_m");
        gauges_ = std::make_unique<io::CsvWriter>(
            out_ + "/gauges.csv",
            std::vector<std::string>{"free-surface elevation z at each gauge (m); nan = dry"},
            gauge_cols, at(1));
        std::vector<std::string> probe_cols{"time_s"};
        for (const auto& p : config_.probes)
            probe_cols.push_back(p.name + "_Pa");
        probes_ = std::make_unique<io::CsvWriter>(
            out_ + "/probes.csv",
            std::vector<std::string>{
                "gauge pressure (Pa, atmosphere = 0): a point probe's Shepard average over fluid "
                "and wall particles, nan = dry (fluid support below 0.25); a wall probe's "
                "pressure on the wall's surface (docs/theory.md, \"Fluid force on a body\"), "
                "nan = dry"},
            probe_cols, at(2));
        if (!resume)
        {
            front_arrival_.assign(config_.gauges.size(), nan_value);
            depth_arrival_.assign(config_.gauges.size(), measure::DepthArrival{});
        }
    }

    void flush_series()
    {
        series_->flush();
        gauges_->flush();
        probes_->flush();
    }

    void measure(Real t, Real dt, const linsolve::SolverReport& solver,
                 const std::vector<bodies::BodyLoad<Dim>>& loads)
    {
        auto& ps = setup_.ps;
        measure_grid_.bin(std::span<const Vec<Dim>>(ps.position.data(), us(ps.size())));
        Real ke = 0, pe = 0, volume = 0, vmax = 0;
        Index surface = 0;
        const Vec<Dim> g = gravity_of<Dim>(config_);
        Vec<Dim> datum = Vec<Dim>::Zero();
        datum[Dim - 1] = setup_.datum_z;
        for (Index i = 0; i < ps.n_fluid; ++i)
        {
            ke += 0.5 * ps.mass[us(i)] * ps.velocity[us(i)].squaredNorm();
            pe -= ps.mass[us(i)] * g.dot(ps.position[us(i)] - datum);
            volume += ps.mass[us(i)] / ps.density[us(i)];
            vmax = std::max(vmax, ps.velocity[us(i)].norm());
            surface += ps.free_surface[us(i)];
        }
        const Real min_depth =
            config_.front_min_depth > 0 ? config_.front_min_depth : 2.0 * config_.spacing;
        const Real front =
            measure::front_position<Dim>(ps, config_.spacing, min_depth, setup_.front_origin_x);
        series_->row({t, dt, static_cast<double>(solver.iterations), solver.final_residual, ke,
                      volume, vmax, front, static_cast<double>(surface),
                      static_cast<double>(ps.n_fluid), pe, correction_energy_total_});
        final_front_ = front;
        // Gauges: level; arrival by the water depth on the gauge's line (level above the bed)
        // and arrival of the front at the gauge's x (both interpolated between samples).
        std::vector<double> gauge_row{t};
        update_gauge_beds();
        for (size_t g = 0; g < config_.gauges.size(); ++g)
        {
            const auto& spec = config_.gauges[g];
            const Real level = measure::gauge_level<Dim>(
                ps, measure_grid_, scheme_.kernel(), spec.x, spec.y, setup_.domain_lo[Dim - 1],
                setup_.domain_hi[Dim - 1], config_.spacing);
            gauge_row.push_back(level);
            depth_arrival_[g].sample(t, measure::gauge_depth(level, gauge_bed_[g]),
                                     spec.arrival_depth);
            if (std::isnan(front_arrival_[g]) && !std::isnan(front) && front >= spec.x)
            {
                Real ta = t;
                if (!std::isnan(previous_front_) && front > previous_front_ &&
                    previous_front_ < spec.x)
                    ta = previous_time_ + (t - previous_time_) * (spec.x - previous_front_) /
                                              (front - previous_front_);
                front_arrival_[g] = ta - config_.start_time;
            }
        }
        gauges_->row(gauge_row);
        previous_front_ = front;
        previous_time_ = t;
        std::vector<double> probe_row{t};
        typename scheme::IsphScheme<Dim>::SurfaceScratch scratch;
        for (size_t k = 0; k < config_.probes.size(); ++k)
        {
            const auto& p = config_.probes[k];
            if (const auto& sensor = setup_.wall_probes[k])
            {
                // A sensor on a wall: the pressure at its surface point, as the surface force
                // method reads it; nan when dry. Before the first step no pressure exists yet.
                if (!(dt > 0))
                {
                    probe_row.push_back(0.0);
                    continue;
                }
                const auto value =
                    scheme_.surface_pressure(ps, measure_grid_, sensor->point, sensor->normal,
                                             scheme_.bodies()[sensor->wall], dt, scratch);
                probe_row.push_back(value ? *value : nan_value);
                continue;
            }
            Vec<Dim> x;
            for (int d = 0; d < Dim; ++d)
                x[d] = p.position[static_cast<size_t>(d)];
            probe_row.push_back(
                measure::probe_pressure<Dim>(ps, measure_grid_, scheme_.kernel(), x, 0.25));
        }
        probes_->row(probe_row);
        // Body loads (in memory; forces.csv is rewritten with raw and filtered columns).
        force_times_.push_back(t);
        std::vector<double> values;
        for (size_t b = 0; b < setup_.bodies.size(); ++b)
        {
            if (!setup_.bodies[b].measure_force)
                continue;
            const bodies::BodyLoad<Dim> load =
                b < loads.size() ? loads[b] : bodies::BodyLoad<Dim>{};
            const Vec<Dim> f = load.force();
            for (int d = 0; d < Dim; ++d)
                values.push_back(f[d]);
            values.push_back(load.moment_y());
            for (int d = 0; d < Dim; ++d)
                values.push_back(load.pressure_force[d]);
            for (int d = 0; d < Dim; ++d)
                values.push_back(load.viscous_force[d]);
            for (int d = 0; d < Dim; ++d)
                values.push_back(load.collision_force[d]);
            for (int d = 0; d < Dim; ++d)
                values.push_back(load.guard_force[d]);
        }
        force_values_.push_back(values);
        const auto pen = count_particles_inside_walls<Dim>(setup_, ps, 0.5 * config_.spacing);
        leaks_ = std::max<std::int64_t>(leaks_, pen.inside);
        if (pen.leaked > leaked_)
        {
            if (leaked_ == 0 && !options_.quiet)
                std::fprintf(stderr,
                             "\nisph: warning: at t = %.6g s, %ld fluid particle(s) lie more "
                             "than dp/2 inside wall '%s': the water leaks through a wall (too "
                             "thin, or too few wall_layers for the flow); the run goes on and "
                             "summary.json's status says so\n",
                             t, pen.leaked,
                             setup_.bodies[static_cast<size_t>(pen.worst_wall)].name.c_str());
            leaked_ = pen.leaked;
            leaked_wall_ = setup_.bodies[static_cast<size_t>(pen.worst_wall)].name;
        }
    }

    /// The bed under each gauge (bed_elevation), found again when a wall has been removed.
    void update_gauge_beds()
    {
        std::vector<std::uint8_t> removed;
        for (const auto& b : setup_.bodies)
            removed.push_back(b.removed ? 1 : 0);
        if (gauge_bed_.size() == config_.gauges.size() && removed == gauge_bed_removed_)
            return;
        gauge_bed_.clear();
        for (const auto& g : config_.gauges)
            gauge_bed_.push_back(
                bed_elevation<Dim>(setup_, config_, g.x, g.y, 1e-9 * config_.spacing));
        gauge_bed_removed_ = std::move(removed);
    }

    /// s from start_time of gauge g's arrival by depth; NaN: not (or not known to have) arrived.
    Real depth_arrival_time(size_t g) const
    {
        return depth_arrival_[g].arrival_time - config_.start_time;
    }

    size_t measured_bodies() const
    {
        size_t n = 0;
        for (const auto& b : setup_.bodies)
            n += b.measure_force ? 1 : 0;
        return n;
    }
    /// A row of force_values_ holds per measured body: the total force and moment, then the
    /// pressure, viscous, collision and guard forces.
    static constexpr size_t force_values_per_body() { return static_cast<size_t>(5 * Dim + 1); }

    /// forces.csv: time_s, then per measured body the raw total components and moment, the
    /// low-pass filtered ones, and the pressure / viscous split; after every body's columns,
    /// per body the collision / guard split. Rewritten atomically.
    void write_forces()
    {
        std::vector<std::string> comp_names = Dim == 2 ? std::vector<std::string>{"fx", "fz"}
                                                       : std::vector<std::string>{"fx", "fy", "fz"};
        const std::string fu = Dim == 2 ? "N_per_m" : "N";
        const std::string mu = Dim == 2 ? "Nm_per_m" : "Nm";
        const std::string lp = fmt::format("lp{:g}", config_.filter_cutoff_hz);
        std::vector<std::string> header{"time_s"};
        std::vector<std::string> bodies;
        for (const auto& b : setup_.bodies)
            if (b.measure_force)
                bodies.push_back(b.name);
        if (bodies.empty())
            return;
        const size_t per_body = force_values_per_body();
        for (const auto& name : bodies)
        {
            for (const auto& c : comp_names)
                header.push_back(name + "_" + c + "_" + fu);
            header.push_back(name + "_my_" + mu);
            for (const auto& c : comp_names)
                header.push_back(name + "_" + c + "_" + lp + "_" + fu);
            header.push_back(name + "_my_" + lp + "_" + mu);
            for (const auto& c : comp_names)
                header.push_back(name + "_" + c + "_pressure_" + fu);
            for (const auto& c : comp_names)
                header.push_back(name + "_" + c + "_viscous_" + fu);
        }
        for (const auto& name : bodies)
        {
            for (const auto& c : comp_names)
                header.push_back(name + "_" + c + "_collision_" + fu);
            for (const auto& c : comp_names)
                header.push_back(name + "_" + c + "_guard_" + fu);
        }
        const size_t n = force_times_.size();
        // Filtered columns: resample onto the uniform series grid, filter forward and
        // backward (zero phase), interpolate back to the row times.
        std::vector<std::vector<Real>> filtered(bodies.size() * static_cast<size_t>(Dim + 1),
                                                std::vector<Real>(n, nan_value));
        const Real fs = 1.0 / config_.series_interval;
        const bool can_filter = n >= 8 && config_.filter_cutoff_hz < 0.5 * fs;
        if (can_filter)
        {
            const auto filter = measure::design_butterworth_lowpass(config_.filter_order,
                                                                    config_.filter_cutoff_hz, fs);
            for (size_t b = 0; b < bodies.size(); ++b)
                for (size_t c = 0; c < static_cast<size_t>(Dim + 1); ++c)
                {
                    std::vector<Real> raw(n);
                    for (size_t r = 0; r < n; ++r)
                        raw[r] = force_values_[r][b * per_body + c];
                    // Row times are strictly increasing; resample uniformly from the first.
                    const auto uniform = measure::resample_uniform(
                        force_times_, raw, force_times_.front(), config_.series_interval);
                    const auto smooth = measure::filtfilt(filter, uniform);
                    for (size_t r = 0; r < n; ++r)
                    {
                        const Real u =
                            (force_times_[r] - force_times_.front()) / config_.series_interval;
                        const size_t k = std::min(static_cast<size_t>(std::floor(u)),
                                                  smooth.empty() ? 0 : smooth.size() - 1);
                        const Real frac = u - static_cast<Real>(k);
                        filtered[b * static_cast<size_t>(Dim + 1) + c][r] =
                            (k + 1 < smooth.size()) ? smooth[k] * (1 - frac) + smooth[k + 1] * frac
                                                    : smooth[k];
                    }
                }
        }
        std::string text = fmt::format(
            "# fluid force on each body with measure_force = true{}\n"
            "# raw: pressure + viscous + collision + guard; pressure: {}; viscous: minus the wall "
            "terms that act on the fluid; collision: the fluid-wall collision impulses over dt; "
            "guard: the momentum the wall guard takes from fluid particles held off the wall, "
            "over dt; my: moment about the y axis through the body's moment_point, r_z F_x - r_x "
            "F_z\n"
            "# {}: zero-phase Butterworth low-pass, cut-off {:g} Hz, order {} applied forward "
            "and backward (effective order {}), on the series resampled at {:g} Hz\n",
            Dim == 2 ? " (2D: per metre of width)" : "",
            config_.force_method == "surface"
                ? "-sum p n A over the wall's surface, p interpolated there (force_method = "
                  "surface)"
                : "the fluid-wall pair terms (force_method = pairs)",
            lp, config_.filter_cutoff_hz, config_.filter_order, 2 * config_.filter_order, fs);
        for (size_t c = 0; c < header.size(); ++c)
            text += (c ? "," : "") + header[c];
        text += "\n";
        for (size_t r = 0; r < n; ++r)
        {
            text += io::format_number(force_times_[r]);
            for (size_t b = 0; b < bodies.size(); ++b)
            {
                const double* v = force_values_[r].data() + b * per_body;
                for (int c = 0; c <= Dim; ++c)
                    append_field(text, v[c]);
                for (int c = 0; c <= Dim; ++c)
                    append_field(
                        text,
                        filtered[b * static_cast<size_t>(Dim + 1) + static_cast<size_t>(c)][r]);
                for (int c = 0; c < 2 * Dim; ++c)
                    append_field(text, v[Dim + 1 + c]);
            }
            for (size_t b = 0; b < bodies.size(); ++b)
            {
                const double* v = force_values_[r].data() + b * per_body;
                for (int c = 0; c < 2 * Dim; ++c)
                    append_field(text, v[3 * Dim + 1 + c]);
            }
            text += "\n";
        }
        io::write_file_atomic(out_ + "/forces.csv", text);
        // Peaks for summary.json.
        peaks_ = nlohmann::json::object();
        for (size_t b = 0; b < bodies.size(); ++b)
        {
            nlohmann::json body;
            for (size_t c = 0; c <= static_cast<size_t>(Dim); ++c)
            {
                const std::string name = c < static_cast<size_t>(Dim) ? comp_names[c] : "my";
                const std::string unit = c < static_cast<size_t>(Dim) ? fu : mu;
                Real best_raw = 0, t_raw = nan_value, best_f = 0, t_f = nan_value;
                for (size_t r = 0; r < n; ++r)
                {
                    const Real v = force_values_[r][b * per_body + c];
                    if (std::abs(v) > std::abs(best_raw))
                    {
                        best_raw = v;
                        t_raw = force_times_[r];
                    }
                    const Real fv = filtered[b * static_cast<size_t>(Dim + 1) + c][r];
                    if (!std::isnan(fv) && std::abs(fv) > std::abs(best_f))
                    {
                        best_f = fv;
                        t_f = force_times_[r];
                    }
                }
                body[name + "_peak_" + unit] = best_raw;
                body[name + "_peak_time_s"] = t_raw;
                body[name + "_" + lp + "_peak_" + unit] = best_f;
                body[name + "_" + lp + "_peak_time_s"] = t_f;
            }
            peaks_[bodies[b]] = body;
        }
    }

    /// The particles as a .vtu; `offending` (one flag per particle) adds the field that marks
    /// the particles a failed check names (abort_<step>.vtu).
    void write_particles_vtu(const std::string& path, const std::vector<std::uint8_t>* offending)
    {
        const auto& ps = setup_.ps;
        const size_t n = us(ps.size());
        std::vector<double> points(3 * n, 0.0);
        io::VtkField vel{"velocity_m_s", 3, {}, {}, {}}, normal{"wall_normal", 3, {}, {}, {}};
        io::VtkField pressure{"pressure_Pa", 1, {}, {}, {}},
            density{"density_kg_m3", 1, {}, {}, {}};
        io::VtkField kind{"kind", 1, {}, {}, {}}, surface{"free_surface", 1, {}, {}, {}};
        io::VtkField id{"id", 1, {}, {}, {}};
        vel.float64.resize(3 * n, 0.0);
        normal.float64.resize(3 * n, 0.0);
        for (size_t i = 0; i < n; ++i)
        {
            // 2D [x, z] is written as (x, 0, z) so that 2D and 3D results line up.
            const auto& x = ps.position[i];
            const auto& v = ps.velocity[i];
            points[3 * i] = x[0];
            points[3 * i + 2] = x[Dim - 1];
            vel.float64[3 * i] = v[0];
            vel.float64[3 * i + 2] = v[Dim - 1];
            if constexpr (Dim == 3)
            {
                points[3 * i + 1] = x[1];
                vel.float64[3 * i + 1] = v[1];
            }
            if (static_cast<Index>(i) >= ps.n_fluid)
            {
                const auto& nn = ps.wall_normal[i - us(ps.n_fluid)];
                normal.float64[3 * i] = nn[0];
                normal.float64[3 * i + 2] = nn[Dim - 1];
                if constexpr (Dim == 3)
                    normal.float64[3 * i + 1] = nn[1];
            }
            pressure.float64.push_back(ps.pressure[i]);
            density.float64.push_back(ps.density[i]);
            kind.uint8.push_back(ps.kind[i]);
            surface.uint8.push_back(ps.free_surface[i]);
            id.int32.push_back(static_cast<std::int32_t>(ps.id[i]));
        }
        std::vector<io::VtkField> fields;
        for (auto* f : {&vel, &pressure, &density, &kind, &surface, &normal, &id})
            fields.push_back(std::move(*f));
        if (offending)
            fields.push_back(io::VtkField{"offending", 1, {}, {}, *offending});
        io::write_vtu(path, points, fields);
    }

    void write_frame(Real t)
    {
        const auto& ps = setup_.ps;
        io::make_directories(out_ + "/vtk");
        const std::string file = fmt::format("vtk/particles_{:06d}.vtu", frame_);
        write_particles_vtu(out_ + "/" + file, nullptr);
        if (!pvd_)
            pvd_ = std::make_unique<io::PvdSeries>(out_ + "/particles.pvd");
        pvd_->add(t, file);
        if (frame_times_.size() <= static_cast<size_t>(frame_))
            frame_times_.resize(static_cast<size_t>(frame_) + 1);
        frame_times_[static_cast<size_t>(frame_)] = t;
        if (config_.write_markers)
        {
            std::vector<double> mpoints(3 * us(ps.n_wall), 0.0);
            io::VtkField mv{"marker_velocity_m_s", 3, {}, {}, {}};
            io::VtkField mp{"marker_pressure_Pa", 1, {}, {}, {}};
            io::VtkField ms{"marker_support", 1, {}, {}, {}};
            mv.float64.resize(3 * us(ps.n_wall), 0.0);
            for (size_t k = 0; k < us(ps.n_wall); ++k)
            {
                mpoints[3 * k] = ps.marker[k][0];
                mpoints[3 * k + 2] = ps.marker[k][Dim - 1];
                mv.float64[3 * k] = ps.marker_velocity[k][0];
                mv.float64[3 * k + 2] = ps.marker_velocity[k][Dim - 1];
                if constexpr (Dim == 3)
                {
                    mpoints[3 * k + 1] = ps.marker[k][1];
                    mv.float64[3 * k + 1] = ps.marker_velocity[k][1];
                }
                mp.float64.push_back(ps.marker_pressure[k]);
                ms.float64.push_back(ps.marker_support[k]);
            }
            const std::string mfile = fmt::format("vtk/markers_{:06d}.vtu", frame_);
            io::write_vtu(out_ + "/" + mfile, mpoints, {mv, mp, ms});
            if (!markers_pvd_)
                markers_pvd_ = std::make_unique<io::PvdSeries>(out_ + "/markers.pvd");
            markers_pvd_->add(t, mfile);
        }
        ++frame_;
    }

    /// Every-step checks (docs/running.md): NaN / Inf, escaped particles, speed and density
    /// out of range. On failure: abort_<step>.vtu with the offending particles flagged, a
    /// checkpoint of the last good step, and a diagnosis.
    void check_state(long step, Real t, const scheme::StepReport<Dim>& report)
    {
        const auto& ps = setup_.ps;
        std::vector<std::uint8_t> flag;
        const auto flag_where = [&](auto&& bad)
        {
            Index count = 0, first = -1;
            for (Index i = 0; i < ps.n_fluid; ++i)
                if (bad(us(i)))
                {
                    if (flag.empty())
                        flag.assign(us(ps.size()), 0);
                    flag[us(i)] = 1;
                    if (first < 0)
                        first = i;
                    ++count;
                }
            return std::pair{count, first};
        };
        const auto [n_nan, nan_first] = flag_where(
            [&](size_t i)
            {
                return !ps.position[i].allFinite() || !ps.velocity[i].allFinite() ||
                       !std::isfinite(ps.pressure[i]) || !std::isfinite(ps.density[i]);
            });
        if (n_nan > 0)
            abort_run(step, t, "non_finite",
                      fmt::format("{} particle(s) have a non-finite position, velocity, "
                                  "pressure or density (first: id {} at {}); likely cause: dt "
                                  "too large for the CFL condition or a PPE solved to a poor "
                                  "residual",
                                  n_nan, ps.id[us(nan_first)],
                                  vec_string(ps.position[us(nan_first)])),
                      &flag);
        if (removed_total_ > 0.01 * static_cast<double>(initial_fluid_))
            abort_run(step, t, "particles_escaped",
                      fmt::format("{} fluid particles ({:.2f} % of {}) have left the domain "
                                  "[{}] .. [{}]; likely cause: leaking walls or a blow-up",
                                  removed_total_, 100.0 * removed_total_ / initial_fluid_,
                                  initial_fluid_, vec_string(setup_.domain_lo),
                                  vec_string(setup_.domain_hi)));
        const Real speed_limit = max_speed_limit();
        const auto [n_fast, fast_first] =
            flag_where([&](size_t i) { return ps.velocity[i].norm() > speed_limit; });
        if (n_fast > 0)
            abort_run(step, t, "speed_out_of_range",
                      fmt::format("{} particle(s) faster than checks.max_speed = {:.3g} m/s "
                                  "(first: id {} at {}, {:.3g} m/s); likely cause: a pressure "
                                  "spike from a time step too large (time.cfl, time.max_dt) or "
                                  "a spacing too coarse for the geometry",
                                  n_fast, speed_limit, ps.id[us(fast_first)],
                                  vec_string(ps.position[us(fast_first)]),
                                  ps.velocity[us(fast_first)].norm()),
                      &flag);
        const Real rho_limit = config_.max_density_ratio * config_.density;
        const auto [n_dense, dense_first] =
            flag_where([&](size_t i) { return ps.density[i] > rho_limit; });
        if (n_dense > 0)
            abort_run(step, t, "density_out_of_range",
                      fmt::format("{} particle(s) denser than checks.max_density_ratio = {:g} "
                                  "times rho_0 (first: id {} at {}, rho / rho_0 = {:.3g}); likely "
                                  "cause: particles compressed against a wall (too few wall "
                                  "layers, or dt too large for the CFL condition)",
                                  n_dense, config_.max_density_ratio, ps.id[us(dense_first)],
                                  vec_string(ps.position[us(dense_first)]),
                                  ps.density[us(dense_first)] / config_.density),
                      &flag);
        (void)report;
    }

    /// checks.max_speed, or automatic: 20 sqrt(g H) with H the initial fluid height, ten times
    /// the dam-break front speed 2 sqrt(g H) (Ritter), or ten times the initial fluid's largest
    /// speed if that is more, so only a blow-up trips it.
    Real max_speed_limit() const
    {
        if (config_.max_speed > 0)
            return config_.max_speed;
        Real g = 0;
        for (int d = 0; d < Dim; ++d)
            g += config_.gravity[us(d)] * config_.gravity[us(d)];
        const Real height = std::max(setup_.fluid_z_max - setup_.fluid_z_min, config_.spacing);
        return std::max(20.0 * std::sqrt(std::max(std::sqrt(g), Real(1)) * height),
                        10.0 * initial_speed_);
    }

    static std::string vec_string(const Vec<Dim>& v)
    {
        std::string s;
        for (int d = 0; d < Dim; ++d)
            s += fmt::format("{}{:.4g}", d ? ", " : "", v[d]);
        return s;
    }

    [[noreturn]] void abort_run(long step, Real t, const std::string& check,
                                const std::string& diagnosis,
                                const std::vector<std::uint8_t>* offending = nullptr)
    {
        // Keep what was written; dump the state that failed for inspection in ParaView (with
        // the offending particles flagged), then a checkpoint of the last good step.
        std::string kept = fmt::format("state written to {}/abort_{}.vtu", out_, step);
        try
        {
            write_forces();
            flush_series();
            std::vector<std::uint8_t> none;
            if (!offending)
                none.assign(us(setup_.ps.size()), 0);
            write_particles_vtu(out_ + fmt::format("/abort_{}.vtu", step),
                                offending ? offending : &none);
        }
        catch (const std::exception& e)
        {
            kept = fmt::format("abort_{}.vtu not written: {}", step, e.what());
        }
        try
        {
            if (last_good_.valid)
            {
                swap_last_good();
                write_checkpoint(false);
                swap_last_good();
                kept += fmt::format("; checkpoint of the last good step {} (t = {:.6g} s): "
                                    "--restart {}/checkpoints/latest",
                                    last_good_.steps, last_good_.t, out_);
            }
        }
        catch (const std::exception& e)
        {
            kept += fmt::format("; no checkpoint of the last good step: {}", e.what());
        }
        // The folder's summary says the run aborted, and why (not a finished run's summary).
        try
        {
            write_summary(
                step, t, elapsed(wall_start_), "aborted",
                fmt::format("{}: at step {}, t = {:.6g} s: {}", check, step, t, diagnosis));
        }
        catch (const std::exception& e)
        {
            kept += fmt::format("; summary.json not written: {}", e.what());
        }
        throw RunAborted(
            check, fmt::format("at step {}, t = {:.6g} s: {} ({})", step, t, diagnosis, kept));
    }

    /// The state at the start of the current step: what an abort checkpoints, so a restart with
    /// a smaller step (time.cfl, time.max_dt are safe to change) continues from before the
    /// failure. Copied every step into buffers that keep their capacity (no allocation).
    struct LastGood
    {
        bool valid = false;
        particles::ParticleSet<Dim> ps;
        Real t = 0, max_speed = 0;
        long steps = 0;
        std::int64_t removed_total = 0, ppe_iterations_sum = 0;
        int ppe_iterations_max = 0;
        std::vector<bool> bodies_removed;
    };

    void save_last_good()
    {
        last_good_.ps = setup_.ps;
        last_good_.t = t_;
        last_good_.max_speed = max_speed_;
        last_good_.steps = steps_;
        last_good_.removed_total = removed_total_;
        last_good_.ppe_iterations_sum = ppe_iterations_sum_;
        last_good_.ppe_iterations_max = ppe_iterations_max_;
        last_good_.bodies_removed.resize(setup_.bodies.size());
        for (size_t b = 0; b < setup_.bodies.size(); ++b)
            last_good_.bodies_removed[b] = scheme_.bodies()[b].removed;
        last_good_.valid = true;
    }

    /// Exchange the current state with the last good one (twice restores it).
    void swap_last_good()
    {
        using std::swap;
        swap(setup_.ps, last_good_.ps);
        swap(t_, last_good_.t);
        swap(max_speed_, last_good_.max_speed);
        swap(steps_, last_good_.steps);
        swap(removed_total_, last_good_.removed_total);
        swap(ppe_iterations_sum_, last_good_.ppe_iterations_sum);
        swap(ppe_iterations_max_, last_good_.ppe_iterations_max);
        for (size_t b = 0; b < setup_.bodies.size(); ++b)
        {
            const bool now = scheme_.bodies()[b].removed;
            scheme_.bodies()[b].removed = last_good_.bodies_removed[b];
            last_good_.bodies_removed[b] = now;
        }
    }

    void progress(Real t, long steps, std::chrono::steady_clock::time_point start, bool final)
    {
        if (options_.quiet)
            return;
        const auto now = std::chrono::steady_clock::now();
        const double since = std::chrono::duration<double>(now - last_progress_).count();
        const bool tty = isatty(fileno(stderr));
        if (!final && since < (tty ? 0.5 : 10.0))
            return;
        last_progress_ = now;
        // Rate and ETA from this process's span (after a restart: from the checkpoint on).
        const double wall = std::chrono::duration<double>(now - start).count();
        const double rate = wall > 0 ? (steps - first_step_) / wall : 0;
        const double frac = (t - config_.start_time) / (config_.end_time - config_.start_time);
        const double here = config_.end_time > first_time_
                                ? (t - first_time_) / (config_.end_time - first_time_)
                                : 1;
        const double eta = here > 0 ? wall * (1 - here) / here : 0;
        const std::string line =
            fmt::format("t = {:.4f} s ({:5.1f} %), {} steps, {:.1f} steps/s, ETA {:.0f} s, "
                        "fluid {}",
                        t, 100 * frac, steps, rate, eta, setup_.ps.n_fluid);
        if (tty)
            std::fprintf(stderr, "\r%s%s", line.c_str(), final ? "\n" : "");
        else
            std::fprintf(stderr, "%s\n", line.c_str());
    }

    /// summary.json; `status` is "completed", "stopped" (by a signal) or "aborted" (a failed
    /// check), `reason` says why for the last two.
    void write_summary(long steps, Real t, double wall, const std::string& status,
                       const std::string& reason)
    {
        const auto& ps = setup_.ps;
        nlohmann::json j;
        j["case"] = config_.name;
        j["status"] = status;
        j["status_reason"] = reason.empty() ? nlohmann::json(nullptr) : nlohmann::json(reason);
        j["dimensions"] = Dim;
        j["particles"] = {{"fluid", ps.n_fluid},
                          {"wall", ps.n_wall},
                          {"initial_fluid", initial_fluid_},
                          {"removed_out_of_domain", removed_total_},
                          {"dropped_near_wall_at_setup", setup_.dropped_near_wall}};
        j["steps"] = steps;
        j["end_time"] = t;
        // wall_time_s and the timings cover this process; after a restart, the steps from the
        // checkpoint on (steps_this_process), from its time (start_time_this_process_s).
        j["wall_time_s"] = wall;
        j["steps_this_process"] = steps - first_step_;
        j["start_time_this_process_s"] = first_time_;
        j["ppe"] = {{"mean_iterations", steps > 0 ? double(ppe_iterations_sum_) / steps : 0.0},
                    {"max_iterations", ppe_iterations_max_},
                    {"preconditioner_builds", ppe_preconditioner_builds_},
                    {"matrix_precision", config_.matrix_precision},
                    {"round_off_floor_solves", ppe_floor_solves_}};
        nlohmann::json gauges = nlohmann::json::object();
        for (size_t g = 0; g < config_.gauges.size(); ++g)
        {
            const Real distance = config_.gauges[g].x - setup_.front_origin_x;
            nlohmann::json e;
            e["x_m"] = config_.gauges[g].x;
            e["distance_from_front_origin_m"] = distance;
            e["arrival_depth_m"] = config_.gauges[g].arrival_depth;
            const auto put = [&](const std::string& prefix, Real arrival)
            {
                if (std::isnan(arrival))
                {
                    e[prefix + "arrival_time_s"] = nullptr;
                    e[prefix + "mean_front_speed_m_s"] = nullptr;
                }
                else
                {
                    e[prefix + "arrival_time_s"] = arrival;
                    e[prefix + "mean_front_speed_m_s"] = arrival > 0 ? distance / arrival : 0.0;
                }
            };
            put("", depth_arrival_time(g));
            put("front_", front_arrival_[g]);
            gauges[config_.gauges[g].name] = e;
        }
        j["gauges"] = gauges;
        j["front"] = {{"origin_x_m", setup_.front_origin_x},
                      {"final_x_m", std::isnan(final_front_) ? nlohmann::json(nullptr)
                                                             : nlohmann::json(final_front_)}};
        const Real mass_now = ps.n_fluid * scheme_.particle_mass();
        j["mass"] = {{"initial_kg", initial_mass_},
                     {"final_kg", mass_now},
                     {"relative_change", (mass_now - initial_mass_) / initial_mass_},
                     {"unit", Dim == 2 ? "kg per metre of width" : "kg"}};
        j["walls"] = {{"max_fluid_particles_inside", leaks_},
                      {"max_fluid_particles_leaked", leaked_}};
        j["collisions"] = {{"pairs_total", collisions_total_},
                           {"pairs_per_step", steps_ > 0 ? static_cast<double>(collisions_total_) /
                                                               static_cast<double>(steps_)
                                                         : 0.0},
                           {"distance_dp", config_.collision_distance}};
        // Dimensionless peak loads (docs/case-format.md, summary.json): C_D = F_x / (rho U^2 A_x
        // / 2), C_L = F_z / (rho U^2 A_z / 2), U = mean front speed of the first gauge, A_x, A_z
        // the body's projected areas normal to x and z (2D: per metre of width).
        const std::string lp = fmt::format("lp{:g}", config_.filter_cutoff_hz);
        const Real arrival_0 = config_.gauges.empty() ? nan_value : depth_arrival_time(0);
        const Real speed = (!std::isnan(arrival_0) && arrival_0 > 0)
                               ? (config_.gauges[0].x - setup_.front_origin_x) / arrival_0
                               : nan_value;
        for (size_t b = 0; b < setup_.bodies.size(); ++b)
        {
            const auto& name = setup_.bodies[b].name;
            if (!peaks_.contains(name))
                continue;
            Vec<Dim> lo, hi;
            setup_.wall_shapes[b]->bounds(lo, hi);
            const Real span = Dim == 3 ? hi[1] - lo[1] : 1.0;
            const Real area_x = (hi[Dim - 1] - lo[Dim - 1]) * span;
            const Real area_z = (hi[0] - lo[0]) * span;
            auto& e = peaks_[name];
            const std::string fu = Dim == 2 ? "N_per_m" : "N";
            e["projected_area_x_m2"] = area_x;
            e["projected_area_z_m2"] = area_z;
            if (std::isnan(speed))
            {
                e["reference_speed_m_s"] = nullptr;
                e["drag_coefficient"] = nullptr;
                e["uplift_coefficient"] = nullptr;
                continue;
            }
            const Real q = 0.5 * config_.density * speed * speed;
            e["reference_speed_m_s"] = speed;
            e["drag_coefficient"] =
                static_cast<double>(e["fx_" + lp + "_peak_" + fu]) / (q * area_x);
            e["uplift_coefficient"] =
                static_cast<double>(e["fz_" + lp + "_peak_" + fu]) / (q * area_z);
        }
        j["forces"] = peaks_;
        nlohmann::json timing;
        double total = 0;
        for (size_t p = 0; p < scheme::phase_names.size(); ++p)
        {
            timing[std::string(scheme::phase_names[p]) + "_s"] = scheme_.phase_seconds()[p];
            total += scheme_.phase_seconds()[p];
        }
        timing["total_phases_s"] = total;
        // Sparse-matrix passes inside the PPE solves (part of ppe_solve_s) and the bytes they
        // must move at least (linsolve/csr_matrix.hpp): their ratio is a lower bound of the
        // bandwidth the solve achieves. Like the phase times, these cover this process only.
        timing["ppe_matrix_pass_s"] = ppe_traffic_.seconds;
        // Preconditioner set-ups and refreshes (AMG hierarchy), also part of ppe_solve_s.
        timing["ppe_setup_s"] = ppe_setup_seconds_;
        timing["ppe_matrix_bytes"] = ppe_traffic_.bytes;
        timing["ppe_matrix_bandwidth_GB_s"] =
            ppe_traffic_.seconds > 0 ? ppe_traffic_.bytes / ppe_traffic_.seconds / 1e9 : 0.0;
        // The same split into the products (Krylov products, residuals, restrictions,
        // prolongations) and the sweeps (smoother, ILU(0)), whose rows wait on each other.
        const double product_s = ppe_traffic_.product_pass_seconds();
        timing["ppe_product_pass_s"] = product_s;
        timing["ppe_product_bytes"] = ppe_traffic_.product_pass_bytes();
        timing["ppe_product_bandwidth_GB_s"] =
            product_s > 0 ? ppe_traffic_.product_pass_bytes() / product_s / 1e9 : 0.0;
        timing["ppe_sweep_pass_s"] = ppe_traffic_.sweep_seconds;
        timing["ppe_sweep_bytes"] = ppe_traffic_.sweep_bytes;
        timing["ppe_sweep_bandwidth_GB_s"] =
            ppe_traffic_.sweep_seconds > 0
                ? ppe_traffic_.sweep_bytes / ppe_traffic_.sweep_seconds / 1e9
                : 0.0;
        timing["per_particle_step_s"] =
            steps > first_step_
                ? wall / (double(steps - first_step_) * std::max<Index>(1, ps.n_fluid))
                : 0.0;
        j["timing"] = timing;
        // How idle OpenMP threads wait changes the wall times by 12 % or more
        // (docs/running.md, "Threads"): the variables that were set go with the timings.
        nlohmann::json omp_environment = nlohmann::json::object();
        for (const char* name : {"OMP_NUM_THREADS", "OMP_WAIT_POLICY", "GOMP_SPINCOUNT",
                                 "OMP_PROC_BIND", "OMP_PLACES", "OMP_DYNAMIC"})
            if (const char* value = std::getenv(name))
                omp_environment[name] = value;
        // Whether the allocator asked for 2 MB pages changes the first steps' wall time by up to
        // a tenth (docs/running.md, "Memory pages"): the setting and the kernel's mode go too.
        nlohmann::json malloc_environment = nlohmann::json::object();
        if (const char* value = std::getenv("GLIBC_TUNABLES"))
            malloc_environment["GLIBC_TUNABLES"] = value;
        j["build"] = {{"version", ISPH_VERSION},
                      {"git", build::git_describe()},
                      {"build_type", ISPH_BUILD_TYPE},
                      {"compiler", ISPH_COMPILER},
                      {"threads", omp_get_max_threads()},
                      {"omp_environment", omp_environment},
                      // Loops smaller than this ran on one thread (core/threads.hpp).
                      {"parallel_min_work", parallel_min_work()},
                      {"malloc_environment", malloc_environment},
                      {"transparent_huge_pages", transparent_huge_pages_mode()}};
        j["case_hash"] = io::case_hash(config_);
        j["derived"] = {{"h_m", scheme_.parameters().h},
                        {"particle_mass_kg", scheme_.particle_mass()},
                        {"lattice_kernel_sum", scheme_.lattice_kernel_sum()}};
        io::write_file_atomic(out_ + "/summary.json", j.dump(2) + "\n");
    }

    io::CaseConfig config_;
    RunOptions options_;
    std::string out_;
    Setup<Dim> setup_;
    scheme::IsphScheme<Dim> scheme_;
    neighbors::CellGrid<Dim> measure_grid_;
    std::unique_ptr<io::CsvWriter> series_, gauges_, probes_;
    std::unique_ptr<io::PvdSeries> pvd_, markers_pvd_;
    int frame_ = 0;
    std::vector<double> frame_times_;
    Real t_ = 0, max_speed_ = 0;
    long steps_ = 0;
    Real next_series_ = 0, next_vtk_ = 0, next_checkpoint_ = 0;
    std::chrono::steady_clock::time_point last_checkpoint_wall_;
    std::vector<Real> front_arrival_; ///< s from start_time, the front reaching each gauge's x
    std::vector<measure::DepthArrival> depth_arrival_; ///< each gauge's arrival by depth
    std::vector<Real> gauge_bed_;                      ///< m, the bed under each gauge
    std::vector<std::uint8_t> gauge_bed_removed_;      ///< the walls' removal when it was found
    Real previous_front_ = nan_value, previous_time_ = 0, final_front_ = nan_value;
    Real initial_speed_ = 0; ///< m/s, largest speed of the initial fluid (from the case)
    std::chrono::steady_clock::time_point wall_start_ = std::chrono::steady_clock::now();
    /// J, sum of the steps' StepReport::correction_energy (series.csv correction_energy_J).
    double correction_energy_total_ = 0;
    std::vector<double> force_times_;
    std::vector<std::vector<double>> force_values_;
    nlohmann::json peaks_ = nlohmann::json::object();
    std::int64_t ppe_iterations_sum_ = 0;
    std::int64_t ppe_preconditioner_builds_ = 0; ///< PPE solves that built their preconditioner
    int ppe_iterations_max_ = 0;
    linsolve::MatrixTraffic ppe_traffic_; ///< this process's PPE matrix passes (not checkpointed)
    double ppe_setup_seconds_ = 0;        ///< this process's preconditioner set-ups (same)
    /// This process's PPE solves accepted on the residual's round-off floor (not checkpointed).
    std::int64_t ppe_floor_solves_ = 0;
    std::int64_t removed_total_ = 0;
    std::int64_t initial_fluid_ = 0;
    Real initial_mass_ = 0;
    long first_step_ = 0;     ///< the step this process started from (a restart's checkpoint)
    Real first_time_ = 0;     ///< and its time
    std::int64_t leaks_ = 0;  ///< most fluid particles on a wall's solid side at one sample
    std::int64_t leaked_ = 0; ///< most deeper than dp / 2 (through the wall) at one sample
    std::string leaked_wall_; ///< the wall that held most of them (status_reason)
    std::int64_t collisions_total_ = 0; ///< close approaching pairs corrected (docs/theory.md)
    std::chrono::steady_clock::time_point last_progress_;
    LastGood last_good_;
};

/// The memory model (docs/benchmarks.md, "Memory model of `isph check`"): a fixed part plus bytes
/// per fluid and per wall particle, each a per-particle part (the SoA fields and their last-good
/// copy) and a part per neighbour in a full lattice support (the neighbour list, the PPE row and
/// its AMG hierarchy; a wall particle carries its marker's list, its PPE row and interpolation
/// weights). Coefficients fitted to the peak resident memory of 17 runs (2D dam break and flume, 3D
/// dam break, 1 and 2 threads, 8 800 to 1 513 000 particles, smoothing ratio 1.3, amg with 32-bit
/// columns), with the PPE matrix in single precision; the fit's accuracy is in that section.
struct MemoryModel
{
    double fixed = 5.0e6;
    double fluid = 0, wall = 0;
};
MemoryModel memory_model(const io::CaseConfig& config)
{
    const double support = 2.0 * config.smoothing_ratio;
    const double neighbours =
        config.dimensions == 2 ? 3.14159 * support * support : 4.18879 * std::pow(support, 3);
    MemoryModel m;
    if (config.matrix_precision == "double")
    {
        m.fluid = 690 + 17 * neighbours;
        m.wall = 1000 + neighbours;
    }
    else
    {
        m.fixed = 5.7e6;
        m.fluid = 620 + 13.6 * neighbours;
        m.wall = 660 + 3 * neighbours;
    }
    return m;
}

/// Fluid particles from the regions' volumes alone (before any particle is made), so that a
/// case far too large is refused at once rather than after minutes of set-up.
double approximate_fluid_particles(const io::CaseConfig& config)
{
    double volume = 0;
    for (const auto& r : config.fluid_regions)
    {
        if (r.box)
        {
            double v = 1;
            for (int d = 0; d < config.dimensions; ++d)
                v *= std::max(0.0, r.box->max[us(d)] - r.box->min[us(d)]);
            volume += v;
        }
        else if (r.polygon)
        {
            double area = 0; // shoelace
            const auto& p = r.polygon->vertices;
            for (size_t i = 0; i < p.size(); ++i)
            {
                const auto& a = p[i];
                const auto& b = p[(i + 1) % p.size()];
                area += a[0] * b[1] - b[0] * a[1];
            }
            area = 0.5 * std::abs(area);
            volume += config.dimensions == 3
                          ? area * std::abs(r.polygon->extrude_to - r.polygon->extrude_from)
                          : area;
        }
    }
    return volume / std::pow(config.spacing, config.dimensions);
}

/// Refuse at once a case whose fluid alone would not fit (see approximate_fluid_particles).
void check_memory_before_setup(const io::CaseConfig& config)
{
    CaseEstimate e;
    e.fluid_particles = static_cast<long>(approximate_fluid_particles(config));
    const auto m = memory_model(config);
    e.memory_bytes = m.fixed + m.fluid * double(e.fluid_particles);
    e.available_bytes = available_memory_bytes();
    check_memory_fits(config, e);
}

template <int Dim>
CaseEstimate estimate_from_setup(const io::CaseConfig& config, const Setup<Dim>& setup)
{
    CaseEstimate e;
    e.fluid_particles = setup.ps.n_fluid;
    e.wall_particles = setup.ps.n_wall;
    e.h = config.smoothing_ratio * config.spacing;
    e.dt = time_step<Dim>(config, e.h, 0.0);
    const sph::Kernel<Dim> kernel(sph::kernel_type_from_name(config.kernel), e.h);
    e.particle_mass = config.density * std::pow(config.spacing, Dim) /
                      scheme::lattice_kernel_sum(kernel, config.spacing);
    const auto m = memory_model(config);
    e.memory_bytes =
        m.fixed + m.fluid * double(e.fluid_particles) + m.wall * double(e.wall_particles);
    e.available_bytes = available_memory_bytes();
    e.steps_estimate = std::ceil((config.end_time - config.start_time) / e.dt);
    return e;
}

template <int Dim> CaseEstimate estimate_dim(const io::CaseConfig& config, bool check_memory)
{
    if (check_memory)
        check_memory_before_setup(config);
    return estimate_from_setup<Dim>(config, build_setup<Dim>(config));
}

} // namespace

CaseEstimate estimate_case(const io::CaseConfig& config, bool check_memory)
{
    return config.dimensions == 2 ? estimate_dim<2>(config, check_memory)
                                  : estimate_dim<3>(config, check_memory);
}

void check_memory_fits(const io::CaseConfig& config, const CaseEstimate& e)
{
    if (!e.available_bytes || e.memory_bytes <= *e.available_bytes)
        return;
    // Memory scales like dp^-dims: the spacing at which the estimate would fit.
    const double ratio = e.memory_bytes / *e.available_bytes;
    const double spacing = config.spacing * std::pow(ratio, 1.0 / config.dimensions);
    const auto& src = config.spacing_source;
    throw InputError(
        src.file.empty() ? config.file : src.file, src.line, "particles.spacing",
        fmt::format("the case needs about {} ({} particles at {:.0f} B each) but this machine "
                    "has {} available; coarsen particles.spacing from {:g} m to at least {:.3g} "
                    "m, run on a larger machine, or pass --skip-memory-check to try anyway",
                    format_bytes(e.memory_bytes), e.fluid_particles + e.wall_particles,
                    e.memory_bytes / double(e.fluid_particles + e.wall_particles),
                    format_bytes(*e.available_bytes), config.spacing, spacing * 1.001));
}

std::string explain_case(const io::CaseConfig& c, const CaseEstimate& e)
{
    std::string walls;
    for (const auto& w : c.walls)
    {
        const Real beta = w.slip_ratio >= 0 ? w.slip_ratio : c.slip_ratio;
        walls +=
            fmt::format("{}'{}' ({}, beta = {:g}{}{})", walls.empty() ? "" : ", ", w.name,
                        w.side == io::WallSpec::Side::inside ? "container" : "obstacle", beta,
                        w.measure_force ? ", force measured" : "",
                        w.remove_at >= 0 ? fmt::format(", removed at {:g} s", w.remove_at) : "");
    }
    return fmt::format(
        "Case '{}': a {}D incompressible SPH simulation (stabilised ISPH of Asai et al. 2012, "
        "relaxation alpha = {:g}) of water (rho = {:g} kg/m^3, nu = {:g} m^2/s) from t = {:g} s "
        "to {:g} s. {} fluid and {} wall particles at spacing {:g} m, smoothing length h = {:g} m "
        "({} kernel), {} time step {:g} s (about {:.15g} steps). Walls use virtual markers with "
        "the "
        "slip/no-slip blend: {}. {} gauge(s), {} probe(s). Estimated memory {:.1f} MB.",
        c.name, c.dimensions, c.relaxation, c.density, c.kinematic_viscosity, c.start_time,
        c.end_time, e.fluid_particles, e.wall_particles, c.spacing, e.h, c.kernel,
        c.dt ? "fixed" : "adaptive (cap)", e.dt, e.steps_estimate, walls, c.gauges.size(),
        c.probes.size(), e.memory_bytes / 1e6);
}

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
