"""VTK XML files for ParaView: PolyData (.vtp) and collections (.pvd).

Arrays are written inline as base64 "binary" data with a UInt64 size header,
which ParaView and the ``vtk`` package read. Points carry named point data;
optional lines (pairs of point indices) carry named cell data.
"""

from __future__ import annotations

import base64
import os
from pathlib import Path
from typing import Mapping, Sequence
from xml.sax.saxutils import quoteattr

import numpy as np

from .atomic import atomic_open

__all__ = ["write_vtp", "write_pvd", "write_vti"]

_VTK_TYPES = {
    np.dtype(np.float32): "Float32",
    np.dtype(np.float64): "Float64",
    np.dtype(np.int32): "Int32",
    np.dtype(np.int64): "Int64",
    np.dtype(np.uint8): "UInt8",
}


def _data_array(name: str, values: np.ndarray, components: int | None = None) -> str:
    values = np.ascontiguousarray(values)
    if values.dtype == np.bool_:
        values = values.astype(np.uint8)
    if values.dtype not in _VTK_TYPES:
        values = values.astype(np.float64 if values.dtype.kind == "f" else np.int64)
    ncomp = components or (values.shape[1] if values.ndim == 2 else 1)
    raw = values.tobytes()
    payload = base64.b64encode(np.uint64(len(raw)).tobytes() + raw).decode("ascii")
    return (f'<DataArray type="{_VTK_TYPES[values.dtype]}" Name={quoteattr(name)} '
            f'NumberOfComponents="{ncomp}" format="binary">{payload}</DataArray>')


def write_vtp(path: str | os.PathLike, points: np.ndarray,
              point_data: Mapping[str, np.ndarray] | None = None,
              lines: np.ndarray | None = None,
              line_data: Mapping[str, np.ndarray] | None = None) -> None:
    """Write points (N, 3) as vertices, and optional lines (M, 2), to a .vtp file."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    n = len(points)
    lines = np.zeros((0, 2), np.int64) if lines is None else np.asarray(lines, np.int64).reshape(-1, 2)
    m = len(lines)
    parts = ['<?xml version="1.0"?>',
             '<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64">',
             "<PolyData>",
             f'<Piece NumberOfPoints="{n}" NumberOfVerts="{n}" NumberOfLines="{m}" '
             'NumberOfStrips="0" NumberOfPolys="0">']
    parts.append("<PointData>")
    for name, arr in (point_data or {}).items():
        arr = np.asarray(arr)
        if len(arr) != n:
            raise ValueError(f"point data {name!r} has {len(arr)} values for {n} points")
        parts.append(_data_array(name, arr))
    parts.append("</PointData>")
    parts.append("<CellData>")
    for name, arr in (line_data or {}).items():
        arr = np.asarray(arr)
        if len(arr) != m:
            raise ValueError(f"line data {name!r} has {len(arr)} values for {m} lines")
        # cells are ordered verts first, then lines: pad the verts
        full = np.concatenate([np.zeros((n,) + arr.shape[1:], arr.dtype), arr])
        parts.append(_data_array(name, full))
    parts.append("</CellData>")
    parts.append("<Points>" + _data_array("Points", points) + "</Points>")
    parts.append("<Verts>" + _data_array("connectivity", np.arange(n, dtype=np.int64))
                 + _data_array("offsets", np.arange(1, n + 1, dtype=np.int64)) + "</Verts>")
    parts.append("<Lines>" + _data_array("connectivity", lines.ravel())
                 + _data_array("offsets", 2 * np.arange(1, m + 1, dtype=np.int64)) + "</Lines>")
    parts.append("</Piece></PolyData></VTKFile>")
    with atomic_open(path, "w", encoding="ascii") as fh:
        fh.write("\n".join(parts) + "\n")


def write_pvd(path: str | os.PathLike, entries: Sequence[tuple[float, str | os.PathLike]]) -> None:
    """A ParaView collection: (time, file relative to the .pvd) per entry."""
    base = Path(path).parent
    rows = []
    for t, f in entries:
        rel = os.path.relpath(Path(f), base) if Path(f).is_absolute() else str(f)
        rows.append(f'<DataSet timestep="{t:.9g}" group="" part="0" file={quoteattr(rel)}/>')
    text = ('<?xml version="1.0"?>\n<VTKFile type="Collection" version="1.0" '
            'byte_order="LittleEndian">\n<Collection>\n' + "\n".join(rows)
            + "\n</Collection>\n</VTKFile>\n")
    with atomic_open(path, "w", encoding="ascii") as fh:
        fh.write(text)


def write_vti(path: str | os.PathLike, origin: tuple[float, float, float], spacing: float,
              shape: tuple[int, int], point_data: Mapping[str, np.ndarray]) -> None:
    """A 2-D image (ny, nx) of point data on a regular grid, for ParaView (.vti).

    Point (i, j) lies at origin + (i, j, 0) * spacing; arrays are (ny, nx), x fastest.
    In ParaView, *Warp By Scalar* on ``height`` shows the surface in 3-D.
    """
    ny, nx = shape
    parts = ['<?xml version="1.0"?>',
             '<VTKFile type="ImageData" version="1.0" byte_order="LittleEndian" header_type="UInt64">',
             f'<ImageData WholeExtent="0 {nx - 1} 0 {ny - 1} 0 0" '
             f'Origin="{origin[0]:.12g} {origin[1]:.12g} {origin[2]:.12g}" '
             f'Spacing="{spacing:.12g} {spacing:.12g} {spacing:.12g}">',
             f'<Piece Extent="0 {nx - 1} 0 {ny - 1} 0 0">', "<PointData>"]
    for name, arr in point_data.items():
        arr = np.asarray(arr)
        if arr.shape != (ny, nx):
            raise ValueError(f"image data {name!r} has shape {arr.shape}, expected {(ny, nx)}")
        parts.append(_data_array(name, arr.ravel()))
    parts += ["</PointData>", "<CellData></CellData>", "</Piece></ImageData></VTKFile>"]
    with atomic_open(path, "w", encoding="ascii") as fh:
        fh.write("\n".join(parts) + "\n")
