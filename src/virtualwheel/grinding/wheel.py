"""The grinding wheel's cutting grains, from a dressed sample or a measured surface
(docs/model.md §11).

A sample is a patch of the wheel's surface: L_x along the circumference (its x is
the grinding direction, as in the measures), L_y across. Its grains are spheres of
their grain radius (the abrasive, not the bond shell around it: the shell is worn
off the tip at the first contact), cut where the dresser cut them: by the diamond's
thread (:mod:`virtualwheel.diamond`), or flat (:class:`PatchGrains`). A measured
surface gives the same from its grain finder's sphere fits: a fitted tip below the
sphere's top is a flat.

The wheel's circumference pi d_s holds N = round(pi d_s / L_x) copies of patches,
their lengths stretched by pi d_s / (N L_x) (under half a patch in a wheel of
hundreds) so that they close the circle; across, as many as the workpiece's width
needs. Copies of one patch in lockstep would put the same grain on the same track
N times a revolution: each copy is instead the patch shifted across by a random
distance (periodically, over its width) and, at random, turned by 180°; by default
every copy is drawn anew. With ``distinct`` copies repeated round the wheel the
ground surface's Ra measured 1.3-1.6 µm for one (the lockstep wheel), 0.4-0.7 µm
for 8, and 0.22-0.35 µm with every copy distinct (three random patches of 120
grains, d_s 50 mm, 79 copies; tests/test_grinding_wheel.py). The outermost tip of
all the copies is at d_s / 2; only grains within the depth of cut of it can reach
the workpiece.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..diamond import cut_tips
from ..dressing import DressedBody, ParticleState
from ..measuring.wheel import AREAL_WALL_MARGIN
from ..measuring.measured_surface import SurfaceMeasures

__all__ = ["PatchGrains", "WheelGrains", "patch_of_dressed", "patch_of_measured", "wrap"]


@dataclass(frozen=True)
class PatchGrains:
    """The grains of one patch of wheel surface (SI units; arrays (G,)), x along the
    grinding direction from 0 to ``length``, y across from 0 to ``width``."""

    x: np.ndarray  # m
    y: np.ndarray  # m
    tip: np.ndarray  # m, height of the grain's highest point (on its cut where cut)
    radius: np.ndarray  # m, the grain's sphere
    flat: np.ndarray  # m, radius of the sphere's circle at the tip's height (0: not cut)
    length: float  # m
    width: float  # m
    source: str
    thread_depth: np.ndarray | None = None  # m, tip above its thread's valley (-inf: none)
    thread_phase: np.ndarray | None = None  # m, the thread's valley from the grain's centre
    diamond_radius: float = math.inf  # m, r_d of the thread (inf: flat cuts)
    lead: float = 1.0  # m, f_d of the thread

    def __post_init__(self) -> None:
        if self.thread_depth is None:
            object.__setattr__(self, "thread_depth", np.full(len(self.x), -np.inf))
        if self.thread_phase is None:
            object.__setattr__(self, "thread_phase", np.zeros(len(self.x)))
        n = {len(np.asarray(a)) for a in (self.x, self.y, self.tip, self.radius, self.flat,
                                           self.thread_depth, self.thread_phase)}
        if len(n) != 1:
            raise ValueError("patch grain arrays must have equal lengths")
        if not (self.length > 0 and self.width > 0):
            raise ValueError("a patch needs a positive length and width")

    @property
    def count(self) -> int:
        return len(self.x)


@dataclass(frozen=True)
class WheelGrains:
    """The cutting grains round a wheel (SI units; arrays (G,)): the input of
    :func:`virtualwheel.grinding.kinematics.grind`."""

    angle: np.ndarray  # rad, around the wheel in its direction of rotation
    y: np.ndarray  # m, across the workpiece from its edge
    tip_radius: np.ndarray  # m from the wheel's axis
    radius: np.ndarray  # m
    flat: np.ndarray  # m
    thread_depth: np.ndarray  # m (-inf: none)
    thread_phase: np.ndarray  # m, across, from the grain's centre
    diamond_radius: np.ndarray  # m (inf: flat)
    lead: np.ndarray  # m
    copy: np.ndarray  # (G,) the copy of a patch each grain belongs to
    diameter: float  # d_s, m
    copies: int  # copies round the circumference (times across the width)
    distinct: int  # distinct (patch, shift, turn) among them
    stretch: float  # each copy's length on the wheel / the patch's length

    @property
    def count(self) -> int:
        return len(self.angle)

    @property
    def thread(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(depth, phase, diamond radius, lead) per grain, as
        :func:`virtualwheel.grinding.kinematics.grind` takes them."""
        return self.thread_depth, self.thread_phase, self.diamond_radius, self.lead


def _flat_radius(rho: np.ndarray, centre_z: np.ndarray, tip: np.ndarray) -> np.ndarray:
    """Radius of the flat where a sphere's tip lies below its top (0 where it does not)."""
    below = np.clip(centre_z + rho - tip, 0.0, rho)
    return np.where(below > 0, np.sqrt(np.maximum(rho**2 - (rho - below) ** 2, 0.0)), 0.0)


