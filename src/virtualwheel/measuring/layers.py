"""The wheel-surface measures (the paper's Figures 12 and 13; docs/model.md).

The grain measures take a height map and a list of grain tips, not particles, so
that they apply alike to a simulated surface and to a measured one (grain_finder.py
finds the tips of a measured surface by segmentation). SI units inside.

For a surface depth s: z_s is the highest point of the surface, the bond level is
z_b = z_s - s, and the surface layer holds the grains whose tips lie at or above
z_b. For each layer grain:

- protrusion height: tip - z_b (after Koshy et al. 1997);
- width: its half-width at the bond level, sqrt(R² - (z_b - z_c)²) for a sphere of
  radius R centred at z_c below z_b, else R;
- effective pore volume: the empty volume in front of it in the grinding
  direction (+x), on the height map: the sum over nodes with x from the grain's
  tip to the tip of the next layer grain ahead whose width overlaps it (or the
  end of the sample), and y within its width, of max(0, tip - max(H, z_b)) · h_x h_y.
  The empty space is bounded below by the bond level, above by the tip, at the
  sides by the grain's width and in front by the next grain's crest.

The static grain count is the layer's grain count per cm² of surface; the total
effective pore volume is the layer's pore volume per mm² of surface.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

from .height_map import HeightMap

__all__ = ["GrainTips", "LayerMeasures", "layer_measures", "grain_count_against_depth",
           "pore_volumes"]


@dataclass(frozen=True)
class GrainTips:
    """Grains of a surface, each a sphere cap (SI units; arrays of length G)."""

    x: np.ndarray  # m, tip position along the grinding direction
    y: np.ndarray  # m, along the wheel axis
    tip: np.ndarray  # m, tip height (the cut height for a grain cut flat)
    centre_z: np.ndarray  # m, height of the sphere's centre
    radius: np.ndarray  # m, sphere radius

    def __post_init__(self) -> None:
        n = {len(np.asarray(a)) for a in (self.x, self.y, self.tip, self.centre_z, self.radius)}
        if len(n) != 1:
            raise ValueError("grain tip arrays must have equal lengths")

    @property
    def count(self) -> int:
        return len(self.x)

    def half_width_at(self, level: float) -> np.ndarray:
        """Half-width of each grain at height ``level`` (m); its radius if its centre is above."""
        dz = np.maximum(level - self.centre_z, 0.0)
        return np.sqrt(np.maximum(self.radius ** 2 - dz ** 2, 0.0))


@dataclass(frozen=True)
class LayerMeasures:
    """The measures for one surface depth (SI units)."""

    surface_depth: float  # s, m
    surface_height: float  # z_s, m
    bond_level: float  # z_b, m
    area: float  # m²
    in_layer: np.ndarray  # (G,) bool
    protrusion: np.ndarray  # (layer grains,) m
    pore_volume: np.ndarray  # (layer grains,) m³

    @property
    def grain_count(self) -> int:
        return int(self.in_layer.sum())

    @property
    def grains_per_area(self) -> float:
        return self.grain_count / self.area

    @property
    def mean_protrusion(self) -> float:
        return float(np.mean(self.protrusion)) if len(self.protrusion) else float("nan")

    @property
    def protrusion_spread(self) -> float:
        """Sample standard deviation of the protrusion heights (m; NaN below two grains):
        how unevenly the cutting edges stand, which decides how many of them a kinematic
        grinding model finds engaged at a given depth of cut."""
        return float(np.std(self.protrusion, ddof=1)) if len(self.protrusion) > 1 \
            else float("nan")

    @property
    def mean_pore_volume(self) -> float:
        return float(np.mean(self.pore_volume)) if len(self.pore_volume) else float("nan")

    @property
    def total_pore_volume_per_area(self) -> float:
        """m³ of effective pore volume per m² of surface (= m)."""
        return float(np.sum(self.pore_volume)) / self.area


@nb.njit(cache=True)
def _pore_kernel(hm, x0, y0, hx, hy, gx, gy, tip, half, front, level,
                 out):  # pragma: no cover
    ny, nx = hm.shape
    for k in range(len(gx)):
        i0 = max(int(np.ceil((gx[k] - x0) / hx - 0.5)), 0)
        i1 = min(int(np.ceil((front[k] - x0) / hx - 0.5)) - 1, nx - 1)
        j0 = max(int(np.ceil((gy[k] - half[k] - y0) / hy - 0.5)), 0)
        j1 = min(int(np.floor((gy[k] + half[k] - y0) / hy - 0.5)), ny - 1)
        v = 0.0
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                z = hm[j, i]
                if not z > level:  # below the bond level, or no surface (NaN)
                    z = level
                if tip[k] > z:
                    v += tip[k] - z
        out[k] = v * hx * hy


def pore_volumes(hmap: HeightMap, x: np.ndarray, y: np.ndarray, tip: np.ndarray,
                 half_width: np.ndarray, level: float, end_x: float) -> np.ndarray:
    """Effective pore volume in front of each grain (m³); see the module docstring.

    ``x, y, tip, half_width`` describe the layer grains; ``end_x`` is the end of the
    sample in the grinding direction.
    """
    g = len(x)
    front = np.full(g, float(end_x))
    order = np.argsort(x, kind="stable")
    xs, ys, ws = x[order], y[order], half_width[order]
    for a in range(g):  # the next grain ahead whose width overlaps: first in x order
        ahead = slice(a + 1, g)
        hit = np.flatnonzero((np.abs(ys[ahead] - ys[a]) < ws[ahead] + ws[a]) & (xs[ahead] > xs[a]))
        if len(hit):
            front[order[a]] = xs[a + 1 + hit[0]]
    out = np.zeros(g)
    _pore_kernel(hmap.heights, hmap.origin[0], hmap.origin[1], hmap.dx, hmap.dy,
                 np.asarray(x, float), np.asarray(y, float), np.asarray(tip, float),
                 np.asarray(half_width, float), front, float(level), out)
    return out


def layer_measures(hmap: HeightMap, tips: GrainTips, surface_depth: float,
                   area: float | None = None) -> LayerMeasures:
    """Grain count, protrusions and pore volumes of the layer of depth ``surface_depth``."""
    if not surface_depth > 0:
        raise ValueError(f"surface depth {surface_depth!r} m must be positive")
    area = hmap.area if area is None else area
    z_s = float(np.max(tips.tip)) if tips.count else float(np.nanmax(hmap.heights))
    z_b = z_s - surface_depth
    layer = tips.tip >= z_b
    idx = np.flatnonzero(layer)
    half = tips.half_width_at(z_b)[idx]
    end_x = hmap.origin[0] + hmap.shape[1] * hmap.dx
    pores = pore_volumes(hmap, tips.x[idx], tips.y[idx], tips.tip[idx], half, z_b, end_x)
    return LayerMeasures(surface_depth=float(surface_depth), surface_height=z_s, bond_level=z_b,
                         area=float(area), in_layer=layer, protrusion=tips.tip[idx] - z_b,
                         pore_volume=pores)


def grain_count_against_depth(tips: GrainTips, depths: np.ndarray, area: float) -> np.ndarray:
    """Grains per m² whose tips lie within each depth (m) of the highest tip."""
    if tips.count == 0:
        return np.zeros(len(depths))
    depth_of_tip = np.sort(float(np.max(tips.tip)) - tips.tip)
    return np.searchsorted(depth_of_tip, np.asarray(depths, float), side="right") / area
