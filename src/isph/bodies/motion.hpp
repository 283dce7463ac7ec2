// bodies: prescribed rigid translations of a wall (docs/bodies.md): constant velocity over a time
// window, a piecewise-linear table of time and displacement, or a sinusoid (a piston wave
// maker). Each law gives the displacement from the set-up position, the velocity and the
// acceleration at any time.
#pragma once

#include "isph/core/types.hpp"

#include <vector>

namespace isph::bodies
{

/// A prescribed translation d(t) from the body's set-up position. Before `start_time` the body
/// is at rest at d = 0; after `end_time` at rest where the law left it. A table's window is its
/// first to its last time (start_time, end_time are set to them).
template <int Dim> struct PrescribedMotion
{
    enum class Law
    {
        constant_velocity, ///< d = velocity (t - start_time)
        table,             ///< d linear between the rows (times strictly increasing)
        /// d = amplitude (sin(2 pi (t - start_time) / period + phase) - sin(phase))
        sinusoid,
    } law = Law::constant_velocity;
    Real start_time = 0;                   ///< s
    Real end_time = 0;                     ///< s; the law's end (infinity: never)
    Vec<Dim> velocity = Vec<Dim>::Zero();  ///< m/s (constant_velocity)
    std::vector<Real> times;               ///< s (table), strictly increasing
    std::vector<Vec<Dim>> displacements;   ///< m (table), one per time
    Vec<Dim> amplitude = Vec<Dim>::Zero(); ///< m (sinusoid)
    Real period = 1;                       ///< s (sinusoid)
    Real phase = 0;                        ///< rad (sinusoid)

    /// m, displacement from the set-up position at time t.
    Vec<Dim> displacement(Real t) const;
    /// m/s at time t (a table's velocity is its segment's slope; at a row, the next segment's).
    Vec<Dim> velocity_at(Real t) const;
    /// m/s^2 at time t (zero on a table's segments and in constant-velocity motion).
    Vec<Dim> acceleration_at(Real t) const;
};

} // namespace isph::bodies
