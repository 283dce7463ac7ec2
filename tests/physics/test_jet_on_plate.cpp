// A 2D jet on a plate (issue 24's load budget): a free slab of water b = 0.05 m thick moving at
// u = 2 m/s, without gravity, strikes a wide plate at right angles and leaves along it. While
// the slab feeds it, the steady force is the momentum flux, F = rho u^2 b per metre of width
// (the outflow along the plate carries no momentum normal to it), and the load's parts add up
// to the total.
#include "run_helpers.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

using namespace isph;

namespace
{

// The slab runs from x = 0.2 to 1.2 m; its front reaches the plate (x = 1.3 m) at 0.05 s, its
// tail at 0.55 s. The plate and the tank are 2 m high, so the sheets along the plate reach the
// tank's corners only after 0.5 s. Slip walls: no shear on the plate.
const char* jet = R"(
[case]
name = "jet_on_plate"
dimensions = 2
end_time = 0.45
[fluid]
gravity = [0.0, 0.0]
[particles]
spacing = 0.005
[time]
cfl = 0.2
max_dt = 0.001
[boundary]
slip_ratio = 1.0
[[fluid_region]]
box = { min = [0.2, 0.975], max = [1.2, 1.025] }
velocity = [2.0, 0.0]
[[wall]]
name = "plate"
box = { min = [1.3, 0.0], max = [1.4, 2.0] }
side = "outside"
measure_force = true
[[wall]]
name = "tank"
box = { min = [0.0, 0.0], max = [1.3, 2.0] }
side = "inside"
[output]
vtk_interval = 0.0
series_interval = 0.001
)";

} // namespace

TEST(JetOnPlate, SteadyForceIsTheMomentumFluxAndThePartsAddUp)
{
    const std::string out = physics_test::run_case_text(jet, "jet_on_plate");
    const auto f = physics_test::read_csv(out + "/forces.csv");
    const auto& t = f.at("time_s");
    const double rho = 1000, u = 2.0, b = 0.05, flux = rho * u * u * b; // 200 N/m
    // Steady window: from three transit times of the slab's thickness past the first contact
    // (0.05 + 3 b / u ~ 0.13 s; the impact transient) to 0.45 s, before the sheets turn at the
    // tank's corners.
    const double fx = physics_test::time_mean(t, f.at("plate_fx_N_per_m"), 0.15, 0.45);
    std::printf("jet on plate: F_x %.2f N/m against rho u^2 b = %.2f N/m (%+.2f %%)\n", fx, flux,
                100 * (fx - flux) / flux);
    RecordProperty("fx_over_flux", std::to_string(fx / flux));
    // Issue 24: within 3 % (measured -1.4 %).
    EXPECT_NEAR(fx, flux, 0.03 * flux);
    // The parts add up to the total in every row, within the CSV's 9 significant digits.
    const char* parts[] = {"pressure", "viscous", "collision", "guard"};
    for (std::size_t r = 0; r < t.size(); ++r)
    {
        double sum = 0, scale = std::abs(f.at("plate_fx_N_per_m")[r]);
        for (const char* p : parts)
        {
            const double v = f.at(std::string("plate_fx_") + p + "_N_per_m")[r];
            sum += v;
            scale += std::abs(v);
        }
        ASSERT_LE(std::abs(f.at("plate_fx_N_per_m")[r] - sum), 5e-9 * scale + 1e-300) << r;
    }
}
