// Unit tests of geometry/shape: signed distances and closest points against hand-computed values.
#include "isph/core/error.hpp"
#include "isph/geometry/shape.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace isph::geometry
{
namespace
{

constexpr Real tol = 1e-12;

using Vertices = std::vector<std::array<Real, 2>>;

template <int Dim>
void expect_closest(const Shape<Dim>& shape, const Vec<Dim>& x, Real signed_distance,
                    const Vec<Dim>& point)
{
    const SurfacePoint<Dim> s = shape.closest(x);
    EXPECT_NEAR(s.signed_distance, signed_distance, tol) << "at " << x.transpose();
    EXPECT_LT((s.point - point).norm(), tol)
        << "at " << x.transpose() << ": got " << s.point.transpose();
}

/// Expect an InputError whose message contains `text`.
template <class F> void expect_input_error(F&& f, const std::string& text)
{
    try
    {
        f();
        ADD_FAILURE() << "no InputError thrown (expected '" << text << "')";
    }
    catch (const InputError& e)
    {
        EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
}

Vertices reversed(Vertices v)
{
    return Vertices(v.rbegin(), v.rend());
}

TEST(GeometryShape, Box2DInsideOutsideCorner)
{
    const auto box = make_box<2>(Vec<2>(0, 0), Vec<2>(2, 1));
    expect_closest<2>(*box, Vec<2>(0.3, 0.6), -0.3, Vec<2>(0, 0.6));
    expect_closest<2>(*box, Vec<2>(1.9, 0.5), -0.1, Vec<2>(2, 0.5));
    expect_closest<2>(*box, Vec<2>(1.0, 0.8), -0.2, Vec<2>(1.0, 1));
    expect_closest<2>(*box, Vec<2>(-1, 0.5), 1, Vec<2>(0, 0.5));
    expect_closest<2>(*box, Vec<2>(3, 2), std::sqrt(2.0), Vec<2>(2, 1));
    expect_closest<2>(*box, Vec<2>(-0.3, -0.4), 0.5, Vec<2>(0, 0));
    expect_closest<2>(*box, Vec<2>(2, 1), 0, Vec<2>(2, 1));
    Vec<2> lo, hi;
    box->bounds(lo, hi);
    EXPECT_EQ(lo, Vec<2>(0, 0));
    EXPECT_EQ(hi, Vec<2>(2, 1));
    EXPECT_LT((box->centroid() - Vec<2>(1, 0.5)).norm(), tol);
}

TEST(GeometryShape, Box3DInsideOutsideCorner)
{
    const auto box = make_box<3>(Vec<3>(0, 0, 0), Vec<3>(1, 2, 3));
    expect_closest<3>(*box, Vec<3>(0.5, 0.2, 0.6), -0.2, Vec<3>(0.5, 0, 0.6));
    expect_closest<3>(*box, Vec<3>(0.5, 1.0, 2.9), -0.1, Vec<3>(0.5, 1.0, 3));
    expect_closest<3>(*box, Vec<3>(0.5, 1.0, 4.0), 1.0, Vec<3>(0.5, 1.0, 3));
    expect_closest<3>(*box, Vec<3>(2, 3, 4), std::sqrt(3.0), Vec<3>(1, 2, 3));
    expect_closest<3>(*box, Vec<3>(-0.3, 1.0, -0.4), 0.5, Vec<3>(0, 1.0, 0));
    EXPECT_LT((box->centroid() - Vec<3>(0.5, 1, 1.5)).norm(), tol);
}

TEST(GeometryShape, BoxInvalidThrows)
{
    expect_input_error([] { make_box<2>(Vec<2>(0, 0), Vec<2>(1, 0)); }, "box");
    expect_input_error([] { make_box<3>(Vec<3>(0, 0, 0), Vec<3>(1, -1, 1)); }, "below hi");
}

TEST(GeometryShape, PolygonSquareBothOrientations)
{
    const Vertices ccw = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    for (const Vertices& v : {ccw, reversed(ccw)})
    {
        const auto sq = make_polygon(v);
        expect_closest<2>(*sq, Vec<2>(0.5, 0.25), -0.25, Vec<2>(0.5, 0));
        expect_closest<2>(*sq, Vec<2>(0.9, 0.5), -0.1, Vec<2>(1, 0.5));
        expect_closest<2>(*sq, Vec<2>(2, 0.5), 1, Vec<2>(1, 0.5));
        expect_closest<2>(*sq, Vec<2>(2, 2), std::sqrt(2.0), Vec<2>(1, 1));
        expect_closest<2>(*sq, Vec<2>(-0.3, -0.4), 0.5, Vec<2>(0, 0));
        expect_closest<2>(*sq, Vec<2>(0.5, 0), 0, Vec<2>(0.5, 0));
        EXPECT_LT((sq->centroid() - Vec<2>(0.5, 0.5)).norm(), tol);
        Vec<2> lo, hi;
        sq->bounds(lo, hi);
        EXPECT_EQ(lo, Vec<2>(0, 0));
        EXPECT_EQ(hi, Vec<2>(1, 1));
    }
}

TEST(GeometryShape, PolygonNonConvexReentrantCorner)
{
    // L shape: the re-entrant corner is (1, 1).
    const Vertices l = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
    for (const Vertices& v : {l, reversed(l)})
    {
        const auto shape = make_polygon(v);
        expect_closest<2>(*shape, Vec<2>(1.6, 1.3), 0.3, Vec<2>(1.6, 1));
        expect_closest<2>(*shape, Vec<2>(1.2, 1.6), 0.2, Vec<2>(1, 1.6));
        expect_closest<2>(*shape, Vec<2>(0.9, 0.9), -std::sqrt(0.02), Vec<2>(1, 1));
        expect_closest<2>(*shape, Vec<2>(1.5, 0.8), -0.2, Vec<2>(1.5, 1));
        expect_closest<2>(*shape, Vec<2>(0.5, 1.9), -0.1, Vec<2>(0.5, 2));
        // Area-weighted centroids of the rectangles [0,2]x[0,1] and [0,1]x[1,2].
        const Vec<2> c = (2.0 * Vec<2>(1, 0.5) + 1.0 * Vec<2>(0.5, 1.5)) / 3.0;
        EXPECT_LT((shape->centroid() - c).norm(), tol);
    }
}

TEST(GeometryShape, TriangleCentroidAndDistance)
{
    const Vertices t = {{0, 0}, {3, 0}, {0, 3}};
    for (const Vertices& v : {t, reversed(t)})
    {
        const auto tri = make_polygon(v);
        EXPECT_LT((tri->centroid() - Vec<2>(1, 1)).norm(), tol);
        expect_closest<2>(*tri, Vec<2>(0.5, 0.4), -0.4, Vec<2>(0.5, 0));
        expect_closest<2>(*tri, Vec<2>(2, 2), 1 / std::sqrt(2.0), Vec<2>(1.5, 1.5));
        expect_closest<2>(*tri, Vec<2>(4, -1), std::sqrt(2.0), Vec<2>(3, 0));
    }
    // A general triangle: the area centroid is the vertex mean.
    const auto far = make_polygon({{10, 5}, {10.4, 5.1}, {10.1, 5.5}});
    EXPECT_LT((far->centroid() - Vec<2>(30.5 / 3, 15.6 / 3)).norm(), tol);
}

TEST(GeometryShape, InvertedTrapezoidGirder)
{
    const Vertices g = {{3.0, 0.11}, {3.2, 0.11}, {3.16, 0.05}, {3.04, 0.05}};
    for (const Vertices& v : {g, reversed(g)})
    {
        const auto trap = make_polygon(v);
        // Centroid: x = 3.1 by symmetry, z = 0.05 + h (b + 2a) / (3 (a + b)) = 0.0825.
        EXPECT_LT((trap->centroid() - Vec<2>(3.1, 0.0825)).norm(), tol);
        expect_closest<2>(*trap, Vec<2>(3.1, 0.09), -0.02, Vec<2>(3.1, 0.11));
        expect_closest<2>(*trap, Vec<2>(3.1, 0.0), 0.05, Vec<2>(3.1, 0.05));
        // Outside the right slanted edge (direction (-2, -3)/sqrt(13), outward normal
        // (3, -2)/sqrt(13)), at 0.01 from its middle (3.18, 0.08).
        const Vec<2> n = Vec<2>(3, -2) / std::sqrt(13.0);
        expect_closest<2>(*trap, Vec<2>(3.18, 0.08) + 0.01 * n, 0.01, Vec<2>(3.18, 0.08));
        expect_closest<2>(*trap, Vec<2>(3.18, 0.08) - 0.005 * n, -0.005, Vec<2>(3.18, 0.08));
        // Outside the bottom-right corner, in its normal cone.
        expect_closest<2>(*trap, Vec<2>(3.17, 0.04), std::sqrt(2e-4), Vec<2>(3.16, 0.05));
    }
}

TEST(GeometryShape, InvalidPolygonsThrow)
{
    expect_input_error([] { make_polygon({{0, 0}, {1, 0}}); }, "at least 3 vertices");
    expect_input_error([] { make_polygon({{0, 0}, {1, 1}, {2, 2}}); }, "zero area");
    expect_input_error([] { make_polygon({{0, 0}, {2, 2}, {2, 0}, {0, 1}}); }, "intersect");
    // A symmetric bow-tie has zero signed area: its crossing edges are the fault named.
    expect_input_error([] { make_polygon({{0, 0}, {1, 1}, {1, 0}, {0, 1}}); }, "intersect");
    expect_input_error([] { make_polygon({{0, 0}, {1, 0}, {1, 1}, {0, 0}}); }, "coincide");
    expect_input_error([] { make_polygon({{0, 0}, {2, 0}, {1, 0}, {1, 1}}); }, "overlap");
    // A vertex touching a non-adjacent edge.
    expect_input_error(
        [] {
            make_polygon({{0, 0}, {2, 0}, {2, 2}, {1, 0.0}, {0, 2}});
        },
        "intersect");
    expect_input_error([] { make_polygon({{0, 0}, {1, 0}, {NAN, 1}}); }, "not finite");
    expect_input_error([] { make_extruded_polygon({{0, 0}, {1, 1}}, 0, 1); }, "at least 3");
    expect_input_error([] { make_extruded_polygon({{0, 0}, {1, 0}, {0, 1}}, 1, 1); }, "y_from");
}

TEST(GeometryShape, ExtrudedSquare)
{
    // Unit square in x-z, extruded over y in [0, 2].
    const auto prism = make_extruded_polygon({{0, 0}, {1, 0}, {1, 1}, {0, 1}}, 0, 2);
    expect_closest<3>(*prism, Vec<3>(0.5, 1.0, 0.2), -0.2, Vec<3>(0.5, 1.0, 0));
    expect_closest<3>(*prism, Vec<3>(0.5, 0.1, 0.5), -0.1, Vec<3>(0.5, 0, 0.5));
    expect_closest<3>(*prism, Vec<3>(0.5, 1.95, 0.5), -0.05, Vec<3>(0.5, 2, 0.5));
    expect_closest<3>(*prism, Vec<3>(0.5, 2.5, 0.5), 0.5, Vec<3>(0.5, 2, 0.5));
    expect_closest<3>(*prism, Vec<3>(1.3, 1.0, 0.5), 0.3, Vec<3>(1, 1.0, 0.5));
    expect_closest<3>(*prism, Vec<3>(1.3, -0.4, 0.5), 0.5, Vec<3>(1, 0, 0.5));
    expect_closest<3>(*prism, Vec<3>(2, 3, 2), std::sqrt(3.0), Vec<3>(1, 2, 1));
    expect_closest<3>(*prism, Vec<3>(0, 0, 0), 0, Vec<3>(0, 0, 0));
    Vec<3> lo, hi;
    prism->bounds(lo, hi);
    EXPECT_EQ(lo, Vec<3>(0, 0, 0));
    EXPECT_EQ(hi, Vec<3>(1, 2, 1));
    EXPECT_LT((prism->centroid() - Vec<3>(0.5, 1, 0.5)).norm(), tol);
}

TEST(GeometryShape, ExtrudedGirder)
{
    const auto g =
        make_extruded_polygon({{3.0, 0.11}, {3.2, 0.11}, {3.16, 0.05}, {3.04, 0.05}}, 0.005, 0.495);
    EXPECT_LT((g->centroid() - Vec<3>(3.1, 0.25, 0.0825)).norm(), tol);
    expect_closest<3>(*g, Vec<3>(3.1, 0.25, 0.09), -0.02, Vec<3>(3.1, 0.25, 0.11));
    expect_closest<3>(*g, Vec<3>(3.1, 0.015, 0.08), -0.01, Vec<3>(3.1, 0.005, 0.08));
    // Below the bottom face and beyond the end: 2D outside vector (0, -0.03), y overshoot 0.04.
    expect_closest<3>(*g, Vec<3>(3.1, 0.535, 0.02), 0.05, Vec<3>(3.1, 0.495, 0.05));
}

/// Moments of a surface: sum A (its area), sum n A (zero for a closed surface) and the tensor
/// sum x n^T A, which by the divergence theorem is V I for a closed surface of volume V (exact
/// for the midpoint rule on flat faces, since x is linear).
template <int Dim> struct SurfaceMoments
{
    Real area = 0;
    Vec<Dim> normal_sum = Vec<Dim>::Zero();
    Mat<Dim> divergence = Mat<Dim>::Zero();
    Real max_piece = 0; ///< longest element edge estimate: 2D its length, 3D sqrt(area)
};

template <int Dim> SurfaceMoments<Dim> moments(const std::vector<SurfaceElement<Dim>>& elements)
{
    SurfaceMoments<Dim> m;
    for (const auto& e : elements)
    {
        EXPECT_NEAR(e.normal.norm(), 1.0, tol);
        m.area += e.area;
        m.normal_sum += e.area * e.normal;
        m.divergence += e.area * e.point * e.normal.transpose();
        m.max_piece = std::max(m.max_piece, Dim == 2 ? e.area : std::sqrt(e.area));
    }
    return m;
}

TEST(GeometryShape, SurfaceElementsOfBoxesAreClosedAndExact)
{
    const auto b2 = make_box<2>(Vec<2>(0.1, 0.1), Vec<2>(0.3, 0.16));
    const auto m2 = moments<2>(b2->surface_elements(0.01));
    EXPECT_NEAR(m2.area, 2 * (0.2 + 0.06), tol);
    EXPECT_LT(m2.normal_sum.norm(), tol);
    EXPECT_LT((m2.divergence - 0.2 * 0.06 * Mat<2>::Identity()).norm(), tol);
    EXPECT_LE(m2.max_piece, 0.01 + tol);
    EXPECT_EQ(b2->surface_elements(0.01).size(), 2u * (20 + 6));
    const auto b3 = make_box<3>(Vec<3>(0, 0, 0), Vec<3>(0.2, 0.15, 0.06));
    const auto m3 = moments<3>(b3->surface_elements(0.015));
    EXPECT_NEAR(m3.area, 2 * (0.2 * 0.15 + 0.2 * 0.06 + 0.15 * 0.06), tol);
    EXPECT_LT(m3.normal_sum.norm(), tol);
    EXPECT_LT((m3.divergence - 0.2 * 0.15 * 0.06 * Mat<3>::Identity()).norm(), tol);
}

TEST(GeometryShape, BoxSurfaceElementsAreCutAtLatticePlanes)
{
    // A side wall standing below a bed at z = 0 (the still tank's measured wall): no element may
    // straddle z = 0 or z = 0.3 (multiples of the spacing), so that the elements below the bed
    // can be left out whole. In 2D an element's area is its extent along the face.
    const auto b = make_box<2>(Vec<2>(0.3, -0.05), Vec<2>(0.4, 0.5));
    Real length = 0;
    for (const auto& e : b->surface_elements(0.015))
        if (e.normal[0] < -0.5)
        {
            length += e.area;
            EXPECT_LE(e.area, 0.015 + tol);
            for (const Real plane : {0.0, 0.3})
                EXPECT_FALSE(e.point[1] - 0.5 * e.area < plane - tol &&
                             e.point[1] + 0.5 * e.area > plane + tol)
                    << "element at " << e.point.transpose() << " straddles z = " << plane;
        }
    EXPECT_NEAR(length, 0.55, tol);
}

TEST(GeometryShape, SurfaceElementsOfTheGirderSectionPointOutward)
{
    const Vertices g = {{0.1, 0.16}, {0.3, 0.16}, {0.26, 0.1}, {0.14, 0.1}};
    const Real perimeter = 0.2 + 0.12 + 2 * std::sqrt(0.04 * 0.04 + 0.06 * 0.06);
    for (const Vertices& v : {g, reversed(g)})
    {
        const auto trap = make_polygon(v);
        const auto elements = trap->surface_elements(0.01);
        const auto m = moments<2>(elements);
        EXPECT_NEAR(m.area, perimeter, tol);
        EXPECT_LT(m.normal_sum.norm(), tol);
        // Positive V on the diagonal: the normals point out of the section.
        EXPECT_LT((m.divergence - 0.0096 * Mat<2>::Identity()).norm(), tol);
        EXPECT_LE(m.max_piece, 0.01 + tol);
        for (const auto& e : elements)
        {
            EXPECT_NEAR(trap->closest(e.point).signed_distance, 0.0, tol);
            EXPECT_GT(trap->closest(e.point + 1e-3 * e.normal).signed_distance, 0.0);
        }
    }
    // The prism: the side faces carry the x-z moments exactly; the caps (normals +-y, on a
    // lattice of spacing / 2) only the y one, to within that lattice.
    const auto prism = make_extruded_polygon(g, 0.045, 0.195);
    const auto m = moments<3>(prism->surface_elements(0.015));
    EXPECT_LT(m.normal_sum.norm(), tol);
    const Real volume = 0.0096 * 0.15;
    EXPECT_NEAR(m.divergence(0, 0), volume, tol);
    EXPECT_NEAR(m.divergence(2, 2), volume, tol);
    EXPECT_NEAR(m.divergence(0, 2), 0.0, tol);
    EXPECT_NEAR(m.divergence(2, 0), 0.0, tol);
    // Cap area: within the half-spacing lattice's error, one cell per 0.0075 of perimeter.
    EXPECT_NEAR(m.divergence(1, 1), volume, perimeter * 0.0075 * 0.15);
}

TEST(GeometryShape, SurfaceElementsNeedAPositiveSpacing)
{
    const auto b = make_box<2>(Vec<2>(0, 0), Vec<2>(1, 1));
    expect_input_error([&] { b->surface_elements(0.0); }, "spacing must be > 0");
}

TEST(GeometryShape, FromXzToXz)
{
    EXPECT_EQ(from_xz<2>(1, 2), Vec<2>(1, 2));
    EXPECT_EQ(from_xz<2>(1, 2, 5), Vec<2>(1, 2));
    EXPECT_EQ(from_xz<3>(1, 2), Vec<3>(1, 0, 2));
    EXPECT_EQ(from_xz<3>(1, 2, 5), Vec<3>(1, 5, 2));
    EXPECT_EQ(to_xz<2>(Vec<2>(1, 2)), Vec<2>(1, 2));
    EXPECT_EQ(to_xz<3>(Vec<3>(1, 5, 2)), Vec<2>(1, 2));
}

} // namespace
} // namespace isph::geometry
