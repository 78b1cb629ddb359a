"""Compression: the press (docs/model.md, the paper's Figure 8).

A horizontal plate, a frictional wall under the same contact law, starts just
above the drained bed and moves down, quasi-statically: its speed follows the
pressure so that the inertial number stays at a target (the model asks for a
constant speed with I < 1e-3; a constant speed slow enough at low pressure would
be needlessly slow at high pressure, where I falls as 1/sqrt(p)). At every
record the plate height h, the mean plate and floor forces over the interval, the
compression c = (h0 - h)/h0, the pressure p = F/L², the inertial number and the
share of particles whose grain core is reached are written down. h0 is the bed
height at first contact: the top of the highest particle when the press starts.

The press stops at the earliest of the target compression, the pressure limit
(35 N/mm²) and the maximum feasible compression: the first record at which more
than 0.5 % of the particles have a contact whose plane lies closer to the
particle's centre than its grain radius (against a wall: the particle's own
surface, moved in by its compliance share of the approach; :func:`core_contacts`).
Which contacts did it is recorded; pressed on past the maximum, so is where
particle pairs alone pass the share. Snapshots are taken at requested levels,
given in absolute % or in % of the maximum feasible compression; for the latter
the press keeps candidate states every ``keep_every_percent`` of compression and
picks, once the maximum is known, the first state at or beyond each level.

A snapshot taken while the bed moves (at the start, where the plate meets the
loose top of the bed at its approach speed and throws top particles into flight)
is not a state a slow press would pass through. The bed moves when its non-affine
kinetic energy (the motion beyond the press's uniform compression) exceeds a small
share of the elastic energy in its contacts; every record notes that ratio. Such a
snapshot is relaxed first: the particles, from rest, at the held plate, by FIRE
until the bed is at rest (the drain's criterion); its pressure stays the press
curve's, and it records the steps this took.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from .checkpoints import Checkpoints, Saved, pack, pack_list, unpack, unpack_list
from .core_readings import CORE_CRITERIA, CoreContacts, contact_plane_distances, core_contacts
from .states.snapshot import Snapshot, make_snapshot
from .dem.engine import (DEFAULT_TIME_STEP_FRACTION, Box,
                         EngineCheckpoint, EngineFactory, EngineSettings, Frame, Simulation,
                         stable_time_step)
from .geometry import touching_pairs
from .packing import DRAIN_CHECK_TIME, PackingResult, packing_arrays
from .progress import Progress, silent
from .units import N_PER_MM2

__all__ = [
    "level_of_max_label",
    "CompressionSettings",
    "CompressionRecord",
    "CompressionResult",
    "Snapshot",
    "CompressionError",
    "press",
    "CoreContacts",
    "ReadingStop",
    "CORE_CRITERIA",
    "core_contacts",
    "contact_plane_distances",
    "make_snapshot",
    "touching_pairs",
]

DEFAULT_PRESSURE_LIMIT = 35.0 * N_PER_MM2
"""Maximum particle compression pressure, the paper's Table 1 (35 N/mm², ~5000 PSI)."""
DEFAULT_CORE_SHARE_LIMIT = 0.005
"""Share of particles with a contact inside the grain core that ends the press (0.5 %)."""
DEFAULT_CORE_CRITERION = "pairs"
"""The reading of the paper's stop criterion: the share of particles with a contact in
the grain core over particle pairs alone. The paper's sentence names particles and no
wall, its Table 1 has one material and no mould, and what it exports from LIGGGHTS are
pair contacts. Measured (docs/paper-comparison.md, grits 20-80 x 3 seeds, n_edge 25):
0.71 of the paper's pressure and 0.71 / 0.81 of its bonding (grits 20 / 80), against
0.62 and 0.64 / 0.73 with the mould's walls and plate counted ("all", the default
before)."""
MIN_RECORD_STEPS = 20
"""Fewest steps between records (the record's contact analysis costs about one step)."""
INERTIAL_NUMBER_LIMIT = 1e-3
"""Quasi-static when the inertial number stays below this (docs/model.md)."""
MAX_PRESS_TIME_STEP_FRACTION = DEFAULT_TIME_STEP_FRACTION
"""The longest press time step accepted, as a fraction of the smallest particle's
Rayleigh time: the default, which the convergence study verifies (half of it moves
the curve by less than 2.5 %). A longer one is not converged: at 0.25 a C80K5V bed
(n_edge 15, seed 1) heats up under the plate (kinetic/elastic energy 14x the
default's at 6 % compression) and flows, to 17.2 % compression at the stop instead
of 6.8 % (docs/verification.md). The Rayleigh time is a small-overlap estimate; the
press's deep contacts are stiffer."""
RECORD_SCALARS = 12
"""Scalar values per record: the fields of :class:`CompressionRecord` before its
readings."""
RECORD_FIELDS = RECORD_SCALARS + len(CORE_CRITERIA)
"""Values per record: the scalars, then the value of every reading of the criterion."""

