// Triangle meshes: the STL and OBJ readers, the solid checks (open, non-manifold, flipped,
// inward, overlapping shells), and the mesh as a shape (closest point and signed distance against
// a box, a prism and a sphere; lattice points inside against volume / dp^3).
#include "isph/core/error.hpp"
#include "isph/geometry/lattice.hpp"
#include "isph/geometry/mesh.hpp"
#include "isph/geometry/mesh_shape.hpp"
#include "isph/geometry/shape.hpp"
#include "isph/io/case_file.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <random>
#include <string>

using namespace isph;
using geometry::TriangleMesh;

namespace
{

/// A fresh folder under the system's temporary folder.
std::string temp_dir(const std::string& name)
{
    const auto dir = std::filesystem::temp_directory_path() / ("isph_test_mesh_" + name);
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir.string();
}

void write_text(const std::string& path, const std::string& text)
{
    std::ofstream(path, std::ios::binary) << text;
}

/// A convex polygon [x, z] extruded along y, triangles oriented outward (convex: away from the
/// centre).
TriangleMesh prism(const std::vector<std::array<Real, 2>>& section, Real y0, Real y1)
{
    TriangleMesh m;
    const std::size_t n = section.size();
    for (const Real y : {y0, y1})
        for (const auto& p : section)
            m.vertices.emplace_back(p[0], y, p[1]);
    std::vector<std::array<std::size_t, 3>> t;
    for (std::size_t i = 0; i < n; ++i)
    {
        const std::size_t j = (i + 1) % n;
        t.push_back({i, j, n + j});
        t.push_back({i, n + j, n + i});
    }
    for (std::size_t k = 1; k + 1 < n; ++k)
    {
        t.push_back({0, k, k + 1});
        t.push_back({n, n + k, n + k + 1});
    }
    Vec<3> centre = Vec<3>::Zero();
    for (const auto& v : m.vertices)
        centre += v / static_cast<Real>(m.vertices.size());
    for (auto tri : t)
    {
        const Vec<3>& a = m.vertices[tri[0]];
        const Vec<3> normal = (m.vertices[tri[1]] - a).cross(m.vertices[tri[2]] - a);
        if (normal.dot(a - centre) < 0)
            std::swap(tri[1], tri[2]);
        m.triangles.push_back(tri);
    }
    return m;
}

TriangleMesh cube(const Vec<3>& lo, const Vec<3>& hi)
{
    return prism({{lo[0], lo[2]}, {hi[0], lo[2]}, {hi[0], hi[2]}, {lo[0], hi[2]}}, lo[1], hi[1]);
}

std::string error_of(const TriangleMesh& m)
{
    try
    {
        (void)geometry::check_solid_mesh(m);
    }
    catch (const InputError& e)
    {
        return e.what();
    }
    return "";
}

/// Lattice points (the global dp lattice) inside the shape.
std::size_t points_inside(const geometry::Shape<3>& s, Real dp)
{
    Vec<3> lo, hi;
    s.bounds(lo, hi);
    std::size_t n = 0;
    for (const auto& x : geometry::lattice_points_in_box<3>(lo, hi, dp))
        n += s.closest(x).signed_distance < 0;
    return n;
}

// The girder of the flume (x-z section of docs, extruded 0.15 m): area 0.0096 m^2.
const std::vector<std::array<Real, 2>> girder{{0.1, 0.16}, {0.3, 0.16}, {0.26, 0.1}, {0.14, 0.1}};

} // namespace

