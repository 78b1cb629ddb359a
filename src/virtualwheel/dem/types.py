"""The particle engine's shared types: what both engines (the embedded one,
:mod:`.engine`, and LAMMPS, :mod:`.lammps_engine`) take and give, and the interface
they implement (:class:`SimulationMeasures`). Nothing here is compiled: the LAMMPS
backend imports this module, not the numba kernels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..units import STANDARD_GRAVITY
from .contact import ContactLaw, damping_step_factor, effective_moduli, rayleigh_time

__all__ = ["Box", "Frame", "EngineCheckpoint", "EngineFactory", "EngineSettings",
           "ParticleState", "RunStats", "SimulationMeasures", "stable_time_step",
           "check_thread_range", "WALL_FLOOR", "WALL_PLATE", "SIDE_WALLS", "N_WALLS",
           "DEFAULT_TIME_STEP_FRACTION", "MAX_TIME_STEP_FRACTION",
           "DEFAULT_FIRE_TIME_STEP_FRACTION", "MAX_NEIGHBOURS_LIMIT"]

N_WALLS = 6
"""Walls a particle can touch: the floor, the plate and four side walls."""
WALL_FLOOR, WALL_PLATE = 0, 1
SIDE_WALLS = (2, 3, 4, 5)
"""The walls' indices in wall_contacts() and wall_distances() (the kernels' order):
the floor, the plate, then the side walls at x = 0, x = Lx, y = 0, y = Ly."""

DEFAULT_TIME_STEP_FRACTION = 0.2
"""Time step as a fraction of the smallest particle's Rayleigh time, docs/model.md §4."""
MAX_TIME_STEP_FRACTION = 0.5
"""Above this fraction of the Rayleigh time the engine refuses to run."""
DEFAULT_FIRE_TIME_STEP_FRACTION = MAX_TIME_STEP_FRACTION
"""Longest time step FIRE may take, as a fraction of the smallest particle's Rayleigh
time: the engine's limit (and see FIRE_STIFFNESS_LIMIT). FIRE lengthens its step while
the power stays positive and halves it (down to the run's own) where it turns
negative; a relaxation is a search for rest, not a trajectory."""
MAX_NEIGHBOURS_LIMIT = 1024
"""The largest ``EngineSettings.max_neighbours`` accepted: far above any packing (a
pressed bed has at most 11 partners j > i within the cut-off); a higher limit would
only let a collapsed run go on. (It was the force loop's block size while a
particle's partners had to fit in one block; the blocks now end anywhere in a
particle's row.)"""

@dataclass(frozen=True)
class Box:
    """The mould: floor at z = 0, side walls at x = 0, ``lx`` and y = 0, ``ly`` (m).

    ``ceiling`` (m) is the height above which a particle counts as escaped.
    """

    lx: float
    ly: float
    ceiling: float
    side_walls: bool = True

    def __post_init__(self) -> None:
        for name in ("lx", "ly", "ceiling"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"box {name} = {v!r} m must be positive")


