"""The particle stages on LAMMPS: a :class:`LammpsSimulation` behind the interface of
the embedded engine's :class:`~virtualwheel.dem.engine.Simulation`.

LAMMPS (GRANULAR package, PyPI's ``lammps[mpi]``: ``pip install
"virtualwheel[lammps]"``) runs the same model as the embedded engine:

========================  =================================================
embedded engine           LAMMPS
========================  =================================================
Hertz, E* from E and nu   ``pair_style granular``, ``hertz/material E e nu``
Tsuji damping, alpha(e)   ``damping tsuji``, handed the e' at which its fit of
                          alpha(e) gives our exact alpha (lammps_restitution)
F_n >= 0                  ``limit_damping``
Mindlin, k_t = 8 G* a     ``tangential mindlin NULL x_gt mu``, x_gt = eta_t /
                          eta_n = sqrt(4 G*/E*) (ours, contact.py)
floor, side walls         ``fix wall/gran`` (``zplane``, ``xplane``, ``yplane``)
plate                     ``fix wall/gran/region`` on a ``region plane`` moved
                          by a variable; its ``contacts`` array gives the force
gravity, velocity Verlet  ``fix gravity``, ``fix nve/sphere``
FIRE relaxation (quench)  quick-min: motion stopped where F.v + T.w < 0,
                          checked every QUENCH_CHECK_STEPS steps
========================  =================================================

Known differences, all within the cross-check's tolerance (benchmarks/HISTORY.md): the
history is rotated into the tangent plane and rescaled (LAMMPS) rather than
projected (ours); the relaxation is quick-min, not FIRE; a bed handed from one
stage to the next starts without tangential histories (a resumed run has them: its
checkpoint carries LAMMPS' restart file).

A run continues the last without a new set-up (``run N pre no``: no neighbour build,
no force pass) while no command has changed anything since; every command that
changes the state or the set-up goes through ``_command`` and marks the next run for
a set-up (a new plate speed excepted: the plate's region reads its variable at every
step). The wall-force record is kept across such runs, each run's mean the
difference of its running means; it holds the floor's and the plate's summed forces,
the side walls' only where asked (``side_wall_forces``). On the standard bed this
brought the backend from 1.29x / 1.34x to 1.08x / 1.15x of a plain LAMMPS deck on 1 / 2
ranks (20 000 steps; benchmarks/HISTORY.md, "Where the LAMMPS backend's time goes").

Under MPI (``mpirun -np N``) every rank runs the same Python and holds the same
gathered arrays (LAMMPS' gathers are collective), so every rank takes the same
decisions; only rank 0 writes files (:func:`is_root`).
"""

from __future__ import annotations

import ctypes
import math
import os
import re
import sys
import tempfile
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from ..geometry import touching_pairs
from ..io.lammps_files import ParticleFrame, write_data
from .contact import ContactLaw, ContactMaterial, effective_moduli, tsuji_alpha
from .types import (Box, EngineCheckpoint, EngineSettings, ParticleState, RunStats,
                    SimulationMeasures)
from .errors import NonFiniteStateError, ParticleEscapedError

__all__ = ["LammpsSimulation", "LammpsUnavailableError", "lammps_available", "is_root",
           "world_size", "finish_ranks", "INSTALL_HINT"]

INSTALL_HINT = 'pip install "virtualwheel[lammps]"'
QUENCH_CHECK_STEPS = 20
"""Relaxation on LAMMPS (``quench``): quick-min, the power checked every this many
steps (LAMMPS has FIRE only as a minimiser, which its granular pair styles, with
their contact histories, do not support; viscous damping would brake free fall)."""
PROCESSOR_GRID = "* * 1"
"""How LAMMPS splits the mould among the ranks: a grid in x and y that LAMMPS
chooses, one layer in z (the box reaches far above the bed for the pour and the
plate: a cut in z would leave ranks with nothing)."""
BOX_MARGIN = 0.05
"""The LAMMPS box reaches this share of the mould side beyond each side wall (its
boundaries are fixed: an atom that leaves it is lost, which is an error here)."""
PLATE_FIX, FLOOR_FIX, XWALL_FIX, YWALL_FIX = "vwplate", "vwfloor", "vwxwall", "vwywall"
WALL_COMPUTES = {FLOOR_FIX: "vwfl", PLATE_FIX: "vwpl", XWALL_FIX: "vwxw", YWALL_FIX: "vwyw"}
"""Each wall fix and the compute that sums its z force on the particles."""
CONTACT_FZ = 4
"""Column (1-based) of the z force on the particle in a granular wall's contacts array."""
FORCE_RECORD_FIX = "vwavg"
"""The fix that averages the walls' computes over the steps of the runs (ave/time)."""
RESTART_ELSEWHERE = "vw-restart-on-rank-0"
"""The restart file's name on ranks other than 0: LAMMPS opens it on rank 0 alone."""
FLAG_GROUP = "vwflag"
"""Group (and atom variable) through which the ranks agree on a flag (any_rank)."""


