"""Measuring a dressed wheel sample: every measure of the paper (docs/model.md).

Builds the height map of the dressed surface, the grain tips of the remaining
particles, and the measures for three surface depths side by side:

- standard: s = 0.1 mm (the older studies);
- alternative: s = the mean radius of the compressed and fired particles (the
  paper's "average radius of the compressed and sintered particles");
- alternative_35: s = 35 % of their mean diameter (the paper's other statement of
  the same depth, "35 % of the particle diameter", after its reference on
  protrusion heights). The paper gives both; which matches its figures is measured.

Also: bonding strength over the whole body and over the surface layer, the
achieved grain, bond and pore fractions with the structure number they match,
the cumulative grain count against depth, and the ISO 25178 areal parameters.
SI units inside.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .areal import ArealParameters, areal_parameters
from ..diamond import cut_tips
from ..dressing import DressedBody, ParticleState
from ..geometry import sphere_volume
from .layers import GrainTips, LayerMeasures, grain_count_against_depth, layer_measures
from ..spec import structure_for_grain_fraction
from .height_map import DEFAULT_SPACING_FRACTION, HeightMap, height_map
from ..units import MM

__all__ = ["MeasureSettings", "BodyFractions", "WheelMeasures", "measure", "grain_tips",
           "SURFACE_DEPTHS", "SurfaceLayers"]

STANDARD_SURFACE_DEPTH = 0.1 * MM
"""The older studies' surface depth (the paper's [16]: 0.1 mm)."""
ALTERNATIVE_DIAMETER_SHARE = 0.35
"""The second alternative depth as a share of the mean fired particle diameter (the
paper: "35 % of the particle diameter")."""
SURFACE_DEPTHS = ("standard", "alternative", "alternative_35")
"""The surface depth definitions, in the order of every table (module docstring)."""
DEPTH_CURVE_DIAMETERS = 2.0
"""The cumulative grain count is tabled to this many mean grain diameters below the top."""
DEPTH_CURVE_POINTS = 81
"""Points of the cumulative grain count curve."""
AREAL_WALL_MARGIN = 1.0
"""Band along the mould walls left out of the areal parameters, in mean particle
diameters: the walls order the packing and leave gaps down the wall that no wheel has
(measured, A46K5V: with the band Sz falls from ~8 mm, the whole bed height, to ~2.7 mm)."""


@dataclass(frozen=True)
class MeasureSettings:
    """Settings of the measures (SI units)."""

    standard_depth: float = STANDARD_SURFACE_DEPTH
    """Standard surface depth s, m."""
    alternative_depth: float | None = None
    """Alternative surface depth, m; None: the mean fired particle radius (the paper)."""
    alternative_diameter_share: float = ALTERNATIVE_DIAMETER_SHARE
    """The alternative_35 depth / the mean fired particle diameter."""
    grid_spacing_fraction: float = DEFAULT_SPACING_FRACTION
    """Height map spacing / mean grain diameter."""
    depth_curve_diameters: float = DEPTH_CURVE_DIAMETERS
    """Depth range of the cumulative grain count, in mean grain diameters."""
    areal_wall_margin: float = AREAL_WALL_MARGIN
    """Band along the mould walls left out of the areal parameters, in mean particle
    diameters (the grain measures use the whole face, as the paper)."""

    def __post_init__(self) -> None:
        for name in ("standard_depth", "grid_spacing_fraction", "depth_curve_diameters",
                     "alternative_diameter_share"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"measure {name} {v!r} must be positive")
        if not (math.isfinite(self.areal_wall_margin) and self.areal_wall_margin >= 0):
            raise ValueError(f"areal_wall_margin {self.areal_wall_margin!r} must be >= 0")
        if self.alternative_depth is not None and not self.alternative_depth > 0:
            raise ValueError(f"alternative surface depth {self.alternative_depth!r} m must be "
                             "positive")


@dataclass(frozen=True)
class BodyFractions:
    """Volume fractions of the pressed body (the recipe's material in the pressed volume)."""

    grain: float
    bond: float
    pore: float
    structure_number: float  # S = 32 - V_g / 2 (Malkin), V_g in %
    body_volume: float  # m³


class SurfaceLayers:
    """What has a ``standard``, an ``alternative`` and an ``alternative_35`` layer."""

    @property
    def layers(self) -> dict[str, LayerMeasures]:
        """The surface layers by definition name, in the order of SURFACE_DEPTHS."""
        return {name: getattr(self, name) for name in SURFACE_DEPTHS}


@dataclass(frozen=True)
class WheelMeasures(SurfaceLayers):
    """All the measures of one dressed sample."""

    settings: MeasureSettings
    height_map: HeightMap
    tips: GrainTips
    tip_particles: np.ndarray  # (G,) particle index of each tip
    standard: LayerMeasures
    alternative: LayerMeasures
    alternative_35: LayerMeasures
    mean_bonding_strength: float  # N, over every particle of the fired body
    surface_bonding_strength: dict[str, float]  # N, over each surface layer (after dressing)
    fractions: BodyFractions
    areal: ArealParameters
    depth_curve: tuple[np.ndarray, np.ndarray]  # (depths m, grains per m²)
    mean_grain_diameter: float  # m, of the sample
    mean_fired_radius: float  # m
    uncovered_nodes: int
    evaluated_region: tuple[int, int, int, int] = (0, 0, 0, 0)
    """(i0, i1, j0, j1): the height map's nodes [j0:j1, i0:i1] the areal parameters are
    computed on, the map less the band along the mould walls (areal_wall_margin)."""

    @property
    def evaluated_heights(self) -> np.ndarray:
        """The heights the areal parameters are computed on (uncovered nodes NaN)."""
        i0, i1, j0, j1 = self.evaluated_region
        return self.height_map.heights[j0:j1, i0:i1]


def grain_tips(dressed: DressedBody) -> tuple[GrainTips, np.ndarray]:
    """Tips of the remaining particles that show in the height map, and their indices."""
    snap = dressed.fired.snapshot
    alive = np.flatnonzero(dressed.remaining)
    pos = snap.positions[alive]
    r = dressed.fired.radii[alive]
    tip = pos[:, 2] + r
    cut = dressed.state[alive] == ParticleState.CUT
    tip[cut] = cut_tips(pos[cut, 1], pos[cut, 2], r[cut], dressed.thread)
    return GrainTips(x=pos[:, 0].copy(), y=pos[:, 1].copy(), tip=tip, centre_z=pos[:, 2].copy(),
                     radius=r), alive


def _fractions(dressed: DressedBody) -> BodyFractions:
    snap = dressed.fired.snapshot
    height = snap.plate_height if math.isfinite(snap.plate_height) else dressed.top_height
    volume = snap.side ** 2 * height
    grain = float(np.sum(sphere_volume(snap.grain_radii))) / volume
    bond = float(np.sum(sphere_volume(snap.radii) - sphere_volume(snap.grain_radii))) / volume
    return BodyFractions(grain=grain, bond=bond, pore=1.0 - grain - bond,
                         structure_number=structure_for_grain_fraction(grain), body_volume=volume)


def interior_region(hm: HeightMap, margin: float) -> tuple[int, int, int, int]:
    """(i0, i1, j0, j1): the nodes [j0:j1, i0:i1] at least ``margin`` from the sides of
    the map (a rectangle: the map less a band along each side)."""
    x, y = hm.x - hm.origin[0], hm.y - hm.origin[1]
    lx, ly = hm.shape[1] * hm.dx, hm.shape[0] * hm.dy
    ix = np.flatnonzero((x >= margin) & (x <= lx - margin))
    iy = np.flatnonzero((y >= margin) & (y <= ly - margin))
    if ix.size < 2 or iy.size < 2:
        raise ValueError(f"the wall margin {margin:.3g} m leaves no interior on a "
                         f"{lx:.3g} m sample")
    return int(ix[0]), int(ix[-1]) + 1, int(iy[0]), int(iy[-1]) + 1


def measure(dressed: DressedBody, settings: MeasureSettings = MeasureSettings()) -> WheelMeasures:
    """Every measure of the dressed sample; see the module docstring."""
    snap = dressed.fired.snapshot
    d_grain = 2.0 * float(np.mean(snap.grain_radii))
    r_fired = float(np.mean(dressed.fired.radii))
    alive = dressed.remaining
    hm = height_map(snap.positions[alive], dressed.fired.radii[alive], dressed.caps[alive],
                    snap.side, snap.side, settings.grid_spacing_fraction * d_grain,
                    thread=dressed.thread)
    owner = np.where(hm.owner >= 0, np.flatnonzero(alive)[np.maximum(hm.owner, 0)], -1)
    hm = HeightMap(heights=hm.heights, owner=owner, spacing=hm.spacing, origin=hm.origin)
    tips, idx = grain_tips(dressed)
    area = snap.side ** 2
    i0, i1, j0, j1 = interior_region(hm, settings.areal_wall_margin * 2.0 * r_fired)
    alt_depth = settings.alternative_depth if settings.alternative_depth is not None else r_fired
    layers = {
        "standard": layer_measures(hm, tips, settings.standard_depth, area),
        "alternative": layer_measures(hm, tips, alt_depth, area),
        "alternative_35": layer_measures(
            hm, tips, settings.alternative_diameter_share * 2.0 * r_fired, area)}
    depths = np.linspace(0.0, settings.depth_curve_diameters * d_grain, DEPTH_CURVE_POINTS)
    surf_bond = {name: float(np.mean(dressed.bonding_force[idx[lay.in_layer]]))
                 if lay.grain_count else float("nan") for name, lay in layers.items()}
    return WheelMeasures(
        settings=settings, height_map=hm, tips=tips, tip_particles=idx, **layers,
        mean_bonding_strength=float(np.mean(dressed.fired.bonding_force)),
        surface_bonding_strength=surf_bond, fractions=_fractions(dressed),
        areal=areal_parameters(hm.heights[j0:j1, i0:i1], hm.spacing),
        depth_curve=(depths, grain_count_against_depth(tips, depths, area)),
        mean_grain_diameter=d_grain, mean_fired_radius=r_fired,
        uncovered_nodes=int(np.sum(~hm.covered)), evaluated_region=(i0, i1, j0, j1))


def count_states(dressed: DressedBody) -> dict[str, int]:
    """Particles per dressing state, by name."""
    return {s.name.lower(): dressed.count(s) for s in ParticleState}