@dataclass(frozen=True)
class EngineSettings:
    """Numerical settings of the engine."""

    skin: float
    """Verlet skin (m): pairs closer than R_i + R_j + skin are listed."""
    threads: int = 1
    """Worker threads; also the number of force chunks (results depend on it)."""
    max_neighbours: int = 64
    """Partners per particle above which the packing is taken as collapsed."""
    gravity: float = STANDARD_GRAVITY
    """Downward gravitational acceleration (m/s²)."""
    fire_time_step_fraction: float = DEFAULT_FIRE_TIME_STEP_FRACTION
    """FIRE's longest time step / Rayleigh time of the smallest particle (a relaxation
    never steps shorter than the run's own time step)."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.skin) and self.skin > 0):
            raise ValueError(f"skin {self.skin!r} m must be positive")
        if not 0 < self.fire_time_step_fraction <= MAX_TIME_STEP_FRACTION:
            raise ValueError(f"fire_time_step_fraction {self.fire_time_step_fraction!r} must "
                             f"lie in (0, {MAX_TIME_STEP_FRACTION}]")
        if not (isinstance(self.max_neighbours, int)
                and 1 <= self.max_neighbours <= MAX_NEIGHBOURS_LIMIT):
            raise ValueError(f"max_neighbours {self.max_neighbours!r}: expected an integer "
                             f"1-{MAX_NEIGHBOURS_LIMIT}")
        check_thread_range(self.threads)


def check_thread_range(threads: int) -> None:
    """A ValueError unless ``threads`` is a thread count an engine can take (1-256).
    The embedded engine checks this machine's limit besides
    (:func:`virtualwheel.dem.engine.check_thread_count`)."""
    if not (isinstance(threads, int) and 1 <= threads <= 256):
        raise ValueError(f"threads {threads!r}: expected an integer 1-256")


@dataclass(frozen=True)
class ParticleState:
    """A copy of the particles, ordered by id. Shapes (N, 3) or (N,), SI units."""

    ids: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    angular_velocities: np.ndarray
    radii: np.ndarray
    core_radii: np.ndarray
    time: float
    plate_height: float | None

    @property
    def count(self) -> int:
        return len(self.ids)


@dataclass(frozen=True)
class Frame:
    """A light picture of the particles for an animation (float32, ordered by id)."""

    time: float
    positions: np.ndarray  # (N, 3) m
    radii: np.ndarray  # (N,) m
    core_radii: np.ndarray  # (N,) m
    contact_counts: np.ndarray  # (N,) touching partners and walls
    plate_height: float | None


@dataclass(frozen=True)
class EngineCheckpoint:
    """Everything needed to continue a run exactly: arrays in engine order, copied."""

    ids: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    angular_velocities: np.ndarray
    radii: np.ndarray
    core_radii: np.ndarray
    wall_shear: np.ndarray
    forces: np.ndarray
    torques: np.ndarray
    nbr_start: np.ndarray
    nbr: np.ndarray
    shear: np.ndarray
    time: float
    next_id: int
    # what an exact restore (a resumed run) needs besides: the list's reference
    # positions and touch flags, the kernel's parameters (FIRE's state among them)
    # and the plate; a hand-over to another stage rebuilds the list and ignores them
    list_reference: np.ndarray | None = None
    touched: np.ndarray | None = None
    params: np.ndarray | None = None
    plate_height: float | None = None
    plate_velocity: float = 0.0
    quench: bool = False
    roll: np.ndarray | None = None
    """The pairs' rolling histories beside ``shear`` (None: all zero; a run without
    rolling resistance keeps none, nor does a checkpoint of another engine or of a
    version before it)."""
    wall_roll: np.ndarray | None = None
    """The walls' rolling histories beside ``wall_shear`` (None: none)."""
    native: np.ndarray | None = None
    """The engine's own record of its state, where it keeps one that the arrays above
    cannot carry (LAMMPS: its restart file's bytes, with the contact histories); an
    exact restore on that engine reads it."""

    @property
    def exact(self) -> bool:
        """Whether this checkpoint can be restored exactly (see Simulation.restore)."""
        return self.list_reference is not None and self.touched is not None \
            and self.params is not None


@dataclass(frozen=True)
class RunStats:
    """What a call of :meth:`Simulation.run` did; forces are means over its steps (N)."""

    steps: int
    plate_force: float
    floor_force: float
    side_wall_vertical_force: float
    rebuilds: int


