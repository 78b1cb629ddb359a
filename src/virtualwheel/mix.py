"""The mix: what is poured into the mould (the paper's Equation 1 and Tables 1 and 2).

A :class:`Mix` joins a grain size distribution, the recipe fractions and the
materials of a wheel marking into composite particles: grain cores of radius R_g
wrapped in bond to R_p = R_g (1 + f_b/f_g)^(1/3) (Equation 1), with the
volume-weighted density of core and shell. Contacts act through the bond shell.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .dem.contact import (DEFAULT_COHESION, DEFAULT_FRICTION, DEFAULT_RESTITUTION,
                          DEFAULT_ROLLING_FRICTION, DEFAULT_SLIDING_RULE, ContactLaw,
                          ContactMaterial)
from .grains import GrainSizeDistribution, Recipe, composite_density, grain_distribution
from .spec import WheelSpec

__all__ = ["Mix", "MouldSettings", "UnmodelledBondError", "mix_of", "STEEL"]

STEEL = ContactMaterial(210e9, 0.3)
"""Structural steel, E = 210 GPa, nu = 0.3 (a handbook value, e.g. EN 1993-1-1
§3.2.6): the paper's mould is steel ("evenly distributed in a steel mould", "the
modelled metal cast") and its plate the press's steel punch."""


@dataclass(frozen=True)
class MouldSettings:
    """The mould's material: its floor, its four side walls and the press's plate."""

    youngs_modulus: float = STEEL.youngs_modulus
    """Young's modulus of the walls and the plate, Pa (steel)."""
    poisson_ratio: float = STEEL.poisson_ratio
    """Poisson's ratio of the walls and the plate (steel)."""

    def __post_init__(self) -> None:
        self.material()  # the material's own checks, with their messages

    def material(self) -> ContactMaterial:
        return ContactMaterial(self.youngs_modulus, self.poisson_ratio)


class UnmodelledBondError(ValueError):
    """The marking's bond is not the vitrified bond the model covers."""


@dataclass(frozen=True)
class Mix:
    """Composite particles of one wheel sample."""

    grains: GrainSizeDistribution
    recipe: Recipe
    grain_density: float  # kg/m³
    bond_density: float  # kg/m³
    bond: ContactMaterial
    wall: ContactMaterial
    restitution: float = DEFAULT_RESTITUTION
    friction: float = DEFAULT_FRICTION
    wall_friction: float = DEFAULT_FRICTION
    cohesion: float = DEFAULT_COHESION
    """J/m²: the coated grains' surface energy (ContactLaw.cohesion)."""
    rolling_friction: float = DEFAULT_ROLLING_FRICTION
    """-: the contacts' rolling friction mu_r (ContactLaw.rolling_friction)."""
    sliding_rule: str = DEFAULT_SLIDING_RULE
    """How a sliding contact is held (ContactLaw.sliding_rule)."""

    @property
    def particle_density(self) -> float:
        return composite_density(self.grain_density, self.bond_density, self.recipe)

    @property
    def mean_particle_diameter(self) -> float:
        """d_p,mean = d_mean (1 + f_b/f_g)^(1/3) (m)."""
        return self.grains.d_mean * self.recipe.shell_factor

    @property
    def law(self) -> ContactLaw:
        return ContactLaw(self.bond, self.wall, self.restitution, self.friction,
                          self.wall_friction, self.cohesion, self.rolling_friction,
                          self.sliding_rule)

    def sample_radii(self, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """(particle radii, grain radii) of ``n`` particles drawn with ``rng`` (m)."""
        grain_r = 0.5 * self.grains.sample(n, rng)
        return grain_r * self.recipe.shell_factor, grain_r

    def mean_particle_volume(self) -> float:
        """E[(pi/6) d_p³] (m³)."""
        return np.pi / 6.0 * self.grains.mean_cube() * self.recipe.shell_factor ** 3


def mix_of(spec: WheelSpec, recipe: Recipe | None = None,
           grains: GrainSizeDistribution | None = None,
           bond_density: float | None = None, mould: MouldSettings | None = None) -> Mix:
    """The mix of a wheel marking: its grit's sizes, its abrasive, its bond, and the
    mould it is pressed in (steel unless ``mould`` says otherwise).

    The same law acts against the walls as between particles, with the walls' own
    material in E* and G* (Hertz between two materials).
    """
    if not spec.bond.is_modelled:
        raise UnmodelledBondError(
            f"bond {spec.bond.code!r} ({spec.bond.name}) is not modelled: the model covers "
            "vitrified bonds (V) only")
    bond = ContactMaterial(spec.bond.youngs_modulus, spec.bond.poisson_ratio)
    return Mix(
        grains=grains if grains is not None else grain_distribution(spec.grit),
        recipe=recipe if recipe is not None else Recipe(),
        grain_density=spec.abrasive.density,
        bond_density=bond_density if bond_density is not None else spec.bond.density,
        bond=bond,
        wall=(mould or MouldSettings()).material(),
    )
