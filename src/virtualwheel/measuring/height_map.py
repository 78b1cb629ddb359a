"""The height map of a dressed wheel surface (docs/model.md §10, the paper's Figure 14).

A regular grid over the sample's top face, nodes at the cell centres
x_i = x0 + (i + 1/2) h_x, y_j = y0 + (j + 1/2) h_y (a simulated map's cells are
square, h_x = h_y; a measured one's need not be: optical instruments' pixels are
0.04 % off square, some exports 2.5x); ``heights[j, i]`` is the highest
material point above node (x_i, y_j): the upper spherical surface
z_p + sqrt(R_p² - r²) of every remaining particle, capped by the dresser's cut for a
cut one (its flat, or its thread: :mod:`.diamond`). ``owner[j, i]`` is the particle
that forms it (-1: none, NaN height).
Rows run along y, columns along x (the grinding direction), SI units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from ..diamond import DresserThread, thread_rise

__all__ = ["HeightMap", "MeasuredSurface", "height_map", "DEFAULT_SPACING_FRACTION"]

DEFAULT_SPACING_FRACTION = 1.0 / 25.0
"""Grid spacing / mean grain diameter (docs/model.md §10)."""


class _Grid:
    """The grid of a map with fields ``heights`` (ny, nx), ``spacing`` (the node
    spacing along x, m) and ``spacing_y`` (along y, m; None: the same)."""

    heights: np.ndarray
    spacing: float
    spacing_y: float | None

    @property
    def shape(self) -> tuple[int, int]:
        return self.heights.shape

    @property
    def dx(self) -> float:
        return self.spacing

    @property
    def dy(self) -> float:
        return self.spacing if self.spacing_y is None else self.spacing_y

    @property
    def finest(self) -> float:
        """The smaller of the two spacings (m): the grid's resolution."""
        return min(self.dx, self.dy)

    @property
    def cell_area(self) -> float:
        return self.dx * self.dy

    @property
    def area(self) -> float:
        return self.shape[0] * self.shape[1] * self.cell_area


@dataclass(frozen=True)
class HeightMap(_Grid):
    """Heights on a regular grid (m); see the module docstring."""

    heights: np.ndarray  # (ny, nx) m, NaN where no particle lies above the node
    owner: np.ndarray  # (ny, nx) int64 particle index, -1 for none
    spacing: float  # m, along x
    origin: tuple[float, float]  # (x0, y0) of the grid's lower-left corner, m
    spacing_y: float | None = None  # m, along y; None: square cells

    @property
    def x(self) -> np.ndarray:
        return self.origin[0] + (np.arange(self.shape[1]) + 0.5) * self.dx

    @property
    def y(self) -> np.ndarray:
        return self.origin[1] + (np.arange(self.shape[0]) + 0.5) * self.dy

    @property
    def covered(self) -> np.ndarray:
        return np.isfinite(self.heights)

    def filled(self) -> np.ndarray:
        """Heights with uncovered nodes set to the lowest covered height."""
        h = self.heights
        if np.all(np.isfinite(h)):
            return h
        return np.where(np.isfinite(h), h, np.nanmin(h))


@nb.njit(cache=True)
def _rasterise(cx, cy, cz, r, cap, tip_radius, lead, x0, y0, h, nx, ny, heights,
               owner):  # pragma: no cover
    for p in range(len(r)):
        rp = r[p]
        i0 = max(int(math.floor((cx[p] - rp - x0) / h - 0.5)), 0)
        i1 = min(int(math.ceil((cx[p] + rp - x0) / h - 0.5)), nx - 1)
        j0 = max(int(math.floor((cy[p] - rp - y0) / h - 0.5)), 0)
        j1 = min(int(math.ceil((cy[p] + rp - y0) / h - 0.5)), ny - 1)
        for j in range(j0, j1 + 1):
            dy = y0 + (j + 0.5) * h - cy[p]
            top = cap[p] + thread_rise(y0 + (j + 0.5) * h, tip_radius, lead)
            for i in range(i0, i1 + 1):
                dx = x0 + (i + 0.5) * h - cx[p]
                q = rp * rp - dx * dx - dy * dy
                if q < 0.0:
                    continue
                z = min(cz[p] + math.sqrt(q), top)
                if z > heights[j, i]:
                    heights[j, i] = z
                    owner[j, i] = p


def height_map(positions: np.ndarray, radii: np.ndarray, caps: np.ndarray | None,
               side_x: float, side_y: float, spacing: float,
               origin: tuple[float, float] = (0.0, 0.0),
               thread: DresserThread | None = None) -> HeightMap:
    """Rasterise spheres (centres (N, 3), radii (N,), cut heights (N,) or None) over
    the rectangle origin .. origin + (side_x, side_y), at about the given grid spacing (m):
    the spacing is adjusted so that a whole number of square cells spans side_x. With a
    dresser's ``thread``, a cut particle is capped by its thread, its cut height the
    valley (the sample's y from 0)."""
    positions = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    radii = np.asarray(radii, dtype=np.float64)
    if len(radii) != len(positions):
        raise ValueError(f"{len(positions)} centres but {len(radii)} radii")
    if not (spacing > 0 and side_x > 0 and side_y > 0):
        raise ValueError(f"grid spacing {spacing!r} m and sides {side_x!r}, {side_y!r} m "
                         "must be positive")
    cap = np.full(len(radii), np.inf) if caps is None else np.asarray(caps, dtype=np.float64)
    nx = max(int(round(side_x / spacing)), 1)
    spacing = side_x / nx  # square cells that tile the side exactly along x
    ny = max(int(round(side_y / spacing)), 1)
    heights = np.full((ny, nx), -np.inf)
    owner = np.full((ny, nx), -1, dtype=np.int64)
    _rasterise(np.ascontiguousarray(positions[:, 0]), np.ascontiguousarray(positions[:, 1]),
               np.ascontiguousarray(positions[:, 2]), radii, cap,
               math.inf if thread is None else float(thread.tip_radius),
               1.0 if thread is None else float(thread.lead), float(origin[0]),
               float(origin[1]), float(spacing), nx, ny, heights, owner)
    heights[owner < 0] = np.nan
    return HeightMap(heights=heights, owner=owner, spacing=float(spacing),
                     origin=(float(origin[0]), float(origin[1])))


@dataclass(frozen=True)
class MeasuredSurface(_Grid):
    """A measured height map: ``heights`` (ny, nx) in m, NaN where not measured;
    node (j, i) is the centre of its cell, x = (i + 1/2) dx, y = (j + 1/2) dy (m),
    as on a simulated :class:`HeightMap`; ``spacing`` is dx, ``spacing_y`` dy (None:
    the same); read by :func:`virtualwheel.states.topography.read_surface`."""

    heights: np.ndarray
    spacing: float
    source: str
    spacing_y: float | None = None

    def __post_init__(self) -> None:
        for name, v in (("spacing", self.spacing), ("spacing_y", self.spacing_y)):
            if v is not None and not (math.isfinite(v) and v > 0):
                raise ValueError(f"{self.source}: grid {name} {v!r} m must be positive")

    @property
    def measured_fraction(self) -> float:
        return float(np.isfinite(self.heights).mean())