def patch_of_dressed(dressed: DressedBody, wall_margin: float = AREAL_WALL_MARGIN
                     ) -> PatchGrains:
    """The grains of a dressed sample, less a band of ``wall_margin`` mean particle
    diameters along the mould's walls (the walls order the packing there; the areal
    parameters leave the same band out)."""
    fired = dressed.fired
    snap = fired.snapshot
    band = wall_margin * 2.0 * float(np.mean(fired.radii))
    side = snap.side - 2.0 * band
    if not side > 0:
        raise ValueError(f"the wall band of {band:.3g} m leaves no sample")
    keep = dressed.remaining.copy()
    pos = snap.positions
    inside = np.all((pos[:, :2] >= band) & (pos[:, :2] <= snap.side - band), axis=1)
    keep &= inside
    rho = snap.grain_radii[keep]
    yc, zc = pos[keep, 1], pos[keep, 2]
    cut = dressed.state[keep] == ParticleState.CUT
    thread = dressed.thread
    tip = zc + rho
    tip[cut] = cut_tips(yc[cut], zc[cut], rho[cut], thread)
    depth = np.where(cut, tip - thread.valley, -np.inf)
    phase = thread.lead * (np.floor(yc / thread.lead) + 0.5) - yc
    return PatchGrains(x=pos[keep, 0] - band, y=yc - band, tip=tip, radius=rho,
                       flat=_flat_radius(rho, zc, tip), thread_depth=depth,
                       thread_phase=phase, diamond_radius=thread.tip_radius,
                       lead=thread.lead, length=side, width=side,
                       source=f"{snap.label} ({snap.count} particles)")


def patch_of_measured(m: SurfaceMeasures) -> PatchGrains:
    """The grains a measured surface's grain finder found (sphere fits)."""
    t = m.tips
    ny, nx = m.height_map.shape
    return PatchGrains(x=np.asarray(t.x, float), y=np.asarray(t.y, float),
                       tip=np.asarray(t.tip, float), radius=np.asarray(t.radius, float),
                       flat=_flat_radius(t.radius, t.centre_z, t.tip),
                       length=nx * m.height_map.dx, width=ny * m.height_map.dy,
                       source=m.source)


def wrap(patches: list[PatchGrains], diameter: float, width: float, depth: float,
         rng: np.random.Generator, distinct: int | None = None) -> WheelGrains:
    """The wheel of ``diameter`` d_s (m) from ``patches``, covering ``width`` (m) across;
    only grains whose tips lie within ``depth`` (m; the depth of cut) of the outermost
    tip are kept. ``distinct`` copies (patch, shift across, turn; None: every copy)
    are drawn from ``rng`` and repeated round the wheel (see the module docstring)."""
    if not patches:
        raise ValueError("no patch of wheel surface to build the wheel from")
    if any(p.count == 0 for p in patches):
        raise ValueError(f"{next(p.source for p in patches if p.count == 0)}: a surface "
                         "with no grains cannot grind")
    if not (math.isfinite(diameter) and diameter > 0 and width > 0 and depth > 0):
        raise ValueError("the wheel's diameter, the width and the depth must be positive")
    if distinct is not None and not (isinstance(distinct, int) and distinct >= 1):
        raise ValueError(f"distinct copies {distinct!r}: expected an integer >= 1")
    length = patches[0].length
    if any(not math.isclose(p.length, length, rel_tol=1e-9) for p in patches):
        raise ValueError("the patches differ in length along the grinding direction")
    top = max(float(np.max(p.tip)) for p in patches)
    n_round = max(int(round(math.pi * diameter / length)), 1)
    stretch = math.pi * diameter / (n_round * length)
    rows = [int(math.ceil(width / p.width)) for p in patches]
    n_across = max(rows)
    distinct = n_round * n_across if distinct is None else distinct
    draws = [(int(rng.integers(len(patches))), float(rng.random()), bool(rng.random() < 0.5))
             for _ in range(distinct)]
    parts = {k: [] for k in ("angle", "y", "tip", "radius", "flat", "thread_depth",
                             "thread_phase", "diamond_radius", "lead", "copy")}
    copy = 0
    for i in range(n_round):
        for j in range(n_across):
            which, shift, turned = draws[(i * n_across + j) % distinct]
            p = patches[which]
            x, y = (p.length - p.x, p.width - p.y) if turned else (p.x, p.y)
            y = np.mod(y + shift * p.width, p.width) + j * p.width
            near = (p.tip >= top - depth) & (y < width + p.radius)
            parts["angle"].append(2.0 * math.pi * (i + x[near] / p.length) / n_round)
            parts["y"].append(y[near])
            parts["tip"].append(p.tip[near])
            parts["radius"].append(p.radius[near])
            parts["flat"].append(p.flat[near])
            parts["thread_depth"].append(p.thread_depth[near])
            parts["thread_phase"].append(-p.thread_phase[near] if turned
                                         else p.thread_phase[near])
            parts["diamond_radius"].append(np.full(int(near.sum()), p.diamond_radius))
            parts["lead"].append(np.full(int(near.sum()), p.lead))
            parts["copy"].append(np.full(int(near.sum()), copy))
            copy += 1
    cat = {k: np.concatenate(v) for k, v in parts.items()}
    return WheelGrains(angle=cat["angle"], y=cat["y"],
                       tip_radius=0.5 * diameter - (top - cat["tip"]), radius=cat["radius"],
                       flat=cat["flat"], thread_depth=cat["thread_depth"],
                       thread_phase=cat["thread_phase"], diamond_radius=cat["diamond_radius"],
                       lead=cat["lead"], copy=cat["copy"].astype(np.int64), diameter=diameter,
                       copies=copy, distinct=min(distinct, copy), stretch=stretch)

