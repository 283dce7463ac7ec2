// geometry: exact signed distance and closest surface point of boxes, polygons and prisms.
#include "isph/geometry/shape.hpp"

#include "isph/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

namespace isph::geometry
{
namespace
{

using Vec2 = Vec<2>;

template <int Dim> std::string to_string(const Vec<Dim>& p)
{
    std::ostringstream s;
    s.precision(12);
    s << "[";
    for (int d = 0; d < Dim; ++d)
        s << (d ? ", " : "") << p[d];
    s << "]";
    return s.str();
}

Real cross(const Vec2& a, const Vec2& b)
{
    return a.x() * b.y() - a.y() * b.x();
}

/// Closest point of the segment [a, b] to p.
Vec2 closest_on_segment(const Vec2& p, const Vec2& a, const Vec2& b)
{
    const Vec2 ab = b - a;
    const Real len2 = ab.squaredNorm();
    const Real t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, Real(0), Real(1)) : Real(0);
    return a + t * ab;
}

/// A validated simple polygon in the x-z plane (coordinates [x, z]).
class Polygon2
{
public:
    explicit Polygon2(const std::vector<std::array<Real, 2>>& vertices);
    /// Closest boundary point and signed distance (< 0 inside, even-odd crossing test).
    SurfacePoint<2> closest(const Vec2& p) const;
    const Vec2& lo() const { return lo_; }
    const Vec2& hi() const { return hi_; }
    const Vec2& centroid() const { return centroid_; }
    const std::vector<Vec2>& vertices() const { return v_; }
    bool contains(const Vec2& p) const;
    /// The edges cut into pieces no longer than `spacing`, normals pointing out of the polygon.
    std::vector<SurfaceElement<2>> edge_elements(Real spacing) const;

private:
    void check_simple(Real tol2) const;
    std::vector<Vec2> v_;
    Vec2 lo_, hi_, centroid_;
    bool counter_clockwise_ = true;
};

/// Number of pieces no longer than `spacing` that a length splits into (at least 1).
std::size_t pieces(Real length, Real spacing)
{
    if (!(spacing > 0))
        throw InputError("surface elements: spacing must be > 0, got " + std::to_string(spacing));
    return std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(length / spacing - 1e-9)));
}

/// lo, the multiples of spacing strictly inside (lo, hi) (ignoring those within 1e-9 spacing of
/// an end), and hi.
std::vector<Real> lattice_cuts(Real lo, Real hi, Real spacing)
{
    pieces(hi - lo, spacing); // validates spacing
    std::vector<Real> cuts{lo};
    const Real tol = 1e-9 * spacing;
    for (auto k = static_cast<long>(std::floor(lo / spacing)) + 1; k * spacing < hi - tol; ++k)
        if (k * spacing > lo + tol)
            cuts.push_back(static_cast<Real>(k) * spacing);
    cuts.push_back(hi);
    return cuts;
}

