"""The grain finder on the validation surfaces, whose grains are known: every grain
found, nothing else, sizes and tips right; the layer measures from the found tips
equal those from the true ones."""

from pathlib import Path

import numpy as np
import pytest

from virtualwheel.measuring.grain_finder import FinderSettings, find_grains
from virtualwheel.states.topography import MeasuredSurface, read_surface
from virtualwheel.measuring.layers import GrainTips, layer_measures
from virtualwheel.mix import mix_of
from virtualwheel.measuring.preparation import preprocess
from virtualwheel.spec import parse_marking
from virtualwheel.measuring.height_map import HeightMap

DATA = Path(__file__).parent / "validation"
D = mix_of(parse_marking("C80K5V")).grains.d_mean


def _truth():
    g = np.loadtxt(DATA / "grains_truth.csv", delimiter=",", skiprows=1) * 1e-3  # mm -> m
    return GrainTips(x=g[:, 0], y=g[:, 1], tip=g[:, 2] + g[:, 3], centre_z=g[:, 2],
                     radius=g[:, 3])


@pytest.fixture(scope="module", params=["surface_clean.x3p", "surface_measured.x3p"])
def found(request):
    s, _ = preprocess(read_surface(DATA / request.param))
    tips, bond = find_grains(s, D)
    return s, tips, bond


def test_every_grain_is_found_and_nothing_else(found):
    _, tips, bond = found
    t = _truth()
    dist = np.hypot(tips.x[:, None] - t.x[None, :], tips.y[:, None] - t.y[None, :])
    match = dist < 0.5 * t.radius[None, :]
    recall, precision = match.any(axis=0).mean(), match.any(axis=1).mean()
    assert recall >= 0.95 and precision >= 0.95, (recall, precision)  # measured: 1.0, 1.0
    k = match.argmax(axis=1)[match.any(axis=1)]
    ok = match.any(axis=1)
    # radii from the sphere fit within 5 % (median; measured 0-2 %), protrusions
    # above the bond within 2 um (median; the noise is 0.8 um, the bond's 1.5 um)
    assert np.median(np.abs(tips.radius[ok] / t.radius[k] - 1)) < 0.05
    protrusion = tips.tip[ok] - bond
    assert np.median(np.abs(protrusion - (t.tip[k]))) < 2e-6


def test_the_layer_measures_match_the_truths(found):
    s, tips, bond = found
    hm = HeightMap(heights=s.heights - bond, owner=np.full(s.shape, -1), spacing=s.spacing,
                   origin=(0.0, 0.0))
    area = s.shape[0] * s.shape[1] * s.spacing ** 2
    t = _truth()
    depth = 0.5 * D
    mine = layer_measures(hm, GrainTips(tips.x, tips.y, tips.tip - bond, tips.centre_z - bond,
                                        tips.radius), depth, area)
    true = layer_measures(hm, t, depth, area)
    assert mine.grain_count == true.grain_count
    assert mine.mean_protrusion == pytest.approx(true.mean_protrusion, rel=0.05)


def test_a_grain_cut_flat_is_one_grain_with_its_cut_height_as_tip():
    """A dressed grain's flat top is a plateau of equal maxima: one grain, its tip the
    cut face (as a simulated cut grain's), its sphere the grain's. Before the plateau
    rule one cut grain of a simulated surface gave 17 peaks (benchmarks/HISTORY.md)."""
    h, r, cut = 2e-6, 80e-6, 60e-6  # spacing, radius, cut height above the centre
    n = 200
    x = (np.arange(n) + 0.5) * h
    xx, yy = np.meshgrid(x, x)
    cx, cy = 0.2e-3, 0.2e-3
    cap = np.sqrt(np.maximum(r * r - (xx - cx) ** 2 - (yy - cy) ** 2, 0.0))
    z = np.minimum(cap, cut)  # the bond at the sphere's equator, the top cut flat
    tips, bond = find_grains(MeasuredSurface(z, h, "cut grain"), 2 * r)
    assert tips.count == 1
    assert bond == 0.0
    assert tips.tip[0] == pytest.approx(cut, abs=1e-12)  # the plateau's height itself
    # the fitted sphere: nodes on the cut face and the flank; within 5 % of the grain's
    assert tips.radius[0] == pytest.approx(r, rel=0.05)
    assert np.hypot(tips.x[0] - cx, tips.y[0] - cy) < 2 * h


