"""Preparing a measured surface for the measures: what a height map from
a microscope needs before it can be compared with a simulated one.

In order, each step optional and reported:

0. region and downsample, for large maps (a stitched confocal or Keyence scan of
   4000 x 4000 points): measure a rectangle of the map only, and / or a copy of
   it averaged over blocks of k x k nodes (the one step that resamples; the report
   says so, and the grain finder refuses a copy on which a grain spans fewer than
   MIN_GRAIN_NODES nodes);
1. crop: drop a margin on each side (instruments are least reliable at the edge
   of the field);
2. spikes: a node further than ``spike_mads`` robust standard deviations
   (1.4826 x the median absolute deviation) from the median of its neighbourhood
   is an outlier and becomes "not measured" (Hampel's filter); the neighbourhood is
   SPIKE_WINDOW nodes of the finer spacing on a side, in physical units: 5 x 5
   nodes on a square grid, 5 x 3 where the y spacing is 2.5 times the x one;
3. levelling: a form is subtracted (ISO 25178-2's F-operator). ``plane`` and
   ``poly2``: a least-squares plane (or second-order polynomial) through the
   bond: a wheel surface is mostly bond with grains standing out of it, so the fit
   is repeated on the nodes within 3 robust standard deviations of the last form
   (sigma clipping) and the grains do not tilt it. ``envelope``: the plane on
   which the grains' tops lie, for a dressed wheel: the map is cut into tiles of
   ``ENVELOPE_TILE`` grain diameters, and the plane through the tiles' highest
   nodes is the one that ``ENVELOPE_QUANTILE`` of them lie below (a quantile
   regression): the dresser's cut faces, not the bond. On a field only some ten
   grains wide the bond is no plane: fitted on simulated surfaces, which are level
   by construction, it tilts by 0.01-0.015 (40-60 µm over 4 mm,
   benchmarks/HISTORY.md); the envelope does not;
4. filling: nodes not measured get the mean of their measured neighbours, ring by
   ring inwards (a harmonic-like fill that never creates new extremes).

Every step works on the grid as it is, square or not (the spacings along x and y
apart: lengths in m, windows in nodes per axis from them); none resamples.

SI units: heights and lengths in m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy import ndimage

from .height_map import MeasuredSurface
from ..units import MM

__all__ = ["PreprocessSettings", "PreprocessStep", "preprocess"]

SPIKE_WINDOW = 5
"""Side of the spike filter's neighbourhood in nodes of the finer spacing: the
smallest window whose median a lone spike or a pair of them cannot move."""
ROBUST_SIGMA = 1.4826
"""Median absolute deviation x this = standard deviation, for normal noise."""
LEVEL_ORDERS = {"none": None, "plane": 1, "poly2": 2, "envelope": 1}
LEVEL_CLIP = 3.0
"""Nodes within this many robust standard deviations of the form fit it again."""
ENVELOPE_TILE = 2.0
"""Side of the envelope's tiles in grain diameters: one to four grains' tops per
tile, so that most tiles hold a grain of the outermost layer."""
ENVELOPE_QUANTILE = 0.9
"""Share of the tiles' tops below the envelope plane: high enough that the plane
rests on the outermost grains (the dressed faces), not so high that one grain or
a spike the filter left sets it."""


@dataclass(frozen=True)
class PreprocessSettings:
    """Settings of the preparation of a measured surface."""

    region: tuple[float, float, float, float] | None = None
    """(x0, y0, x1, y1), m from the map's lower-left corner: only the nodes whose
    centres lie in this rectangle are measured; None: the whole map."""
    downsample: int = 1
    """Measure a copy averaged over blocks of this many nodes along each axis (the
    mean of the measured ones; a block with none is not measured); 1: the map as it is."""
    crop: float = 0.0
    """Margin dropped on every side (m)."""
    spike_mads: float | None = 6.0
    """Outlier threshold in robust standard deviations of the 5 x 5 neighbourhood;
    None: no spike filter. Six keeps a normal noise point with probability 1 - 2e-9."""
    level: str = "plane"
    """Form removal: none, plane, poly2 (fitted to the bond) or envelope (the plane
    of the grains' tops; needs the grain diameter)."""
    level_passes: int = 5
    """Fits of the form, each on the nodes near the previous one (the bond)."""
    fill: bool = True
    """Fill the nodes not measured from their neighbours."""

    def __post_init__(self) -> None:
        if self.region is not None:
            x0, y0, x1, y1 = self.region
            if not (all(math.isfinite(v) for v in self.region) and x1 > x0 >= 0
                    and y1 > y0 >= 0):
                raise ValueError(f"region {self.region!r}: expected x0, y0, x1, y1 with "
                                 "0 <= x0 < x1 and 0 <= y0 < y1 (m)")
        if not (isinstance(self.downsample, int) and self.downsample >= 1):
            raise ValueError(f"downsample {self.downsample!r}: expected a whole number >= 1")
        if not (math.isfinite(self.crop) and self.crop >= 0):
            raise ValueError(f"crop {self.crop!r} m must be >= 0")
        if self.spike_mads is not None and not self.spike_mads > 0:
            raise ValueError(f"spike_mads {self.spike_mads!r} must be positive (or None)")
        if self.level not in LEVEL_ORDERS:
            raise ValueError(f"level {self.level!r}: expected one of {', '.join(LEVEL_ORDERS)}")
        if not (isinstance(self.level_passes, int) and self.level_passes >= 1):
            raise ValueError(f"level_passes {self.level_passes!r}: expected a whole number >= 1")


@dataclass(frozen=True)
class PreprocessStep:
    """What one step did, for the report."""

    name: str
    detail: str
    nodes_changed: int


def _region(z: np.ndarray, dx: float, dy: float,
            region: tuple[float, float, float, float]) -> np.ndarray:
    """The nodes whose centres lie in the rectangle (x0, y0, x1, y1), m."""
    x0, y0, x1, y1 = region
    ny, nx = z.shape
    xc, yc = (np.arange(nx) + 0.5) * dx, (np.arange(ny) + 0.5) * dy
    ix, iy = np.flatnonzero((xc >= x0) & (xc <= x1)), np.flatnonzero((yc >= y0) & (yc <= y1))
    if ix.size < 2 or iy.size < 2:
        raise ValueError(f"the region x {x0:g}-{x1:g} m, y {y0:g}-{y1:g} m holds fewer than "
                         f"2 x 2 nodes of the {nx * dx:g} x {ny * dy:g} m map")
    return z[iy[0]:iy[-1] + 1, ix[0]:ix[-1] + 1]


def _downsampled(z: np.ndarray, k: int) -> np.ndarray:
    """Means of the measured nodes of each k x k block (a last partial row or column of
    blocks is left out; a block with no measured node is not measured)."""
    ny, nx = (n // k * k for n in z.shape)
    if ny < 2 * k or nx < 2 * k:
        raise ValueError(f"a {z.shape[1]} x {z.shape[0]} map has fewer than 2 x 2 blocks of "
                         f"{k} x {k} nodes")
    blocks = z[:ny, :nx].reshape(ny // k, k, nx // k, k)
    ok = np.isfinite(blocks)
    count = ok.sum(axis=(1, 3))
    total = np.where(ok, blocks, 0.0).sum(axis=(1, 3))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / count, np.nan)


def _crop(z: np.ndarray, dx: float, dy: float, margin: float) -> np.ndarray:
    kx, ky = int(round(margin / dx)), int(round(margin / dy))
    if kx == 0 and ky == 0:
        return z
    if 2 * kx >= z.shape[1] - 1 or 2 * ky >= z.shape[0] - 1:
        raise ValueError(f"a crop of {margin:g} m leaves nothing of a {z.shape[1]} x "
                         f"{z.shape[0]} map at {dx:g} x {dy:g} m")
    return z[ky:z.shape[0] - ky, kx:z.shape[1] - kx]


def _window(dx: float, dy: float) -> tuple[int, int]:
    """The spike filter's (rows, columns): SPIKE_WINDOW nodes of the finer spacing on
    a side in physical units, odd, at least 3."""
    side = SPIKE_WINDOW * min(dx, dy)

    def odd(n: float) -> int:
        k = max(int(round(n)), 3)
        return k if k % 2 else k + 1

    return odd(side / dy), odd(side / dx)


def _spikes(z: np.ndarray, mads: float, window: tuple[int, int]) -> np.ndarray:
    """Mask of Hampel outliers (median and MAD over ``window`` nodes, NaN ignored)."""
    filled = np.where(np.isfinite(z), z, np.nanmedian(z))
    med = ndimage.median_filter(filled, size=window, mode="nearest")
    dev = np.abs(filled - med)
    mad = ndimage.median_filter(dev, size=window, mode="nearest")
    scale = ROBUST_SIGMA * np.maximum(mad, np.nanmedian(dev) * 1e-3 + 1e-15)
    return np.isfinite(z) & (dev > mads * scale)


def _form(z: np.ndarray, dx: float, dy: float, order: int, passes: int) -> np.ndarray:
    """The fitted form (same shape as z) of the given polynomial order."""
    ny, nx = z.shape
    j, i = np.mgrid[0:ny, 0:nx]
    x, y = i * dx, j * dy
    terms = [np.ones_like(x), x, y] + ([x * x, x * y, y * y] if order == 2 else [])
    a = np.stack([t.ravel() for t in terms], axis=1)
    zz = z.ravel()
    finite = np.isfinite(zz)
    use = finite
    form = np.zeros(z.size)
    for _ in range(passes):
        coef, *_ = np.linalg.lstsq(a[use], zz[use], rcond=None)
        form = a @ coef
        # sigma clipping: the grains stand far above the bond and drop out; the
        # band is symmetric, so the bond's roughness does not bias the form
        r = zz[finite] - form[finite]
        med = np.median(r)
        band = LEVEL_CLIP * ROBUST_SIGMA * np.median(np.abs(r - med))
        keep = finite.copy()
        keep[finite] = np.abs(r - med) <= band
        if keep.sum() < len(terms) * 10:
            break
        use = keep
    return form.reshape(z.shape)


def _envelope(z: np.ndarray, dx: float, dy: float, tile: float) -> np.ndarray:
    """The envelope plane (same shape as z): quantile regression of the tiles' tops."""
    from scipy.optimize import linprog

    ny, nx = z.shape
    kx, ky = max(int(round(tile / dx)), 2), max(int(round(tile / dy)), 2)
    tops = []
    for j0 in range(0, ny - ky // 2, ky):  # a last tile shorter than half a tile is left out
        for i0 in range(0, nx - kx // 2, kx):
            block = z[j0:j0 + ky, i0:i0 + kx]
            if np.isfinite(block).any():
                jj, ii = np.unravel_index(np.nanargmax(block), block.shape)
                tops.append(((i0 + ii) * dx, (j0 + jj) * dy, block[jj, ii]))
    if len(tops) < 6:
        raise ValueError(f"a {nx} x {ny} map holds {len(tops)} tiles of {tile:.3g} m: too "
                         "few for envelope levelling (6 at least); level by plane")
    t = np.array(tops)
    n = len(t)
    a = np.column_stack([np.ones(n), t[:, 0], t[:, 1]])
    q = ENVELOPE_QUANTILE
    # minimise q·(above) + (1 - q)·(below) over the residuals t_z - a·coef = above - below
    res = linprog(np.r_[np.zeros(3), np.full(n, q), np.full(n, 1.0 - q)],
                  A_eq=np.hstack([a, np.eye(n), -np.eye(n)]), b_eq=t[:, 2],
                  bounds=[(None, None)] * 3 + [(0.0, None)] * (2 * n), method="highs")
    if not res.success:
        raise ValueError(f"envelope levelling failed ({res.message}); level by plane")
    c0, cx, cy = res.x[:3]
    j, i = np.mgrid[0:ny, 0:nx]
    return c0 + cx * (i * dx) + cy * (j * dy)


def _fill(z: np.ndarray) -> np.ndarray:
    """Nodes not measured get the mean of their measured 8-neighbours, ring by ring."""
    z = z.copy()
    kernel = np.ones((3, 3))
    while True:
        missing = ~np.isfinite(z)
        if not missing.any():
            return z
        known = np.where(missing, 0.0, z)
        total = ndimage.convolve(known, kernel, mode="constant")
        count = ndimage.convolve((~missing).astype(float), kernel, mode="constant")
        ring = missing & (count > 0)
        z[ring] = total[ring] / count[ring]


def preprocess(surface: MeasuredSurface, settings: PreprocessSettings = PreprocessSettings(),
               grain_diameter: float | None = None
               ) -> tuple[MeasuredSurface, tuple[PreprocessStep, ...]]:
    """The prepared surface and what each step did (see the module docstring);
    ``grain_diameter`` (m) sizes the tiles of envelope levelling."""
    z = np.asarray(surface.heights, dtype=float)
    dx, dy = surface.dx, surface.dy
    steps = []
    if settings.region is not None:
        before = z.shape
        z = _region(z, dx, dy, settings.region)
        x0, y0, x1, y1 = (v / MM for v in settings.region)
        steps.append(PreprocessStep("region", f"x {x0:g}-{x1:g} mm, y {y0:g}-{y1:g} mm: "
                                    f"{before[1]} x {before[0]} -> {z.shape[1]} x "
                                    f"{z.shape[0]} nodes", before[0] * before[1] - z.size))
    if settings.downsample > 1:
        k, before = settings.downsample, z.shape
        z = _downsampled(z, k)
        dx, dy = k * dx, k * dy
        steps.append(PreprocessStep("downsample", f"resampled: means of {k} x {k} nodes, "
                                    f"{before[1]} x {before[0]} -> {z.shape[1]} x "
                                    f"{z.shape[0]} nodes of {dx * 1e6:.4g} x {dy * 1e6:.4g} µm",
                                    before[0] * before[1]))
    if settings.crop > 0:
        before = z.shape
        z = _crop(z, dx, dy, settings.crop)
        steps.append(PreprocessStep("crop", f"{before[1]} x {before[0]} -> {z.shape[1]} x "
                                    f"{z.shape[0]} nodes", before[0] * before[1] - z.size))
    if settings.spike_mads is not None:
        window = _window(dx, dy)
        bad = _spikes(z, settings.spike_mads, window)
        z = np.where(bad, np.nan, z)
        steps.append(PreprocessStep("spikes", f"{int(bad.sum())} nodes beyond "
                                    f"{settings.spike_mads:g} robust SD of their {window[1]} x "
                                    f"{window[0]} neighbourhood set to not measured",
                                    int(bad.sum())))
    order = LEVEL_ORDERS[settings.level]
    if settings.level == "envelope":
        if grain_diameter is None or not grain_diameter > 0:
            raise ValueError("envelope levelling needs the grain diameter")
        form = _envelope(z, dx, dy, ENVELOPE_TILE * grain_diameter)
    elif order is not None:
        form = _form(z, dx, dy, order, settings.level_passes)
    if order is not None:
        z = z - form
        ny, nx = z.shape
        slope_x = (form[0, -1] - form[0, 0]) / ((nx - 1) * dx)
        slope_y = (form[-1, 0] - form[0, 0]) / ((ny - 1) * dy)
        steps.append(PreprocessStep("level", f"{settings.level} removed (slopes {slope_x:.4g} "
                                    f"in x, {slope_y:.4g} in y)", int(np.isfinite(z).sum())))
    if settings.fill:
        missing = int((~np.isfinite(z)).sum())
        z = _fill(z)
        steps.append(PreprocessStep("fill", f"{missing} nodes not measured filled from their "
                                    "neighbours", missing))
    sy = None if dy == dx else dy
    return replace(surface, heights=z, spacing=dx, spacing_y=sy), tuple(steps)
