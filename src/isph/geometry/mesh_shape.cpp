// geometry: the closed triangle mesh as a shape.
//
// Hand-written rather than Embree's rtcPointQuery: Embree traverses its tree but leaves the
// closest point on a triangle and the inside test to a user callback, i.e. the parts written
// here, and adds a large ISA-specific dependency for a set-up step (the tree below answers 1e6
// queries on a 2e4-triangle mesh in under 3 s on one core). docs/geometry.md compares the
// options.
#include "isph/geometry/mesh_shape.hpp"

#include "isph/core/error.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <utility>

namespace isph::geometry
{
namespace
{

using V3 = Vec<3>;

/// The feature of a triangle a closest point lies on.
enum class Feature : std::uint8_t
{
    face,
    edge0, ///< edge from corner 0 to corner 1
    edge1, ///< 1 to 2
    edge2, ///< 2 to 0
    vertex0,
    vertex1,
    vertex2,
};

struct Closest
{
    V3 point;
    Feature feature;
};

/// Closest point of triangle abc to p, and the feature it lies on (Ericson, Real-Time Collision
/// Detection, 5.1.5: Voronoi regions of the vertices, then the edges, then the face).
Closest closest_on_triangle(const V3& p, const V3& a, const V3& b, const V3& c)
{
    const V3 ab = b - a, ac = c - a, ap = p - a;
    const Real d1 = ab.dot(ap), d2 = ac.dot(ap);
    if (d1 <= 0 && d2 <= 0)
        return {a, Feature::vertex0};
    const V3 bp = p - b;
    const Real d3 = ab.dot(bp), d4 = ac.dot(bp);
    if (d3 >= 0 && d4 <= d3)
        return {b, Feature::vertex1};
    const Real vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0)
        return {a + d1 / (d1 - d3) * ab, Feature::edge0};
    const V3 cp = p - c;
    const Real d5 = ab.dot(cp), d6 = ac.dot(cp);
    if (d6 >= 0 && d5 <= d6)
        return {c, Feature::vertex2};
    const Real vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0)
        return {a + d2 / (d2 - d6) * ac, Feature::edge2};
    const Real va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
        return {b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b), Feature::edge1};
    const Real denom = 1 / (va + vb + vc);
    return {a + ab * (vb * denom) + ac * (vc * denom), Feature::face};
}

struct Node
{
    V3 lo = V3::Zero(), hi = V3::Zero();
    std::uint32_t first = 0; ///< leaf: first triangle in order_; inner: index of the left child
    std::uint32_t count = 0; ///< leaf: number of triangles; 0 for an inner node
};

Real box_distance2(const V3& p, const V3& lo, const V3& hi)
{
    return (lo - p).cwiseMax(p - hi).cwiseMax(0).squaredNorm();
}

class MeshShape final : public Shape<3>
{
public:
    explicit MeshShape(const TriangleMesh& mesh) : mesh_(mesh), summary_(check_solid_mesh(mesh))
    {
        build_normals();
        order_.resize(mesh_.triangles.size());
        std::iota(order_.begin(), order_.end(), std::uint32_t{0});
        centre_.reserve(mesh_.triangles.size());
        for (const auto& t : mesh_.triangles)
            centre_.push_back((mesh_.vertices[t[0]] + mesh_.vertices[t[1]] + mesh_.vertices[t[2]]) /
                              3);
        nodes_.reserve(2 * mesh_.triangles.size());
        nodes_.push_back({});
        build(0, 0, static_cast<std::uint32_t>(order_.size()));
    }

    SurfacePoint<3> closest(const V3& x) const override
    {
        Real best = std::numeric_limits<Real>::infinity();
        Closest hit{x, Feature::face};
        std::uint32_t hit_triangle = 0;
        // Depth-first, the nearer child first, pruning boxes farther than the best so far.
        std::uint32_t stack[64];
        int top = 0;
        stack[top++] = 0;
        while (top > 0)
        {
            const Node& n = nodes_[stack[--top]];
            if (box_distance2(x, n.lo, n.hi) >= best)
                continue;
            if (n.count > 0)
            {
                for (std::uint32_t k = n.first; k < n.first + n.count; ++k)
                {
                    const auto& t = mesh_.triangles[order_[k]];
                    const Closest c = closest_on_triangle(
                        x, mesh_.vertices[t[0]], mesh_.vertices[t[1]], mesh_.vertices[t[2]]);
                    const Real d2 = (x - c.point).squaredNorm();
                    if (d2 < best)
                    {
                        best = d2;
                        hit = c;
                        hit_triangle = order_[k];
                    }
                }
                continue;
            }
            const std::uint32_t l = n.first, r = n.first + 1;
            const Real dl = box_distance2(x, nodes_[l].lo, nodes_[l].hi);
            const Real dr = box_distance2(x, nodes_[r].lo, nodes_[r].hi);
            // Push the farther first so that the nearer is searched first.
            stack[top++] = dl < dr ? r : l;
            stack[top++] = dl < dr ? l : r;
        }
        SurfacePoint<3> s;
        s.point = hit.point;
        const Real d = std::sqrt(best);
        const V3& n = pseudo_normal(hit_triangle, hit.feature);
        s.signed_distance = (x - hit.point).dot(n) < 0 ? -d : d;
        return s;
    }

