"""Measures of a measured wheel surface: the chain for a height map from a
microscope, with the same measure code as for a simulated surface.

read (states.topography) -> prepare (preprocess) -> find the grains (grain_finder) ->
the layer measures (docs/model.md) for every surface depth, the cumulative grain
count against depth, the Abbott-Firestone curve and the ISO 25178-2 parameters.

Surface depths: the standard one is MeasureSettings.standard_depth (0.1 mm); the
alternative one, for a simulated wheel the mean fired particle radius (bond shell
included), is here half the expected grain diameter, the grain radius, since a
measurement knows no bond shell (or MeasureSettings.alternative_depth if set); the
alternative_35 one is 35 % of the expected grain diameter.
Heights are measured from the bond level the grain finder found.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .areal import ArealParameters, areal_parameters, material_ratio_curve
from .wheel import DEPTH_CURVE_POINTS, MeasureSettings, SurfaceLayers
from .grain_finder import FinderSettings, find_grains
from .layers import GrainTips, LayerMeasures, grain_count_against_depth, layer_measures
from .preparation import PreprocessSettings, PreprocessStep, preprocess
from .height_map import HeightMap, MeasuredSurface

__all__ = ["SurfaceMeasures", "measure_surface"]


@dataclass(frozen=True)
class SurfaceMeasures(SurfaceLayers):
    """Everything measured on one measured surface (SI units, heights above the bond)."""

    source: str
    grain_diameter: float  # m, expected (from the grit, or given)
    steps: tuple[PreprocessStep, ...]
    height_map: HeightMap  # prepared, heights above the bond level
    tips: GrainTips
    standard: LayerMeasures
    alternative: LayerMeasures
    alternative_35: LayerMeasures
    areal: ArealParameters
    depth_curve: tuple[np.ndarray, np.ndarray]  # depths (m), grains per m²
    material_ratio: tuple[np.ndarray, np.ndarray]  # %, height (m)
    measured_fraction: float  # of the raw map


def measure_surface(surface: MeasuredSurface, grain_diameter: float,
                    measures: MeasureSettings = MeasureSettings(),
                    prep: PreprocessSettings = PreprocessSettings(),
                    finder: FinderSettings = FinderSettings()) -> SurfaceMeasures:
    """Prepare ``surface``, find its grains and measure it (see the module docstring)."""
    ready, steps = preprocess(surface, prep, grain_diameter)
    tips, bond = find_grains(ready, grain_diameter, finder)
    z = ready.heights - bond
    hm = HeightMap(heights=z, owner=np.full(z.shape, -1, np.int64), spacing=ready.spacing,
                   origin=(0.0, 0.0), spacing_y=ready.spacing_y)
    tips = GrainTips(x=tips.x, y=tips.y, tip=tips.tip - bond, centre_z=tips.centre_z - bond,
                     radius=tips.radius)
    area = hm.area
    alt = measures.alternative_depth if measures.alternative_depth is not None \
        else 0.5 * grain_diameter
    alt35 = measures.alternative_diameter_share * grain_diameter
    depths = np.linspace(0.0, measures.depth_curve_diameters * grain_diameter,
                         DEPTH_CURVE_POINTS)
    return SurfaceMeasures(
        source=surface.source, grain_diameter=float(grain_diameter), steps=steps,
        height_map=hm, tips=tips, standard=layer_measures(hm, tips, measures.standard_depth, area),
        alternative=layer_measures(hm, tips, alt, area),
        alternative_35=layer_measures(hm, tips, alt35, area),
        areal=areal_parameters(z, hm.dx, hm.dy),
        depth_curve=(depths, grain_count_against_depth(tips, depths, area)),
        material_ratio=material_ratio_curve(z), measured_fraction=surface.measured_fraction)
