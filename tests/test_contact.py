"""The contact law: Tsuji damping calibration, Hertz contact time, restitution,
cohesion, the damped time step."""

import math
from dataclasses import replace

import pytest
from scipy.special import beta

from virtualwheel.dem.contact import (WATER_SURFACE_TENSION, ContactLaw, ContactMaterial,
                                      damping_step_factor, effective_moduli,
                                      restitution_of_alpha, tsuji_alpha)

from conftest import BOND, R, RHO, make_law, make_sim

RESTITUTION_TOL = 5e-3
"""Restitution of a simulated collision at dt = 0.05 T_R: velocity Verlet with a
velocity-dependent force is first order in dt; at 0.05 T_R (~80 steps per contact)
the error measured is ~1e-3."""
CONTACT_TIME_TOL = 0.01
"""Contact time: resolved to one step in ~80 (1.2 %), plus the O(dt²) integrator error."""


@pytest.mark.parametrize("e", [0.1, 0.5, 0.9])
def test_alpha_gives_the_restitution(e):
    assert restitution_of_alpha(tsuji_alpha(e)) == pytest.approx(e, abs=1e-6)


def test_small_damping_limit_matches_liggghts_form():
    # for e -> 1 the linear-spring beta of LIGGGHTS and the exact alpha agree:
    # alpha = -sqrt(5) beta(e), beta = ln e / sqrt(ln² e + pi²)
    e = 0.99
    b = math.log(e) / math.sqrt(math.log(e) ** 2 + math.pi ** 2)
    assert tsuji_alpha(e) == pytest.approx(-math.sqrt(5) * b, rel=0.01)


def _collide(e, dt_fraction=0.05, v0=1.0):
    sim = make_sim(make_law(restitution=e), dt_fraction=dt_fraction, gravity=0.0)
    c = 20 * R
    gap = 1e-3 * R
    sim.add([[c, c, c - R - gap], [c, c, c + R + gap]], [R, R], [R / 1.06, R / 1.06],
            [[0, 0, v0], [0, 0, -v0]])
    steps = 0
    t_in = None
    while True:
        sim.run(1)
        steps += 1
        d = sim.x[1, 2] - sim.x[0, 2]
        if t_in is None and d < 2 * R:
            t_in = sim.time
        if t_in is not None and d > 2 * R:
            return sim, sim.time - t_in


@pytest.mark.parametrize("e", [0.3, 0.5, 0.8])
def test_two_sphere_restitution(e):
    sim, _ = _collide(e)
    v_out = sim.v[1, 2] - sim.v[0, 2]
    assert v_out / 2.0 == pytest.approx(e, abs=RESTITUTION_TOL)


def test_two_sphere_hertz_contact_time_and_momentum():
    v0 = 1.0
    sim, t_c = _collide(1.0, v0=v0)
    e_star, _ = effective_moduli(BOND, BOND)
    m = RHO * 4 / 3 * math.pi * R ** 3
    m_eff, r_eff, v = m / 2, R / 2, 2 * v0
    k = 4 / 3 * e_star * math.sqrt(r_eff)
    delta_max = (5 * m_eff * v * v / (4 * k)) ** 0.4
    # t_c = 2 (delta_max / v) * integral_0^1 dx / sqrt(1 - x^2.5) = (4/5) B(2/5, 1/2) delta_max / v
    t_hertz = 2 * delta_max / v * 0.4 * beta(0.4, 0.5)
    assert t_c == pytest.approx(t_hertz, rel=CONTACT_TIME_TOL)
    assert abs(sim.v[:, 2].sum()) < 1e-12  # momentum
    assert sim.v[1, 2] - sim.v[0, 2] == pytest.approx(2 * v0, rel=1e-4)  # elastic


def test_wall_restitution():
    sim = make_sim(make_law(restitution=0.5), dt_fraction=0.05, gravity=0.0)
    sim.add([[20 * R, 20 * R, R * 1.001]], [R], [R / 1.06], [[0, 0, -1.0]])
    for _ in range(100000):
        sim.run(1)
        if sim.x[0, 2] > R * 1.001:
            break
    assert sim.v[0, 2] == pytest.approx(0.5, abs=RESTITUTION_TOL)


STEEL_WALL = ContactMaterial(210e9, 0.3)
"""A wall of another material than the particle's (the mould's steel)."""


