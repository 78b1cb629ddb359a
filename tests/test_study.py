"""Studies on Dask: a tiny study end to end, the cache, a killed worker, a killed run."""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import replace

import pandas as pd
import pytest

from virtualwheel.config import RunConfig
from virtualwheel.report.html import write_report
from virtualwheel.study.runner import default_workers, oversubscription_warning, run_study
from virtualwheel.study.spec import StudySpec, load_study, preset

N_EDGE = 5
"""Tiny beds (~110 particles): the study machinery, not the physics, is under test."""
THREADS = 1
"""Engine threads per press: two one-thread workers press the two grits side by side.
On two threads (the default) one worker pressed them one after the other, and a
~110-particle bed gains nothing from a second thread: the tiny study took 22 s that
way (2026-12-14), most of it the two presses' 7 and 10 s."""
WAIT_S = 600
"""How long a kill test waits for its first result: a bound, not a timing (a fresh
clone compiles the kernels in new worker processes; on a slow day that took > 120 s)."""
ARGS = ["--grits", "46,80", "--levels-of-max", "0,50,100", "--dressing", "10%,0.1mm",
        "--n-edge", str(N_EDGE), "--threads", str(THREADS)]


def tiny_spec(**kw) -> StudySpec:
    base = RunConfig()
    base = replace(base, packing=replace(base.packing, n_edge=N_EDGE))
    kw.setdefault("map_grits", (80,))
    kw.setdefault("threads", THREADS)
    kw.setdefault("grits", (46, 80))
    kw.setdefault("levels_of_max", (0.0, 50.0, 100.0))
    kw.setdefault("dressings", ("10 %", "0.1 mm"))
    return StudySpec(base=base, **kw)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    return out, run_study(tiny_spec(), out)


def test_tiny_study_table(tiny):
    out, res = tiny
    t = res.table
    assert len(t) == 2 * 3 * 2 * 3  # grits x levels x dressings x surface depths
    assert res.computed == 6 and res.cached == 0
    assert set(t.dressing) == {"10 %", "0.1 mm"}
    assert set(t.surface_depth_definition) == {"standard", "alternative", "alternative_35"}
    for col in ("static_grain_count_per_cm2", "mean_protrusion_mm", "mean_pore_volume_mm3",
                "total_pore_volume_mm3_per_mm2", "mean_bonding_strength_n", "pressure_psi"):
        assert col in t and t[col].notna().all(), col
    assert (t.dressing_depth_mm[t.dressing == "0.1 mm"] == 0.1).all()
    assert pd.read_parquet(out / "results.parquet").equals(t)
    # every level's bed is pressed once: one press per grit, levels from its snapshots
    assert len(res.presses) == 2
    assert t.groupby("grit").max_feasible_compression_percent.nunique().eq(1).all()


def test_a_rerun_hits_the_cache(tiny):
    out, first = tiny
    lines = []
    again = run_study(tiny_spec(), out, workers=2, progress=lines.append)  # another cluster
    assert again.computed == 0 and again.cached == 6  # shape, the same cache
    oversubscribed = 2 * THREADS > (os.cpu_count() or 1)
    assert any(line.startswith("[warning] 2 workers x 1") for line in lines) == oversubscribed
    assert again.table.equals(first.table)


def test_a_study_grinds_at_its_work_speeds(tiny, tmp_path):
    # the tiny study's presses (its cache copied, not its folder shared) grind at the
    # maximum level: one row per dressing and work speed, h_eq = a_e v_w / v_s, and a
    # rerun gives them from the cache
    import shutil

    from virtualwheel.study.tasks import CACHE

    shutil.copytree(tiny[0] / CACHE, tmp_path / CACHE)
    out = tmp_path
    grinding = replace(RunConfig().grinding, wheel_diameter=0.05, length=2e-3, width=1e-3,
                       grid_spacing=4e-6)
    spec = tiny_spec(grits=(46,), levels_of_max=(100.0,), dressings=("10 %",),
                     work_speeds=(10 / 60, 30 / 60))
    spec = replace(spec, base=replace(spec.base, grinding=grinding))
    res = run_study(spec, out)
    g = res.grinding
    assert len(g) == 2 and list(g.work_speed_m_min) == pytest.approx([10.0, 30.0])
    assert g.equivalent_chip_thickness_um.to_numpy() == pytest.approx(
        10.0 * g.work_speed_m_min.to_numpy() / 60.0 / 30.0)
    assert (g.Ra_um > 0).all() and (g.thread_height_um > 12).all()
    assert pd.read_parquet(out / "grinding.parquet").equals(g)
    again = run_study(spec, out)
    assert again.cached == 1 and again.grinding.equals(g)
    with pytest.raises(ValueError, match="none of the grinding levels"):
        tiny_spec(levels_of_max=(50.0,), work_speeds=(0.1,))


