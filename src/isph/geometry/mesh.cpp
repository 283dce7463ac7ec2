// geometry: STL and OBJ readers and the solid checks of a triangle mesh.
//
// Hand-written rather than a library: the readers need only STL facets and OBJ v/f records (about
// a hundred lines; tinyobjloader would add a dependency for the OBJ half only), and the checks are
// edge counting over a sorted edge list, signed volumes and winding numbers, which no Debian 12
// library offers as such under a licence compatible with Apache-2.0 (CGAL's Polygon mesh
// processing, which has them, is GPL). docs/geometry.md compares the options.
#include "isph/geometry/mesh.hpp"

#include "isph/core/error.hpp"

#include <Eigen/Geometry>
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <numbers>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace isph::geometry
{
namespace
{

std::string point_text(const Vec<3>& p)
{
    return fmt::format("({:.6g}, {:.6g}, {:.6g})", p[0], p[1], p[2]);
}

/// Builds a mesh from triangle corners, merging vertices of identical coordinates.
class Welder
{
public:
    std::size_t vertex(const Vec<3>& p)
    {
        const std::array<Real, 3> key{p[0], p[1], p[2]};
        const auto [it, fresh] = index_.try_emplace(key, mesh.vertices.size());
        if (fresh)
            mesh.vertices.push_back(p);
        return it->second;
    }
    void triangle(const Vec<3>& a, const Vec<3>& b, const Vec<3>& c)
    {
        mesh.triangles.push_back({vertex(a), vertex(b), vertex(c)});
    }
    TriangleMesh mesh;

private:
    std::map<std::array<Real, 3>, std::size_t> index_;
};

std::string lower(std::string s)
{
    std::transform(s.begin(), s.end(), s.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

std::string read_all(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    if (!in)
        throw InputError("cannot open the mesh file '" + path + "'");
    std::ostringstream s;
    s << in.rdbuf();
    if (in.bad())
        throw InputError("cannot read the mesh file '" + path + "'");
    return s.str();
}

TriangleMesh read_binary_stl(const std::string& data, std::uint32_t count)
{
    Welder w;
    const auto number = [&](std::size_t at)
    {
        float f = 0; // STL stores little-endian IEEE floats, the byte order of the hosts isph
        std::memcpy(&f, data.data() + at, sizeof f); // builds on (x86-64, aarch64)
        return static_cast<Real>(f);
    };
    for (std::uint32_t t = 0; t < count; ++t)
    {
        const std::size_t at = 84 + 50 * static_cast<std::size_t>(t) + 12; // after the normal
        std::array<Vec<3>, 3> v;
        for (std::size_t k = 0; k < 3; ++k)
            v[k] = Vec<3>(number(at + 12 * k), number(at + 12 * k + 4), number(at + 12 * k + 8));
        w.triangle(v[0], v[1], v[2]);
    }
    return std::move(w.mesh);
}

TriangleMesh read_ascii_stl(const std::string& data, const std::string& path)
{
    Welder w;
    std::istringstream in(data);
    std::string line;
    long line_no = 0;
    std::vector<Vec<3>> corners;
    bool in_facet = false;
    const auto fail = [&](const std::string& what)
    { throw InputError(fmt::format("{}:{}: ASCII STL: {}", path, line_no, what)); };
    while (std::getline(in, line))
    {
        ++line_no;
        std::istringstream ls(line);
        std::string word;
        if (!(ls >> word))
            continue;
        word = lower(word);
        if (word == "facet")
        {
            if (in_facet)
                fail("'facet' before the previous facet's 'endfacet'");
            in_facet = true;
            corners.clear();
        }
        else if (word == "vertex")
        {
            if (!in_facet)
                fail("'vertex' outside a facet");
            Real x = 0, y = 0, z = 0;
            if (!(ls >> x >> y >> z))
                fail("a vertex needs three numbers");
            corners.emplace_back(x, y, z);
        }
        else if (word == "endfacet")
        {
            if (!in_facet || corners.size() != 3)
                fail(fmt::format("a facet needs exactly 3 vertices, found {}", corners.size()));
            w.triangle(corners[0], corners[1], corners[2]);
            in_facet = false;
        }
    }
    if (in_facet)
        fail("the file ends inside a facet");
    return std::move(w.mesh);
}

TriangleMesh read_obj(const std::string& data, const std::string& path)
{
    std::vector<Vec<3>> v;
    std::vector<std::array<std::size_t, 3>> faces;
    std::istringstream in(data);
    std::string line;
    long line_no = 0;
    const auto fail = [&](const std::string& what)
    { throw InputError(fmt::format("{}:{}: OBJ: {}", path, line_no, what)); };
    while (std::getline(in, line))
    {
        ++line_no;
        std::istringstream ls(line);
        std::string word;
        if (!(ls >> word) || word[0] == '#')
            continue;
        if (word == "v")
        {
            Real x = 0, y = 0, z = 0;
            if (!(ls >> x >> y >> z))
                fail("a vertex 'v' needs three numbers");
            v.emplace_back(x, y, z);
        }
        else if (word == "f")
        {
            std::vector<std::size_t> corner;
            for (std::string token; ls >> token;)
            {
                // "i", "i/t", "i//n" or "i/t/n": the vertex index is the part before the slash.
                const std::string index = token.substr(0, token.find('/'));
                long long i = 0;
                try
                {
                    std::size_t used = 0;
                    i = std::stoll(index, &used);
                    if (used != index.size())
                        throw std::invalid_argument(index);
                }
                catch (const std::exception&)
                {
                    fail("face corner '" + token + "' is not a vertex index");
                }
                const auto n = static_cast<long long>(v.size());
                const long long k = i > 0 ? i - 1 : n + i; // 1-based, or relative if negative
                if (i == 0 || k < 0 || k >= n)
                    fail(fmt::format("face corner {} refers to no vertex ({} defined so far)", i,
                                     n));
                corner.push_back(static_cast<std::size_t>(k));
            }
            if (corner.size() < 3)
                fail(fmt::format("a face needs at least 3 corners, found {}", corner.size()));
            for (std::size_t k = 1; k + 1 < corner.size(); ++k)
                faces.push_back({corner[0], corner[k], corner[k + 1]});
        }
    }
    Welder w;
    for (const auto& f : faces)
        w.triangle(v[f[0]], v[f[1]], v[f[2]]);
    return std::move(w.mesh);
}

/// An undirected edge (lower vertex index first) of triangle `triangle`, and whether the
/// triangle runs along it from the lower to the higher index.
struct EdgeUse
{
    std::size_t a, b;
    std::size_t triangle;
    bool forward;
};

std::vector<EdgeUse> edge_uses(const TriangleMesh& m)
{
    std::vector<EdgeUse> uses;
    uses.reserve(3 * m.triangles.size());
    for (std::size_t t = 0; t < m.triangles.size(); ++t)
        for (std::size_t k = 0; k < 3; ++k)
        {
            const std::size_t i = m.triangles[t][k], j = m.triangles[t][(k + 1) % 3];
            uses.push_back({std::min(i, j), std::max(i, j), t, i < j});
        }
    std::sort(uses.begin(), uses.end(),
              [](const EdgeUse& x, const EdgeUse& y) {
                  return x.a != y.a ? x.a < y.a
                                    : (x.b != y.b ? x.b < y.b : x.triangle < y.triangle);
              });
    return uses;
}

/// Union-find over triangles (shells).
std::size_t root(std::vector<std::size_t>& parent, std::size_t i)
{
    while (parent[i] != i)
        i = parent[i] = parent[parent[i]];
    return i;
}

/// "N edges ..., e.g. at (..), (..), (..)": the first few offending locations.
std::string listed(std::size_t count, const std::string& what, const std::vector<Vec<3>>& where)
{
    std::string s = fmt::format("{} {}", count, what);
    if (!where.empty())
    {
        s += ", at ";
        for (std::size_t i = 0; i < where.size() && i < 3; ++i)
            s += (i ? ", " : "") + point_text(where[i]);
        if (count > 3)
            s += ", ...";
        s += " m";
    }
    return s;
}

/// Whether triangles (a0, a1, a2) and (b0, b1, b2), sharing no vertex, cross: the interval test
/// on the line where their planes meet (Moller 1997). Touching (within `eps`, m) and coplanar
/// triangles count as not crossing: a closed, manifold, consistently oriented surface whose
/// triangles cross somewhere also has a pair crossing at an angle.
bool triangles_cross(const std::array<Vec<3>, 3>& a, const std::array<Vec<3>, 3>& b, Real eps)
{
    const auto plane_distances = [](const std::array<Vec<3>, 3>& p, const std::array<Vec<3>, 3>& q,
                                    Vec<3>& n) -> std::array<Real, 3>
    {
        n = (p[1] - p[0]).cross(p[2] - p[0]);
        const Real len = n.norm();
        n /= len;
        return {n.dot(q[0] - p[0]), n.dot(q[1] - p[0]), n.dot(q[2] - p[0])};
    };
    const auto one_side = [eps](const std::array<Real, 3>& d) {
        return (d[0] > -eps && d[1] > -eps && d[2] > -eps) ||
               (d[0] < eps && d[1] < eps && d[2] < eps);
    };
    Vec<3> na, nb;
    const auto db = plane_distances(a, b, na); // b's corners from a's plane
    if (one_side(db))
        return false;
    const auto da = plane_distances(b, a, nb); // a's corners from b's plane
    if (one_side(da))
        return false;
    const Vec<3> line = na.cross(nb);
    if (!(line.norm() > 1e-12))
        return false; // coplanar
    // Each triangle's interval on the line: where its two edges that cross the other's plane
    // meet it.
    const auto interval = [&](const std::array<Vec<3>, 3>& p, const std::array<Real, 3>& d)
    {
        Real lo = std::numeric_limits<Real>::infinity(), hi = -lo;
        for (int i = 0; i < 3; ++i)
        {
            const int j = (i + 1) % 3;
            if ((d[i] > 0) == (d[j] > 0))
                continue;
            const Real s = d[i] / (d[i] - d[j]);
            const Real x = line.dot(p[i] + s * (p[j] - p[i]));
            lo = std::min(lo, x);
            hi = std::max(hi, x);
        }
        return std::pair{lo, hi};
    };
    const auto [a_lo, a_hi] = interval(a, da);
    const auto [b_lo, b_hi] = interval(b, db);
    const Real scale = line.norm();
    return std::min(a_hi, b_hi) - std::max(a_lo, b_lo) > eps * scale;
}

} // namespace

TriangleMesh read_mesh(const std::string& path)
{
    const std::string ext = lower(path.substr(
        path.find_last_of('.') == std::string::npos ? path.size() : path.find_last_of('.')));
    if (ext != ".stl" && ext != ".obj")
        throw InputError("mesh file '" + path +
                         "': unknown format; the name must end in .stl or .obj");
    const std::string data = read_all(path);
    TriangleMesh m;
    if (ext == ".obj")
        m = read_obj(data, path);
    else
    {
        std::uint32_t count = 0;
        if (data.size() >= 84)
            std::memcpy(&count, data.data() + 80, sizeof count);
        const bool binary = data.size() >= 84 && data.size() == 84 + 50 * std::size_t{count};
        const std::size_t first = data.find_first_not_of(" \t\r\n");
        const bool ascii = first != std::string::npos && lower(data.substr(first, 5)) == "solid";
        if (binary)
            m = read_binary_stl(data, count);
        else if (ascii)
            m = read_ascii_stl(data, path);
        else
            throw InputError(fmt::format(
                "mesh file '{}': not an STL file: {} bytes is not the size of a binary STL "
                "(84 + 50 per triangle) and the text does not begin with 'solid'",
                path, data.size()));
    }
    if (m.triangles.empty())
        throw InputError("mesh file '" + path + "' holds no triangles");
    return m;
}

TriangleMesh placed(const TriangleMesh& mesh, Real scale, const std::array<Real, 3>& rotation_deg,
                    const std::array<Real, 3>& translation)
{
    const Real to_rad = std::numbers::pi_v<Real> / 180;
    const Eigen::Matrix<Real, 3, 3> r =
        (Eigen::AngleAxis<Real>(rotation_deg[2] * to_rad, Vec<3>::UnitZ()) *
         Eigen::AngleAxis<Real>(rotation_deg[1] * to_rad, Vec<3>::UnitY()) *
         Eigen::AngleAxis<Real>(rotation_deg[0] * to_rad, Vec<3>::UnitX()))
            .toRotationMatrix();
    const Vec<3> t(translation[0], translation[1], translation[2]);
    TriangleMesh out = mesh;
    for (auto& v : out.vertices)
        v = r * (scale * v) + t;
    return out;
}

Real winding_number(const TriangleMesh& mesh, const Vec<3>& x,
                    const std::vector<std::size_t>& subset)
{
    Real sum = 0;
    const auto add = [&](std::size_t t)
    {
        const auto& tri = mesh.triangles[t];
        const Vec<3> a = mesh.vertices[tri[0]] - x;
        const Vec<3> b = mesh.vertices[tri[1]] - x;
        const Vec<3> c = mesh.vertices[tri[2]] - x;
        const Real la = a.norm(), lb = b.norm(), lc = c.norm();
        const Real num = a.dot(b.cross(c));
        const Real den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
        sum += 2 * std::atan2(num, den);
    };
    if (subset.empty())
        for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
            add(t);
    else
        for (const std::size_t t : subset)
            add(t);
    return sum / (4 * std::numbers::pi_v<Real>);
}

MeshSummary check_solid_mesh(const TriangleMesh& m)
{
    MeshSummary s;
    s.triangles = m.triangles.size();
    if (m.triangles.empty())
        throw InputError("the mesh holds no triangles");
    s.lo = s.hi = m.vertices[m.triangles[0][0]];
    for (const auto& v : m.vertices)
    {
        if (!v.allFinite())
            throw InputError("the mesh has a vertex that is not finite: " + point_text(v));
        s.lo = s.lo.cwiseMin(v);
        s.hi = s.hi.cwiseMax(v);
    }
    const Real size = (s.hi - s.lo).norm();
    const auto mid = [&](std::size_t i, std::size_t j)
    { return Vec<3>(0.5 * (m.vertices[i] + m.vertices[j])); };

    // Degenerate triangles: no area, no normal.
    std::vector<Vec<3>> where;
    std::size_t degenerate = 0;
    for (const auto& t : m.triangles)
    {
        const Vec<3>& a = m.vertices[t[0]];
        const Real area2 = (m.vertices[t[1]] - a).cross(m.vertices[t[2]] - a).norm();
        if (!(area2 > 1e-12 * size * size))
        {
            if (where.size() < 3)
                where.push_back((a + m.vertices[t[1]] + m.vertices[t[2]]) / 3);
            ++degenerate;
        }
    }
    if (degenerate > 0)
        throw InputError("the mesh has " +
                         listed(degenerate, "degenerate (zero-area) triangles", where));

    // Edges: each must belong to exactly two triangles that run along it in opposite directions.
    const std::vector<EdgeUse> uses = edge_uses(m);
    std::vector<Vec<3>> open, non_manifold, flipped;
    std::size_t n_open = 0, n_non_manifold = 0, n_flipped = 0;
    std::vector<std::size_t> parent(m.triangles.size());
    std::iota(parent.begin(), parent.end(), std::size_t{0});
    for (std::size_t i = 0; i < uses.size();)
    {
        std::size_t j = i;
        while (j < uses.size() && uses[j].a == uses[i].a && uses[j].b == uses[i].b)
            ++j;
        const std::size_t count = j - i;
        const Vec<3> at = mid(uses[i].a, uses[i].b);
        if (count == 1)
        {
            if (open.size() < 3)
                open.push_back(at);
            ++n_open;
        }
        else if (count > 2)
        {
            if (non_manifold.size() < 3)
                non_manifold.push_back(at);
            ++n_non_manifold;
        }
        else
        {
            if (uses[i].forward == uses[i + 1].forward)
            {
                if (flipped.size() < 3)
                    flipped.push_back(at);
                ++n_flipped;
            }
            parent[root(parent, uses[i].triangle)] = root(parent, uses[i + 1].triangle);
        }
        i = j;
    }
    std::string problems;
    if (n_open > 0)
        problems += "; " + listed(n_open,
                                  "open edges (each on one triangle only: a missing face or a "
                                  "hole)",
                                  open);
    if (n_non_manifold > 0)
        problems += "; " + listed(n_non_manifold,
                                  "non-manifold edges (each shared by three or more triangles)",
                                  non_manifold);
    if (n_flipped > 0)
        problems += "; " + listed(n_flipped,
                                  "edges whose two triangles run the same way (a flipped face: "
                                  "the orientation is inconsistent)",
                                  flipped);
    if (!problems.empty())
        throw InputError("the mesh is not the closed, consistently oriented surface of a solid: " +
                         problems.substr(2));

    // Shells: signed volume (divergence theorem, relative to the box's corner for accuracy).
    std::map<std::size_t, std::vector<std::size_t>> shells;
    for (std::size_t t = 0; t < m.triangles.size(); ++t)
        shells[root(parent, t)].push_back(t);
    s.shells = shells.size();
    Vec<3> moment = Vec<3>::Zero();
    std::vector<std::vector<std::size_t>> shell_list;
    for (const auto& [r, tris] : shells)
    {
        Real volume = 0;
        for (const std::size_t t : tris)
        {
            const Vec<3> a = m.vertices[m.triangles[t][0]] - s.lo;
            const Vec<3> b = m.vertices[m.triangles[t][1]] - s.lo;
            const Vec<3> c = m.vertices[m.triangles[t][2]] - s.lo;
            const Real v6 = a.dot(b.cross(c));
            volume += v6 / 6;
            moment += v6 / 24 * (a + b + c);
        }
        const Vec<3>& at = m.vertices[m.triangles[tris[0]][0]];
        if (!(std::abs(volume) > 1e-12 * size * size * size))
            throw InputError(fmt::format("shell {} of the mesh (a vertex at {} m) encloses no "
                                         "volume",
                                         shell_list.size() + 1, point_text(at)));
        if (volume < 0)
            throw InputError(fmt::format(
                "shell {} of the mesh (a vertex at {} m) has its normals pointing inwards (its "
                "volume is {:.6g} m^3 < 0): reverse the order of the vertices of its faces",
                shell_list.size() + 1, point_text(at), volume));
        s.volume += volume;
        shell_list.push_back(tris);
    }
    s.centroid = s.lo + moment / s.volume;

    // Shells apart: no vertex of one inside another (winding number about 1 there, 0 outside).
    for (std::size_t i = 0; i < shell_list.size(); ++i)
        for (std::size_t j = 0; j < shell_list.size(); ++j)
        {
            if (i == j)
                continue;
            std::vector<std::size_t> corners;
            for (const std::size_t t : shell_list[i])
                corners.insert(corners.end(), m.triangles[t].begin(), m.triangles[t].end());
            std::sort(corners.begin(), corners.end());
            corners.erase(std::unique(corners.begin(), corners.end()), corners.end());
            std::size_t inside = 0;
            Vec<3> first;
            for (const std::size_t v : corners)
                if (winding_number(m, m.vertices[v], shell_list[j]) > 0.5)
                {
                    if (inside++ == 0)
                        first = m.vertices[v];
                }
            if (inside > 0)
                throw InputError(fmt::format(
                    "shells {} and {} of the mesh overlap: {} vertices of shell {} lie inside "
                    "shell {} (the first at {} m); a solid's surface may not cross or enclose "
                    "itself (merge the shells into one surface)",
                    i + 1, j + 1, inside, i + 1, j + 1, point_text(first)));
        }
    // No two triangles that share no vertex may cross (a shell cutting through itself, or two
    // shells crossing): a sweep over the triangles' boxes sorted by their lowest x.
    {
        const std::size_t n = m.triangles.size();
        std::vector<std::array<Vec<3>, 3>> corner(n);
        std::vector<Vec<3>> box_lo(n), box_hi(n);
        for (std::size_t t = 0; t < n; ++t)
        {
            for (int k = 0; k < 3; ++k)
                corner[t][us(k)] = m.vertices[m.triangles[t][us(k)]];
            box_lo[t] = corner[t][0].cwiseMin(corner[t][1]).cwiseMin(corner[t][2]);
            box_hi[t] = corner[t][0].cwiseMax(corner[t][1]).cwiseMax(corner[t][2]);
        }
        std::vector<std::size_t> order(n);
        std::iota(order.begin(), order.end(), std::size_t{0});
        std::sort(order.begin(), order.end(),
                  [&](std::size_t p, std::size_t q) { return box_lo[p][0] < box_lo[q][0]; });
        const Real eps = 1e-9 * size;
        std::size_t crossing = 0;
        std::vector<Vec<3>> where;
        for (std::size_t i = 0; i < n; ++i)
        {
            const std::size_t p = order[i];
            for (std::size_t j = i + 1; j < n && box_lo[order[j]][0] <= box_hi[p][0] + eps; ++j)
            {
                const std::size_t q = order[j];
                if ((box_lo[q].array() > box_hi[p].array() + eps).any() ||
                    (box_lo[p].array() > box_hi[q].array() + eps).any())
                    continue;
                const auto& tp = m.triangles[p];
                const auto& tq = m.triangles[q];
                bool shared = false;
                for (const std::size_t u : tp)
                    for (const std::size_t v : tq)
                        shared = shared || u == v;
                if (shared || !triangles_cross(corner[p], corner[q], eps))
                    continue;
                if (crossing++ < 3)
                    where.push_back((corner[p][0] + corner[p][1] + corner[p][2]) / 3);
            }
        }
        if (crossing > 0)
            throw InputError(listed(crossing,
                                    "pairs of triangles that cross each other (the "
                                    "surface cuts through itself, or two shells "
                                    "cross)",
                                    where) +
                             "; a solid's surface may not cross itself");
    }

    return s;
}

void write_binary_stl(const TriangleMesh& mesh, const std::string& path)
{
    std::ofstream out(path, std::ios::binary);
    char header[80] = "isph binary STL";
    out.write(header, sizeof header);
    const auto count = static_cast<std::uint32_t>(mesh.triangles.size());
    out.write(reinterpret_cast<const char*>(&count), sizeof count);
    for (const auto& t : mesh.triangles)
    {
        const Vec<3>& a = mesh.vertices[t[0]];
        const Vec<3>& b = mesh.vertices[t[1]];
        const Vec<3>& c = mesh.vertices[t[2]];
        const Vec<3> n = (b - a).cross(c - a).normalized();
        for (const Vec<3>& p : {n, a, b, c})
            for (int d = 0; d < 3; ++d)
            {
                const auto f = static_cast<float>(p[d]);
                out.write(reinterpret_cast<const char*>(&f), sizeof f);
            }
        const std::uint16_t attribute = 0;
        out.write(reinterpret_cast<const char*>(&attribute), sizeof attribute);
    }
    if (!out)
        throw std::runtime_error("cannot write " + path);
}

TriangleMesh icosphere(const Vec<3>& centre, Real radius, int levels)
{
    const Real g = (1 + std::sqrt(5.0)) / 2;
    std::vector<Vec<3>> v{{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0},
                          {0, -1, g}, {0, 1, g}, {0, -1, -g}, {0, 1, -g},
                          {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}};
    std::vector<std::array<std::size_t, 3>> t{
        {0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
        {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
        {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
    for (auto& p : v)
        p.normalize();
    for (int l = 0; l < levels; ++l)
    {
        std::map<std::pair<std::size_t, std::size_t>, std::size_t> mid;
        const auto middle = [&](std::size_t a, std::size_t b)
        {
            const auto key = std::minmax(a, b);
            const auto it = mid.find(key);
            if (it != mid.end())
                return it->second;
            v.push_back((v[a] + v[b]).normalized());
            return mid[key] = v.size() - 1;
        };
        std::vector<std::array<std::size_t, 3>> next;
        for (const auto& f : t)
        {
            const std::size_t a = middle(f[0], f[1]), b = middle(f[1], f[2]),
                              c = middle(f[2], f[0]);
            next.push_back({f[0], a, c});
            next.push_back({f[1], b, a});
            next.push_back({f[2], c, b});
            next.push_back({a, b, c});
        }
        t = next;
    }
    TriangleMesh m;
    for (const auto& p : v)
        m.vertices.push_back(centre + radius * p);
    m.triangles = t;
    return m;
}

} // namespace isph::geometry