TEST(MeshReader, BinaryAsciiStlAndObjGiveTheSameCube)
{
    const std::string dir = temp_dir("readers");
    const TriangleMesh c = cube(Vec<3>(0, 0, 0), Vec<3>(1, 2, 3));
    geometry::write_binary_stl(c, dir + "/cube.stl");
    std::string ascii = "solid cube\n";
    for (const auto& t : c.triangles)
    {
        ascii += "  facet normal 0 0 0\n    outer loop\n";
        for (const std::size_t i : t)
            ascii += "      vertex " + std::to_string(c.vertices[i][0]) + " " +
                     std::to_string(c.vertices[i][1]) + " " + std::to_string(c.vertices[i][2]) +
                     "\n";
        ascii += "    endloop\n  endfacet\n";
    }
    ascii += "endsolid cube\n";
    write_text(dir + "/cube_ascii.STL", ascii);
    // OBJ: quads, v/vt/vn corners, a negative (relative) index, comments and other records.
    write_text(dir + "/cube.obj", "# cube\nmtllib none.mtl\no cube\n"
                                  "v 0 0 0\nv 1 0 0\nv 1 2 0\nv 0 2 0\n"
                                  "v 0 0 3\nv 1 0 3\nv 1 2 3\nv 0 2 3\nvn 0 0 1\n"
                                  "f 1 4 3 2\nf 5/1 6/1 7/1 8/1\nf 1//1 2//1 6//1 5//1\n"
                                  "f 2 3 7 6\nf 3 4 8 7\nf 4 1 5 -1\n");
    for (const std::string name : {"cube.stl", "cube_ascii.STL", "cube.obj"})
    {
        const TriangleMesh m = geometry::read_mesh(dir + "/" + name);
        EXPECT_EQ(m.vertices.size(), 8u) << name; // STL's repeated corners merged
        EXPECT_EQ(m.triangles.size(), 12u) << name;
        const auto s = geometry::check_solid_mesh(m);
        EXPECT_NEAR(s.volume, 6.0, 1e-12) << name;
        EXPECT_EQ(s.shells, 1u) << name;
        EXPECT_NEAR((s.centroid - Vec<3>(0.5, 1, 1.5)).norm(), 0, 1e-12) << name;
        EXPECT_NEAR((s.hi - Vec<3>(1, 2, 3)).norm(), 0, 1e-12) << name;
    }
}

TEST(MeshReader, RefusesBadFilesWithTheProblem)
{
    const std::string dir = temp_dir("bad_files");
    const auto message = [&](const std::string& name, const std::string& text)
    {
        write_text(dir + "/" + name, text);
        try
        {
            (void)geometry::read_mesh(dir + "/" + name);
        }
        catch (const InputError& e)
        {
            return std::string(e.what());
        }
        return std::string();
    };
    EXPECT_NE(message("a.ply", "ply").find("must end in .stl or .obj"), std::string::npos);
    EXPECT_NE(message("a.stl", "not an stl").find("not an STL file"), std::string::npos);
    EXPECT_NE(message("b.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 "
                               "0\nendloop\nendfacet\nendsolid\n")
                  .find("b.stl:7: ASCII STL: a facet needs exactly 3 vertices, found 2"),
              std::string::npos);
    EXPECT_NE(message("c.obj", "v 0 0 0\nv 1 0 0\nf 1 2 3\n")
                  .find("c.obj:3: OBJ: face corner 3 refers to no vertex"),
              std::string::npos);
    EXPECT_NE(message("d.obj", "v 0 0 0\n").find("holds no triangles"), std::string::npos);
    EXPECT_THROW((void)geometry::read_mesh(dir + "/missing.stl"), InputError);
}

