"""Finding the grains of a measured surface: the tips that the measures
of docs/model.md §9 need, from a prepared height map alone.

A grain is a peak that stands out of its surroundings: a local maximum of the
lightly smoothed map (Gaussian, ``smooth_nodes``) whose topographic prominence
(the descent from it to the highest saddle that leads to higher ground) is at
least ``min_prominence`` x d, and that has no higher such peak within
``separation`` x d (a grain's own bumps). Its height is not asked: a grain deep
in a pore, below the bond level, is a grain (the alternative layer of a coarse
simulated wheel reaches below the map's median, where a height rule lost 9 % of
its grains, benchmarks/HISTORY.md). Prominence, not "the highest point of a
disc", lets a low grain beside a tall one count: its tip is a peak though the tall
grain's flank rises higher within a disc around it. A flat top (a grain cut by the
dresser) is a plateau of equal maxima: it is one grain, at the plateau's node
nearest its centroid. Its sphere is fitted to the nodes within ``fit_radius`` x d
of the tip (more past a cut face) that lie above half the tip's protrusion over
the bond level, the map's median (a wheel surface is mostly bond), and that do not
rise to another grain's peak; not to a cut face itself (an algebraic
least-squares sphere, Pratt's form). The tip is the fitted sphere's top, or the smoothed
peak's height where that is lower (a cut face lies below its sphere's top, as a
simulated cut grain's tip is its cut height; the smoothed height, as noise and
small spikes lift the highest raw node). A fit that fails or gives a radius
outside ``radius_range`` x d/2 falls back to the expected radius d/2 with the
centre below the smoothed tip. d is the expected grain diameter (from the grit).

The result is a :class:`~virtualwheel.measuring.layers.GrainTips`, the same type the
simulated surface gives, so the same measure code runs on both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np
from scipy import ndimage

from .height_map import MeasuredSurface
from .layers import GrainTips

__all__ = ["FinderSettings", "find_grains", "check_footprint", "MIN_GRAIN_NODES"]

PLATEAU_TOLERANCE = 1e-6
"""Heights within this (x d) of a peak's are the same plateau: far below any
instrument's resolution (0.2 nm for grit 80), far above the rounding of the
smoothed heights, which would otherwise split a flat cut face into many peaks."""

MIN_GRAIN_NODES = 5
"""Least grain diameter in nodes of the coarser spacing. The sphere fit needs six
nodes above half a grain's protrusion p within fit_radius (0.3 d) of its tip: the
cap of depth p/2 of a sphere of d/2 has area pi (d p/2 - p²/4), so for p = d/4 the
disc of 0.3 d, 0.28 (d/h)² nodes, six at d/h = 4.6; for p = d/10, 0.15 (d/h)², six at
d/h = 6.3. Below five nodes no grain's sphere is found (each falls back to the
expected radius, its tip and count still found)."""
WHOLE = 1e-9
"""Slack of a whole number of nodes computed from a ratio of spacings."""
SMOOTHING_REACH = 3.0
"""Standard deviations of the Gaussian within which smoothing moves a height: the
nodes this close to a cut face's edge may lie on the face, not on the flank."""


@dataclass(frozen=True)
class FinderSettings:
    """Settings of the grain finder; lengths in expected grain diameters d."""

    smooth_nodes: float = 1.0
    """Gaussian smoothing before the peak search (grid nodes): takes the noise off."""
    separation: float = 0.35
    """Of two peaks closer than this (x d) only the higher is a grain: two grains'
    tips lie at least ~d/2 apart, a grain's own bumps much closer."""
    min_prominence: float = 0.03
    """Least prominence of a tip (x d): 5 µm for grit 80, six times the noise of
    a good microscope."""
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


def _plateau_centres(labels: np.ndarray, n: int
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For each labelled peak region, its node nearest the region's centroid, and
    the region's node count."""
    if n == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, np.int64)
    jj, ii = np.nonzero(labels)
    lab = labels[jj, ii] - 1
    count = np.bincount(lab, minlength=n)
    cj, ci = np.bincount(lab, jj, n) / count, np.bincount(lab, ii, n) / count
    dist = (jj - cj[lab]) ** 2 + (ii - ci[lab]) ** 2
    order = np.lexsort((dist, lab))  # by region, nearest the centroid first
    first = order[np.r_[True, lab[order][1:] != lab[order][:-1]]]
    return jj[first], ii[first], count


@nb.njit(cache=True)
def _root(parent, a):  # pragma: no cover
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


