"""Grain sizes (docs/model.md §2) and composite particles (§3).

Conventions: diameters and radii in metres inside; the table is written in mm,
as printed in the paper's Table 2, and converted once below.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy.stats import truncnorm

from .units import MM

__all__ = [
    "GRIT_TABLE_MM",
    "GrainSizeDistribution",
    "GritExtrapolationWarning",
    "GrainSizeError",
    "Recipe",
    "grain_distribution",
    "composite_radius",
    "composite_density",
]

GRIT_TABLE_MM: dict[int, tuple[float, float, float, float]] = {
    # grit: (d_mean, d_max, d_min, sigma) in mm -- the paper's Table 2 (docs/model.md §2)
    20: (0.850, 0.938, 0.762, 0.0440),
    24: (0.676, 0.762, 0.589, 0.0432),
    30: (0.532, 0.589, 0.476, 0.0282),
    36: (0.415, 0.476, 0.354, 0.0305),
    46: (0.323, 0.354, 0.291, 0.0157),
    54: (0.273, 0.291, 0.255, 0.0090),
    60: (0.233, 0.255, 0.211, 0.0110),
    70: (0.194, 0.211, 0.178, 0.0082),
    80: (0.165, 0.178, 0.152, 0.0065),
}

DEFAULT_GRAIN_FRACTION = 0.49
"""Grain volume fraction of the mix, the paper's Table 1."""
DEFAULT_BOND_FRACTION = 0.10
"""Bond volume fraction of the mix, the paper's Table 1."""


class GritExtrapolationWarning(UserWarning):
    """A grit outside the paper's Table 2 (20-80): its sizes follow a fitted power law."""


class GrainSizeError(ValueError):
    """A grain size distribution that makes no sense (negative sizes, min > max ...)."""


