"""The command line: the press job end to end on a small sample, and bad input."""

import csv
import json

import numpy as np
import pytest
from click.testing import CliRunner

from virtualwheel.cli import EXIT_USAGE, main


@pytest.fixture(scope="module")
def press_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("press")
    # one thread: on a bed of ~300 particles two are slower (12.2 against 8.6 s for
    # this press, 2026-12-14); the engine's two threads are tested in test_engine.py
    res = CliRunner().invoke(main, ["press", "C30L5V", "--n-edge", "7", "--levels", "1,2",
                                    "--levels-of-max", "0,50,100", "--seed", "4",
                                    "--threads", "1", "--out", str(out), "--quiet"])
    assert res.exit_code == 0, res.output
    return out, res.output


def test_press_takes_a_config_and_gives_the_same_bed(press_out, tmp_path):
    # the press of the fixture, its settings in a file instead of its options
    out, _ = press_out
    (tmp_path / "p.toml").write_text(
        '[sample]\nmarking = "C30L5V"\nseed = 4\n[run]\nthreads = 1\n[packing]\nn_edge = 7\n'
        '[compression]\nlevels = ["1 %", "2 %"]\nlevels_of_max = ["0 %", "50 %", "100 %"]\n')
    res = CliRunner().invoke(main, ["config", "--check", str(tmp_path / "p.toml")])
    assert res.exit_code == 0, res.output
    res = CliRunner().invoke(main, ["press", "--config", str(tmp_path / "p.toml"), "--out",
                                    str(tmp_path / "c"), "--quiet"])
    assert res.exit_code == 0, res.output
    a = json.loads((out / "press.json").read_text())["results"]
    b = json.loads((tmp_path / "c" / "press.json").read_text())["results"]
    for key in ("particle_count", "max_feasible_compression_percent", "pressure_at_max_psi"):
        assert a[key] == b[key], key  # one machine, the same settings: the same bits


def test_press_writes_every_file(press_out):
    out, text = press_out
    for name in ("compression.csv", "press.json", "compression.png", "particles.vtp",
                 "series.pvd"):
        assert (out / name).stat().st_size > 0
    with open(out / "compression.csv") as fh:
        cols = next(csv.reader(fh))
    for c in ("compression_percent", "pressure_psi", "pressure_n_mm2", "plate_height_mm",
              "inertial_number"):
        assert c in cols
    summary = json.loads((out / "press.json").read_text())
    assert summary["marking"] == "C30L5V" and summary["spec"]["abrasive"] == "silicon carbide"
    r = summary["results"]
    assert r["max_feasible_compression_percent"] > 0
    assert r["pressure_at_max_psi"] == pytest.approx(r["pressure_at_max_n_mm2"] * 1e6 / 6894.757)
    stop = r["what_stopped_the_press"]
    over = stop["at_stop"]["particles_over_the_criterion"]
    assert over["any"] > 0.005 * stop["at_stop"]["particles_in_bed"]
    assert set(over) == {"any", "pairs", "floor", "side_walls", "plate"}
    # the default reading counts particle pairs alone; with the walls the share passed
    # no later
    assert stop["criterion"] == "pairs" and stop["pairs_alone"] is None
    assert over["pairs"] > 0.005 * stop["at_stop"]["particles_in_bed"]
    walls = next(s for s in r["reading_stops"] if s["criterion"] == "all")
    assert walls["compression_percent"] <= r["max_feasible_compression_percent"]
    # the floor carries less than the plate (the side walls' friction holds some)
    assert 0 < r["floor_pressure_at_max_psi"] < r["pressure_at_max_psi"]
    assert summary["settings"]["mould"] == {"youngs_modulus": 210e9, "poisson_ratio": 0.3}
    labels = {s["label"] for s in summary["snapshots"]}
    assert {"c1", "c2", "m0", "m50", "m100", "max"} <= labels
    for s in summary["snapshots"]:
        assert (out / s["file"]).exists()
    assert "maximum feasible compression" in text
    assert list((out / "frames").glob("press_*.vtp"))


@pytest.mark.parametrize("args, words", [
    (["press", "Q46K5V"], "'Q' is not an abrasive"),
    (["press", "A46K5B"], "not modelled"),
    (["press", "A46K5V", "--levels", "1,x"], "'x' is not a number"),
    (["press", "A46K5V", "--grains", "0.3,0.01,0.35,0.4"], "d_min <= d_mean <= d_max"),
    (["press", "A46K5V", "--grains", "0.3,0.01"], "four sizes"),
    (["press", "A46K5V", "--threads", "200"], "this machine allows at most"),
])
def test_bad_input_is_one_line(args, words, tmp_path):
    res = CliRunner().invoke(main, args + ["--out", str(tmp_path)])
    assert res.exit_code == EXIT_USAGE
    assert words in res.output
    assert "Traceback" not in res.output


