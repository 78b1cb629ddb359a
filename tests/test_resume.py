"""Checkpoints and resumed runs: a run that saves goes on exactly as one that does
not; a run killed in the pour, the drain or the press and resumed ends with the
same results, bit for bit; a checkpoint of another job, or a damaged one, is refused
with one line."""

import json
from dataclasses import replace

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings, strategies as st
from hypothesis.extra import numpy as hnp

from virtualwheel.checkpoints import CHECKPOINT_FORMAT, CheckpointError, Checkpoints
from virtualwheel.cli import EXIT_USAGE, main
from virtualwheel.packing import PackingSettings
from virtualwheel.pipeline import PressJob, job_digest, run_press

from conftest import assert_same_press_files, kill_once_checkpointed, press_files_of

JOB = PressJob(marking="A46K5V", seed=1, threads=1,
               packing=replace(PackingSettings(), n_edge=6, frames=3))
"""A small sample (~150 particles): the bookkeeping, not the physics, is under test.
One thread: this run takes 2.0-2.5 s on one and 4.6-6.1 s on two (2026-12-14); the
engine's exact restore on two threads is tested in tests/test_engine.py."""


class _Crash(Exception):
    pass


class _CrashingCheckpoints(Checkpoints):
    """Saves at every check and raises after the n-th save where ``when(stage, meta)``."""

    def __init__(self, folder, n, when, job=JOB):
        super().__init__(folder, job_digest(job), interval_s=0.0)
        self.n, self.when, self.seen = n, when, 0

    def save(self, stage, meta, arrays):
        super().save(stage, meta, arrays)
        if self.when(stage, meta):
            self.seen += 1
            if self.seen == self.n:
                raise _Crash


def _assert_same(a, b):
    ra, rb = a.compression.record, b.compression.record
    for name in ra.__dataclass_fields__:
        assert np.array_equal(getattr(ra, name), getattr(rb, name)), name
    assert [s.label for s in a.compression.snapshots] == [s.label for s in b.compression.snapshots]
    for s, t in zip(a.compression.snapshots, b.compression.snapshots):
        assert np.array_equal(s.positions, t.positions) and np.array_equal(s.contacts, t.contacts)
    assert np.array_equal(a.packing.checkpoint.positions, b.packing.checkpoint.positions)
    assert a.packing.inserted == b.packing.inserted and a.compression.steps == b.compression.steps
    assert len(a.packing.frames) == len(b.packing.frames)


@pytest.fixture(scope="module")
def plain():
    return run_press(JOB)


def test_saving_changes_nothing(plain, tmp_path):
    ck = Checkpoints(tmp_path, job_digest(JOB), interval_s=0.0)
    saved = run_press(JOB, checkpoints=ck)
    assert ck.saves > 100  # at every check of the pour, the drain and the press
    _assert_same(plain, saved)


@pytest.mark.parametrize("n, when", [
    (3, lambda stage, meta: stage == "pour" and meta["phase"] == "fill"),
    (2, lambda stage, meta: stage == "pour" and meta["phase"] == "drain"),
    (5, lambda stage, meta: stage == "press"),
], ids=["pour", "drain", "press"])
def test_a_crashed_run_resumes_bitwise(plain, tmp_path, n, when):
    with pytest.raises(_Crash):
        run_press(JOB, checkpoints=_CrashingCheckpoints(tmp_path, n, when))
    resumed = run_press(JOB, checkpoints=Checkpoints(tmp_path, job_digest(JOB), None))
    _assert_same(plain, resumed)


def test_another_jobs_or_a_damaged_checkpoint_is_refused(tmp_path):
    ck = Checkpoints(tmp_path, job_digest(JOB), interval_s=0.0)
    ck.save("press", {"x": 1}, {"a": np.zeros(3)})
    other = replace(JOB, seed=2)
    with pytest.raises(CheckpointError, match="other settings"):
        Checkpoints(tmp_path, job_digest(other)).load()
    data = ck.path.read_bytes()
    ck.path.write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match="not a readable checkpoint"):
        ck.load()
    np.savez(ck.path, a=np.zeros(2))
    with pytest.raises(CheckpointError, match="no valid 'meta'"):
        ck.load()
    old = {"format": 3, "digest": job_digest(JOB), "stage": "press", "meta": {}}
    np.savez(ck.path, meta=np.array(json.dumps(old)), a=np.zeros(2))  # one member an array
    with pytest.raises(CheckpointError, match=f"format 3, this version reads {CHECKPOINT_FORMAT}"):
        ck.load()
    assert Checkpoints(tmp_path / "none", "x").load() is None


def test_the_processes_of_a_job_save_together_and_one_writes(tmp_path):
    """The decision to save is the one ``agree`` makes of this process's (under MPI:
    whether any rank's interval has passed), and every process then takes the state
    (a collective step on LAMMPS), while only the one that writes saves a file."""
    clock = [0.0]
    taken = []

    def state():
        taken.append(clock[0])
        return {"t": clock[0]}, {"a": np.zeros(1)}

    writer = Checkpoints(tmp_path / "w", "d", interval_s=10.0, clock=lambda: clock[0])
    other = Checkpoints(tmp_path / "o", "d", interval_s=10.0, clock=lambda: clock[0],
                        writes=False)
    clock[0] = 5.0
    writer.maybe("press", state, agree=lambda due: True)  # another rank's interval passed
    other.maybe("press", state, agree=lambda due: False)  # nobody's has
    assert taken == [5.0] and writer.load().meta == {"t": 5.0}
    clock[0] = 20.0
    other.maybe("press", state)
    assert taken == [5.0, 20.0] and not other.path.exists() and other.saves == 0
    other.maybe("press", state)  # its interval runs from the state it took
    assert taken == [5.0, 20.0]
    other.clear()
    writer.clear()
    assert not writer.path.exists()