Polygon2::Polygon2(const std::vector<std::array<Real, 2>>& vertices)
{
    const std::size_t n = vertices.size();
    if (n < 3)
        throw InputError("polygon: needs at least 3 vertices [x, z], got " + std::to_string(n));
    v_.reserve(n);
    for (std::size_t i = 0; i < n; ++i)
    {
        const Vec2 p(vertices[i][0], vertices[i][1]);
        if (!p.allFinite())
            throw InputError("polygon: vertex " + std::to_string(i) + " " + to_string<2>(p) +
                             " is not finite");
        v_.push_back(p);
    }
    lo_ = v_[0];
    hi_ = v_[0];
    for (const Vec2& p : v_)
    {
        lo_ = lo_.cwiseMin(p);
        hi_ = hi_.cwiseMax(p);
    }
    const Real scale = (hi_ - lo_).norm();
    for (std::size_t i = 0; i < n; ++i)
    {
        const std::size_t j = (i + 1) % n;
        if ((v_[j] - v_[i]).norm() <= 1e-12 * scale)
            throw InputError("polygon: vertices " + std::to_string(i) + " and " +
                             std::to_string(j) + " coincide at " + to_string<2>(v_[i]) +
                             " (zero-length edge; do not repeat the first vertex at the end)");
    }
    // Shoelace area and area centroid, relative to vertex 0 for accuracy.
    Real area2 = 0;
    Vec2 moment = Vec2::Zero();
    for (std::size_t i = 0; i < n; ++i)
    {
        const Vec2 a = v_[i] - v_[0];
        const Vec2 b = v_[(i + 1) % n] - v_[0];
        const Real c = cross(a, b);
        area2 += c;
        moment += c * (a + b);
    }
    // All vertices on one line: zero area. Otherwise crossing edges are the fault, also where
    // they cancel the signed area (a symmetric bow-tie).
    std::size_t far = 1;
    for (std::size_t i = 2; i < n; ++i)
        if ((v_[i] - v_[0]).squaredNorm() > (v_[far] - v_[0]).squaredNorm())
            far = i;
    bool collinear = true;
    for (std::size_t i = 1; i < n; ++i)
        collinear =
            collinear && std::abs(cross(v_[far] - v_[0], v_[i] - v_[0])) <= 1e-12 * scale * scale;
    if (collinear)
        throw InputError("polygon: zero area (all " + std::to_string(n) +
                         " vertices are collinear)");
    check_simple(1e-12 * scale * scale);
    if (!(std::abs(area2) > 1e-12 * scale * scale))
        throw InputError("polygon: zero area");
    centroid_ = v_[0] + moment / (3 * area2);
    counter_clockwise_ = area2 > 0;
}

std::vector<SurfaceElement<2>> Polygon2::edge_elements(Real spacing) const
{
    std::vector<SurfaceElement<2>> out;
    const std::size_t n = v_.size();
    for (std::size_t i = 0; i < n; ++i)
    {
        const Vec2& a = v_[i];
        const Vec2 ab = v_[(i + 1) % n] - a;
        const Real length = ab.norm();
        // Counter-clockwise: the interior is on the left of a -> b, the outward normal on the
        // right.
        Vec2 normal(ab.y() / length, -ab.x() / length);
        if (!counter_clockwise_)
            normal = -normal;
        const std::size_t m = pieces(length, spacing);
        for (std::size_t k = 0; k < m; ++k)
            out.push_back({a + ab * ((static_cast<Real>(k) + 0.5) / static_cast<Real>(m)), normal,
                           length / static_cast<Real>(m)});
    }
    return out;
}

void Polygon2::check_simple(Real tol2) const
{
    const std::size_t n = v_.size();
    // Orientation of c relative to a->b: -1, 0 (collinear within tolerance), +1.
    auto orient = [tol2](const Vec2& a, const Vec2& b, const Vec2& c)
    {
        const Real o = cross(b - a, c - a);
        return o > tol2 ? 1 : (o < -tol2 ? -1 : 0);
    };
    // c collinear with [a, b]: does it lie within the segment?
    auto within = [](const Vec2& a, const Vec2& b, const Vec2& c)
    { return (c - a).dot(c - b) <= 0; };
    auto edge = [](std::size_t i, std::size_t j)
    { return "polygon: edges " + std::to_string(i) + " and " + std::to_string(j); };
    for (std::size_t i = 0; i < n; ++i)
    {
        const Vec2& a = v_[i];
        const Vec2& b = v_[(i + 1) % n];
        for (std::size_t j = i + 1; j < n; ++j)
        {
            const Vec2& c = v_[j];
            const Vec2& d = v_[(j + 1) % n];
            const bool next = j == i + 1;
            const bool prev = i == 0 && j == n - 1;
            if (next || prev)
            {
                // Adjacent edges share one vertex s; they must not fold back onto each other.
                const Vec2& s = next ? b : a;
                const Vec2& p = next ? a : b;
                const Vec2& q = next ? d : c;
                if (orient(p, s, q) == 0 && (p - s).dot(q - s) > 0)
                    throw InputError(edge(i, j) + " overlap (the boundary folds back at " +
                                     to_string<2>(s) + "); the polygon must be simple");
                continue;
            }
            const int o1 = orient(a, b, c), o2 = orient(a, b, d);
            const int o3 = orient(c, d, a), o4 = orient(c, d, b);
            const bool cross_proper = o1 * o2 < 0 && o3 * o4 < 0;
            const bool touch = (o1 == 0 && within(a, b, c)) || (o2 == 0 && within(a, b, d)) ||
                               (o3 == 0 && within(c, d, a)) || (o4 == 0 && within(c, d, b));
            if (cross_proper || touch)
                throw InputError(edge(i, j) + " (" + to_string<2>(a) + "-" + to_string<2>(b) +
                                 " and " + to_string<2>(c) + "-" + to_string<2>(d) +
                                 ") intersect; the polygon must be simple");
        }
    }
}