def test_oversubscribed_workers_are_warned_of():
    line = oversubscription_warning(2, 2, 2)
    assert line.startswith("[warning] 2 workers x 2 engine threads on 2 cores")
    assert line.endswith("use --workers 1")
    assert oversubscription_warning(2, 1, 2) is None
    assert oversubscription_warning(1, 2, 2) is None
    assert oversubscription_warning(3, 2, 4).endswith("use --workers 2")


def test_figures_and_report_from_the_table(tiny):
    out, _ = tiny
    report, drawn, skipped = write_report(out)
    for number in ("17", "18", "19", "20", "21", "22", "23", "24", "25", "29", "30", "33",
                   "35", "37", "39", "41", "44"):
        assert number in drawn and (out / "figures" / f"figure{number}.png").stat().st_size > 0
    assert "38" in skipped  # no grit 20 in this study
    findings = pd.read_csv(out / "findings.csv")
    assert len(findings) == 17 and set(findings.here) <= {"reproduced", "partly", "not",
                                                          "not tested"}
    assert findings["by construction"].notna().sum() == 6  # marked, with the reason
    text = report.read_text()
    assert "The paper's findings" in text
    assert text.count("data:image/png;base64,") == len(drawn)
    assert "http://" not in text and "https://" not in text  # opens with no network


def test_a_killed_worker_changes_nothing(tiny, tmp_path):
    from dask.distributed import Client, LocalCluster

    _, reference = tiny
    killed = []
    # as many workers as the cores hold presses of the spec's thread count: more would
    # oversubscribe the cores, and OpenMP's spinning barriers then slow the presses
    # (measured: 285 s for this test with 2 workers x 2 threads on 2 cores, 8 s now)
    workers = default_workers(tiny_spec().press_threads())
    with LocalCluster(n_workers=workers, threads_per_worker=1, host="127.0.0.1",
                      dashboard_address=None) as cluster, Client(cluster) as client:
        pids = list(client.run(os.getpid).values())
        result = {}
        th = threading.Thread(target=lambda: result.update(
            r=run_study(tiny_spec(), tmp_path, scheduler=cluster.scheduler_address)))
        th.start()
        deadline = time.time() + WAIT_S
        while time.time() < deadline and not killed:
            if list((tmp_path / "cache").glob("press-*")):
                os.kill(pids[0], signal.SIGKILL)
                killed.append(pids[0])
            time.sleep(0.05)
        th.join(WAIT_S)
    assert killed, "the study ended before a worker could be killed"
    pd.testing.assert_frame_equal(result["r"].table, reference.table)


def test_a_killed_study_resumes(tiny, tmp_path):
    _, reference = tiny
    cmd = [sys.executable, "-m", "virtualwheel.cli", "study", *ARGS, "--out", str(tmp_path),
           "--quiet"]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.time() + WAIT_S
    while time.time() < deadline and not list((tmp_path / "cache").glob("point-*.json")):
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)  # the run and its workers, as a killed job
    proc.wait()
    done = len(list((tmp_path / "cache").glob("point-*.json")))
    assert 1 <= done
    assert not (tmp_path / "results.parquet").exists() or done == 6
    resumed = run_study(tiny_spec(map_grits=()), tmp_path)  # the CLI keeps no maps
    assert resumed.cached >= done  # nothing finished is lost ...
    assert resumed.computed + resumed.cached == 6  # ... and nothing is counted twice
    cols = [c for c in reference.table if c != "maps_file"]
    pd.testing.assert_frame_equal(resumed.table[cols], reference.table[cols])


def test_a_study_killed_in_a_press_resumes_it(tiny, tmp_path):
    """Killed while a press runs (its checkpoint saved), the study reruns from that
    checkpoint: the same table, and the checkpoint is gone once the press is done."""
    _, reference = tiny
    cfg = tmp_path / "ck.toml"
    cfg.write_text('[run]\ncheckpoint_every = "0 s"\n')
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "virtualwheel.cli", "study", *ARGS, "--config", str(cfg),
           "--out", str(out), "--quiet"]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.time() + WAIT_S
    while time.time() < deadline and proc.poll() is None \
            and not list((out / "cache").glob("press-*.checkpoint/checkpoint.npz")):
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert list((out / "cache").glob("press-*.checkpoint/checkpoint.npz"))
    resumed = run_study(tiny_spec(map_grits=()), out)
    cols = [c for c in reference.table if c != "maps_file"]
    pd.testing.assert_frame_equal(resumed.table[cols], reference.table[cols])
    assert not list((out / "cache").glob("press-*.checkpoint"))