class LammpsUnavailableError(RuntimeError):
    """LAMMPS with GRANULAR is not installed."""


def _load_lammps():
    """The lammps module, with the venv's MPI library preloaded (its Python module
    finds ``libmpi.so.12`` only on the loader path otherwise)."""
    lib = Path(sys.prefix) / "lib" / "libmpi.so.12"
    if lib.exists():
        ctypes.CDLL(str(lib), mode=ctypes.RTLD_GLOBAL)
    try:
        import lammps  # noqa: PLC0415  (optional, GPL: imported only when asked for)
    except ImportError:
        raise LammpsUnavailableError(
            f"--engine lammps needs LAMMPS with its GRANULAR package: {INSTALL_HINT}") from None
    return lammps


def lammps_available() -> bool:
    try:
        _load_lammps()
    except (LammpsUnavailableError, OSError):
        return False
    return True


def is_root() -> bool:
    """True on MPI rank 0, or without MPI."""
    for name in ("PMI_RANK", "OMPI_COMM_WORLD_RANK"):
        if name in os.environ:
            return os.environ[name] == "0"
    return True


def world_size() -> int:
    """The number of MPI ranks this process runs among (1 without MPI)."""
    for name in ("PMI_SIZE", "OMPI_COMM_WORLD_SIZE"):
        if name in os.environ:
            return int(os.environ[name])
    return 1


def finish_ranks() -> None:
    """At the end of a command run as MPI ranks, on every rank: wait until all ranks
    are here (MPI_Finalize is collective), so that no rank ends the job while rank 0
    still writes the files."""
    if world_size() > 1:
        _load_lammps().lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"]).finalize()


TSUJI_FIT = (1.2728, -4.2783, 11.087, -22.348, 27.467, -18.022, 4.8218)
"""LAMMPS' ``damping tsuji``: alpha(e) = sum_k c_k e^k, Tsuji et al.'s polynomial fit."""


def lammps_restitution(restitution: float) -> float:
    """The e to give LAMMPS' ``damping tsuji`` so that it damps as the embedded engine
    does. Both engines damp by eta_n = alpha sqrt(m* k_n); the embedded engine solves
    alpha from e exactly (contact.tsuji_alpha), LAMMPS takes it from TSUJI_FIT, which
    at e = 0.5 gives alpha = 0.341 instead of 0.571, and a rebound of 0.646 (measured
    in both engines: tests/test_lammps_engine.py). So LAMMPS is handed the e' whose
    fitted alpha is the exact one (e' = 0.297 for e = 0.5)."""
    alpha = tsuji_alpha(restitution)
    if alpha == 0.0:
        return 1.0

    def fit(e: float) -> float:
        return sum(c * e ** k for k, c in enumerate(TSUJI_FIT)) - alpha

    if fit(0.0) < 0.0:
        raise ValueError(f"restitution {restitution!r}: damping beyond what LAMMPS' tsuji fit "
                         f"reaches (alpha {alpha:.3f} > {TSUJI_FIT[0]})")
    return float(brentq(fit, 0.0, 1.0, xtol=1e-12))