TEST(MeshChecks, BrokenMeshesAreRefusedNamingTheProblem)
{
    const TriangleMesh c = cube(Vec<3>(0, 0, 0), Vec<3>(1, 1, 1));
    EXPECT_EQ(error_of(c), "");
    // A missing face: three open edges.
    TriangleMesh open = c;
    open.triangles.pop_back();
    const std::string e_open = error_of(open);
    EXPECT_NE(e_open.find("3 open edges (each on one triangle only: a missing face or a hole), at "
                          "("),
              std::string::npos)
        << e_open;
    // A flipped face: its three edges run the same way as their neighbours'.
    TriangleMesh flipped = c;
    std::swap(flipped.triangles[3][1], flipped.triangles[3][2]);
    const std::string e_flip = error_of(flipped);
    EXPECT_NE(e_flip.find("edges whose two triangles run the same way (a flipped face"),
              std::string::npos)
        << e_flip;
    // Every face flipped: consistent but inward.
    TriangleMesh inward = c;
    for (auto& t : inward.triangles)
        std::swap(t[1], t[2]);
    EXPECT_NE(error_of(inward).find("normals pointing inwards (its volume is -1 m^3 < 0)"),
              std::string::npos)
        << error_of(inward);
    // Two overlapping shells.
    TriangleMesh two = c;
    const TriangleMesh d = cube(Vec<3>(0.5, 0.5, 0.5), Vec<3>(1.5, 1.5, 1.5));
    for (const auto& t : d.triangles)
        two.triangles.push_back({t[0] + 8, t[1] + 8, t[2] + 8});
    two.vertices.insert(two.vertices.end(), d.vertices.begin(), d.vertices.end());
    EXPECT_NE(error_of(two).find("shells 1 and 2 of the mesh overlap: 1 vertices of shell 1 lie "
                                 "inside shell 2"),
              std::string::npos)
        << error_of(two);
    // Two shells that cross with no vertex of either inside the other: a bar through a cube.
    TriangleMesh bar = c;
    const TriangleMesh b = cube(Vec<3>(-1, 0.4, 0.4), Vec<3>(2, 0.6, 0.6));
    for (const auto& t : b.triangles)
        bar.triangles.push_back({t[0] + 8, t[1] + 8, t[2] + 8});
    bar.vertices.insert(bar.vertices.end(), b.vertices.begin(), b.vertices.end());
    EXPECT_NE(error_of(bar).find("pairs of triangles that cross each other"), std::string::npos)
        << error_of(bar);
    // One shell cutting through itself: the cube's corner (1, 1, 1) pushed down through the
    // bottom face to (0.4, 0.4, -0.3); its edges, their orientation and a positive volume are
    // unchanged, only its faces cross.
    TriangleMesh folded = c;
    for (auto& v : folded.vertices)
        if (v == Vec<3>(1, 1, 1))
            v = Vec<3>(0.4, 0.4, -0.3);
    EXPECT_NE(error_of(folded).find("cross each other (the surface cuts through itself"),
              std::string::npos)
        << error_of(folded);
    // Two shells apart are one valid solid.
    TriangleMesh apart = c;
    const TriangleMesh f = cube(Vec<3>(2, 0, 0), Vec<3>(3, 1, 1));
    for (const auto& t : f.triangles)
        apart.triangles.push_back({t[0] + 8, t[1] + 8, t[2] + 8});
    apart.vertices.insert(apart.vertices.end(), f.vertices.begin(), f.vertices.end());
    EXPECT_EQ(error_of(apart), "");
    EXPECT_NEAR(geometry::check_solid_mesh(apart).volume, 2.0, 1e-12);
    // A non-manifold edge: a fin of two triangles on an edge of the cube.
    TriangleMesh fin = c;
    fin.vertices.emplace_back(-1, -1, 0.5);
    const auto& e = c.triangles[0];
    fin.triangles.push_back({e[0], e[1], 8});
    fin.triangles.push_back({e[1], e[0], 8});
    EXPECT_NE(error_of(fin).find("non-manifold edges (each shared by three or more triangles)"),
              std::string::npos)
        << error_of(fin);
    // A degenerate triangle.
    TriangleMesh flat = c;
    flat.triangles[0][2] = flat.triangles[0][1];
    EXPECT_NE(error_of(flat).find("degenerate (zero-area) triangles"), std::string::npos);
}