@dataclass(frozen=True)
class GrainSizeDistribution:
    """Normal distribution of grain diameters truncated to [d_min, d_max] (m)."""

    d_mean: float
    sigma: float
    d_min: float
    d_max: float
    source: str = "user"

    def __post_init__(self) -> None:
        for name in ("d_mean", "sigma", "d_min", "d_max"):
            v = getattr(self, name)
            if not np.isfinite(v) or v <= 0.0:
                raise GrainSizeError(f"grain size {name} = {v!r} m: expected a positive size")
        if not self.d_min <= self.d_mean <= self.d_max:
            raise GrainSizeError(
                f"grain sizes must satisfy d_min <= d_mean <= d_max, got "
                f"{self.d_min / MM:g} / {self.d_mean / MM:g} / {self.d_max / MM:g} mm")

    @property
    def is_monodisperse(self) -> bool:
        return self.d_max - self.d_min <= 1e-9 * self.d_mean

    @classmethod
    def monodisperse(cls, d: float) -> "GrainSizeDistribution":
        """All grains of diameter ``d`` (m), for verification runs."""
        return cls(d_mean=d, sigma=d, d_min=d, d_max=d, source="monodisperse")

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Draw ``n`` grain diameters (m) from the truncated normal, with ``rng``."""
        if n < 0:
            raise GrainSizeError(f"cannot draw {n} grains")
        if self.is_monodisperse:
            return np.full(n, self.d_mean)
        a = (self.d_min - self.d_mean) / self.sigma
        b = (self.d_max - self.d_mean) / self.sigma
        return truncnorm.rvs(a, b, loc=self.d_mean, scale=self.sigma, size=n, random_state=rng)

    def mean_cube(self) -> float:
        """E[d³] of the truncated normal (m³), for counting particles by volume."""
        if self.is_monodisperse:
            return self.d_mean ** 3
        a = (self.d_min - self.d_mean) / self.sigma
        b = (self.d_max - self.d_mean) / self.sigma
        dist = truncnorm(a, b, loc=self.d_mean, scale=self.sigma)
        return float(dist.moment(3))


def _power_law_fit() -> tuple[float, float]:
    """Least-squares fit log d_mean = log c + k log M over Table 2."""
    grits = np.array(sorted(GRIT_TABLE_MM), dtype=float)
    d = np.array([GRIT_TABLE_MM[int(g)][0] for g in grits])
    k, logc = np.polyfit(np.log(grits), np.log(d), 1)
    return float(np.exp(logc)), float(k)


def grain_distribution(grit: int | float) -> GrainSizeDistribution:
    """The grain size distribution of a grit (docs/model.md §2).

    Table rows are used as printed; between rows every column is interpolated
    linearly in log(size) against log(grit). Outside 20-80 the mean follows the
    power law fitted to the table, the spread keeps the relative widths of the
    nearest row, and a :class:`GritExtrapolationWarning` is issued.
    """
    grit = float(grit)
    if not np.isfinite(grit) or grit <= 0:
        raise GrainSizeError(f"grit {grit!r}: expected a positive sieve number")
    grits = np.array(sorted(GRIT_TABLE_MM), dtype=float)
    cols = np.array([GRIT_TABLE_MM[int(g)] for g in grits])  # (rows, 4) mm
    lo, hi = grits[0], grits[-1]
    if lo <= grit <= hi:
        vals = [float(np.exp(np.interp(np.log(grit), np.log(grits), np.log(cols[:, k]))))
                for k in range(4)]
        where = "Table 2" if int(grit) in GRIT_TABLE_MM and grit == int(grit) else \
            "Table 2, log-log interpolated"
    else:
        c, k = _power_law_fit()
        d_mean = c * grit ** k
        ref = cols[0] if grit < lo else cols[-1]
        scale = d_mean / ref[0]
        vals = [d_mean, ref[1] * scale, ref[2] * scale, ref[3] * scale]
        where = f"power law d_mean = {c:.4g} mm * M^{k:.3f} fitted to Table 2 (extrapolated)"
        warnings.warn(
            f"grit {grit:g} is outside the paper's Table 2 (20-80): grain sizes are "
            f"extrapolated by {where}", GritExtrapolationWarning, stacklevel=2)
    d_mean, d_max, d_min, sigma = (float(v) * MM for v in vals)
    return GrainSizeDistribution(d_mean=d_mean, sigma=sigma, d_min=d_min, d_max=d_max,
                                 source=f"grit {grit:g}: {where}")


@dataclass(frozen=True)
class Recipe:
    """Volume fractions of the mix (docs/model.md §1, the paper's Table 1)."""

    grain_fraction: float = DEFAULT_GRAIN_FRACTION
    bond_fraction: float = DEFAULT_BOND_FRACTION

    def __post_init__(self) -> None:
        if not 0.0 < self.grain_fraction < 1.0:
            raise GrainSizeError(f"grain fraction {self.grain_fraction:.1%} must lie in (0, 100 %)")
        if not 0.0 <= self.bond_fraction < 1.0:
            raise GrainSizeError(f"bond fraction {self.bond_fraction:.1%} must lie in [0, 100 %)")
        if self.grain_fraction + self.bond_fraction > 1.0:
            raise GrainSizeError(
                f"grain + bond fractions {self.grain_fraction + self.bond_fraction:.1%} exceed 100 %")

    @property
    def shell_factor(self) -> float:
        """R_p / R_g = (1 + f_b / f_g)^(1/3), Equation 1."""
        return (1.0 + self.bond_fraction / self.grain_fraction) ** (1.0 / 3.0)


def composite_radius(grain_radius: np.ndarray | float, recipe: Recipe) -> np.ndarray | float:
    """Particle radius of a grain wrapped in its share of bond, Equation 1 (m)."""
    return grain_radius * recipe.shell_factor


def composite_density(grain_density: float, bond_density: float, recipe: Recipe) -> float:
    """Volume-weighted mean density of grain core and bond shell (kg/m³), docs/model.md §3."""
    fg, fb = recipe.grain_fraction, recipe.bond_fraction
    return (grain_density * fg + bond_density * fb) / (fg + fb)
