"""One wheel sample through the stages: marking -> mix -> pour -> press -> fire ->
dress -> measure. Each stage lives in its own module; this one only chains them,
and :func:`run` is the chain in one call for Python users.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from . import __version__
from .checkpoints import Checkpoints
from .compression import (CompressionError, CompressionResult, CompressionSettings, Snapshot,
                          press)
from .dressing import DressedBody, dress
from .measuring.wheel import WheelMeasures, measure
from .firing import FiredBody, fire
from .grains import GrainSizeDistribution, Recipe
from .mix import Mix, MouldSettings, mix_of
from .io.tables import to_jsonable
from .packing import PackingResult, PackingSettings, packing_from_arrays, pour
from .progress import Progress, silent
from .grinding.stage import GrindingResult
from .measuring.measured_surface import SurfaceMeasures
from .schema import (DEPTH_NAME, areal_record, curve_columns, grinding_record, layer_record,
                     measured_summary, press_record, wheel_rows, wheel_summary)
from .config import RunConfig, load_config, with_overrides
from .dem.backends import engine_factory
from .spec import WheelSpec, parse_marking
from .units import MM

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["PressJob", "PressOutcome", "run_press", "job_digest", "WheelOutcome", "press_job",
           "press_job_of", "finish_wheel", "measure_state", "SurfaceOutcome", "GroundOutcome",
           "wheel_patch_of", "run_wheel", "run"]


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
    engine: str = "embedded"
    """The particle engine: embedded, or lammps (dem.backends)."""
    mould: MouldSettings = field(default_factory=MouldSettings)
    """The material of the mould's walls and the plate (steel)."""


@dataclass(frozen=True)
class PressOutcome:
    job: PressJob
    spec: WheelSpec
    mix: Mix
    packing: PackingResult
    compression: CompressionResult
    wall_seconds: dict[str, float]

    def to_dict(self) -> dict:
        """The press's results in the paper's units, as ``press.json``'s results hold them
        (the results schema's press section, :mod:`virtualwheel.schema`)."""
        return {**press_record(self), "snapshots": [s.label for s in self.compression.snapshots]}

    def to_frame(self) -> pd.DataFrame:
        """The press curve: one row per record (the columns of compression.csv)."""
        import pandas as pd

        return pd.DataFrame(curve_columns(self.compression.record))


def job_digest(job: PressJob) -> str:
    """Digest of everything a pour-and-press depends on (and the package version):
    a checkpoint is resumed only by the job that wrote it."""
    text = json.dumps({"version": __version__, "job": to_jsonable(dataclasses.asdict(job))},
                      sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:20]


def run_press(job: PressJob, progress: Progress = silent,
              checkpoints: Checkpoints | None = None) -> PressOutcome:
    """Pour and press the sample ``job`` describes. The seed fixes the sample.

    With ``checkpoints`` the run saves its state now and then and, if a checkpoint of
    this job is there, continues from it. On the embedded engine the result is the one
    an uninterrupted run gives, bit for bit; on LAMMPS it is a valid continuation (each
    save sets the run up anew, so where saves fall moves the chaotic bed's last bits;
    docs/lammps.md)."""
    spec = parse_marking(job.marking)
    mix = mix_of(spec, recipe=job.recipe, grains=job.grains, mould=job.mould)
    rng = np.random.default_rng(job.seed)
    engine = engine_factory(job.engine)
    saved = checkpoints.load() if checkpoints is not None else None
    in_press = saved if saved is not None and saved.stage == "press" else None
    if in_press is not None:
        packing = packing_from_arrays(mix, job.packing, saved.meta["bed"], saved.arrays)
    else:
        packing = pour(mix, rng, job.packing, threads=job.threads, progress=progress,
                       engine=engine, checkpoints=checkpoints, resume=saved)
    result = press(packing, job.compression, threads=job.threads, progress=progress,
                   engine=engine, checkpoints=checkpoints, resume=in_press)
    t_pour = sum(packing.wall_seconds.values())
    return PressOutcome(job=job, spec=spec, mix=mix, packing=packing, compression=result,
                        wall_seconds={"pour_and_drain": t_pour, "press": result.wall_seconds,
                                      "total": t_pour + result.wall_seconds})