TEST(MeshShape, CubeMatchesTheBoxExactly)
{
    const Vec<3> lo(0.1, -0.2, 0.3), hi(0.5, 0.4, 0.6);
    const auto mesh = geometry::make_mesh_shape(cube(lo, hi));
    const auto box = geometry::make_box<3>(lo, hi);
    std::mt19937 rng(7);
    std::uniform_real_distribution<Real> u(-0.5, 1.0);
    for (int i = 0; i < 20000; ++i)
    {
        const Vec<3> x(u(rng), u(rng), u(rng));
        const auto a = mesh->closest(x), b = box->closest(x);
        ASSERT_NEAR(a.signed_distance, b.signed_distance, 1e-12) << x.transpose();
        ASSERT_NEAR((a.point - x).norm(), std::abs(a.signed_distance), 1e-12);
    }
    // Analytic values: centre, outside a face, an edge and a corner.
    EXPECT_NEAR(mesh->closest(Vec<3>(0.3, 0.1, 0.45)).signed_distance, -0.15, 1e-12);
    EXPECT_NEAR(mesh->closest(Vec<3>(0.3, 0.1, 0.7)).signed_distance, 0.1, 1e-12);
    EXPECT_NEAR(mesh->closest(Vec<3>(0.6, 0.1, 0.7)).signed_distance, std::sqrt(0.02), 1e-12);
    EXPECT_NEAR(mesh->closest(Vec<3>(0.6, 0.5, 0.7)).signed_distance, std::sqrt(0.03), 1e-12);
    Vec<3> blo, bhi;
    mesh->bounds(blo, bhi);
    EXPECT_NEAR((blo - lo).norm() + (bhi - hi).norm(), 0, 1e-15);
    EXPECT_NEAR((mesh->centroid() - box->centroid()).norm(), 0, 1e-12);
}

TEST(MeshShape, GirderMatchesTheExtrudedPolygonOnSlantedFacesAndEdges)
{
    const auto mesh = geometry::make_mesh_shape(prism(girder, 0.045, 0.195));
    const auto poly = geometry::make_extruded_polygon(girder, 0.045, 0.195);
    std::mt19937 rng(11);
    std::uniform_real_distribution<Real> ux(0.0, 0.4), uy(0.0, 0.24), uz(0.05, 0.21);
    for (int i = 0; i < 20000; ++i)
    {
        const Vec<3> x(ux(rng), uy(rng), uz(rng));
        const auto a = mesh->closest(x), b = poly->closest(x);
        ASSERT_NEAR(a.signed_distance, b.signed_distance, 1e-12) << x.transpose();
        ASSERT_NEAR((a.point - b.point).norm(), 0, 1e-9) << x.transpose();
    }
    EXPECT_NEAR((mesh->centroid() - poly->centroid()).norm(), 0, 1e-12);
    // Surface elements: the area and the integral of the normal (zero for a closed surface),
    // each no larger than spacing.
    Real area = 0;
    Vec<3> sum = Vec<3>::Zero();
    for (const auto& e : mesh->surface_elements(0.015))
    {
        area += e.area;
        sum += e.area * e.normal;
    }
    const Real side = 0.2 * 0.15 + 0.12 * 0.15 + 2 * std::hypot(0.04, 0.06) * 0.15;
    EXPECT_NEAR(area, side + 2 * 0.0096, 1e-12);
    EXPECT_NEAR(sum.norm(), 0, 1e-12);
}

