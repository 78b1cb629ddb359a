"""ISO 25178-2 areal texture parameters of a height map, and its material ratio curve.

Heights z (m) on a regular grid of spacings h_x, h_y; the parameters are computed on the
heights relative to their mean (the reference plane of a simulated surface is
flat by construction; measured data are levelled before). Gradients are
central differences (one-sided at the borders), as ``numpy.gradient``.

- Sa = mean |z|, Sq = sqrt(mean z²), Sp = max z, Sv = -min z, Sz = Sp + Sv,
  Ssk = mean z³ / Sq³, Sku = mean z⁴ / Sq⁴;
- Sdq = sqrt(mean |grad z|²), Sdr = (mean sqrt(1 + |grad z|²) - 1) · 100 %, the
  gradient by central differences at every node (one-sided at the borders);
- Sdq_forward and Sdr_triangles, as metrology software (MountainsMap, surfalize)
  computes them, from the same heights: Sdq_forward = sqrt(mean (Δ_x z / h_x)² +
  mean (Δ_y z / h_y)²), each mean over that axis's forward differences between
  neighbouring nodes; Sdr_triangles = (true area / projected area - 1) · 100 % over
  the cells between four nodes, each cell's area the mean of its two triangulations
  (along either diagonal), that is a quarter of the sum of the four triangles at its
  corners, each spanned by the corner's x and y edges (ISO 25178-2:2021, annex D).
  On a surface of steps (a dressed wheel's grains standing out of the bond) the two
  estimators differ by a factor near sqrt 2: central differences spread a step over
  two spacings, forward ones take it whole (the README's A46K5V sample: Sdq 5.80 by
  central, 8.10 by forward differences, Sdr 224 % and 262 %: docs/outputs.md);
- the Sk family (ISO 25178-2 §4.4 after ISO 13565-2): the equivalent straight line is
  the secant of the material ratio curve with the least slope over a window of 40 %
  material ratio; Sk is its height between material ratios 0 and 100 %; Smr1 and
  Smr2 are the ratios where the curve crosses those two heights; Spk and Svk are the
  heights of the triangles of equal area to the peaks above and the valleys below.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ArealParameters", "areal_parameters", "material_ratio_curve", "forward_slopes"]

SK_WINDOW_PERCENT = 40.0
"""Width of the material-ratio window of the Sk equivalent line (ISO 13565-2)."""
MATERIAL_RATIO_POINTS = 1001
"""Points of the material ratio curve, 0 ... 100 % in steps of 0.1 %."""


@dataclass(frozen=True)
class ArealParameters:
    """ISO 25178-2 parameters; heights in m, Sdq in m/m, Sdr, Smr1, Smr2 in %."""

    Sa: float
    Sq: float
    Sp: float
    Sv: float
    Sz: float
    Ssk: float
    Sku: float
    Sdq: float
    Sdr: float
    Sk: float
    Spk: float
    Svk: float
    Smr1: float
    Smr2: float
    Sdq_forward: float = float("nan")
    Sdr_triangles: float = float("nan")


def material_ratio_curve(z: np.ndarray, points: int = MATERIAL_RATIO_POINTS
                         ) -> tuple[np.ndarray, np.ndarray]:
    """The Abbott-Firestone curve: (material ratio in %, height in m), heights falling."""
    z = np.asarray(z, dtype=float)
    z = z[np.isfinite(z)]
    mr = np.linspace(0.0, 100.0, points)
    return mr, np.quantile(z, 1.0 - mr / 100.0)


def _sk_family(mr: np.ndarray, c: np.ndarray) -> tuple[float, float, float, float, float]:
    step = mr[1] - mr[0]
    w = int(round(SK_WINDOW_PERCENT / step))
    drops = c[:-w] - c[w:]  # height fall over each 40 % window; the flattest is least
    k = int(np.argmin(drops))
    slope = -drops[k] / (mr[k + w] - mr[k])
    top = c[k] - slope * mr[k]  # the line at 0 %
    bottom = top + slope * 100.0  # the line at 100 %
    sk = top - bottom
    smr1 = float(np.interp(-top, -c, mr))  # c falls with mr: interpolate on -c
    smr2 = float(np.interp(-bottom, -c, mr))
    peak = np.clip(c - top, 0.0, None)
    valley = np.clip(bottom - c, 0.0, None)
    a1 = np.trapezoid(peak, mr)
    a2 = np.trapezoid(valley, mr)
    spk = 2.0 * a1 / smr1 if smr1 > 0 else 0.0
    svk = 2.0 * a2 / (100.0 - smr2) if smr2 < 100 else 0.0
    return float(sk), float(spk), float(svk), smr1, smr2


def forward_slopes(z: np.ndarray, dx: float, dy: float) -> tuple[float, float]:
    """(Sdq, Sdr in %) by forward differences and the triangulated area (see the module
    docstring); differences and cells that touch a NaN node are left out."""
    ddx = np.diff(z, axis=1) / dx
    ddy = np.diff(z, axis=0) / dy
    fx, fy = ddx[np.isfinite(ddx)], ddy[np.isfinite(ddy)]
    sdq = float(np.sqrt((np.mean(fx * fx) if fx.size else 0.0)
                        + (np.mean(fy * fy) if fy.size else 0.0)))
    # each corner's triangle: half |(dx, 0, dz_x) x (0, dy, dz_y)| / (dx dy), per unit area
    bottom, top = ddx[:-1, :] ** 2, ddx[1:, :] ** 2  # the cell's two x edges
    left, right = ddy[:, :-1] ** 2, ddy[:, 1:] ** 2  # and its two y edges
    cell = 0.25 * (np.sqrt(1.0 + bottom + left) + np.sqrt(1.0 + bottom + right)
                   + np.sqrt(1.0 + top + left) + np.sqrt(1.0 + top + right))
    cell = cell[np.isfinite(cell)]
    sdr = float(100.0 * (np.mean(cell) - 1.0)) if cell.size else 0.0
    return sdq, sdr


def areal_parameters(heights: np.ndarray, spacing: float,
                     spacing_y: float | None = None) -> ArealParameters:
    """The parameters of a height map (m) with node ``spacing`` along x and
    ``spacing_y`` along y (m; None: the same); NaN nodes are left out."""
    z = np.asarray(heights, dtype=float)
    if z.ndim != 2 or min(z.shape) < 2:
        raise ValueError(f"a height map must be 2-D with at least 2 x 2 nodes, got {z.shape}")
    ok = np.isfinite(z)
    if not ok.any():
        raise ValueError("the height map has no finite heights")
    z = z - z[ok].mean()
    v = z[ok]
    sq = float(np.sqrt(np.mean(v * v)))
    gy, gx = np.gradient(z, spacing if spacing_y is None else spacing_y, spacing)
    g2 = (gx * gx + gy * gy)
    g2 = g2[np.isfinite(g2)]
    mr, c = material_ratio_curve(v)
    sk, spk, svk, smr1, smr2 = _sk_family(mr, c)
    sdq_forward, sdr_triangles = forward_slopes(
        z, spacing, spacing if spacing_y is None else spacing_y)
    return ArealParameters(
        Sa=float(np.mean(np.abs(v))), Sq=sq, Sp=float(v.max()), Sv=float(-v.min()),
        Sz=float(v.max() - v.min()),
        Ssk=float(np.mean(v ** 3) / sq ** 3) if sq > 0 else 0.0,
        Sku=float(np.mean(v ** 4) / sq ** 4) if sq > 0 else 0.0,
        Sdq=float(np.sqrt(np.mean(g2))), Sdr=float(100.0 * (np.mean(np.sqrt(1.0 + g2)) - 1.0)),
        Sk=sk, Spk=spk, Svk=svk, Smr1=smr1, Smr2=smr2, Sdq_forward=sdq_forward,
        Sdr_triangles=sdr_triangles)