bool Polygon2::contains(const Vec2& p) const
{
    bool inside = false;
    const std::size_t n = v_.size();
    for (std::size_t i = 0, j = n - 1; i < n; j = i++)
    {
        const Vec2& a = v_[i];
        const Vec2& b = v_[j];
        if ((a.y() > p.y()) != (b.y() > p.y()))
        {
            const Real x = a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
            if (p.x() < x)
                inside = !inside;
        }
    }
    return inside;
}

SurfacePoint<2> Polygon2::closest(const Vec2& p) const
{
    SurfacePoint<2> s;
    Real best = std::numeric_limits<Real>::infinity();
    const std::size_t n = v_.size();
    for (std::size_t i = 0; i < n; ++i)
    {
        const Vec2 c = closest_on_segment(p, v_[i], v_[(i + 1) % n]);
        const Real d2 = (p - c).squaredNorm();
        if (d2 < best)
        {
            best = d2;
            s.point = c;
        }
    }
    const Real d = std::sqrt(best);
    s.signed_distance = contains(p) ? -d : d;
    return s;
}

template <int Dim> class BoxShape final : public Shape<Dim>
{
public:
    BoxShape(const Vec<Dim>& lo, const Vec<Dim>& hi) : lo_(lo), hi_(hi) {}

    SurfacePoint<Dim> closest(const Vec<Dim>& x) const override
    {
        SurfacePoint<Dim> s;
        s.point = x.cwiseMax(lo_).cwiseMin(hi_);
        if (s.point != x)
        {
            s.signed_distance = (x - s.point).norm();
            return s;
        }
        // Inside (or on the surface): the nearest face.
        Real best = std::numeric_limits<Real>::infinity();
        int axis = 0;
        Real face = lo_[0];
        for (int d = 0; d < Dim; ++d)
        {
            if (x[d] - lo_[d] < best)
            {
                best = x[d] - lo_[d];
                axis = d;
                face = lo_[d];
            }
            if (hi_[d] - x[d] < best)
            {
                best = hi_[d] - x[d];
                axis = d;
                face = hi_[d];
            }
        }
        s.point[axis] = face;
        s.signed_distance = -best;
        return s;
    }

    void bounds(Vec<Dim>& lo, Vec<Dim>& hi) const override
    {
        lo = lo_;
        hi = hi_;
    }

    Vec<Dim> centroid() const override { return (lo_ + hi_) / 2; }
    MassProperties<Dim> mass_properties() const override
    {
        MassProperties<Dim> m;
        const Vec<Dim> size = hi_ - lo_;
        m.volume = size.prod();
        m.centroid = centroid();
        for (int k = 0; k < Dim; ++k)
            m.second_moment(k, k) = m.volume * size[k] * size[k] / 12;
        return m;
    }
    std::vector<Vec<Dim>> hull_points() const override
    {
        std::vector<Vec<Dim>> out;
        for (int corner = 0; corner < (1 << Dim); ++corner)
        {
            Vec<Dim> x;
            for (int k = 0; k < Dim; ++k)
                x[k] = ((corner >> k) & 1) ? hi_[k] : lo_[k];
            out.push_back(x);
        }
        return out;
    }

    std::vector<SurfaceElement<Dim>> surface_elements(Real spacing) const override
    {
        // Each face is cut at the multiples of `spacing` (the cell faces of the global particle
        // lattice), so that where a wall meets another on a lattice plane (a side wall standing
        // on a bed) no element straddles the junction.
        std::array<std::vector<Real>, Dim> cuts;
        for (int d = 0; d < Dim; ++d)
            cuts[static_cast<std::size_t>(d)] = lattice_cuts(lo_[d], hi_[d], spacing);
        std::vector<SurfaceElement<Dim>> out;
        for (int d = 0; d < Dim; ++d)
            for (int side = 0; side < 2; ++side)
            {
                // The face x_d = lo_d (normal -e_d) or hi_d (+e_d), cut along the other axes.
                const int a = (d + 1) % Dim, b = (d + 2) % Dim;
                const auto& ca = cuts[static_cast<std::size_t>(a)];
                const std::vector<Real> one{0, 1};
                const auto& cb = Dim == 3 ? cuts[static_cast<std::size_t>(b)] : one;
                Vec<Dim> normal = Vec<Dim>::Zero();
                normal[d] = side == 0 ? -1 : 1;
                for (std::size_t i = 0; i + 1 < ca.size(); ++i)
                    for (std::size_t j = 0; j + 1 < cb.size(); ++j)
                    {
                        Vec<Dim> x;
                        x[d] = side == 0 ? lo_[d] : hi_[d];
                        x[a] = 0.5 * (ca[i] + ca[i + 1]);
                        if constexpr (Dim == 3)
                            x[b] = 0.5 * (cb[j] + cb[j + 1]);
                        out.push_back({x, normal, (ca[i + 1] - ca[i]) * (cb[j + 1] - cb[j])});
                    }
            }
        return out;
    }

private:
    Vec<Dim> lo_, hi_;
};

