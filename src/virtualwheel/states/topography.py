"""Measured wheel surfaces in: height maps from metrology files.

Every reader returns a :class:`MeasuredSurface`: heights on a regular grid in m,
NaN where the instrument measured nothing, and the grid spacing. Formats:

- ISO 25178-72 ``.x3p`` (x3pio, a dependency);
- a plain CSV grid (``.csv``): heights in mm, rows y and columns x, an empty
  cell not measured, ``#`` comment lines first; the spacing from a comment
  ``spacing <value> mm`` or given by the caller;
- plain points (``.xyz``, ``.txt``): ``x y z`` in mm per line on a regular grid,
  points not measured left out; the grid is found from the coordinates;
- Digital Surf ``.sur``, Gwyddion ``.gwy``, Keyence ``.vk4/.vk6/.vk7`` through
  surfalize, a maintained reader under the GPL: an optional extra
  (``pip install "virtualwheel[measured]"``), not installed by default.

A file that cannot be read is a :class:`TopographyError` naming it, in one line.
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path

import numpy as np

from ..io.atomic import atomic_path
from ..surface import MeasuredSurface
from ..units import MM, UM

__all__ = ["MeasuredSurface", "TopographyError", "read_surface", "write_x3p", "FORMATS"]

SURFALIZE_FORMATS = (".sur", ".gwy", ".vk4", ".vk6", ".vk7")
FORMATS = (".x3p", ".csv", ".xyz", ".txt") + SURFALIZE_FORMATS
GRID_TOLERANCE = 1e-3
"""Points of an .xyz file may sit off their grid node by this share of a spacing."""


class TopographyError(ValueError):
    """A surface file that cannot be read; the message names the file."""


def _checked(path: Path, z: np.ndarray, spacing: float) -> MeasuredSurface:
    z = np.asarray(z, dtype=float)
    if z.ndim != 2 or min(z.shape) < 2:
        raise TopographyError(f"{path}: a height map needs at least 2 x 2 points, "
                              f"got shape {z.shape}")
    if not (math.isfinite(spacing) and spacing > 0):
        raise TopographyError(f"{path}: grid spacing {spacing!r} m must be positive")
    if not np.isfinite(z).any():
        raise TopographyError(f"{path}: no point was measured")
    return MeasuredSurface(heights=z, spacing=float(spacing), source=str(path))


def _read_x3p(path: Path) -> MeasuredSurface:
    import x3pio

    try:
        layer = x3pio.read(path).layers[0]
    except Exception as exc:  # x3pio raises many kinds for a damaged zip or XML
        raise TopographyError(f"{path}: not a readable x3p file ({exc})") from None
    sx, sy = (float(v) for v in np.broadcast_to(np.asarray(layer.spacing, float), (2,)))
    if not math.isclose(sx, sy, rel_tol=1e-6):
        raise TopographyError(f"{path}: spacings {sx:g} and {sy:g} m differ: only square "
                              "grids are supported")
    return _checked(path, np.asarray(layer.z, dtype=float), sx)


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
    steps = [np.diff(np.unique(v)) for v in (x, y)]
    if any(s.size == 0 for s in steps):
        raise TopographyError(f"{path}: the points lie on a line, not a grid")
    h = float(min(s.min() for s in steps))
    i = np.rint((x - x.min()) / h).astype(int)
    j = np.rint((y - y.min()) / h).astype(int)
    off = max(np.abs((x - x.min()) / h - i).max(), np.abs((y - y.min()) / h - j).max())
    if off > GRID_TOLERANCE:
        raise TopographyError(f"{path}: the points are not on a regular grid (a point lies "
                              f"{off:.2g} spacings off its node)")
    grid = np.full((j.max() + 1, i.max() + 1), np.nan)
    grid[j, i] = z
    return _checked(path, grid, h)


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
    if not math.isclose(s.step_x, s.step_y, rel_tol=1e-6):
        raise TopographyError(f"{path}: spacings {s.step_x:g} and {s.step_y:g} µm differ: "
                              "only square grids are supported")
    return _checked(path, np.asarray(s.data, float) * UM, s.step_x * UM)  # surfalize: µm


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
              comment: str, software_probe: bool = False) -> None:
    """Write a height map (m, NaN not measured) as ISO 25178-72 .x3p, atomically;
    ``software_probe``: the heights come from a simulation, not an instrument."""
    import x3pio

    probe = {"probing_system": x3pio.ProbingSystem(x3pio.ProbingType.SOFTWARE,
                                                   "virtualwheel simulation")} \
        if software_probe else {}
    meta = x3pio.Metadata(creator=creator, comment=comment, **probe)
    with atomic_path(Path(path)) as tmp:
        x3pio.write(tmp, np.asarray(heights, float), x_scale=spacing, y_scale=spacing,
                    metadata=meta)