TEST(MeshShape, SphereSignedDistanceAndLatticeCount)
{
    const Vec<3> c(0.31, 0.52, 0.23);
    const Real r = 0.1;
    const TriangleMesh m =
        geometry::icosphere(c, r, 4); // 5120 triangles, chord error r (1 - cos) ~ 2e-4 r
    const auto s = geometry::make_mesh_shape(m);
    std::mt19937 rng(3);
    std::uniform_real_distribution<Real> u(-0.2, 0.2);
    for (int i = 0; i < 5000; ++i)
    {
        const Vec<3> x = c + Vec<3>(u(rng), u(rng), u(rng));
        ASSERT_NEAR(s->closest(x).signed_distance, (x - c).norm() - r, 2e-3 * r) << x.transpose();
    }
    // Lattice points inside: volume / dp^3 within 2 % (r = 10 dp), the mesh's own volume and the
    // sphere's within the tessellation's 0.3 %.
    const Real dp = 0.01;
    const Real volume = 4.0 / 3 * std::numbers::pi * r * r * r;
    const auto summary = geometry::check_solid_mesh(m);
    EXPECT_NEAR(summary.volume, volume, 0.003 * volume);
    const auto n = static_cast<Real>(points_inside(*s, dp));
    RecordProperty("sphere_count_over_V_dp3", std::to_string(n / (volume / (dp * dp * dp))));
    EXPECT_NEAR(n, volume / (dp * dp * dp), 0.02 * volume / (dp * dp * dp));
}

TEST(MeshShape, GirderLatticeCountMatchesItsVolume)
{
    // The girder on the global lattice as in the flume (faces at multiples of dp in y and z, so
    // between lattice points), shifted by a third of dp along x so that no lattice point lies on
    // a slanted face.
    const Real dp = 0.005;
    TriangleMesh m = prism(girder, 0.045, 0.195);
    for (auto& v : m.vertices)
        v[0] += dp / 3;
    const auto s = geometry::make_mesh_shape(m);
    const Real volume = 0.0096 * 0.15;
    EXPECT_NEAR(geometry::check_solid_mesh(m).volume, volume, 1e-15);
    const auto n = static_cast<Real>(points_inside(*s, dp));
    RecordProperty("girder_count_over_V_dp3", std::to_string(n / (volume / (dp * dp * dp))));
    EXPECT_NEAR(n, volume / (dp * dp * dp), 0.02 * volume / (dp * dp * dp));
}

TEST(MeshShape, PlacedScalesRotatesThenTranslates)
{
    TriangleMesh m;
    m.vertices = {Vec<3>(1000, 0, 0)};
    const auto p = geometry::placed(m, 0.001, {0, 0, 90}, {1, 2, 3});
    EXPECT_NEAR((p.vertices[0] - Vec<3>(1, 3, 3)).norm(), 0, 1e-12);
    // x first, then z: (0, 1, 0) about x by 90 degrees is (0, 0, 1), about z it stays.
    m.vertices = {Vec<3>(0, 1, 0)};
    const auto q = geometry::placed(m, 1, {90, 0, 90}, {0, 0, 0});
    EXPECT_NEAR((q.vertices[0] - Vec<3>(0, 0, 1)).norm(), 0, 1e-12);
}