def wall_material_for_lammps(law: ContactLaw) -> ContactMaterial:
    """The material to give LAMMPS' wall fixes so that they act with the E* and G* of
    the particle against the wall's own material.

    A granular wall fix of LAMMPS takes one E and nu and treats the wall as a body
    of that same material: E* = E / (2 (1 - nu²)), G* = E / (4 (2 - nu) (1 + nu))
    (GRANULAR's mix_stiffnessE_wall, mix_stiffnessG_wall). The E and nu returned
    here give the two-material E* and G* exactly: G*/E* = (1 - nu)/(2 (2 - nu))
    fixes nu, then E* fixes E. For a wall of the particles' material they are that
    material's own."""
    e_star, g_star = effective_moduli(law.particle, law.wall)
    r = g_star / e_star
    nu = (4.0 * r - 1.0) / (2.0 * r - 1.0)
    return ContactMaterial(2.0 * (1.0 - nu * nu) * e_star, nu)


def granular_model(law: ContactLaw, wall: bool = False) -> str:
    """The LAMMPS granular model string of ``law`` (particle-particle or -wall)."""
    mat = wall_material_for_lammps(law) if wall else law.particle
    e_star, g_star = effective_moduli(law.particle, law.wall if wall else law.particle)
    x_gt = math.sqrt(4.0 * g_star / e_star)
    mu = law.wall_friction if wall else law.friction
    e = lammps_restitution(law.restitution)
    return (f"hertz/material {mat.youngs_modulus!r} {e!r} {mat.poisson_ratio!r} "
            f"tangential mindlin NULL {x_gt!r} {mu!r} damping tsuji limit_damping")


