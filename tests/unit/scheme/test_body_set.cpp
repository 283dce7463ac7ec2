// bodies::BodySet::save and restore, the roll-back an abort checkpoints from: a
// free box falling in a tank is saved, stepped and restored, and the step from the restored
// state repeats the first to the bit (poses, kinematics, the rigid world's state).
#include "isph/app/case_to_scheme.hpp"
#include "isph/app/setup.hpp"
#include "isph/io/case_file.hpp"
#include "isph/scheme/isph_scheme.hpp"
#include "scheme_test_support.hpp"

#include <gtest/gtest.h>

using namespace isph;

namespace
{

// A shallow pool at the bottom of a tank and a free box 0.2 m above it: the box falls freely
// through the first steps.
const char* tank = R"(
[case]
name = "body_state"
dimensions = 2
end_time = 0.01
[particles]
spacing = 0.01
[time]
dt = 0.001
[[fluid_region]]
box = { min = [0.0, 0.0], max = [0.6, 0.05] }
[[wall]]
name = "tank"
box = { min = [0.0, 0.0], max = [0.6, 0.6] }
side = "inside"
open_top = true
[[wall]]
name = "box"
box = { min = [0.2, 0.25], max = [0.4, 0.35] }
side = "outside"
motion = "free"
density = 800.0
)";

} // namespace

TEST(BodySet, RestoredStateRepeatsTheStepToTheBit)
{
    const auto config = io::parse_case_string(tank, "body_state.toml");
    auto setup = app::build_setup<2>(config);
    scheme::IsphScheme<2> scheme(app::parameters_of<2>(config, setup),
                                 bodies::BodySet<2>(std::move(setup.bodies),
                                                    std::move(setup.rigid_world),
                                                    setup.rigid_substeps));
    auto& ps = setup.ps;
    test::set_rest_mass_and_density(ps, scheme, config.density);
    const Real dt = 0.001;
    scheme.step(ps, 0, dt);
    bodies::BodySet<2>::State saved;
    scheme.body_set().save(saved);
    const auto ps_saved = ps;
    const auto& box = scheme.bodies()[1];
    ASSERT_GE(box.free_index, 0);
    const Vec<2> d0 = box.displacement;

    scheme.step(ps, dt, dt);
    const Vec<2> d1 = box.displacement, v1 = box.velocity;
    const auto r1 = scheme.rigid_world()->state(box.free_index);
    // Free fall over one step moves it by about g dt^2 (the fluid is 0.2 m below).
    ASSERT_LT(d1[1], d0[1]);

    scheme.body_set().restore(saved);
    EXPECT_EQ(scheme.bodies()[1].displacement, d0);
    EXPECT_EQ(scheme.rigid_world()->state(box.free_index).centre_of_mass,
              saved.rigid[static_cast<std::size_t>(box.free_index)].centre_of_mass);
    ps = ps_saved;
    scheme.step(ps, dt, dt);
    EXPECT_EQ(scheme.bodies()[1].displacement, d1);
    EXPECT_EQ(scheme.bodies()[1].velocity, v1);
    const auto r2 = scheme.rigid_world()->state(box.free_index);
    EXPECT_EQ(r2.centre_of_mass, r1.centre_of_mass);
    EXPECT_EQ(r2.velocity, r1.velocity);
    EXPECT_EQ(r2.orientation.coeffs(), r1.orientation.coeffs());
}

TEST(BodySet, RefusesAStateOfOtherBodies)
{
    const auto config = io::parse_case_string(tank, "body_state.toml");
    auto setup = app::build_setup<2>(config);
    scheme::IsphScheme<2> scheme(app::parameters_of<2>(config, setup), std::move(setup.bodies));
    bodies::BodySet<2>::State empty;
    EXPECT_THROW(scheme.body_set().restore(empty), std::invalid_argument);
}