@pytest.fixture(scope="module")
def run_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    res = CliRunner().invoke(main, ["run", "A60K5V", "--n-edge", "7", "--seed", "1",
                                    "--threads", "1", "--dressing", "20%", "--out", str(out),
                                    "--quiet"])
    assert res.exit_code == 0, res.output
    return out, res.output


def test_grind_grinds_with_the_run_s_wheel(run_out, tmp_path):
    out, _ = run_out
    res = CliRunner().invoke(main, ["grind", str(out), "--length", "3mm", "--width", "0.6mm",
                                    "--vw", "20m/min", "--ae", "5um", "--out",
                                    str(tmp_path / "g")])
    assert res.exit_code == 0, res.output
    for name in ("summary.json", "workpiece.x3p", "grinding.png", "grains.csv", "chips.csv"):
        assert (tmp_path / "g" / name).stat().st_size > 0, name
    g = json.loads((tmp_path / "g" / "summary.json").read_text())["grinding"]
    assert g["equivalent_chip_thickness_um"] == pytest.approx(5.0 * 20.0 / 60.0 / 30.0)
    assert 0 < g["mean_chip_thickness_um"] <= g["max_chip_thickness_um"] <= 5.0
    assert g["active_grains"] > 0 and g["cutting_passes"] >= g["active_grains"]
    # the diamond's thread leaves the workpiece rough (the flat cut planes it: Ra ~1e-5 µm)
    assert g["Ra_um"] > 0.01
    # by default into the run folder's grinding/, the run's own files untouched
    before = (out / "summary.json").read_bytes()
    res = CliRunner().invoke(main, ["grind", str(out), "--length", "3mm", "--width", "0.6mm",
                                    "--vw", "20m/min", "--ae", "5um", "--quiet"])
    assert res.exit_code == 0, res.output
    assert (out / "summary.json").read_bytes() == before
    again = json.loads((out / "grinding" / "summary.json").read_text())["grinding"]
    assert again == g  # the same wheel seed, the same workpiece
    # a bad process is one line
    res = CliRunner().invoke(main, ["grind", str(out), "--vw", "40m/s", "--out",
                                    str(tmp_path / "bad")])
    assert res.exit_code == EXIT_USAGE and "must be below the wheel speed" in res.output


def test_run_writes_every_file(run_out):
    out, text = run_out
    for name in ("summary.json", "grains.csv", "particles.vtp", "necks.vtp", "surface.vti",
                 "surface.x3p", "surface_height.png", "surface_protrusion.png",
                 "surface_bonding.png", "grain_count_vs_depth.csv", "press/compression.csv"):
        assert (out / name).stat().st_size > 0, name
    s = json.loads((out / "summary.json").read_text())
    for layer in ("standard", "alternative", "alternative_35"):
        for key in ("static_grain_count_per_cm2", "mean_protrusion_mm", "surface_bonding_strength_n",
                    "mean_pore_volume_mm3", "total_pore_volume_mm3_per_mm2"):
            assert s[layer][key] is not None and s[layer][key] > 0, (layer, key)
    assert s["standard"]["surface_depth_mm"] == 0.1
    assert s["alternative"]["surface_depth_mm"] == pytest.approx(
        s["firing"]["mean_fired_radius_mm"])
    # the paper's other reading of the same depth: 35 % of the fired particle diameter
    assert s["alternative_35"]["surface_depth_mm"] == pytest.approx(
        0.7 * s["firing"]["mean_fired_radius_mm"])
    # a shallower layer holds no more grains, and they stand on a higher bond level
    assert s["alternative_35"]["static_grain_count"] <= s["alternative"]["static_grain_count"]
    assert s["settings"]["dressing"]["depth"] == "20 %"
    assert s["settings"]["firing"]["time"] == "20 h"
    assert s["dressing"]["dressing_depth_of_d_mean_percent"] == pytest.approx(20.0)
    assert s["firing"]["mass_balance_residual"] < 1e-12
    with open(out / "grains.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == max(s[k]["static_grain_count"]
                            for k in ("standard", "alternative", "alternative_35"))
    assert {"x_mm", "y_mm", "radius_mm", "state", "protrusion_alternative_mm",
            "protrusion_alternative_35_mm", "in_alternative_35_layer",
            "bonding_force_n", "pore_volume_standard_mm3"} <= set(rows[0])
    assert "static grain count" in text and "alternative" in text