@nb.njit(cache=True)
def _prominence_kernel(z, order, prom, owner):  # pragma: no cover
    ny, nx = z.shape
    flat = z.ravel()
    parent = np.full(ny * nx, -1, np.int64)
    peak = np.empty(ny * nx, np.int64)  # of a component's root: its highest node
    for idx in order:  # from the highest node down, joining the nodes done (8-neighbours)
        parent[idx] = idx
        peak[idx] = idx
        prom[idx] = 0.0
        owner[idx] = idx
        up = -1
        j, i = idx // nx, idx % nx
        for dj in range(-1, 2):
            for di in range(-1, 2):
                jj, ii = j + dj, i + di
                if (dj == 0 and di == 0) or jj < 0 or jj >= ny or ii < 0 or ii >= nx:
                    continue
                q = jj * nx + ii
                if parent[q] < 0:
                    continue
                if up < 0 or flat[q] > flat[up]:
                    up = q
                a, b = _root(parent, idx), _root(parent, q)
                if a == b:
                    continue
                pa, pb = peak[a], peak[b]
                # the lower peak's component ends here, at this node's height (the saddle)
                if flat[pa] > flat[pb] or (flat[pa] == flat[pb] and pa < pb):
                    prom[pb] = flat[pb] - flat[idx]
                    parent[b] = a
                else:
                    prom[pa] = flat[pa] - flat[idx]
                    parent[a] = b
        if up >= 0:
            owner[idx] = owner[up]  # the peak that the steepest ascent from here reaches
    top = peak[_root(parent, order[0])]
    prom[top] = flat[top] - flat[order[-1]]  # the highest peak: down to the lowest node


