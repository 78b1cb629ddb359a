"""Shared factories and tolerances of the test suite."""

from __future__ import annotations

import numpy as np
import pytest

from virtualwheel.dem.contact import ContactLaw, ContactMaterial
from virtualwheel.dem.engine import Box, EngineSettings, Simulation, stable_time_step

BOND = ContactMaterial(6.2e9, 0.3)
"""The paper's vitrified bond (Table 1)."""
RHO = 3690.0
"""Composite density of alumina grain + vitrified bond at 49 % / 10 % (kg/m³)."""
R = 1.7e-4
"""A grit-46 particle radius (m)."""


def make_law(restitution=0.5, friction=0.5, wall_friction=None, modulus_factor=1.0):
    mat = BOND.scaled(modulus_factor)
    return ContactLaw(mat, mat, restitution, friction,
                      friction if wall_friction is None else wall_friction)


def make_sim(law=None, box_side=40 * R, dt_fraction=0.2, gravity=9.81, threads=1,
             side_walls=True, skin=0.1 * R, **kw):
    law = law or make_law()
    dt = stable_time_step(R, RHO, law, dt_fraction)
    box = Box(box_side, box_side, box_side * 10, side_walls=side_walls)
    return Simulation(box, law, RHO, dt, EngineSettings(skin=skin, threads=threads,
                                                        gravity=gravity, **kw))


def lattice(n_side: int, spacing: float, origin, rng: np.random.Generator, jitter=0.0):
    """n_side³ points on a cubic lattice, optionally jittered (seeded)."""
    g = np.arange(n_side) * spacing
    pts = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3) + np.asarray(origin)
    return pts + jitter * spacing * (rng.random(pts.shape) - 0.5)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