RELAX_CRITERIA = ("kinetic", "inertial")
"""What marks a kept state as unsteady (CompressionSettings.relax_criterion)."""


class CompressionError(RuntimeError):
    """The press could not run as asked."""


@dataclass(frozen=True)
class CompressionSettings:
    """Settings of the press."""

    inertial_number: float = 5e-4
    """Target inertial number I = (v/h) d sqrt(rho/p) of the plate: the plate speed
    follows the pressure, v = I h sqrt(p/rho) / d, within the bounds below. Half
    the quasi-static limit 1e-3. Measured (benchmarks/HISTORY.md,
    "How fast may the plate go"): one A46K5V bed pressed at I = 1e-4 ... 8e-4 gives
    curves within 0.7 % at fixed pressures and a maximum feasible compression within
    1.2 %; 5e-4 takes ~30 % fewer steps than the earlier 2e-4."""
    min_strain_rate: float = 5.0
    """Plate speed / bed height (1/s) while the pressure is still too low to set the
    speed; the loose top of the bed is flattened at this rate (0.043 m/s for the
    8.6 mm grit-46 bed). Measured: halving it from 5 moves the curve by ~2 %, from
    10 by ~8 % (the flattening of the top is dynamic at 10/s)."""
    max_strain_rate: float = 100.0
    """Upper bound of plate speed / bed height (1/s)."""
    time_step_fraction: float = DEFAULT_TIME_STEP_FRACTION
    """Time step / Rayleigh time of the smallest particle (at most
    MAX_PRESS_TIME_STEP_FRACTION)."""
    time_step: float | None = None
    """s: a time step fixed in seconds, as a LIGGGHTS input gives it, instead of
    ``time_step_fraction`` of the Rayleigh time (a grit's contact time then sets how
    finely its contacts are resolved); None: the fraction."""
    skin_fraction: float = 0.05
    """Verlet skin in mean particle diameters (slow motion: small skin, short lists)."""
    record_every_percent: float = 0.02
    """Compression between records (% of h0)."""
    keep_every_percent: float = 0.05
    """Compression between candidate states kept for levels in % of the maximum."""
    start_gap_fraction: float = 0.02
    """Gap between the bed's top and the plate at the start, in mean diameters."""
    pressure_limit: float = DEFAULT_PRESSURE_LIMIT
    """Pa; the press stops when the plate pressure reaches it."""
    core_share_limit: float = DEFAULT_CORE_SHARE_LIMIT
    """Share of particles with a core contact that marks the maximum feasible compression."""
    core_criterion: str = DEFAULT_CORE_CRITERION
    """The reading of the paper's stop criterion (core_readings.CORE_CRITERIA): "pairs"
    (the default), the share of particles with a contact in the grain core over particle
    pairs only; "all", the same over particle pairs and the mould's floor, side walls
    and plate; "contacts", the share of contacts; "radius", one
    particle's compressed radius 0.5 % below its grain radius; "mean-overlap", the mean
    one; each with "-pairs" for particle pairs alone."""
    press_on_to_pairs_alone: bool = True
    """Under the criterion "all" (walls counted): once its maximum feasible compression
    is reached, press on (the bed past the maximum is not kept) to the record where
    particle pairs alone pass the share, and report that compression and pressure:
    how much the mould's walls and plate advance the stop. On A46K5V (n_edge 10, seed
    0, steel walls) the press stopped at 7.26 % and 1269 PSI, 4 of its 5 particles
    over the share by the plate; pairs alone passed it at 7.96 % and 1575 PSI."""
    press_on_to_every_reading: bool = False
    """Once the criterion's stop is reached, press on (nothing of the bed past it is
    kept but the states below) until every reading of CORE_CRITERIA has passed the
    share, or the pressure limit: one press then gives every reading's stop, its
    compression, plate and floor pressure and, with ``keep_reading_states``, its bed."""
    keep_reading_states: bool = False
    """Keep a snapshot of the bed where each reading first passes the share
    (CompressionResult.reading_stops), to fire and measure every reading's stop."""
    target_percent: float | None = None
    """Stop at this compression (%); None: press to the maximum feasible compression."""
    levels_percent: tuple[float, ...] = ()
    """Snapshot levels in % compression."""
    levels_of_max_percent: tuple[float, ...] = ()
    """Snapshot levels in % of the maximum feasible compression."""
    max_compression_percent: float = 60.0
    """A press that passes this without reaching any stop is an error."""
    frame_every_percent: float = 0.25
    """Compression between frames of the ParaView series of the press (%)."""
    relax_unsteady_snapshots: bool = True
    """Relax a snapshot taken while the bed moves (relax_criterion) at the held plate
    before it is kept (module docstring). Measured on A46K5V (n_edge 25): at 10 % of
    the maximum (0.54 %, I = 4.8e-3) 2232 particles had no contact in the moving bed,
    213 after relaxing (199 in the drained bed before the press)."""
    relax_criterion: str = "kinetic"
    """What marks a state as unsteady: "kinetic", the bed's non-affine kinetic energy
    above ``relax_kinetic_ratio`` of its contacts' elastic energy (the bed's own motion,
    whatever the plate does), or "inertial", the plate's inertial number above 1e-3
    (the criterion before: it says how fast the plate goes, not whether the bed moves)."""
    relax_kinetic_ratio: float = 3e-3
    """Unsteady above this ratio of non-affine kinetic to elastic energy. Measured on
    C80K5V (n_edge 25, seed 0, every kept level relaxed to compare): at 20 % of the
    maximum (ratio 6.9e-3) relaxing changed the state (contact-less particles 1359 ->
    907, alternative grain count +8 %); at 30 % (1.1e-3) and beyond it did not (free
    particles within 12 %, counts within 4 %), the press there at 1e-3 ... 4e-5. The
    limit lies between the two; 3e-3 is their geometric middle."""
    relax_energy_ratio: float = 1e-5
    """Relaxed when the kinetic energy stays below this share of sum(m g d_p,mean) at
    two consecutive checks (the drain's criterion, PackingSettings.drain_energy_ratio)."""
    max_relax_steps: int = 200_000
    """A relaxation that has not come to rest after this many steps is an error."""

    def __post_init__(self) -> None:
        if not 0 < self.min_strain_rate <= self.max_strain_rate:
            raise ValueError(f"strain rates must satisfy 0 < min_strain_rate <= max_strain_rate, "
                             f"got {self.min_strain_rate!r}, {self.max_strain_rate!r} 1/s")
        for name in ("inertial_number", "record_every_percent", "keep_every_percent", "pressure_limit",
                     "core_share_limit", "time_step_fraction", "relax_energy_ratio",
                     "relax_kinetic_ratio"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} {v!r} must be positive")
        for lv in self.levels_percent:
            if not 0.0 <= lv < 100.0:
                raise ValueError(f"compression level {lv!r} % must lie in [0, 100)")
        for lv in self.levels_of_max_percent:
            if not 0.0 <= lv <= 100.0:
                raise ValueError(f"level {lv!r} % of the maximum must lie in [0, 100]")
        if self.relax_criterion not in RELAX_CRITERIA:
            raise ValueError(f"relax_criterion {self.relax_criterion!r}: expected one of "
                             f"{', '.join(RELAX_CRITERIA)}")
        if self.core_criterion not in CORE_CRITERIA:
            raise ValueError(f"core_criterion {self.core_criterion!r}: expected one of "
                             f"{', '.join(CORE_CRITERIA)}")
        if self.time_step is not None and not (math.isfinite(self.time_step)
                                               and self.time_step > 0):
            raise ValueError(f"time_step {self.time_step!r} s must be positive")
        if self.time_step_fraction > MAX_PRESS_TIME_STEP_FRACTION:
            raise ValueError(f"time_step_fraction {self.time_step_fraction!r}: the press is "
                             f"converged up to {MAX_PRESS_TIME_STEP_FRACTION:g} of the Rayleigh "
                             "time, not beyond (docs/verification.md)")
        if not (isinstance(self.max_relax_steps, int) and self.max_relax_steps > 0):
            raise ValueError(f"max_relax_steps {self.max_relax_steps!r} must be a positive "
                             "integer")
        if self.target_percent is not None and not 0 < self.target_percent < 100:
            raise ValueError(f"target compression {self.target_percent!r} % must lie in (0, 100)")