_ARRAYS = st.dictionaries(
    st.text(min_size=1, max_size=8),
    hnp.arrays(st.sampled_from([np.float64, np.int64, np.uint8, np.bool_, np.float32,
                                np.dtype("<U5")]),
               hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=4)),
    max_size=6)


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(arrays=_ARRAYS)
def test_a_checkpoint_gives_its_arrays_back(tmp_path, arrays):
    """Any arrays (any dtype of the stages', 0-d and empty ones too) come back with
    their names, dtypes, shapes and bytes."""
    ck = Checkpoints(tmp_path, "d", interval_s=0.0)
    ck.save("press", {"k": 1}, arrays)
    got = ck.load().arrays
    assert got.keys() == arrays.keys()
    for name, a in arrays.items():
        b = got[name]
        assert b.dtype == a.dtype and b.shape == a.shape
        assert b.tobytes() == a.tobytes(), name  # NaNs too, bit for bit


def test_a_checkpoint_whose_index_misses_its_blob_is_refused(tmp_path):
    ck = Checkpoints(tmp_path, "d", interval_s=0.0)
    ck.save("press", {}, {"x": np.arange(10.0)})  # 80 bytes in a blob of 128
    with np.load(ck.path) as z:
        head, blob = json.loads(str(z["meta"])), z["blob"]
    for entry in ([["x", "<f8", [17], 0]], [["x", "<f8", [10], 64]], [["x", "|O", [1], 0]],
                  [["x", "<f8", [-1], 0]], "x"):
        np.savez(ck.path, meta=np.array(json.dumps({**head, "arrays": entry})), blob=blob)
        with pytest.raises(CheckpointError, match="not a readable checkpoint"):
            ck.load()


PRESS_ARGS = ["A46K5V", "--n-edge", "6", "--seed", "1", "--threads", "1",
              "--levels-of-max", "0,50,100", "--quiet"]


@pytest.fixture(scope="module")
def press_files(tmp_path_factory):
    out = tmp_path_factory.mktemp("uninterrupted")
    res = CliRunner().invoke(main, ["press", *PRESS_ARGS, "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert not (out / "checkpoint").exists()  # removed once the run ended
    return press_files_of(out)


@pytest.mark.parametrize("stage", ["pour", "press"])
def test_kill_9_then_resume(press_files, tmp_path, stage):
    """A real fault: SIGKILL of the command once it has checkpointed in ``stage``."""
    out = tmp_path / "out"
    kill_once_checkpointed(["press", *PRESS_ARGS, "--out", str(out), "--checkpoint-every", "0"],
                           out, stage)
    again = CliRunner().invoke(main, ["press", *PRESS_ARGS, "--out", str(out)])
    assert again.exit_code == EXIT_USAGE and "--resume" in again.output  # not overwritten
    res = CliRunner().invoke(main, ["press", "--resume", str(out), "--quiet"])
    assert res.exit_code == 0, res.output
    assert_same_press_files(press_files, press_files_of(out))
    assert not (out / "checkpoint").exists()


def test_resume_errors_are_one_line(tmp_path):
    for args, words in [
        (["press", "--resume", str(tmp_path)], "no checkpoint to resume"),
        (["press", "A46K5V", "--resume", str(tmp_path)], "give MARKING only to a new run"),
        (["press", "--resume", str(tmp_path), "--levels", "1"], "--levels only to a new run"),
        (["run", "--resume", str(tmp_path), "--seed", "3"], "only to a new run"),
    ]:
        res = CliRunner().invoke(main, args)
        assert res.exit_code == EXIT_USAGE, (args, res.output)
        assert words in res.output and "Traceback" not in res.output


def test_a_finished_run_leaves_no_checkpoint(tmp_path, monkeypatch):
    """Checkpoints are saved on the way (every 0.25 s; at every check, 0, this run
    made ~950 saves, 30 of its 34 s) and none is left at the end."""
    saved = []
    real_save = Checkpoints.save

    def counted(self, stage, meta, arrays):
        saved.append(stage)
        real_save(self, stage, meta, arrays)

    monkeypatch.setattr(Checkpoints, "save", counted)
    out = tmp_path / "run"
    res = CliRunner().invoke(main, ["run", "A46K5V", "--n-edge", "5", "--quiet",
                                    "--checkpoint-every", "0.25", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "press" in saved
    assert (out / "summary.json").exists() and not (out / "checkpoint").exists()


def test_a_pour_crashed_between_taps_resumes_bitwise(tmp_path):
    """A tapped pour killed while the bed settles from its second tap goes on as if it
    had never stopped: the taps done are part of the saved pour."""
    job = replace(JOB, packing=replace(JOB.packing, taps=3))
    plain = run_press(job)
    second_tap = _CrashingCheckpoints(
        tmp_path, 3, lambda stage, meta: stage == "pour" and meta["taps_done"] == 2, job)
    with pytest.raises(_Crash):
        run_press(job, checkpoints=second_tap)
    resumed = run_press(job, checkpoints=Checkpoints(tmp_path, job_digest(job), None))
    _assert_same(plain, resumed)