def topographic_prominence(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each node's topographic prominence on the map ``z`` (8-connected), and its
    peak. Prominence: for a peak, its height above the highest saddle joining it
    to higher ground (the highest peak: above the lowest node); 0 for every other
    node. Of a plateau of equal heights one node, the first in row-major order,
    is the peak. A node's peak (flat index) is the one that the steepest ascent
    from it (to the highest of its 8 neighbours, again and again) reaches."""
    z = np.ascontiguousarray(z, dtype=float)
    if z.ndim != 2 or z.size == 0 or not np.isfinite(z).all():
        raise ValueError("prominence needs a non-empty 2-D map of finite heights")
    order = np.argsort(-z.ravel(), kind="stable")
    prom = np.zeros(z.shape)
    owner = np.zeros(z.shape, np.int64)
    _prominence_kernel(z, order, prom.ravel(), owner.ravel())
    return prom, owner


def _apart(x: np.ndarray, y: np.ndarray, height: np.ndarray, radius: float) -> np.ndarray:
    """Indices of the points kept when, from the highest down, each point closer
    than ``radius`` to one already kept is dropped."""
    kept: list[int] = []
    for k in np.argsort(-height, kind="stable"):
        if not kept or np.min(np.hypot(x[kept] - x[k], y[kept] - y[k])) >= radius:
            kept.append(int(k))
    return np.array(sorted(kept), dtype=np.int64)


def check_footprint(grain_diameter: float, dx: float, dy: float, source: str = "") -> None:
    """A clear error where the grains are too small for the grid: a grain must span
    MIN_GRAIN_NODES nodes along each axis, or its tip and sphere cannot be found."""
    coarse = max(dx, dy)
    if grain_diameter < MIN_GRAIN_NODES * coarse:
        where = f"{source}: " if source else ""
        raise ValueError(f"{where}grains of {grain_diameter * 1e6:.3g} µm span "
                         f"{grain_diameter / coarse:.2g} nodes of {coarse * 1e6:.3g} µm: at "
                         f"least {MIN_GRAIN_NODES} are needed to find them (measure a finer "
                         "map, or less downsampled)")


def find_grains(surface: MeasuredSurface, grain_diameter: float,
                settings: FinderSettings = FinderSettings()) -> tuple[GrainTips, float]:
    """The grains of a prepared (levelled, filled) surface, and its bond level (m)."""
    z = np.asarray(surface.heights, dtype=float)
    if not np.isfinite(z).all():
        raise ValueError(f"{surface.source}: the map has points not measured: prepare it "
                         "(fill) before looking for grains")
    if not (math.isfinite(grain_diameter) and grain_diameter > 0):
        raise ValueError(f"grain diameter {grain_diameter!r} m must be positive")
    dx, dy, d = surface.dx, surface.dy, grain_diameter
    h = surface.finest  # lengths in nodes are nodes of the finer spacing; windows per axis
    check_footprint(d, dx, dy, surface.source)
    sx, sy = h / dx, h / dy  # a node of the finer spacing, in nodes along x and along y
    # (1.0 exactly on a square grid, so that its windows are the nodes they always were)
    sigma = (settings.smooth_nodes * sy, settings.smooth_nodes * sx)  # (rows, columns)
    smooth = ndimage.gaussian_filter(z, sigma) if settings.smooth_nodes else z
    bond = float(np.median(z))
    least = settings.min_prominence * d
    around = ndimage.maximum_filter(smooth, size=3, mode="nearest")
    # a plateau (a grain cut flat by the dresser) is one region, one peak, not one per node
    labels, n_flat = ndimage.label(smooth >= around - PLATEAU_TOLERANCE * d,
                                   structure=np.ones((3, 3), bool))
    index = np.arange(1, n_flat + 1)
    node_prom, peak_of = topographic_prominence(smooth)
    prom = np.asarray(ndimage.maximum(node_prom, labels, index), float)
    grain = prom.reshape(-1) >= least
    labels = np.where(np.isin(labels, index[grain]), labels, 0)
    labels, n_peaks = ndimage.label(labels > 0, structure=np.ones((3, 3), bool))
    jj, ii, size = _plateau_centres(labels, n_peaks)
    keep = _apart(ii * dx, jj * dy, smooth[jj, ii], settings.separation * d)
    jj, ii, size, region = jj[keep], ii[keep], size[keep], keep + 1
    peaks = peak_of[jj, ii]  # each grain's peak node (of a plateau: its first node)
    ny, nx = z.shape
    fit_k = max(int(round(settings.fit_radius * d / h)), 1)
    edge = int(math.ceil(SMOOTHING_REACH * settings.smooth_nodes))
    # the cut face's edge that smoothing rounded: a diamond of ``edge`` fine nodes
    ex, ey = int(edge * sx + WHOLE), int(edge * sy + WHOLE)
    ej, ei = np.mgrid[-ey:ey + 1, -ex:ex + 1]
    rim = np.abs(ei) / sx + np.abs(ej) / sy <= edge + WHOLE
    lo, hi = (f * 0.5 * d for f in settings.radius_range)
    out = []
    for lab, j, i, nodes, mine in zip(region, jj, ii, size, peaks):
        tip = float(smooth[j, i])
        # the fit reaches past a cut face to the flanks; the face is not the sphere
        # (reach in fine nodes: the fit radius and the face's equal-area radius)
        kk = fit_k + int(math.ceil(math.sqrt(nodes / (sx * sy) / math.pi)))
        kx, ky = int(kk * sx + WHOLE), int(kk * sy + WHOLE)
        j0, j1, i0, i1 = max(j - ky, 0), min(j + ky + 1, ny), max(i - kx, 0), \
            min(i + kx + 1, nx)
        py, px = np.mgrid[j0:j1, i0:i1]
        pz = z[j0:j1, i0:i1]
        near = (((px - i) / sx) ** 2 + ((py - j) / sy) ** 2 <= kk * kk + WHOLE) \
            & (pz > bond + 0.5 * (tip - bond))
        # not the nodes that rise to another grain's peak: a neighbour's flank
        theirs = peak_of[j0:j1, i0:i1]
        near &= (theirs == mine) | ~np.isin(theirs, peaks)
        face = labels[j0:j1, i0:i1] == lab
        if nodes > 1:  # a cut face is not on the sphere, nor its edge that smoothing rounded
            near &= ~ndimage.binary_dilation(face, structure=rim) if edge else ~face
        x0, y0, r = (i + 0.5) * dx, (j + 0.5) * dy, math.nan
        if near.sum() >= 6:
            cx, cy, cz, r = _sphere((px[near] + 0.5) * dx, (py[near] + 0.5) * dy, pz[near])
        if not lo <= r <= hi or not math.isfinite(r):
            r, cz = 0.5 * d, tip - 0.5 * d
        else:
            x0, y0 = cx, cy
            # a cut grain's tip is its cut face, below its sphere's top; the smoothed
            # peak, not the highest raw node, which noise and small spikes lift
            # (by ~6 µm on a noisy grit-46 face). Smoothing lowers a curved top (a
            # one-node peak) by sigma²/R, given back so that an uncut grain keeps
            # its sphere's top; a flat face it leaves as it is.
            curved = (settings.smooth_nodes * h) ** 2 / r if nodes == 1 else 0.0
            tip = min(cz + r, tip + curved)
        out.append((x0, y0, tip, cz, r))
    a = np.array(out, dtype=float).reshape(-1, 5)
    return GrainTips(x=a[:, 0], y=a[:, 1], tip=a[:, 2], centre_z=a[:, 3], radius=a[:, 4]), bond