@pytest.mark.parametrize("wall", [BOND, STEEL_WALL], ids=["bond wall", "steel wall"])
def test_sphere_on_a_flat_of_another_material_is_hertz(wall):
    """A sphere hits a flat head-on, undamped: the contact time is Hertz's for a
    sphere on a half-space, E* from both materials (1/E* = (1-nu1²)/E1 + (1-nu2²)/E2),
    R* = R and m* = m (the wall is rigid in mass, elastic in its surface)."""
    law = ContactLaw(BOND, wall, restitution=1.0, friction=0.0, wall_friction=0.0)
    sim = make_sim(law, dt_fraction=0.02, gravity=0.0)  # ~170 steps in the contact
    v0, gap = 1.0, 1e-3 * R
    sim.add([[20 * R, 20 * R, R + gap]], [R], [R / 1.06], [[0, 0, -v0]])
    t_in = None
    while True:
        sim.run(1)
        if t_in is None and sim.x[0, 2] < R:
            t_in = sim.time
        if t_in is not None and sim.x[0, 2] > R:
            break
    e_star = 1.0 / ((1 - BOND.poisson_ratio ** 2) / BOND.youngs_modulus
                    + (1 - wall.poisson_ratio ** 2) / wall.youngs_modulus)
    m = RHO * 4 / 3 * math.pi * R ** 3
    k = 4 / 3 * e_star * math.sqrt(R)
    delta_max = (5 * m * v0 * v0 / (4 * k)) ** 0.4
    t_hertz = 2 * delta_max / v0 * 0.4 * beta(0.4, 0.5)
    assert sim.time - t_in == pytest.approx(t_hertz, rel=CONTACT_TIME_TOL)
    assert sim.v[0, 2] == pytest.approx(v0, rel=1e-4)  # elastic


def test_the_particle_takes_its_compliance_share_of_a_wall_approach():
    """(1 - nu²)/E of each body: bond 6.2 GPa on steel 210 GPa (both nu 0.3), by hand
    0.91/6.2 : 0.91/210, so the particle's share is 210/216.2; a wall of its own
    material takes half."""
    assert ContactLaw(BOND, STEEL_WALL).particle_share_against_wall == pytest.approx(
        210 / 216.2, rel=1e-12)
    assert ContactLaw(BOND, BOND).particle_share_against_wall == pytest.approx(0.5, rel=1e-15)


COHESION_TOL = 1e-6
"""Relative: the resting overlap against the DMT balance, after the oscillation's
amplitude has decayed by more than 1e-6 (e = 0.3, ~25 periods)."""


def test_cohesion_holds_two_spheres_at_the_dmt_overlap():
    """Two spheres at rest, touching, without gravity: the pull-off 4 pi gamma R* draws
    them together until the Hertz repulsion (4/3) E* sqrt(R*) delta^1.5 balances it,
    delta = (3 pi gamma sqrt(R*) / E*)^(2/3) (1.5e-8 m here: water's surface energy on
    the bond, R* = R / 2); momentum stays zero."""
    gamma = WATER_SURFACE_TENSION
    law = replace(make_law(restitution=0.3), cohesion=gamma)
    sim = make_sim(law, gravity=0.0)
    e_star, _ = effective_moduli(BOND, BOND)
    r_eff = R / 2
    delta_eq = (3 * math.pi * gamma * math.sqrt(r_eff) / e_star) ** (2 / 3)
    c = 20 * R
    gap = 0.05 * delta_eq  # touching, barely
    sim.add([[c, c, c - R + gap], [c, c, c + R - gap]], [R, R], [R / 1.06, R / 1.06])
    sim.run(20_000)
    delta = 2 * R - (sim.x[1, 2] - sim.x[0, 2])
    assert delta == pytest.approx(delta_eq, rel=COHESION_TOL)
    assert abs(sim.v[:, 2].sum()) < 1e-15


def test_cohesion_acts_between_particles_not_on_the_walls():
    """A sphere settling on the floor comes to the same state, bit for bit (one
    machine), with and without the particles' cohesion: the mould is released."""
    def settled(gamma):
        sim = make_sim(replace(make_law(restitution=0.3), cohesion=gamma))
        sim.add([[20 * R, 20 * R, 1.01 * R]], [R], [R / 1.06])
        sim.run(5_000)
        return sim.x.copy(), sim.v.copy()

    (x0, v0), (x1, v1) = settled(0.0), settled(WATER_SURFACE_TENSION)
    assert (x0 == x1).all() and (v0 == v1).all()


@pytest.mark.parametrize("gamma", [-0.01, math.inf, math.nan])
def test_cohesion_is_checked(gamma):
    with pytest.raises(ValueError, match="cohesion"):
        replace(make_law(), cohesion=gamma)


def test_lammps_refuses_cohesion_in_one_line():
    """LAMMPS' DMT model cannot keep its pull-off and limit its damping: the backend
    refuses the law before it starts LAMMPS (so this runs without it)."""
    from virtualwheel.dem.lammps_engine import LammpsSimulation
    from virtualwheel.dem.types import Box, EngineSettings

    law = replace(make_law(), cohesion=WATER_SURFACE_TENSION)
    with pytest.raises(ValueError, match="cohesion 0.072 J/m²: the embedded engine's alone"):
        LammpsSimulation(Box(40 * R, 40 * R, 400 * R), law, RHO, 1e-8, EngineSettings(skin=R))