def test_fire_dress_measure_on_the_snapshot_give_the_run(run_out, tmp_path):
    out, _ = run_out
    snap = out / "press" / "snapshots" / "m100.npz"
    r = CliRunner()
    assert r.invoke(main, ["fire", str(snap), "--out", str(tmp_path)]).exit_code == 0
    res = r.invoke(main, ["dress", str(tmp_path / "fired.npz"), "--dressing", "20%", "--out",
                          str(tmp_path)])
    assert res.exit_code == 0, res.output
    res = r.invoke(main, ["measure", str(tmp_path / "dressed.npz"), "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    a = json.loads((out / "summary.json").read_text())
    b = json.loads((tmp_path / "summary.json").read_text())
    for key in ("standard", "alternative", "body", "areal", "dressing"):
        assert a[key] == b[key], key
    # a pressed snapshot can go straight to measure (fired and dressed by the defaults)
    res = r.invoke(main, ["measure", str(snap), "--out", str(tmp_path / "direct")])
    assert res.exit_code == 0, res.output


def _rows(folder):
    return {r["measure"]: r for r in json.loads((folder / "compare.json").read_text())["rows"]}


def test_compare_a_simulated_run_with_a_measured_like_file(run_out, tmp_path):
    """A simulated surface beside a measured-like file of the test
    data: the table (every measure, B - A), compare.csv/json and the figure; A's
    numbers are the run's summary, B's those of `measure FILE` for the run's grain size."""
    from pathlib import Path

    out, _ = run_out
    measured = Path(__file__).parent / "validation" / "surface_measured.x3p"
    r = CliRunner()
    res = r.invoke(main, ["compare", str(out), str(measured), "--out", str(tmp_path / "c")])
    assert res.exit_code == 0, res.output
    assert "| standard: static grain count | 1/cm² |" in res.output
    for name in ("compare.csv", "compare.json", "compare.png"):
        assert (tmp_path / "c" / name).stat().st_size > 0
    rows = _rows(tmp_path / "c")
    run = json.loads((out / "summary.json").read_text())
    d = run["body"]["mean_grain_diameter_mm"]
    res = r.invoke(main, ["measure", str(measured), "--grain-diameter", str(d), "--out",
                          str(tmp_path / "m")])
    assert res.exit_code == 0, res.output
    file = json.loads((tmp_path / "m" / "summary.json").read_text())
    assert rows["grain diameter d"]["a"] == rows["grain diameter d"]["b"] == d
    for layer in ("standard", "alternative", "alternative_35"):
        row = rows[f"{layer}: static grain count"]
        assert row["a"] == run[layer]["static_grain_count_per_cm2"]
        assert row["b"] == file[layer]["static_grain_count_per_cm2"]
        assert row["b_minus_a"] == pytest.approx(row["b"] - row["a"])
    assert rows["areal: Sq"]["a"] == run["areal"]["Sq_um"]
    assert rows["standard: surface bonding strength"]["b"] is None
    # the measure folder is a surface too, and gives what its file gives
    res = r.invoke(main, ["compare", str(tmp_path / "m"), str(measured), "--grain-diameter",
                          str(d), "--out", str(tmp_path / "same")])
    assert res.exit_code == 0, res.output
    for row in _rows(tmp_path / "same").values():
        if row["b"] is None:  # the bonding strength, which a measurement lacks
            assert row["a"] is None
        else:
            assert row["a"] == pytest.approx(row["b"], rel=1e-9, abs=1e-12), row


def test_the_grain_finder_on_the_simulated_map_finds_the_particle_layers(run_out, tmp_path):
    """The run's own height map (surface-whole.x3p) measured as if it came from a
    microscope (no levelling: a simulated map is level) gives the run's layer grain
    counts and protrusions. On A80K5V (n_edge 12 and 25, benchmarks/HISTORY.md) the
    layers matched to 0-2 grains of 48-220: so here, on a small sample (23-32 grains
    in the layer), counts within 2 grains. The mean protrusion agrees within 2 % (the
    sphere fit and the raster) plus what the grains counted on one side only can move
    it: a mean of n protrusions, each in [0, s] for the layer's depth s, moves by at
    most k s / (n - k) when k of them are left out. (Equal counts held on the bed one
    processor pours, 23 grains; another processor's bed, another realisation, gave
    31 of 32, the mean protrusion 3.2 % higher.) The surface depth of the alternative
    layer differs by design (a measurement knows no bond shell: d/2), so only the
    standard one is held."""
    out, _ = run_out
    res = CliRunner().invoke(main, ["compare", str(out), str(out / "surface-whole.x3p"),
                                    "--level", "none", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    rows = _rows(tmp_path)
    count = rows["standard: static grain count"]
    run = json.loads((out / "summary.json").read_text())["standard"]
    n = run["static_grain_count"]
    one_grain = run["static_grain_count_per_cm2"] / n  # 1/cm²
    k = round(abs(count["b"] - count["a"]) / one_grain)
    assert count["a"] > 0 and k <= 2, (count, n)
    prot = rows["standard: mean protrusion height"]
    s = run["surface_depth_mm"]
    assert abs(prot["b"] - prot["a"]) <= 0.02 * prot["a"] + k * s / (n - k), (prot, n, k)


def test_config_show_feeds_back(tmp_path):
    r = CliRunner()
    res = r.invoke(main, ["config", "--show"])
    assert res.exit_code == 0 and "[firing]" in res.output
    f = tmp_path / "c.toml"
    f.write_text(res.output)
    res = r.invoke(main, ["config", "--check", str(f)])
    assert res.exit_code == 0 and "valid" in res.output


@pytest.mark.parametrize("args, words", [
    (["run", "A46K5V", "--dressing", "ten"], "--dressing: 'ten' is neither"),
    (["run", "A46K5V", "--compression", "3", "--compression-of-max", "50"], "not both"),
    (["run", "Z46K5X"], "is not a bond"),
    (["measure", "nothing.npz"], "no such snapshot file"),
    (["compare", "nowhere", "tests/validation/surface_measured.x3p"], "neither an output folder"),
    (["compare", "tests", "tests/validation/surface_measured.x3p"], "no summary.json"),
    (["compare", "tests/validation/surface_clean.x3p", "tests/validation/surface_measured.x3p",
      "--grain-diameter", "-1"], "--grain-diameter -1 mm: must be positive"),
    (["measure", "tests/validation/surface_clean.x3p", "--grain-diameter", "0"],
     "must be positive"),
    (["compare", "tests/validation/grains_truth.csv", "tests/validation/surface_clean.x3p"],
     "grains_truth.csv"),
])
def test_bad_run_input_is_one_line(args, words, tmp_path):
    res = CliRunner().invoke(main, args + ["--out", str(tmp_path)])
    assert res.exit_code == EXIT_USAGE, res.output
    assert words in res.output and "Traceback" not in res.output
    assert len(res.output.strip().splitlines()) == 1, res.output


def test_a_bad_config_file_is_one_line(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('[firing]\ntime = "20 m/s"\n')
    res = CliRunner().invoke(main, ["run", "A46K5V", "--config", str(f), "--out", str(tmp_path)])
    assert res.exit_code == EXIT_USAGE
    assert "[firing] time: unit 'm/s' does not fit a time" in res.output
    assert len(res.output.strip().splitlines()) == 1


def test_an_independent_reader_of_the_runs_surface_gets_the_summarys_parameters(run_out):
    """surface.x3p holds the region the summary's areal parameters are computed on, so
    an independent implementation (surfalize, GPL, a test dependency only) computes
    them from the file: the height parameters to 1e-9 (the same formulas, summed in
    another order), and Sdq and Sdr to 1e-9 of our forward-difference and
    triangulated-area variants, which name the estimators it uses (ours by central
    differences are lower on a surface of steps: docs/outputs.md). surfalize takes the
    slopes only of a map without points not measured, so those two are compared on the
    file's map with its few uncovered nodes filled by their nearest neighbour, and the
    summary's own against our variants on the file's map as it is."""
    surfalize = pytest.importorskip("surfalize")
    from scipy import ndimage

    from virtualwheel.measuring.areal import forward_slopes
    from virtualwheel.states.topography import read_surface

    out, _ = run_out
    summary = json.loads((out / "summary.json").read_text())
    a, region = summary["areal"], summary["height_map"]["evaluated_region"]
    s = surfalize.Surface.load(out / "surface.x3p")
    assert s.data.shape == (region["nodes_y"], region["nodes_x"])
    for key, theirs in (("Sa_um", s.Sa()), ("Sq_um", s.Sq()), ("Sz_um", s.Sz()),
                        ("Ssk", s.Ssk()), ("Sku", s.Sku())):
        assert theirs == pytest.approx(a[key], rel=1e-9), key
    ours = read_surface(out / "surface.x3p")
    sdq, sdr = forward_slopes(ours.heights, ours.dx, ours.dy)
    assert (sdq, sdr) == pytest.approx((a["Sdq_forward"], a["Sdr_triangles_percent"]), rel=1e-9)
    hole = np.isnan(ours.heights)
    near = ndimage.distance_transform_edt(hole, return_distances=False, return_indices=True)
    filled = ours.heights[tuple(near)]
    theirs = surfalize.Surface(filled * 1e6, ours.dx * 1e6, ours.dy * 1e6)
    assert (theirs.Sdq(), theirs.Sdr()) == pytest.approx(forward_slopes(filled, ours.dx, ours.dy),
                                                         rel=1e-9)
    assert a["Sdq"] < a["Sdq_forward"] and a["Sdr_percent"] < a["Sdr_triangles_percent"]