@dataclass(frozen=True)
class CompressionRecord:
    """The press curve: one entry per record, SI units (arrays of equal length)."""

    time: np.ndarray  # s since the press started
    plate_height: np.ndarray  # m
    compression_percent: np.ndarray  # %
    plate_speed: np.ndarray  # m/s during the interval
    plate_force: np.ndarray  # N, mean over the record interval
    floor_force: np.ndarray  # N
    pressure: np.ndarray  # Pa = plate force / L²
    inertial_number: np.ndarray  # -
    core_share: np.ndarray  # share of particles with a contact in the grain core
    max_overlap_ratio: np.ndarray  # largest overlap / particle radius
    pair_core_share: np.ndarray  # the share counting particle-pair contacts only
    kinetic_ratio: np.ndarray  # non-affine kinetic energy / contacts' elastic energy
    readings: np.ndarray  # (n, len(CORE_CRITERIA)): every reading's value

    @classmethod
    def from_rows(cls, rows: list[tuple]) -> "CompressionRecord":
        arr = np.array(rows, dtype=float).reshape(-1, RECORD_FIELDS)
        return cls(*[arr[:, k].copy() for k in range(RECORD_SCALARS)],
                   readings=arr[:, RECORD_SCALARS:].copy())

    def reading(self, criterion: str) -> np.ndarray:
        """The values of the reading ``criterion`` along the press."""
        return self.readings[:, CORE_CRITERIA.index(criterion)]


