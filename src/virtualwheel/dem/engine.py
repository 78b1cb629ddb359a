"""The embedded particle engine: checked Python in front of the compiled kernels.

A :class:`Simulation` owns the mutable work arrays of one DEM run (spheres in a
box mould with a floor, four side walls and an optional moving plate) and
advances them with :meth:`Simulation.run`. What leaves it is frozen:
:meth:`Simulation.state` returns a :class:`ParticleState` copy, :meth:`run` a
:class:`RunStats`. Units are SI; positions are (N, 3) m with z up, the floor at
z = 0 and the side walls at x = 0, Lx and y = 0, Ly.

Particles keep their identity through insertion, removal and the spatial
re-sorting the engine does for memory locality: ``ids`` follows every particle.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .._kernel_cache import ensure_current_kernel_caches
from . import kernels as K
from .contact import ContactLaw, damping_step_factor, effective_moduli
from .errors import NonFiniteStateError, ParticleEscapedError, UnsafeTimeStepError
from .hugepages import pooled
from .types import (DEFAULT_FIRE_TIME_STEP_FRACTION, DEFAULT_TIME_STEP_FRACTION,
                    MAX_NEIGHBOURS_LIMIT, MAX_TIME_STEP_FRACTION, N_WALLS, SIDE_WALLS,
                    WALL_FLOOR, WALL_PLATE, Box, EngineCheckpoint, EngineFactory,
                    EngineSettings, Frame, ParticleState, RunStats, SimulationMeasures,
                    stable_time_step)
from .types import check_thread_range
from .neighbours import (build_half_list, cell_order, pair_rows, take_rows, touching_pairs,
                         transfer_history)

__all__ = ["Box", "Frame", "EngineCheckpoint", "EngineFactory", "EngineSettings",
           "ParticleState", "RunStats", "Simulation", "SimulationMeasures", "stable_time_step",
           "check_thread_count", "WALL_FLOOR", "WALL_PLATE", "SIDE_WALLS", "N_WALLS",
           "DEFAULT_TIME_STEP_FRACTION", "DEFAULT_FIRE_TIME_STEP_FRACTION",
           "MAX_NEIGHBOURS_LIMIT", "MAX_TIME_STEP_FRACTION"]
"""The embedded engine's Simulation, and the shared types of :mod:`.types` again (the
names it has always exported)."""

assert K.N_WALLS == N_WALLS  # the kernels' wall arrays and the shared types agree

PLATE_SLACK_SKINS = 2.0
"""How far (in Verlet skins) the plate may move between list rebuilds before it asks
for one itself: the force loop looks for wall contacts only among particles chosen
at the rebuild, and those for the plate lie within that much more of it. The press
moves the plate ~0.2 skins between the rebuilds that the particles ask for, so it
never asks; a fast approach asks about every 2 skins (a sort and rebuild of the
~16 800-particle benchmark bed takes ~6 ms on 1 thread in a quiet minute, 9-9.5 ms
in a busy one: benchmarks/HISTORY.md)."""
FIRE_STIFFNESS_LIMIT = 0.5
"""FIRE's step also keeps omega_max dt below this, omega_max = max_i sqrt(sum k_n / m_i)
over the Hertz tangent stiffnesses k_n = 2 E* sqrt(R* delta) of particle i's contacts
at the start of each run. The global power alone does not see a few stiff contacts go
unstable: a pressed bed (6.2 N/mm², omega_max dt = 0.57 at 0.2 T_R) relaxed with FIRE
up to 0.5 T_R gave way (plate 5.4 -> 0.2 N/mm²). The press itself runs converged at
omega_max dt = 0.57 and gives way near 0.75-0.8 (0.3 T_R above 2 N/mm²); 0.5 keeps a
margin of 1.5 in omega (a factor 5 in overlap). benchmarks/HISTORY.md, "FIRE's time
step"."""


