// Checkpoints with the PETSc pressure backend: it keeps nothing between steps, so a run restarted
// from a checkpoint continues bit for bit as the straight run (the dam break's surge over
// 0-0.2 s, restarted at 0.1 s); and a checkpoint written with the built-in solver may be
// continued with PETSc (ppe.backend may change on a restart).
#include "run_helpers.hpp"

#include "isph/app/simulation.hpp"
#include "isph/io/case_file.hpp"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

using namespace isph;

namespace
{

std::string file_text(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string run(const std::string& name, const std::vector<std::string>& overrides,
                const std::string& restart = {}, const std::string& into = {})
{
    const std::string out =
        into.empty() ? std::filesystem::current_path().string() + "/petsc_out/" + name : into;
    if (restart.empty())
        std::filesystem::remove_all(out);
    std::vector<std::string> all{"case.end_time=0.2", "output.checkpoint_interval=0.1",
                                 "output.vtk_interval=0", "wall.tank.measure_force=true"};
    all.insert(all.end(), overrides.begin(), overrides.end());
    const auto config =
        io::read_case_file(std::string(ISPH_SOURCE_DIR) + "/cases/dambreak_2d.toml", all);
    app::RunOptions options;
    options.out_dir = out;
    options.quiet = true;
    options.restart = restart;
    app::run_case(config, options);
    return out;
}

std::string first_checkpoint(const std::string& out)
{
    std::vector<std::string> names;
    for (const auto& e : std::filesystem::directory_iterator(out + "/checkpoints"))
        if (e.path().filename().string().starts_with("checkpoint_"))
            names.push_back(e.path().string());
    std::sort(names.begin(), names.end());
    return names.empty() ? std::string() : names.front();
}

} // namespace

TEST(PetscBackend, RestartIsBitIdentical)
{
    const std::vector<std::string> petsc{"ppe.backend=\"petsc\""};
    const std::string straight = run("straight", petsc);
    const std::string copy = straight + "_restarted";
    std::filesystem::remove_all(copy);
    std::filesystem::copy(straight, copy, std::filesystem::copy_options::recursive);
    const std::string checkpoint = first_checkpoint(copy);
    ASSERT_FALSE(checkpoint.empty());
    run("restarted", petsc, checkpoint, copy);
    for (const char* f : {"series.csv", "gauges.csv", "probes.csv", "forces.csv"})
        EXPECT_EQ(file_text(straight + "/" + f), file_text(copy + "/" + f)) << f;
}

TEST(PetscBackend, ContinuesABuiltInRunsCheckpoint)
{
    const std::string builtin = run("builtin", {});
    const std::string checkpoint = first_checkpoint(builtin);
    ASSERT_FALSE(checkpoint.empty());
    const std::string continued = builtin + "_on_petsc";
    std::filesystem::remove_all(continued);
    std::filesystem::copy(builtin, continued, std::filesystem::copy_options::recursive);
    run("on_petsc", {"ppe.backend=\"petsc\""}, first_checkpoint(continued), continued);
    std::ifstream in(continued + "/summary.json");
    const auto summary = nlohmann::json::parse(in);
    EXPECT_EQ(summary["status"].get<std::string>(), "completed");
    EXPECT_NEAR(summary["end_time"].get<double>(), 0.2, 1e-12);
}