@dataclass(frozen=True)
class ReadingStop:
    """Where one reading of the stop criterion first passed the share."""

    criterion: str
    compression_percent: float
    plate_pressure: float  # Pa: plate force / mould area
    floor_pressure: float  # Pa: floor force / mould area
    snapshot: Snapshot | None = None  # the bed there (keep_reading_states)
    contacts: CoreContacts | None = None  # the contacts in cores there (None if resumed past)

    @property
    def mean_pressure(self) -> float:
        """Pa: the mean of the plate's and the floor's pressure."""
        return 0.5 * (self.plate_pressure + self.floor_pressure)


@dataclass(frozen=True)
class CompressionResult:
    settings: CompressionSettings
    record: CompressionRecord
    snapshots: tuple[Snapshot, ...]
    h0: float  # m
    side: float  # m
    stop_reason: str
    max_feasible_percent: float | None  # None if the press stopped before it
    max_feasible_pressure: float | None  # Pa
    particle_count: int
    time_step: float
    steps: int
    wall_seconds: float
    frames: tuple = field(default_factory=tuple)
    stop_contacts: CoreContacts | None = None
    """The contacts in grain cores at the last record: what stopped the press."""
    pairs_alone_percent: float | None = None
    """Compression at which particle pairs alone pass the share (press_on_to_pairs_alone;
    None if not pressed on, or the press stopped before it)."""
    pairs_alone_pressure: float | None = None  # Pa, at pairs_alone_percent
    pairs_alone_contacts: CoreContacts | None = None  # the contacts in cores there
    beyond: CompressionRecord | None = None
    """The records pressed on past the stop (press_on_to_pairs_alone or
    press_on_to_every_reading; nothing of that bed is kept but reading_stops)."""
    reading_stops: tuple[ReadingStop, ...] = ()
    """Every reading of the criterion that passed the share in this press, with where."""

    def reading_stop(self, criterion: str) -> ReadingStop | None:
        return next((r for r in self.reading_stops if r.criterion == criterion), None)


