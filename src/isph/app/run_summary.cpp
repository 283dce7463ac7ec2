#include "isph/app/run_summary.hpp"

#include "isph/app/resources.hpp"
#include "isph/app/run_checks.hpp"
#include "isph/app/run_outputs.hpp"
#include "isph/app/setup.hpp"
#include "isph/core/build_info.hpp"
#include "isph/core/threads.hpp"
#include "isph/io/case_file.hpp"
#include "isph/io/files.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <omp.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib> // std::getenv
#include <limits>

namespace isph::app
{
namespace
{
constexpr Real nan_value = std::numeric_limits<Real>::quiet_NaN();
} // namespace

template <int Dim>
void write_summary(const io::CaseConfig& config, const RunParts<Dim>& run, const std::string& out,
                   long steps, Real t, double wall, const std::string& status,
                   const std::string& reason)
{
    nlohmann::json peaks = run.outputs.peaks();
    const Real final_front = run.outputs.final_front();
    const auto& ps = run.setup.ps;
    nlohmann::json j;
    j["case"] = config.name;
    j["status"] = status;
    j["status_reason"] = reason.empty() ? nlohmann::json(nullptr) : nlohmann::json(reason);
    j["dimensions"] = Dim;
    j["particles"] = {{"fluid", ps.n_fluid},
                      {"wall", ps.n_wall},
                      {"initial_fluid", run.stats.initial_fluid},
                      {"removed_out_of_domain", run.stats.removed_total},
                      {"dropped_near_wall_at_setup", run.setup.dropped_near_wall}};
    j["steps"] = steps;
    j["end_time"] = t;
    // wall_time_s and the timings cover this process; after a restart, the steps from the
    // checkpoint on (steps_this_process), from its time (start_time_this_process_s).
    j["wall_time_s"] = wall;
    j["steps_this_process"] = steps - run.clock.first_step;
    j["start_time_this_process_s"] = run.clock.first_time;
    j["ppe"] = {{"mean_iterations", steps > 0 ? double(run.stats.ppe_iterations_sum) / steps : 0.0},
                {"max_iterations", run.stats.ppe_iterations_max},
                {"preconditioner_builds", run.stats.ppe_preconditioner_builds},
                {"matrix_precision", config.matrix_precision},
                {"round_off_floor_solves", run.stats.ppe_floor_solves}};
    nlohmann::json gauges = nlohmann::json::object();
    for (std::size_t g = 0; g < config.gauges.size(); ++g)
    {
        const Real distance = config.gauges[g].x - run.setup.front_origin_x;
        nlohmann::json e;
        e["x_m"] = config.gauges[g].x;
        e["distance_from_front_origin_m"] = distance;
        e["arrival_depth_m"] = config.gauges[g].arrival_depth;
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
        put("", run.outputs.depth_arrival_time(g));
        put("front_", run.outputs.front_arrival_time(g));
        gauges[config.gauges[g].name] = e;
    }
    j["gauges"] = gauges;
    j["front"] = {{"origin_x_m", run.setup.front_origin_x},
                  {"final_x_m", std::isnan(final_front) ? nlohmann::json(nullptr)
                                                        : nlohmann::json(final_front)}};
    const Real mass_now = ps.n_fluid * run.scheme.particle_mass();
    j["mass"] = {{"initial_kg", run.stats.initial_mass},
                 {"final_kg", mass_now},
                 {"relative_change", (mass_now - run.stats.initial_mass) / run.stats.initial_mass},
                 {"unit", Dim == 2 ? "kg per metre of width" : "kg"}};
    j["walls"] = {{"max_fluid_particles_inside", run.checks.leaks},
                  {"max_fluid_particles_leaked", run.checks.leaked}};
    j["collisions"] = {{"pairs_total", run.stats.collisions_total},
                       {"pairs_per_step", run.clock.steps > 0
                                              ? static_cast<double>(run.stats.collisions_total) /
                                                    static_cast<double>(run.clock.steps)
                                              : 0.0},
                       {"distance_dp", config.collision_distance}};
    // Dimensionless peak loads (docs/case-format.md, summary.json): C_D = F_x / (rho U^2 A_x
    // / 2), C_L = F_z / (rho U^2 A_z / 2), U = mean front speed of the first gauge, A_x, A_z
    // the body's projected areas normal to x and z (2D: per metre of width).
    const std::string lp = fmt::format("lp{:g}", config.filter_cutoff_hz);
    const Real arrival_0 = config.gauges.empty() ? nan_value : run.outputs.depth_arrival_time(0);
    const Real speed = (!std::isnan(arrival_0) && arrival_0 > 0)
                           ? (config.gauges[0].x - run.setup.front_origin_x) / arrival_0
                           : nan_value;
    for (std::size_t b = 0; b < run.scheme.bodies().size(); ++b)
    {
        const auto& name = run.scheme.bodies()[b].name;
        if (!peaks.contains(name))
            continue;
        Vec<Dim> lo, hi;
        run.setup.wall_shapes[b]->bounds(lo, hi);
        const Real span = Dim == 3 ? hi[1] - lo[1] : 1.0;
        const Real area_x = (hi[Dim - 1] - lo[Dim - 1]) * span;
        const Real area_z = (hi[0] - lo[0]) * span;
        auto& e = peaks[name];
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
        const Real q = 0.5 * config.density * speed * speed;
        e["reference_speed_m_s"] = speed;
        e["drag_coefficient"] = static_cast<double>(e["fx_" + lp + "_peak_" + fu]) / (q * area_x);
        e["uplift_coefficient"] = static_cast<double>(e["fz_" + lp + "_peak_" + fu]) / (q * area_z);
    }
    j["forces"] = peaks;
    // Free bodies: when each left its supports (null: it stays on them, or has none).
    nlohmann::json free_bodies = nlohmann::json::object();
    for (const auto& b : run.scheme.bodies())
    {
        if (b.free_index < 0)
            continue;
        auto& e = free_bodies[b.name];
        if (std::isnan(b.left_supports_at))
            e["left_supports_at_s"] = nullptr;
        else
            e["left_supports_at_s"] = b.left_supports_at;
        const Vec<Dim> d = b.to_world(b.moment_point) - b.moment_point;
        e["final_displacement_m"] = std::vector<double>(d.data(), d.data() + Dim);
    }
    j["bodies"] = free_bodies;
    nlohmann::json timing;
    double total = 0;
    for (std::size_t p = 0; p < scheme::phase_names.size(); ++p)
    {
        timing[std::string(scheme::phase_names[p]) + "_s"] = run.scheme.phase_seconds()[p];
        total += run.scheme.phase_seconds()[p];
    }
    timing["total_phases_s"] = total;
    // Sparse-matrix passes inside the PPE solves (part of ppe_solve_s) and the bytes they
    // must move at least (linsolve/csr_matrix.hpp): their ratio is a lower bound of the
    // bandwidth the solve achieves. Like the phase times, these cover this process only.
    timing["ppe_matrix_pass_s"] = run.stats.ppe_traffic.seconds;
    // Preconditioner set-ups and refreshes (AMG hierarchy), also part of ppe_solve_s.
    timing["ppe_setup_s"] = run.stats.ppe_setup_seconds;
    timing["ppe_matrix_bytes"] = run.stats.ppe_traffic.bytes;
    timing["ppe_matrix_bandwidth_GB_s"] =
        run.stats.ppe_traffic.seconds > 0
            ? run.stats.ppe_traffic.bytes / run.stats.ppe_traffic.seconds / 1e9
            : 0.0;
    // The same split into the products (Krylov products, residuals, restrictions,
    // prolongations) and the sweeps (smoother, ILU(0)), whose rows wait on each other.
    const double product_s = run.stats.ppe_traffic.product_pass_seconds();
    timing["ppe_product_pass_s"] = product_s;
    timing["ppe_product_bytes"] = run.stats.ppe_traffic.product_pass_bytes();
    timing["ppe_product_bandwidth_GB_s"] =
        product_s > 0 ? run.stats.ppe_traffic.product_pass_bytes() / product_s / 1e9 : 0.0;
    timing["ppe_sweep_pass_s"] = run.stats.ppe_traffic.sweep_seconds;
    timing["ppe_sweep_bytes"] = run.stats.ppe_traffic.sweep_bytes;
    timing["ppe_sweep_bandwidth_GB_s"] =
        run.stats.ppe_traffic.sweep_seconds > 0
            ? run.stats.ppe_traffic.sweep_bytes / run.stats.ppe_traffic.sweep_seconds / 1e9
            : 0.0;
    timing["per_particle_step_s"] =
        steps > run.clock.first_step
            ? wall / (double(steps - run.clock.first_step) * std::max<Index>(1, ps.n_fluid))
            : 0.0;
    // Mean work of this process's steps: what the phases' traffic is counted from
    // (bench/profile_3d.py).
    const double steps_here = static_cast<double>(std::max<long>(1, steps - run.clock.first_step));
    timing["work_per_step"] = {
        {"fluid_particles", run.stats.work_fluid / steps_here},
        {"wall_particles", run.stats.work_wall / steps_here},
        {"ppe_unknowns", run.stats.work_ppe_unknowns / steps_here},
        {"ppe_nonzeros", run.stats.work_ppe_nonzeros / steps_here},
        {"fluid_neighbor_entries", run.stats.work_fluid_neighbors / steps_here},
        {"marker_neighbor_entries", run.stats.work_marker_neighbors / steps_here}};
    j["timing"] = timing;
    // How idle OpenMP threads wait changes the wall times (docs/running.md, "Threads"): the
    // variables that were set go with the timings.
    nlohmann::json omp_environment = nlohmann::json::object();
    for (const char* name : {"OMP_NUM_THREADS", "OMP_WAIT_POLICY", "GOMP_SPINCOUNT",
                             "OMP_PROC_BIND", "OMP_PLACES", "OMP_DYNAMIC"})
        if (const char* value = std::getenv(name))
            omp_environment[name] = value;
    // Whether the allocator asked for 2 MB pages changes the first steps' wall time
    // (docs/running.md, "Memory pages"): the setting and the kernel's mode go too.
    nlohmann::json malloc_environment = nlohmann::json::object();
    if (const char* value = std::getenv("GLIBC_TUNABLES"))
        malloc_environment["GLIBC_TUNABLES"] = value;
    j["build"] = {{"version", ISPH_VERSION},
                  {"git", build::git_describe()},
                  {"petsc", build::petsc_backend() ? nlohmann::json(build::petsc_version())
                                                   : nlohmann::json(nullptr)},
                  {"build_type", ISPH_BUILD_TYPE},
                  {"compiler", ISPH_COMPILER},
                  {"threads", omp_get_max_threads()},
                  {"omp_environment", omp_environment},
                  // Loops smaller than this ran on one thread (core/threads.hpp).
                  {"parallel_min_work", parallel_min_work()},
                  {"malloc_environment", malloc_environment},
                  {"transparent_huge_pages", transparent_huge_pages_mode()}};
    j["case_hash"] = io::case_hash(config);
    j["derived"] = {{"h_m", run.scheme.parameters().h},
                    {"particle_mass_kg", run.scheme.particle_mass()},
                    {"lattice_kernel_sum", run.scheme.lattice_kernel_sum()}};
    io::write_file_atomic(out + "/summary.json", j.dump(2) + "\n");
}

void ProgressLine::print(const RunClock& clock, Index fluid_particles, bool final)
{
    if (quiet_)
        return;
    const auto now = std::chrono::steady_clock::now();
    const double since = std::chrono::duration<double>(now - last_).count();
    const bool tty = isatty(fileno(stderr));
    if (!final && since < (tty ? 0.5 : 10.0))
        return;
    last_ = now;
    // Rate and ETA from this process's span (after a restart: from the checkpoint on).
    const Real t = clock.t;
    const double wall = std::chrono::duration<double>(now - start_).count();
    const double rate = wall > 0 ? (clock.steps - clock.first_step) / wall : 0;
    const double frac = (t - config_.start_time) / (config_.end_time - config_.start_time);
    const double here = config_.end_time > clock.first_time
                            ? (t - clock.first_time) / (config_.end_time - clock.first_time)
                            : 1;
    const double eta = here > 0 ? wall * (1 - here) / here : 0;
    const std::string line =
        fmt::format("t = {:.4f} s ({:5.1f} %), {} steps, {:.1f} steps/s, ETA {:.0f} s, "
                    "fluid {}",
                    t, 100 * frac, clock.steps, rate, eta, fluid_particles);
    if (tty)
        std::fprintf(stderr, "\r%s%s", line.c_str(), final ? "\n" : "");
    else
        std::fprintf(stderr, "%s\n", line.c_str());
}

template void write_summary<2>(const io::CaseConfig&, const RunParts<2>&, const std::string&, long,
                               Real, double, const std::string&, const std::string&);
template void write_summary<3>(const io::CaseConfig&, const RunParts<3>&, const std::string&, long,
                               Real, double, const std::string&, const std::string&);

} // namespace isph::app
