// The set-up's checks of a case (issue 27): the leak count (fluid particles on a wall's solid
// side, and those deeper than dp / 2), an obstacle thinner than the spacing, a point probe in a
// solid, and wall layers that do not fill the kernel support. Each refusal names the key.
#include "isph/app/setup.hpp"
#include "isph/core/error.hpp"
#include "isph/io/case_file.hpp"

#include <gtest/gtest.h>

#include <string>

using namespace isph;

namespace
{

const std::string tank = R"(
[case]
name = "checks"
dimensions = 2
end_time = 0.1
[particles]
spacing = 0.02
[time]
dt = 0.001
[[fluid_region]]
box = { min = [0.0, 0.0], max = [0.3, 0.2] }
[[wall]]
name = "tank"
box = { min = [0.0, 0.0], max = [1.6, 0.6] }
side = "inside"
[[wall]]
name = "plate"
box = { min = [0.8, 0.0], max = [0.84, 0.3] }
side = "outside"
)";

std::string message_of(const std::string& text, const std::vector<std::string>& overrides)
{
    try
    {
        const auto config = io::parse_case_string(text, "checks.toml", overrides);
        (void)app::build_setup<2>(config);
    }
    catch (const InputError& e)
    {
        return e.what();
    }
    return "no error";
}

} // namespace

TEST(SetupChecks, CountsParticlesInsideAndThroughWalls)
{
    const auto config = io::parse_case_string(tank, "checks.toml");
    auto setup = app::build_setup<2>(config);
    auto& ps = setup.ps;
    const Real dp = config.spacing;
    ASSERT_GT(ps.n_fluid, 3);
    auto nothing = app::count_particles_inside_walls<2>(setup, setup.bodies, ps, 0.5 * dp);
    EXPECT_EQ(nothing.inside, 0);
    EXPECT_EQ(nothing.leaked, 0);
    EXPECT_EQ(nothing.worst_wall, -1);
    // One particle a quarter dp into the plate (the guard's margin: inside, not leaked), one in
    // the plate's middle (0.02 m = dp deep: leaked), one below the tank's floor by 0.7 dp.
    ps.position[0] = Vec<2>(0.8 + 0.25 * dp, 0.1);
    ps.position[1] = Vec<2>(0.82, 0.1);
    ps.position[2] = Vec<2>(0.5, -0.7 * dp);
    const auto p = app::count_particles_inside_walls<2>(setup, setup.bodies, ps, 0.5 * dp);
    EXPECT_EQ(p.inside, 3);
    EXPECT_EQ(p.leaked, 2);
    // One leaked particle in each wall: the first wall with the most is named.
    EXPECT_EQ(p.worst_wall, 0);
    ps.position[3] = Vec<2>(0.82, 0.2);
    EXPECT_EQ(app::count_particles_inside_walls<2>(setup, setup.bodies, ps, 0.5 * dp).worst_wall,
              1);
    // A removed wall holds nothing.
    setup.bodies[1].removed = true;
    EXPECT_EQ(app::count_particles_inside_walls<2>(setup, setup.bodies, ps, 0.5 * dp).leaked, 1);
}

TEST(SetupChecks, RefusesAnObstacleThinnerThanTheSpacing)
{
    // 0.005 m at dp 0.02 m: no lattice point lies in it, so it would hold no wall particle.
    const std::string m = message_of(tank, {"wall.plate.box={min=[0.8,0.0],max=[0.805,0.3]}"});
    EXPECT_NE(m.find("obstacle 'plate' is about 0.00"), std::string::npos) << m;
    EXPECT_NE(m.find("thinner than the particle spacing dp = 0.02 m"), std::string::npos) << m;
    EXPECT_NE(m.find("checks.toml:"), std::string::npos) << m;
    // Exactly dp thick is accepted (one layer fits).
    EXPECT_EQ(message_of(tank, {"wall.plate.box={min=[0.8,0.0],max=[0.82,0.3]}"}), "no error");
}

TEST(SetupChecks, RefusesAPointProbeInASolid)
{
    const std::string probe = "\n[[probe]]\nname = \"P\"\nposition = [0.82, 0.1]\n";
    const std::string m = message_of(tank + probe, {});
    EXPECT_NE(m.find("probe 'P' at (0.82, 0.1) lies 0.02 m inside the solid of wall 'plate'"),
              std::string::npos)
        << m;
    EXPECT_NE(m.find("probe[0].position"), std::string::npos) << m;
    // The same point as a sensor of the plate's surface is valid.
    EXPECT_EQ(message_of(tank + probe + "wall = \"plate\"\n", {}), "no error");
    // In the water: valid.
    EXPECT_EQ(message_of(tank + "\n[[probe]]\nname = \"P\"\nposition = [0.1, 0.1]\n", {}),
              "no error");
}

TEST(SetupChecks, WallLayersMustFillTheKernelSupport)
{
    // h = 1.2 dp: the support reaches 2.4 dp, so 3 layers at least.
    std::string m = message_of(tank, {"boundary.wall_layers=2"});
    EXPECT_NE(m.find("key 'boundary.wall_layers'"), std::string::npos) << m;
    EXPECT_NE(m.find("3 to 8 layers are needed"), std::string::npos) << m;
    EXPECT_EQ(message_of(tank, {"boundary.wall_layers=3"}), "no error");
    // A larger h needs more: at h = 1.6 dp the default 3 layers are refused, naming h.
    m = message_of(tank, {"particles.smoothing_ratio=1.6"});
    EXPECT_NE(m.find("key 'particles.smoothing_ratio'"), std::string::npos) << m;
    EXPECT_NE(m.find("4 to 8 layers are needed"), std::string::npos) << m;
}

TEST(SetupChecks, AFluidRegionFillsAroundObstaclesOnlyWhenAsked)
{
    // The fluid box reaching over the plate (x 0.8 to 0.84) is refused, naming the wall; with
    // around_obstacles = true the plate's solid is left out of it and the rest is fluid.
    const std::vector<std::string> wide{"fluid_region[0].box={min=[0.0,0.0],max=[1.2,0.2]}"};
    EXPECT_NE(message_of(tank, wide).find("fluid region overlaps wall 'plate'"), std::string::npos);
    auto around = wide;
    around.push_back("fluid_region[0].around_obstacles=true");
    EXPECT_EQ(message_of(tank, around), "no error");
    const auto config = io::parse_case_string(tank, "checks.toml", around);
    const auto setup = app::build_setup<2>(config);
    const Real dp = config.spacing;
    for (Index i = 0; i < setup.ps.n_fluid; ++i)
    {
        const Real x = setup.ps.position[us(i)][0];
        EXPECT_FALSE(x > 0.8 && x < 0.84) << "fluid particle inside the plate at x = " << x;
    }
    // The box holds (1.2 / dp) (0.2 / dp) lattice points; the plate's 2 x 10 are left out.
    EXPECT_EQ(setup.ps.n_fluid, static_cast<Index>(std::lround(1.2 / dp * 0.2 / dp)) - 2 * 10);
}
