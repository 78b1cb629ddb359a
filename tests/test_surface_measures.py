"""Height map, grain measures and areal parameters against hand-worked cases."""

import numpy as np
import pytest
from conftest import sphere_lattice

from virtualwheel.measuring.areal import areal_parameters, material_ratio_curve
from virtualwheel.measuring.layers import GrainTips, grain_count_against_depth, layer_measures
from virtualwheel.measuring.height_map import height_map

R = 1.0e-4


def test_one_sphere_is_exact_at_every_node():
    h = R / 40
    hm = height_map([[5 * R, 5 * R, 2 * R]], [R], None, 10 * R, 10 * R, h)
    X, Y = np.meshgrid(hm.x, hm.y)
    q = R * R - (X - 5 * R) ** 2 - (Y - 5 * R) ** 2
    inside = q >= 0
    assert np.array_equal(hm.covered, inside)
    assert np.allclose(hm.heights[inside], 2 * R + np.sqrt(q[inside]), rtol=0, atol=1e-18)
    assert np.all(hm.owner[inside] == 0) and np.all(hm.owner[~inside] == -1)
    # the upper half's volume, to grid precision (relative error ~ h / R)
    vol = np.sum(hm.heights[inside] - 2 * R) * h * h
    assert vol == pytest.approx(2 / 3 * np.pi * R ** 3, rel=h / R)


def test_a_cut_sphere_has_a_flat_top():
    h = R / 40
    cut = 2.5 * R
    hm = height_map([[5 * R, 5 * R, 2 * R]], [R], [cut], 10 * R, 10 * R, h)
    X, Y = np.meshgrid(hm.x, hm.y)
    q = R * R - (X - 5 * R) ** 2 - (Y - 5 * R) ** 2
    inside = q >= 0
    assert np.allclose(hm.heights[inside], np.minimum(2 * R + np.sqrt(q[inside]), cut),
                       rtol=0, atol=1e-18)
    flat_radius = np.sqrt(R * R - (0.5 * R) ** 2)
    flat = np.sum(hm.heights == cut) * h * h
    assert flat == pytest.approx(np.pi * flat_radius ** 2, rel=2 * h / flat_radius)


def test_the_higher_sphere_wins():
    hm = height_map([[3 * R, 3 * R, 0], [4 * R, 3 * R, 0.5 * R]], [R, R], None, 8 * R, 6 * R,
                    R / 20)
    j = np.argmin(np.abs(hm.y - 3 * R))
    i = np.argmin(np.abs(hm.x - 3.5 * R))
    assert hm.owner[j, i] == 1


def square_lattice(n):
    """n x n touching spheres of radius R (conftest.sphere_lattice), grid R / 50."""
    return sphere_lattice(n, R, R / 50)


def test_lattice_grain_count_protrusion_and_pore_volume_by_hand():
    n = 6
    hm, tips = square_lattice(n)
    s = 0.5 * R
    lay = layer_measures(hm, tips, s, area=(2 * R * n) ** 2)
    assert lay.grain_count == n * n
    assert lay.grains_per_area == pytest.approx(1 / (4 * R * R), rel=1e-12)
    assert np.allclose(lay.protrusion, s, rtol=1e-12)
    # in front of a grain, up to the next grain's tip 2R ahead, within its half-width w at
    # the bond level: the box 2R x 2w x s less one cap of height s (half of this grain's,
    # half of the next one's); the last grain of a row has half that box before the edge
    w = np.sqrt(R * R - (R - s) ** 2)
    cap = np.pi * s * s * (3 * R - s) / 3
    inner = 2 * R * 2 * w * s - cap
    last = R * 2 * w * s - cap / 2
    x = tips.x[lay.in_layer]
    expect = np.where(np.isclose(x, x.max()), last, inner)
    tol = 2 * hm.spacing / w  # a row of nodes more or less at each side of the width
    assert np.allclose(lay.pore_volume, expect, rtol=tol)
    assert lay.total_pore_volume_per_area == pytest.approx(expect.sum() / lay.area, rel=tol)


def test_only_tips_within_the_depth_count():
    hm, tips = square_lattice(4)
    tip = tips.tip.copy()
    tip[:5] -= 0.3 * R  # five grains sit lower
    tips = GrainTips(x=tips.x, y=tips.y, tip=tip, centre_z=tips.centre_z - (tips.tip - tip),
                     radius=tips.radius)
    assert layer_measures(hm, tips, 0.2 * R).grain_count == 11
    assert layer_measures(hm, tips, 0.4 * R).grain_count == 16
    curve = grain_count_against_depth(tips, np.array([0.0, 0.2 * R, 0.4 * R]), 1.0)
    assert curve.tolist() == [11, 11, 16]


