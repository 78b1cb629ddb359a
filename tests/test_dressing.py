"""Dressing (docs/model.md §8): hand-built arrangements where every outcome is known."""

import numpy as np
import pytest

from virtualwheel.compression import make_snapshot
from virtualwheel.dressing import (DressingError, DressingSettings, ParticleState, dress,
                                   dresser_force)
from virtualwheel.diamond import DresserThread
from virtualwheel.measuring.wheel import grain_tips
from virtualwheel.firing import FiringSettings, fire
from virtualwheel.units import MM, MINUTE

R = 1.0e-4
S = ParticleState


def body(centres, f_bsp=800e6):
    pos = np.asarray(centres, float) * R
    n = len(pos)
    snap = make_snapshot("t", None, None, 0.0, 0.0, float(pos[:, 2].max() + R), 20 * R,
                         np.arange(n), pos, np.full(n, R), np.full(n, R / 1.0639))
    return fire(snap, FiringSettings(specific_bonding_force=f_bsp))


def test_dresser_force_is_equation_5():
    # a_dp = 0.1 mm, f_d = 300 mm/min: 9.631 * 0.1^-0.1992 * 300^-0.1774
    assert dresser_force(0.1 * MM, 300 * MM / MINUTE) == pytest.approx(
        9.631 * 0.1 ** -0.1992 * 300 ** -0.1774, rel=1e-12)


def three_cases(f_bsp):
    # bases B0..B4 on the floor; P2 in the hollow of B0-B1, P1 on top of P2, P3 barely
    # resting on B3 (a shallow, weak neck)
    bases = [[1.9 * k, 0, 1] for k in range(5)]
    p2 = [0.95, 0, 1 + np.sqrt(1.9 ** 2 - 0.95 ** 2)]
    p1 = [0.95, 0, p2[2] + 1.9]
    p3 = [5.7, 0, 1 + 1.98]
    return body(bases + [p2, p1, p3], f_bsp)


def test_removed_cut_and_pulled_out():
    fired = three_cases(800e6)
    z_top = fired.snapshot.positions[6, 2] + fired.radii[6]
    depth = z_top - 3.0 * R  # plane at z = 3 R: P1 wholly above, P2 and P3 partly
    f_t = dresser_force(depth, DressingSettings().dresser_speed)
    # choose F_bsp so that P3 (one shallow neck) is weaker than the dresser, P2 stronger
    a2, a3 = fired.bonding_force[5], fired.bonding_force[7]
    f_bsp = 800e6 * f_t / np.sqrt(a2 * a3)
    fired = three_cases(f_bsp)
    d = dress(fired, DressingSettings(depth=depth, depth_percent=None, diamond_thread=False))
    assert d.cut_height == pytest.approx(3.0 * R, rel=1e-9)
    assert d.state.tolist() == [S.INTACT] * 5 + [S.CUT, S.REMOVED, S.PULLED_OUT]
    # P2 keeps its necks to B0 and B1 only
    area = np.pi * fired.neck_radii ** 2
    to_bases = np.any(fired.necks == 5, axis=1) & (fired.necks.min(axis=1) < 5)
    assert d.bonding_force[5] == pytest.approx(f_bsp * area[to_bases].sum(), rel=1e-12)
    assert d.bonding_force[6] == 0.0 and d.bonding_force[7] == 0.0


def test_the_thread_cuts_under_its_valleys_and_spares_under_its_ridges():
    # two equal grains on bases, their tops half the thread's height above its valleys:
    # under a ridge (y = 0) the thread passes above the whole grain, which stays intact;
    # under a valley (y = f_d / 2) it cuts it to the crossing of the two circles. The
    # paper's flat cut takes both to the valley's height.
    half = 0.5 * DressingSettings().lead / R
    fired = body([[0, 0, 1], [5, half, 1], [0, 0, 2.9], [5, half, 2.9]], f_bsp=8000e6)
    z_top = float(np.max(fired.snapshot.positions[:, 2] + fired.radii))
    d0 = DressingSettings()
    h = DresserThread(valley=0.0, tip_radius=d0.diamond_radius, lead=d0.lead).height
    settings = DressingSettings(depth=0.5 * h, depth_percent=None)
    d = dress(fired, settings)
    assert d.cut_height == pytest.approx(z_top - 0.5 * h, rel=1e-12)
    assert d.state.tolist() == [S.INTACT, S.INTACT, S.INTACT, S.CUT]
    tips = grain_tips(d)[0].tip
    r_d, zc = settings.diamond_radius, fired.snapshot.positions[3, 2]
    # circles centred on one vertical: (z - zc)² - (z - z_d - r_d)² = R'² - r_d²
    r_f, z_d = fired.radii[3], d.cut_height
    crossing = (r_f**2 - r_d**2 + (z_d + r_d) ** 2 - zc**2) / (2 * (z_d + r_d - zc))
    assert tips[3] == pytest.approx(crossing, abs=1e-15)
    assert z_d < tips[3] < zc + r_f and tips[2] == pytest.approx(z_top)
    flat = dress(fired, DressingSettings(depth=0.5 * h, depth_percent=None,
                                         diamond_thread=False))
    assert flat.state.tolist() == [S.INTACT, S.INTACT, S.CUT, S.CUT]
    assert np.all(grain_tips(flat)[0].tip[2:] == flat.cut_height)


