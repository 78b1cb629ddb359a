"""ISO 25178-2 areal texture parameters of a height map, and its material ratio curve.

Heights z (m) on a regular grid of spacings h_x, h_y; the parameters are computed on the
heights relative to their mean (the reference plane of a simulated surface is
flat by construction; measured data are levelled before). Gradients are
central differences (one-sided at the borders), as ``numpy.gradient``.

- Sa = mean |z|, Sq = sqrt(mean z²), Sp = max z, Sv = -min z, Sz = Sp + Sv,
  Ssk = mean z³ / Sq³, Sku = mean z⁴ / Sq⁴;
- Sdq = sqrt(mean |grad z|²), Sdr = (mean sqrt(1 + |grad z|²) - 1) · 100 %;
- the Sk family (ISO 25178-2 §4.4 after ISO 13565-2): the equivalent straight line is
  the secant of the material ratio curve with the least slope over a window of 40 %
  material ratio; Sk is its height between material ratios 0 and 100 %; Smr1 and
  Smr2 are the ratios where the curve crosses those two heights; Spk and Svk are the
  heights of the triangles of equal area to the peaks above and the valleys below.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ArealParameters", "areal_parameters", "material_ratio_curve"]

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
    return ArealParameters(
        Sa=float(np.mean(np.abs(v))), Sq=sq, Sp=float(v.max()), Sv=float(-v.min()),
        Sz=float(v.max() - v.min()),
        Ssk=float(np.mean(v ** 3) / sq ** 3) if sq > 0 else 0.0,
        Sku=float(np.mean(v ** 4) / sq ** 4) if sq > 0 else 0.0,
        Sdq=float(np.sqrt(np.mean(g2))), Sdr=float(100.0 * (np.mean(np.sqrt(1.0 + g2)) - 1.0)),
        Sk=sk, Spk=spk, Svk=svk, Smr1=smr1, Smr2=smr2)
