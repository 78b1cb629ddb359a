"""Damaged input files of every kind a user brings, at every entry point that reads
them: each is refused with one line naming the file and exit code 2 (or, where the
damage leaves a valid file, read); never a traceback. Plus a fuzz of the
configuration loader and the guards that stop a run going wrong."""

from dataclasses import replace

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings, strategies as st

from virtualwheel.checkpoints import Checkpoints
from virtualwheel.cli import EXIT_SIMULATION, EXIT_USAGE, main
from virtualwheel.config import (ConfigError, RunConfig, config_from_dict, load_config,
                                 show_config, with_overrides)
from virtualwheel.dem.errors import NonFiniteStateError
from virtualwheel.pipeline import job_digest, press_job

SMALL = ["--n-edge", "5", "--seed", "2", "--quiet"]
"""A tiny bed (~100 particles): files, not physics, are under test."""


def _invoke(args):
    return CliRunner().invoke(main, args, catch_exceptions=True)


def _assert_clean(res, args, may_succeed):
    """Exit 2 with one error line naming what failed, or (where allowed) success."""
    assert res.exception is None or isinstance(res.exception, SystemExit), \
        (args, repr(res.exception))
    assert "Traceback" not in res.output, (args, res.output)
    if res.exit_code == 0 and may_succeed:
        return
    assert res.exit_code == EXIT_USAGE, (args, res.exit_code, res.output)
    errors = [line for line in res.output.splitlines() if line.startswith("virtualwheel: error")]
    assert len(errors) == 1, (args, res.output)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """One valid file of each kind, made by the commands that write them."""
    d = tmp_path_factory.mktemp("valid")
    for args in (["press", "A46K5V", "--levels-of-max", "100", "--out", str(d / "p"), *SMALL],
                 ["fire", str(d / "p" / "snapshots" / "m100.npz"), "--out", str(d / "f"),
                  "--quiet"],
                 ["dress", str(d / "f" / "fired.npz"), "--out", str(d / "d"), "--quiet"],
                 ["convert", str(d / "p" / "snapshots" / "m100.npz"), str(d / "bed.dump")],
                 ["convert", str(d / "p" / "snapshots" / "m100.npz"), str(d / "bed.data"),
                  "--marking", "A46K5V"]):
        res = _invoke(args)
        assert res.exit_code == 0, (args, res.output)
    (d / "run.toml").write_text(show_config(RunConfig()))
    return {"snapshot": d / "p" / "snapshots" / "m100.npz", "fired": d / "f" / "fired.npz",
            "dressed": d / "d" / "dressed.npz", "dump": d / "bed.dump",
            "data": d / "bed.data"}


