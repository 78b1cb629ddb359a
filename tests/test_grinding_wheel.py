"""The wheel built from patches, and roughness as ISO 16610-21 / 4287 compute it."""

import math

import numpy as np
import pytest

from virtualwheel.grinding.kinematics import GrindingSettings, grind
from virtualwheel.grinding.roughness import (gaussian_mean_line, iso_cutoff,
                                             profile_roughness)
from virtualwheel.grinding.wheel import PatchGrains, wrap

H = 2.0e-6


def _patch(rng, n=300, length=2e-3, width=1e-3, rho=1e-4, spread=30e-6):
    return PatchGrains(x=rng.random(n) * length, y=rng.random(n) * width,
                       tip=-spread * rng.random(n), radius=np.full(n, rho),
                       flat=np.zeros(n), length=length, width=width, source="random")


def test_the_wheel_closes_its_circumference_and_keeps_only_reaching_grains():
    rng = np.random.default_rng(1)
    p = _patch(rng)
    w = wrap([p], diameter=0.05, width=1e-3, depth=10e-6, rng=np.random.default_rng(2),
             distinct=8)
    n = round(math.pi * 0.05 / 2e-3)
    assert w.copies == n and w.distinct == 8
    assert w.stretch == pytest.approx(math.pi * 0.05 / (n * 2e-3))
    assert np.all((w.angle >= 0) & (w.angle < 2 * math.pi))
    # the outermost tip on the wheel's radius, none deeper than the depth of cut
    assert w.tip_radius.max() == pytest.approx(0.025, abs=1e-15)
    assert w.tip_radius.min() >= 0.025 - 10e-6
    reaching = int(np.sum(p.tip >= p.tip.max() - 10e-6))
    assert w.count == n * reaching  # every copy keeps the same grains, shifted or turned


def test_one_distinct_copy_is_the_lockstep_wheel():
    rng = np.random.default_rng(3)
    w = wrap([_patch(rng)], diameter=0.05, width=1e-3, depth=10e-6,
             rng=np.random.default_rng(4), distinct=1)
    ys = [np.sort(w.y[w.copy == c]) for c in range(w.copies)]
    assert all(np.array_equal(ys[0], y) for y in ys)  # the same tracks in every copy


