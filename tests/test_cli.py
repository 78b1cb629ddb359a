"""The command line: the press job end to end on a small sample, and bad input."""

import csv
import json

import pytest
from click.testing import CliRunner

from virtualwheel.cli import EXIT_USAGE, main


@pytest.fixture(scope="module")
def press_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("press")
    res = CliRunner().invoke(main, ["press", "C30L5V", "--n-edge", "7", "--levels", "1,2",
                                    "--levels-of-max", "0,50,100", "--seed", "4",
                                    "--threads", "2", "--out", str(out), "--quiet"])
    assert res.exit_code == 0, res.output
    return out, res.output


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
                                    "--threads", "2", "--dressing", "20%", "--out", str(out),
                                    "--quiet"])
    assert res.exit_code == 0, res.output
    return out, res.output


def test_run_writes_every_file(run_out):
    out, text = run_out
    for name in ("summary.json", "grains.csv", "particles.vtp", "necks.vtp", "surface.vti",
                 "surface.x3p", "surface_height.png", "surface_protrusion.png",
                 "surface_bonding.png", "grain_count_vs_depth.csv", "press/compression.csv"):
        assert (out / name).stat().st_size > 0, name
    s = json.loads((out / "summary.json").read_text())
    for layer in ("standard", "alternative"):
        for key in ("static_grain_count_per_cm2", "mean_protrusion_mm", "mean_bonding_strength_n",
                    "mean_pore_volume_mm3", "total_pore_volume_mm3_per_mm2"):
            assert s[layer][key] is not None and s[layer][key] > 0, (layer, key)
    assert s["standard"]["surface_depth_mm"] == 0.1
    assert s["alternative"]["surface_depth_mm"] == pytest.approx(
        s["firing"]["mean_fired_radius_mm"])
    assert s["settings"]["dressing"]["depth"] == "20 %"
    assert s["settings"]["firing"]["time"] == "20 h"
    assert s["dressing"]["depth_of_d_mean_percent"] == pytest.approx(20.0)
    assert s["firing"]["mass_balance_residual"] < 1e-12
    with open(out / "grains.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == max(s["standard"]["static_grain_count"],
                            s["alternative"]["static_grain_count"])
    assert {"x_mm", "y_mm", "radius_mm", "state", "protrusion_alternative_mm",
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
])
def test_bad_run_input_is_one_line(args, words, tmp_path):
    res = CliRunner().invoke(main, args + ["--out", str(tmp_path)])
    assert res.exit_code == EXIT_USAGE, res.output
    assert words in res.output and "Traceback" not in res.output


def test_a_bad_config_file_is_one_line(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('[firing]\ntime = "20 m/s"\n')
    res = CliRunner().invoke(main, ["run", "A46K5V", "--config", str(f), "--out", str(tmp_path)])
    assert res.exit_code == EXIT_USAGE
    assert "[firing] time: unit 'm/s' does not fit a time" in res.output
    assert len(res.output.strip().splitlines()) == 1
