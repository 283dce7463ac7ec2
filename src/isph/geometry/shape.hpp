// geometry: solid shapes with signed distance and closest surface point, in 2D and 3D.
#pragma once

#include "isph/core/types.hpp"

#include <array>
#include <memory>
#include <vector>

namespace isph::geometry
{

/// The closest point of a shape's surface to a query point, and the signed distance
/// (negative inside the shape, positive outside).
template <int Dim> struct SurfacePoint
{
    Vec<Dim> point;
    Real signed_distance = 0;
};

/// A piece of a shape's surface for surface integrals: its midpoint, the unit normal pointing
/// out of the shape, and its area (2D: length, per metre of width).
template <int Dim> struct SurfaceElement
{
    Vec<Dim> point;
    Vec<Dim> normal;
    Real area = 0;
};

/// A solid's volume (2D: area, per metre of width), centroid and second moment of volume about
/// the centroid, S = int (x - c)(x - c)^T dV: with a uniform density rho the inertia tensor is
/// rho (tr(S) 1 - S) in 3D, and I_yy = rho tr(S) in 2D.
template <int Dim> struct MassProperties
{
    Real volume = 0;
    Vec<Dim> centroid = Vec<Dim>::Zero();
    Mat<Dim> second_moment = Mat<Dim>::Zero();
};

/// A closed shape. Implementations: Box, Polygon (2D), ExtrudedPolygon (3D), Mesh (mesh_shape).
template <int Dim> class Shape
{
public:
    virtual ~Shape() = default;
    /// Closest point on the surface and signed distance (< 0 inside).
    virtual SurfacePoint<Dim> closest(const Vec<Dim>& x) const = 0;
    /// Axis-aligned bounding box.
    virtual void bounds(Vec<Dim>& lo, Vec<Dim>& hi) const = 0;
    /// Centroid of the section in the x-z plane (2D: the area centroid; 3D: area centroid of
    /// the x-z section, y at the middle of the extent).
    virtual Vec<Dim> centroid() const = 0;
    /// The surface cut into elements no longer than `spacing` along each face (midpoint rule:
    /// exact for the integral of a linear field over each flat face). Box faces are cut at the
    /// multiples of `spacing` (the global lattice's cell faces), polygon edges into equal
    /// pieces. Prism end caps, which carry only y forces, are cut on a lattice of spacing / 2
    /// (their area is exact only up to that lattice). Throws isph::InputError if spacing <= 0.
    virtual std::vector<SurfaceElement<Dim>> surface_elements(Real spacing) const = 0;
    /// Volume, centroid and second moment of the solid (exact for these piecewise-flat shapes).
    virtual MassProperties<Dim> mass_properties() const = 0;
    /// Points whose convex hull contains the shape (its vertices): a free body's contact hull.
    virtual std::vector<Vec<Dim>> hull_points() const = 0;
};

/// The second moments of a polygon's area about its centroid, from its vertices [x, z] (either
/// orientation): volume = area, centroid, S (Steger's polygon moment formulas).
MassProperties<2> polygon_mass_properties(const std::vector<Vec<2>>& vertices);

/// Axis-aligned box [lo, hi]. Throws isph::InputError unless lo < hi in every component.
template <int Dim> std::unique_ptr<Shape<Dim>> make_box(const Vec<Dim>& lo, const Vec<Dim>& hi);

/// 2D polygon with vertices [x, z] in either orientation (simple polygon, >= 3 vertices).
/// Throws isph::InputError if degenerate (zero area) or self-intersecting.
std::unique_ptr<Shape<2>> make_polygon(const std::vector<std::array<Real, 2>>& vertices);

/// 3D prism: a polygon in the x-z plane extruded along y from y_from to y_to (y_from < y_to).
/// Throws isph::InputError for an invalid polygon or y_from >= y_to.
std::unique_ptr<Shape<3>> make_extruded_polygon(const std::vector<std::array<Real, 2>>& vertices,
                                                Real y_from, Real y_to);

/// Embed a 2D [x, z] pair into a Vec<Dim> (3D: y = 0 unless given) and back.
template <int Dim> Vec<Dim> from_xz(Real x, Real z, Real y = 0);
/// The [x, z] components of a point (2D: the point itself; 3D: y dropped).
template <int Dim> Vec<2> to_xz(const Vec<Dim>& p);

} // namespace isph::geometry
