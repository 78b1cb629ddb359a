"""The single-point diamond's thread: its geometry by hand, and the exact tip, touch and
removal tests against dense sampling of the same circles."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from virtualwheel.diamond import DresserThread, cut_tips, entirely_above, touches

R_D, LEAD = 0.38e-3, 0.19e-3
THREAD = DresserThread(valley=0.0, tip_radius=R_D, lead=LEAD)
SAMPLES = 20001
"""Points across a sphere for the brute-force check: a step of 2R/20000 (<= 30 nm for the
largest sphere here), so the sampled maximum is below the exact one by at most the
slope (<= 1 at a crossing, ~0.25 for the thread) times that step."""


def test_the_thread_height_is_the_circle_segment_of_the_lead():
    # h = r_d - sqrt(r_d² - (f/2)²) = 12.07 µm; the parabola f²/(8 r_d) = 11.88 µm
    assert THREAD.height == pytest.approx(R_D - math.sqrt(R_D**2 - (LEAD / 2) ** 2), rel=1e-15)
    assert THREAD.height == pytest.approx(LEAD**2 / (8 * R_D), rel=0.02)
    y = np.array([0.0, 0.5 * LEAD, LEAD, 1.5 * LEAD, 0.25 * LEAD])
    c = THREAD.surface(y)
    assert c[1] == 0.0 and c[3] == 0.0  # valleys at the strips' centres
    assert c[0] == pytest.approx(THREAD.height) and c[2] == pytest.approx(THREAD.height)
    w = 0.25 * LEAD
    assert c[4] == pytest.approx(R_D - math.sqrt(R_D**2 - w * w), rel=1e-12)


def test_the_flat_cut_is_the_papers_plane():
    flat = DresserThread(valley=1e-3, tip_radius=math.inf, lead=LEAD)
    assert flat.height == 0.0
    zc, r = np.array([0.9e-3, 1.1e-3, 0.5e-3]), np.array([0.2e-3, 0.2e-3, 0.2e-3])
    np.testing.assert_array_equal(cut_tips(np.zeros(3), zc, r, flat), np.minimum(zc + r, 1e-3))
    np.testing.assert_array_equal(touches(np.zeros(3), zc, r, flat), zc + r > 1e-3)
    np.testing.assert_array_equal(entirely_above(np.zeros(3), zc, r, flat), zc - r >= 1e-3)


def test_a_sphere_under_a_valley_keeps_the_crossing_of_the_two_circles():
    # a sphere centred under a valley, its top 30 µm above it: its tip is where its
    # circle crosses the tip's circle of that pass, both centred at y = yc:
    # (z - zc)² - (z - R_D)² = rho² - R_D²  ->  z = (rho² - zc²) / (2 (R_D - zc))
    rho, zc = 0.2e-3, -0.17e-3
    yc = 0.5 * LEAD
    z = (rho**2 - zc**2) / (2 * (R_D - zc))
    w = math.sqrt(R_D**2 - (z - R_D) ** 2)
    assert w < 0.5 * LEAD  # within the valley's own arc: the ridges lie higher
    assert cut_tips([yc], [zc], [rho], THREAD)[0] == pytest.approx(z, abs=1e-15)
    assert touches([yc], [zc], [rho], THREAD)[0]


def test_a_sphere_under_a_ridge_keeps_the_ridge():
    rho, zc = 0.1e-3, -0.08e-3  # top 20 µm above the valleys, 8 µm above the ridges
    tip = cut_tips([LEAD], [zc], [rho], THREAD)[0]
    assert tip == pytest.approx(THREAD.height, rel=1e-12)


def test_a_sphere_below_the_thread_is_untouched():
    rho = 0.1e-3
    zc = -rho - 1e-7
    assert not touches([0.5 * LEAD], [zc], [rho], THREAD)[0]
    assert cut_tips([0.5 * LEAD], [zc], [rho], THREAD)[0] == pytest.approx(zc + rho)


spheres = st.tuples(st.floats(0.0, 2e-3), st.floats(-0.35e-3, 0.3e-3), st.floats(0.03e-3, 0.3e-3))


@settings(max_examples=300, deadline=None)
@given(spheres)
def test_tip_touch_and_removal_agree_with_dense_sampling(sphere):
    yc, zc, r = sphere
    y = yc + r * np.linspace(-1.0, 1.0, SAMPLES)
    half = np.sqrt(np.maximum(r * r - (y - yc) ** 2, 0.0))
    c = THREAD.surface(y)
    sampled_tip = float(np.max(np.minimum(zc + half, c)))
    tip = cut_tips([yc], [zc], [r], THREAD)[0]
    step = 2 * r / (SAMPLES - 1)
    assert sampled_tip - 1e-12 <= tip <= sampled_tip + step  # exact >= any sample
    gap = float(np.max(zc + half - c))
    if abs(gap) > step:  # away from grazing contact
        assert touches([yc], [zc], [r], THREAD)[0] == (gap > 0)
    low = float(np.min(zc - half - c))
    if abs(low) > step:
        assert entirely_above([yc], [zc], [r], THREAD)[0] == (low >= 0)


def test_a_lead_wider_than_the_tip_is_refused():
    with pytest.raises(ValueError, match="wider than the diamond's tip"):
        DresserThread(valley=0.0, tip_radius=0.05e-3, lead=0.19e-3)


def test_the_height_map_caps_a_cut_particle_by_the_thread():
    # one particle cut by the thread: every node is the lower of its sphere and the thread
    from virtualwheel.measuring.height_map import height_map

    side, r, zc = 1.0e-3, 0.3e-3, -0.28e-3
    pos = np.array([[0.5e-3, 0.5e-3, zc]])
    hm = height_map(pos, np.array([r]), np.array([0.0]), side, side, 5e-6, thread=THREAD)
    x, y = np.meshgrid(hm.x, hm.y)
    q = r * r - (x - pos[0, 0]) ** 2 - (y - pos[0, 1]) ** 2
    expect = np.where(q >= 0, np.minimum(zc + np.sqrt(np.maximum(q, 0)), THREAD.surface(y)),
                      np.nan)
    np.testing.assert_allclose(hm.heights, expect, rtol=0, atol=1e-15)
    # the flat cut is the plane
    flat = height_map(pos, np.array([r]), np.array([0.0]), side, side, 5e-6)
    assert np.nanmax(flat.heights) == 0.0
