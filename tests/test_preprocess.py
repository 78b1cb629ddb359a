"""Preparing a measured surface: on the validation surface, whose truth is known,
levelling finds the tilt, the spike filter takes out the large spikes and keeps
the grains, filling leaves no hole."""

from pathlib import Path

import numpy as np
import pytest

from virtualwheel.states.topography import read_surface
from virtualwheel.measuring.preparation import PreprocessSettings, preprocess
from virtualwheel.measuring.height_map import MeasuredSurface

DATA = Path(__file__).parent / "validation"
TILT = (0.006, -0.003)  # tests/validation/make_surfaces.py: TILT_X, TILT_Y
NOISE = 0.8e-6  # m: NOISE there


@pytest.fixture(scope="module")
def prepared():
    clean = read_surface(DATA / "surface_clean.x3p").heights
    prep, steps = preprocess(read_surface(DATA / "surface_measured.x3p"))
    return clean, prep.heights, {s.name: s for s in steps}


def _slopes(detail: str) -> tuple[float, float]:
    sx, rest = detail.split("slopes ")[1].split(" in x, ")
    return float(sx), float(rest.split(" in y")[0])


def test_levelling_removes_the_tilt(prepared):
    """The form found on the measured surface is the instrument's tilt plus the
    plane the same fit finds on the truth (the bond of this realisation is not
    flat to 4e-4 under a plane fit): within 3 %."""
    _, _, steps = prepared
    truth = read_surface(DATA / "surface_clean.x3p")
    _, own = preprocess(truth, PreprocessSettings(spike_mads=None, fill=False))
    ox, oy = _slopes(own[-1].detail)
    sx, sy = _slopes(steps["level"].detail)
    assert sx == pytest.approx(TILT[0] + ox, rel=0.03)
    assert sy == pytest.approx(TILT[1] + oy, rel=0.03)


def test_the_prepared_surface_is_the_truth_within_the_noise(prepared):
    clean, prep, steps = prepared
    assert np.isfinite(prep).all() and steps["fill"].nodes_changed > 0
    diff = prep - clean
    diff -= np.median(diff)  # the fit sits on the bond: a constant offset is left
    # away from the filled holes (steep flanks), the residual is the noise ...
    assert np.median(np.abs(diff)) < 2 * NOISE
    # ... and no large spike is left: none beyond 15 um (spikes reach 60 um)
    assert np.mean(np.abs(diff) > 15e-6) < 2e-3
    # 30 spikes were put in; the filter also takes nodes at the foot of steep
    # flanks beside the holes (0.5 % of the map at most), never a grain's tip (below)
    assert 10 < steps["spikes"].nodes_changed < 0.005 * prep.size


def test_grain_tips_survive_the_spike_filter(prepared):
    clean, prep, _ = prepared
    g = np.loadtxt(DATA / "grains_truth.csv", delimiter=",", skiprows=1)
    h = 10e-6
    i = np.clip((g[:, 0] * 1e-3 / h).astype(int), 0, clean.shape[1] - 1)
    j = np.clip((g[:, 1] * 1e-3 / h).astype(int), 0, clean.shape[0] - 1)
    tip_clean = clean[j, i]
    tip_prep = prep[j, i] - np.median(prep - clean)
    assert np.max(np.abs(tip_prep - tip_clean)) < 5e-6


@pytest.mark.parametrize("kw, words", [({"crop": -1.0}, "crop"), ({"level": "cubic"}, "level"),
                                       ({"spike_mads": 0.0}, "spike_mads"),
                                       ({"level_passes": 0}, "level_passes"),
                                       ({"downsample": 0}, "downsample"),
                                       ({"region": (1e-3, 0.0, 0.5e-3, 1e-3)}, "region")])
def test_bad_settings(kw, words):
    with pytest.raises(ValueError, match=words):
        PreprocessSettings(**kw)


def test_crop_and_no_steps():
    s = read_surface(DATA / "surface_clean.x3p")
    out, steps = preprocess(s, PreprocessSettings(crop=50e-6, spike_mads=None, level="none",
                                                  fill=False))
    assert out.shape == (140, 190) and [st.name for st in steps] == ["crop"]
    assert np.array_equal(out.heights, s.heights[5:-5, 5:-5])


