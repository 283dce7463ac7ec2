// app: the isph command line. Exit status: 0 success, 2 bad input, 3 run aborted with a
// diagnosis, 4 I/O or other error, 5 stopped by a signal after a checkpoint (docs/running.md).
#include "isph/app/calibrate.hpp"
#include "isph/app/resources.hpp"
#include "isph/app/simulation.hpp"
#include "isph/core/build_info.hpp"
#include "isph/core/error.hpp"
#include "isph/io/case_file.hpp"
#include "isph/io/files.hpp"

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <omp.h>

#include <cstdio>

int main(int argc, char** argv)
{
    using namespace isph;
    app::keep_freed_memory_in_process();
    app::install_out_of_memory_handler();
    CLI::App cli{"isph: stabilised incompressible SPH (Asai et al. 2012) with virtual-marker "
                 "walls, for tsunami bores on bridge girders"};
    cli.require_subcommand(1);
    cli.set_version_flag("--version",
                         std::string(ISPH_VERSION) + " (" + build::git_describe() + ")" +
                             (build::petsc_backend() ? ", with " + build::petsc_version() : ""));

    std::string case_file, out_dir;
    std::vector<std::string> overrides;
    int threads = 0;
    bool quiet = false;

    auto* run = cli.add_subcommand("run", "run a case to its end time");
    run->add_option("case", case_file, "case file (TOML)")->required();
    run->add_option("--out", out_dir, "output folder (default out/<case name>)");
    run->add_option("--threads", threads, "OpenMP threads (default: all)")
        ->check(CLI::Range(1, 1024));
    run->add_option("--set", overrides, "override a case key: --set boundary.slip_ratio=0.8");
    run->add_flag("--quiet", quiet, "no progress line");
    bool skip_memory_check = false;
    run->add_flag("--skip-memory-check", skip_memory_check,
                  "run even if the memory estimate exceeds the memory available");
    bool overwrite = false;
    run->add_flag("--overwrite", overwrite,
                  "clear a non-empty output folder of an earlier run first (without it such a "
                  "folder is refused)");
    std::string restart;
    run->add_option("--restart", restart,
                    "continue from a checkpoint: a file, or DIR/checkpoints/latest");

    auto* check =
        cli.add_subcommand("check", "validate a case; print particle counts, h, dt, memory");
    check->add_option("case", case_file, "case file (TOML)")->required();
    check->add_option("--set", overrides, "override a case key");
    check->add_flag("--skip-memory-check", skip_memory_check,
                    "report but do not refuse a case larger than the memory available");

    auto* explain = cli.add_subcommand("explain", "print a plain-English summary of a case");
    explain->add_option("case", case_file, "case file (TOML)")->required();
    explain->add_option("--set", overrides, "override a case key");

    app::CalibrateOptions calib;
    std::string calib_target, calib_range = "0,1";
    auto* calibrate = cli.add_subcommand(
        "calibrate", "find the value of one case key that makes a summary.json quantity hit a "
                     "target (Illinois root search over full runs)");
    calibrate->add_option("case", case_file, "case file (TOML)")->required();
    calibrate->add_option("--param", calib.param, "case key to vary, e.g. boundary.slip_ratio")
        ->required();
    calibrate
        ->add_option("--target", calib_target,
                     "summary.json key=value, e.g. gauges.G1.mean_front_speed_m_s=2.20")
        ->required();
    calibrate->add_option("--range", calib_range, "search range LOWER,UPPER (default 0,1)");
    calibrate->add_option("--tolerance", calib.tolerance,
                          "relative error of the target at which to stop (default 0.02)");
    calibrate->add_option("--max-runs", calib.max_runs,
                          "runs in all, both ends included (default 8)");
    calibrate->add_option("--out", calib.out_dir,
                          "output folder (default out/calibrate_<case name>)");
    calibrate->add_option("--threads", threads, "OpenMP threads (default: all)")
        ->check(CLI::Range(1, 1024));
    calibrate->add_option("--set", overrides, "override a case key (before the parameter)");
    calibrate->add_flag("--quiet", quiet, "no progress line within a run");
    calibrate->add_flag("--resume", calib.resume,
                        "continue the search in --out: reuse the runs in its calibration.csv, "
                        "continue an unfinished run from its checkpoint");

    // Command-line errors are bad input: exit status 2 (docs/running.md), not CLI11's own codes;
    // --help and --version exit 0.
    try
    {
        cli.parse(argc, argv);
    }
    catch (const CLI::ParseError& e)
    {
        if (argc > 1 && argv[1][0] != '-' && cli.get_subcommands().empty())
        {
            std::string names;
            for (const auto* sub : cli.get_subcommands({}))
                names += (names.empty() ? "" : ", ") + sub->get_name();
            std::fprintf(stderr,
                         "isph: error: unknown command '%s': the commands are %s (isph "
                         "--help)\n",
                         argv[1], names.c_str());
            return 2;
        }
        return cli.exit(e) == 0 ? 0 : 2;
    }
    // More threads than cores only wait for each other at every barrier (docs/running.md,
    // "Threads"): said, not refused, as a container may report fewer cores than it may use.
    if (threads > omp_get_num_procs())
        std::fprintf(stderr,
                     "isph: warning: --threads %d is more than the %d cores this process may "
                     "use; the run will be slower than with %d\n",
                     threads, omp_get_num_procs(), omp_get_num_procs());
    try
    {
        if (*calibrate)
        {
            calib.case_file = case_file;
            calib.overrides = overrides;
            calib.threads = threads;
            calib.quiet = quiet;
            app::parse_target(calib_target, calib);
            app::parse_range(calib_range, calib);
            return app::calibrate(calib);
        }
        const auto config = io::read_case_file(case_file, overrides);
        if (*run)
        {
            app::RunOptions options;
            options.out_dir = out_dir;
            options.threads = threads;
            options.quiet = quiet;
            options.restart = restart;
            options.skip_memory_check = skip_memory_check;
            options.overwrite = overwrite;
            app::run_case(config, options);
            std::fprintf(stderr, "isph: run '%s' finished; results in %s\n", config.name.c_str(),
                         (out_dir.empty() ? "out/" + config.name : out_dir).c_str());
            return 0;
        }
        const auto estimate = app::estimate_case(config, *check && !skip_memory_check);
        if (*check)
        {
            const bool fits = skip_memory_check || !estimate.available_bytes ||
                              estimate.memory_bytes <= *estimate.available_bytes;
            std::printf("%s: %s\n", case_file.c_str(),
                        fits ? "OK" : "valid, but larger than the memory available");
            std::printf("  dimensions        %d\n", config.dimensions);
            std::printf("  fluid particles   %ld\n", estimate.fluid_particles);
            std::printf("  wall particles    %ld\n", estimate.wall_particles);
            std::printf("  spacing dp        %g m\n", config.spacing);
            std::printf("  smoothing h       %g m\n", estimate.h);
            std::printf("  particle mass     %g kg%s\n", estimate.particle_mass,
                        config.dimensions == 2 ? " per metre of width" : "");
            std::printf("  time step         %g s (%s)\n", estimate.dt,
                        config.dt ? "fixed" : "adaptive, at rest");
            std::printf("  steps (estimate)  %.15g\n", estimate.steps_estimate);
            std::printf("  memory (estimate) %.1f MB\n", estimate.memory_bytes / 1e6);
            // A mesh's bounding box in metres: a file in millimetres read with mesh_scale = 1 is
            // a common mistake, and shows here as a body a thousand times too large.
            for (const auto& w : config.walls)
                if (w.mesh)
                    std::printf("  mesh wall '%s': %s, %zu shell(s), volume %.6g m^3, bounding box "
                                "[%.6g, %.6g, %.6g] .. [%.6g, %.6g, %.6g] m\n",
                                w.name.c_str(), w.mesh->path.c_str(), w.mesh->shells,
                                w.mesh->volume, w.mesh->lo[0], w.mesh->lo[1], w.mesh->lo[2],
                                w.mesh->hi[0], w.mesh->hi[1], w.mesh->hi[2]);
            if (estimate.available_bytes)
                std::printf("  memory available  %.1f MB\n", *estimate.available_bytes / 1e6);
            if (!skip_memory_check)
                app::check_memory_fits(config, estimate);
            return 0;
        }
        std::printf("%s\n", app::explain_case(config, estimate).c_str());
        return 0;
    }
    catch (const InputError& e)
    {
        std::fprintf(stderr, "isph: error: %s\n", e.what());
        return 2;
    }
    catch (const RunAborted& e)
    {
        std::fprintf(stderr, "\nisph: run aborted: %s\n", e.what());
        return 3;
    }
    catch (const app::RunStopped& e)
    {
        std::fprintf(stderr, "\nisph: %s\n", e.what());
        return 5;
    }
    catch (const std::exception& e)
    {
        std::fprintf(stderr, "isph: error: %s\n", e.what());
        return 4;
    }
}
