"""A LAMMPS pour-and-press killed mid-run resumes from its checkpoint (LAMMPS'
restart file, with the contact histories, inside ours) and ends as the run that was
not killed: bit for bit on the same ranks, when both save at the same points (each
save sets the LAMMPS run up anew, so where saves fall is part of the run: the
resumed runs here save at every check, as the killed one did). One rank killed in
the press, two ranks in the pour. Skipped where the lammps extra is not installed."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from virtualwheel.dem.lammps_engine import lammps_available

from conftest import assert_same_press_files, kill_once_checkpointed, press_files_of

needs_lammps = pytest.mark.skipif(not lammps_available(),
                                  reason="the lammps extra is not installed")

PRESS_ARGS = ["A60K5V", "--n-edge", "5", "--engine", "lammps", "--quiet",
              "--checkpoint-every", "0"]
"""~105 particles, saving at every check."""

FEWER_CHECKS = """\
[packing]
check_interval_time = "0.001 s"
[compression]
record_every = "0.2 %"
keep_every = "0.2 %"
pressure_limit = "1 N/mm²"
"""
"""Checks (and so saves, each of which sets the LAMMPS run up anew) 5-10 times apart
than the defaults', and the press stopped at 1 N/mm² (about two thirds of its way to
the maximum): what is tested is where the saves fall, not how many there are nor
where the press ends."""


def _press(args: list[str]) -> None:
    """``virtualwheel press ARGS`` as a user runs it (--np relaunches it under mpirun)."""
    env = {k: v for k, v in os.environ.items() if k != "VIRTUALWHEEL_MPI_CHILD"}
    res = subprocess.run([sys.executable, "-m", "virtualwheel.cli", "press", *args],
                         capture_output=True, text=True, env=env, timeout=600)
    assert res.returncode == 0, res.stdout + res.stderr


@needs_lammps
@pytest.mark.parametrize("ranks, stage", [(1, "press"), (2, "pour")])
def test_a_killed_lammps_press_resumes_and_ends_as_the_run_not_killed(tmp_path, ranks, stage):
    config = tmp_path / "fewer-checks.toml"
    config.write_text(FEWER_CHECKS)
    args = [*PRESS_ARGS, "--config", str(config), *(["--np", str(ranks)] if ranks > 1 else [])]
    ref = tmp_path / "uninterrupted"
    _press([*args, "--out", str(ref)])
    out = tmp_path / "killed"
    kill_once_checkpointed(["press", *args, "--out", str(out)], out, stage)
    _press(["--resume", str(out), "--quiet", "--checkpoint-every", "0",
            *(["--np", str(ranks)] if ranks > 1 else [])])
    assert not (out / "checkpoint").exists()
    got = press_files_of(out)
    assert got["results"]["stop_reason"] == "pressure limit"
    assert_same_press_files(press_files_of(ref), got)
