"""Firing (docs/model.md §6, §7): the neck law, the mass balance, the bonding force."""

import numpy as np
import pytest

from virtualwheel.compression import make_snapshot
from virtualwheel.firing import (FiringSettings, fire, growth_factor, initial_neck_radii,
                                 mass_balance, neck_volume, _Sides)
from virtualwheel.units import HOUR

R = 1.0e-4
BALANCE_TOL = 1e-12
"""Relative mass-balance residual: bisection to double precision leaves ~1e-16."""
AXES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)


def cluster(directions, a0_ratio, radius=R):
    """A particle at the origin with neighbours whose necks have a0 = a0_ratio R."""
    d = np.sqrt(1.0 - a0_ratio ** 2) * radius
    pos = np.vstack([[0.0, 0.0, 0.0], 2.0 * d * np.asarray(directions)])
    n = len(pos)
    return make_snapshot("t", None, None, 0.0, 0.0, 1.0, 1.0, np.arange(n), pos,
                         np.full(n, radius), np.full(n, radius / 1.0639))


def test_growth_factor_is_equation_2():
    assert growth_factor(20 * HOUR, 290 * HOUR) == pytest.approx((192 * 20 / 290) ** (1 / 6),
                                                                 rel=1e-15)
    assert FiringSettings().growth_factor == pytest.approx(1.5381, abs=1e-4)


def test_six_necks_shrink_as_model_md_says():
    # docs/model.md §7: six necks of a0 = 0.2 R give R'/R = 0.9987 after growth by 1.538
    fired = fire(cluster(AXES, 0.2))
    assert len(fired.necks) == 6
    assert fired.radii[0] / R == pytest.approx(0.9987, abs=1e-4)
    assert fired.mass_balance_residual < BALANCE_TOL
    assert np.allclose(fired.neck_radii, fired.growth_factor * fired.initial_neck_radii,
                       rtol=1e-14)
    assert np.allclose(fired.initial_neck_radii, 0.2 * R, rtol=1e-9)
    assert fired.limited_particles == 0 and fired.clipped_necks == 0


def test_zero_growth_keeps_every_radius():
    fired = fire(cluster(AXES, 0.3), FiringSettings(time=0.0))
    assert fired.growth_factor == 1.0
    assert np.allclose(fired.radii, R, rtol=1e-12)
    assert np.array_equal(fired.neck_radii, fired.initial_neck_radii)


def test_neck_volume_by_hand():
    # a neck whose plane is at d = R' (the sphere just reaches it): the cylinder between
    # R'_n and R' minus the spherical cap of height R' - R'_n
    r, a = 1.0, 0.6
    rn = np.sqrt(r * r - a * a)
    cap = np.pi * (r - rn) ** 2 * (3 * r - (r - rn)) / 3
    assert neck_volume(np.array([r]), np.array([a]), np.array([r]))[0] == pytest.approx(
        np.pi * a * a * (r - rn) - cap, rel=1e-14)
    # a sphere that covers the cylinder up to the plane leaves no neck
    assert neck_volume(np.array([r]), np.array([0.1]), np.array([0.5]))[0] == 0.0


def test_mass_balance_closes_on_a_random_bed(rng):
    pos = rng.random((300, 3)) * 12 * R
    radii = R * (0.9 + 0.2 * rng.random(300))
    snap = make_snapshot("t", None, None, 0.0, 0.0, 1.0, 1.0, np.arange(300), pos, radii,
                         radii / 1.0639)
    keep = np.all(snap.plane_distances > 0.3 * R, axis=1)  # the bed after the press is like this
    fired = fire(snap.__class__(**{**snap.__dict__, "contacts": snap.contacts[keep],
                                   "plane_distances": snap.plane_distances[keep]}))
    sides = _Sides.of(fired.necks, fired.neck_radii, fired.neck_plane_distances)
    assert np.max(np.abs(mass_balance(fired.radii, radii, sides))) < BALANCE_TOL
    assert np.all(fired.radii <= radii) and np.all(fired.radii > 0.8 * radii)


