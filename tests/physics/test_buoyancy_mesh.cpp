// Issue 28: a wall from a mesh file is the same wall as the shape it meshes. The 3D girder of
// test_buoyancy.cpp (SubmergedGirder3D), given as a binary STL in millimetres (mesh_scale =
// 0.001) instead of an extruded polygon, fully submerged in still water: its settled vertical
// force is rho g V within 2 %, its horizontal force zero within 1 % of rho g V, and both match the
// polygon girder's run within 0.5 % of rho g V (the same wall particles, normals and markers, to
// rounding). Measured: F_z = 1.0025 rho g V meshed, 1.0024 rho g V polygon; F_x = -0.0002 rho g V;
// the two runs take 2.5 min at 2 threads.

#include "isph/geometry/mesh.hpp"
#include "run_helpers.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <array>
#include <filesystem>
#include <string>

using namespace isph;

namespace
{

// The case of SubmergedGirder3D with the girder wall left to be appended.
const char* tank_3d = R"(
[case]
name = "buoyancy_mesh_3d"
dimensions = 3
end_time = 0.6
[fluid]
gravity = [0.0, 0.0, -9.81]
[particles]
spacing = 0.015
[time]
cfl = 0.2
max_dt = 0.004
[boundary]
slip_ratio = 1.0
[[fluid_region]]
box = { min = [0.0, 0.0, 0.0], max = [0.4, 0.24, 0.1] }
[[fluid_region]]
box = { min = [0.0, 0.0, 0.16], max = [0.4, 0.24, 0.3] }
[[fluid_region]]
box = { min = [0.0, 0.0, 0.1], max = [0.4, 0.045, 0.16] }
[[fluid_region]]
box = { min = [0.0, 0.195, 0.1], max = [0.4, 0.24, 0.16] }
[[fluid_region]]
polygon = [[0.0, 0.1], [0.14, 0.1], [0.1, 0.16], [0.0, 0.16]]
extrude = { axis = "y", from = 0.045, to = 0.195 }
[[fluid_region]]
polygon = [[0.26, 0.1], [0.4, 0.1], [0.4, 0.16], [0.3, 0.16]]
extrude = { axis = "y", from = 0.045, to = 0.195 }
[[wall]]
name = "tank"
box = { min = [0.0, 0.0, 0.0], max = [0.4, 0.24, 0.45] }
side = "inside"
open_top = true
[output]
vtk_interval = 0.0
series_interval = 0.01
[[wall]]
name = "girder"
side = "outside"
measure_force = true
)";

/// The girder prism in millimetres: section (x, z) = (100, 160), (300, 160), (260, 100),
/// (140, 100), y from 45 to 195; each triangle turned to face away from the centre (convex).
geometry::TriangleMesh girder_mm()
{
    const std::array<std::array<Real, 2>, 4> s{{{100, 160}, {300, 160}, {260, 100}, {140, 100}}};
    geometry::TriangleMesh m;
    for (const Real y : {45.0, 195.0})
        for (const auto& p : s)
            m.vertices.emplace_back(p[0], y, p[1]);
    std::vector<std::array<std::size_t, 3>> t;
    for (std::size_t i = 0; i < 4; ++i)
    {
        const std::size_t j = (i + 1) % 4;
        t.push_back({i, j, 4 + j});
        t.push_back({i, 4 + j, 4 + i});
    }
    t.push_back({0, 1, 2});
    t.push_back({0, 2, 3});
    t.push_back({4, 5, 6});
    t.push_back({4, 6, 7});
    const Vec<3> centre(200, 120, 130);
    for (auto tri : t)
    {
        const Vec<3>& a = m.vertices[tri[0]];
        if ((m.vertices[tri[1]] - a).cross(m.vertices[tri[2]] - a).dot(a - centre) < 0)
            std::swap(tri[1], tri[2]);
        m.triangles.push_back(tri);
    }
    return m;
}

struct Settled
{
    double fx = 0, fz = 0;
};

Settled settled_force(const std::string& out)
{
    const auto f = physics_test::read_csv(out + "/forces.csv");
    const auto& t = f.at("time_s");
    return {physics_test::time_mean(t, f.at("girder_fx_N"), 0.3, 0.6),
            physics_test::time_mean(t, f.at("girder_fz_N"), 0.3, 0.6)};
}

} // namespace