@dataclass(frozen=True)
class WheelOutcome:
    """One sample from its bed to its measured surface."""

    snapshot: Snapshot
    fired: FiredBody
    dressed: DressedBody
    measures: WheelMeasures
    wall_seconds: dict[str, float]
    press: PressOutcome | None = None
    """The pour and press, when this run made the bed (None: from a snapshot file)."""

    def to_dict(self) -> dict:
        """Every measure by section, as ``summary.json`` holds them (the results schema,
        :mod:`virtualwheel.schema`)."""
        return wheel_summary(self.snapshot, self.fired, self.dressed, self.measures)

    def to_frame(self) -> pd.DataFrame:
        """The measures as a table, one row per surface depth definition (the columns of
        a study's table)."""
        import pandas as pd

        return pd.DataFrame(wheel_rows(self.snapshot, self.fired, self.dressed, self.measures))


@dataclass(frozen=True)
class SurfaceOutcome:
    """A measured surface's measures, with the results schema's views of them."""

    measures: SurfaceMeasures

    def to_dict(self) -> dict:
        """Every measure by section, as ``measure FILE``'s ``summary.json`` holds them."""
        return measured_summary(self.measures, __version__)

    def to_frame(self) -> pd.DataFrame:
        """One row per surface depth definition: its layer's fields and the areal ones."""
        import pandas as pd

        m = self.measures
        return pd.DataFrame([{DEPTH_NAME: name, **layer_record(lay, m.grain_diameter),
                              **areal_record(m.areal)} for name, lay in m.layers.items()])


@dataclass(frozen=True)
class GroundOutcome:
    """A ground workpiece, with the results schema's views of it."""

    result: GrindingResult

    def to_dict(self) -> dict:
        """The schema's grinding section, as ``grind``'s ``summary.json`` holds it."""
        return grinding_record(self.result)

    def to_frame(self) -> pd.DataFrame:
        """The grinding section as one table row (the columns of a study's grinding.parquet)."""
        import pandas as pd

        return pd.DataFrame([self.to_dict()])


def press_job(cfg: RunConfig, compression: CompressionSettings | None = None) -> PressJob:
    """The pour-and-press of a configuration (``compression``: instead of its own)."""
    return PressJob(marking=cfg.sample.marking, seed=cfg.sample.seed, threads=cfg.run.threads,
                    recipe=cfg.recipe, grains=cfg.grains.distribution(), packing=cfg.packing,
                    compression=cfg.compression if compression is None else compression,
                    engine=cfg.run.engine, mould=cfg.mould)


def press_job_of(cfg: RunConfig) -> PressJob:
    """The pour-and-press a run configuration asks for: to the compression it fires."""
    run = cfg.run
    if run.compression_percent is not None:
        comp = replace(cfg.compression, target_percent=run.compression_percent,
                       levels_percent=(run.compression_percent,), levels_of_max_percent=())
    else:
        comp = replace(cfg.compression, levels_percent=(),
                       levels_of_max_percent=(run.compression_of_max_percent,))
    return press_job(cfg, comp)


def finish_wheel(snapshot: Snapshot, cfg: RunConfig, progress: Progress = silent,
                 press_outcome: PressOutcome | None = None,
                 wall_seconds: dict[str, float] | None = None) -> WheelOutcome:
    """Fire, dress and measure a pressed bed."""
    times = dict(wall_seconds or {})
    t0 = time.perf_counter()
    progress("fire", 0.0, f"{snapshot.count} particles, {len(snapshot.contacts)} contacts")
    fired = fire(snapshot, cfg.firing)
    t1 = time.perf_counter()
    progress("fire", 1.0, f"{len(fired.necks)} necks ({fired.bridged_necks} bridging a gap, "
             f"{fired.raised_necks} raised to the bridge's size), neck growth "
             f"x{fired.growth_factor:.4f}, mass balance {fired.mass_balance_residual:.1e}")
    dressed = dress(fired, cfg.dressing)
    t2 = time.perf_counter()
    progress("dress", 1.0, f"depth {dressed.depth / MM:.4f} mm, dresser force "
             f"{dressed.dresser_force:.2f} N, {dressed.thread.describe()}")
    measures = measure(dressed, cfg.measures)
    t3 = time.perf_counter()
    progress("measure", 1.0, f"height map {measures.height_map.shape[1]} x "
             f"{measures.height_map.shape[0]}")
    times.update({"fire": t1 - t0, "dress": t2 - t1, "measure": t3 - t2})
    return WheelOutcome(snapshot=snapshot, fired=fired, dressed=dressed, measures=measures,
                        wall_seconds=times, press=press_outcome)