@dataclass(frozen=True)
class _Kept:
    """A candidate state for a level in % of the maximum: positions by id."""

    compression_percent: float
    pressure: float
    plate_height: float
    inertial_number: float
    kinetic_ratio: float
    positions: np.ndarray


def level_of_max_label(level: float) -> str:
    """The snapshot label of a level in % of the maximum feasible compression."""
    return f"m{level:g}"


def kinetic_ratio(sim: Simulation) -> float:
    """The bed's non-affine kinetic energy over the elastic energy of its contacts
    (inf when no contact is loaded): far below 1 in a bed that is pressed, not hit."""
    elastic = sim.elastic_energy()
    kinetic = sim.non_affine_kinetic_energy()
    return kinetic / elastic if elastic > 0 else math.inf


def relax_at_plate(sim: Simulation, plate_height: float, energy_ratio: float,
                   max_steps: int, d_p: float) -> int:
    """Bring the particles of ``sim`` (put in at rest) to rest by FIRE under a plate
    held at ``plate_height``; returns the steps taken. At rest: kinetic energy below
    ``energy_ratio`` x sum(m g d_p) at two consecutive checks."""
    sim.set_plate(plate_height, 0.0)
    sim.quench = True
    scale = float(np.sum(sim.mass * sim.settings.gravity * d_p))
    check = max(int(DRAIN_CHECK_TIME / sim.dt), 1)
    steps = calm = 0
    while calm < 2:
        sim.run(check)
        steps += check
        ke = sim.kinetic_energy() / scale
        calm = calm + 1 if ke < energy_ratio else 0
        if calm < 2 and steps >= max_steps:
            raise CompressionError(
                f"a snapshot did not come to rest at the held plate in {steps} steps "
                f"(KE = {ke:.2e} m g d); raise max_relax_steps")
    return steps


class _PressState:
    """What changes while the plate moves: all a resumed press needs besides the
    engine (see :meth:`arrays` and :meth:`restore`)."""

    SCALARS = ("next_keep", "next_frame", "steps", "t_press", "speed", "levels", "wall")

    def __init__(self, speed: float, levels: list[float]):
        self.rows: list[tuple] = []
        self.snaps: list[Snapshot] = []
        self.reading_snaps: list[Snapshot] = []  # labelled by their criterion
        self.kept: list[_Kept] = []
        self.frames: list[Frame] = []
        self.next_keep = 0.0
        self.next_frame = 0.0
        self.steps = 0
        self.t_press = 0.0
        self.speed = speed
        self.levels = levels  # absolute levels not reached yet (%)
        self.wall = 0.0  # wall seconds of the runs before a resume

    def arrays(self, sim: Simulation) -> tuple[dict, dict[str, np.ndarray]]:
        meta = {name: getattr(self, name) for name in self.SCALARS}
        return meta, {"rows": np.array(self.rows, dtype=float).reshape(-1, RECORD_FIELDS),
                      **pack_list(self.snaps, "snap."), **pack_list(self.kept, "kept."),
                      **pack_list(self.frames, "frame."),
                      **pack_list(self.reading_snaps, "rsnap."),
                **pack(sim.checkpoint(exact=True), "engine.")}

    def restore(self, saved: Saved, sim: Simulation) -> None:
        for name in self.SCALARS:
            setattr(self, name, saved.meta[name])
        a = saved.arrays
        self.rows = [tuple(r) for r in a["rows"].tolist()]
        self.snaps = unpack_list(Snapshot, a, "snap.")
        self.kept = unpack_list(_Kept, a, "kept.")
        self.frames = unpack_list(Frame, a, "frame.")
        self.reading_snaps = unpack_list(Snapshot, a, "rsnap.")
        sim.restore(unpack(EngineCheckpoint, a, "engine."), exact=True)