class SimulationMeasures:
    """What every engine's simulation measures the same way from its arrays (SI).

    A subclass provides ``ids``, ``x``, ``v``, ``w``, ``radius``, ``core_radius``,
    ``count``, ``density``, ``box``, ``settings``, ``time``, ``plate_height``,
    ``plate_velocity``, ``contact_pairs()`` and keeps its law and time step in
    ``_law``, ``_dt``: :class:`Simulation` here, ``LammpsSimulation`` on LAMMPS.
    """

    @property
    def law(self) -> ContactLaw:
        return self._law

    def any_rank(self, flag: bool) -> bool:
        """Whether ``flag`` holds on any of the processes that run this simulation
        together (one here; MPI ranks on LAMMPS), the same answer on each: what they
        must decide together, as whether to save a checkpoint now."""
        return bool(flag)

    @property
    def dt(self) -> float:
        """The time step (s)."""
        return self._dt

    @property
    def mass(self) -> np.ndarray:
        """Particle masses (kg)."""
        return self.density * (4.0 / 3.0) * np.pi * self.radius ** 3

    def frame(self) -> Frame:
        """A light picture of the particles (float32, ordered by id)."""
        order = np.argsort(self.ids, kind="stable")
        i, j, _ = self.contact_pairs()
        p, _, _ = self.wall_contacts()
        counts = np.bincount(np.concatenate([i, j, p]), minlength=self.count)
        return Frame(time=self.time, positions=self.x[order].astype(np.float32),
                     radii=self.radius[order].astype(np.float32),
                     core_radii=self.core_radius[order].astype(np.float32),
                     contact_counts=counts[order].astype(np.int32),
                     plate_height=self.plate_height)

    def _kinetic_energy(self, v: np.ndarray) -> float:
        m = self.mass
        trans = 0.5 * float(np.sum(m * np.einsum("ij,ij->i", v, v)))
        rot = 0.5 * float(np.sum(0.4 * m * self.radius ** 2 * np.einsum("ij,ij->i", self.w, self.w)))
        return trans + rot

    def kinetic_energy(self) -> float:
        """Translational plus rotational kinetic energy (J)."""
        return self._kinetic_energy(self.v)

    def non_affine_kinetic_energy(self) -> float:
        """Kinetic energy (J) of the motion that is not the press's uniform compression:
        the translational velocities less the affine field v_z = v_plate z / h between
        the fixed floor (z = 0) and the plate at h, plus all the rotational energy.
        Without a plate, the whole kinetic energy."""
        v = self.v
        if self.plate_height is not None and self.plate_height > 0:
            v = v.copy()
            v[:, 2] -= self.plate_velocity * self.x[:, 2] / self.plate_height
        return self._kinetic_energy(v)

    def elastic_energy(self) -> float:
        """Hertz normal elastic energy of all contacts, 8/15 E* sqrt(R*) delta^2.5 (J)."""
        law = self._law
        e_star, _ = effective_moduli(law.particle, law.particle)
        e_star_w, _ = effective_moduli(law.particle, law.wall)
        i, j, d = self.contact_pairs()
        ri, rj = self.radius[i], self.radius[j]
        delta = ri + rj - d
        energy = float(np.sum(8.0 / 15.0 * e_star * np.sqrt(ri * rj / (ri + rj)) * delta ** 2.5))
        p, _, dist = self.wall_contacts()
        delta_w = self.radius[p] - dist
        energy += float(np.sum(8.0 / 15.0 * e_star_w * np.sqrt(self.radius[p]) * delta_w ** 2.5))
        return energy

    def potential_energy(self) -> float:
        """Gravitational potential energy above the floor (J)."""
        return float(np.sum(self.mass * self.settings.gravity * self.x[:, 2]))

    def highest_contact_frequency(self) -> float:
        """max_i sqrt(sum k_n / m_i) (rad/s) over the particles, k_n = 2 E* sqrt(R* delta)
        the Hertz tangent stiffness of each of i's contacts (walls included): the
        highest translational frequency of a particle held by its contacts now."""
        law = self._law
        e_star, _ = effective_moduli(law.particle, law.particle)
        e_star_w, _ = effective_moduli(law.particle, law.wall)
        i, j, d = self.contact_pairs()
        ri, rj = self.radius[i], self.radius[j]
        k = 2.0 * e_star * np.sqrt(ri * rj / (ri + rj) * (ri + rj - d))
        p, _, dist = self.wall_contacts()
        k_w = 2.0 * e_star_w * np.sqrt(self.radius[p] * (self.radius[p] - dist))
        n = self.count
        total = np.bincount(i, k, n) + np.bincount(j, k, n) + np.bincount(p, k_w, n)
        return float(np.sqrt(np.max(total / self.mass))) if n else 0.0

    def highest_damping_rate(self) -> float:
        """max_i (1/m_i + R_i²/I_i) sum eta_t (1/s) over the particles: the tangential
        damping of i's contacts (walls included) against its translation and spin
        together, I = 0.4 m R², and with rolling resistance its damper's R*² eta_t / I
        on the spin too. The force loop's damping is explicit, so dt times this rate
        above ~2 heats the spins (contact.damping_step_factor)."""
        law = self._law
        e_star, g_star = effective_moduli(law.particle, law.particle)
        e_star_w, g_star_w = effective_moduli(law.particle, law.wall)
        i, j, d = self.contact_pairs()
        ri, rj, mi, mj = self.radius[i], self.radius[j], self.mass[i], self.mass[j]
        r_eff = ri * rj / (ri + rj)
        k_n = 4.0 / 3.0 * e_star * np.sqrt(r_eff * (ri + rj - d))
        eta = law.alpha * np.sqrt(mi * mj / (mi + mj) * k_n) * math.sqrt(4.0 * g_star / e_star)
        p, _, dist = self.wall_contacts()
        rp = self.radius[p]
        k_w = 4.0 / 3.0 * e_star_w * np.sqrt(rp * (rp - dist))
        eta_w = law.alpha * np.sqrt(self.mass[p] * k_w) * math.sqrt(4.0 * g_star_w / e_star_w)
        n = self.count
        inertia = 0.4 * self.mass * self.radius ** 2
        rate = 3.5 / self.mass * (np.bincount(i, eta, n) + np.bincount(j, eta, n)
                                  + np.bincount(p, eta_w, n))
        if law.rolling_friction > 0.0:
            spin = r_eff ** 2 * eta
            rate += (np.bincount(i, spin, n) + np.bincount(j, spin, n)
                     + np.bincount(p, rp ** 2 * eta_w, n)) / inertia
        return float(np.max(rate)) if n else 0.0

    def wall_contacts(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Particle-wall contacts (particle, wall index, distance centre-wall)."""
        dist = self.wall_distances()
        p, wl = np.nonzero(dist < self.radius[:, None])
        return p, wl, dist[p, wl]

    def wall_distances(self) -> np.ndarray:
        """(N, 6) distance of every centre from every active wall (inf if inactive)."""
        n = self.count
        d = np.full((n, N_WALLS), np.inf)
        d[:, WALL_FLOOR] = self.x[:, 2]
        if self.plate_height is not None:
            d[:, WALL_PLATE] = self.plate_height - self.x[:, 2]
        if self.box.side_walls:
            x0, x1, y0, y1 = SIDE_WALLS
            d[:, x0] = self.x[:, 0]
            d[:, x1] = self.box.lx - self.x[:, 0]
            d[:, y0] = self.x[:, 1]
            d[:, y1] = self.box.ly - self.x[:, 1]
        return d


EngineFactory = Callable[[Box, ContactLaw, float, float, EngineSettings], SimulationMeasures]
"""What makes a simulation: the embedded engine's ``Simulation``, or another engine's
class with its interface (dem.lammps_engine.LammpsSimulation); see dem.backends."""


def stable_time_step(smallest_radius: float, density: float, law: ContactLaw,
                     fraction: float = DEFAULT_TIME_STEP_FRACTION) -> float:
    """``fraction`` of the Rayleigh time of a particle of ``smallest_radius`` (s),
    shortened for a restitution below the default (contact.damping_step_factor)."""
    return fraction * damping_step_factor(law.restitution) \
        * rayleigh_time(smallest_radius, density, law.particle)
