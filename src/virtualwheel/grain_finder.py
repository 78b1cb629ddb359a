"""Finding the grains of a measured surface (issue 7): the tips that the measures
of MODEL.md §9 need, from a prepared height map alone.

A grain is a peak that stands out of the bond: a local maximum of the lightly
smoothed map (Gaussian, ``smooth_nodes``), the highest point within a disc of
``separation`` x d of it, at least ``min_prominence`` above the bond level (the
map's median: a wheel surface is mostly bond). Its sphere is fitted to the nodes
within ``fit_radius`` x d of the tip that lie above half the tip's protrusion
(an algebraic least-squares sphere, Pratt's form); a fit that fails or gives a
radius outside ``radius_range`` x d/2 falls back to the expected radius d/2 with
the centre below the tip. d is the expected grain diameter (from the grit).

The result is a :class:`~virtualwheel.measures.GrainTips`, the same type the
simulated surface gives, so the same measure code runs on both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from .io.topography import MeasuredSurface
from .measures import GrainTips

__all__ = ["FinderSettings", "find_grains"]


@dataclass(frozen=True)
class FinderSettings:
    """Settings of the grain finder; lengths in expected grain diameters d."""

    smooth_nodes: float = 1.0
    """Gaussian smoothing before the peak search (grid nodes): takes the noise off."""
    separation: float = 0.35
    """A peak is the highest point within this radius (x d): two grains' tips lie at
    least ~d/2 apart, a grain's own noise bumps much closer."""
    min_prominence: float = 0.03
    """Least height of a tip above the bond level (x d): 5 µm for grit 80."""
    fit_radius: float = 0.3
    """Nodes within this distance of the tip (x d) may enter the sphere fit."""
    radius_range: tuple[float, float] = (0.5, 2.0)
    """Fitted radii outside this range (x d/2) are not believed."""

    def __post_init__(self) -> None:
        for name in ("smooth_nodes", "separation", "min_prominence", "fit_radius"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} {v!r} must be >= 0")
        lo, hi = self.radius_range
        if not 0 < lo < hi:
            raise ValueError(f"radius_range {self.radius_range!r} must satisfy 0 < low < high")


def _sphere(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> tuple[float, float, float, float]:
    """Least-squares sphere through the points: (x0, y0, z0, R); NaN if degenerate."""
    a = np.stack([x, y, z, np.ones_like(x)], axis=1)
    b = x * x + y * y + z * z
    try:
        sol, *_ = np.linalg.lstsq(a, b, rcond=None)
    except np.linalg.LinAlgError:
        return (math.nan,) * 4
    x0, y0, z0 = 0.5 * sol[:3]
    r2 = sol[3] + x0 * x0 + y0 * y0 + z0 * z0
    return float(x0), float(y0), float(z0), math.sqrt(r2) if r2 > 0 else math.nan


def find_grains(surface: MeasuredSurface, grain_diameter: float,
                settings: FinderSettings = FinderSettings()) -> tuple[GrainTips, float]:
    """The grains of a prepared (levelled, filled) surface, and its bond level (m)."""
    z = np.asarray(surface.heights, dtype=float)
    if not np.isfinite(z).all():
        raise ValueError(f"{surface.source}: the map has points not measured: prepare it "
                         "(fill) before looking for grains")
    if not (math.isfinite(grain_diameter) and grain_diameter > 0):
        raise ValueError(f"grain diameter {grain_diameter!r} m must be positive")
    h, d = surface.spacing, grain_diameter
    smooth = ndimage.gaussian_filter(z, settings.smooth_nodes) if settings.smooth_nodes else z
    bond = float(np.median(z))
    k = max(int(round(settings.separation * d / h)), 1)
    yy, xx = np.mgrid[-k:k + 1, -k:k + 1]
    disc = xx * xx + yy * yy <= k * k
    peak = (smooth == ndimage.maximum_filter(smooth, footprint=disc, mode="nearest")) \
        & (smooth > bond + settings.min_prominence * d)
    jj, ii = np.nonzero(peak)
    ny, nx = z.shape
    fit_k = max(int(round(settings.fit_radius * d / h)), 1)
    lo, hi = (f * 0.5 * d for f in settings.radius_range)
    out = []
    for j, i in zip(jj, ii):
        tip = float(smooth[j, i])
        j0, j1, i0, i1 = max(j - fit_k, 0), min(j + fit_k + 1, ny), max(i - fit_k, 0), \
            min(i + fit_k + 1, nx)
        py, px = np.mgrid[j0:j1, i0:i1]
        pz = z[j0:j1, i0:i1]
        near = ((px - i) ** 2 + (py - j) ** 2 <= fit_k * fit_k) & (pz > bond + 0.5 * (tip - bond))
        x0, y0, r = (i + 0.5) * h, (j + 0.5) * h, math.nan
        if near.sum() >= 6:
            cx, cy, cz, r = _sphere((px[near] + 0.5) * h, (py[near] + 0.5) * h, pz[near])
        if not lo <= r <= hi or not math.isfinite(r):
            r, cz = 0.5 * d, tip - 0.5 * d
        else:
            tip = cz + r  # the fitted sphere's top
            x0, y0 = cx, cy
        out.append((x0, y0, tip, cz, r))
    a = np.array(out, dtype=float).reshape(-1, 5)
    return GrainTips(x=a[:, 0], y=a[:, 1], tip=a[:, 2], centre_z=a[:, 3], radius=a[:, 4]), bond