    void bounds(V3& lo, V3& hi) const override
    {
        lo = summary_.lo;
        hi = summary_.hi;
    }

    V3 centroid() const override
    {
        return V3(summary_.centroid[0], 0.5 * (summary_.lo[1] + summary_.hi[1]),
                  summary_.centroid[2]);
    }

    MassProperties<3> mass_properties() const override
    {
        // Signed tetrahedra from a reference point o to each (outward) triangle: V = a.(b x c)/6
        // and int r r^T dV = V/20 (a a^T + b b^T + c c^T + s s^T), s = a + b + c, r from o.
        const Vec<3> o = mesh_.vertices.front();
        Real volume = 0;
        Vec<3> first = Vec<3>::Zero();
        Mat<3> second = Mat<3>::Zero();
        for (const auto& t : mesh_.triangles)
        {
            const Vec<3> a = mesh_.vertices[t[0]] - o, b = mesh_.vertices[t[1]] - o,
                         c = mesh_.vertices[t[2]] - o;
            const Real v = a.dot(b.cross(c)) / 6;
            const Vec<3> sum = a + b + c;
            volume += v;
            first += v * sum / 4;
            second +=
                v / 20 *
                (a * a.transpose() + b * b.transpose() + c * c.transpose() + sum * sum.transpose());
        }
        MassProperties<3> m;
        m.volume = volume;
        const Vec<3> c = first / volume;
        m.centroid = o + c;
        m.second_moment = second - volume * c * c.transpose();
        return m;
    }
    std::vector<Vec<3>> hull_points() const override { return mesh_.vertices; }

    std::vector<SurfaceElement<3>> surface_elements(Real spacing) const override
    {
        if (!(spacing > 0))
            throw InputError("surface elements: spacing must be > 0, got " +
                             std::to_string(spacing));
        std::vector<SurfaceElement<3>> out;
        for (std::size_t t = 0; t < mesh_.triangles.size(); ++t)
        {
            const V3& a = mesh_.vertices[mesh_.triangles[t][0]];
            const V3 u = mesh_.vertices[mesh_.triangles[t][1]] - a;
            const V3 v = mesh_.vertices[mesh_.triangles[t][2]] - a;
            const Real longest = std::max({u.norm(), v.norm(), (v - u).norm()});
            const auto m = std::max<std::size_t>(
                1, static_cast<std::size_t>(std::ceil(longest / spacing - 1e-9)));
            const Real area = 0.5 * u.cross(v).norm() / static_cast<Real>(m * m);
            const V3& normal = face_normal_[t];
            const auto corner = [&](Real i, Real j)
            { return V3(a + u * (i / static_cast<Real>(m)) + v * (j / static_cast<Real>(m))); };
            // Upward sub-triangles (i, j), (i+1, j), (i, j+1) and downward ones
            // (i+1, j), (i+1, j+1), (i, j+1): centroids on the barycentric grid.
            for (std::size_t i = 0; i < m; ++i)
                for (std::size_t j = 0; i + j < m; ++j)
                {
                    const auto fi = static_cast<Real>(i), fj = static_cast<Real>(j);
                    out.push_back({corner(fi + 1.0 / 3, fj + 1.0 / 3), normal, area});
                    if (i + j + 1 < m)
                        out.push_back({corner(fi + 2.0 / 3, fj + 2.0 / 3), normal, area});
                }
        }
        return out;
    }

private:
    /// Face normals; edge pseudo-normals (sum of the two faces' normals); vertex pseudo-normals
    /// (face normals weighted by the face's angle at the vertex).
    void build_normals()
    {
        const std::size_t nt = mesh_.triangles.size();
        face_normal_.resize(nt);
        edge_normal_.assign(nt, {V3::Zero(), V3::Zero(), V3::Zero()});
        vertex_normal_.assign(mesh_.vertices.size(), V3::Zero());
        for (std::size_t t = 0; t < nt; ++t)
        {
            const auto& tri = mesh_.triangles[t];
            const V3& a = mesh_.vertices[tri[0]];
            face_normal_[t] =
                (mesh_.vertices[tri[1]] - a).cross(mesh_.vertices[tri[2]] - a).normalized();
            for (std::size_t k = 0; k < 3; ++k)
            {
                const V3& p = mesh_.vertices[tri[k]];
                const V3 e1 = (mesh_.vertices[tri[(k + 1) % 3]] - p).normalized();
                const V3 e2 = (mesh_.vertices[tri[(k + 2) % 3]] - p).normalized();
                const Real angle = std::acos(std::clamp(e1.dot(e2), Real(-1), Real(1)));
                vertex_normal_[tri[k]] += angle * face_normal_[t];
            }
        }
        std::map<std::pair<std::size_t, std::size_t>, V3> edge_sum;
        for (std::size_t t = 0; t < nt; ++t)
            for (std::size_t k = 0; k < 3; ++k)
            {
                const std::size_t i = mesh_.triangles[t][k], j = mesh_.triangles[t][(k + 1) % 3];
                auto [it, fresh] =
                    edge_sum.try_emplace({std::min(i, j), std::max(i, j)}, V3::Zero());
                it->second += face_normal_[t];
            }
        for (std::size_t t = 0; t < nt; ++t)
            for (std::size_t k = 0; k < 3; ++k)
            {
                const std::size_t i = mesh_.triangles[t][k], j = mesh_.triangles[t][(k + 1) % 3];
                edge_normal_[t][k] = edge_sum.at({std::min(i, j), std::max(i, j)});
            }
    }

