// A gate that moves by a prescribed law (issue 25): held shut it holds the water back (no
// particle passes it); lifted at 1 m/s it releases the column later than a gate removed at once,
// so the bore reaches a gauge downstream later.
#include "run_helpers.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>

using namespace isph;

namespace
{

// A 0.4 m x 0.3 m reservoir behind a 0.03 m thick gate (x = 0.40 to 0.43 m, 0.45 m high) in a
// 2.0 m tank; gauge G1 at x = 1.2 m.
const std::string gate_case = R"(
[case]
name = "gate"
dimensions = 2
end_time = 0.6
[particles]
spacing = 0.01
[time]
cfl = 0.2
max_dt = 0.002
[boundary]
slip_ratio = 1.0
[[fluid_region]]
box = { min = [0.0, 0.0], max = [0.4, 0.3] }
[[wall]]
name = "tank"
box = { min = [0.0, 0.0], max = [2.0, 0.6] }
side = "inside"
open_top = true
[[wall]]
name = "gate"
box = { min = [0.4, 0.0], max = [0.43, 0.45] }
side = "outside"
[[gauge]]
name = "G1"
x = 1.2
[output]
vtk_interval = 0
series_interval = 0.001
)";

} // namespace

TEST(MovingGate, HeldShutTheWaterStaysBehindIt)
{
    // The gate is prescribed to rise only after the run's end: it stays at x = 0.40 m. The
    // front (leading edge of the water, series.csv front_x_m) must stay behind the gate's face:
    // at most half a spacing past the last particle column's centre (0.395 m).
    const std::string out = physics_test::run_case_text(
        gate_case, "gate_shut",
        {"case.end_time=0.4", "wall.gate.motion=prescribed",
         "wall.gate.motion_law=constant_velocity", "wall.gate.motion_velocity=[0, 1]",
         "wall.gate.motion_start=1.0"});
    const auto series = physics_test::read_csv(out + "/series.csv");
    const auto& front = series.at("front_x_m");
    ASSERT_FALSE(front.empty());
    const double worst = *std::max_element(front.begin(), front.end());
    EXPECT_LE(worst, 0.40 + 1e-9) << "water passed the gate held shut";
    const auto s = physics_test::summary_of(out);
    EXPECT_EQ(s["walls"]["max_fluid_particles_leaked"], 0);
    EXPECT_TRUE(s["gauges"]["G1"]["arrival_time_s"].is_null()) << "water reached G1";
}

TEST(MovingGate, LiftedAtOneMetrePerSecondTheBoreArrivesLater)
{
    // Removed at once (remove_at = 0) against lifted at 1 m/s from t = 0 (0.5 m in 0.5 s): the
    // lifted gate opens the 0.3 m column over 0.3 s, so the front leaves later and G1 sees it
    // later. 10 ms is ten series samples, well above the arrival's sampling resolution.
    const std::string removed =
        physics_test::run_case_text(gate_case, "gate_removed", {"wall.gate.remove_at=0"});
    const std::string lifted = physics_test::run_case_text(
        gate_case, "gate_lifted",
        {"wall.gate.motion=prescribed", "wall.gate.motion_law=constant_velocity",
         "wall.gate.motion_velocity=[0, 1]", "wall.gate.motion_end=0.5"});
    const auto a_removed = physics_test::summary_of(removed)["gauges"]["G1"]["arrival_time_s"];
    const auto a_lifted = physics_test::summary_of(lifted)["gauges"]["G1"]["arrival_time_s"];
    ASSERT_FALSE(a_removed.is_null()) << "the bore never reached G1 with the gate removed";
    ASSERT_FALSE(a_lifted.is_null()) << "the bore never reached G1 with the gate lifted";
    RecordProperty("arrival_removed_s", std::to_string(a_removed.get<double>()));
    RecordProperty("arrival_lifted_s", std::to_string(a_lifted.get<double>()));
    std::printf("moving gate: G1 arrival %.4f s removed at once, %.4f s lifted at 1 m/s\n",
                a_removed.get<double>(), a_lifted.get<double>());
    EXPECT_GT(a_lifted.get<double>(), a_removed.get<double>() + 0.01);
    EXPECT_EQ(physics_test::summary_of(lifted)["walls"]["max_fluid_particles_leaked"], 0);
    // bodies.csv: the gate's reference point (its centroid, z = 0.225 m at rest) rises at 1 m/s
    // until 0.5 s, then rests; printed with 9 significant digits.
    const auto bodies = physics_test::read_csv(lifted + "/bodies.csv");
    const auto& t = bodies.at("time_s");
    ASSERT_FALSE(t.empty());
    for (std::size_t k = 0; k < t.size(); ++k)
    {
        EXPECT_NEAR(bodies.at("gate_z_m")[k], 0.225 + std::min(t[k], 0.5), 1e-8) << t[k];
        EXPECT_NEAR(bodies.at("gate_x_m")[k], 0.415, 1e-8);
        EXPECT_EQ(bodies.at("gate_vz_m_s")[k], t[k] < 0.5 ? 1.0 : 0.0) << t[k];
    }
}
