// measure: water-level gauges, bore-front position and pressure probes. Reads particle state
// and a binned grid; does not know how the step was made.
#pragma once

#include "isph/neighbors/cell_grid.hpp"
#include "isph/particles/particle_set.hpp"
#include "isph/sph/kernels.hpp"

#include <limits>
#include <vector>

namespace isph::measure
{

/// Free-surface elevation at a vertical line through (x[, y]): the highest z at which the fluid
/// colour function c(x) = sum_j V_j W(x - x_j) (fluid only) reaches 1/2, found on a vertical
/// scan of step dp/4 between z_lo and z_hi. NaN when no point reaches 1/2 (dry gauge).
template <int Dim>
Real gauge_level(const particles::ParticleSet<Dim>& ps, const neighbors::CellGrid<Dim>& grid,
                 const sph::Kernel<Dim>& kernel, Real x, Real y, Real z_lo, Real z_hi, Real dp);

/// Water depth on a gauge's line: `level` (gauge_level, NaN = dry) above the bed elevation
/// `bed_z`, never negative; 0 when dry, NaN when there is no bed (the line lies in a solid).
Real gauge_depth(Real level, Real bed_z);

/// A gauge's arrival by depth: the first time its water depth reaches `threshold`, linearly
/// interpolated between the sample before (a dry sample counts as depth 0) and the first sample
/// at or above the threshold; the first sample itself when there is no sample before it. The
/// members are the whole state (checkpoints store them).
struct DepthArrival
{
    Real arrival_time = std::numeric_limits<Real>::quiet_NaN(); ///< s; NaN: not yet
    Real previous_time = std::numeric_limits<Real>::quiet_NaN();
    Real previous_depth = std::numeric_limits<Real>::quiet_NaN(); ///< NaN: no usable sample
    /// The samples before the next one are unknown (a restart from a checkpoint without this
    /// state): a first sample already at the threshold arrived at an unknown time, and the
    /// arrival stays NaN (`missed`).
    bool history_unknown = false;
    bool missed = false;

    /// Take the sample (t, depth); depth NaN (no bed) is no usable sample.
    void sample(Real t, Real depth, Real threshold);
};

/// Pressure at a point by Shepard interpolation over fluid and wall particles; NaN when the
/// fluid share of the support, sum_fluid V_j W, is below `min_fluid_support` (dry probe).
template <int Dim>
Real probe_pressure(const particles::ParticleSet<Dim>& ps, const neighbors::CellGrid<Dim>& grid,
                    const sph::Kernel<Dim>& kernel, const Vec<Dim>& x, Real min_fluid_support);

/// Leading edge of the water connected to the bulk: fluid particles are binned in x columns of
/// width dp (3D: x-y columns); a column is wet when count * dp >= min_depth (its depth estimate,
/// 2D) or, in 3D, when some x-y column reaches it. From the wet bin nearest to `start_x`, walk
/// downstream (+x) while wet bins follow with gaps of at most one bin; the front is the largest
/// particle x in the last wet bin. Spray beyond a gap is ignored. NaN with no wet bin.
template <int Dim>
Real front_position(const particles::ParticleSet<Dim>& ps, Real dp, Real min_depth, Real start_x);

} // namespace isph::measure