def _damaged(data: bytes, how: str) -> bytes:
    rng = np.random.default_rng(len(data))
    if how == "empty":
        return b""
    if how == "truncated":
        return data[: len(data) // 2]
    if how == "garbage":
        return rng.integers(0, 256, len(data), dtype=np.uint8).tobytes()
    # bytes flipped in the middle: a text file may stay valid
    b = bytearray(data)
    for k in rng.integers(len(b) // 4, 3 * len(b) // 4, 8):
        b[k] ^= 0x5A
    return bytes(b)


DAMAGE = ("empty", "truncated", "garbage", "flipped")
READERS = {
    # kind: commands that read it ({f}: the damaged file, {o}: an output folder)
    "snapshot": (["fire", "{f}", "--out", "{o}", "--quiet"],
                 ["measure", "{f}", "--out", "{o}", "--quiet"],
                 ["convert", "{f}", "{o}/x.dump"]),
    "fired": (["dress", "{f}", "--out", "{o}", "--quiet"],
              ["measure", "{f}", "--out", "{o}", "--quiet"]),
    "dressed": (["measure", "{f}", "--out", "{o}", "--quiet"],),
    "dump": (["run", "A46K5V", "--from-dump", "{f}", "--out", "{o}", "--quiet"],
             ["fire", "--from-dump", "{f}", "--marking", "A46K5V", "--out", "{o}", "--quiet"],
             ["convert", "{f}", "{o}/x.npz", "--marking", "A46K5V"]),
    "data": (["fire", "--from-dump", "{f}", "--marking", "A46K5V", "--out", "{o}", "--quiet"],
             ["convert", "{f}", "{o}/x.npz", "--marking", "A46K5V"]),
}
CASES = [(kind, k, how) for kind, cmds in READERS.items() for k in range(len(cmds))
         for how in DAMAGE]


@pytest.mark.parametrize("kind, k, how", CASES, ids=[f"{a}-{b}-{c}" for a, b, c in CASES])
def test_a_damaged_file_is_one_line(files, tmp_path, kind, k, how):
    src = files[kind]
    bad = tmp_path / f"bad{''.join(src.suffixes)}"
    bad.write_bytes(_damaged(src.read_bytes(), how))
    args = [a.format(f=bad, o=tmp_path / "out") for a in READERS[kind][k]]
    # a text file with a few bytes changed may still be a valid bed
    _assert_clean(_invoke(args), args, may_succeed=how == "flipped" and kind in ("dump", "data"))


FLIP_TRIALS = 40


@pytest.mark.parametrize("kind", ["snapshot", "fired", "dressed"])
def test_flipped_bytes_anywhere_in_a_stage_file(files, tmp_path, kind):
    """Flips at random places of a compressed stage file (a bad CRC, a bad deflate
    stream, a bad header...): each read gives a SnapshotFormatError or the file."""
    from virtualwheel.states.snapshot import SnapshotFormatError
    from virtualwheel.states.stages import load_dressed, load_fired, load_snapshot

    read = {"snapshot": load_snapshot, "fired": load_fired, "dressed": load_dressed}[kind]
    data = files[kind].read_bytes()
    rng = np.random.default_rng(7)
    bad = tmp_path / "bad.npz"
    failed = 0
    for _ in range(FLIP_TRIALS):
        b = bytearray(data)
        for k in rng.integers(0, len(b), 4):
            b[k] ^= 1 << int(rng.integers(8))
        bad.write_bytes(bytes(b))
        try:
            read(bad)
        except SnapshotFormatError as exc:
            assert str(bad) in str(exc) and "\n" not in str(exc)
            failed += 1
    assert failed > FLIP_TRIALS // 2  # most flips are caught (a CRC covers every member)


@pytest.mark.parametrize("how", DAMAGE)
def test_a_damaged_config_is_one_line(tmp_path, how):
    f = tmp_path / "run.toml"
    f.write_bytes(_damaged(show_config(RunConfig()).encode(), how))
    res = _invoke(["config", "--check", str(f)])
    # TOML has no end marker: an empty or cut file, or one with flips in its comments,
    # can be a valid (shorter) configuration; garbage never is
    _assert_clean(res, how, may_succeed=how != "garbage")


@pytest.mark.parametrize("how", DAMAGE)
def test_a_damaged_checkpoint_is_one_line(tmp_path, how):
    out = tmp_path / "out"
    # what a run killed in its press leaves: its settings and its state
    cfg = with_overrides(RunConfig(), seed=2, n_edge=5)
    cfg = replace(cfg, compression=replace(cfg.compression,
                                           levels_of_max_percent=(0.0, 25.0, 50.0, 75.0, 100.0)))
    ck = Checkpoints(out / "checkpoint", job_digest(press_job(cfg)), 0.0)
    ck.save("press", {}, {"x": np.zeros(4)})
    (out / "checkpoint" / "run.toml").write_text(show_config(cfg))
    (out / "checkpoint" / "job.json").write_text('{"command": "press"}')
    ck.path.write_bytes(_damaged(ck.path.read_bytes(), how))
    res = _invoke(["press", "--resume", str(out), "--quiet"])
    _assert_clean(res, how, may_succeed=False)
    assert "not a readable checkpoint" in res.output or "no valid 'meta'" in res.output, \
        res.output


_VALUES = st.one_of(st.integers(-10**6, 10**6), st.floats(allow_nan=True), st.booleans(),
                    st.text(max_size=12), st.sampled_from(["0.1 mm", "5 %", "20 h", "-3 s",
                                                           "1e9 N/mm²", "300 mm/min", "110 %"]),
                    st.lists(st.sampled_from(["0 %", "50 %", "x"]), max_size=3))
_SECTIONS = [f.name for f in RunConfig.__dataclass_fields__.values()] + ["nonsense"]


@st.composite
def _config_dicts(draw):
    """TOML-like dicts: real sections and keys (and some wrong ones), random values."""
    base = RunConfig()
    data = {}
    for section in draw(st.lists(st.sampled_from(_SECTIONS), max_size=3, unique=True)):
        keys = list(getattr(base, section).__dataclass_fields__) if section != "nonsense" \
            else ["x"]
        keys = [k.removesuffix("_percent") for k in keys] + ["depth", "bogus"]
        data[section] = draw(st.dictionaries(st.sampled_from(keys), _VALUES, max_size=4))
    return data


FUZZ_CASES = 400


@settings(max_examples=FUZZ_CASES, deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(_config_dicts())
def test_the_config_loader_takes_anything_or_says_why(data):
    try:
        cfg = config_from_dict(data, "fuzz.toml")
    except ConfigError as exc:
        msg = str(exc)
        assert msg.startswith("fuzz.toml") and "\n" not in msg, msg
    else:
        assert isinstance(cfg, RunConfig)


def test_a_run_that_goes_wrong_keeps_its_last_checkpoint(tmp_path, monkeypatch):
    """A blow-up in the press (injected: the engine reports a non-finite state) stops
    the command with one line and exit code 3; the checkpoint saved before it stays,
    and resuming from it (the fault gone) ends as an uninterrupted run."""
    from virtualwheel.dem import engine

    out = tmp_path / "out"
    calls = {"n": 0}
    real_run = engine.Simulation.run

    def failing_run(self, nsteps):
        if self.plate_height is not None:  # the press
            calls["n"] += 1
            if calls["n"] == 50:
                raise NonFiniteStateError("particle 7 got a non-finite velocity: the time "
                                          "step is too large for the contact stiffness")
        return real_run(self, nsteps)

    monkeypatch.setattr(engine.Simulation, "run", failing_run)
    args = ["press", "A46K5V", "--levels-of-max", "0,100", *SMALL]
    res = _invoke([*args, "--out", str(out), "--checkpoint-every", "0"])
    assert res.exit_code == EXIT_SIMULATION and "non-finite" in res.output, res.output
    assert len(res.output.strip().splitlines()) == 1
    assert (out / "checkpoint" / "checkpoint.npz").exists() and not (out / "press.json").exists()
    monkeypatch.setattr(engine.Simulation, "run", real_run)
    assert _invoke(["press", "--resume", str(out), "--quiet"]).exit_code == 0
    clean = tmp_path / "clean"
    assert _invoke([*args, "--out", str(clean)]).exit_code == 0
    assert (out / "compression.csv").read_bytes() == (clean / "compression.csv").read_bytes()


def test_load_config_names_the_file_for_bad_bytes(tmp_path):
    f = tmp_path / "c.toml"
    f.write_bytes(b"\xff\xfe[run]\n")
    with pytest.raises(ConfigError, match="c.toml"):
        load_config(f)


@pytest.mark.parametrize("key, value", [
    ("drain_stages", 0), ("max_drain_steps", -5), ("frames", -1), ("skin_fraction", 0.0),
    ("expected_packing_fraction", 0.8), ("overfill", -0.1), ("full_quantile", 1.5),
    ("settle_energy_ratio", 0.0), ("max_pour_time", "-2 s"), ("n_edge", 0),
])
def test_a_pour_setting_out_of_range_is_one_line(key, value):
    with pytest.raises(ConfigError, match=f"fuzz.toml: \\[packing\\] .*{key}"):
        config_from_dict({"packing": {key: value}}, "fuzz.toml")