def test_twelve_wide_necks_have_their_growth_limited():
    # docs/model.md §7: twelve necks of a0 = 0.4 R have no root at full growth
    fcc = np.array([[1, 1, 0], [1, -1, 0], [-1, 1, 0], [-1, -1, 0], [1, 0, 1], [1, 0, -1],
                    [-1, 0, 1], [-1, 0, -1], [0, 1, 1], [0, 1, -1], [0, -1, 1],
                    [0, -1, -1]], float) / np.sqrt(2)
    fired = fire(cluster(fcc, 0.4))
    assert fired.limited_particles >= 1
    centre = np.any(fired.necks == 0, axis=1)
    assert np.all(fired.neck_radii[centre] < fired.growth_factor * fired.initial_neck_radii[centre])
    assert np.all(fired.neck_radii[centre] > fired.initial_neck_radii[centre])
    assert fired.mass_balance_residual < BALANCE_TOL


def test_bonding_force_is_equation_6():
    fired = fire(cluster(AXES, 0.2))
    a = fired.growth_factor * 0.2 * R
    f_bsp = FiringSettings().specific_bonding_force
    assert fired.bonding_force[0] == pytest.approx(f_bsp * 6 * np.pi * a * a, rel=1e-9)
    assert np.allclose(fired.bonding_force[1:], f_bsp * np.pi * a * a, rtol=1e-9)


def test_initial_neck_radius_is_the_same_from_either_side():
    ri, rj, r = 1.0, 0.7, 1.5
    di = (r * r + ri * ri - rj * rj) / (2 * r)
    assert initial_neck_radii(np.array([ri]), np.array([di]))[0] == pytest.approx(
        initial_neck_radii(np.array([rj]), np.array([r - di]))[0], rel=1e-14)


def _pair(gap_ratio, radius=R):
    """Two equal spheres whose gap is gap_ratio R (negative: an overlap)."""
    pos = np.array([[0.0, 0.0, 0.0], [(2.0 + gap_ratio) * radius, 0.0, 0.0]])
    return make_snapshot("t", None, None, 0.0, 0.0, 1.0, 1.0, np.arange(2), pos,
                         np.full(2, radius), np.full(2, radius / 1.0639))


def test_a_bond_bridge_joins_a_gap_below_its_reach_with_the_neck_of_that_overlap():
    tol = 0.01
    # an overlap t R between equal spheres: plane at R - t R / 2, a_t² = R² - (R - t R / 2)²
    a_t = np.sqrt(R ** 2 - (R - 0.5 * tol * R) ** 2)
    bridged = fire(_pair(0.5 * tol), FiringSettings(bridge_tolerance=tol))
    assert bridged.necks.tolist() == [[0, 1]] and bridged.bridged_necks == 1
    assert bridged.initial_neck_radii[0] == pytest.approx(a_t, rel=1e-12)
    assert bridged.neck_radii[0] == pytest.approx(a_t * bridged.growth_factor, rel=1e-12)
    # the bridge's bond comes out of the particles' mass: the balance closes, they shrink
    assert bridged.mass_balance_residual < BALANCE_TOL
    assert np.all(bridged.radii < R)
    # beyond the reach no neck; without a bridge a gap has none (the paper's model)
    assert len(fire(_pair(1.5 * tol), FiringSettings(bridge_tolerance=tol)).necks) == 0
    assert len(fire(_pair(0.5 * tol)).necks) == 0
    # a shallow contact starts at the bridge's size, a deep one keeps its own neck
    shallow = fire(_pair(-0.1 * tol), FiringSettings(bridge_tolerance=tol))
    assert shallow.raised_necks == 1 and shallow.bridged_necks == 0
    assert shallow.initial_neck_radii[0] == pytest.approx(a_t, rel=1e-12)
    deep_snap = _pair(-4.0 * tol)
    deep = fire(deep_snap, FiringSettings(bridge_tolerance=tol))
    assert deep.raised_necks == 0
    assert deep.initial_neck_radii[0] == pytest.approx(fire(deep_snap).initial_neck_radii[0],
                                                       rel=1e-15)
