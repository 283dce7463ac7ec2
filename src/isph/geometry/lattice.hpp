// geometry: particles on the global lattice x = origin + (k + 1/2) dp, and wall layers.
#pragma once

#include "isph/geometry/shape.hpp"

#include <vector>

namespace isph::geometry
{

/// Lattice points (cell centres of the global dp lattice anchored at the origin, so that walls
/// at multiples of dp are met exactly) inside the box [lo, hi], bounds included with a tolerance
/// of 1e-9 dp; lexicographic order, x fastest. Throws isph::InputError if dp <= 0.
template <int Dim>
std::vector<Vec<Dim>> lattice_points_in_box(const Vec<Dim>& lo, const Vec<Dim>& hi, Real dp);

/// A wall particle: its position, the closest point of the wall surface, the unit normal into
/// the fluid, its distance to the surface, and its marker (mirror image through the closest
/// surface point, x_v = 2 x_s - x_w: founding paper's virtual marker; at convex corners this is
/// the point mirror through the corner, the documented corner treatment).
template <int Dim> struct WallParticle
{
    Vec<Dim> position;
    Vec<Dim> surface_point;
    Vec<Dim> wall_normal;
    Real wall_distance = 0;
    Vec<Dim> marker;
};

/// Wall particles of a shape: lattice points on the solid side of the surface whose distance
/// to the surface is below layers * dp. `fluid_inside` = true for a container (solid side =
/// outside the shape), false for an obstacle (solid side = inside). `open_top`: container
/// without lid (no wall particles above the shape's max z).
/// The distance is the Euclidean distance to the surface, also at corners (outside a convex
/// corner it is the distance to the corner itself, so the layers are rounded there).
/// Tolerance 1e-9 dp: a point is kept if 1e-9 dp < depth < layers * dp + 1e-9 dp, so points
/// lying on the surface are not wall particles, and points at exactly layers * dp are.
/// Throws isph::InputError if layers < 1 or dp <= 0.
template <int Dim>
std::vector<WallParticle<Dim>> wall_layers(const Shape<Dim>& shape, bool fluid_inside,
                                           bool open_top, int layers, Real dp);

/// Half the thickness of a solid, sampled: the largest depth below the surface of the points of
/// `shape`'s interior on a lattice of spacing `step`, or `enough` as soon as a point that deep
/// is found. A solid thinner than the particle spacing holds no layer of wall particles.
template <int Dim> Real interior_depth(const Shape<Dim>& shape, Real step, Real enough);

} // namespace isph::geometry
