"""Dressing: a single-point diamond cuts the fired wheel (docs/model.md §8, the paper's
Figure 11).

Conventions: SI units inside; the empirical dresser force (Equation 5) takes the
dressing depth in mm and the dresser's travel speed in mm/min, as fitted. The
grinding direction is +x, the wheel axis y; the top face is the wheel surface.

The wheel's top is z_top = max(z_i + R'_i); the diamond's tip reaches down to
z_d = z_top - a_dp at a cutting angle of 90°. It traverses along the wheel axis
with the dressing lead while the wheel turns, so it meets the surface in strips
one lead wide, one strip per turn, and within a strip in the grinding direction.
Its tip has the radius r_d: each pass cuts an arc, the passes leave a thread whose
ridges stand f_d² / (8 r_d) above z_d between the strips (:mod:`.diamond`; with
``diamond_thread`` off the cut is the paper's plane at z_d). Particles reaching above
the cut are visited in the order (strip of y, x). Each one is

1. entirely above the cut: removed;
2. partly above, and F_t > F_b (its bonding force): pulled out;
3. partly above, and F_b >= F_t: cut, by the thread (or flat at z_d).

With ``weakening`` (Beyond), F_b counts only the necks to particles not yet
removed, so a removal weakens its neighbours; without it, every particle keeps
its fired F_b (the paper's single pass). With ``remove_loose`` (Beyond),
particles left with no neck path to the bottom layer of the body fall out when
nothing lies above them: the exposed ones go, which may expose more, until none is
left in view. Unbonded particles inside the body (rattlers: 1.5 % of the default
A46K5V sample's fired body, 251 of 16 790) stay caged where they are.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .diamond import DresserThread, entirely_above, touches
from .firing import FiredBody, bonding_forces
from .measuring.height_map import height_map
from .units import MM, MINUTE

__all__ = [
    "ParticleState",
    "DressingSettings",
    "DressedBody",
    "DressingError",
    "dresser_force",
    "dress",
    "thread_of",
]

DEFAULT_DEPTH_PERCENT = 10.0
"""Percentual dressing depth, % of the mean grain diameter (the paper's default)."""
STANDARD_DEPTH = 0.1 * MM
"""The older studies' absolute dressing depth (0.1 mm)."""
DEFAULT_DRESSER_SPEED = 300.0 * MM / MINUTE
"""Dresser travel speed f_d, the paper's Table 1 (300 mm/min)."""
DEFAULT_LEAD = 0.19 * MM
"""Dressing lead per wheel turn, the paper's Table 1 (0.19 mm)."""
DEFAULT_DIAMOND_RADIUS = 0.38 * MM
"""Tip radius r_d of the single-point dressing diamond, m: 0.015 in (0.38 mm), a stock
tip radius of single-point dressers (the paper gives none). With the paper's lead it
leaves a thread 12 µm high (docs/model.md §8)."""
DRESSER_FORCE_COEFFICIENT = 9.631
"""Equation 5: F_t = 9.631 a_dp^-0.1992 f_d^-0.1774, N with a_dp in mm, f_d in mm/min."""
DRESSER_FORCE_DEPTH_EXPONENT = -0.1992
DRESSER_FORCE_SPEED_EXPONENT = -0.1774


class DressingError(ValueError):
    """Dressing settings that cannot be used."""


class ParticleState(IntEnum):
    """What dressing left of a particle."""

    INTACT = 0
    CUT = 1
    REMOVED = 2  # entirely above the dressing plane
    PULLED_OUT = 3  # partly above, bonding weaker than the dresser force
    LOOSE = 4  # no neck path to the body below after dressing

    @staticmethod
    def remaining(state: np.ndarray) -> np.ndarray:
        return (state == ParticleState.INTACT) | (state == ParticleState.CUT)


@dataclass(frozen=True)
class DressingSettings:
    """Settings of the dressing stage. Give the depth either absolute or in percent."""

    depth_percent: float | None = DEFAULT_DEPTH_PERCENT
    """Dressing depth in % of the mean grain diameter ("percentual dressing")."""
    depth: float | None = None
    """Absolute dressing depth, m (the older studies: 0.1 mm). Overrides depth_percent."""
    dresser_speed: float = DEFAULT_DRESSER_SPEED
    """Dresser travel speed f_d, m/s."""
    lead: float = DEFAULT_LEAD
    """Dressing lead, m: the width of one strip of the dresser's path."""
    weakening: bool = True
    """Pull-outs and removals weaken their neighbours (Beyond); off: the paper's single pass."""
    remove_loose: bool = True
    """Exposed particles with no neck path to the body below fall out (Beyond)."""
    diamond_thread: bool = True
    """The diamond's round tip leaves its thread on the cut (Beyond); off: the paper's flat
    cut at the dressing depth."""
    diamond_radius: float = DEFAULT_DIAMOND_RADIUS
    """Tip radius r_d of the dressing diamond, m (with diamond_thread)."""

    def __post_init__(self) -> None:
        if self.depth is None and self.depth_percent is None:
            raise DressingError("give a dressing depth, absolute (mm) or in % of the mean "
                                "grain diameter")
        if self.depth is not None and not (math.isfinite(self.depth) and self.depth > 0):
            raise DressingError(f"dressing depth {self.depth!r} m must be positive")
        if self.depth is None and not (0 < self.depth_percent <= 1000):
            raise DressingError(f"dressing depth {self.depth_percent!r} % of the mean grain "
                                "diameter must lie in (0, 1000]")
        for name in ("dresser_speed", "lead", "diamond_radius"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise DressingError(f"dressing {name} {v!r} must be positive")
        if self.diamond_thread and self.lead > 2.0 * self.diamond_radius:
            raise DressingError(f"dressing lead {self.lead / MM:g} mm is wider than the "
                                f"diamond's tip ({self.diamond_radius / MM:g} mm radius)")

    def depth_for(self, mean_grain_diameter: float) -> float:
        """The absolute depth a_dp (m) for a wheel of the given mean grain diameter."""
        if self.depth is not None:
            return self.depth
        return self.depth_percent / 100.0 * mean_grain_diameter

    def describe(self) -> str:
        return (f"{self.depth / MM:g} mm" if self.depth is not None
                else f"{self.depth_percent:g} %")


def dresser_force(depth: float, speed: float) -> float:
    """Dressing force F_t (N) of Equation 5; ``depth`` in m, ``speed`` in m/s."""
    if depth <= 0 or speed <= 0:
        raise DressingError("dressing depth and dresser speed must be positive")
    return (DRESSER_FORCE_COEFFICIENT * (depth / MM) ** DRESSER_FORCE_DEPTH_EXPONENT
            * (speed / (MM / MINUTE)) ** DRESSER_FORCE_SPEED_EXPONENT)


@dataclass(frozen=True)
class DressedBody:
    """The dressed wheel sample (SI units); particle arrays (N,)."""

    fired: FiredBody
    settings: DressingSettings
    depth: float  # a_dp, m
    dresser_force: float  # F_t, N
    top_height: float  # z_top before dressing, m
    cut_height: float  # z_d, m
    state: np.ndarray  # (N,) ParticleState codes (int8)
    bonding_force: np.ndarray  # (N,) N: necks to remaining particles only
    visit_order: np.ndarray  # particle indices in the order the dresser met them

    @property
    def remaining(self) -> np.ndarray:
        return ParticleState.remaining(self.state)

    def count(self, state: ParticleState) -> int:
        return int(np.sum(self.state == state))

    @property
    def thread(self) -> DresserThread:
        """The surface the diamond left (its valleys at z_d; flat without the thread)."""
        return thread_of(self.settings, self.cut_height)

    @property
    def overlap_ratio(self) -> float:
        """U_d = b_d / f_d: the diamond's width at the dressing depth, b_d = 2 sqrt(2 r_d
        a_dp - a_dp²), over the lead (NaN for the flat cut)."""
        if self.thread.flat:
            return math.nan
        r, a = self.settings.diamond_radius, min(self.depth, self.settings.diamond_radius)
        return 2.0 * math.sqrt(2.0 * r * a - a * a) / self.settings.lead

    @property
    def caps(self) -> np.ndarray:
        """The cut's valley height z_d for cut particles (inf otherwise): with
        :attr:`thread`, their cap at y is z_d + thread.rise(y)."""
        return np.where(self.state == ParticleState.CUT, self.cut_height, np.inf)


def thread_of(settings: DressingSettings, cut_height: float) -> DresserThread:
    """The diamond's cut surface with its valleys at ``cut_height`` (m)."""
    return DresserThread(valley=cut_height, lead=settings.lead,
                         tip_radius=settings.diamond_radius if settings.diamond_thread
                         else math.inf)


def _neck_csr(n: int, necks: np.ndarray, areas: np.ndarray):
    """CSR adjacency of the neck graph: (start (n+1,), neighbour, neck area)."""
    i = np.concatenate([necks[:, 0], necks[:, 1]])
    j = np.concatenate([necks[:, 1], necks[:, 0]])
    w = np.concatenate([areas, areas])
    o = np.argsort(i, kind="stable")
    start = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(i, minlength=n), out=start[1:])
    return start, j[o], w[o]


EXPOSURE_GRID_FRACTION = 0.2
"""Grid spacing / mean particle radius of the map that finds which loose particles are
exposed (seen from above)."""
MAX_EXPOSURE_ROUNDS = 50
"""Rounds of letting exposed loose particles fall out, each exposing the next."""


def _unanchored(fired: FiredBody, remaining: np.ndarray) -> np.ndarray:
    """Remaining particles with no neck path to the bottom layer (one mean radius deep)."""
    n = fired.count
    z = fired.snapshot.positions[:, 2]
    bottom = z - fired.radii <= float(np.min(z - fired.radii)) + float(np.mean(fired.radii))
    keep = (remaining[fired.necks[:, 0]] & remaining[fired.necks[:, 1]]
            & (fired.neck_radii > 0))
    e = fired.necks[keep]
    graph = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    anchored = np.zeros(label.max() + 1, dtype=bool)
    anchored[label[bottom & remaining]] = True
    return remaining & ~anchored[label]


def _falling_out(fired: FiredBody, remaining: np.ndarray, caps: np.ndarray,
                 thread: DresserThread) -> np.ndarray:
    """The unanchored particles that fall out: exposed ones, round after round."""
    free = _unanchored(fired, remaining)
    gone = np.zeros(fired.count, dtype=bool)
    snap = fired.snapshot
    spacing = EXPOSURE_GRID_FRACTION * float(np.mean(fired.radii))
    for _ in range(MAX_EXPOSURE_ROUNDS):
        if not free.any():
            break
        alive = np.flatnonzero(remaining & ~gone)
        hm = height_map(snap.positions[alive], fired.radii[alive], caps[alive], snap.side,
                        snap.side, spacing, thread=thread)
        seen = np.zeros(fired.count, dtype=bool)
        seen[alive[np.unique(hm.owner[hm.owner >= 0])]] = True
        drop = free & seen & ~gone
        if not drop.any():
            break
        gone |= drop
    return gone


def dress(fired: FiredBody, settings: DressingSettings = DressingSettings()) -> DressedBody:
    """Dress the fired body; see the module docstring."""
    snap = fired.snapshot
    pos = snap.positions
    r = fired.radii
    n = fired.count
    d_grain = 2.0 * float(np.mean(snap.grain_radii))
    depth = settings.depth_for(d_grain)
    f_t = dresser_force(depth, settings.dresser_speed)
    z_top = float(np.max(pos[:, 2] + r))
    z_d = z_top - depth
    thread = thread_of(settings, z_d)
    state = np.full(n, ParticleState.INTACT, dtype=np.int8)
    above = np.flatnonzero(touches(pos[:, 1], pos[:, 2], r, thread))
    whole = np.zeros(n, dtype=bool)
    whole[above] = entirely_above(pos[above, 1], pos[above, 2], r[above], thread)
    strip = np.floor(pos[above, 1] / settings.lead)
    order = above[np.lexsort((pos[above, 0], strip))]
    f_b = fired.bonding_force.copy()
    start, nbr, area = _neck_csr(n, fired.necks, fired.neck_radii ** 2 * np.pi)
    f_sp = fired.settings.specific_bonding_force
    for p in order:
        if whole[p]:
            state[p] = ParticleState.REMOVED
        elif f_t > f_b[p]:
            state[p] = ParticleState.PULLED_OUT
        else:
            state[p] = ParticleState.CUT
            continue
        if settings.weakening:
            s, e = start[p], start[p + 1]
            f_b[nbr[s:e]] -= f_sp * area[s:e]
    if settings.remove_loose:
        caps = np.where(state == ParticleState.CUT, z_d, np.inf)
        state[_falling_out(fired, ParticleState.remaining(state), caps,
                           thread)] = ParticleState.LOOSE
    alive = ParticleState.remaining(state)
    return DressedBody(
        fired=fired, settings=settings, depth=depth, dresser_force=f_t, top_height=z_top,
        cut_height=z_d, state=state,
        bonding_force=bonding_forces(n, fired.necks, fired.neck_radii,
                                     f_sp, alive) * alive,
        visit_order=order)