def test_a_sine_keeps_half_its_amplitude_at_the_cutoff():
    lc = 0.8e-3
    y = np.arange(round(8 * lc / H)) * H
    z = 1e-6 * np.sin(2 * np.pi * y / lc)
    mean = gaussian_mean_line(z, H, lc)
    inner = mean[len(y) // 4: 3 * len(y) // 4]
    assert inner.max() == pytest.approx(0.5e-6, rel=0.01)  # ISO 16610-21's 50 %


def test_a_short_sine_by_hand():
    # wavelength lambda_c / 16: the filter passes it whole (transmission 1 - 2^-256)
    lc, amp = 0.8e-3, 1e-6
    y = np.arange(round(6 * lc / H)) * H
    z = amp * np.sin(2 * np.pi * y / (lc / 16))
    r = profile_roughness(z, H, lc)
    assert r.sampling_lengths == 5
    assert r.Ra == pytest.approx(2 * amp / np.pi, rel=2e-3)
    assert r.Rq == pytest.approx(amp / np.sqrt(2), rel=2e-3)
    # 25 nodes a period: a node lies within pi/25 of each crest, 1 - cos(pi/25) = 0.8 %
    assert r.Rz == pytest.approx(2 * amp, rel=1e-2)
    assert r.Rt == pytest.approx(2 * amp, rel=1e-2)


def test_a_tilted_line_has_no_roughness():
    y = np.arange(3000) * H
    r = profile_roughness(3e-3 * y + 1e-6, H, 0.8e-3)
    assert r.Ra == pytest.approx(0.0, abs=1e-15) and r.Rz == pytest.approx(0.0, abs=1e-15)


def test_the_cutoff_follows_the_profiles_ra():
    rng = np.random.default_rng(5)
    y = np.arange(6000) * H  # 12 mm
    fine = 0.5e-6 * np.sin(2 * np.pi * y / 50e-6) + 0.05e-6 * rng.standard_normal(len(y))
    assert iso_cutoff(fine, H) == (0.8e-3, 0.8e-3)  # Ra ~0.3 µm
    coarse = 5e-6 * np.sin(2 * np.pi * y / 0.2e-3)
    assert iso_cutoff(coarse, H) == (2.5e-3, 2.5e-3)  # Ra ~3 µm
    # 1 mm of the fine profile: too short for 0.8 mm, evaluated with 0.25 mm, and said so
    assert iso_cutoff(fine[:500], H) == (0.25e-3, 0.8e-3)
    with pytest.raises(ValueError, match="shorter than two cut-offs"):
        profile_roughness(fine[:500], H, 0.8e-3)


def _ground_ra(distinct, seed=6):
    s = GrindingSettings(wheel_diameter=0.05, wheel_speed=30.0, work_speed=10.0 / 60.0,
                         depth_of_cut=10e-6, length=2e-3, width=1e-3, grid_spacing=H)
    rng = np.random.default_rng(seed)
    w = wrap([_patch(rng, n=120)], 0.05, s.width, s.depth_of_cut, np.random.default_rng(seed + 1),
             distinct)
    out = grind(w.angle, w.y, w.tip_radius, w.radius, w.flat, s)
    z = out.heights[:, out.heights.shape[1] // 4: 3 * out.heights.shape[1] // 4: 10].T
    return profile_roughness(z, H, 0.25e-3).Ra, out


def test_lockstep_copies_leave_a_rougher_surface_than_shifted_ones():
    # one copy repeated cuts the same few tracks; copies shifted at random fill the width
    # between them (measured for seeds 6-8: Ra 1.3-1.6 µm against 0.22-0.35 µm)
    lockstep, _ = _ground_ra(1)
    every, out = _ground_ra(None)
    assert lockstep > 2.5 * every
    assert out.active_grains > 0 and np.all(out.chip_thickness > 0)


def test_grinding_a_patch_measures_the_surface_and_the_chips():
    from virtualwheel.grinding.kinematics import GrindingError
    from virtualwheel.grinding.stage import grind_patches

    s = GrindingSettings(wheel_diameter=0.05, depth_of_cut=10e-6, length=3e-3, width=1e-3,
                         grid_spacing=H)
    patch = _patch(np.random.default_rng(9), n=120)
    res = grind_patches([patch], s, np.random.default_rng(10))
    from virtualwheel import schema
    from virtualwheel.pipeline import GroundOutcome

    ground = GroundOutcome(res)  # the schema's views, as the command writes them
    assert ground.to_dict() == schema.grinding_record(res)
    assert list(ground.to_frame().columns) == [f.key for f in schema.GRINDING_FIELDS]
    i0, i1 = res.evaluated
    assert i0 == math.ceil(s.contact_length / H) and i1 == s.shape[1] - i0
    assert 0 < res.roughness.Ra < res.roughness.Rz <= res.roughness.Rt
    assert res.roughness.cutoff == 0.25e-3  # the longest that 1 mm allows
    assert res.iso_cutoff in (0.25e-3, 0.8e-3)
    assert 0 < res.mean_chip_thickness <= res.max_chip_thickness <= s.depth_of_cut
    assert res.equivalent_chip_thickness == pytest.approx(10e-6 * (10 / 60) / 30)
    assert res.kinematic_edges_per_area == res.surface.active_grains / (np.pi * 0.05 * 1e-3)
    with pytest.raises(GrindingError, match="not below the sample's height"):
        grind_patches([patch], GrindingSettings(wheel_diameter=0.05, depth_of_cut=40e-6,
                                                length=3e-3, width=1e-3),
                      np.random.default_rng(10))


def test_the_grid_spacing_converges():
    # measured (2026-12-22, this patch): Ra 0.2659 / 0.2658 / 0.2693 / 0.2693 µm, Rz 1.447 /
    # 1.491 / 1.545 / 1.550 µm, mean chip 1.180 / 1.207 / 1.209 / 1.210 µm, max chip 4.142 µm
    # at 4 / 2 / 1 / 0.5 µm; 2 against 1 µm here, each within twice its measured change
    from virtualwheel.grinding.stage import grind_patches

    res = {}
    for h in (2e-6, 1e-6):
        s = GrindingSettings(wheel_diameter=0.05, depth_of_cut=10e-6, length=3e-3, width=1e-3,
                             grid_spacing=h)
        res[h] = grind_patches([_patch(np.random.default_rng(9), n=120)], s,
                               np.random.default_rng(10))
    a, b = res[2e-6], res[1e-6]
    assert a.roughness.Ra == pytest.approx(b.roughness.Ra, rel=0.03)
    assert a.roughness.Rz == pytest.approx(b.roughness.Rz, rel=0.08)
    assert a.mean_chip_thickness == pytest.approx(b.mean_chip_thickness, rel=0.005)
    assert a.max_chip_thickness == pytest.approx(b.max_chip_thickness, rel=0.001)
    assert a.areal.Sa == pytest.approx(b.areal.Sa, rel=0.001)


@pytest.fixture(scope="module")
def small_wheel():
    """A small A46K5V sample (n_edge 10, ~1000 particles), dressed with the thread and
    flat."""
    from dataclasses import replace

    import virtualwheel as vw

    wheel = vw.run("A46K5V", n_edge=10, seed=0)
    return wheel, vw.dress(wheel.fired, replace(wheel.dressed.settings, diamond_thread=False))


def test_ra_follows_a_power_of_h_eq_with_the_thread_and_vanishes_flat(small_wheel):
    # Ra against h_eq over a decade of v_w on a small sample. On full samples of grits 46
    # and 80 the exponent measured 0.49-0.66 (docs/grinding.md), measured ground surfaces
    # 0.15-0.6; the band 0.3-0.9 asks for a power law near both and fails where Ra stops
    # depending on the chip (x -> 0) or scales as the chip itself (x -> 1)
    from dataclasses import replace

    from virtualwheel.grinding.stage import grind_patches
    from virtualwheel.grinding.wheel import patch_of_dressed

    wheel, flat = small_wheel
    base = GrindingSettings(wheel_diameter=0.1, length=3e-3, width=2e-3)
    ra, h = [], []
    for v_w in (3 / 60, 10 / 60, 30 / 60):
        res = grind_patches([patch_of_dressed(wheel.dressed)],
                            replace(base, work_speed=v_w),
                            np.random.default_rng(0))
        ra.append(res.roughness.Ra)
        h.append(res.equivalent_chip_thickness)
    assert ra[0] < ra[1] < ra[2]
    x = np.polyfit(np.log(h), np.log(ra), 1)[0]
    assert 0.3 < x < 0.9, x  # 2026-12-22: x = 0.558, Ra 0.224 / 0.457 / 0.807 µm
    # the paper's flat cut planes the workpiece: its flats all lie at the outer radius
    planed = grind_patches([patch_of_dressed(flat)], base, np.random.default_rng(0))
    assert planed.roughness.Ra < 1e-3 * ra[1]
