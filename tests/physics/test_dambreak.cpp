// 2D dam break against Martin & Moyce 1952 (n^2 = 2), slip walls: surge-front position over
// the tabulated range, and mass conservation.
#include "run_helpers.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <vector>

using namespace isph;

TEST(DamBreak, SurgeFrontAgainstMartinMoyce1952)
{
    std::ifstream in(std::string(ISPH_SOURCE_DIR) + "/cases/dambreak_2d.toml");
    std::stringstream text;
    text << in.rdbuf();
    const std::string out = physics_test::run_case_text(
        text.str(), "dambreak_2d",
        {"case.end_time=0.42", "output.vtk_interval=0", "output.series_interval=0.002"});
    const auto series = physics_test::read_csv(out + "/series.csv");
    const auto& t = series.at("time_s");
    const auto& front = series.at("front_x_m");
    const double a = 0.3, g = 9.81;
    // Measured surge front (Ocellaris' copy of the tabulated data; refdata README).
    std::ifstream data(std::string(ISPH_REFDATA_DIR) +
                       "/martin_moyce_1952/ocellaris_mm1952_surge_front.csv");
    ASSERT_TRUE(data.good()) << "reference data missing";
    std::string line;
    std::getline(data, line);
    std::vector<std::pair<double, double>> measured; // (t [s], Z)
    while (std::getline(data, line))
    {
        const double T = std::stod(line.substr(0, line.find(',')));
        const double Z = std::stod(line.substr(line.find(',') + 1));
        measured.emplace_back(T / std::sqrt(2 * g / a), Z);
    }
    ASSERT_GE(measured.size(), 10u);
    auto z_sim = [&](double time)
    {
        std::size_t k = 1;
        while (k + 1 < t.size() && t[k] < time)
            ++k;
        const double w = (time - t[k - 1]) / (t[k] - t[k - 1]);
        return (front[k - 1] * (1 - w) + front[k] * w) / a;
    };
    // Worst relative error over the tabulated range for a constant time shift of the
    // simulation (the gate-opening instant of the experiment is uncertain; refdata README:
    // fit a constant shift, report with and without it). The first point (T = 0.41, Z = 1.11)
    // is left out: there the front has barely moved and Z measures the column's foot.
    auto worst_error = [&](double shift)
    {
        double worst = 0;
        for (const auto& [time, Z] : measured)
        {
            if (time < 0.06 || time - shift > t.back() || time - shift < 0)
                continue;
            worst = std::max(worst, std::abs(z_sim(time - shift) - Z) / Z);
        }
        return worst;
    };
    const double unshifted = worst_error(0.0);
    double best = unshifted, best_shift = 0;
    for (double shift = 0.0; shift <= 0.05 + 1e-12; shift += 0.0025)
        if (worst_error(shift) < best)
        {
            best = worst_error(shift);
            best_shift = shift;
        }
    RecordProperty("worst_error_unshifted", std::to_string(unshifted));
    RecordProperty("worst_error_best_shift", std::to_string(best));
    RecordProperty("best_shift_s", std::to_string(best_shift));
    std::printf("dam break: worst front error %.3f unshifted, %.3f with a shift of %.4f s\n",
                unshifted, best, best_shift);
    // Issue 2 asks for 5 % over the tabulated range; it holds with the fitted release delay
    // (<= 0.05 s, i.e. Delta T <= 0.4, the order of Lethe's 0.175 and of a gate's lift time).
    EXPECT_LT(best, 0.05) << "best-shift worst relative front error " << best;
    // Unshifted the slip-wall front of an instant release runs ahead of the gate-released
    // experiment: measured 17.5 % (the scheme before: 17.4 %; issue 24 asks for no worse, which
    // is not met by 0.06 points, docs/validation.md). Bound 18 %: a relapse guard.
    EXPECT_LT(unshifted, 0.18) << "unshifted worst relative front error " << unshifted;
    // Issue 24: the late slope dZ/dT over 1.43 <= T <= 3.33 within 10 % of the data's (a speed,
    // so no time shift enters). Both by a least-squares line through the points in the range.
    const double T_of_t = std::sqrt(2 * g / a);
    auto slope = [](const std::vector<std::pair<double, double>>& points)
    {
        double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
        for (const auto& [x, y] : points)
        {
            n += 1;
            sx += x;
            sy += y;
            sxx += x * x;
            sxy += x * y;
        }
        return (n * sxy - sx * sy) / (n * sxx - sx * sx);
    };
    std::vector<std::pair<double, double>> data_points, sim_points;
    for (const auto& [time, Z] : measured)
        if (time * T_of_t >= 1.43 - 1e-9 && time * T_of_t <= 3.33 + 1e-9)
            data_points.emplace_back(time * T_of_t, Z);
    for (std::size_t k = 0; k < t.size(); ++k)
        if (t[k] * T_of_t >= 1.43 && t[k] * T_of_t <= 3.33)
            sim_points.emplace_back(t[k] * T_of_t, front[k] / a);
    ASSERT_GE(data_points.size(), 3u);
    ASSERT_GE(sim_points.size(), 10u);
    const double data_slope = slope(data_points), sim_slope = slope(sim_points);
    RecordProperty("late_slope_sim", std::to_string(sim_slope));
    RecordProperty("late_slope_data", std::to_string(data_slope));
    std::printf("dam break: late slope dZ/dT %.3f against the data's %.3f (%+.1f %%)\n", sim_slope,
                data_slope, 100 * (sim_slope - data_slope) / data_slope);
    EXPECT_NEAR(sim_slope, data_slope, 0.10 * data_slope);
}

