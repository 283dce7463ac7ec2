// scheme: the time step, fixed or adaptive from the CFL, viscous and gravity limits
// (docs/theory.md, "Time step").
#pragma once

#include "isph/core/types.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

namespace isph::scheme
{

/// The case's time-step settings ([time] and the viscosity they limit against).
struct TimeStepControl
{
    std::optional<Real> fixed_dt; ///< s; set: every step takes it
    Real cfl = 0.2;               ///< Courant number of the adaptive step
    Real max_dt = 1e-3;           ///< s, cap of the adaptive step
    Real nu = 0;                  ///< m^2/s, kinematic viscosity
    Real viscous_number = 0.125;  ///< dt nu / h^2 limit
};

/// dt = min(max_dt, cfl h / |u|_max, viscous_number h^2 / nu, cfl sqrt(h / |g|)), or the fixed
/// step.
template <int Dim>
Real time_step(const TimeStepControl& c, const Vec<Dim>& gravity, Real h, Real max_speed)
{
    if (c.fixed_dt)
        return *c.fixed_dt;
    Real dt = c.max_dt;
    if (max_speed > 0)
        dt = std::min(dt, c.cfl * h / max_speed);
    if (c.nu > 0)
        dt = std::min(dt, c.viscous_number * h * h / c.nu);
    Real g = 0;
    for (int d = 0; d < Dim; ++d)
        g += gravity[d] * gravity[d];
    g = std::sqrt(g);
    if (g > 0)
        dt = std::min(dt, c.cfl * std::sqrt(h / g));
    return dt;
}

} // namespace isph::scheme