def test_a_damaged_study_folder(tiny, tmp_path):
    """Damaged cache entries are done again (same table); a damaged table or settings
    file makes `report` say so in one line."""
    import shutil

    from click.testing import CliRunner

    from virtualwheel.cli import EXIT_USAGE, main

    src, reference = tiny
    out = tmp_path / "s"
    shutil.copytree(src, out)
    point = sorted((out / "cache").glob("point-*.json"))[0]
    point.write_bytes(point.read_bytes()[:40])
    press = sorted((out / "cache").glob("press-*/press.json"))[0]
    press.write_text("{")
    again = run_study(tiny_spec(), out)
    assert again.computed == 1  # the damaged point; the press is redone, its other points kept
    assert json.loads(press.read_text())["particle_count"] > 0
    cols = [c for c in reference.table if c != "maps_file"]
    pd.testing.assert_frame_equal(again.table[cols], reference.table[cols])
    for name, data in (("results.parquet", b"PAR1 not parquet"), ("curves.parquet", b""),
                       ("study.json", b"{ ")):
        bad = tmp_path / f"bad-{name}"
        shutil.copytree(out, bad)
        (bad / name).write_bytes(data)
        r = CliRunner().invoke(main, ["report", str(bad)])
        errors = [line for line in r.output.splitlines() if line.startswith("virtualwheel: error")]
        assert r.exit_code == EXIT_USAGE and len(errors) == 1 and name in errors[0], r.output
        assert "Traceback" not in r.output


def test_study_files_and_presets(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('[study]\ngrits = [30, 60]\nlevels_of_max = ["0 %", "100 %"]\n'
                 'dressings = ["10 %"]\n[packing]\nn_edge = 9\n')
    spec = load_study(f)
    assert spec.grits == (30, 60) and spec.levels_of_max == (0.0, 100.0)
    assert spec.base.packing.n_edge == 9
    paper = preset("paper")
    assert paper.grits == (20, 24, 30, 36, 46, 54, 60, 70, 80)
    assert len(paper.presses()) == 9 and len(paper.points()) == 99
    at_max = {p.grit: p.dressings for p in paper.points() if p.level_of_max == 100.0}
    assert "0.1 mm" in at_max[20] and "60 %" in at_max[20]  # a grit of the sweep
    assert at_max[24] == ("10 %", "0.1 mm")  # not in the paper's dressing sweep
    assert sum(len(d) for d in at_max.values()) == 6 * 8 + 3 * 2  # 10 %, 0.1 mm, 6 more
    spelled = StudySpec(dressings=("10%", "10 %", "0.10mm", "100 um"))
    assert spelled.dressings == ("10 %", "0.1 mm")  # one spelling, one cache entry
    f.write_text('[study]\ngrits = [46]\nlevels_of_max = [100]\nwork_speeds = ["3 m/min", '
                 '"30 m/min"]\ndepths_of_cut = ["5 um"]\n')
    ground = load_study(f)
    assert [g.work_speed for g in ground.grindings()] == pytest.approx([0.05, 0.5])
    assert [g.depth_of_cut for g in ground.grindings()] == pytest.approx([5e-6, 5e-6])
    assert not paper.grindings()
    f.write_text('[study]\ngrit = [30]\n')
    with pytest.raises(ValueError, match=r"\[study\] grit: unknown key"):
        load_study(f)


def test_report_command_and_bad_input(tiny, tmp_path):
    from click.testing import CliRunner

    from virtualwheel.cli import main

    out, _ = tiny
    r = CliRunner().invoke(main, ["report", str(out)])
    assert r.exit_code == 0 and "figures (17, 18" in r.output, r.output
    for args, words in ((["report", str(tmp_path)], "not a finished study folder"),
                        (["study", "--grits", "46,x"], "--grits"),
                        (["study", "--grits", "46", "--dressing", "deep"], "neither a depth"),
                        (["study", "--grits", "7"], "grit")):
        r = CliRunner().invoke(main, args)
        assert r.exit_code != 0 and words in r.output, (args, r.output)
        errors = [line for line in r.output.splitlines() if "rror" in line]
        assert "Traceback" not in r.output and len(errors) == 1, r.output  # one line
