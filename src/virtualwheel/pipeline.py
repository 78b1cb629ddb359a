"""One wheel sample through the stages: marking -> mix -> pour -> press.

Later stages (firing, dressing, measures) join here as they are built.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .compression import CompressionResult, CompressionSettings, press
from .grains import GrainSizeDistribution, Recipe
from .mix import Mix, mix_of
from .packing import PackingResult, PackingSettings, pour
from .progress import Progress, silent
from .spec import WheelSpec, parse_marking

__all__ = ["PressJob", "PressOutcome", "run_press"]


@dataclass(frozen=True)
class PressJob:
    """Everything that defines one pour-and-press."""

    marking: str = "A46K5V"
    seed: int = 0
    threads: int = 1
    recipe: Recipe = field(default_factory=Recipe)
    grains: GrainSizeDistribution | None = None
    """A user's grain size distribution; None: the grit's row of Table 2."""
    packing: PackingSettings = field(default_factory=PackingSettings)
    compression: CompressionSettings = field(default_factory=CompressionSettings)


@dataclass(frozen=True)
class PressOutcome:
    job: PressJob
    spec: WheelSpec
    mix: Mix
    packing: PackingResult
    compression: CompressionResult
    wall_seconds: dict[str, float]


def run_press(job: PressJob, progress: Progress = silent) -> PressOutcome:
    """Pour and press the sample ``job`` describes. The seed fixes the sample."""
    t0 = time.perf_counter()
    spec = parse_marking(job.marking)
    mix = mix_of(spec, recipe=job.recipe, grains=job.grains)
    rng = np.random.default_rng(job.seed)
    packing = pour(mix, rng, job.packing, threads=job.threads, progress=progress)
    t1 = time.perf_counter()
    result = press(packing, job.compression, threads=job.threads, progress=progress)
    t2 = time.perf_counter()
    return PressOutcome(job=job, spec=spec, mix=mix, packing=packing, compression=result,
                        wall_seconds={"pour_and_drain": t1 - t0, "press": t2 - t1,
                                      "total": t2 - t0})