TEST(Buoyancy, MeshedGirderMatchesThePolygonGirder3D)
{
    const auto dir = std::filesystem::current_path() / "physics_out" / "buoyancy_mesh_files";
    std::filesystem::create_directories(dir);
    const geometry::TriangleMesh mesh = girder_mm();
    geometry::write_binary_stl(mesh, (dir / "girder_mm.stl").string());
    const double buoyancy = 1000 * 9.81 * 0.0096 * 0.15; // N

    // The mesh's own volume is the section's area times the span.
    EXPECT_NEAR(
        geometry::check_solid_mesh(geometry::placed(mesh, 0.001, {0, 0, 0}, {0, 0, 0})).volume,
        0.0096 * 0.15, 1e-12);

    const std::string meshed = std::string(tank_3d) + "mesh = \"" +
                               (dir / "girder_mm.stl").string() + "\"\nmesh_scale = 0.001\n";
    const std::string out_mesh = physics_test::run_case_text(meshed, "buoyancy_mesh");
    const Settled m = settled_force(out_mesh);
    RecordProperty("mesh_fz_over_rho_g_V", std::to_string(m.fz / buoyancy));
    RecordProperty("mesh_fx_over_rho_g_V", std::to_string(m.fx / buoyancy));
    EXPECT_NEAR(m.fz, buoyancy, 0.02 * buoyancy);
    EXPECT_NEAR(m.fx, 0.0, 0.01 * buoyancy);

    const std::string polygon = std::string(tank_3d) +
                                "polygon = [[0.1, 0.16], [0.3, 0.16], [0.26, 0.1], [0.14, 0.1]]\n"
                                "extrude = { axis = \"y\", from = 0.045, to = 0.195 }\n";
    const Settled p = settled_force(physics_test::run_case_text(polygon, "buoyancy_mesh_polygon"));
    RecordProperty("polygon_fz_over_rho_g_V", std::to_string(p.fz / buoyancy));
    EXPECT_NEAR(m.fz, p.fz, 0.005 * buoyancy);
    EXPECT_NEAR(m.fx, p.fx, 0.005 * buoyancy);
}

TEST(Buoyancy, SubmergedMeshedSphere3D)
{
    // A sphere of radius 0.075 m (5 dp) from an STL mesh (5120 triangles), centred in a
    // 0.3 m cube of still water filled around it (fluid_region around_obstacles): its settled
    // vertical force is rho g V within 2 %, V the mesh's own volume (0.2 % below the sphere's);
    // the horizontal forces zero within 1 % of rho g V. Measured: F_z = 1.0003 rho g V.
    const auto dir = std::filesystem::current_path() / "physics_out" / "buoyancy_sphere_files";
    std::filesystem::create_directories(dir);
    const geometry::TriangleMesh mesh = geometry::icosphere(Vec<3>(0.15, 0.15, 0.15), 0.075, 4);
    geometry::write_binary_stl(mesh, (dir / "sphere.stl").string());
    const double volume = geometry::check_solid_mesh(mesh).volume;
    EXPECT_NEAR(volume, 4.0 / 3.0 * 3.14159265358979 * 0.075 * 0.075 * 0.075, 0.005 * volume);
    const double buoyancy = 1000 * 9.81 * volume; // N
    const std::string text = R"(
[case]
name = "buoyancy_sphere_3d"
dimensions = 3
end_time = 0.6
[fluid]
gravity = [0.0, 0.0, -9.81]
[particles]
spacing = 0.015
[time]
cfl = 0.2
max_dt = 0.004
[boundary]
slip_ratio = 1.0
[[fluid_region]]
box = { min = [0.0, 0.0, 0.0], max = [0.3, 0.3, 0.3] }
around_obstacles = true
[[wall]]
name = "tank"
box = { min = [0.0, 0.0, 0.0], max = [0.3, 0.3, 0.45] }
side = "inside"
open_top = true
[output]
vtk_interval = 0.0
series_interval = 0.01
[[wall]]
name = "ball"
side = "outside"
measure_force = true
mesh = ")" + (dir / "sphere.stl").string() +
                             "\"\n";
    const std::string out = physics_test::run_case_text(text, "buoyancy_sphere");
    const auto f = physics_test::read_csv(out + "/forces.csv");
    const auto& t = f.at("time_s");
    const double fz = physics_test::time_mean(t, f.at("ball_fz_N"), 0.3, 0.6);
    const double fx = physics_test::time_mean(t, f.at("ball_fx_N"), 0.3, 0.6);
    const double fy = physics_test::time_mean(t, f.at("ball_fy_N"), 0.3, 0.6);
    RecordProperty("sphere_fz_over_rho_g_V", std::to_string(fz / buoyancy));
    EXPECT_NEAR(fz, buoyancy, 0.02 * buoyancy);
    EXPECT_NEAR(fx, 0.0, 0.01 * buoyancy);
    EXPECT_NEAR(fy, 0.0, 0.01 * buoyancy);
}
