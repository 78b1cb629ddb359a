"""Measured wheel surfaces in: height maps from metrology files.

Every reader returns a :class:`MeasuredSurface`: heights on a regular grid in m,
NaN where the instrument measured nothing, and the grid spacing. Formats:

- ISO 25178-72 ``.x3p`` (x3pio, a dependency): heights as floats or as integers
  with their increment, points not measured as NaN or in a validity file, a list
  of points on a regular grid; a main.xml inside a folder of the zip, or with the
  root ``<ISO5436>`` without namespace as R's x3ptools writes it, is read too;
- a plain CSV grid (``.csv``): heights in mm, rows y and columns x, an empty
  cell not measured, ``#`` comment lines first; the spacing from a comment
  ``spacing <value> mm`` or given by the caller;
- plain points (``.xyz``, ``.txt``): ``x y z`` in mm per line on a regular grid,
  points not measured left out; the grid is found from the coordinates;
- Digital Surf ``.sur``, Gwyddion ``.gwy``, Keyence ``.vk4/.vk6/.vk7`` through
  surfalize, a maintained reader under the GPL: an optional extra
  (``pip install "virtualwheel[measured]"``), not installed by default.

Grids need not be square: the spacings along x and y are read as the file gives
them (optical instruments' pixels are a fraction of a percent off square) and kept
through the measures.

A file that cannot be read is a :class:`TopographyError` naming it, in one line.
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path

import numpy as np

from ..io.atomic import atomic_path
from ..measuring.height_map import MeasuredSurface
from ..units import MM, UM

__all__ = ["MeasuredSurface", "TopographyError", "read_surface", "write_x3p", "FORMATS"]

SURFALIZE_FORMATS = (".sur", ".gwy", ".vk4", ".vk6", ".vk7")
FORMATS = (".x3p", ".csv", ".xyz", ".txt") + SURFALIZE_FORMATS
GRID_TOLERANCE = 1e-3
"""Points of an .xyz file may sit off their grid node by this share of a spacing."""


class TopographyError(ValueError):
    """A surface file that cannot be read; the message names the file."""


def _checked(path: Path, z: np.ndarray, spacing: float,
             spacing_y: float | None = None) -> MeasuredSurface:
    """The surface, its spacings along x and y (m; y None or equal: a square grid)."""
    z = np.asarray(z, dtype=float)
    if z.ndim != 2 or min(z.shape) < 2:
        raise TopographyError(f"{path}: a height map needs at least 2 x 2 points, "
                              f"got shape {z.shape}")
    for v in (spacing, spacing if spacing_y is None else spacing_y):
        if not (math.isfinite(v) and v > 0):
            raise TopographyError(f"{path}: grid spacing {v!r} m must be positive")
    if not np.isfinite(z).any():
        raise TopographyError(f"{path}: no point was measured")
    dy = None if spacing_y is None or spacing_y == spacing else float(spacing_y)
    return MeasuredSurface(heights=z, spacing=float(spacing), source=str(path), spacing_y=dy)


X3P_ROOT = "ISO5436_2"
X3P_NAMESPACE = "http://www.opengps.eu/2008/ISO5436_2"
"""The root element of an x3p file's main.xml (ISO 25178-72) and its namespace."""


