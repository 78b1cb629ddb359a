"""Firing: contacts become bond necks that grow, particles shrink (docs/model.md).

Conventions: SI units; arrays over particles have length N, arrays over necks
length M; a neck joins particles ``pairs[k] = (i, j)`` whose centres lie
``plane_distances[k] = (d_i, d_j)`` from their radical plane.

1. Each contact becomes a neck of initial radius a0 = sqrt(R_i² - d_i²).
   With a bond bridge (``bridge_tolerance`` t > 0; Beyond the paper): the glassy
   bond flows when fired, so a neck also joins two particles whose gap is below
   t x their mean radius R_m, and no neck starts smaller than the neck of an
   overlap t R_m (the bridge's size), a0 = max(sqrt(R_i² - d_i²), a_t). The
   radical plane of a bridged gap lies outside the spheres; its neck is the
   cylinder of bond out to that plane, paid for by the particles' mass as any neck.
2. Necks grow by grain-boundary diffusion (Equation 2): a = a0 (192 t / tau_g)^(1/6).
   A neck cannot be wider than the smaller of its particles: it is clipped there
   and counted.
3. Each particle shrinks to the radius R' that keeps its mass (Equation 4, whose
   printed form has a misplaced cube):
   (4/3) pi R³ = (4/3) pi R'³ + sum_j V_neck(R', a_j, d_j).
   The root continuous with R' = R at zero growth is the largest in
   [max_j a_j, R]; it is bracketed on a grid and bisected, for all particles at
   once. A particle whose balance has no root (many wide necks whose cylinders
   overlap) has its neck growth limited to the largest factor with a root; a neck
   takes the smaller limit of its two particles. Those particles are counted.
4. The bonding force of a particle (Equation 6): F_b = F_bsp sum_j pi a_j².
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .core_readings import contact_plane_distances
from .states.snapshot import Snapshot
from .geometry import sphere_volume, touching_pairs
from .units import HOUR, N_PER_MM2

__all__ = [
    "FiringSettings",
    "FiredBody",
    "FiringError",
    "growth_factor",
    "initial_neck_radii",
    "neck_volume",
    "mass_balance",
    "fire",
    "bonding_forces",
]

DEFAULT_FIRING_TIME = 20.0 * HOUR
"""Firing time t, the paper's Table 1 (20 h)."""
DEFAULT_DIFFUSION_TIME = 290.0 * HOUR
"""Grain-boundary diffusion property tau_g, the paper's Table 1 (290 h)."""
DEFAULT_SPECIFIC_BONDING_FORCE = 800.0 * N_PER_MM2
"""Specific bonding force F_bsp, the paper's Table 1 (800 N/mm²)."""
NECK_GROWTH_CONSTANT = 192.0
"""The constant of the grain-boundary diffusion law, Equation 2 (Coble)."""
LIMIT_BISECTION_STEPS = 40
"""Bisection steps for a particle's largest feasible growth factor (to ~1e-12 of it)."""
LIMIT_ROUNDS = 3
"""Rounds of limiting: a limited neck only helps its other particle, so one or two do."""
DEFAULT_BRIDGE_TOLERANCE = 0.003
"""The bond bridge's reach, in mean particle radii (Beyond the paper). Chosen from a
measured curve (C80K5V, n_edge 25, seed 0, dressing 10 %; docs/model.md): t = 0,
0.001, 0.003, 0.01 gives alternative grain counts at 20 % of the maximum of 883,
924, 976, 1090 /cm² (loose grains 243, 191, 148, 86) and raises the body's bonding
strength at the maximum by 0, 0.04, 0.2 and 2.6 %. The curve has no plateau; 0.003
is the largest reach that leaves the well-pressed body within its seed spread
(1.5 %), so bridges act where contacts are weak, not on the body whose necks
Table 1's specific bonding force belongs to. Its bridge neck starts at
a_t ~ sqrt(t) R = 0.055 R (0.084 R once grown)."""
MAX_BRIDGE_TOLERANCE = 0.5
"""A bridge reaching further than half a radius would join particles that a bond
shell of a few % of the radius cannot span."""
LIMITED_TOLERANCE = 1e-12
"""A neck counts as limited when it is this much (relative) below its unlimited radius."""


class FiringError(ValueError):
    """Firing settings or a bed that cannot be fired."""