    const V3& pseudo_normal(std::uint32_t t, Feature f) const
    {
        const auto& tri = mesh_.triangles[t];
        switch (f)
        {
        case Feature::face:
            return face_normal_[t];
        case Feature::edge0:
            return edge_normal_[t][0];
        case Feature::edge1:
            return edge_normal_[t][1];
        case Feature::edge2:
            return edge_normal_[t][2];
        case Feature::vertex0:
            return vertex_normal_[tri[0]];
        case Feature::vertex1:
            return vertex_normal_[tri[1]];
        case Feature::vertex2:
            return vertex_normal_[tri[2]];
        }
        return face_normal_[t];
    }

    /// Node `index` over order_[first, first + count): a leaf of up to 4 triangles, or split at
    /// the median of the triangle centres along the longest axis of their bounding box.
    void build(std::uint32_t index, std::uint32_t first, std::uint32_t count)
    {
        V3 lo = V3::Constant(std::numeric_limits<Real>::infinity()), hi = -lo;
        V3 clo = lo, chi = hi;
        for (std::uint32_t k = first; k < first + count; ++k)
        {
            const auto& t = mesh_.triangles[order_[k]];
            for (const std::size_t v : t)
            {
                lo = lo.cwiseMin(mesh_.vertices[v]);
                hi = hi.cwiseMax(mesh_.vertices[v]);
            }
            clo = clo.cwiseMin(centre_[order_[k]]);
            chi = chi.cwiseMax(centre_[order_[k]]);
        }
        nodes_[index].lo = lo;
        nodes_[index].hi = hi;
        if (count <= 4)
        {
            nodes_[index].first = first;
            nodes_[index].count = count;
            return;
        }
        int axis = 0;
        (chi - clo).maxCoeff(&axis);
        const std::uint32_t half = count / 2;
        std::nth_element(
            order_.begin() + first, order_.begin() + first + half, order_.begin() + first + count,
            [&](std::uint32_t p, std::uint32_t q) { return centre_[p][axis] < centre_[q][axis]; });
        const auto left = static_cast<std::uint32_t>(nodes_.size());
        nodes_.push_back({});
        nodes_.push_back({});
        nodes_[index].first = left;
        nodes_[index].count = 0;
        build(left, first, half);
        build(left + 1, first + half, count - half);
    }

    TriangleMesh mesh_;
    MeshSummary summary_;
    std::vector<V3> face_normal_;
    std::vector<std::array<V3, 3>> edge_normal_;
    std::vector<V3> vertex_normal_;
    std::vector<V3> centre_;
    std::vector<std::uint32_t> order_;
    std::vector<Node> nodes_;
};

} // namespace

std::unique_ptr<Shape<3>> make_mesh_shape(const TriangleMesh& mesh)
{
    return std::make_unique<MeshShape>(mesh);
}

} // namespace isph::geometry
