"""Rolling resistance (docs/model.md §4): a rolling sphere stops where rigid bodies
do and stays at rest, the couple keeps angular momentum and leaves twist, its
histories go through threads, rebuilds and exact restores; LAMMPS refuses it. In one
module, so that one test process compiles the kernels with it (without it they
compile without its code: dem/kernels.py)."""

import math
from dataclasses import replace

import numpy as np
import pytest

from virtualwheel.dem.contact import WATER_SURFACE_TENSION, effective_moduli

from conftest import BOND, R, RHO, exact_restore_goes_on_bit_for_bit, make_law, make_sim, walled_pile


ROLLING_DISTANCE_TOL = 1e-3
"""Relative: the stopping distance of a rolling sphere against the rigid-body one.
What the simulated sphere adds, the rolling spring's take-up mu_r F_n / k_t (1e-10 m
here) and the settled contact's micro-oscillation, is below 1e-4 of the 6 um; measured
3e-5."""


SETTLE_TIME = 5e-4
"""Seconds the sphere first rests on the floor (its contact's oscillation dies down)."""


def _rolled(mu_r, v0, duration):
    """A sphere settled on the floor (its Hertz overlap under its weight, 5.4e-10 m),
    set rolling along x at ``v0`` without slip: (distance, v_x, R w_y, sim) after
    ``duration`` seconds (in whole steps of the restitution's own time step)."""
    sim = make_sim(replace(make_law(restitution=0.3), rolling_friction=mu_r))
    sim.add([[20 * R, 20 * R, R - 5.4e-10]], [R], [R / 1.06])
    sim.run(round(SETTLE_TIME / sim.dt))
    steps = round(duration / sim.dt)
    x0 = sim.x[0, 0]
    sim.v[0] = [v0, 0.0, 0.0]
    sim.w[0] = [0.0, v0 / R, 0.0]
    sim._forces_valid = False  # the velocities were set by hand
    sim.run(steps)
    return sim.x[0, 0] - x0, sim.v[0, 0], R * sim.w[0, 1], sim


def test_rolling_friction_stops_a_rolling_sphere_where_rigid_bodies_do():
    """A sphere rolling on the floor meets the torque mu_r R m g: with m dv/dt = F and
    I dw/dt = -F R - mu_r R m g, rolling without slip decelerates at mu_r g / 1.4
    (I = 0.4 m R²) and stops after 1.4 v0² / (2 mu_r g), where it stays at rest (a
    rolling spring holds it; a constant torque would rock it). Without rolling
    friction it rolls on at v0."""
    mu_r, v0, g = 0.3, 0.005, 9.81
    dist, v, rw, _ = _rolled(mu_r, v0, 4.1e-3)  # it stops after 2.4 ms
    assert dist == pytest.approx(1.4 * v0 ** 2 / (2 * mu_r * g), rel=ROLLING_DISTANCE_TOL)
    assert abs(v) < 1e-12 * v0 and abs(rw) < 1e-12 * v0
    _, v, rw, _ = _rolled(0.0, v0, 1e-3)
    assert v == pytest.approx(v0, rel=1e-12) and rw == pytest.approx(v0, rel=1e-12)


def test_rolling_resistance_is_a_couple_and_leaves_twisting():
    """Two frictionless spheres held together by cohesion, without gravity; one spins
    about the line of centres and about an axis across it. The rolling resistance
    brings the spins across the line to one (its torques are equal and opposite: the
    spins' angular momentum stays, to round-off) and leaves the twist alone (the
    model resists rolling, not twisting)."""
    gamma, w0 = WATER_SURFACE_TENSION, 50.0
    law = replace(make_law(restitution=0.3, friction=0.0, wall_friction=0.0),
                  cohesion=gamma, rolling_friction=0.2)
    sim = make_sim(law, gravity=0.0)
    e_star, _ = effective_moduli(BOND, BOND)
    delta_eq = (3 * math.pi * gamma * math.sqrt(R / 2) / e_star) ** (2 / 3)
    c = 20 * R
    sim.add([[c, c, c - R + delta_eq / 2], [c, c, c + R - delta_eq / 2]], [R, R],
            [R / 1.06, R / 1.06])
    sim.run(20_000)
    sim.w[0] = [w0, 0.0, w0]
    sim._forces_valid = False
    sim.run(20_000)
    assert sim.w[:, 0] == pytest.approx([w0 / 2, w0 / 2], rel=1e-9)
    assert sim.w[:, 2] == pytest.approx([w0, 0.0], abs=1e-12 * w0)
    assert abs(sim.w[:, 0].sum() - w0) < 1e-12 * w0


@pytest.mark.parametrize("mu_r", [-0.1, math.inf, math.nan])
def test_rolling_friction_is_checked(mu_r):
    with pytest.raises(ValueError, match="rolling_friction"):
        replace(make_law(), rolling_friction=mu_r)


def test_lammps_refuses_rolling_friction_in_one_line():
    """LAMMPS' rolling sds has one fixed stiffness, not Mindlin's: refused before
    LAMMPS starts."""
    from virtualwheel.dem.lammps_engine import LammpsSimulation
    from virtualwheel.dem.types import Box, EngineSettings

    law = replace(make_law(), rolling_friction=0.1)
    with pytest.raises(ValueError, match="rolling friction 0.1: the embedded engine's alone"):
        LammpsSimulation(Box(40 * R, 40 * R, 400 * R), law, RHO, 1e-8, EngineSettings(skin=R))


def test_thread_count_gives_same_rolling_resistance():
    """The rolling torques a chunk defers to a later one arrive: the pile under the
    plate turns the same on one and on two threads, to round-off (and rolling
    resistance does act on it: without it, it turns otherwise)."""
    law = replace(make_law(), rolling_friction=0.2)
    runs = [walled_pile(threads, law) for threads in (1, 2)] + [walled_pile(2)]
    for sim in runs:
        sim.run(200)
    w1, w2, w_free = (sim.state().angular_velocities for sim in runs)
    scale = np.abs(w1).max()
    assert np.abs(w1 - w2).max() < 1e-12 * scale
    assert np.abs(w1 - w_free).max() > 1e-3 * scale


@pytest.mark.parametrize("threads", [1, 2])
def test_an_exact_restore_with_rolling_goes_on_bit_for_bit(threads):
    """As without it (tests/test_engine.py), the rolling histories of pairs and walls
    with the rest."""
    ca, cb = exact_restore_goes_on_bit_for_bit(threads, replace(make_law(),
                                                                rolling_friction=0.2))
    assert np.any(ca.roll) and np.any(ca.wall_roll)
    assert np.array_equal(ca.wall_roll, cb.wall_roll)
