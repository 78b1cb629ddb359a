"""The convergence study of the particle model: does the pressed curve depend on the
numerical shortcuts (the pour's reduced modulus, the time step, the plate speed)?

Each variant halves one of them against a baseline. Curves are compared as the
compression reached at fixed pressures (c(p) is smoother than p(c) on a jammed
bed) and by the maximum feasible compression and its pressure. The spread between
seeds of the baseline is measured beside them, as the scale a difference should
be judged against: a packing poured differently is another random sample.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from .compression import CompressionResult, CompressionSettings, press
from .mix import Mix
from .packing import PackingSettings, pour
from .units import N_PER_MM2

__all__ = ["CurveSummary", "summarise", "run_convergence", "VARIANTS"]

PRESSURE_LEVELS = (0.5 * N_PER_MM2, 1.0 * N_PER_MM2, 2.0 * N_PER_MM2, 4.0 * N_PER_MM2)
"""Pressures at which the compression of two curves is compared (Pa)."""



def _half_dt(x):
    return replace(x, time_step_fraction=x.time_step_fraction / 2)


def _half_speed(c: CompressionSettings) -> CompressionSettings:
    return replace(c, inertial_number=c.inertial_number / 2,
                   min_strain_rate=c.min_strain_rate / 2, max_strain_rate=c.max_strain_rate / 2)


VARIANTS: dict[str, tuple[Callable[[PackingSettings], PackingSettings] | None,
                          Callable[[CompressionSettings], CompressionSettings] | None]] = {
    # name: (change of the pour, or None to press the baseline bed; change of the press)
    "baseline": (None, None),
    "pour modulus x2": (lambda p: replace(p, pour_modulus_factor=2 * p.pour_modulus_factor), None),
    "pour time step /2": (_half_dt, None),
    "press time step /2": (None, _half_dt),
    "plate speed /2": (None, _half_speed),
}
"""Each variant halves one numerical shortcut. A changed pour gives another random
packing (granular flow is chaotic), so those variants are judged on means over
seeds; a changed press runs on the baseline bed itself."""


@dataclass(frozen=True)
class CurveSummary:
    name: str
    seed: int
    compression_at: tuple[float, ...]  # % at PRESSURE_LEVELS (nan if not reached)
    max_percent: float | None
    max_pressure: float | None  # Pa
    steps: int


def summarise(name: str, seed: int, r: CompressionResult) -> CurveSummary:
    rec = r.record
    p = np.maximum.accumulate(rec.pressure)  # monotone envelope for interpolation
    c = rec.compression_percent
    at = tuple(float(np.interp(lv, p, c)) if p[-1] >= lv else float("nan")
               for lv in PRESSURE_LEVELS)
    return CurveSummary(name, seed, at, r.max_feasible_percent, r.max_feasible_pressure,
                        r.steps)


def run_convergence(mix: Mix, seeds: list[int], packing: PackingSettings,
                    compression: CompressionSettings, threads: int = 1,
                    variants=tuple(VARIANTS)) -> list[CurveSummary]:
    """Every variant for every seed."""
    out = []
    for seed in seeds:
        base_bed = pour(mix, np.random.default_rng(seed), packing, threads=threads)
        for name in variants:
            change_pour, change_press = VARIANTS[name]
            bed = base_bed if change_pour is None else pour(
                mix, np.random.default_rng(seed), change_pour(packing), threads=threads)
            comp = compression if change_press is None else change_press(compression)
            out.append(summarise(name, seed, press(bed, comp, threads=threads)))
    return out
