// app::bed_elevation, the bed under a gauge (the lowest point of its vertical line on the fluid
// side of every wall): a tank's floor, a step standing on it, a girder above it, a slanted ramp,
// a gate before and after its removal, a girder moved and turned onto the floor, and a 3D
// open-top flume whose obstacle spans only part of the width.
#include "isph/app/setup.hpp"
#include "isph/io/case_file.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

using namespace isph;

namespace
{

const std::string flume_2d = R"(
[case]
name = "bed"
dimensions = 2
end_time = 0.1
[particles]
spacing = 0.01
[time]
dt = 0.001
[[fluid_region]]
box = { min = [0.0, 0.0], max = [0.3, 0.2] }
[[wall]]
name = "tank"
box = { min = [0.0, 0.0], max = [1.6, 0.6] }
side = "inside"
[[wall]]
name = "step"
box = { min = [0.8, 0.0], max = [1.0, 0.05] }
side = "outside"
[[wall]]
name = "ramp"
polygon = [[1.1, 0.0], [1.5, 0.0], [1.5, 0.1]]
side = "outside"
[[wall]]
name = "gate"
box = { min = [0.4, 0.0], max = [0.42, 0.6] }
side = "outside"
remove_at = 0.05
[[wall]]
name = "girder"
box = { min = [0.6, 0.2], max = [0.7, 0.25] }
side = "outside"
)";

// Tolerance of the search: the step up ends when the point lies at most this deep in a solid.
constexpr Real tol = 1e-12;

} // namespace

TEST(BedElevation, FloorStepRampAndGate)
{
    const auto config = io::parse_case_string(flume_2d, "bed.toml");
    auto setup = app::build_setup<2>(config);
    // Horizontal faces are reached in one step from below: exact but for the rounding of
    // z_lo + (0 - z_lo).
    EXPECT_NEAR(app::bed_elevation<2>(setup, setup.bodies, config, 0.6, 0, tol), 0.0, 1e-15);
    EXPECT_NEAR(app::bed_elevation<2>(setup, setup.bodies, config, 0.9, 0, tol), 0.05, 1e-15);
    // An obstacle clear of the floor (a girder) leaves the floor as the bed.
    EXPECT_NEAR(app::bed_elevation<2>(setup, setup.bodies, config, 0.65, 0, tol), 0.0, 1e-15);
    // The ramp's top face z = 0.25 (x - 1.1): steps of the distance to a 14-degree face close
    // the gap geometrically, to within tol / cos(14 deg).
    EXPECT_NEAR(app::bed_elevation<2>(setup, setup.bodies, config, 1.3, 0, tol), 0.05, 1e-11);
    // The gate fills its line up to the closed tank's lid, and the line runs in the tank's solid
    // above it: no bed; once the gate is removed, the floor.
    EXPECT_TRUE(std::isnan(app::bed_elevation<2>(setup, setup.bodies, config, 0.41, 0, tol)));
    setup.bodies[3].removed = true;
    EXPECT_NEAR(app::bed_elevation<2>(setup, setup.bodies, config, 0.41, 0, tol), 0.0, 1e-15);
}

TEST(BedElevation, FollowsAMovedAndTurnedWall)
{
    const auto config = io::parse_case_string(flume_2d, "bed.toml");
    auto setup = app::build_setup<2>(config);
    auto& girder = setup.bodies[4];
    // Lowered by 0.2 m onto the floor: the bed under it is its top face.
    girder.displacement = Vec<2>(0, -0.2);
    EXPECT_NEAR(app::bed_elevation<2>(setup, setup.bodies, config, 0.65, 0, tol), 0.05, 1e-15);
    // Turned a quarter about its centre (0.65, 0.225) and lowered by 0.175 m: it stands on the
    // floor 0.05 m wide and 0.1 m high, over x in [0.625, 0.675]. cos(pi/2) rounds to 6e-17,
    // far below the 1e-15 asked.
    girder.rotating = true;
    girder.rotation_centre = Vec<2>(0.65, 0.225);
    girder.rotation << 0, -1, 1, 0;
    girder.displacement = Vec<2>(0, -0.175);
    EXPECT_NEAR(app::bed_elevation<2>(setup, setup.bodies, config, 0.65, 0, tol), 0.1, 1e-15);
    EXPECT_NEAR(app::bed_elevation<2>(setup, setup.bodies, config, 0.69, 0, tol), 0.0, 1e-15);
}

TEST(BedElevation, ThreeDimensionsTakeTheGaugesY)
{
    const std::string flume_3d = R"(
[case]
name = "bed3d"
dimensions = 3
end_time = 0.1
[particles]
spacing = 0.02
[time]
dt = 0.001
[[fluid_region]]
box = { min = [0.0, 0.0, 0.0], max = [0.2, 0.2, 0.1] }
[[wall]]
name = "flume"
box = { min = [0.0, 0.0, 0.0], max = [1.0, 0.2, 0.3] }
side = "inside"
open_top = true
[[wall]]
name = "block"
box = { min = [0.5, 0.0, 0.0], max = [0.7, 0.1, 0.08] }
side = "outside"
)";
    const auto config = io::parse_case_string(flume_3d, "bed3d.toml");
    const auto setup = app::build_setup<3>(config);
    EXPECT_NEAR(app::bed_elevation<3>(setup, setup.bodies, config, 0.6, 0.05, tol), 0.08, 1e-15);
    EXPECT_NEAR(app::bed_elevation<3>(setup, setup.bodies, config, 0.6, 0.15, tol), 0.0, 1e-15);
    // Beside the open-top flume (in the domain's margin) the line leaves its solid at its top.
    EXPECT_NEAR(app::bed_elevation<3>(setup, setup.bodies, config, 1.05, 0.1, tol), 0.3, 1e-15);
}