def wall_candidates(near: list[np.ndarray], chunks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The kernels' wall candidates from one mask per wall (kernels.py's order):
    chunk c's candidates for wall w are ``candidates[starts[c * N_WALLS + w]:
    starts[c * N_WALLS + w + 1]]``, in particle order. Returns (candidates, starts),
    unsigned."""
    parts = [lo + np.flatnonzero(mask[lo:hi])
             for lo, hi in zip(chunks[:-1], chunks[1:]) for mask in near]
    starts = np.concatenate([[0], np.cumsum([len(p) for p in parts])])
    return np.concatenate(parts).astype(np.uint64), starts.astype(np.uint64)


def check_thread_count(threads: int) -> None:
    """A ValueError unless ``threads`` is a thread count the embedded engine can run
    here: 1-256, and no more than numba's thread pool on this machine."""
    check_thread_range(threads)
    if threads > numba.config.NUMBA_NUM_THREADS:
        raise ValueError(f"threads {threads}: this machine allows at most "
                         f"{numba.config.NUMBA_NUM_THREADS}")


class Simulation(SimulationMeasures):
    """One DEM run: particles of one density in a box mould."""

    def __init__(self, box: Box, law: ContactLaw, density: float, dt: float,
                 settings: EngineSettings):
        if not (math.isfinite(density) and density > 0):
            raise ValueError(f"density {density!r} kg/m³ must be positive")
        check_thread_count(settings.threads)
        ensure_current_kernel_caches()  # before a kernel of this process loads its cache
        self.box = box
        self.settings = settings
        self.density = float(density)
        self.time = 0.0
        self.plate_height: float | None = None
        self.plate_velocity = 0.0
        self.quench = False
        """True: relax with FIRE (velocities mixed towards the forces, stopped when the
        power turns negative) instead of plain dynamics; used to drain a bed."""
        self._law = law
        self._dt = float(dt)
        self._next_id = 0
        self.rebuild_count = 0
        n = 0
        self.ids = np.zeros(n, np.int64)
        self.x = np.zeros((n, 3))
        self.v = np.zeros((n, 3))
        self.w = np.zeros((n, 3))
        self.force = np.zeros((n, 3))
        self.torque = np.zeros((n, 3))
        self.radius = np.zeros(n)
        self.core_radius = np.zeros(n)
        self.wall_shear = np.zeros((n, K.N_WALLS, 3))
        self.wall_roll = np.zeros((n, K.N_WALLS, 3))
        self._nbr_start = np.zeros(1, np.int64)
        self._nbr = np.zeros(0, np.int64)
        self._pairs = (self._nbr_start.view(np.uint64), np.zeros(0, np.uint64),
                       self._nbr.view(np.uint64))
        self._shear = np.zeros((0, 3))
        self._roll = np.zeros((0, 3))
        self._touched = np.zeros(0, np.uint8)
        self._x_ref = np.zeros((0, 3))
        self._forces_valid = False
        self._prm = np.zeros(K.N_PARAMS)
        self._set_params()

    # ------------------------------------------------------------------ settings
    def set_law(self, law: ContactLaw, dt: float) -> None:
        """Change the contact law (e.g. restore the real modulus) and the time step."""
        self._law = law
        self._dt = float(dt)
        self._set_params()
        self._forces_valid = False

    def stable_time_step(self, fraction: float = DEFAULT_TIME_STEP_FRACTION) -> float:
        """``fraction`` of the Rayleigh time of the smallest particle (s)."""
        return stable_time_step(float(self.radius.min()), self.density, self._law, fraction)

    def set_plate(self, height: float | None, velocity: float = 0.0) -> None:
        """Put the plate at ``height`` (m) moving at ``velocity`` (m/s, < 0 down), or remove it."""
        self.plate_height = None if height is None else float(height)
        self.plate_velocity = float(velocity)
        # the force loop reads a wall's history only within R + skin of it: a plate
        # put (or taken) away leaves none behind for particles beyond that
        far = np.ones(self.count, bool) if height is None else \
            self.plate_height - self.x[:, 2] >= self.radius + self.settings.skin
        self.wall_shear[far, 1] = 0.0
        self.wall_roll[far, 1] = 0.0
        self._set_params()
        if hasattr(self, "_chunks"):  # else the first list chooses them
            self._choose_wall_candidates()
        self._forces_valid = False

    def set_plate_velocity(self, velocity: float) -> None:
        """Change the plate's velocity (m/s, < 0 down); forces stay valid."""
        if self.plate_height is None:
            raise ValueError("there is no plate")
        self.plate_velocity = float(velocity)
        self._prm[K.P_PLATE_V] = self.plate_velocity

    def _set_params(self) -> None:
        law = self._law
        e_star, g_star = effective_moduli(law.particle, law.particle)
        e_star_w, g_star_w = effective_moduli(law.particle, law.wall)
        p = self._prm
        p[K.P_DT] = self._dt
        p[K.P_ESTAR] = e_star
        p[K.P_GSTAR] = g_star
        p[K.P_ALPHA] = law.alpha
        p[K.P_MU] = law.friction
        self._set_late_law_params()
        p[K.P_ESTAR_W] = e_star_w
        p[K.P_GSTAR_W] = g_star_w
        p[K.P_MU_W] = law.wall_friction
        p[K.P_GZ] = -self.settings.gravity
        p[K.P_LX] = self.box.lx
        p[K.P_LY] = self.box.ly
        p[K.P_PLATE_ON] = 0.0 if self.plate_height is None else 1.0
        p[K.P_PLATE_Z] = 0.0 if self.plate_height is None else self.plate_height
        p[K.P_PLATE_V] = self.plate_velocity
        p[K.P_SIDES_ON] = 1.0 if self.box.side_walls else 0.0
        p[K.P_HALF_SKIN] = 0.5 * self.settings.skin
        # P_QUENCH is left to run(), which starts FIRE afresh when it turns on

    def _set_late_law_params(self) -> None:
        """The law's slots that older checkpoints lack or hold otherwise (the box's
        ceiling in the cohesion's; no rolling friction's or sliding rule's): set from
        the law here and again after an exact restore."""
        law, p = self._law, self._prm
        p[K.P_PULL] = 4.0 * math.pi * law.cohesion
        p[K.P_MU_ROLL] = law.rolling_friction
        p[K.P_SLIDE_ELASTIC] = 1.0 if law.sliding_rule == "liggghts" else 0.0

    # ------------------------------------------------------------------ particles
    @property
    def count(self) -> int:
        return len(self.ids)

    def add(self, positions: np.ndarray, radii: np.ndarray, core_radii: np.ndarray,
            velocities: np.ndarray | None = None) -> np.ndarray:
        """Add particles at rest (or with ``velocities``); returns their ids."""
        positions = np.asarray(positions, dtype=float).reshape(-1, 3)
        m = len(positions)
        radii = np.asarray(radii, dtype=float).reshape(m)
        core_radii = np.asarray(core_radii, dtype=float).reshape(m)
        if not (np.all(np.isfinite(positions)) and np.all(radii > 0)
                and np.all((core_radii > 0) & (core_radii <= radii))):
            raise ValueError("particles need finite positions, positive radii and "
                             "0 < core radius <= radius")
        vel = np.zeros((m, 3)) if velocities is None else np.asarray(velocities, float).reshape(m, 3)
        new_ids = np.arange(self._next_id, self._next_id + m, dtype=np.int64)
        self._next_id += m
        old_n = self.count
        self.ids = np.concatenate([self.ids, new_ids])
        self.x = np.concatenate([self.x, positions])
        self.v = np.concatenate([self.v, vel])
        self.w = np.concatenate([self.w, np.zeros((m, 3))])
        self.force = np.concatenate([self.force, np.zeros((m, 3))])
        self.torque = np.concatenate([self.torque, np.zeros((m, 3))])
        self.radius = np.concatenate([self.radius, radii])
        self.core_radius = np.concatenate([self.core_radius, core_radii])
        self.wall_shear = np.concatenate([self.wall_shear, np.zeros((m, K.N_WALLS, 3))])
        self.wall_roll = np.concatenate([self.wall_roll, np.zeros((m, K.N_WALLS, 3))])
        old_of_new = np.concatenate([np.arange(old_n), -np.ones(m, np.int64)])
        self._rebuild(old_of_new)
        self._forces_valid = False
        return new_ids

    def remove(self, mask: np.ndarray) -> int:
        """Remove the particles where ``mask`` is true; returns how many."""
        mask = np.asarray(mask, dtype=bool)
        if mask.shape != (self.count,):
            raise ValueError(f"mask of shape {mask.shape} for {self.count} particles")
        keep = ~mask
        old_of_new = np.flatnonzero(keep)
        self._permute(old_of_new)
        self._forces_valid = False
        return int(mask.sum())

    def stop(self) -> None:
        """Set every velocity and angular velocity to zero."""
        self.v[:] = 0.0
        self.w[:] = 0.0

    def lift(self, speed: float) -> None:
        """Add ``speed`` (m/s) to every particle's vertical velocity: the mould jerked
        down at that speed, seen from the mould (a tap)."""
        self.v[:, 2] += speed
        self._forces_valid = False  # the damping forces follow the velocities

    def _permute(self, old_of_new: np.ndarray) -> None:
        names = ("ids", "x", "v", "w", "force", "torque", "radius", "core_radius",
                 "wall_shear", "wall_roll")
        old = [getattr(self, name) for name in names]
        new = pooled([((len(old_of_new),) + a.shape[1:], a.dtype) for a in old])
        for name, a, out in zip(names, old, new):
            setattr(self, name, take_rows(a, old_of_new, out))
        self._rebuild(old_of_new)

    def _rebuild(self, old_of_new: np.ndarray | None = None) -> None:
        """New neighbour list at the current positions, histories carried over."""
        n = self.count
        start, nbr = build_half_list(self.x, self.radius, self.settings.skin,
                                     self.settings.max_neighbours)
        if old_of_new is None:
            old_of_new = np.arange(n)
        shear = transfer_history(self._nbr_start, self._nbr, self._shear, start, nbr,
                                 old_of_new)
        roll = transfer_history(self._nbr_start, self._nbr, self._roll, start, nbr,
                                old_of_new, odd=False) if self._law.rolling_friction > 0.0 \
            else np.zeros_like(shear)
        # a pair may have touched where it has a history (a touching pair with none
        # needs no clearing when it parts; the force loop sets the flags again)
        touched = np.empty(len(nbr), np.uint8)
        K.has_history(shear, roll, touched)
        self._install_list(start, nbr, shear, roll, touched, self.x)
        self.rebuild_count += 1

    def _install_list(self, start: np.ndarray, nbr: np.ndarray, shear: np.ndarray,
                      roll: np.ndarray, touched: np.ndarray, x_ref: np.ndarray) -> None:
        """Make ``start, nbr`` (histories ``shear`` and ``roll``, flags ``touched``,
        built at the positions ``x_ref``) the neighbour list, with the chunks and
        buffers it needs. The arrays are copied, with the masses beside them, into one
        block (hugepages.py)."""
        n = self.count
        given = (start, nbr, pair_rows(start), shear, roll, touched, x_ref)
        *arrays, mass, inv_mass, inv_inertia = pooled(
            [(a.shape, a.dtype) for a in given] + [((n,), np.float64)] * 3)
        for a, out in zip(given, arrays):
            out[...] = a
        start, nbr, nbr_i, shear, roll, touched, x_ref = arrays
        mass[:] = self.mass
        np.divide(1.0, mass, out=inv_mass)
        np.divide(1.0, 0.4 * mass * self.radius ** 2, out=inv_inertia)
        self._mass, self._inv_mass, self._inv_inertia = mass, inv_mass, inv_inertia
        self._nbr_start, self._nbr, self._touched = start, nbr, touched
        self._shear, self._roll = shear, roll
        # the kernels' view of the list: (start, each pair's i, its j), unsigned (see
        # kernels.py)
        self._pairs = (start.view(np.uint64), nbr_i.view(np.uint64), nbr.view(np.uint64))
        self._x_ref = x_ref
        c = self.settings.threads
        # balance chunks by work: listed pairs plus a share for integration and walls
        cum = start + 2.0 * np.arange(n + 1)  # the cumulated work, row by row
        targets = cum[-1] * np.arange(1, c) / c
        inner = np.searchsorted(cum, targets)
        self._chunks = np.concatenate([[0], np.clip(inner, 0, n), [n]]).astype(np.int64)
        # room for the reactions each chunk defers to later chunks: two a pair, its
        # force and torque and its rolling torque (kept whether or not the law has
        # rolling resistance, which set_law may turn on)
        room = 2 * max(int(np.count_nonzero(nbr[start[lo]:start[hi]] >= hi))
                       for lo, hi in zip(self._chunks[:-1], self._chunks[1:]))
        if getattr(self, "_defer_j", None) is None or self._defer_j.shape[1] < room \
                or self._defer_j.shape[0] != c:
            self._defer_j = np.zeros((c, room + 16), np.uint64)
            self._defer_f = np.zeros((c, room + 16, 6))
            self._defer_n = np.zeros(c, np.int64)
            self._wall_force = np.zeros((c, K.N_WALLS, 3))
            self._flags = np.zeros((c, 2), np.int64)
            self._power = np.zeros((c, 5))
        self._choose_wall_candidates()
        if getattr(self, "_blk", None) is None or self._blk.shape[0] != c:
            self._blk_k = np.zeros((c, 3 * K.STRIDE), np.uint64)  # pair k, its i, its j
            self._blk = np.zeros((c, K.BLOCK_FIELDS * K.STRIDE))

    def _choose_wall_candidates(self, plate: float | None = None) -> None:
        """The particles the force loop looks at for contacts with each wall: those
        that can come within R + skin of it (where it reads a wall) before the list is
        rebuilt. Until then a particle stays within skin / 2 of ``x_ref``, so one
        farther than R + 3/2 skin from a wall is never looked at for it; the plate
        may move by ``PLATE_SLACK_SKINS`` skins more before the kernels ask for a
        rebuild. ``plate``: the plate's height to choose them for (default: where it
        is now, within a run too; a resumed run passes the one it had chosen for)."""
        skin = self.settings.skin
        xr = self._x_ref
        reach = self.radius + 1.5 * skin
        slack = PLATE_SLACK_SKINS * skin
        if plate is None:
            plate = float(self._prm[K.P_PLATE_Z])
        none = np.zeros(self.count, bool)
        sides = self.box.side_walls
        plate_on = self._prm[K.P_PLATE_ON] != 0.0
        # in the kernels' order of the walls (kernels.py)
        near = [xr[:, 2] < reach,
                plate - xr[:, 2] < reach + slack if plate_on else none,
                xr[:, 0] < reach if sides else none,
                self.box.lx - xr[:, 0] < reach if sides else none,
                xr[:, 1] < reach if sides else none,
                self.box.ly - xr[:, 1] < reach if sides else none]
        self._near = wall_candidates(near, self._chunks)
        self._prm[K.P_PLATE_REF] = plate
        self._prm[K.P_PLATE_SLACK] = slack

    def _sort_spatially(self) -> None:
        """Particles sorted by cell, then a new list. Done at every rebuild and at a
        restore (not an exact one): a pair's partners then lie close in memory.
        Against a list built on the order a bed was restored in, measured side by
        side: x1.16 on 1 thread, x1.20 on 2 (benchmarks/HISTORY.md, "Engine
        throughput"). The sort itself (cell order and permutation) takes ~1 ms of the
        ~6 ms sort and rebuild of the ~16 800-particle benchmark bed on 1 thread, and
        on sorted particles the list build scans only half the cells. Sorting every
        time, not every so many rebuilds, also keeps an exactly restored run bit for
        bit on the course it would have taken."""
        order = cell_order(self.x, self.radius, self.settings.skin)
        self._permute(order)

    # ------------------------------------------------------------------ running
    def run(self, nsteps: int) -> RunStats:
        """Advance ``nsteps`` time steps; the plate moves at its velocity."""
        if nsteps < 0:
            raise ValueError(f"cannot run {nsteps} steps")
        if self.count == 0:
            self.time += nsteps * self._dt
            return RunStats(nsteps, 0.0, 0.0, 0.0, 0)
        self._check_time_step()
        self._check_particles(self.time)  # added or restored ones too
        numba.set_num_threads(self.settings.threads)
        if self.quench:
            if self._prm[K.P_QUENCH] == 0.0:  # a relaxation begins at the run's time step
                self._prm[K.P_FIRE_ALPHA] = K.FIRE_ALPHA_START
                self._prm[K.P_FIRE_POSITIVE] = 0.0
                self._prm[K.P_DT] = self._dt
            self._prm[K.P_FIRE_DT_MIN] = self._dt
            longest = self.stable_time_step(self.settings.fire_time_step_fraction)
            if longest > self._dt:  # the stiffness bound can only shorten it
                omega = self.highest_contact_frequency()
                if omega > 0.0:
                    # the damping's bound too (contact.damping_step_factor): a low
                    # restitution's contacts give way sooner
                    longest = min(longest, FIRE_STIFFNESS_LIMIT
                                  * damping_step_factor(self._law.restitution) / omega)
            self._prm[K.P_FIRE_DT_MAX] = max(self._dt, longest)
            self._prm[K.P_DT] = min(self._prm[K.P_DT], self._prm[K.P_FIRE_DT_MAX])
        else:
            self._prm[K.P_DT] = self._dt
        self._prm[K.P_QUENCH] = 1.0 if self.quench else 0.0
        if self.plate_height is not None:
            self._prm[K.P_PLATE_Z] = self.plate_height
        if not self._forces_valid:
            self._compute_forces()
        stats = np.zeros(K.N_STATS)
        remaining = nsteps
        resume = False
        rebuilds = 0
        while remaining > 0:
            roll, wall_roll = self._rolling_histories()  # (a rebuild makes new ones)
            status, done = K.run_steps(
                remaining, resume, self.x, self.v, self.w, self.force, self.torque,
                self.radius, self._mass, self._inv_mass, self._inv_inertia, self._x_ref,
                *self._pairs, self._shear, roll, self._touched, self.wall_shear, wall_roll,
                *self._near, self._chunks, self._defer_j, self._defer_f, self._defer_n,
                self._blk_k, self._blk, self._wall_force, self._flags, self._power,
                self._prm, stats)
            if status == K.NEED_REBUILD:
                remaining -= done
                rebuilds += 1
                self._check_particles(self.time + float(stats[K.S_TIME]))
                self._sort_spatially()
                resume = True
                continue
            if status == K.NON_FINITE:
                self._sync_plate()
                raise self._non_finite(int(stats[K.S_BAD]))
            remaining -= done
            resume = False
        self._check_particles(self.time + float(stats[K.S_TIME]))
        self._sync_plate()
        # FIRE's steps vary; the dynamics keep nsteps * dt (bitwise as before)
        self.time += float(stats[K.S_TIME]) if self.quench else nsteps * self._dt
        steps = max(int(stats[K.S_STEPS]), 1)
        return RunStats(
            steps=int(stats[K.S_STEPS]),
            plate_force=float(stats[K.S_PLATE_FZ]) / steps,
            floor_force=-float(stats[K.S_FLOOR_FZ]) / steps,
            side_wall_vertical_force=-float(stats[K.S_SIDES_FZ]) / steps,
            rebuilds=rebuilds,
        )

    def _check_particles(self, time: float) -> None:
        """Raise if a particle has left the box or gone non-finite. The kernels ask
        for a list rebuild whenever a particle has moved more than skin / 2 (or by a
        non-finite distance), which neither can happen without, so the engine looks
        here, at the start and end of a run and before each rebuild, instead of at
        every step (a compiled pass, ~0.05 ms for 17 000 particles)."""
        i = K.first_lost(self.x, self.v, self.w, self.radius, self.box.lx, self.box.ly,
                         self.box.ceiling, self.box.side_walls)
        if i < 0:
            return
        self._sync_plate()
        if not (np.all(np.isfinite(self.x[i])) and np.all(np.isfinite(self.v[i]))
                and np.all(np.isfinite(self.w[i]))):
            raise self._non_finite(i)
        raise ParticleEscapedError(
            f"particle {int(self.ids[i])} left the mould at "
            f"({', '.join(f'{c * 1e3:.3f}' for c in self.x[i])}) mm after {time:.4g} s: "
            "the time step or the plate speed is too large, or particles were inserted "
            "overlapping")

    def _non_finite(self, i: int) -> NonFiniteStateError:
        return NonFiniteStateError(
            f"particle {int(self.ids[i])} got a non-finite velocity: the time step is too "
            "large for the contact stiffness")

    def _sync_plate(self) -> None:
        if self.plate_height is not None:
            self.plate_height = float(self._prm[K.P_PLATE_Z])

    def _compute_forces(self) -> None:
        """Forces at the current state, outside a step: the tangential histories are
        left as they are (the kernel would advance them by one step)."""
        numba.set_num_threads(self.settings.threads)
        roll, wall_roll = self._rolling_histories()
        kept = (self._shear.copy(), self._touched.copy(), self.wall_shear.copy(),
                None if roll is None else (roll.copy(), wall_roll.copy()))
        K.compute_forces(self.x, self.v, self.w, self.radius, self._mass, *self._pairs,
                         self._shear, roll, self._touched, self.wall_shear, wall_roll,
                         *self._near, self._chunks, self._defer_j, self._defer_f,
                         self._defer_n, self._blk_k, self._blk, self._wall_force, self.force,
                         self.torque, self._prm)
        self._shear, self._touched, self.wall_shear, rolled = kept
        if rolled is not None:  # (the kernels leave the histories alone without it)
            self._roll, self.wall_roll = rolled
        self._forces_valid = True

    def _rolling_histories(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        """The pairs' and walls' rolling histories as the kernels take them: None
        without rolling resistance (they then compile without it; kernels.py)."""
        if self._law.rolling_friction > 0.0:
            return self._roll, self.wall_roll
        return None, None

    def _check_time_step(self) -> None:
        limit = stable_time_step(float(self.radius.min()), self.density, self._law,
                                 MAX_TIME_STEP_FRACTION)
        if self._dt > limit:
            raise UnsafeTimeStepError(
                f"time step {self._dt:.3g} s exceeds {MAX_TIME_STEP_FRACTION} of the Rayleigh "
                f"time of the smallest particle ({limit:.3g} s) at E = "
                f"{self._law.particle.youngs_modulus:.3g} Pa")

    def checkpoint(self, exact: bool = True) -> EngineCheckpoint:
        """A copy of the full state, tangential histories included (always ``exact``:
        what :meth:`restore` needs to continue bit for bit)."""
        if not self._forces_valid and self.count:
            self._compute_forces()
        return EngineCheckpoint(
            ids=self.ids.copy(), positions=self.x.copy(), velocities=self.v.copy(),
            angular_velocities=self.w.copy(), radii=self.radius.copy(),
            core_radii=self.core_radius.copy(), wall_shear=self.wall_shear.copy(),
            forces=self.force.copy(), torques=self.torque.copy(),
            nbr_start=self._nbr_start.copy(), nbr=self._nbr.copy(), shear=self._shear.copy(),
            time=self.time, next_id=self._next_id, list_reference=self._x_ref.copy(),
            touched=self._touched.copy(), params=self._prm.copy(),
            plate_height=self.plate_height, plate_velocity=self.plate_velocity,
            quench=self.quench, **self._rolling_checkpoint())

    def _rolling_checkpoint(self) -> dict:
        """The rolling histories for a checkpoint: copies with rolling resistance, else
        left out (all zero; a restore puts zeros back)."""
        roll, wall_roll = self._rolling_histories()
        if roll is None:
            return {}
        return {"roll": roll.copy(), "wall_roll": wall_roll.copy()}

    def restore(self, cp: EngineCheckpoint, exact: bool = False) -> None:
        """Continue from ``cp`` (the box, law and settings stay this simulation's).

        By default the neighbour list is rebuilt (a bed handed to the next stage).
        ``exact``: the list, its reference positions, the kernel's parameters and the
        plate come back as they were, so that the run continues bit for bit as if it
        had never stopped (a resumed run; the law, time step and thread count must be
        the ones the checkpoint was taken with).
        """
        if exact and not cp.exact:
            raise ValueError("this checkpoint holds no neighbour list to restore exactly")
        self.ids = cp.ids.copy()
        self.x = cp.positions.copy()
        self.v = cp.velocities.copy()
        self.w = cp.angular_velocities.copy()
        self.radius = cp.radii.copy()
        self.core_radius = cp.core_radii.copy()
        self.wall_shear = cp.wall_shear.copy()
        self.wall_roll = np.zeros_like(self.wall_shear) if cp.wall_roll is None \
            else cp.wall_roll.copy()
        self.force = cp.forces.copy()
        self.torque = cp.torques.copy()
        # the saved list is only read: _install_list copies it (exact), or the new
        # list takes its histories from it (transfer_history)
        self._nbr_start, self._nbr, self._shear = cp.nbr_start, cp.nbr, cp.shear
        self._roll = np.zeros_like(cp.shear) if cp.roll is None else cp.roll
        self.time = cp.time
        self._next_id = cp.next_id
        if exact:
            self._install_list(self._nbr_start, self._nbr, self._shear, self._roll,
                               cp.touched, cp.list_reference)
            self.plate_height = cp.plate_height
            self.plate_velocity = cp.plate_velocity
            self.quench = cp.quench
            self._prm[:len(cp.params)] = cp.params
            self._set_late_law_params()
            self._choose_wall_candidates(plate=float(cp.params[K.P_PLATE_REF]))
            self._forces_valid = True
            return
        self._sort_spatially()
        # the saved forces belong to the saved state: valid if the law is the one they
        # were computed with (a checkpoint is restored into a like simulation)
        self._forces_valid = bool(np.any(self.force))

    # ------------------------------------------------------------------ measuring
    def state(self) -> ParticleState:
        order = np.argsort(self.ids, kind="stable")
        return ParticleState(
            ids=self.ids[order].copy(), positions=self.x[order].copy(),
            velocities=self.v[order].copy(), angular_velocities=self.w[order].copy(),
            radii=self.radius[order].copy(), core_radii=self.core_radius[order].copy(),
            time=self.time, plate_height=self.plate_height)

    def force_residual(self) -> float:
        """RMS net force (contacts plus gravity) on a particle / mean weight, after
        the last step: 0 in static equilibrium."""
        weight = self.mass * self.settings.gravity
        net = self.force.copy()
        net[:, 2] -= weight
        return float(np.sqrt(np.mean(np.einsum("ij,ij->i", net, net))) / np.mean(weight))

    def contact_pairs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Touching pairs (i, j, centre distance) in the engine's current order."""
        return touching_pairs(self.x, self.radius, self._nbr_start, self._nbr)


