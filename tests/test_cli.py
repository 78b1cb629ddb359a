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
