"""Mould, mixing and packing (docs/model.md §4, the paper's Figure 6).

The mould is a box of inner side L = n_edge d_p,mean and fill height L. Particles
are inserted at random, non-overlapping positions in batches, one batch per check,
each above the highest particle (so the charge starts as a column of about three
mould sides at the batch's solid fraction), fall under gravity and settle (kinetic
energy below a fraction of the potential energy released); the mould is topped up
if it is not full; the particles that stick out above the fill height are removed.
The pour runs at a reduced modulus (larger time step); the real modulus is then
restored in stages and the stored energy drained by FIRE velocity quenching, so
that what follows starts from rest at the real stiffness. The drain's FIRE keeps
the drain's own time step: beds drained with FIRE's lengthened step
(dem/engine.py) drained in 2.3x fewer steps but pressed more chaotically
(measured: benchmarks/HISTORY.md, "FIRE's time step").
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numba
import numpy as np

from .checkpoints import Checkpoints, Saved, pack, pack_list, unpack, unpack_list
from .dem.engine import (DEFAULT_TIME_STEP_FRACTION, Box, EngineCheckpoint, EngineFactory,
                         EngineSettings, Frame, Simulation, stable_time_step)
from .geometry import sphere_volume, sphere_volume_below
from .mix import Mix
from .progress import Progress, silent

__all__ = ["PackingSettings", "PackingResult", "PackingError", "pour", "mould_side",
           "packing_arrays", "packing_from_arrays"]


DRAIN_CHECK_TIME = 2.5e-5
"""Simulated time between checks of the drain (s): a few contact periods."""


MAX_PACKING_FRACTION = math.pi / math.sqrt(18.0)
"""The densest packing of equal spheres (Kepler, proved by Hales 2005), 0.7405."""
MAX_TOP_UPS = 5
"""Top-ups of a mould that is not full before the pour is an error."""
CEILING_BATCHES = 50
"""The escape ceiling lies this many batch heights above the fill height."""


class PackingError(RuntimeError):
    """The pour did not settle or could not fill the mould."""


@dataclass(frozen=True)
class PackingSettings:
    """Settings of the pour. Defaults are the project's, with their reasons."""

    n_edge: int = 25
    """Particles along a mould edge; the paper's "about 25 particles at the perimeters"."""
    pour_modulus_factor: float = 1e-3
    """Pour modulus / real modulus. Gravity overlaps stay below 1 % of R at 1e-3 for a
    25-particle bed; the convergence test shows the pressed curve does not depend on it."""
    time_step_fraction: float = DEFAULT_TIME_STEP_FRACTION
    """Time step / Rayleigh time of the smallest particle (docs/model.md §4)."""
    skin_fraction: float = 0.2
    """Verlet skin during the pour, in mean particle diameters (fast-moving particles)."""
    batch_solid_fraction: float = 0.25
    """Solid fraction of one insertion batch; random sequential addition jams near 0.38."""
    batch_height_factor: float = 1.0
    """Height of the insertion region above the bed, in mould sides."""
    expected_packing_fraction: float = 0.58
    """Poured packing fraction used to count the particles to insert (measured 0.574
    for grit 46, n_edge 25, walls included)."""
    overfill: float = 0.06
    """Extra particles inserted beyond that estimate; the excess is removed (T = 6)."""
    settle_energy_ratio: float = 1e-4
    """Settled when kinetic energy < this x potential energy released by the fall.
    The drain that follows takes out the rest: measured at full size (A46K5V, seed
    0), 1e-4 instead of 1e-5 moves the pressed curve by at most 1.4 % and saves 9 s."""
    drain_energy_ratio: float = 1e-5
    """Drained at the real modulus when the kinetic energy stays below this share of
    sum(m g d_p,mean), the work gravity does over one diameter, at two consecutive
    checks (FIRE stops all motion now and then, so one low reading proves little)."""
    check_interval_time: float = 2e-4
    """Simulated time between settling checks (s)."""
    max_pour_time: float = 2.0
    """Simulated time after which a pour that has not settled is an error (s)."""
    drain_stages: int = 2
    """Stages in which the modulus is raised from the pour's to the real one."""
    max_drain_steps: int = 200_000
    """Steps at the real modulus after which a bed still moving is an error."""
    full_quantile: float = 0.1
    """The mould is full when this quantile of column heights reaches the fill height."""
    frames: int = 20
    """Snapshots of the pour kept for the ParaView series."""
    taps: int = 0
    """Taps of the mould after the pour settles, before it is topped up: each lifts
    every particle at sqrt(2 g h) (the mould jerked down; the bed flies h and falls
    back) and the bed settles again. None by default: the paper pours and presses."""
    tap_height_factor: float = 1.0
    """h of a tap, in mean particle diameters (0.34 mm for grit 46)."""

    def __post_init__(self) -> None:
        if not (isinstance(self.n_edge, int) and 3 <= self.n_edge <= 400):
            raise ValueError(f"n_edge {self.n_edge!r}: expected an integer 3-400")
        if not 0 < self.pour_modulus_factor <= 1:
            raise ValueError(f"pour_modulus_factor {self.pour_modulus_factor!r} must lie in (0, 1]")
        if not 0 < self.time_step_fraction <= 0.5:
            raise ValueError(f"time_step_fraction {self.time_step_fraction!r} must lie in (0, 0.5]")
        if not 0 < self.batch_solid_fraction <= 0.35:
            raise ValueError(f"batch_solid_fraction {self.batch_solid_fraction!r} must lie in (0, 0.35]")
        for name in ("skin_fraction", "batch_height_factor", "tap_height_factor",
                     "settle_energy_ratio",
                     "drain_energy_ratio", "check_interval_time", "max_pour_time"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} {v!r} must be positive")
        if not 0 < self.expected_packing_fraction < MAX_PACKING_FRACTION:
            raise ValueError(f"expected_packing_fraction {self.expected_packing_fraction!r} must "
                             f"lie in (0, {MAX_PACKING_FRACTION:.4f}) (spheres pack no denser)")
        if not (math.isfinite(self.overfill) and self.overfill >= 0):
            raise ValueError(f"overfill {self.overfill!r} must be >= 0")
        if not 0 <= self.full_quantile <= 1:
            raise ValueError(f"full_quantile {self.full_quantile!r} must lie in [0, 1]")
        for name, least in (("drain_stages", 1), ("max_drain_steps", 1), ("frames", 0),
                            ("taps", 0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < least:
                raise ValueError(f"{name} {v!r}: expected a whole number >= {least}")


@dataclass(frozen=True)
class PackingResult:
    """A settled, drained bed in its mould, at the real modulus."""

    mix: Mix
    settings: PackingSettings
    side: float  # L (m)
    fill_height: float  # m
    checkpoint: EngineCheckpoint
    inserted: int
    removed: int
    packing_fraction: float  # solid fraction of the bed below its mean top, -
    bed_height: float  # highest particle top (m)
    pour_time: float  # simulated s
    wall_seconds: dict[str, float] = field(default_factory=dict)
    frames: tuple[Frame, ...] = ()
    drain_steps: int = 0  # steps of the drain at the raised moduli
    pour_steps: int = 0  # steps of the pour, settles and top-ups (at the pour's modulus)

    @property
    def count(self) -> int:
        return len(self.checkpoint.ids)


def mould_side(mix: Mix, n_edge: int) -> float:
    """L = n_edge d_p,mean (m)."""
    return n_edge * mix.mean_particle_diameter


@numba.njit(cache=True)
def _rsa(radii, cand, lo, hi, cell, dims):
    """Random sequential addition: place sphere k at the first of its candidates
    (cand[k, t, :] in the unit cube, mapped to [lo, hi]) that overlaps no sphere
    placed before. Returns positions and a flag per sphere."""
    n = radii.shape[0]
    tries = cand.shape[1]
    cap = 16
    ncell = dims[0] * dims[1] * dims[2]
    occ = np.full((ncell, cap), -1, np.int64)
    nocc = np.zeros(ncell, np.int64)
    pos = np.zeros((n, 3))
    ok = np.zeros(n, np.bool_)
    for k in range(n):
        r = radii[k]
        for t in range(tries):
            px = lo[0] + r + cand[k, t, 0] * (hi[0] - lo[0] - 2 * r)
            py = lo[1] + r + cand[k, t, 1] * (hi[1] - lo[1] - 2 * r)
            pz = lo[2] + r + cand[k, t, 2] * (hi[2] - lo[2] - 2 * r)
            ix = min(int((px - lo[0]) / cell), dims[0] - 1)
            iy = min(int((py - lo[1]) / cell), dims[1] - 1)
            iz = min(int((pz - lo[2]) / cell), dims[2] - 1)
            free = True
            for jz in range(max(iz - 1, 0), min(iz + 2, dims[2])):
                for jy in range(max(iy - 1, 0), min(iy + 2, dims[1])):
                    for jx in range(max(ix - 1, 0), min(ix + 2, dims[0])):
                        c = (jz * dims[1] + jy) * dims[0] + jx
                        for q in range(nocc[c]):
                            j = occ[c, q]
                            dx = px - pos[j, 0]
                            dy = py - pos[j, 1]
                            dz = pz - pos[j, 2]
                            rr = r + radii[j]
                            if dx * dx + dy * dy + dz * dz < rr * rr:
                                free = False
                                break
                        if not free:
                            break
                    if not free:
                        break
                if not free:
                    break
            if free:
                c = (iz * dims[1] + iy) * dims[0] + ix
                if nocc[c] < cap:
                    occ[c, nocc[c]] = k
                    nocc[c] += 1
                    pos[k, 0] = px
                    pos[k, 1] = py
                    pos[k, 2] = pz
                    ok[k] = True
                    break
    return pos, ok


def insert_batch(radii: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                 rng: np.random.Generator, tries: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """Random non-overlapping positions of spheres ``radii`` in the box [lo, hi] (m).

    Returns (positions of the placed spheres, mask of the spheres placed).
    """
    cell = 2.0 * float(radii.max())
    dims = np.maximum(((hi - lo) / cell).astype(np.int64), 1)
    cand = rng.random((len(radii), tries, 3))
    pos, ok = _rsa(radii, cand, lo, hi, cell, dims)
    return pos[ok], ok


def _column_heights(x: np.ndarray, r: np.ndarray, side: float, column: float) -> np.ndarray:
    """Highest particle top in each square column of width ``column`` (m)."""
    nc = max(int(side / column), 1)
    ix = np.clip((x[:, 0] / side * nc).astype(int), 0, nc - 1)
    iy = np.clip((x[:, 1] / side * nc).astype(int), 0, nc - 1)
    tops = np.zeros(nc * nc)
    np.maximum.at(tops, ix * nc + iy, x[:, 2] + r)
    return tops


class _Pour:
    """The steps of one pour on one simulation; :func:`pour` runs them in order."""

    def __init__(self, mix: Mix, rng: np.random.Generator, settings: PackingSettings,
                 threads: int, progress: Progress, engine: EngineFactory = Simulation):
        self.mix, self.rng, self.settings, self.progress = mix, rng, settings, progress
        self.side = mould_side(mix, settings.n_edge)
        self.fill_height = self.side
        self.d_p = mix.mean_particle_diameter
        self.rho = mix.particle_density
        self.r_min = 0.5 * mix.grains.d_min * mix.recipe.shell_factor
        self.batch_height = settings.batch_height_factor * self.side
        pour_law = mix.law.with_modulus_factor(settings.pour_modulus_factor)
        self.dt_pour = stable_time_step(self.r_min, self.rho, pour_law,
                                        settings.time_step_fraction)
        box = Box(lx=self.side, ly=self.side,
                  ceiling=self.fill_height + CEILING_BATCHES * self.batch_height)
        self.sim = engine(box, pour_law, self.rho, self.dt_pour,
                          EngineSettings(skin=settings.skin_fraction * self.d_p,
                                         threads=threads,
                                         fire_time_step_fraction=settings.time_step_fraction))
        self.v_mean = mix.mean_particle_volume()
        n_total = int(math.ceil(settings.expected_packing_fraction * (1 + settings.overfill)
                                * self.side ** 2 * self.fill_height / self.v_mean))
        self.radii, self.grain_radii = mix.sample_radii(n_total, rng)
        self.per_batch = max(int(settings.batch_solid_fraction * self.side ** 2
                                 * self.batch_height / self.v_mean), 1)
        self.check_steps = max(int(settings.check_interval_time / self.dt_pour), 1)
        self.frames: list[Frame] = []
        self.initial_pe = 0.0  # potential energy of the particles as inserted (J)
        self.queue = 0  # next particle of radii to insert
        self.steps = 0
        # where the pour stands, so that a checkpoint can say it (see _COUNTERS)
        self.phase = "fill"  # fill (pour, settle, top up), then drain
        self.settling = True  # fill: a settle is under way
        self.top_ups = 0
        self.taps_done = 0
        self.t_end: float | None = None  # simulated time by which the settle must end
        self.drain_stage = 1
        self.stage_begun = False  # drain: the stage's modulus is set
        self.calm = 0  # drain: consecutive calm checks
        self.drained = 0  # drain steps
        self.inserted = self.removed = 0
        self.pour_time = 0.0
        self.wall = {"pour": 0.0, "drain": 0.0}  # wall seconds of the runs before a resume
        self.checkpoints: Checkpoints | None = None
        progress("pour", 0.0, f"{n_total} particles, mould {self.side * 1e3:.3f} mm, "
                 f"dt {self.dt_pour:.3g} s")

    _COUNTERS = ("queue", "initial_pe", "steps", "phase", "settling", "top_ups",
                 "taps_done", "t_end", "drain_stage", "stage_begun", "calm", "drained",
                 "inserted", "removed", "pour_time", "wall")

    def state(self) -> tuple[dict, dict[str, np.ndarray]]:
        """Everything a resumed pour needs: (meta, arrays) for a checkpoint."""
        meta = {name: getattr(self, name) for name in self._COUNTERS}
        meta["rng"] = self.rng.bit_generator.state
        arrays = {"radii": self.radii, "grain_radii": self.grain_radii,
                  **pack(self.sim.checkpoint(exact=True), "engine."),
                  **pack_list(self.frames, "frame.")}
        return meta, arrays

    def resume(self, saved: Saved) -> None:
        """Continue from a checkpoint of this pour (the same mix, settings and threads)."""
        meta, arrays = saved.meta, saved.arrays
        for name in self._COUNTERS:  # a counter newer than the checkpoint: its start
            setattr(self, name, meta.get(name, getattr(self, name)))
        self.rng.bit_generator.state = meta["rng"]
        self.radii, self.grain_radii = arrays["radii"].copy(), arrays["grain_radii"].copy()
        self.frames = unpack_list(Frame, arrays, "frame.")
        if self.phase == "drain" and self.stage_begun:
            self.sim.set_law(*self.drain_law(self.drain_stage))
        self.sim.restore(unpack(EngineCheckpoint, arrays, "engine."), exact=True)
        self.progress(self.phase, 0.0, f"resumed at t = {self.sim.time * 1e3:.2f} ms "
                      f"({self.sim.count} particles)")

    def save_point(self) -> None:
        """Top of a loop: the state is complete here; a checkpoint may be saved."""
        if self.checkpoints is not None and self.sim.count:
            self.checkpoints.maybe("pour", self.state, agree=self.sim.any_rank)

    def bed_top(self) -> float:
        sim = self.sim
        return float(np.max(sim.x[:, 2] + sim.radius)) if sim.count else 0.0

    def insert_next(self) -> None:
        """Insert the next batch at random, non-overlapping places above the highest
        particle. The batches are stacked one per check, without waiting for the last
        one to fall: waiting would add a fall time per batch."""
        q, count = self.queue, min(self.per_batch, len(self.radii) - self.queue)
        z0 = self.bed_top() + 0.5 * self.d_p
        lo = np.array([0.0, 0.0, z0])
        hi = np.array([self.side, self.side, z0 + self.batch_height])
        pos, ok = insert_batch(self.radii[q:q + count], lo, hi, self.rng)
        placed = np.flatnonzero(ok)
        if placed.size == 0:
            raise PackingError("no particle could be inserted: the insertion region is too small")
        # keep the sampled order: the spheres not placed wait for the next batch
        order = np.concatenate([q + placed, q + np.flatnonzero(~ok)])
        self.radii[q:q + count] = self.radii[order]
        self.grain_radii[q:q + count] = self.grain_radii[order]
        m = placed.size
        self.sim.add(pos, self.radii[q:q + m], self.grain_radii[q:q + m])
        self.initial_pe += float(np.sum(self.rho * sphere_volume(self.radii[q:q + m])
                                        * self.sim.settings.gravity * pos[:, 2]))
        self.queue += m

    def settle(self, stage: str) -> None:
        """Insert what is left and run until kinetic energy < ratio x energy released."""
        sim, st = self.sim, self.settings
        if self.t_end is None:
            self.t_end = sim.time + st.max_pour_time
        while True:
            self.save_point()
            if self.queue < len(self.radii):
                self.insert_next()
            sim.run(self.check_steps)
            self.steps += self.check_steps
            released = self.initial_pe - sim.potential_energy()
            ke = sim.kinetic_energy()
            if len(self.frames) < st.frames and self.steps % (self.check_steps * 10) == 0:
                self.frames.append(sim.frame())
            ratio = ke / max(released, 1e-300)
            self.progress(stage, min(self.queue / len(self.radii), 0.999),
                          f"t = {sim.time * 1e3:.1f} ms, {sim.count} particles, KE/PE = {ratio:.2e}")
            if self.queue >= len(self.radii) and released > 0 and ratio < st.settle_energy_ratio:
                self.t_end = None
                return
            if sim.time > self.t_end:
                raise PackingError(
                    f"the pour did not settle within {st.max_pour_time:g} s of simulated time "
                    f"(KE/PE = {ratio:.2e}, limit {st.settle_energy_ratio:.1e}); "
                    "raise max_pour_time")

    def fill(self) -> None:
        """Pour and settle; top up until the mould is full (docs/model.md §4, T = 0 ... 5)."""
        while True:
            if self.settling:
                self.settle("top-up" if self.top_ups else "tap" if self.taps_done
                            else "pour")
                self.settling = False
            if self.taps_done < self.settings.taps:
                self.tap()
                continue
            cols = _column_heights(self.sim.x, self.sim.radius, self.side, self.d_p)
            level = float(np.quantile(cols, self.settings.full_quantile))
            if level >= self.fill_height:
                return
            if self.top_ups >= MAX_TOP_UPS:
                raise PackingError(f"the mould could not be filled in {MAX_TOP_UPS} top-ups")
            missing = int(math.ceil(self.settings.expected_packing_fraction * self.side ** 2
                                    * (self.fill_height - level + self.d_p) / self.v_mean))
            extra_r, extra_g = self.mix.sample_radii(missing, self.rng)
            self.radii = np.concatenate([self.radii, extra_r])
            self.grain_radii = np.concatenate([self.grain_radii, extra_g])
            self.progress("pour", 0.99, f"mould not full (level {level * 1e3:.3f} mm): "
                          f"adding {missing}")
            self.top_ups += 1
            self.settling = True

    def tap(self) -> None:
        """Lift the settled bed at sqrt(2 g h) and let it settle again (the next
        settle): the mould tapped once."""
        h = self.settings.tap_height_factor * self.d_p
        self.sim.lift(math.sqrt(2.0 * self.sim.settings.gravity * h))
        self.taps_done += 1
        self.settling = True
        self.progress("tap", self.taps_done / self.settings.taps,
                      f"tap {self.taps_done} of {self.settings.taps}, {h * 1e3:.3f} mm")

    def trim(self) -> int:
        """Remove the particles sticking out above the fill height (T = 6)."""
        sim = self.sim
        removed = sim.remove(sim.x[:, 2] + sim.radius > self.fill_height)
        self.frames.append(sim.frame())
        return removed

    def drain(self) -> int:
        """Raise the modulus to the real one in stages, each drained by FIRE; returns
        the steps taken. A jump by a smaller ratio releases far less stored energy
        (measured: two stages drain in 20-30 % fewer steps than one)."""
        sim, st = self.sim, self.settings
        sim.quench = True
        energy_scale = float(np.sum(sim.mass * sim.settings.gravity * self.d_p))
        while self.drain_stage <= st.drain_stages:
            k = self.drain_stage
            if not self.stage_begun:
                sim.set_law(*self.drain_law(k))
                self.calm = 0
                self.stage_begun = True
            check = max(int(DRAIN_CHECK_TIME / sim.dt), 1)
            while self.calm < 2:
                self.save_point()
                sim.run(check)
                self.drained += check
                ke = sim.kinetic_energy() / energy_scale
                self.calm = self.calm + 1 if ke < st.drain_energy_ratio else 0
                self.progress("drain", min(self.drained / st.max_drain_steps, 0.999),
                              f"stage {k}/{st.drain_stages}: KE = {ke:.2e} of m g d")
                if self.drained >= st.max_drain_steps:
                    raise PackingError(
                        f"the bed still moves after {self.drained} steps of draining "
                        f"(KE = {ke:.2e} m g d); raise max_drain_steps")
            self.drain_stage += 1
            self.stage_begun = False
        sim.quench = False
        sim.stop()
        self.progress("drain", 1.0, f"drained in {self.drained} steps")
        return self.drained

    def drain_law(self, k: int):
        """The law and time step of drain stage k (1 ... drain_stages)."""
        st = self.settings
        factor = st.pour_modulus_factor ** (1.0 - k / st.drain_stages)
        law_k = self.mix.law.with_modulus_factor(factor) if k < st.drain_stages else self.mix.law
        return law_k, stable_time_step(self.r_min, self.rho, law_k, st.time_step_fraction)

    def packing_fraction(self) -> float:
        """Solid fraction below the rough top: up to the mean column top less one
        diameter (the wall zone included)."""
        sim = self.sim
        level = float(np.mean(_column_heights(sim.x, sim.radius, self.side, self.d_p))) - self.d_p
        solid = float(np.sum(sphere_volume_below(sim.x[:, 2], sim.radius, level)))
        return solid / (self.side ** 2 * level)


def pour(mix: Mix, rng: np.random.Generator, settings: PackingSettings = PackingSettings(),
         threads: int = 1, progress: Progress = silent,
         engine: EngineFactory = Simulation, checkpoints: Checkpoints | None = None,
         resume: Saved | None = None) -> PackingResult:
    """Pour, settle, fill, trim and drain a bed of ``mix`` in its mould; ``engine``
    makes the simulation (the embedded engine, or LAMMPS: dem.backends).

    With ``checkpoints`` the pour saves its state now and then (stage "pour");
    ``resume``, such a saved state, continues it as if it had never stopped."""
    t0 = time.perf_counter()
    job = _Pour(mix, rng, settings, threads, progress, engine)
    if resume is not None:
        job.resume(resume)
    job.checkpoints = checkpoints
    if job.phase == "fill":
        job.fill()
        job.inserted = job.sim.count
        job.removed = job.trim()
        job.pour_time = job.sim.time
        job.phase = "drain"
        job.wall["pour"] += time.perf_counter() - t0
    t1 = time.perf_counter()
    job.drain()
    job.wall["drain"] += time.perf_counter() - t1
    sim = job.sim
    return PackingResult(
        mix=mix, settings=settings, side=job.side, fill_height=job.fill_height,
        checkpoint=sim.checkpoint(), inserted=job.inserted, removed=job.removed,
        packing_fraction=job.packing_fraction(),
        bed_height=float(np.max(sim.x[:, 2] + sim.radius)), pour_time=job.pour_time,
        wall_seconds=dict(job.wall), frames=tuple(job.frames), drain_steps=job.drained,
        pour_steps=job.steps)


def packing_arrays(bed: PackingResult) -> tuple[dict, dict[str, np.ndarray]]:
    """A finished bed as (meta, arrays) for a checkpoint of the stage after it."""
    meta = {"side": bed.side, "fill_height": bed.fill_height, "inserted": bed.inserted,
            "removed": bed.removed, "packing_fraction": bed.packing_fraction,
            "bed_height": bed.bed_height, "pour_time": bed.pour_time,
            "wall_seconds": bed.wall_seconds, "drain_steps": bed.drain_steps,
            "pour_steps": bed.pour_steps}
    return meta, {**pack(bed.checkpoint, "bed."), **pack_list(bed.frames, "bed_frame.")}


def packing_from_arrays(mix: Mix, settings: PackingSettings, meta: dict,
                        arrays: dict[str, np.ndarray]) -> PackingResult:
    """The bed :func:`packing_arrays` saved."""
    return PackingResult(
        mix=mix, settings=settings, side=meta["side"], fill_height=meta["fill_height"],
        checkpoint=unpack(EngineCheckpoint, arrays, "bed."), inserted=meta["inserted"],
        removed=meta["removed"], packing_fraction=meta["packing_fraction"],
        bed_height=meta["bed_height"], pour_time=meta["pour_time"],
        wall_seconds=dict(meta["wall_seconds"]),
        frames=tuple(unpack_list(Frame, arrays, "bed_frame.")),
        drain_steps=int(meta.get("drain_steps", 0)), pour_steps=int(meta.get("pour_steps", 0)))