TEST(MeshWall, CaseFileReadsPlacesAndChecksTheMesh)
{
    const std::string dir = temp_dir("case");
    geometry::write_binary_stl(prism({{100, 160}, {300, 160}, {260, 100}, {140, 100}}, 45, 195),
                               dir + "/girder_mm.stl");
    const std::string text = R"([case]
name = "mesh"
dimensions = 3
end_time = 0.1
[fluid]
gravity = [0.0, 0.0, -9.81]
[particles]
spacing = 0.015
[time]
cfl = 0.2
[[fluid_region]]
box = { min = [0.0, 0.0, 0.0], max = [0.4, 0.24, 0.09] }
[[wall]]
name = "tank"
box = { min = [0.0, 0.0, 0.0], max = [0.4, 0.24, 0.45] }
side = "inside"
open_top = true
[[wall]]
name = "girder"
mesh = "girder_mm.stl"
mesh_scale = 0.001
side = "outside"
)";
    const auto c = io::parse_case_string(text, dir + "/case.toml");
    ASSERT_TRUE(c.walls[1].mesh);
    EXPECT_NEAR(c.walls[1].mesh->volume, 0.0096 * 0.15, 1e-12);
    EXPECT_NEAR(c.walls[1].mesh->hi[2], 0.16, 1e-9);
    const std::string resolved = io::resolved_case_toml(c);
    EXPECT_NE(resolved.find("mesh = \"girder_mm.stl\"\n# mesh: "), std::string::npos) << resolved;
    EXPECT_NE(resolved.find("mesh_scale = 0.001\nmesh_rotation = [0.0, 0.0, 0.0]\n"
                            "mesh_translation = [0.0, 0.0, 0.0]\n"),
              std::string::npos)
        << resolved;
    const auto error = [&](const std::string& t)
    {
        try
        {
            (void)io::parse_case_string(t, dir + "/case.toml");
        }
        catch (const InputError& e)
        {
            return std::string(e.what());
        }
        return std::string();
    };
    // Millimetres read as metres still read; a missing file, a mesh with a box, a placing key
    // without a mesh and a mesh in 2D are refused with file, line and key.
    const auto replace = [&](std::string from, std::string to)
    {
        std::string t = text;
        t.replace(t.find(from), from.size(), to);
        return t;
    };
    EXPECT_NE(error(replace("girder_mm.stl", "nope.stl"))
                  .find("case.toml:20: key 'wall[1].mesh': cannot open the mesh file"),
              std::string::npos)
        << error(replace("girder_mm.stl", "nope.stl"));
    EXPECT_NE(error(replace("side = \"outside\"",
                            "side = \"outside\"\nbox = { min = [0.1, 0.1, 0.1], max = [0.2, 0.2, "
                            "0.2] }"))
                  .find("key 'wall[1].mesh': give exactly one of 'box', 'polygon' and 'mesh'"),
              std::string::npos);
    EXPECT_NE(error(replace("open_top = true", "open_top = true\nmesh_scale = 2.0"))
                  .find("key 'wall[0].mesh_scale': 'mesh_scale' applies only to a 'mesh' wall"),
              std::string::npos);
    EXPECT_NE(error(replace("mesh_scale = 0.001", "mesh_scale = 0.0"))
                  .find("key 'wall[1].mesh_scale': value 0.0 is out of range: must be > 0"),
              std::string::npos);
}

// Mass properties (Shape::mass_properties: the free bodies' mass, centre of mass and inertia),
// each against an independent reference.
TEST(MassProperties, PolygonAgainstABruteForceSum)
{
    // The founding paper's girder section (inverted trapezoid), both orientations, against the
    // midpoint sum over a 2000 x 600 grid of its bounding box (the inside test of the shape): the
    // sum's error is the boundary cells', about one cell width over the section's size (5e-4).
    const std::vector<std::array<Real, 2>> girder{
        {3.0, 0.11}, {3.2, 0.11}, {3.16, 0.05}, {3.04, 0.05}};
    std::vector<std::array<Real, 2>> reversed(girder.rbegin(), girder.rend());
    for (const auto& section : {girder, reversed})
    {
        const auto shape = geometry::make_polygon(section);
        const auto m = shape->mass_properties();
        EXPECT_NEAR(m.volume, (0.2 + 0.12) / 2 * 0.06, 1e-15); // trapezoid area
        const int nx = 2000, nz = 600;
        const Real dx = 0.2 / nx, dz = 0.06 / nz;
        Real area = 0;
        Vec<2> first = Vec<2>::Zero();
        Mat<2> second = Mat<2>::Zero();
        for (int i = 0; i < nx; ++i)
            for (int k = 0; k < nz; ++k)
            {
                const Vec<2> x(3.0 + (i + 0.5) * dx, 0.05 + (k + 0.5) * dz);
                if (shape->closest(x).signed_distance >= 0)
                    continue;
                area += dx * dz;
                first += dx * dz * x;
                second += dx * dz * x * x.transpose();
            }
        const Vec<2> c = first / area;
        const Mat<2> central = second - area * c * c.transpose();
        EXPECT_NEAR(m.centroid[0], 3.1, 1e-12);        // symmetric about x = 3.1
        EXPECT_NEAR(m.centroid[1], c[1], 5e-4 * 0.06); // the grid's
        // The trapezoid's centroid height from its narrow bottom: h (2a + b) / (3 (a + b)).
        EXPECT_NEAR(m.centroid[1] - 0.05, 0.06 * (2 * 0.2 + 0.12) / (3 * 0.32), 1e-12);
        for (int a = 0; a < 2; ++a)
            EXPECT_NEAR(m.second_moment(a, a), central(a, a), 2e-3 * central(a, a)) << a;
        EXPECT_NEAR(m.second_moment(0, 1), 0, 1e-15); // symmetric section
    }
}

