#!/usr/bin/python3
"""Read a .vtu (or every dataset of a .pvd) with VTK's own XML reader and print a summary.

Used by tests/unit/io/test_vtk_writer.cpp as an independent check of isph's VTK output.
Run with Debian's /usr/bin/python3 (package python3-vtk9).

Output, one record per line, tab-separated:
  dataset <timestep> <file>              (.pvd only, before each dataset's lines)
  points  <count> <sum> <weighted sum>
  cells   <count> <vertex cells> <cells whose one point is the point of their own index>
  array   <name> <components> <sum> <weighted sum>
The weighted sum is sum((k + 1) * v[k]) over the values in file order (point-major), so it
catches reordered points or components that a plain sum would miss.
Exit status: 0 on success, 1 on a read error, 2 on bad usage, 77 if vtk cannot be imported.
"""

import os
import sys
import xml.etree.ElementTree as ET

try:
    from vtkmodules.vtkCommonCore import vtkCommand
    from vtkmodules.vtkCommonDataModel import VTK_VERTEX
    from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader
except ImportError as error:
    print(f"cannot import vtk: {error}", file=sys.stderr)
    sys.exit(77)


def sums(array):
    """Plain and weighted sums of a vtkDataArray's values in file order."""
    total, weighted, k = 0.0, 0.0, 0
    for t in range(array.GetNumberOfTuples()):
        for value in array.GetTuple(t):
            k += 1
            total += value
            weighted += k * value
    return total, weighted


def read_vtu(path):
    if not os.path.isfile(path):
        raise RuntimeError(f"{path}: no such file")
    reader = vtkXMLUnstructuredGridReader()
    errors = []
    reader.AddObserver(vtkCommand.ErrorEvent, lambda obj, event: errors.append(event))
    reader.SetFileName(path)
    reader.Update()
    if errors or reader.GetErrorCode() != 0:
        raise RuntimeError(f"{path}: vtkXMLUnstructuredGridReader reported an error")
    grid = reader.GetOutput()

    points = grid.GetPoints()
    n = grid.GetNumberOfPoints()
    total, weighted = sums(points.GetData()) if points is not None and n > 0 else (0.0, 0.0)
    print(f"points\t{n}\t{total!r}\t{weighted!r}")
    cells = grid.GetNumberOfCells()
    vertices = sum(1 for c in range(cells) if grid.GetCellType(c) == VTK_VERTEX)
    own = sum(1 for c in range(cells)
              if grid.GetCell(c).GetNumberOfPoints() == 1 and grid.GetCell(c).GetPointId(0) == c)
    print(f"cells\t{cells}\t{vertices}\t{own}")

    point_data = grid.GetPointData()
    for i in range(point_data.GetNumberOfArrays()):
        array = point_data.GetArray(i)
        total, weighted = sums(array)
        print(
            f"array\t{array.GetName()}\t{array.GetNumberOfComponents()}\t"
            f"{total!r}\t{weighted!r}"
        )


def read_pvd(path):
    root = ET.parse(path).getroot()
    if root.tag != "VTKFile" or root.get("type") != "Collection":
        raise RuntimeError(f"{path}: not a VTK Collection file")
    folder = os.path.dirname(path)
    for dataset in root.iter("DataSet"):
        timestep, file = dataset.get("timestep"), dataset.get("file")
        print(f"dataset\t{float(timestep)!r}\t{file}")
        read_vtu(os.path.join(folder, file))


def main():
    if len(sys.argv) != 2:
        print("usage: read_vtu.py FILE.vtu|FILE.pvd", file=sys.stderr)
        return 2
    path = sys.argv[1]
    try:
        if path.endswith(".pvd"):
            read_pvd(path)
        else:
            read_vtu(path)
    except (RuntimeError, ET.ParseError, OSError, TypeError, ValueError) as error:
        print(f"read_vtu.py: {error}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
