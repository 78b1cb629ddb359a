"""Grinding a workpiece with a wheel made of sample patches, and what the ground
surface and the chips measure (docs/model.md §11).

The ground surface is evaluated where the wheel's whole contact arc has passed:
the workpiece less one contact length at each end. Across the grinding direction
its profiles (one every ``PROFILE_STEP``, 0.1 mm, along it) give Ra, Rq, Rz and
Rt with the Gaussian filter and the ISO 4288 cut-off (:mod:`.roughness`); the
whole evaluated area gives the areal parameters (ISO 25178-2, :mod:`virtualwheel.measuring.areal`).
The kinematic cutting-edge count is the number of grains that cut, per area of
the wheel's surface over the workpiece's width; the chips are those of every
cutting pass (:mod:`.kinematics`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..measuring.areal import ArealParameters, areal_parameters
from .kinematics import GrindingError, GrindingSettings, GroundSurface, grind
from .roughness import ProfileRoughness, iso_cutoff, profile_roughness
from .wheel import PatchGrains, WheelGrains, wrap

__all__ = ["GrindingResult", "grind_patches", "PROFILE_STEP"]

PROFILE_STEP = 0.1e-3
"""Spacing of the profiles across the grinding direction whose roughness is averaged,
m (a tenth of a millimetre: many more than a stylus instrument's usual five)."""


@dataclass(frozen=True)
class GrindingResult:
    """A ground workpiece, its roughness and its chips (SI units)."""

    settings: GrindingSettings
    wheel: WheelGrains
    surface: GroundSurface
    evaluated: tuple[int, int]  # the columns [i0, i1) of the evaluated region
    roughness: ProfileRoughness  # across the grinding direction
    iso_cutoff: float  # m, the cut-off ISO 4288 asks for (roughness.cutoff: the one used)
    areal: ArealParameters  # of the evaluated region, about its mean plane
    kinematic_edges_per_area: float  # 1/m², grains that cut per area of wheel surface

    @property
    def equivalent_chip_thickness(self) -> float:
        return self.settings.equivalent_chip_thickness

    @property
    def mean_chip_thickness(self) -> float:
        c = self.surface.chip_thickness
        return float(np.mean(c)) if len(c) else float("nan")

    @property
    def max_chip_thickness(self) -> float:
        c = self.surface.chip_thickness
        return float(np.max(c)) if len(c) else float("nan")


def grind_patches(patches: list[PatchGrains], settings: GrindingSettings,
                  rng: np.random.Generator, distinct: int | None = None) -> GrindingResult:
    """Build the wheel from ``patches`` (:func:`.wheel.wrap`), grind the workpiece and
    measure it (see the module docstring)."""
    s = settings
    s.check_steady()
    if patches and all(p.count for p in patches):
        top = max(float(p.tip.max()) for p in patches)
        height = top - min(float(p.tip.min()) for p in patches)
        if not s.depth_of_cut < height:
            raise GrindingError(f"depth of cut {s.depth_of_cut * 1e6:g} µm is not below the "
                                f"sample's height of grain tips, {height * 1e6:.1f} µm: the "
                                "wheel's depth beyond the sample is not known")
    wheel = wrap(patches, s.kinematic_diameter, s.width, s.depth_of_cut, rng, distinct)
    surface = grind(wheel.angle, wheel.y, wheel.tip_radius, wheel.radius, wheel.flat, s,
                    thread=wheel.thread)
    ny, nx = surface.heights.shape
    edge = int(np.ceil(s.contact_length / s.grid_spacing))
    i0, i1 = edge, nx - edge
    z = surface.heights[:, i0:i1]
    step = max(int(round(PROFILE_STEP / s.grid_spacing)), 1)
    profiles = z[:, ::step].T  # across the grinding direction: one per column taken
    cutoff, asked = iso_cutoff(profiles, s.grid_spacing)
    rough = profile_roughness(profiles, s.grid_spacing, cutoff)
    area = np.pi * s.kinematic_diameter * s.width
    return GrindingResult(settings=s, wheel=wheel, surface=surface, evaluated=(i0, i1),
                          roughness=rough, iso_cutoff=asked, areal=areal_parameters(z, s.grid_spacing),
                          kinematic_edges_per_area=surface.active_grains / area)