class LammpsSimulation(SimulationMeasures):
    """One DEM run on LAMMPS, with the methods the packing and compression stages
    use of :class:`~virtualwheel.dem.engine.Simulation`. Arrays read from it
    (``x``, ``v``, ``radius`` ...) are gathered copies, ordered as ``ids``; they are
    read-only: change the state through the methods."""

    def __init__(self, box: Box, law: ContactLaw, density: float, dt: float,
                 settings: EngineSettings, side_wall_forces: bool = False):
        """``side_wall_forces``: record the side walls' vertical force too (their
        ``contacts`` arrays and sums cost ~5 % of a step, and no stage reads them: the
        tests of the bed's force balance do); without it ``RunStats`` holds NaN."""
        if law.cohesion > 0.0:
            raise ValueError(f"cohesion {law.cohesion!r} J/m²: the embedded engine's alone "
                             "(LAMMPS' DMT model cannot keep its pull-off and limit its "
                             "damping; docs/lammps.md)")
        if law.rolling_friction > 0.0:
            raise ValueError(f"rolling friction {law.rolling_friction!r}: the embedded "
                             "engine's alone (LAMMPS' rolling sds has a fixed stiffness, "
                             "not Mindlin's; docs/lammps.md)")
        if law.sliding_rule != "lammps":
            raise ValueError(f"sliding rule {law.sliding_rule!r}: the embedded engine's "
                             "alone (LAMMPS holds spring and damper together; "
                             "docs/lammps.md)")
        lammps = _load_lammps()
        self.box = box
        self.side_wall_forces = bool(side_wall_forces)
        self.settings = settings
        self.density = float(density)
        self.time = 0.0
        self.plate_height: float | None = None
        self.plate_velocity = 0.0
        self.quench = False
        self._law = law
        self._dt = float(dt)
        self._next_id = 0
        self._core = np.zeros(0)  # grain core radius by particle id
        self._cache: dict[str, np.ndarray] | None = None
        self._set_up = False  # no command since the last run: the next needs no set-up
        self._avg_walls: tuple[str, ...] = ()  # the computes the force record averages
        self._avg_count = 0  # steps it has averaged over
        self._avg_mean: list[float] = []
        # after an exact restore, until the first run: the contact histories are in
        # LAMMPS' per-particle store, not yet in the neighbour list (only a set-up
        # moves them), and, while nothing has changed, the restart file's bytes
        self._histories_listed = True
        self._as_restored: np.ndarray | None = None
        self.lmp = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
        self._define_box()

    # ------------------------------------------------------------------ plumbing
    def _define_box(self, restart_file: str | None = None) -> None:
        """The box, the integrator, the law and the walls: a new empty box, or the box
        and particles of a restart file (which brings the pair style with its contact
        histories; the wall fixes, made anew with their IDs, take theirs back from it)."""
        box, settings = self.box, self.settings
        m = BOX_MARGIN * max(box.lx, box.ly)
        self._commands(f"""
            atom_modify map array
            processors {PROCESSOR_GRID}
        """)
        if restart_file is None:
            self._commands(f"""
                units si
                atom_style sphere
                boundary f f f
                newton off
                region vwbox block {-m!r} {box.lx + m!r} {-m!r} {box.ly + m!r} {-m!r} \
                    {box.ceiling!r}
                create_box 1 vwbox
            """)
        else:
            # newton as when the file was written (the file brings it back on); the
            # pair style given again, its settings anew: as restored, its cut-off
            # came back as zero (no neighbours, no pair forces; LAMMPS 22 Jul 2025)
            self._commands(f"""
                newton off
                read_restart {restart_file}
                pair_style granular
            """)
        self._commands(f"""
            comm_modify vel yes
            neighbor {settings.skin!r} bin
            neigh_modify delay 0 every 1 check yes
            fix vwgrav all gravity {settings.gravity!r} vector 0 0 -1
            fix vwnve all nve/sphere
            thermo_modify lost error
        """)
        self._set_law()

    def _command(self, line: str) -> None:
        """One LAMMPS command that changes the state or its set-up: the next run sets
        up again (``run ... pre yes``)."""
        self._set_up = False
        self._as_restored = None
        self.lmp.command(line)

    def _commands(self, text: str) -> None:
        for line in text.strip().splitlines():
            line = line.strip()
            if line:
                self._command(line)

    def _set_law(self) -> None:
        law = self._law
        if self.lmp.extract_global("pair_style") != "granular":
            self._command("pair_style granular")  # once: a new pair style drops histories
        self._commands(f"""
            pair_coeff * * {granular_model(law)}
            timestep {self._dt!r}
        """)
        wall = f"granular {granular_model(law, wall=True)}"
        self._drop_force_record()
        for fix, c in WALL_COMPUTES.items():  # a fix's coefficients are set when it is made
            if self.lmp.has_id("compute", c):
                self._command(f"uncompute {c}")
            if self._has_fix(fix):
                self._command(f"unfix {fix}")
        self._command(f"fix {FLOOR_FIX} all wall/gran {wall} zplane 0.0 NULL contacts")
        if self.box.side_walls:
            read = " contacts" if self.side_wall_forces else ""
            self._command(f"fix {XWALL_FIX} all wall/gran {wall} xplane 0.0 "
                          f"{self.box.lx!r}{read}")
            self._command(f"fix {YWALL_FIX} all wall/gran {wall} yplane 0.0 "
                          f"{self.box.ly!r}{read}")
        if self.plate_height is not None:
            self._sync_plate()
            self.set_plate(self.plate_height, self.plate_velocity)

    def _drop_force_record(self) -> None:
        """Unfix the force record before a compute it reads goes (LAMMPS checks the
        record's computes whenever it sets up, write_restart included)."""
        if self._has_fix(FORCE_RECORD_FIX):
            self._command(f"unfix {FORCE_RECORD_FIX}")
        self._avg_walls = ()

    def _has_fix(self, name: str) -> bool:
        return self.lmp.has_id("fix", name)

    def _invalidate(self) -> None:
        self._cache = None

    def _gathered(self) -> dict[str, np.ndarray]:
        if self._cache is None:
            n = self.lmp.get_natoms()
            if n == 0:
                z3 = np.zeros((0, 3))
                self._cache = {"ids": np.zeros(0, np.int64), "x": z3, "v": z3, "w": z3,
                               "f": z3, "radius": np.zeros(0)}
            else:
                raw = {}
                for name, kind, width in (("id", 0, 1), ("x", 1, 3), ("v", 1, 3),
                                          ("omega", 1, 3), ("f", 1, 3), ("radius", 1, 1)):
                    data = self.lmp.gather_atoms_concat(name, kind, width)
                    raw[name] = np.ctypeslib.as_array(data).reshape(n, width) if width > 1 \
                        else np.ctypeslib.as_array(data).reshape(n)
                order = np.argsort(raw["id"], kind="stable")
                self._cache = {
                    "ids": raw["id"][order].astype(np.int64) - 1, "x": raw["x"][order],
                    "v": raw["v"][order], "w": raw["omega"][order], "f": raw["f"][order],
                    "radius": raw["radius"][order].astype(float)}
            for a in self._cache.values():
                a.setflags(write=False)
        return self._cache

    # ------------------------------------------------------------------ arrays
    @property
    def count(self) -> int:
        return int(self.lmp.get_natoms())

    @property
    def ids(self) -> np.ndarray:
        return self._gathered()["ids"]

    @property
    def x(self) -> np.ndarray:
        return self._gathered()["x"]

    @property
    def v(self) -> np.ndarray:
        return self._gathered()["v"]

    @property
    def w(self) -> np.ndarray:
        return self._gathered()["w"]

    @property
    def force(self) -> np.ndarray:
        return self._gathered()["f"]

    @property
    def radius(self) -> np.ndarray:
        return self._gathered()["radius"]

    @property
    def core_radius(self) -> np.ndarray:
        return self._core[self.ids]

    # ------------------------------------------------------------------ settings
    def set_law(self, law: ContactLaw, dt: float) -> None:
        self._law = law
        self._dt = float(dt)
        self._set_law()

    def _step(self) -> int:
        return int(self.lmp.extract_global("ntimestep"))

    def _define_plate(self, height: float, velocity: float) -> None:
        """The plate: a plane region moved by ``vwpz`` (height + velocity x elapsed)."""
        dz = velocity * self._dt
        # the region reads its variable at every step: a new speed of a plate in place
        # changes nothing a run sets up (lmp.command keeps the set-up)
        self.lmp.command(f"variable vwpz equal {height!r}+({dz!r})*(step-{self._step()})")
        if not self.lmp.has_id("region", "vwplate"):
            self._command("region vwplate plane 0.0 0.0 0.0 0.0 0.0 -1.0 side in "
                          "move NULL NULL v_vwpz units box")
        if not self._has_fix(PLATE_FIX):
            self._command(f"fix {PLATE_FIX} all wall/gran/region granular "
                          f"{granular_model(self._law, wall=True)} region vwplate contacts")

    def set_plate(self, height: float | None, velocity: float = 0.0) -> None:
        self._drop_force_record()
        if self.lmp.has_id("compute", WALL_COMPUTES[PLATE_FIX]):
            self._command(f"uncompute {WALL_COMPUTES[PLATE_FIX]}")  # it reads the fix
        if self._has_fix(PLATE_FIX):
            self._command(f"unfix {PLATE_FIX}")
        self.plate_height = None if height is None else float(height)
        self.plate_velocity = float(velocity)
        if height is not None:
            self._define_plate(self.plate_height, self.plate_velocity)

    def set_plate_velocity(self, velocity: float) -> None:
        if self.plate_height is None:
            raise ValueError("there is no plate")
        self._sync_plate()
        self.plate_velocity = float(velocity)
        self._define_plate(self.plate_height, self.plate_velocity)

    def _sync_plate(self) -> None:
        if self.plate_height is not None:
            self.plate_height = float(self.lmp.extract_variable("vwpz"))

    # ------------------------------------------------------------------ particles
    def add(self, positions, radii, core_radii, velocities=None) -> np.ndarray:
        """Add particles at rest (or with ``velocities``); returns their ids."""
        positions = np.asarray(positions, dtype=float).reshape(-1, 3)
        m = len(positions)
        new_ids = np.arange(self._next_id, self._next_id + m, dtype=np.int64)
        self._create(new_ids, positions, radii, core_radii, velocities)
        self._next_id += m
        return new_ids

    def _create(self, ids: np.ndarray, positions: np.ndarray, radii, core_radii,
                velocities=None, angular_velocities=None) -> None:
        m = len(ids)
        radii = np.asarray(radii, dtype=float).reshape(m)
        core_radii = np.asarray(core_radii, dtype=float).reshape(m)
        if not (np.all(np.isfinite(positions)) and np.all(radii > 0)
                and np.all((core_radii > 0) & (core_radii <= radii))):
            raise ValueError("particles need finite positions, positive radii and "
                             "0 < core radius <= radius")
        vel = np.zeros((m, 3)) if velocities is None else \
            np.asarray(velocities, float).reshape(m, 3)
        # through a data file: the library's create_atoms crashed under MPI once the
        # run had started (LAMMPS 22 Jul 2025, PyPI); read_data ... add merge does not
        cols = {"id": np.asarray(ids, np.int64) + 1, "type": np.ones(m, np.int64),
                "x": positions[:, 0], "y": positions[:, 1], "z": positions[:, 2],
                "radius": radii, "vx": vel[:, 0], "vy": vel[:, 1], "vz": vel[:, 2]}
        if angular_velocities is not None:
            w = np.asarray(angular_velocities, float).reshape(m, 3)
            cols.update(omegax=w[:, 0], omegay=w[:, 1], omegaz=w[:, 2])
        lo, hi = self.lmp.extract_box()[:2]
        box = np.array([lo, hi], dtype=float).T
        fd, tmp = tempfile.mkstemp(prefix="vw-atoms-", suffix=".data")
        os.close(fd)
        try:
            write_data(tmp, ParticleFrame(0, box, cols), self.density)
            self._command(f"read_data {tmp} add merge")
        finally:
            os.unlink(tmp)
        top = int(np.max(ids)) + 1 if m else 0
        if top > len(self._core):
            self._core = np.concatenate([self._core, np.zeros(top - len(self._core))])
        self._core[np.asarray(ids, np.int64)] = core_radii
        self._invalidate()

    def remove(self, mask: np.ndarray) -> int:
        mask = np.asarray(mask, dtype=bool)
        if mask.shape != (self.count,):
            raise ValueError(f"mask of shape {mask.shape} for {self.count} particles")
        gone = (self.ids[mask] + 1).tolist()
        if not gone:
            return 0
        for k in range(0, len(gone), 500):
            self._command("group vwgone id " + " ".join(map(str, gone[k:k + 500])))
        self._commands("""
            delete_atoms group vwgone compress no
            group vwgone delete
        """)
        self._invalidate()
        return len(gone)

    def lift(self, speed: float) -> None:
        """Add ``speed`` (m/s) to every particle's vertical velocity (a tap)."""
        self._command(f"velocity all set NULL NULL {float(speed)!r} sum yes")
        self._invalidate()

    def stop(self) -> None:
        """Set every velocity and angular velocity to zero."""
        self._commands("""
            velocity all set 0.0 0.0 0.0
            set group all omega 0.0 0.0 0.0
        """)
        self._invalidate()

    # ------------------------------------------------------------------ running
    def _walls(self) -> list[tuple[str, str]]:
        """(wall fix, compute of its summed z force) of the walls in place."""
        walls = [(f, c) for f, c in WALL_COMPUTES.items()
                 if f == FLOOR_FIX or (f == PLATE_FIX and self.plate_height is not None)
                 or (f in (XWALL_FIX, YWALL_FIX) and self.box.side_walls
                     and self.side_wall_forces)]
        for fix, c in walls:
            if not self.lmp.has_id("compute", c):
                self._command(f"compute {c} all reduce sum f_{fix}[{CONTACT_FZ}]")
        return walls

    def _advance(self, nsteps: int, walls: list[tuple[str, str]]) -> dict[str, float]:
        """Run ``nsteps``; the mean over them of each wall's summed z force on the
        particles. While no command has changed anything since the last run, the run
        continues it without a new set-up (``pre no``: no neighbour build, no force
        pass) and the force record (a running mean since it was made) is kept, each
        run's mean its difference; otherwise the record is made anew and the run set
        up."""
        names = tuple(c for _, c in walls)
        fresh = not (self._set_up and self._avg_walls == names)
        if fresh:
            self._drop_force_record()
            self._command(f"fix {FORCE_RECORD_FIX} all ave/time 1 1 1 "
                          + " ".join(f"c_{c}" for c in names) + " ave running")
            self._avg_walls, self._avg_count = names, 0
            self._avg_mean = [0.0] * len(names)
        try:
            # the run itself is no change: lmp.command keeps the set-up
            self.lmp.command(f"run {int(nsteps)} pre {'yes' if fresh else 'no'} post no")
        except Exception as exc:  # LAMMPS raises a plain Exception with its message
            msg = str(exc)
            self._invalidate()
            self._set_up = False
            if "Lost atoms" in msg:
                raise ParticleEscapedError(f"a particle left the mould on LAMMPS ({msg}): the "
                                           "time step or the plate speed is too large") from None
            if re.search(r"\b(nan|inf)\b", msg, re.IGNORECASE):
                raise NonFiniteStateError(f"LAMMPS: {msg}") from None
            raise
        self._set_up = True
        self._histories_listed = True
        self._invalidate()
        self.time += nsteps * self._dt
        self._sync_plate()
        n0, n1 = self._avg_count, self._avg_count + int(nsteps)
        out = {}
        for k, c in enumerate(names):
            # the running mean over all n1 samples (ave/time of one value is a scalar)
            mean = float(self.lmp.extract_fix(FORCE_RECORD_FIX, 0, 0) if len(names) == 1
                         else self.lmp.extract_fix(FORCE_RECORD_FIX, 0, 1, k, 0))
            out[c] = (mean * n1 - self._avg_mean[k] * n0) / (n1 - n0)
            self._avg_mean[k] = mean
        self._avg_count = n1
        return out

    def _power(self) -> float:
        """F.v + T.w summed over the particles (gravity and walls included)."""
        n = self.count
        t = np.ctypeslib.as_array(self.lmp.gather_atoms_concat("torque", 1, 3)).reshape(n, 3)
        i = np.ctypeslib.as_array(self.lmp.gather_atoms_concat("id", 0, 1)).reshape(n)
        t = t[np.argsort(i, kind="stable")]
        return float(np.sum(self.force * self.v) + np.sum(t * self.w))

    def run(self, nsteps: int) -> RunStats:
        """Advance ``nsteps`` time steps. With ``quench``: relax by quick-min, in
        pieces of QUENCH_CHECK_STEPS steps, all motion stopped after a piece whose
        end has the power F.v + T.w negative (never after the last piece, so that a
        kinetic energy read after the call is that of the motion)."""
        if nsteps < 0:
            raise ValueError(f"cannot run {nsteps} steps")
        if self.count == 0 or nsteps == 0:
            self.time += nsteps * self._dt
            return RunStats(nsteps, 0.0, 0.0, 0.0, 0)
        walls = self._walls()
        piece = QUENCH_CHECK_STEPS if self.quench else nsteps
        total = dict.fromkeys((c for _, c in walls), 0.0)
        done = 0
        while done < nsteps:
            k = min(piece, nsteps - done)
            for c, v in self._advance(k, walls).items():
                total[c] += v * k
            done += k
            # not after the last piece: the caller's rest test must see motion, not a stop
            if self.quench and done < nsteps and self._power() < 0.0:
                self.stop()
        if not np.all(np.isfinite(self.x)):
            raise NonFiniteStateError("LAMMPS: a particle got a non-finite position")
        mean = {c: v / nsteps for c, v in total.items()}
        c = WALL_COMPUTES
        return RunStats(steps=int(nsteps), plate_force=-mean.get(c[PLATE_FIX], 0.0),
                        floor_force=mean[c[FLOOR_FIX]],
                        side_wall_vertical_force=mean.get(c[XWALL_FIX], 0.0)
                        + mean.get(c[YWALL_FIX], 0.0) if self.side_wall_forces
                        or not self.box.side_walls else math.nan, rebuilds=0)

    # ------------------------------------------------------------------ state
    def checkpoint(self, exact: bool = False) -> EngineCheckpoint:
        """The state in the embedded engine's form. ``exact`` (a resumed run's
        checkpoint; collective under MPI) adds LAMMPS' restart file, which carries the
        contact histories; without it a restored bed starts without them (a bed handed
        to the next stage). Writing the file sets the run up anew (LAMMPS migrates the
        particles), so a run that saves is not bitwise one that does not."""
        g = self._gathered()
        n = len(g["ids"])
        return EngineCheckpoint(
            ids=g["ids"].copy(), positions=g["x"].copy(), velocities=g["v"].copy(),
            angular_velocities=g["w"].copy(), radii=g["radius"].copy(),
            core_radii=self.core_radius, wall_shear=np.zeros((n, 6, 3)),
            forces=np.zeros((n, 3)), torques=np.zeros((n, 3)),
            nbr_start=np.zeros(n + 1, np.int64), nbr=np.zeros(0, np.int64),
            shear=np.zeros((0, 3)), time=self.time, next_id=self._next_id,
            plate_height=self.plate_height, plate_velocity=self.plate_velocity,
            quench=self.quench, native=self._restart_bytes() if exact else None)

    def restore(self, cp: EngineCheckpoint, exact: bool = False) -> None:
        """Continue from ``cp``: a checkpoint of either engine, its particles without
        their tangential histories; or, ``exact``, this engine's checkpoint with its
        restart file (histories, plate and time step as they were). A run resumed so
        continues as the saving run did after its save, bit for bit on the same ranks
        (tests/test_lammps_resume.py)."""
        if exact:
            if cp.native is None:
                raise ValueError("this checkpoint holds no LAMMPS restart file to restore "
                                 "exactly")
            # the plate fix made once, after the file: only a fix's first making after
            # read_restart takes its contact histories back
            self.plate_height = None
            self._read_restart_bytes(cp.native)
            if cp.plate_height is not None:
                self.set_plate(cp.plate_height, cp.plate_velocity)
            self.quench = bool(cp.quench)
            self._histories_listed = False
            self._as_restored = cp.native
            self._core = np.zeros(int(cp.ids.max()) + 1 if len(cp.ids) else 0)
            self._core[cp.ids] = cp.core_radii
        else:
            if self.count:
                self.remove(np.ones(self.count, bool))
            self._core = np.zeros(0)
            self._create(cp.ids, cp.positions, cp.radii, cp.core_radii, cp.velocities,
                         cp.angular_velocities)
        self._next_id = cp.next_id
        self.time = cp.time

    def _restart_bytes(self) -> np.ndarray:
        """LAMMPS' restart file of the state, as bytes (on rank 0; empty on the others,
        which only send their particles). Just after an exact restore: the file it
        read, while nothing has changed; otherwise a set-up first, as write_restart
        takes the histories from the neighbour list, where a set-up puts them (written
        before one, the file held none: the resumed run then went on as one without
        histories)."""
        if self._as_restored is not None:
            return self._as_restored
        if not self._histories_listed:
            self._command("run 0 post no")
            self._histories_listed = True
        if not is_root():
            self._command(f"write_restart {RESTART_ELSEWHERE}")
            return np.zeros(0, np.uint8)
        fd, tmp = tempfile.mkstemp(prefix="vw-", suffix=".restart")
        os.close(fd)
        try:
            self._command(f"write_restart {tmp}")
            return np.fromfile(tmp, dtype=np.uint8)
        finally:
            os.unlink(tmp)

    def _read_restart_bytes(self, data: np.ndarray) -> None:
        """Start over from a restart file's bytes (read by rank 0, sent to the others)."""
        self._command("clear")
        self._avg_walls = ()
        self._invalidate()
        if not is_root():
            self._define_box(restart_file=RESTART_ELSEWHERE)
            return
        fd, tmp = tempfile.mkstemp(prefix="vw-", suffix=".restart")
        os.close(fd)
        try:
            np.asarray(data, np.uint8).tofile(tmp)
            self._define_box(restart_file=tmp)
        finally:
            os.unlink(tmp)

    def any_rank(self, flag: bool) -> bool:
        """Whether ``flag`` holds on any rank, the same answer on each, through LAMMPS'
        own reduction: each rank puts the particles it owns into a group where its flag
        holds, and the group's size is summed over the ranks. A rank that owns no
        particle has no say. (A group and a variable change nothing a run sets up.)"""
        if self.lmp.extract_setting("world_size") == 1:
            return bool(flag)
        if self.lmp.has_id("group", FLAG_GROUP):
            self.lmp.command(f"group {FLAG_GROUP} clear")
        self.lmp.command(f"variable {FLAG_GROUP} atom {int(bool(flag))}")
        self.lmp.command(f"group {FLAG_GROUP} variable {FLAG_GROUP}")
        self.lmp.command(f"variable {FLAG_GROUP}n equal count({FLAG_GROUP})")
        return float(self.lmp.extract_variable(f"{FLAG_GROUP}n")) > 0.0

    def state(self) -> ParticleState:
        g = self._gathered()
        return ParticleState(ids=g["ids"].copy(), positions=g["x"].copy(),
                             velocities=g["v"].copy(), angular_velocities=g["w"].copy(),
                             radii=g["radius"].copy(), core_radii=self.core_radius,
                             time=self.time, plate_height=self.plate_height)

    def contact_pairs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        pairs, r = touching_pairs(self.x, self.radius)
        return pairs[:, 0], pairs[:, 1], r

    def close(self) -> None:
        self.lmp.close()