@dataclass(frozen=True)
class FiringSettings:
    """Settings of the firing stage (SI units)."""

    time: float = DEFAULT_FIRING_TIME
    """Firing time t, s."""
    diffusion_time: float = DEFAULT_DIFFUSION_TIME
    """Grain-boundary diffusion property tau_g, s."""
    specific_bonding_force: float = DEFAULT_SPECIFIC_BONDING_FORCE
    """F_bsp, Pa (N per m² of neck area)."""
    bracket_points: int = 48
    """Grid points per particle on which the largest root of the mass balance is bracketed."""
    bisection_steps: int = 64
    """Bisection steps after bracketing (64 halvings reach double precision)."""
    bridge_tolerance: float = DEFAULT_BRIDGE_TOLERANCE
    """Bond bridge reach t, in mean particle radii R_m of the pair: a neck also joins
    particles whose gap is below t R_m, and none starts smaller than the neck of an
    overlap t R_m (the glassy bond flows when fired; docs/model.md, chosen there from
    a measured curve). 0: necks at contacts only, with their contact area (the paper)."""

    def __post_init__(self) -> None:
        for name in ("diffusion_time", "specific_bonding_force"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise FiringError(f"firing {name} {v!r} must be positive")
        if not (math.isfinite(self.bridge_tolerance) and 0 <= self.bridge_tolerance
                < MAX_BRIDGE_TOLERANCE):
            raise FiringError(f"bridge_tolerance {self.bridge_tolerance!r} must lie in "
                              f"[0, {MAX_BRIDGE_TOLERANCE:g}) mean particle radii")
        if not (math.isfinite(self.time) and self.time >= 0):
            raise FiringError(f"firing time {self.time!r} s must be zero or positive")
        if self.bracket_points < 4 or self.bisection_steps < 1:
            raise FiringError("bracket_points must be >= 4 and bisection_steps >= 1")

    @property
    def growth_factor(self) -> float:
        return growth_factor(self.time, self.diffusion_time)


def growth_factor(time: float, diffusion_time: float) -> float:
    """a / a0 = (192 t / tau_g)^(1/6) (Equation 2); 0 for t = 0 is read as no growth (1)."""
    if time == 0:
        return 1.0
    return (NECK_GROWTH_CONSTANT * time / diffusion_time) ** (1.0 / 6.0)


def initial_neck_radii(radii_i: np.ndarray, d_i: np.ndarray) -> np.ndarray:
    """a0 = sqrt(R_i² - d_i²); equal seen from either particle."""
    return np.sqrt(np.maximum(radii_i * radii_i - d_i * d_i, 0.0))


def bridge_neck_radii(radii_i: np.ndarray, radii_j: np.ndarray, tolerance: float
                      ) -> np.ndarray:
    """a_t: the initial neck radius of an overlap t (R_i + R_j) / 2 (module docstring)."""
    r = (radii_i + radii_j) * (1.0 - 0.5 * tolerance)
    d_i = contact_plane_distances(r, radii_i, radii_j)[:, 0]
    return initial_neck_radii(radii_i, d_i)


def bridged_pairs(snapshot: Snapshot, tolerance: float) -> tuple[np.ndarray, np.ndarray]:
    """The snapshot's contacts and its gaps below ``tolerance`` mean radii: pairs (M, 2),
    i < j, and their plane distances (M, 2)."""
    radii = np.asarray(snapshot.radii, dtype=float)
    pairs, r = touching_pairs(np.asarray(snapshot.positions, dtype=float), radii, tolerance)
    return pairs, contact_plane_distances(r, radii[pairs[:, 0]], radii[pairs[:, 1]])


def neck_volume(r_new: np.ndarray, a: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Volume of a neck on one particle's side of the contact plane (m³).

    The material inside the neck's cylinder (radius a, axis the contact normal),
    between where it leaves the new sphere (R'_n = sqrt(R'² - a²)) and the plane
    at d, that is not already sphere: pi a² (d - R'_n) - V_zone(R'; R'_n, min(d, R')).
    Zero where the new sphere covers the whole cylinder up to the plane.
    """
    rn = np.sqrt(np.maximum(r_new * r_new - a * a, 0.0))
    z2 = np.minimum(d, r_new)
    zone = np.where(z2 > rn, np.pi * (r_new * r_new * (z2 - rn) - (z2 ** 3 - rn ** 3) / 3.0), 0.0)
    return np.maximum(np.pi * a * a * (d - rn) - zone, 0.0)


@dataclass(frozen=True)
class _Sides:
    """Each neck seen from each of its two particles: owner, neck radius, plane distance."""

    owner: np.ndarray  # (2M,) particle index
    a: np.ndarray  # (2M,) m
    d: np.ndarray  # (2M,) m

    @staticmethod
    def of(pairs: np.ndarray, a: np.ndarray, plane_distances: np.ndarray) -> "_Sides":
        return _Sides(owner=pairs.T.ravel(), a=np.concatenate([a, a]),
                      d=plane_distances.T.ravel())


def mass_balance(r_new: np.ndarray, radii: np.ndarray, sides: _Sides) -> np.ndarray:
    """Relative residual (V_old - V_sphere(R') - sum V_neck) / V_old per particle."""
    necks = np.bincount(sides.owner, weights=neck_volume(r_new[sides.owner], sides.a, sides.d),
                        minlength=len(radii))
    return (sphere_volume(radii) - sphere_volume(r_new) - necks) / sphere_volume(radii)


def _balance_on_grid(radii: np.ndarray, sides: _Sides, lo: np.ndarray, points: int,
                     which: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The residual on a grid lo..R for the particles ``which``: (grid (P, K), residual (P, K))."""
    frac = np.linspace(0.0, 1.0, points)
    grid = lo[which, None] + (radii[which] - lo[which])[:, None] * frac[None, :]
    local = np.full(len(radii), -1, dtype=np.int64)
    local[which] = np.arange(len(which))
    keep = local[sides.owner] >= 0
    own = local[sides.owner[keep]]
    a, d = sides.a[keep], sides.d[keep]
    resid = np.empty_like(grid)
    v_old = sphere_volume(radii[which])
    for k in range(points):
        necks = np.bincount(own, weights=neck_volume(grid[own, k], a, d), minlength=len(which))
        resid[:, k] = (v_old - sphere_volume(grid[:, k]) - necks) / v_old
    return grid, resid


def _solve_radii(radii: np.ndarray, sides: _Sides, settings: FiringSettings
                 ) -> tuple[np.ndarray, np.ndarray]:
    """New radii (the largest root per particle) and a mask of particles with no root."""
    n = len(radii)
    r_new = radii.copy()
    lo = np.zeros(n)
    np.maximum.at(lo, sides.owner, sides.a)
    has_necks = np.zeros(n, dtype=bool)
    has_necks[sides.owner] = True
    which = np.flatnonzero(has_necks)
    no_root = np.zeros(n, dtype=bool)
    if len(which) == 0:
        return r_new, no_root
    grid, resid = _balance_on_grid(radii, sides, lo, settings.bracket_points, which)
    positive = resid > 0.0
    # the last grid point (R' = R) has residual <= 0; the root lies after the last positive point
    any_pos = positive.any(axis=1)
    last = np.where(any_pos, positive.shape[1] - 1 - np.argmax(positive[:, ::-1], axis=1), 0)
    no_root[which[~any_pos]] = True
    ok = which[any_pos]
    k = last[any_pos]
    rows = np.flatnonzero(any_pos)
    a_lo = grid[rows, k]
    a_hi = grid[rows, np.minimum(k + 1, grid.shape[1] - 1)]
    local = np.full(n, -1, dtype=np.int64)
    local[ok] = np.arange(len(ok))
    keep = local[sides.owner] >= 0
    own, a, d = local[sides.owner[keep]], sides.a[keep], sides.d[keep]
    v_old = sphere_volume(radii[ok])
    for _ in range(settings.bisection_steps):
        mid = 0.5 * (a_lo + a_hi)
        necks = np.bincount(own, weights=neck_volume(mid[own], a, d), minlength=len(ok))
        pos = v_old - sphere_volume(mid) - necks > 0.0
        a_lo = np.where(pos, mid, a_lo)
        a_hi = np.where(pos, a_hi, mid)
    r_new[ok] = 0.5 * (a_lo + a_hi)
    return r_new, no_root


def _growth_limits(radii: np.ndarray, pairs: np.ndarray, a0: np.ndarray, d: np.ndarray,
                   factor: float, which: np.ndarray, settings: FiringSettings) -> np.ndarray:
    """Per particle in ``which``: the largest growth factor in [1, factor] whose mass
    balance still has a root, all of the particle's necks grown by it."""
    lo_f = np.ones(len(which))
    hi_f = np.full(len(which), factor)
    for _ in range(LIMIT_BISECTION_STEPS):
        mid = 0.5 * (lo_f + hi_f)
        s = np.ones(len(radii))
        s[which] = mid
        # each neck grown by its owner's trial factor, seen from that owner
        sides = _Sides(owner=pairs.T.ravel(), a=np.concatenate([a0 * s[pairs[:, 0]],
                                                                a0 * s[pairs[:, 1]]]),
                       d=d.T.ravel())
        lo = np.zeros(len(radii))
        np.maximum.at(lo, sides.owner, sides.a)
        _, resid = _balance_on_grid(radii, sides, lo, settings.bracket_points, which)
        exists = (resid > 0.0).any(axis=1)
        lo_f = np.where(exists, mid, lo_f)
        hi_f = np.where(exists, hi_f, mid)
    return lo_f


@dataclass(frozen=True)
class FiredBody:
    """The fired bed (SI units). Particle arrays (N,), neck arrays (M,)."""

    snapshot: Snapshot
    settings: FiringSettings
    radii: np.ndarray  # (N,) m, after firing (R')
    necks: np.ndarray  # (M, 2) particle indices i < j
    neck_plane_distances: np.ndarray  # (M, 2) m
    initial_neck_radii: np.ndarray  # (M,) m, a0
    neck_radii: np.ndarray  # (M,) m, a after growth, clipping and limiting
    bonding_force: np.ndarray  # (N,) N, Equation 6
    growth_factor: float  # a / a0 asked for
    clipped_necks: int  # necks clipped at the smaller particle's radius
    limited_particles: int  # particles whose neck growth had to be limited
    limited_necks: int  # necks grown by less than the growth factor for that reason
    mass_balance_residual: float  # max |relative residual| over particles
    bridged_necks: int = 0  # necks across a gap (bond bridge; 0 without)
    raised_necks: int = 0  # contacts whose neck starts at the bridge size a_t (bond bridge)

    @property
    def count(self) -> int:
        return len(self.radii)

    @property
    def neck_areas(self) -> np.ndarray:
        return np.pi * self.neck_radii ** 2

    def neck_counts(self) -> np.ndarray:
        return np.bincount(self.necks.ravel(), minlength=self.count)


def bonding_forces(n: int, necks: np.ndarray, neck_radii: np.ndarray, specific_force: float,
                   alive: np.ndarray | None = None) -> np.ndarray:
    """F_b,i = F_bsp sum_j pi a_j² (Equation 6), over necks whose two particles are alive."""
    area = np.pi * neck_radii ** 2
    if alive is not None:
        area = area * (alive[necks[:, 0]] & alive[necks[:, 1]])
    return specific_force * (np.bincount(necks[:, 0], weights=area, minlength=n)
                             + np.bincount(necks[:, 1], weights=area, minlength=n))


def fire(snapshot: Snapshot, settings: FiringSettings = FiringSettings()) -> FiredBody:
    """Fire the bed of ``snapshot``; see the module docstring."""
    radii = np.asarray(snapshot.radii, dtype=float)
    pairs = np.asarray(snapshot.contacts, dtype=np.int64).reshape(-1, 2)
    d = np.asarray(snapshot.plane_distances, dtype=float).reshape(-1, 2)
    if np.any(d <= 0):
        raise FiringError("a contact plane lies at or behind a particle centre: the bed is "
                          "overlapped beyond what the neck model covers")
    tol = settings.bridge_tolerance
    if tol > 0:
        pairs, d = bridged_pairs(snapshot, tol)
    a0 = initial_neck_radii(radii[pairs[:, 0]], d[:, 0])
    gap = d[:, 0] >= radii[pairs[:, 0]]
    raised = np.zeros(len(a0), dtype=bool)
    if tol > 0:
        a_t = bridge_neck_radii(radii[pairs[:, 0]], radii[pairs[:, 1]], tol)
        raised = a0 < a_t
        a0 = np.maximum(a0, a_t)
    factor = settings.growth_factor
    cap = np.minimum(radii[pairs[:, 0]], radii[pairs[:, 1]])
    grown = a0 * factor
    clipped = grown > cap
    a = np.minimum(grown, cap)
    r_new, no_root = _solve_radii(radii, _Sides.of(pairs, a, d), settings)
    limited = np.zeros(len(radii), dtype=bool)
    for _ in range(LIMIT_ROUNDS):
        if not no_root.any():
            break
        which = np.flatnonzero(no_root)
        limited[which] = True
        s = np.full(len(radii), factor)
        s[which] = _growth_limits(radii, pairs, a0, d, factor, which, settings)
        a = np.minimum(a0 * np.minimum(s[pairs[:, 0]], s[pairs[:, 1]]), a)
        r_new, no_root = _solve_radii(radii, _Sides.of(pairs, a, d), settings)
    if no_root.any():
        raise FiringError(f"{int(no_root.sum())} particles keep no mass-balance root after "
                          "limiting their neck growth")
    resid = mass_balance(r_new, radii, _Sides.of(pairs, a, d))
    return FiredBody(
        snapshot=snapshot, settings=settings, radii=r_new, necks=pairs,
        neck_plane_distances=d, initial_neck_radii=a0, neck_radii=a,
        bonding_force=bonding_forces(len(radii), pairs, a, settings.specific_bonding_force),
        growth_factor=factor, clipped_necks=int(clipped.sum()),
        limited_particles=int(limited.sum()),
        limited_necks=int(np.sum(a < np.minimum(grown, cap) * (1 - LIMITED_TOLERANCE))),
        bridged_necks=int(gap.sum()), raised_necks=int(np.sum(raised & ~gap)),
        mass_balance_residual=float(np.max(np.abs(resid))) if len(resid) else 0.0)