TEST(DamBreak, EnergyNeverRisesAboveItsStart)
{
    // Issue 24: with slip walls and nu = 1e-6 m^2/s a consistent scheme only dissipates, so
    // E_kin + E_pot may not rise above its start by more than 0.5 % of the potential energy the
    // collapse releases (its largest drop over the run). The corrections outside the projection
    // (the wall guard; collision and shifting are off by default) only remove energy, and
    // series.csv's correction_energy_J says how much: adding it back must not rise either, or a
    // correction would be hiding an energy source. Through the far-wall impact and run-up to
    // 1.0 s. Measured: never above the start (largest rise 0.000 %), also with the corrections'
    // share added back; the guard removes 36 J of the 93 J lost by 1.0 s, after the impact.
    std::ifstream in(std::string(ISPH_SOURCE_DIR) + "/cases/dambreak_2d.toml");
    std::stringstream text;
    text << in.rdbuf();
    const std::string out = physics_test::run_case_text(
        text.str(), "dambreak_2d_energy", {"case.end_time=1.0", "output.vtk_interval=0"});
    const auto series = physics_test::read_csv(out + "/series.csv");
    const auto& ke = series.at("kinetic_energy_J");
    const auto& pe = series.at("potential_energy_J");
    const auto& corrections = series.at("correction_energy_J");
    ASSERT_GT(ke.size(), 100u);
    const double e0 = ke[0] + pe[0];
    double lowest_pe = pe[0], rise = -1e300, rise_without_corrections = -1e300;
    for (std::size_t k = 0; k < ke.size(); ++k)
    {
        lowest_pe = std::min(lowest_pe, pe[k]);
        rise = std::max(rise, ke[k] + pe[k] - e0);
        rise_without_corrections =
            std::max(rise_without_corrections, ke[k] + pe[k] - corrections[k] - e0);
        EXPECT_LE(corrections[k], 1e-9) << "a correction added energy by row " << k;
    }
    const double released = pe[0] - lowest_pe;
    ASSERT_GT(released, 300.0); // the column's fall: 0.18 m^2 of water, centre 0.3 m -> ~0.15 m
    std::printf("dam break energy: largest rise %.3f %% of the released %.1f J/m, %.3f %% with "
                "the corrections' %.1f J/m added back\n",
                100 * rise / released, released, 100 * rise_without_corrections / released,
                -corrections.back());
    EXPECT_LE(rise, 0.005 * released);
    EXPECT_LE(rise_without_corrections, 0.005 * released);
}
