"""The convergence study of MODEL.md §4: does the pressed curve depend on the
numerical shortcuts (the pour's reduced modulus, the time step, the plate speed)?

Each variant halves one of them against a baseline. Curves are compared as the
compression reached at fixed pressures (c(p) is smoother than p(c) on a jammed
bed) and by the maximum feasible compression and its pressure. The spread between
seeds of the baseline is measured beside them, as the scale a difference should
be judged against: a packing poured differently is another random sample.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .compression import CompressionResult, CompressionSettings, press
from .mix import Mix
from .packing import PackingSettings, pour
from .units import N_PER_MM2

__all__ = ["CurveSummary", "summarise", "run_convergence", "VARIANTS"]

PRESSURE_LEVELS = (0.5 * N_PER_MM2, 1.0 * N_PER_MM2, 2.0 * N_PER_MM2, 4.0 * N_PER_MM2)
"""Pressures at which the compression of two curves is compared (Pa)."""

VARIANTS = ("baseline", "pour modulus x2", "time step /2", "plate speed /2")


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
                    variants=VARIANTS) -> list[CurveSummary]:
    """Every variant for the first seed, the baseline for every seed."""
    out = []
    for k, seed in enumerate(seeds):
        base_bed = pour(mix, np.random.default_rng(seed), packing, threads=threads)
        out.append(summarise("baseline", seed, press(base_bed, compression, threads=threads)))
        if k:
            continue
        for name in variants:
            if name == "pour modulus x2":
                bed = pour(mix, np.random.default_rng(seed),
                           replace(packing, pour_modulus_factor=2 * packing.pour_modulus_factor),
                           threads=threads)
                r = press(bed, compression, threads=threads)
            elif name == "time step /2":
                bed = pour(mix, np.random.default_rng(seed),
                           replace(packing, time_step_fraction=packing.time_step_fraction / 2),
                           threads=threads)
                r = press(bed, replace(compression,
                                       time_step_fraction=compression.time_step_fraction / 2),
                          threads=threads)
            elif name == "plate speed /2":
                r = press(base_bed, replace(
                    compression, inertial_number=compression.inertial_number / 2,
                    min_strain_rate=compression.min_strain_rate / 2,
                    max_strain_rate=compression.max_strain_rate / 2), threads=threads)
            else:
                continue
            out.append(summarise(name, seed, r))
    return out