def _x3p_with_standard_root(path: Path):
    """The x3p file read once its main.xml's root is the standard's: R's x3ptools has
    written ``<ISO5436>`` without a namespace, which x3pio refuses; the elements
    inside are the standard's, so only the root is renamed (in memory, the file is
    not touched) and the checksum file of the old main.xml left out (the data files'
    checksums in main.xml are still verified)."""
    import io
    import zipfile
    from xml.etree import ElementTree

    import x3pio

    with zipfile.ZipFile(path) as zin:
        names = [n for n in zin.namelist() if not n.endswith("/")]
        mains = [n for n in names if n.rsplit("/", 1)[-1] == "main.xml"]
        if len(mains) != 1:
            raise TopographyError(f"{path}: {len(mains)} main.xml in the archive, expected one")
        text = zin.read(mains[0])
        root = ElementTree.fromstring(text)
        local = root.tag.rsplit("}", 1)[-1]
        if not local.startswith("ISO5436"):
            raise TopographyError(f"{path}: main.xml's root element is <{local}>, not an "
                                  f"x3p file's <{X3P_ROOT}>")
        root.tag = f"{{{X3P_NAMESPACE}}}{X3P_ROOT}"
        ElementTree.register_namespace("p", X3P_NAMESPACE)
        fixed = ElementTree.tostring(root, encoding="utf-8", xml_declaration=True)
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zout:
            for n in names:
                if n.rsplit("/", 1)[-1].lower() != "md5checksum.hex":
                    zout.writestr(n, fixed if n == mains[0] else zin.read(n))
    return x3pio.X3pFile.loads(buf.getvalue())


def _read_x3p(path: Path) -> MeasuredSurface:
    """An x3p surface (float or integer heights with their increment and offset, points
    not measured as NaN or in a validity file: x3pio), or a list of points on a
    regular grid; a profile is refused."""
    import x3pio

    try:
        try:
            f = x3pio.read(path)
        except x3pio.X3pFormatError as exc:
            if "unexpected root element" not in str(exc):
                raise
            f = _x3p_with_standard_root(path)
    except TopographyError:
        raise
    except x3pio.X3pChecksumError as exc:
        raise TopographyError(f"{path}: changed or damaged after it was written (a checksum "
                              f"does not match: {exc})") from None
    except Exception as exc:  # x3pio raises many kinds for a damaged zip or XML
        raise TopographyError(f"{path}: not a readable x3p file ({exc})") from None
    layer = f.layers[0]
    if isinstance(f, x3pio.Profile):
        raise TopographyError(f"{path}: a profile (one line of {layer.z.size} points), not a "
                              "surface: an areal measurement is needed")
    if isinstance(f, x3pio.Surface) and layer.is_regular_grid:
        sx, sy = (float(v) for v in np.broadcast_to(np.asarray(layer.spacing, float), (2,)))
        return _checked(path, np.asarray(layer.z, dtype=float), sx, sy)
    # a point list, or a surface whose x and y are stored for each point: on a grid?
    pts = np.asarray(layer.points(), float).reshape(-1, 3)
    pts = pts[np.isfinite(pts).all(axis=1)]
    return _gridded(path, pts[:, 0], pts[:, 1], pts[:, 2])


def _gridded(path: Path, x: np.ndarray, y: np.ndarray, z: np.ndarray) -> MeasuredSurface:
    """Points (m) as a height map, if they lie on a regular grid (each axis's spacing
    its smallest step; nodes without a point are not measured)."""
    if len(x) < 4:
        raise TopographyError(f"{path}: {len(x)} points: a height map needs at least 4")
    steps = [np.diff(np.unique(v)) for v in (x, y)]
    if any(s.size == 0 for s in steps):
        raise TopographyError(f"{path}: the points lie on a line, not a grid")
    hx, hy = (float(s.min()) for s in steps)
    i = np.rint((x - x.min()) / hx).astype(int)
    j = np.rint((y - y.min()) / hy).astype(int)
    off = max(np.abs((x - x.min()) / hx - i).max(), np.abs((y - y.min()) / hy - j).max())
    if off > GRID_TOLERANCE:
        raise TopographyError(f"{path}: the points are not on a regular grid (a point lies "
                              f"{off:.2g} spacings off its node)")
    grid = np.full((j.max() + 1, i.max() + 1), np.nan)
    grid[j, i] = z
    return _checked(path, grid, hx, hy)


_SPACING = re.compile(r"spacing\s+([0-9.eE+-]+)\s*mm")


