// Physics-test helpers: run a case given as TOML text through the whole pipeline (case file,
// set-up, scheme, measurement, output) and read back its CSV outputs.
#pragma once

#include "isph/app/simulation.hpp"
#include "isph/io/case_file.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace isph::physics_test
{

/// summary.json of a run folder.
inline nlohmann::json summary_of(const std::string& out)
{
    std::ifstream in(out + "/summary.json");
    return nlohmann::json::parse(in);
}

/// Columns of a CSV written by isph ('#' comments skipped; header row names the columns).
inline std::map<std::string, std::vector<double>> read_csv(const std::string& path)
{
    std::ifstream in(path);
    std::string line;
    std::vector<std::string> names;
    std::map<std::string, std::vector<double>> columns;
    while (std::getline(in, line))
    {
        if (line.empty() || line[0] == '#')
            continue;
        std::stringstream ss(line);
        std::string cell;
        if (names.empty())
        {
            while (std::getline(ss, cell, ','))
                names.push_back(cell);
            continue;
        }
        std::size_t c = 0;
        while (std::getline(ss, cell, ',') && c < names.size())
            columns[names[c++]].push_back(std::stod(cell));
    }
    return columns;
}

/// Run a case (TOML text, with --set style overrides) into a fresh folder under the build tree.
inline std::string run_case_text(const std::string& toml, const std::string& name,
                                 const std::vector<std::string>& overrides = {})
{
    const std::string out = std::filesystem::current_path().string() + "/physics_out/" + name;
    std::filesystem::remove_all(out);
    auto config = io::parse_case_string(toml, name + ".toml", overrides);
    app::RunOptions options;
    options.out_dir = out;
    options.quiet = true;
    app::run_case(config, options);
    return out;
}

/// Mean of the values whose time lies in [t0, t1].
inline double time_mean(const std::vector<double>& t, const std::vector<double>& v, double t0,
                        double t1)
{
    double s = 0;
    int n = 0;
    for (std::size_t i = 0; i < t.size(); ++i)
        if (t[i] >= t0 && t[i] <= t1)
        {
            s += v[i];
            ++n;
        }
    return n ? s / n : 0.0;
}

} // namespace isph::physics_test
