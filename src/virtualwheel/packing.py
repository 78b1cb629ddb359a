"""Mould, mixing and packing (MODEL.md §4, the paper's Figure 6).

The mould is a box of inner side L = n_edge d_p,mean and fill height L. Particles
are inserted at random, non-overlapping positions in batches above the bed, fall
under gravity and settle (kinetic energy below a fraction of the potential energy
released); the mould is topped up if it is not full; the particles that stick out
above the fill height are removed. The pour runs at a reduced modulus (larger
time step); the real modulus is then restored and the stored energy drained by
velocity quenching, so that what follows starts from rest at the real stiffness.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numba
import numpy as np

from .dem.engine import (DEFAULT_TIME_STEP_FRACTION, Box, EngineCheckpoint, EngineSettings,
                         Frame, Simulation, stable_time_step)
from .geometry import sphere_volume_below
from .mix import Mix
from .progress import Progress, silent

__all__ = ["PackingSettings", "PackingResult", "PackingError", "pour", "mould_side"]


DRAIN_CHECK_TIME = 2.5e-5
"""Simulated time between checks of the drain (s): a few contact periods."""


SETTLED_SPEED_FRACTION = 0.05
"""A particle counts as part of the settled bed below this fraction of sqrt(g d)."""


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
    """Time step / Rayleigh time of the smallest particle (MODEL.md §4)."""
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
    settle_energy_ratio: float = 1e-5
    """Settled when kinetic energy < this x potential energy released by the fall."""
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

    def __post_init__(self) -> None:
        if not (isinstance(self.n_edge, int) and 3 <= self.n_edge <= 400):
            raise ValueError(f"n_edge {self.n_edge!r}: expected an integer 3-400")
        if not 0 < self.pour_modulus_factor <= 1:
            raise ValueError(f"pour_modulus_factor {self.pour_modulus_factor!r} must lie in (0, 1]")
        if not 0 < self.time_step_fraction <= 0.5:
            raise ValueError(f"time_step_fraction {self.time_step_fraction!r} must lie in (0, 0.5]")
        if not 0 < self.batch_solid_fraction <= 0.35:
            raise ValueError(f"batch_solid_fraction {self.batch_solid_fraction!r} must lie in (0, 0.35]")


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


def pour(mix: Mix, rng: np.random.Generator, settings: PackingSettings = PackingSettings(),
         threads: int = 1, progress: Progress = silent) -> PackingResult:
    """Pour, settle, fill, trim and drain a bed of ``mix`` in its mould."""
    t_wall = time.perf_counter()
    side = mould_side(mix, settings.n_edge)
    d_p = mix.mean_particle_diameter
    fill_height = side
    real_law = mix.law
    pour_law = real_law.with_modulus_factor(settings.pour_modulus_factor)
    rho = mix.particle_density
    r_min = 0.5 * mix.grains.d_min * mix.recipe.shell_factor
    r_max = 0.5 * mix.grains.d_max * mix.recipe.shell_factor
    dt_pour = stable_time_step(r_min, rho, pour_law, settings.time_step_fraction)
    batch_height = settings.batch_height_factor * side
    box = Box(lx=side, ly=side, ceiling=fill_height + 50 * batch_height)
    sim = Simulation(box, pour_law, rho, dt_pour,
                     EngineSettings(skin=settings.skin_fraction * d_p, threads=threads))
    v_mean = mix.mean_particle_volume()
    n_total = int(math.ceil(settings.expected_packing_fraction * (1 + settings.overfill)
                            * side * side * fill_height / v_mean))
    radii, grain_radii = mix.sample_radii(n_total, rng)
    per_batch = max(int(settings.batch_solid_fraction * side * side * batch_height / v_mean), 1)
    check_steps = max(int(settings.check_interval_time / dt_pour), 1)
    frames: list[Frame] = []
    released = 0.0  # potential energy released so far (J)
    initial_pe = 0.0
    queue = 0  # next particle of radii to insert
    steps = 0
    progress("pour", 0.0, f"{n_total} particles, mould {side * 1e3:.3f} mm, dt {dt_pour:.3g} s")

    def bed_top() -> float:
        return float(np.max(sim.x[:, 2] + sim.radius)) if sim.count else 0.0

    last_batch_first_id = 0

    def insert_next(count: int) -> None:
        nonlocal queue, initial_pe, last_batch_first_id
        z0 = bed_top() + 0.5 * d_p
        lo = np.array([0.0, 0.0, z0])
        hi = np.array([side, side, z0 + batch_height])
        rad = radii[queue:queue + count]
        pos, ok = insert_batch(rad, lo, hi, rng)
        placed = np.flatnonzero(ok)
        if placed.size == 0:
            raise PackingError("no particle could be inserted: the insertion region is too small")
        # keep the sampled order: the spheres not placed wait for the next batch
        order = np.concatenate([queue + placed, queue + np.flatnonzero(~ok)])
        radii[queue:queue + count] = radii[order]
        grain_radii[queue:queue + count] = grain_radii[order]
        m = placed.size
        last_batch_first_id = int(sim.add(pos, radii[queue:queue + m],
                                          grain_radii[queue:queue + m])[0])
        initial_pe += float(np.sum(rho * 4.0 / 3.0 * np.pi * radii[queue:queue + m] ** 3
                                   * sim.settings.gravity * pos[:, 2]))
        queue += m

    def settle(limit_time: float, stage: str) -> None:
        nonlocal steps, released
        t_end = sim.time + limit_time
        while True:
            if queue < len(radii) and (sim.count == 0 or bed_top_falling_room()):
                insert_next(min(per_batch, len(radii) - queue))
            sim.run(check_steps)
            steps += check_steps
            released = initial_pe - sim.potential_energy()
            ke = sim.kinetic_energy()
            if len(frames) < settings.frames and steps % (check_steps * 10) == 0:
                frames.append(sim.frame())
            done_frac = queue / len(radii)
            progress(stage, min(done_frac, 0.999),
                     f"t = {sim.time * 1e3:.1f} ms, {sim.count} particles, "
                     f"KE/PE = {ke / max(released, 1e-300):.2e}")
            if queue >= len(radii) and released > 0 and ke < settings.settle_energy_ratio * released:
                return
            if sim.time > t_end:
                raise PackingError(
                    f"the pour did not settle within {limit_time:g} s of simulated time "
                    f"(KE/PE = {ke / max(released, 1e-300):.2e}, limit "
                    f"{settings.settle_energy_ratio:.1e}); raise max_pour_time")

    def bed_top_falling_room() -> bool:
        # insert the next batch once the last one has fallen half a batch height
        # above the settled bed (particles carry their ids through re-sorting)
        last = sim.x[sim.ids >= last_batch_first_id, 2]
        return float(last.max()) < bed_top_of_settled() + 0.5 * batch_height

    def bed_top_of_settled() -> float:
        v_slow = SETTLED_SPEED_FRACTION * math.sqrt(sim.settings.gravity * d_p)
        slow = np.einsum("ij,ij->i", sim.v, sim.v) < v_slow ** 2
        if not np.any(slow):
            return 0.0
        return float(np.max(sim.x[slow, 2] + sim.radius[slow]))

    settle(settings.max_pour_time, "pour")
    # top up until the mould is full
    for _ in range(5):
        cols = _column_heights(sim.x, sim.radius, side, d_p)
        level = float(np.quantile(cols, settings.full_quantile))
        if level >= fill_height:
            break
        missing = int(math.ceil(settings.expected_packing_fraction * side * side
                                * (fill_height - level + d_p) / v_mean))
        extra_r, extra_g = mix.sample_radii(missing, rng)
        radii = np.concatenate([radii, extra_r])
        grain_radii = np.concatenate([grain_radii, extra_g])
        progress("pour", 0.99, f"mould not full (level {level * 1e3:.3f} mm): adding {missing}")
        settle(settings.max_pour_time, "top-up")
    else:
        raise PackingError("the mould could not be filled in 5 top-ups")
    inserted = sim.count
    removed = sim.remove(sim.x[:, 2] + sim.radius > fill_height)
    frames.append(sim.frame())
    pour_time = sim.time
    t_pour = time.perf_counter() - t_wall

    # restore the real modulus and drain the stored energy
    t0 = time.perf_counter()
    sim.quench = True
    energy_scale = float(np.sum(sim.mass * sim.settings.gravity * d_p))
    drained_steps = 0
    # the modulus goes up in equal ratios, each stage drained: a jump releases far
    # less energy than one jump to the real modulus (measured: 2 stages drain in
    # ~30 % fewer steps than 1)
    stages = settings.drain_stages
    for k in range(1, stages + 1):
        factor = settings.pour_modulus_factor ** (1.0 - k / stages)
        law_k = real_law.with_modulus_factor(factor) if k < stages else real_law
        dt_k = stable_time_step(r_min, rho, law_k, settings.time_step_fraction)
        sim.set_law(law_k, dt_k)
        drain_check = max(int(DRAIN_CHECK_TIME / dt_k), 1)
        calm = 0
        while calm < 2:
            sim.run(drain_check)
            drained_steps += drain_check
            ke = sim.kinetic_energy() / energy_scale
            calm = calm + 1 if ke < settings.drain_energy_ratio else 0
            progress("drain", min(drained_steps / settings.max_drain_steps, 0.999),
                     f"stage {k}/{stages}: KE = {ke:.2e} of m g d")
            if drained_steps >= settings.max_drain_steps:
                raise PackingError(
                    f"the bed still moves after {drained_steps} steps of draining "
                    f"(KE = {ke:.2e} m g d); raise max_drain_steps")
    sim.quench = False
    sim.v[:] = 0.0
    sim.w[:] = 0.0
    t_drain = time.perf_counter() - t0
    progress("drain", 1.0, f"drained in {drained_steps} steps")
    tops = sim.x[:, 2] + sim.radius
    # solid fraction below the rough top: up to the mean column top less one diameter
    level = float(np.mean(_column_heights(sim.x, sim.radius, side, d_p))) - d_p
    solid = float(np.sum(sphere_volume_below(sim.x[:, 2], sim.radius, level)))
    phi = solid / (side * side * level)
    return PackingResult(
        mix=mix, settings=settings, side=side, fill_height=fill_height,
        checkpoint=sim.checkpoint(), inserted=inserted, removed=removed,
        packing_fraction=phi, bed_height=float(tops.max()), pour_time=pour_time,
        wall_seconds={"pour": t_pour, "drain": t_drain},
        frames=tuple(frames))