def test_protrusion_spread_by_hand():
    hm, tips = square_lattice(4)
    tip = tips.tip.copy()
    tip[:8] -= 0.2 * R  # half the grains stand 0.2 R lower
    tips = GrainTips(x=tips.x, y=tips.y, tip=tip, centre_z=tips.centre_z - (tips.tip - tip),
                     radius=tips.radius)
    lay = layer_measures(hm, tips, 0.5 * R)
    # protrusions 0.5 R and 0.3 R, eight each: sample SD = 0.1 R sqrt(16 / 15)
    assert lay.protrusion_spread == pytest.approx(0.1 * R * np.sqrt(16 / 15), rel=1e-12)
    # a layer of the eight high grains alone: all at 0.1 R, no spread
    assert layer_measures(hm, tips, 0.1 * R).protrusion_spread == pytest.approx(0.0, abs=1e-20)
    one = GrainTips(x=tips.x[:1], y=tips.y[:1], tip=tips.tip[:1], centre_z=tips.centre_z[:1],
                    radius=tips.radius[:1])
    assert np.isnan(layer_measures(hm, one, 0.5 * R).protrusion_spread)  # one grain: no spread


def test_sine_surface_sa_sq():
    # z = A sin(2 pi x / lam) over whole periods: Sa = 2A/pi, Sq = A/sqrt2, Ssk = 0, Sku = 1.5
    A, lam, n = 1e-5, 1e-3, 400
    h = 4 * lam / n
    x = (np.arange(n) + 0.5) * h
    z = np.tile(A * np.sin(2 * np.pi * x / lam), (50, 1))
    p = areal_parameters(z, h)
    # 100 nodes per period: the midpoint sums of |sin| and sin² err by < 1e-3
    assert p.Sa == pytest.approx(2 * A / np.pi, rel=1e-3)
    assert p.Sq == pytest.approx(A / np.sqrt(2), rel=1e-4)
    assert p.Ssk == pytest.approx(0.0, abs=1e-6)
    assert p.Sku == pytest.approx(1.5, rel=1e-4)
    assert p.Sz == pytest.approx(2 * A, rel=1e-3)


def test_tilted_plane_sdq_sdr():
    m, h = 0.3, 1e-5
    Y, X = np.mgrid[0:40, 0:60] * h
    p = areal_parameters(m * X + 0.1 * m * Y, h)
    slope = m * np.sqrt(1 + 0.01)
    assert p.Sdq == pytest.approx(slope, rel=1e-12)
    assert p.Sdr == pytest.approx(100 * (np.sqrt(1 + slope ** 2) - 1), rel=1e-12)


def test_uniform_heights_have_no_reduced_peaks_or_valleys():
    # a ramp has a straight material ratio curve: Sk spans it, Spk = Svk = 0
    z = np.tile(np.linspace(0, 1e-5, 1001), (3, 1))
    p = areal_parameters(z, 1e-6)
    assert p.Sk == pytest.approx(1e-5, rel=1e-3)
    # the curve is tabled in steps of 0.1 % material ratio: residues of that size
    assert p.Spk == pytest.approx(0, abs=2e-3 * 1e-5) and p.Svk == pytest.approx(0, abs=2e-3 * 1e-5)
    mr, c = material_ratio_curve(z)
    assert mr[0] == 0 and mr[-1] == 100 and np.all(np.diff(c) <= 0)


def test_body_fractions_and_structure_number_by_hand():
    from virtualwheel.compression import make_snapshot
    from virtualwheel.dressing import dress
    from virtualwheel.measuring.wheel import measure
    from virtualwheel.firing import FiringSettings, fire

    n, side = 5, 10 * R
    c = R + 2 * R * np.arange(n)
    X, Y, Z = np.meshgrid(c, c, c[:3], indexing="ij")
    pos = np.stack([X.ravel(), Y.ravel(), Z.ravel()], 1)
    rg = R / 1.0639
    snap = make_snapshot("t", None, None, 0.0, 0.0, 6 * R, side, np.arange(len(pos)), pos,
                         np.full(len(pos), R), np.full(len(pos), rg))
    m = measure(dress(fire(snap, FiringSettings(bridge_tolerance=0.0))))
    volume = side * side * 6 * R
    grain = len(pos) * 4 / 3 * np.pi * rg ** 3 / volume
    bond = len(pos) * 4 / 3 * np.pi * (R ** 3 - rg ** 3) / volume
    assert m.fractions.grain == pytest.approx(grain, rel=1e-12)
    assert m.fractions.bond == pytest.approx(bond, rel=1e-12)
    assert m.fractions.pore == pytest.approx(1 - grain - bond, rel=1e-12)
    assert m.fractions.structure_number == pytest.approx(32 - 50 * grain, rel=1e-12)
    # spheres that touch without overlap form no necks (the paper's model): no bonding
    assert m.mean_bonding_strength == 0.0
    # with the bond bridge every touching pair is joined by the neck of an overlap
    # t R (Equation 2 grows it): 170 lattice bonds over 75 particles, each on two
    fired = fire(snap)
    t = fired.settings.bridge_tolerance
    a = np.sqrt(R ** 2 - (R - 0.5 * t * R) ** 2) * fired.growth_factor
    assert len(fired.necks) == 4 * 5 * 3 * 2 + 5 * 5 * 2
    assert measure(dress(fired)).mean_bonding_strength == pytest.approx(
        fired.settings.specific_bonding_force * np.pi * a * a * 2 * 170 / 75, rel=1e-9)