def weakening_arrangement(f_bsp):
    # B0 on the floor, B on B0, Q on B; W beside Q (touching Q only) is met first;
    # L hangs from W only by a shallow neck (centre distance 1.99 R), below the plane and
    # above the bottom layer
    # above the bottom layer; x from 1.1 R so that every particle lies over the sample
    return body([[5.96, 0, 1], [5.96, 0, 2.96], [4, 0, 4.92], [5.96, 0, 4.92],
                 [2.1, 0, 4.92 - np.sqrt(1.99 ** 2 - 1.9 ** 2)]], f_bsp)


@pytest.mark.parametrize("weakening, q_state", [(True, S.PULLED_OUT), (False, S.CUT)])
def test_a_pull_out_weakens_its_neighbour(weakening, q_state):
    fired = weakening_arrangement(800e6)
    wq = np.flatnonzero(np.all(np.sort(fired.necks, axis=1) == [2, 3], axis=1))[0]
    qb = np.flatnonzero(np.all(np.sort(fired.necks, axis=1) == [1, 3], axis=1))[0]
    assert fired.neck_radii[wq] == pytest.approx(fired.neck_radii[qb], rel=1e-9)
    depth = 0.4 * R
    f_t = dresser_force(depth, DressingSettings().dresser_speed)
    # W holds by a neck of area A (and L's ~0.25 A), Q by two of A; the dresser pulls 1.5 A
    f_bsp = f_t / (1.5 * np.pi * fired.neck_radii[wq] ** 2)
    d = dress(weakening_arrangement(f_bsp),
              DressingSettings(depth=depth, depth_percent=None, weakening=weakening))
    assert d.visit_order[:2].tolist() == [2, 3]  # W before Q in the grinding direction
    assert d.state[2] == S.PULLED_OUT
    assert d.state[3] == q_state
    assert d.state[4] == S.LOOSE  # hung from W only, and nothing above it
    assert d.state[0] == d.state[1] == S.INTACT


def test_a_caged_unbonded_particle_stays():
    # E1-E3 on the floor, A and B on E1 and E3, a big roof C (radius 2R) on A and B, and
    # under it D (radius R/2), touching nothing: unbonded, but nothing lets it out
    pos = np.array([[0, 0, 1], [2, 0, 1], [4, 0, 1], [0, 0, 2.95], [4, 0, 2.95],
                    [2, 0, 2.6], [2, 0, 5.15]]) * R + [3 * R, 3 * R, 0]
    radii = np.array([1, 1, 1, 1, 1, 0.5, 2]) * R
    snap = make_snapshot("t", None, None, 0.0, 0.0, 8 * R, 10 * R, np.arange(7), pos, radii,
                         radii / 1.0639)
    assert not np.any(snap.contacts == 5)
    fired = fire(snap, FiringSettings(specific_bonding_force=1e12))  # C is cut, not pulled
    d = dress(fired, DressingSettings(depth=0.1 * R, depth_percent=None))
    assert d.state[6] == S.CUT
    assert d.state[5] == S.INTACT


def test_loose_particles_stay_when_switched_off():
    d = dress(weakening_arrangement(1.0), DressingSettings(depth=0.4 * R, depth_percent=None,
                                                           remove_loose=False))
    assert d.state[4] == S.INTACT


def test_percentual_depth_is_of_the_mean_grain_diameter():
    fired = three_cases(800e6)
    d = dress(fired, DressingSettings(depth_percent=50.0))
    assert d.depth == pytest.approx(0.5 * 2 * R / 1.0639, rel=1e-12)


@pytest.mark.parametrize("kw", [dict(depth=-1e-4, depth_percent=None),
                                dict(depth=None, depth_percent=None),
                                dict(depth_percent=0.0), dict(lead=0.0),
                                dict(diamond_radius=0.05e-3)])
def test_bad_dressing_settings(kw):
    with pytest.raises(DressingError):
        DressingSettings(**kw)
