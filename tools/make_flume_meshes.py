#!/usr/bin/python3
"""Write the meshes of examples/nakao2011/flume_3d_mesh.toml: the inverted-trapezoid girder
section (binary STL, in millimetres, placed by the case's mesh_scale = 0.001) and its two piers
(OBJ, two box shells, in metres). Usage: tools/make_flume_meshes.py [OUT_DIR]
(default examples/nakao2011). Only numpy."""
import os
import struct
import sys

import numpy as np


def prism(section_xz, y0, y1):
    """A convex polygon [x, z] extruded from y0 to y1: vertices and outward triangles."""
    n = len(section_xz)
    v = [(x, y0, z) for x, z in section_xz] + [(x, y1, z) for x, z in section_xz]
    tris = []
    for i in range(n):
        j = (i + 1) % n
        tris += [(i, j, n + j), (i, n + j, n + i)]  # side face: a quad as two triangles
    for k in range(1, n - 1):
        tris += [(0, k, k + 1), (n, n + k, n + k + 1)]  # end caps, fanned
    v = np.array(v, dtype=float)
    centre = v.mean(axis=0)
    out = []
    for a, b, c in tris:  # convex: the outward normal points away from the centre
        normal = np.cross(v[b] - v[a], v[c] - v[a])
        out.append((a, b, c) if normal.dot(v[a] - centre) > 0 else (a, c, b))
    return v, out


def box(lo, hi):
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    return prism([(x0, z0), (x1, z0), (x1, z1), (x0, z1)], y0, y1)


def write_binary_stl(path, v, tris):
    with open(path, "wb") as f:
        f.write(b"isph example mesh (tools/make_flume_meshes.py)".ljust(80, b" "))
        f.write(struct.pack("<I", len(tris)))
        for a, b, c in tris:
            n = np.cross(v[b] - v[a], v[c] - v[a])
            n /= np.linalg.norm(n)
            f.write(struct.pack("<12fH", *n, *v[a], *v[b], *v[c], 0))


def write_obj(path, shells):
    with open(path, "w") as f:
        f.write("# isph example mesh (tools/make_flume_meshes.py), metres\n")
        base = 1
        for v, tris in shells:
            for p in v:
                f.write("v {:.9g} {:.9g} {:.9g}\n".format(*p))
            for t in tris:
                f.write("f {} {} {}\n".format(*(base + i for i in t)))
            base += len(v)


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        os.path.dirname(os.path.abspath(__file__)), "..", "examples", "nakao2011")
    # Girder (mm): deck 200 mm wide at z = 110, bottom 120 mm at z = 50, upstream face at
    # x = 3000, spanning y = 100 .. 400 of the 500 mm flume.
    section = [(3000.0, 110.0), (3200.0, 110.0), (3160.0, 50.0), (3040.0, 50.0)]
    v, tris = prism(section, 100.0, 400.0)
    write_binary_stl(os.path.join(out, "girder_section.stl"), v, tris)
    # Piers (m): 0.08 m along the flow, 0.04 m across, from the bed to the girder's bottom.
    piers = [box((3.06, 0.14, 0.0), (3.14, 0.18, 0.05)), box((3.06, 0.32, 0.0), (3.14, 0.36, 0.05))]
    write_obj(os.path.join(out, "piers.obj"), piers)


if __name__ == "__main__":
    main()