def measure_state(path: str | Path, cfg: RunConfig) -> WheelOutcome:
    """The measures of any state file: a pressed or fired one is first fired and
    dressed by ``cfg``, a dressed one is measured as it is (its own firing and
    dressing settings)."""
    from .states.stages import dressed_state

    t0 = time.perf_counter()
    dressed = dressed_state(path, cfg.firing, cfg.dressing)
    m = measure(dressed, cfg.measures)
    return WheelOutcome(snapshot=dressed.fired.snapshot, fired=dressed.fired, dressed=dressed,
                        measures=m, wall_seconds={"total": time.perf_counter() - t0})


def run_wheel(cfg: RunConfig, progress: Progress = silent,
              checkpoints: Checkpoints | None = None) -> WheelOutcome:
    """The whole chain for one sample: pour, press, fire, dress, measure (the pour
    and press saved and resumed by ``checkpoints``, see :func:`run_press`)."""
    outcome = run_press(press_job_of(cfg), progress, checkpoints)
    snaps = [s for s in outcome.compression.snapshots if s.label != "max"]
    if not snaps:
        raise CompressionError("the press took no snapshot at the level asked for")
    return finish_wheel(snaps[0], cfg, progress, outcome, dict(outcome.wall_seconds))


def run(marking: str | None = None, *, config: RunConfig | str | Path | None = None,
        seed: int | None = None, n_edge: int | None = None, threads: int | None = None,
        compression_percent: float | None = None,
        compression_of_max_percent: float | None = None, dressing: str | float | None = None,
        engine: str | None = None, progress: Progress = silent) -> WheelOutcome:
    """Make one sample of ``marking`` from its pour to its measured surface, as
    ``virtualwheel run`` does (without writing files).

    ``config`` is a :class:`RunConfig` or a TOML file (default: the defaults); the
    other arguments override it (None: keep). ``dressing`` is a depth text ("10 %",
    "0.1 mm") or a percentage of the mean grain diameter. Bad input raises a
    ValueError whose message names it."""
    cfg = config if isinstance(config, RunConfig) else (
        load_config(config) if config is not None else RunConfig())
    cfg = with_overrides(cfg, marking=marking, seed=seed, threads=threads, n_edge=n_edge,
                         compression_percent=compression_percent,
                         compression_of_max_percent=compression_of_max_percent,
                         dressing=dressing, engine=engine)
    return run_wheel(cfg, progress)


def wheel_patch_of(source: str | Path, cfg: RunConfig, grain_diameter: float, prep,
                   spacing: float | None = None):
    """The wheel patch of what ``virtualwheel grind`` takes: an output folder of
    ``run`` (its dressed.npz), a state file (pressed or fired ones fired and dressed by
    the configuration ``cfg`` first) or a measured surface file (its grains found with
    the expected ``grain_diameter`` in m and the preparation ``prep``; ``spacing``: a
    CSV grid's spacing, m)."""
    from .grinding.wheel import patch_of_dressed, patch_of_measured
    from .measuring.measured_surface import measure_surface
    from .states.stages import dressed_state
    from .states.topography import FORMATS, read_surface

    path = Path(source)
    if path.is_dir():
        path = path / "dressed.npz"
        if not path.is_file():
            raise ValueError(f"{source}: no dressed.npz (not an output folder of "
                             "virtualwheel run, or one written before it kept the state)")
    if path.suffix.lower() in FORMATS:
        return patch_of_measured(measure_surface(read_surface(path, spacing), grain_diameter,
                                                 cfg.measures, prep))
    return patch_of_dressed(dressed_state(path, cfg.firing, cfg.dressing))