class PolygonShape final : public Shape<2>
{
public:
    explicit PolygonShape(const std::vector<std::array<Real, 2>>& vertices) : poly_(vertices) {}
    SurfacePoint<2> closest(const Vec2& x) const override { return poly_.closest(x); }
    void bounds(Vec2& lo, Vec2& hi) const override
    {
        lo = poly_.lo();
        hi = poly_.hi();
    }
    Vec2 centroid() const override { return poly_.centroid(); }
    MassProperties<2> mass_properties() const override
    {
        return polygon_mass_properties(poly_.vertices());
    }
    std::vector<Vec2> hull_points() const override { return poly_.vertices(); }
    std::vector<SurfaceElement<2>> surface_elements(Real spacing) const override
    {
        return poly_.edge_elements(spacing);
    }

private:
    Polygon2 poly_;
};

class ExtrudedPolygonShape final : public Shape<3>
{
public:
    ExtrudedPolygonShape(const std::vector<std::array<Real, 2>>& vertices, Real y_from, Real y_to)
        : poly_(vertices), y_from_(y_from), y_to_(y_to)
    {
    }

    // The prism is a Cartesian product P x [y_from, y_to]: outside, the squared distances of
    // the two factors add; inside, the distance is the smaller of the two boundary distances.
    SurfacePoint<3> closest(const Vec<3>& x) const override
    {
        const Vec2 q(x[0], x[2]);
        const SurfacePoint<2> c = poly_.closest(q);
        SurfacePoint<3> s;
        s.point = x;
        if (c.signed_distance <= 0 && x[1] >= y_from_ && x[1] <= y_to_)
        {
            const Real side = -c.signed_distance;
            const Real end_lo = x[1] - y_from_;
            const Real end_hi = y_to_ - x[1];
            if (side <= end_lo && side <= end_hi)
            {
                s.point[0] = c.point[0];
                s.point[2] = c.point[1];
                s.signed_distance = -side;
            }
            else if (end_lo <= end_hi)
            {
                s.point[1] = y_from_;
                s.signed_distance = -end_lo;
            }
            else
            {
                s.point[1] = y_to_;
                s.signed_distance = -end_hi;
            }
            return s;
        }
        if (c.signed_distance > 0)
        {
            s.point[0] = c.point[0];
            s.point[2] = c.point[1];
        }
        s.point[1] = std::clamp(x[1], y_from_, y_to_);
        s.signed_distance = (x - s.point).norm();
        return s;
    }