def test_a_region_and_a_downsampled_copy_by_hand():
    """A region keeps the nodes whose centres lie in it; a downsampled copy is the mean
    of each block's measured nodes at k times the spacing (a block with none is not
    measured), and the report says it resampled."""
    z = np.arange(48.0).reshape(6, 8) * 1e-6
    z[0, 0] = z[0, 1] = z[1, 0] = z[1, 1] = np.nan  # one block not measured at all
    z[2, 2] = np.nan
    s = MeasuredSurface(z, 1e-6, "hand", 2e-6)
    out, steps = preprocess(s, PreprocessSettings(region=(1.5e-6, 2e-6, 6.5e-6, 9e-6),
                                                  spike_mads=None, level="none", fill=False))
    assert np.array_equal(out.heights, z[1:5, 1:7], equal_nan=True)  # x 1.5-6.5, y 3-9 µm
    assert steps[0].name == "region" and steps[0].nodes_changed == 48 - 24
    out, steps = preprocess(s, PreprocessSettings(downsample=2, spike_mads=None, level="none",
                                                  fill=False))
    assert (out.dx, out.dy) == (2e-6, 4e-6) and out.shape == (3, 4)
    assert np.isnan(out.heights[0, 0])
    assert out.heights[1, 1] == pytest.approx(np.mean([19, 26, 27]) * 1e-6)  # (2,2) left out
    assert out.heights[2, 3] == pytest.approx(np.mean([38, 39, 46, 47]) * 1e-6)
    assert "resampled" in steps[0].detail


def _dressed(rng, tilt, n=240, h=5e-6, d=160e-6):
    """A dressed wheel's surface by hand: spheres of diameter d on a square lattice
    of pitch 1.25 d (jittered), their centres at random depths, every top above the
    cut height cut flat by the dresser, a rough bond below; then tilted."""
    x = (np.arange(n) + 0.5) * h
    xx, yy = np.meshgrid(x, x)
    z = rng.normal(-0.4 * d, 2e-6, (n, n))  # the bond, well below the faces
    pitch = 1.25 * d
    for cy in np.arange(0.5, n * h / pitch) * pitch:
        for cx in np.arange(0.5, n * h / pitch) * pitch:
            ox, oy = rng.uniform(-0.1, 0.1, 2) * d
            cz = rng.uniform(-0.5, 0.0) * d  # tops from the bond up to above the cut
            r2 = (d / 2) ** 2 - (xx - cx - ox) ** 2 - (yy - cy - oy) ** 2
            cap = np.where(r2 >= 0, cz + np.sqrt(np.maximum(r2, 0.0)), -np.inf)
            z = np.maximum(z, np.minimum(cap, 0.0))  # cut at 0
    return z + tilt[0] * xx + tilt[1] * yy, h, d


def test_envelope_levelling_finds_the_dressed_plane(rng):
    """On a dressed surface whose cut faces lie on a tilted plane, the envelope
    levelling finds that plane: the slopes within 1e-4 (2 % of the tilt; the tiles'
    tops are cut faces, exact but for the ~20 % of tiles with no cut grain, which
    lie below the quantile), and the faces come out level to 0.1 µm."""
    from virtualwheel.states.topography import MeasuredSurface

    z, h, d = _dressed(rng, TILT)
    prep, steps = preprocess(MeasuredSurface(z, h, "dressed"),
                             PreprocessSettings(spike_mads=None, level="envelope"), d)
    sx, sy = _slopes(steps[-2].detail)
    assert sx == pytest.approx(TILT[0], abs=1e-4) and sy == pytest.approx(TILT[1], abs=1e-4)
    faces = prep.heights[prep.heights > np.quantile(prep.heights, 0.98)]
    assert np.ptp(faces) < 0.1e-6
    with pytest.raises(ValueError, match="needs the grain diameter"):
        preprocess(MeasuredSurface(z, h, "dressed"), PreprocessSettings(level="envelope"))
    with pytest.raises(ValueError, match="too few"):
        preprocess(MeasuredSurface(z[:40, :40], h, "small"),
                   PreprocessSettings(level="envelope"), d)