@pytest.mark.parametrize("zeta", [2.0, 5.0, 20.0])
def test_explicit_damping_grows_past_two_over_dt(zeta):
    """A heavily damped mode (damping rate D = 2 zeta omega) advanced as the force loop
    does, the damping from the half-step velocity: its edge of stability approaches
    D dt = 2 as the damping dominates (2 zeta (sqrt(zeta² + 1) - zeta): 1.89 at zeta
    2, 1.98 at 5), whatever the stiffness. This is why the step shrinks as 1 / alpha."""
    edge = 2.0 * (math.sqrt(zeta * zeta + 1.0) - zeta)  # omega dt (Jury's test)
    assert 2 * zeta * edge == pytest.approx(2.0, rel=0.06)

    def amplitude(dt, steps=4000):
        x, v = 1.0, 0.0
        for _ in range(steps):
            x += dt * v
            v += -dt * (x + 2 * zeta * v)
        return math.hypot(x, v)

    assert amplitude(0.98 * edge) < 1.0
    assert amplitude(1.02 * edge) > 1e3


def test_a_lower_restitution_shortens_the_step():
    """At and above the default restitution the step is the verified fraction of the
    Rayleigh time; below it shrinks as the damping grows, alpha(0.5) / alpha(e):
    0.205 at e = 0.1 (alpha 0.571 and 2.780)."""
    assert damping_step_factor(0.5) == 1.0 and damping_step_factor(0.9) == 1.0
    assert damping_step_factor(1.0) == 1.0
    assert damping_step_factor(0.1) == pytest.approx(0.5708 / 2.7799, rel=1e-3)
    assert damping_step_factor(0.1) < damping_step_factor(0.3) < 1.0


@pytest.mark.parametrize("elastic, force, history", [
    (False, -1.0, -1.0),  # the whole -0.1 - 2 held to 1, the spring made to match it
    (True, -2.1, 0.1),    # the spring's 0.1 within the limit: it sticks, damper and all
])
def test_the_sliding_rules_by_hand(elastic, force, history):
    """One step of a spring k = 1 with damping 2 from rest, at u = 1 for dt = 0.1 and the
    limit 1: the spring stretches to 0.1, the damper gives -2. LAMMPS' rule holds the
    sum (-2.1) to the limit and sets the spring to -(F + eta u) / k = -1 (it now pushes
    along the motion); LIGGGHTS' holds the spring alone, which is within it."""
    from virtualwheel.dem.contact_force import spring_slider

    fx, fy, fz, sx, sy, sz = spring_slider(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                                           1.0, 2.0, 1.0, 0.1, elastic)
    assert (fx, fy, fz) == pytest.approx((force, 0.0, 0.0), abs=1e-15)
    assert (sx, sy, sz) == pytest.approx((history, 0.0, 0.0), abs=1e-15)


def test_the_liggghts_rule_rescales_the_spring_alone():
    """Stretched to 3 with the limit 1 (k = 1, damping 2, u = 1, dt = 0.1): LIGGGHTS'
    rule gives the limit along the spring, -1, no damping, and the spring 1."""
    from virtualwheel.dem.contact_force import spring_slider

    fx, _, _, sx, _, _ = spring_slider(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 2.9, 0.0, 0.0,
                                       1.0, 2.0, 1.0, 0.1, True)
    assert fx == pytest.approx(-1.0, abs=1e-15) and sx == pytest.approx(1.0, abs=1e-15)


def test_the_sliding_rule_is_checked_and_lammps_refuses_liggghts():
    from virtualwheel.dem.lammps_engine import LammpsSimulation
    from virtualwheel.dem.types import Box, EngineSettings

    with pytest.raises(ValueError, match="sliding rule 'coulomb'"):
        replace(make_law(), sliding_rule="coulomb")
    law = replace(make_law(), sliding_rule="liggghts")
    with pytest.raises(ValueError, match="sliding rule 'liggghts': the embedded engine's"):
        LammpsSimulation(Box(40 * R, 40 * R, 400 * R), law, RHO, 1e-8, EngineSettings(skin=R))


@pytest.mark.parametrize("rule", ["lammps", "liggghts"])
def test_a_sliding_sphere_rolls_off_at_five_sevenths_of_its_speed(rule):
    """A sphere set sliding on the floor without spin: friction slows it at mu g and
    spins it up until it rolls, at 5/7 of its speed (rigid bodies, I = 0.4 m R²), under
    either sliding rule (they differ only where the damper meets the limit)."""
    v0 = 0.01
    sim = make_sim(replace(make_law(), sliding_rule=rule))
    sim.add([[20 * R, 20 * R, R - 5.4e-10]], [R], [R / 1.06])
    sim.run(5_000)
    sim.v[0] = [v0, 0.0, 0.0]
    sim._forces_valid = False  # the velocity was set by hand
    sim.run(15_000)  # it rolls after 2 v0 / (7 mu g) = 0.58 ms, 4 000 steps
    # to 1e-6: the momentum balance about the contact point holds whatever the
    # contact's compliance; measured 1e-13
    assert sim.v[0, 0] == pytest.approx(5 / 7 * v0, rel=1e-6)
    assert R * sim.w[0, 1] == pytest.approx(5 / 7 * v0, rel=1e-6)