def test_an_unprepared_map_or_a_bad_size_is_refused():
    s = read_surface(DATA / "surface_measured.x3p")
    with pytest.raises(ValueError, match="prepare it"):
        find_grains(s, D)
    with pytest.raises(ValueError, match="grain diameter"):
        find_grains(preprocess(s)[0], -1.0)
    with pytest.raises(ValueError, match="radius_range"):
        FinderSettings(radius_range=(2.0, 1.0))


def test_measure_command_on_measured_files(tmp_path):
    """`virtualwheel measure FILE` on the x3p and the CSV of the same measurement gives
    the same summary; a bad file is one line."""
    import json

    from click.testing import CliRunner

    from virtualwheel.cli import EXIT_USAGE, main

    got = {}
    for name in ("surface_measured.x3p", "surface_measured.csv"):
        out = tmp_path / name
        r = CliRunner().invoke(main, ["measure", str(DATA / name), "--marking", "C80K5V",
                                      "--out", str(out)])
        assert r.exit_code == 0, r.output
        got[name] = json.loads((out / "summary.json").read_text())
        for f in ("grains.csv", "abbott.csv", "grains_found.png", "preparation.md"):
            assert (out / f).stat().st_size > 0, f
        report = (out / "preparation.md").read_text()
        assert all(st["detail"] in report for st in got[name]["preparation"])
    a, b = got.values()
    assert a["grains_found"] == b["grains_found"] == 54
    for lay in ("standard", "alternative", "alternative_35"):
        assert a[lay]["static_grain_count_per_cm2"] == b[lay]["static_grain_count_per_cm2"]
        assert a[lay]["mean_protrusion_mm"] == pytest.approx(b[lay]["mean_protrusion_mm"],
                                                             abs=1e-5)
    bad = tmp_path / "bad.x3p"
    bad.write_bytes(b"PK\x03\x04 broken")
    r = CliRunner().invoke(main, ["measure", str(bad), "--out", str(tmp_path / "o")])
    assert r.exit_code == EXIT_USAGE and "bad.x3p" in r.output and "Traceback" not in r.output
    # a copy downsampled until a grain spans fewer than five nodes: refused in one line
    r = CliRunner().invoke(main, ["measure", str(DATA / "surface_measured.x3p"), "--marking",
                                  "C80K5V", "--downsample", "4", "--out", str(tmp_path / "d")])
    assert r.exit_code == EXIT_USAGE and "at least 5 are needed" in r.output


def test_prominence_by_hand():
    """A row 0 5 1 3 0: the peak 5 stands 5 above the lowest node, the peak 3 stands
    2 above the saddle 1 that leads to the 5; every other node is no peak. Steepest
    ascent: the 1 and the left 0 rise to the 5, the right 0 to the 3."""
    from virtualwheel.measuring.grain_finder import topographic_prominence

    prom, peak = topographic_prominence(np.array([[0.0, 5.0, 1.0, 3.0, 0.0]]))
    assert prom.tolist() == [[0.0, 5.0, 0.0, 2.0, 0.0]]
    assert peak.tolist() == [[1, 1, 1, 3, 3]]
    # in 2-D a diagonal neighbour is a neighbour; a plateau is one peak, its first node
    z = np.array([[4.0, 0.0, 0.0],
                  [0.0, 1.0, 0.0],
                  [0.0, 0.0, 2.0]])
    prom, _ = topographic_prominence(z)
    assert prom[0, 0] == 4.0 and prom[2, 2] == 1.0 and np.count_nonzero(prom) == 2
    prom, peak = topographic_prominence(np.array([[0.0, 3.0, 3.0, 0.0]]))
    assert prom.tolist() == [[0.0, 3.0, 0.0, 0.0]] and peak.tolist() == [[1, 1, 1, 1]]
    with pytest.raises(ValueError, match="finite"):
        topographic_prominence(np.array([[0.0, np.nan]]))


def test_prominence_is_a_property_of_the_peaks(rng):
    """On random maps: prominence >= 0, > 0 only at strict local maxima (8-neighbours,
    no ties in random data), and every strict local maximum has some; the highest
    node's is the map's range."""
    from scipy import ndimage

    from virtualwheel.measuring.grain_finder import topographic_prominence

    for _ in range(20):
        z = rng.random((rng.integers(2, 30), rng.integers(2, 30)))
        prom, peak = topographic_prominence(z)
        local = z == ndimage.maximum_filter(z, size=3, mode="nearest")
        assert (prom >= 0).all() and ((prom > 0) == local).all()
        assert prom.flat[z.argmax()] == pytest.approx(z.max() - z.min())
        assert local.flat[np.unique(peak)].all()  # every node rises to a local maximum