    void bounds(Vec<3>& lo, Vec<3>& hi) const override
    {
        lo = Vec<3>(poly_.lo()[0], y_from_, poly_.lo()[1]);
        hi = Vec<3>(poly_.hi()[0], y_to_, poly_.hi()[1]);
    }

    Vec<3> centroid() const override
    {
        return Vec<3>(poly_.centroid()[0], (y_from_ + y_to_) / 2, poly_.centroid()[1]);
    }
    MassProperties<3> mass_properties() const override
    {
        // The section's moments times the length; along y a uniform bar's L^2 / 12.
        const MassProperties<2> section = polygon_mass_properties(poly_.vertices());
        const Real length = y_to_ - y_from_;
        MassProperties<3> m;
        m.volume = section.volume * length;
        m.centroid = centroid();
        m.second_moment(0, 0) = length * section.second_moment(0, 0);
        m.second_moment(2, 2) = length * section.second_moment(1, 1);
        m.second_moment(0, 2) = m.second_moment(2, 0) = length * section.second_moment(0, 1);
        m.second_moment(1, 1) = m.volume * length * length / 12;
        return m;
    }
    std::vector<Vec<3>> hull_points() const override
    {
        std::vector<Vec<3>> out;
        for (const Vec2& v : poly_.vertices())
        {
            out.emplace_back(v[0], y_from_, v[1]);
            out.emplace_back(v[0], y_to_, v[1]);
        }
        return out;
    }

    std::vector<SurfaceElement<3>> surface_elements(Real spacing) const override
    {
        std::vector<SurfaceElement<3>> out;
        // Side faces: each edge piece of the section times pieces along y.
        const std::size_t ny = pieces(y_to_ - y_from_, spacing);
        const Real dy = (y_to_ - y_from_) / static_cast<Real>(ny);
        for (const auto& e : poly_.edge_elements(spacing))
            for (std::size_t j = 0; j < ny; ++j)
                out.push_back(
                    {Vec<3>(e.point[0], y_from_ + (static_cast<Real>(j) + 0.5) * dy, e.point[1]),
                     Vec<3>(e.normal[0], 0, e.normal[1]), e.area * dy});
        // End caps: the section on a lattice of spacing / 2 (they carry only y forces).
        const Real c = spacing / 2;
        const Vec2 size = poly_.hi() - poly_.lo();
        const std::size_t nx = pieces(size[0], c), nz = pieces(size[1], c);
        for (std::size_t i = 0; i < nx; ++i)
            for (std::size_t k = 0; k < nz; ++k)
            {
                const Vec2 q = poly_.lo() +
                               Vec2((static_cast<Real>(i) + 0.5) * size[0] / static_cast<Real>(nx),
                                    (static_cast<Real>(k) + 0.5) * size[1] / static_cast<Real>(nz));
                if (!poly_.contains(q))
                    continue;
                const Real area = size[0] * size[1] / static_cast<Real>(nx * nz);
                out.push_back({Vec<3>(q[0], y_from_, q[1]), Vec<3>(0, -1, 0), area});
                out.push_back({Vec<3>(q[0], y_to_, q[1]), Vec<3>(0, 1, 0), area});
            }
        return out;
    }

private:
    Polygon2 poly_;
    Real y_from_, y_to_;
};

} // namespace

