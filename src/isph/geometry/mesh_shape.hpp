// geometry: a closed triangle mesh as a Shape<3> (closest point over a bounding-volume
// hierarchy, sign from the angle-weighted pseudo-normal of the closest feature).
#pragma once

#include "isph/geometry/mesh.hpp"
#include "isph/geometry/shape.hpp"

#include <memory>

namespace isph::geometry
{

/// The solid bounded by `mesh`, which must pass check_solid_mesh (closed, manifold, outward,
/// shells apart; checked again here). closest() is exact to rounding: the closest point of the
/// nearest triangle, found over an axis-aligned bounding-box tree (O(log n) per query); the sign
/// is that of (x - c) . n with n the angle-weighted pseudo-normal of the face, edge or vertex c
/// lies on (Baerentzen and Aanaes 2005), exact for any closed manifold surface. centroid() is the
/// volume centroid in x and z, y at the middle of the extent (the prism's convention).
/// surface_elements(spacing) cuts each triangle into m^2 similar triangles, m the least with
/// every edge no longer than `spacing`, each element at its centroid (exact for linear fields).
/// Throws isph::InputError as check_solid_mesh does.
std::unique_ptr<Shape<3>> make_mesh_shape(const TriangleMesh& mesh);

} // namespace isph::geometry
