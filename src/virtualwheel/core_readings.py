"""The maximum feasible compression: every reading of the paper's stop criterion.

The paper stops its press "when more than 0.5 % of the particle radius is less than
their initial grain radius". The sentence allows several readings; each is a value
computed from one contact analysis of the bed, and the press stops at the first
record where the chosen reading's value exceeds the limit (0.5 %,
``CompressionSettings.core_share_limit``). Every reading comes in two forms: over
all contacts (particle pairs and the mould's floor, side walls and plate) and over
particle pairs alone (``-pairs``; the bed's own contacts, as the paper's exported
pair contacts count them). The two forms of the first reading keep their old
names, ``all`` and ``pairs``.

A contact's plane is the radical plane of the two spheres (docs/model.md); its
distance from a particle's centre is that particle's compressed radius at the
contact. Against a wall the particle's surface gives way by its share s of the
approach delta (Hertz between two materials): its compressed radius there is
R - s delta. A particle's compressed radius rho is the smallest over its contacts
(its radius R when it touches nothing); R_g is its grain radius.

=====================  =====================================================
reading                value (stops when above the limit)
=====================  =====================================================
``all`` / ``pairs``    share of particles with rho < R_g (the model's default)
``contacts[-pairs]``   share of contacts whose plane lies inside a grain core
``radius[-pairs]``     the largest (R_g - rho) / R_g: one particle's compressed
                       radius more than 0.5 % below its grain radius
``mean-overlap[-pairs]``  the mean over particles of (R_g - rho) / R_g: the mean
                       compressed radius 0.5 % below the grain radius
=====================  =====================================================
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["CORE_CRITERIA", "CoreContacts", "core_contacts", "contact_plane_distances",
           "reading_values"]

CORE_CRITERIA = ("all", "pairs", "contacts", "contacts-pairs", "radius", "radius-pairs",
                 "mean-overlap", "mean-overlap-pairs")
"""The readings of the stop criterion (module docstring), in the order of
:func:`reading_values`."""

WALL_KINDS = ("floor", "side_walls", "plate")
"""The mould's contact kinds, in the columns of CoreContacts' wall masks."""


def contact_plane_distances(r: np.ndarray, ri: np.ndarray, rj: np.ndarray) -> np.ndarray:
    """Distances of the two centres from the radical plane of their contact (m).

    d_i = (r² + R_i² - R_j²) / (2 r), d_j = r - d_i (docs/model.md).
    """
    d_i = (r * r + ri * ri - rj * rj) / (2.0 * r)
    return np.stack([d_i, r - d_i], axis=1)


@dataclass(frozen=True)
class CoreContacts:
    """Which contacts reach a grain core, by contact kind, and every reading's value.
    Counts are particles; one particle can be reached by several kinds."""

    particles: int  # in the bed
    any: int  # reached by any contact: the criterion "all"
    pairs: int  # by a particle-particle contact
    floor: int
    side_walls: int
    plate: int
    max_overlap_ratio: float  # largest overlap / particle radius (pairs: the smaller one)
    readings: tuple[float, ...] = ()
    """The value of every reading of CORE_CRITERIA, in its order."""

    @property
    def share(self) -> float:
        """Share of the particles reached by any contact (the criterion "all")."""
        return self.any / self.particles if self.particles else 0.0

    @property
    def pair_share(self) -> float:
        """Share of the particles reached by a particle-particle contact."""
        return self.pairs / self.particles if self.particles else 0.0

    def share_of(self, criterion: str) -> float:
        """The value of the reading ``criterion`` (CORE_CRITERIA)."""
        return self.readings[CORE_CRITERIA.index(criterion)]

    def counts(self) -> dict[str, int]:
        return {"any": self.any, "pairs": self.pairs, "floor": self.floor,
                "side_walls": self.side_walls, "plate": self.plate}


def reading_values(radius: np.ndarray, core_radius: np.ndarray, i: np.ndarray,
                   j: np.ndarray, d: np.ndarray, p: np.ndarray,
                   wall_rho: np.ndarray) -> tuple[float, ...]:
    """Every reading of CORE_CRITERIA from one contact analysis.

    ``i, j``: the touching pairs, ``d`` (M, 2) their plane distances from i and j;
    ``p``: the particles touching a wall, ``wall_rho`` their compressed radii there.
    """
    n = len(radius)
    if n == 0:
        return (0.0,) * len(CORE_CRITERIA)
    rho_pairs = radius.copy()
    np.minimum.at(rho_pairs, i, d[:, 0])
    np.minimum.at(rho_pairs, j, d[:, 1])
    rho_all = rho_pairs.copy()
    np.minimum.at(rho_all, p, wall_rho)
    pair_in_core = (d[:, 0] < core_radius[i]) | (d[:, 1] < core_radius[j])
    wall_in_core = wall_rho < core_radius[p]
    n_pair, n_wall = len(i), len(p)
    values = []
    for rho in (rho_all, rho_pairs):
        values.append(float(np.mean(rho < core_radius)))
    values.append(float((pair_in_core.sum() + wall_in_core.sum()) / max(n_pair + n_wall, 1)))
    values.append(float(pair_in_core.sum() / max(n_pair, 1)))
    for rho in (rho_all, rho_pairs):
        values.append(float(np.max((core_radius - rho) / core_radius)))
    for rho in (rho_all, rho_pairs):
        values.append(float(np.mean((core_radius - rho) / core_radius)))
    return tuple(values)


def core_contacts(sim) -> CoreContacts:
    """The contacts of the simulation ``sim`` now that lie inside a particle's grain
    core, and every reading's value (module docstring). ``sim`` has the engines'
    interface (contact_pairs, wall_contacts, radius, core_radius, law)."""
    from .dem.engine import WALL_FLOOR, WALL_PLATE

    n = sim.count
    i, j, r = sim.contact_pairs()
    radius, core = sim.radius, sim.core_radius
    d = contact_plane_distances(r, radius[i], radius[j]) if len(i) else np.zeros((0, 2))
    by_pair = np.zeros(n, dtype=bool)
    by_pair[i[d[:, 0] < core[i]]] = True
    by_pair[j[d[:, 1] < core[j]]] = True
    worst = float(np.max((radius[i] + radius[j] - r) / np.minimum(radius[i], radius[j]))) \
        if len(i) else 0.0
    by_wall = np.zeros((n, len(WALL_KINDS)), dtype=bool)
    p, wl, dist = sim.wall_contacts()
    delta = radius[p] - dist
    wall_rho = radius[p] - sim.law.particle_share_against_wall * delta
    if len(p):
        reached = wall_rho < core[p]
        kind = np.where(wl == WALL_FLOOR, 0, np.where(wl == WALL_PLATE, 2, 1))
        by_wall[p[reached], kind[reached]] = True
        worst = max(worst, float(np.max(delta / radius[p])))
    hit = by_pair | by_wall.any(axis=1)
    return CoreContacts(particles=n, any=int(hit.sum()), pairs=int(by_pair.sum()),
                        floor=int(by_wall[:, 0].sum()), side_walls=int(by_wall[:, 1].sum()),
                        plate=int(by_wall[:, 2].sum()), max_overlap_ratio=worst,
                        readings=reading_values(radius, core, i, j, d, p, wall_rho))
