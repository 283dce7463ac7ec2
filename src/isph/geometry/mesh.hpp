// geometry: triangle meshes read from STL (binary, ASCII) and OBJ files, placed in the case's
// frame and checked to bound a solid (closed, manifold, consistently and outward oriented, shells
// apart). docs/geometry.md says what is checked and why the code is hand-written.
#pragma once

#include "isph/core/types.hpp"

#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace isph::geometry
{

/// A triangle mesh: vertices and, per triangle, three vertex indices (counter-clockwise seen from
/// outside for an outward orientation).
struct TriangleMesh
{
    std::vector<Vec<3>> vertices;
    std::vector<std::array<std::size_t, 3>> triangles;
};

/// Read a mesh file: ".stl" (binary or ASCII, told apart by the file size a binary file of its
/// triangle count has) or ".obj" (v and f records; polygons fanned into triangles, negative
/// indices allowed; other records ignored), by extension, case-insensitively. Vertices with
/// identical coordinates are merged (STL repeats them per facet). Throws isph::InputError with
/// the problem (unreadable, malformed, no triangles) but without the case file's location.
TriangleMesh read_mesh(const std::string& path);

/// The mesh placed in the case's frame: x' = R (scale x) + translation, with
/// R = Rz(rz) Ry(ry) Rx(rx), rotation = [rx, ry, rz] in degrees: first about x, then about y,
/// then about z (fixed axes through the origin).
TriangleMesh placed(const TriangleMesh& mesh, Real scale, const std::array<Real, 3>& rotation_deg,
                    const std::array<Real, 3>& translation);

/// What the checks found in a valid mesh (for `isph check`).
struct MeshSummary
{
    std::size_t triangles = 0;
    std::size_t shells = 0; ///< connected pieces of surface, each a closed solid
    Real volume = 0;        ///< m^3
    Vec<3> lo, hi;          ///< bounding box, m
    Vec<3> centroid;        ///< volume centroid, m
};

/// Check that the mesh bounds a solid and summarise it. Refused, with the count of the offending
/// edges or triangles and the coordinates of the first few (isph::InputError without location):
/// non-finite or degenerate (zero-area) triangles; open edges (one triangle: a missing face or a
/// hole); non-manifold edges (three or more triangles); edges whose two triangles run the same
/// way (a flipped face: inconsistent orientation); a shell of negative volume (normals pointing
/// inwards) or of zero volume; a shell with a vertex inside another shell (overlapping or nested
/// shells, found by the winding number); two triangles sharing no vertex that cross (a shell
/// cutting through itself, or two shells crossing). Not detected: triangles that share a vertex
/// and fold through each other there, and coplanar triangles that overlap.
MeshSummary check_solid_mesh(const TriangleMesh& mesh);

/// Winding number of a closed mesh (or of its triangles `subset`, empty = all) about x: 1
/// inside an outward-oriented closed surface, 0 outside (sum of the triangles' signed solid
/// angles / 4 pi, Van Oosterom and Strackee's formula).
Real winding_number(const TriangleMesh& mesh, const Vec<3>& x,
                    const std::vector<std::size_t>& subset = {});

/// Write a mesh as a binary STL (tests, tools).
void write_binary_stl(const TriangleMesh& mesh, const std::string& path);

/// A closed sphere: the icosahedron subdivided `levels` times (20 4^levels triangles, facing
/// out), its vertices on the sphere of `radius` about `centre`.
TriangleMesh icosphere(const Vec<3>& centre, Real radius, int levels);

} // namespace isph::geometry
