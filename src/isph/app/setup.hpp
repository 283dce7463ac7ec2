// app: particle set-up from a case: shapes, fluid fill, wall layers, bodies and the domain.
#pragma once

#include "isph/bodies/rigid_world.hpp"
#include "isph/bodies/wall_body.hpp"
#include "isph/geometry/shape.hpp"
#include "isph/io/case_config.hpp"
#include "isph/particles/particle_set.hpp"

#include <memory>
#include <optional>
#include <vector>

namespace isph::app
{

/// A [[probe]] on a wall's surface: the surface point nearest to its position and the wall's
/// unit normal there, into the fluid.
template <int Dim> struct WallProbe
{
    std::size_t wall = 0;
    Vec<Dim> point = Vec<Dim>::Zero();
    Vec<Dim> normal = Vec<Dim>::Zero();
};

/// Everything the time loop starts from.
template <int Dim> struct Setup
{
    particles::ParticleSet<Dim> ps;
    std::vector<std::unique_ptr<geometry::Shape<Dim>>> wall_shapes; ///< one per [[wall]]
    std::vector<bool> wall_fluid_inside;                            ///< container?
    /// One per [[wall]], as set up. A run moves them, with rigid_world, into its scheme's
    /// bodies::BodySet, from then on their only owner; this vector is then empty.
    std::vector<bodies::WallBody<Dim>> bodies;
    Vec<Dim> domain_lo = Vec<Dim>::Zero();
    Vec<Dim> domain_hi = Vec<Dim>::Zero();
    Real front_origin_x = 0;               ///< m
    Real fluid_z_min = 0, fluid_z_max = 0; ///< m, initial fluid vertical extent
    /// m, the lowest wall surface (bottom of every wall shape's bounds; the initial fluid's
    /// bottom without walls): the datum of the potential energy in series.csv.
    Real datum_z = 0;
    /// Per [[probe]]: its wall sensor, if it names a wall.
    std::vector<std::optional<WallProbe<Dim>>> wall_probes;
    /// Lattice points of the fluid regions left out for lying on a wall's solid side or surface.
    long dropped_near_wall = 0;
    /// The free walls' rigid bodies, supports and bed (null without free walls), handed to the
    /// scheme with `bodies`; rigid sub-steps per fluid step.
    std::unique_ptr<bodies::RigidWorld> rigid_world;
    int rigid_substeps = 1;
};

/// Build the particles of a case (mass and density are set by the caller from the scheme).
/// Throws InputError naming the file, line and key for geometry errors.
template <int Dim> Setup<Dim> build_setup(const io::CaseConfig& config);

/// Bed elevation under a gauge: where the vertical line through x (3D: and y), followed up
/// from domain_lo, first enters the fluid side of every wall not removed (above an open-top
/// container counts as its fluid side), from the walls' exact shapes at the pose `bodies` (the
/// scheme's) give them now; NaN when the line is solid up to domain_hi. Exact at horizontal
/// faces, within `tol` (> 0) at slanted ones.
template <int Dim>
Real bed_elevation(const Setup<Dim>& setup, const std::vector<bodies::WallBody<Dim>>& bodies,
                   const io::CaseConfig& config, Real x, Real y, Real tol);

/// Fluid particles on the solid side of the walls' surfaces.
struct WallPenetration
{
    long inside = 0;     ///< on the solid side of a surface, by any depth
    long leaked = 0;     ///< deeper than `leak_depth`: among the wall particles, through the wall
    int worst_wall = -1; ///< the wall holding most of the leaked ones (-1: none)
};

/// Count the fluid particles on the solid side of a wall surface, and those deeper than
/// `leak_depth` (m): a particle a fraction of dp across the surface is the wall guard's margin,
/// one deeper than dp / 2 sits among the wall particles and has leaked. `bodies` (the scheme's)
/// say which walls are removed and where a moving one is.
template <int Dim>
WallPenetration count_particles_inside_walls(const Setup<Dim>& setup,
                                             const std::vector<bodies::WallBody<Dim>>& bodies,
                                             const particles::ParticleSet<Dim>& ps,
                                             Real leak_depth);

} // namespace isph::app