MassProperties<2> polygon_mass_properties(const std::vector<Vec<2>>& vertices)
{
    // Green's theorem over the edges, relative to vertex 0 for accuracy: with c_i the cross
    // product of consecutive vertices, A = sum c_i / 2, int x dA = sum c_i (x_i + x_j) / 6,
    // int x^2 dA = sum c_i (x_i^2 + x_i x_j + x_j^2) / 12 and
    // int x z dA = sum c_i (2 x_i z_i + x_i z_j + x_j z_i + 2 x_j z_j) / 24.
    const std::size_t n = vertices.size();
    Real area = 0;
    Vec2 first = Vec2::Zero();
    Mat<2> second = Mat<2>::Zero();
    for (std::size_t i = 0; i < n; ++i)
    {
        const Vec2 a = vertices[i] - vertices[0];
        const Vec2 b = vertices[(i + 1) % n] - vertices[0];
        const Real c = a[0] * b[1] - a[1] * b[0];
        area += c / 2;
        first += c * (a + b) / 6;
        for (int k = 0; k < 2; ++k)
            second(k, k) += c * (a[k] * a[k] + a[k] * b[k] + b[k] * b[k]) / 12;
        second(0, 1) += c * (2 * a[0] * a[1] + a[0] * b[1] + b[0] * a[1] + 2 * b[0] * b[1]) / 24;
    }
    second(1, 0) = second(0, 1);
    if (area < 0) // clockwise
    {
        area = -area;
        first = -first;
        second = -second;
    }
    MassProperties<2> m;
    m.volume = area;
    const Vec2 c = first / area;
    m.centroid = vertices[0] + c;
    m.second_moment = second - area * c * c.transpose();
    return m;
}

template <int Dim> std::unique_ptr<Shape<Dim>> make_box(const Vec<Dim>& lo, const Vec<Dim>& hi)
{
    if (!lo.allFinite() || !hi.allFinite() || !(lo.array() < hi.array()).all())
        throw InputError("box: lo must be finite and below hi in every component, got lo = " +
                         to_string<Dim>(lo) + ", hi = " + to_string<Dim>(hi));
    return std::make_unique<BoxShape<Dim>>(lo, hi);
}

std::unique_ptr<Shape<2>> make_polygon(const std::vector<std::array<Real, 2>>& vertices)
{
    return std::make_unique<PolygonShape>(vertices);
}

std::unique_ptr<Shape<3>> make_extruded_polygon(const std::vector<std::array<Real, 2>>& vertices,
                                                Real y_from, Real y_to)
{
    if (!std::isfinite(y_from) || !std::isfinite(y_to) || !(y_from < y_to))
        throw InputError("extruded polygon: need finite y_from < y_to, got y_from = " +
                         std::to_string(y_from) + ", y_to = " + std::to_string(y_to));
    return std::make_unique<ExtrudedPolygonShape>(vertices, y_from, y_to);
}

template <int Dim> Vec<Dim> from_xz(Real x, Real z, Real y)
{
    static_assert(Dim == 2 || Dim == 3);
    if constexpr (Dim == 2)
    {
        (void)y;
        return Vec<2>(x, z);
    }
    else
        return Vec<3>(x, y, z);
}

template <int Dim> Vec<2> to_xz(const Vec<Dim>& p)
{
    static_assert(Dim == 2 || Dim == 3);
    return Vec<2>(p[0], p[Dim - 1]);
}

template std::unique_ptr<Shape<2>> make_box<2>(const Vec<2>&, const Vec<2>&);
template std::unique_ptr<Shape<3>> make_box<3>(const Vec<3>&, const Vec<3>&);
template Vec<2> from_xz<2>(Real, Real, Real);
template Vec<3> from_xz<3>(Real, Real, Real);
template Vec<2> to_xz<2>(const Vec<2>&);
template Vec<2> to_xz<3>(const Vec<3>&);

} // namespace isph::geometry
