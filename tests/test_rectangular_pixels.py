"""Measured maps whose pixels are not square are measured natively: a surface and
its twins sampled on grids 1 % and 2.5x off square give the measures of the square
grid. The twins are one analytic surface (tests/validation/make_surfaces.py,
``sampled_surface``: the validation set's 54 grit-80 grains on a smooth bond),
sampled on a 10 µm square grid and on 10 x 10.1 µm, 10 x 25 µm and 25 x 10 µm."""

import sys
from pathlib import Path

import numpy as np
import pytest

from virtualwheel.measuring.grain_finder import MIN_GRAIN_NODES, check_footprint
from virtualwheel.measuring.measured_surface import measure_surface
from virtualwheel.mix import mix_of
from virtualwheel.spec import parse_marking
from virtualwheel.measuring.height_map import MeasuredSurface

sys.path.insert(0, str(Path(__file__).parent / "validation"))
import make_surfaces as ms  # noqa: E402

H = 10e-6
"""The square grid's spacing (m): d / 16 for grit 80."""
SAME_TOLERANCE = {"count": 0.02, "protrusion": 0.02, "pore": 0.05, "height": 0.02,
                  "slope_1pc": 0.01}
"""Relative differences allowed against the square grid, each about twice the largest
measured on 2026-12-22 (grains per area 0.3 %, mean protrusion 0.6 %, mean pore
volume 2.0 %, Sa Sq Sz Ssk Sku 0.8 %, Sdq and Sdr 0.16 % on the 1 % grid): the
sampling's own differences, as the grid moves the nodes across the grains' flanks.
A spacing mistaken for the other (a 2.5x grid read square) moves counts per area and
pore volumes by 2.5x, which they catch. Slopes on the 2.5x grids fall by 7.5-10 %:
central differences over 25 µm see less of a steep flank (the square 25 µm grid loses
17-23 %), so there the test asks that they lie between the two square grids'."""
AREAL_HEIGHTS = ("Sa", "Sq", "Sz", "Ssk", "Sku")
GRAINS = ms.grains(np.random.default_rng(ms.SEED))
D = mix_of(parse_marking(ms.MARKING)).grains.d_mean


def _measured(dx: float, dy: float):
    z = ms.sampled_surface(GRAINS, dx, dy)
    return measure_surface(MeasuredSurface(z, dx, f"twin {dx} x {dy}",
                                           None if dy == dx else dy), D)


@pytest.fixture(scope="module")
def square():
    return _measured(H, H), _measured(2.5 * H, 2.5 * H)


def _rel(a: float, b: float) -> float:
    return abs(a / b - 1.0)


def _assert_alike(m, ref) -> None:
    """Grains, layer measures and height parameters of ``m`` as ``ref``'s (SAME_TOLERANCE)."""
    tol = SAME_TOLERANCE
    assert abs(m.tips.count - ref.tips.count) <= tol["count"] * ref.tips.count
    for name in ("standard", "alternative"):
        a, b = getattr(m, name), getattr(ref, name)
        assert _rel(a.grains_per_area, b.grains_per_area) < tol["count"], name
        assert _rel(a.mean_protrusion, b.mean_protrusion) < tol["protrusion"], name
        assert _rel(a.mean_pore_volume, b.mean_pore_volume) < tol["pore"], name
    for k in AREAL_HEIGHTS:
        assert _rel(getattr(m.areal, k), getattr(ref.areal, k)) < tol["height"], k


@pytest.mark.parametrize("dx, dy", [(H, 1.01 * H), (H, 2.5 * H), (2.5 * H, H)])
def test_twins_on_rectangular_pixels_measure_as_the_square_grid(square, dx, dy):
    fine, coarse = square
    m = _measured(dx, dy)
    assert m.height_map.dx == dx and m.height_map.dy == dy
    assert m.height_map.area == pytest.approx(fine.height_map.area, rel=0.01)
    _assert_alike(m, fine)
    for k in ("Sdq", "Sdr"):
        got, hi, lo = getattr(m.areal, k), getattr(fine.areal, k), getattr(coarse.areal, k)
        if max(dx, dy) / min(dx, dy) < 1.05:
            assert _rel(got, hi) < SAME_TOLERANCE["slope_1pc"], k
        else:
            assert lo < got < hi, k


PIXEL = (3.67889e-6, 3.68027e-6)
"""An Alicona InfiniteFocus scan's pixel (m), 0.04 % off square."""


def _scanned(tmp_path, dx: float, dy: float):
    """The twin surface as an instrument gives it (tilt, noise, spikes, steep flanks and
    1 % of the points not measured), written as a float32 x3p and read back."""
    import x3pio

    z = ms.measured(ms.sampled_surface(GRAINS, dx, dy), np.random.default_rng(ms.SEED), dx, dy)
    f = tmp_path / f"scan-{dx:.6g}-{dy:.6g}.x3p"
    x3pio.write(f, z, x_scale=dx, y_scale=dy, z_type=x3pio.DataType.FLOAT32)
    from virtualwheel.states.topography import read_surface

    return measure_surface(read_surface(f), D)


def test_a_float32_scan_with_masked_points_on_its_own_pixels_measures_as_its_square_twin(
        tmp_path):
    m = _scanned(tmp_path, *PIXEL)
    twin = _scanned(tmp_path, PIXEL[0], PIXEL[0])
    assert (m.height_map.dx, m.height_map.dy) == PIXEL
    assert 0.9 < m.measured_fraction < 0.99  # the masked points came back as not measured
    _assert_alike(m, twin)


def test_grains_smaller_than_a_few_pixels_are_a_clear_error():
    check_footprint(D, H, D / MIN_GRAIN_NODES)  # just enough
    with pytest.raises(ValueError, match=r"span 2\.5 nodes .* at least 5"):
        check_footprint(D, H, D / 2.5, "scan.x3p")


def test_a_measured_surface_has_the_schemas_views(tmp_path):
    """SurfaceOutcome: the summary measure FILE writes, and one row per surface depth."""
    from virtualwheel import schema
    from virtualwheel.pipeline import SurfaceOutcome

    m = _scanned(tmp_path, 3e-6, 3e-6)
    o = SurfaceOutcome(m)
    assert o.to_dict()["grains_found"] == m.tips.count
    frame = o.to_frame()
    assert list(frame[schema.DEPTH_NAME]) == list(m.layers)
    assert {f.key for f in schema.LAYER_FIELDS} <= set(frame.columns)
    assert frame["Sa_um"].iloc[0] == pytest.approx(m.areal.Sa * 1e6, rel=1e-12)
