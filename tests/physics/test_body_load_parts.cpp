// The body load's four parts in forces.csv (pressure, viscous, collision, wall guard) add up to
// the raw total on a 2D dam break whose collapsing column meets the tank's walls, where, with
// the collision step on, both collisions and guard corrections happen; with it off (the
// default) its part is zero.
#include "run_helpers.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

using namespace isph;

namespace
{

std::string dambreak_case()
{
    std::ifstream in(std::string(ISPH_SOURCE_DIR) + "/cases/dambreak_2d.toml");
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

const char* const parts[] = {"pressure", "viscous", "collision", "guard"};

/// Largest |total - sum of parts| over the rows, each in units of its own rounding bound: a
/// value written with 9 significant digits (%.9g) is within 5e-9 of its magnitude, so the
/// printed total and parts may differ by 5e-9 (|total| + sum |part|) while the sums in memory
/// agree to round-off (1e-16 relative). A result <= 1 is that; a missing part is > 1e3 here.
double worst_mismatch(const std::map<std::string, std::vector<double>>& f, const std::string& c)
{
    const auto& total = f.at("tank_" + c + "_N_per_m");
    double worst = 0;
    for (std::size_t r = 0; r < total.size(); ++r)
    {
        double sum = 0, scale = std::abs(total[r]);
        for (const char* p : parts)
        {
            const double v = f.at("tank_" + c + "_" + p + "_N_per_m")[r];
            sum += v;
            scale += std::abs(v);
        }
        if (scale > 0)
            worst = std::max(worst, std::abs(total[r] - sum) / (5e-9 * scale));
    }
    return worst;
}

double largest(const std::vector<double>& v)
{
    double m = 0;
    for (double x : v)
        m = std::max(m, std::abs(x));
    return m;
}

} // namespace

TEST(BodyLoadParts, PartsAddUpToTheTotalAndCollisionsOffGiveNoCollisionPart)
{
    // The collision step is off by default; on, at 0.8 dp, it also presses particles onto the
    // walls where the guard holds them.
    const std::vector<std::string> common = {"case.end_time=0.6", "output.vtk_interval=0",
                                             "wall.tank.measure_force=true"};
    auto on_overrides = common;
    on_overrides.push_back("collision.distance=0.8");
    const std::string on =
        physics_test::run_case_text(dambreak_case(), "load_parts_on", on_overrides);
    auto off_overrides = common;
    off_overrides.push_back("collision.distance=0");
    const std::string off =
        physics_test::run_case_text(dambreak_case(), "load_parts_off", off_overrides);

    const auto f_on = physics_test::read_csv(on + "/forces.csv");
    const auto f_off = physics_test::read_csv(off + "/forces.csv");
    ASSERT_GT(f_on.at("time_s").size(), 30u);
    for (const std::string c : {"fx", "fz"})
    {
        EXPECT_LE(worst_mismatch(f_on, c), 1.0) << c;
        EXPECT_LE(worst_mismatch(f_off, c), 1.0) << c;
        // The run exercises the parts: collisions load the bed from the start of the collapse
        // (from 0.05 s), the guard holds particles off the bed (fz) and a vertical wall (fx, from
        // 0.29 s); above 1 N/m each (measured 152-457 and 10-60 N/m at most by 0.6 s).
        EXPECT_GT(largest(f_on.at("tank_" + c + "_collision_N_per_m")), 1.0) << c;
        // Without the collision step its part is exactly zero in every row.
        EXPECT_EQ(largest(f_off.at("tank_" + c + "_collision_N_per_m")), 0.0) << c;
    }
    EXPECT_GT(largest(f_on.at("tank_fx_guard_N_per_m")), 1.0);
    EXPECT_GT(largest(f_on.at("tank_fz_guard_N_per_m")), 1.0);
}