TEST(MassProperties, PrismBoxAndSphereAgainstTheirMeshesAndFormulas)
{
    // The extruded polygon (section formulas times the length) against the same prism as a
    // triangle mesh (signed tetrahedra): two independent computations, equal to round-off.
    const std::vector<std::array<Real, 2>> section{
        {0.0, 0.0}, {0.3, 0.05}, {0.25, 0.2}, {0.02, 0.15}};
    const auto extruded = geometry::make_extruded_polygon(section, -0.1, 0.4)->mass_properties();
    const auto meshed = geometry::make_mesh_shape(prism(section, -0.1, 0.4))->mass_properties();
    EXPECT_NEAR(extruded.volume, meshed.volume, 1e-14);
    EXPECT_LT((extruded.centroid - meshed.centroid).norm(), 1e-13);
    EXPECT_LT((extruded.second_moment - meshed.second_moment).norm(), 1e-14);
    // A box: V = abc, S_xx = V a^2 / 12, no products.
    const Vec<3> lo(0.1, -0.2, 0.0), hi(0.4, 0.0, 0.1);
    const auto box = geometry::make_box<3>(lo, hi)->mass_properties();
    const auto box_mesh = geometry::make_mesh_shape(cube(lo, hi))->mass_properties();
    EXPECT_NEAR(box.volume, 0.3 * 0.2 * 0.1, 1e-15);
    EXPECT_NEAR(box.second_moment(0, 0), 0.006 * 0.09 / 12, 1e-15);
    EXPECT_LT((box.second_moment - box_mesh.second_moment).norm(), 1e-15);
    EXPECT_LT((box.centroid - box_mesh.centroid).norm(), 1e-15);
    // An icosphere inscribed in the sphere of radius r holds the ball of its inradius r_in (the
    // nearest triangle plane to the centre): volume and S_ii = int x^2 dV (about the centre,
    // which is the centroid) lie between the balls' 4/3 pi rho^3 and 4/15 pi rho^5.
    const Real r = 0.05;
    const Vec<3> centre(1, 2, 3);
    const TriangleMesh ball = geometry::icosphere(centre, r, 4);
    Real r_in = r;
    for (const auto& t : ball.triangles)
    {
        const Vec<3>& a = ball.vertices[t[0]];
        const Vec<3> n = (ball.vertices[t[1]] - a).cross(ball.vertices[t[2]] - a).normalized();
        r_in = std::min(r_in, std::abs(n.dot(a - centre)));
    }
    const auto sphere = geometry::make_mesh_shape(ball)->mass_properties();
    const auto ball_volume = [](Real rho)
    { return 4.0 / 3.0 * std::numbers::pi * std::pow(rho, 3); };
    const auto ball_moment = [](Real rho)
    { return 4.0 / 15.0 * std::numbers::pi * std::pow(rho, 5); };
    EXPECT_GT(sphere.volume, ball_volume(r_in));
    EXPECT_LT(sphere.volume, ball_volume(r));
    EXPECT_LT((sphere.centroid - centre).norm(), 1e-12);
    for (int a = 0; a < 3; ++a)
    {
        EXPECT_GT(sphere.second_moment(a, a), ball_moment(r_in)) << a;
        EXPECT_LT(sphere.second_moment(a, a), ball_moment(r)) << a;
    }
}