def press(packing: PackingResult, settings: CompressionSettings = CompressionSettings(),
          threads: int = 1, progress: Progress = silent,
          engine: EngineFactory = Simulation, checkpoints: Checkpoints | None = None,
          resume: Saved | None = None) -> CompressionResult:
    """Press the drained bed of ``packing``; see the module docstring. ``engine`` makes
    the simulations (the embedded engine, or LAMMPS: dem.backends).

    With ``checkpoints`` the press saves its state now and then (stage "press", the
    bed beside it); ``resume``, such a saved state, continues it exactly."""
    t_wall = time.perf_counter()
    mix = packing.mix
    side = packing.side
    d_p = mix.mean_particle_diameter
    rho = mix.particle_density
    law = mix.law
    r_min = float(packing.checkpoint.radii.min())
    dt = settings.time_step if settings.time_step is not None else stable_time_step(
        r_min, rho, law, settings.time_step_fraction)
    longest = stable_time_step(r_min, rho, law, MAX_PRESS_TIME_STEP_FRACTION)
    if dt > longest * (1.0 + 1e-12):  # the limit itself, rounded, passes
        raise ValueError(
            f"time_step {dt:.3g} s is {dt / longest * MAX_PRESS_TIME_STEP_FRACTION:.2f} of "
            f"the smallest particle's Rayleigh time; the press is converged up to "
            f"{MAX_PRESS_TIME_STEP_FRACTION:g} ({longest:.3g} s here, docs/verification.md)")
    box = Box(lx=side, ly=side, ceiling=packing.fill_height * 4)
    sim = engine(box, law, rho, dt,
                 EngineSettings(skin=settings.skin_fraction * d_p, threads=threads))
    sim.restore(packing.checkpoint)
    h0 = float(np.max(sim.x[:, 2] + sim.radius))
    ref = sim.state()  # ids, radii and grain radii by id: they do not change in the press
    area = side * side
    target = settings.target_percent
    levels_max = sorted(set(settings.levels_of_max_percent))
    state = _PressState(settings.min_strain_rate * h0, sorted(set(settings.levels_percent)))
    if resume is None:
        sim.set_plate(h0 + settings.start_gap_fraction * d_p, -state.speed)
        progress("press", 0.0, f"{sim.count} particles, h0 {h0 * 1e3:.3f} mm, dt {dt:.3g} s, "
                 f"record every {settings.record_every_percent:g} %")
    else:
        state.restore(resume, sim)
        progress("press", 0.0, f"resumed at c = {state.rows[-1][2] if state.rows else 0:.3f} %")
    bed_meta, bed_arrays = packing_arrays(packing) if checkpoints is not None else ({}, {})

    def press_state() -> tuple[dict, dict[str, np.ndarray]]:
        meta, arrays = state.arrays(sim)
        meta["wall"] = state.wall + time.perf_counter() - t_wall
        return {**meta, "bed": bed_meta}, {**arrays, **bed_arrays}

    def steps_per_record(v: float) -> int:
        return max(int(round(settings.record_every_percent / 100 * h0 / (v * dt))),
                   MIN_RECORD_STEPS)

    def plate_speed(h: float, p: float) -> float:
        """The speed that keeps the inertial number at its target (within the bounds)."""
        return h * min(max(settings.inertial_number * math.sqrt(p / rho) / d_p,
                           settings.min_strain_rate), settings.max_strain_rate)

    def unsteady(inertial: float, kinetic: float) -> bool:
        if not settings.relax_unsteady_snapshots:
            return False
        if settings.relax_criterion == "inertial":
            return not inertial <= INERTIAL_NUMBER_LIMIT
        return not kinetic <= settings.relax_kinetic_ratio

    def snap(label, req, req_max, c, p, h, inertial, kinetic, positions):
        steps_ = 0
        if unsteady(inertial, kinetic):
            still = engine(box, law, rho, dt, sim.settings)
            still.add(positions, ref.radii, ref.core_radii)
            steps_ = relax_at_plate(still, h, settings.relax_energy_ratio,
                                    settings.max_relax_steps, d_p)
            positions = still.state().positions
            progress("press", min(c / (target or 20.0), 0.999),
                     f"{label}: taken at I = {inertial:.1e}, kinetic/elastic energy "
                     f"{kinetic:.1e}, relaxed at the held plate in {steps_} steps")
        return make_snapshot(label, req, req_max, c, p, h, side, ref.ids, positions,
                             ref.radii, ref.core_radii, inertial, steps_, kinetic)

    rows, snaps, kept, frames, levels = (state.rows, state.snaps, state.kept, state.frames,
                                         state.levels)
    limit = settings.core_share_limit
    passed = {k for row in rows for k, v in enumerate(row[RECORD_SCALARS:]) if v > limit}
    stop_cores: dict[str, CoreContacts] = {}  # not kept across a resume

    def note_readings(core: CoreContacts, c, p, h, inertial, kinetic) -> None:
        """Keep the bed where a reading first passes the share (keep_reading_states)."""
        for k, v in enumerate(core.readings):
            if v > limit and k not in passed:
                passed.add(k)
                stop_cores[CORE_CRITERIA[k]] = core
                if settings.keep_reading_states:
                    state.reading_snaps.append(snap(CORE_CRITERIA[k], None, None, c, p, h,
                                                    inertial, kinetic, sim.state().positions))

    stop = ""
    max_c = max_p = None
    while True:
        if checkpoints is not None:
            checkpoints.maybe("press", press_state, agree=sim.any_rank)
        speed = state.speed
        st = sim.run(steps_per_record(speed))
        state.steps += st.steps
        state.t_press += st.steps * dt
        h = float(sim.plate_height)
        c = max((h0 - h) / h0 * 100.0, 0.0)
        p = st.plate_force / area
        core = core_contacts(sim)
        share = core.share_of(settings.core_criterion)
        inertial = speed / h * d_p * math.sqrt(rho / p) if p > 0 else math.inf
        kinetic = kinetic_ratio(sim)
        rows.append((state.t_press, h, c, speed, st.plate_force, st.floor_force, p, inertial,
                     share, core.max_overlap_ratio, core.pair_share, kinetic, *core.readings))
        note_readings(core, c, p, h, inertial, kinetic)
        if c >= state.next_keep and levels_max:
            kept.append(_Kept(c, p, h, inertial, kinetic, sim.state().positions))
            state.next_keep = c + settings.keep_every_percent
        while levels and c >= levels[0]:
            lv = levels.pop(0)
            snaps.append(snap(f"c{lv:g}", lv, None, c, p, h, inertial, kinetic,
                              sim.state().positions))
        if c >= state.next_frame:
            frames.append(sim.frame())
            state.next_frame = c + settings.frame_every_percent
        progress("press", min(c / (target or 20.0), 0.999),
                 f"c = {c:6.3f} %, p = {p / N_PER_MM2:7.3f} N/mm², core share "
                 f"{share * 100:.2f} %, I = {inertial:.1e}")
        if p > 0:
            state.speed = plate_speed(h, p)
            sim.set_plate_velocity(-state.speed)
        if share > settings.core_share_limit:
            stop = "maximum feasible compression"
            max_c, max_p = c, p
            break
        if p >= settings.pressure_limit:
            stop = "pressure limit"
            break
        if target is not None and c >= target:
            stop = "target compression"
            break
        if c > settings.max_compression_percent:
            raise CompressionError(
                f"compression passed {settings.max_compression_percent:g} % without reaching "
                "the maximum feasible compression or the pressure limit")
    final = snap("max" if max_c is not None else "final", None,
                 100.0 if max_c is not None else None, c, p, h, inertial, kinetic,
                 sim.state().positions)
    for lv in levels:
        progress("press", 1.0, f"level {lv:g} % not reached: the press stopped at {c:.3f} % "
                 f"({stop})")
    if levels_max:
        if max_c is None:
            progress("press", 1.0, "levels in % of the maximum need the maximum feasible "
                     f"compression, but the press stopped at {c:.3f} % ({stop})")
        else:
            for lv in levels_max:
                want = lv / 100.0 * max_c
                k = next((k for k in kept if k.compression_percent >= want), None)
                if lv >= 100.0 or k is None:
                    snaps.append(replace(final, label=level_of_max_label(lv),
                                         requested_of_max_percent=lv))
                else:
                    snaps.append(snap(level_of_max_label(lv), None, lv, k.compression_percent,
                                      k.pressure, k.plate_height, k.inertial_number,
                                      k.kinetic_ratio, k.positions))
    frames.append(sim.frame())
    record = CompressionRecord.from_rows(rows)
    progress("press", 1.0, f"stopped at c = {c:.3f} % ({stop}) after {state.steps} steps; "
             f"{core.any} particles over the core criterion (pairs {core.pairs}, floor "
             f"{core.floor}, side walls {core.side_walls}, plate {core.plate})")
    stop_contacts = core
    pairs = CORE_CRITERIA.index("pairs")
    wanted = (set(range(len(CORE_CRITERIA))) if settings.press_on_to_every_reading
              else {pairs} if settings.press_on_to_pairs_alone and settings.core_criterion == "all"
              else set())
    beyond: list[tuple] = []
    if stop == "maximum feasible compression" and not wanted <= passed:
        # past the maximum, for the record only: nothing of the bed is kept from here
        # but the states where readings pass (keep_reading_states)
        while not wanted <= passed:
            if p >= settings.pressure_limit or c > settings.max_compression_percent:
                break
            speed = state.speed
            st = sim.run(steps_per_record(speed))
            state.t_press += st.steps * dt
            h = float(sim.plate_height)
            c = max((h0 - h) / h0 * 100.0, 0.0)
            p = st.plate_force / area
            core = core_contacts(sim)
            inertial = speed / h * d_p * math.sqrt(rho / p) if p > 0 else math.inf
            kinetic = kinetic_ratio(sim)
            beyond.append((state.t_press, h, c, speed, st.plate_force, st.floor_force, p,
                           inertial, core.share_of(settings.core_criterion),
                           core.max_overlap_ratio, core.pair_share, kinetic, *core.readings))
            note_readings(core, c, p, h, inertial, kinetic)
            state.speed = plate_speed(h, p)
            sim.set_plate_velocity(-state.speed)
        progress("press", 1.0, f"pressed on to c = {c:.3f} %, p = {p / N_PER_MM2:.3f} N/mm²: "
                 f"{len(passed)} of {len(CORE_CRITERIA)} readings passed the share")
    beyond_record = CompressionRecord.from_rows(beyond) if beyond else None
    reading_stops = _reading_stops(record, beyond_record, limit, area, state.reading_snaps,
                                   stop_cores)
    alone = next((r for r in reading_stops if r.criterion == "pairs"), None) \
        if pairs in wanted and settings.core_criterion == "all" else None
    if alone is not None:
        progress("press", 1.0, f"particle pairs alone pass the share at c = "
                 f"{alone.compression_percent:.3f} %, p = "
                 f"{alone.plate_pressure / N_PER_MM2:.3f} N/mm²")
    walls = next((r for r in reading_stops if r.criterion == "all"), None)
    if settings.core_criterion == "pairs" and walls is not None:
        progress("press", 1.0, f"counting the mould's walls and plate too, the share was "
                 f"passed at c = {walls.compression_percent:.3f} %, p = "
                 f"{walls.plate_pressure / N_PER_MM2:.3f} N/mm²")
    return CompressionResult(
        settings=settings, record=record, snapshots=tuple(snaps) + (final,), h0=h0, side=side,
        stop_reason=stop, max_feasible_percent=max_c, max_feasible_pressure=max_p,
        particle_count=sim.count, time_step=dt, steps=state.steps,
        wall_seconds=state.wall + time.perf_counter() - t_wall, frames=tuple(frames),
        stop_contacts=stop_contacts,
        pairs_alone_percent=None if alone is None else alone.compression_percent,
        pairs_alone_pressure=None if alone is None else alone.plate_pressure,
        pairs_alone_contacts=None if alone is None else alone.contacts,
        beyond=beyond_record, reading_stops=reading_stops)


def _reading_stops(record: CompressionRecord, beyond: CompressionRecord | None, limit: float,
                   area: float, snaps: list[Snapshot],
                   cores: dict[str, CoreContacts]) -> tuple[ReadingStop, ...]:
    """Where each reading first passed ``limit`` along the press and past its stop."""
    parts = [record] + ([beyond] if beyond is not None else [])
    c = np.concatenate([r.compression_percent for r in parts])
    plate = np.concatenate([r.plate_force for r in parts]) / area
    floor = np.concatenate([r.floor_force for r in parts]) / area
    values = np.concatenate([r.readings for r in parts])
    by_label = {s.label: s for s in snaps}
    stops = []
    for k, criterion in enumerate(CORE_CRITERIA):
        over = np.nonzero(values[:, k] > limit)[0]
        if len(over):
            n = over[0]
            stops.append(ReadingStop(criterion, float(c[n]), float(plate[n]), float(floor[n]),
                                     by_label.get(criterion), cores.get(criterion)))
    return tuple(stops)