def _read_csv(path: Path, spacing: float | None) -> MeasuredSurface:
    rows, found = [], None
    with open(path, encoding="utf-8") as fh:
        for n, line in enumerate(fh, start=1):
            if line.startswith("#"):
                m = _SPACING.search(line)
                if m:
                    found = float(m.group(1)) * MM
                continue
            if not line.strip():
                continue
            try:
                rows.append([float(c) * MM if c.strip() else math.nan
                             for c in line.rstrip("\n").split(",")])
            except ValueError:
                raise TopographyError(f"{path}:{n}: not a number in a CSV grid of "
                                      "heights in mm") from None
            if len(rows[-1]) != len(rows[0]):
                raise TopographyError(f"{path}:{n}: {len(rows[-1])} values, the first row "
                                      f"has {len(rows[0])}")
    h = spacing if spacing is not None else found
    if h is None:
        raise TopographyError(f"{path}: no grid spacing: give it, or write a comment "
                              "'# ... spacing 0.01 mm' first")
    return _checked(path, np.array(rows), h)


def _read_xyz(path: Path) -> MeasuredSurface:
    try:
        pts = np.loadtxt(path, comments="#", ndmin=2)
    except ValueError as exc:
        raise TopographyError(f"{path}: not x y z columns of numbers ({exc})") from None
    if pts.shape[1] != 3 or len(pts) < 4:
        raise TopographyError(f"{path}: expected lines of x y z (mm), got "
                              f"{pts.shape[0]} lines of {pts.shape[1]} values")
    x, y, z = (pts[:, k] * MM for k in range(3))
    return _gridded(path, x, y, z)


def _read_surfalize(path: Path) -> MeasuredSurface:
    try:
        import surfalize
    except ImportError:
        raise TopographyError(f"{path}: {path.suffix} files are read by surfalize (GPL), an "
                              "optional extra: pip install 'virtualwheel[measured]'") from None
    try:
        s = surfalize.Surface.load(path)
    except Exception as exc:  # its readers raise many kinds for a damaged file
        raise TopographyError(f"{path}: not a readable {path.suffix} file ({exc})") from None
    return _checked(path, np.asarray(s.data, float) * UM, s.step_x * UM,  # surfalize: µm
                    s.step_y * UM)


def read_surface(path: str | os.PathLike, spacing: float | None = None) -> MeasuredSurface:
    """The height map in ``path`` (format by its suffix, see the module docstring);
    ``spacing`` (m) for a CSV grid that does not say it."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise TopographyError(f"{path}: unknown surface format {suffix or '(none)'!r}: "
                              f"expected one of {', '.join(FORMATS)}")
    if not path.is_file():
        raise TopographyError(f"{path}: no such file")
    try:
        if suffix == ".x3p":
            return _read_x3p(path)
        if suffix == ".csv":
            return _read_csv(path, spacing)
        if suffix in (".xyz", ".txt"):
            return _read_xyz(path)
        return _read_surfalize(path)
    except UnicodeDecodeError:
        raise TopographyError(f"{path}: not a text file") from None
    except OSError as exc:
        raise TopographyError(f"{path}: cannot be read ({exc.strerror or exc})") from None


def write_x3p(path: str | os.PathLike, heights: np.ndarray, spacing: float, creator: str,
              comment: str, software_probe: bool = False,
              spacing_y: float | None = None) -> None:
    """Write a height map (m, NaN not measured) as ISO 25178-72 .x3p, atomically;
    ``spacing`` along x, ``spacing_y`` along y (None: the same);
    ``software_probe``: the heights come from a simulation, not an instrument."""
    import x3pio

    probe = {"probing_system": x3pio.ProbingSystem(x3pio.ProbingType.SOFTWARE,
                                                   "virtualwheel simulation")} \
        if software_probe else {}
    meta = x3pio.Metadata(creator=creator, comment=comment, **probe)
    with atomic_path(Path(path)) as tmp:
        x3pio.write(tmp, np.asarray(heights, float), x_scale=spacing,
                    y_scale=spacing if spacing_y is None else spacing_y, metadata=meta)
