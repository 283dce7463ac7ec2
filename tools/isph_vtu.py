"""Read the particle frames isph writes: OUT/particles.pvd (the frame times) and its
OUT/vtk/particles_NNNNNN.vtu files (VTK XML unstructured grid, raw appended binary data).

read_pvd(path) -> [(time_s, absolute .vtu path), ...] in file order
read_vtu(path) -> (points (n x 3 numpy array, x y z; 2D runs write x 0 z), {array name: numpy array})

read_vtu uses vtk (Debian's python3-vtk9) if it imports, else a small parser of the XML file
(raw appended data, or inline ascii / base64 arrays; uncompressed), enough for isph's
own files. Point arrays of isph's frames: velocity_m_s (3), pressure_Pa, density_kg_m3,
kind (0 fluid, 1 wall), free_surface, wall_normal (3), id.
"""
import base64
import os
import xml.etree.ElementTree as ET

import numpy as np

_TYPES = {
    "Float64": "<f8", "Float32": "<f4", "Int64": "<i8", "Int32": "<i4", "Int16": "<i2",
    "Int8": "i1", "UInt64": "<u8", "UInt32": "<u4", "UInt16": "<u2", "UInt8": "u1",
}


def read_pvd(path):
    """The (time, file) entries of a ParaView .pvd collection; files made absolute."""
    root = ET.parse(path).getroot()
    folder = os.path.dirname(os.path.abspath(path))
    frames = []
    for d in root.iter("DataSet"):
        frames.append((float(d.get("timestep", "nan")), os.path.join(folder, d.get("file"))))
    return frames


def read_vtu(path):
    """Points (n x 3) and the point-data arrays of one .vtu file."""
    try:
        return _read_with_vtk(path)
    except ImportError:
        return _read_xml(path)


def _read_with_vtk(path):
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader

    reader = vtkXMLUnstructuredGridReader()
    reader.SetFileName(path)
    reader.Update()
    grid = reader.GetOutput()
    if grid is None or grid.GetPoints() is None:
        if grid is not None and grid.GetNumberOfPoints() == 0:
            return np.zeros((0, 3)), {}
        raise ValueError(f"{path}: vtk could not read the file")
    points = vtk_to_numpy(grid.GetPoints().GetData()).astype(float)
    pd = grid.GetPointData()
    arrays = {pd.GetArrayName(i): vtk_to_numpy(pd.GetArray(i)).copy()
              for i in range(pd.GetNumberOfArrays())}
    return points, arrays


def _read_xml(path):
    with open(path, "rb") as f:
        raw = f.read()
    # The appended section is not XML: cut it off before parsing, keep its bytes.
    appended, encoding = None, "raw"
    start = raw.find(b"<AppendedData")
    if start >= 0:
        tag_end = raw.index(b">", start)
        tag = raw[start:tag_end + 1].decode()
        if 'encoding="base64"' in tag:
            encoding = "base64"
        underscore = raw.index(b"_", tag_end)
        appended = raw[underscore + 1:]
        end = appended.rfind(b"</AppendedData>")
        appended = appended[:end] if end >= 0 else appended
        text = raw[:start].decode() + "</VTKFile>"  # AppendedData is the last child
    else:
        text = raw.decode()
    root = ET.fromstring(text)
    if root.get("compressor"):
        raise ValueError(f"{path}: compressed .vtu files are not supported without vtk")
    header = _TYPES[root.get("header_type", "UInt32")]
    piece = root.find("UnstructuredGrid/Piece")
    n = int(piece.get("NumberOfPoints"))

    def array(el):
        dtype = np.dtype(_TYPES[el.get("type")])
        comps = int(el.get("NumberOfComponents", "1"))
        fmt = el.get("format", "ascii")
        if fmt == "ascii":
            values = np.array((el.text or "").split(), dtype=dtype)
        elif fmt == "binary":
            data = base64.b64decode("".join((el.text or "").split()))
            size = int(np.frombuffer(data[:np.dtype(header).itemsize], header)[0])
            values = np.frombuffer(data[np.dtype(header).itemsize:][:size], dtype)
        elif fmt == "appended":
            off = int(el.get("offset"))
            hs = np.dtype(header).itemsize
            if encoding != "raw":
                raise ValueError(f"{path}: base64 appended data not supported without vtk")
            size = int(np.frombuffer(appended[off:off + hs], header)[0])
            values = np.frombuffer(appended[off + hs:off + hs + size], dtype)
        else:
            raise ValueError(f"{path}: DataArray format '{fmt}' not supported")
        return values.reshape(n, comps) if comps > 1 else values.reshape(n)

    points_el = piece.find("Points/DataArray")
    points = array(points_el).astype(float) if n else np.zeros((0, 3))
    arrays = {el.get("Name"): array(el) for el in piece.findall("PointData/DataArray")}
    return points.reshape(n, 3), arrays
