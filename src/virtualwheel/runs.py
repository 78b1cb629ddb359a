"""A run's folder: the checkpoint-and-resume protocol, and the MPI relaunch.

A command that checkpoints (``press``, ``run``) keeps, inside its output folder,
``checkpoint/`` with the engine's saved state, ``job.json`` (which command it
belongs to) and ``run.toml`` (the whole configuration, ``config --show`` format).
``--resume DIR`` reads the configuration back from there and continues; a finished
run removes the folder. A new run refuses a folder that holds a killed run.

Under MPI every rank takes the checkpoints' state (LAMMPS' restart file is written by
all of them together) and rank 0 alone writes.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from .checkpoints import Checkpoints
from .config import RunConfig, load_config, show_config
from .dem.lammps_engine import LammpsUnavailableError, is_root
from .io.atomic import write_text

__all__ = ["CHECKPOINT_DIR", "JOB_FILE", "RUN_CONFIG_FILE", "MPI_CHILD", "resumed_config",
           "open_checkpoints", "finish_checkpoints", "relaunch_under_mpi"]

CHECKPOINT_DIR = "checkpoint"
"""Folder of a run's checkpoint inside its output folder (removed when the run ends)."""
JOB_FILE = "job.json"
"""Which command the checkpoint beside it belongs to, for --resume."""
RUN_CONFIG_FILE = "run.toml"
"""The run's whole configuration, beside its checkpoint (``config --show`` format): what
--resume continues with, for every command that checkpoints."""
MPI_CHILD = "VIRTUALWHEEL_MPI_CHILD"
"""Set in the ranks of a command relaunched under mpirun, so that they do not relaunch."""


def resumed_config(resume_dir: str | os.PathLike, command: str) -> RunConfig:
    """The configuration a killed ``command`` run was started with, from its folder."""
    folder = Path(resume_dir) / CHECKPOINT_DIR
    path = folder / JOB_FILE
    if not path.exists():
        raise ValueError(f"{path}: no checkpoint to resume in {resume_dir} (the run "
                         "finished, was never started there, or saved none)")
    try:
        job = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ValueError(f"{path}: unreadable ({exc})") from None
    if not isinstance(job, dict) or job.get("command") != command:
        raise ValueError(f"{path}: a checkpoint of 'virtualwheel "
                         f"{job.get('command') if isinstance(job, dict) else '?'}', "
                         f"not of '{command}'")
    return load_config(folder / RUN_CONFIG_FILE)


def open_checkpoints(out: str | os.PathLike, digest: str, every: float, cfg: RunConfig,
                     command: str, new: bool) -> Checkpoints:
    """The run's checkpoints in ``out``, saved every ``every`` wall seconds. A ``new``
    run refuses a folder that holds a killed run's checkpoint and saves its
    configuration there, for ``--resume``."""
    ckpt = Checkpoints(Path(out) / CHECKPOINT_DIR, digest, every, writes=is_root())
    if new:
        if ckpt.path.exists():
            raise ValueError(f"{ckpt.path} holds the state of a killed run: continue it with "
                             f"--resume {out}, or delete {ckpt.folder}")
        if is_root():
            write_text(ckpt.folder / RUN_CONFIG_FILE, show_config(cfg))
            write_text(ckpt.folder / JOB_FILE, json.dumps({"command": command}))
    return ckpt


def finish_checkpoints(ckpt: Checkpoints | None) -> None:
    """The run ended: its checkpoint, settings and folder go."""
    if ckpt is not None:
        ckpt.clear(JOB_FILE, RUN_CONFIG_FILE)


def relaunch_under_mpi(ranks: int, argv: list[str] | None = None) -> None:
    """Run this very command (``argv``, default ``sys.argv[1:]``) again as ``ranks`` MPI
    ranks and exit with its status; in a rank (or with one rank) do nothing. Every
    rank runs the same stages, LAMMPS shares the particles among them, rank 0 writes
    the files."""
    if ranks == 1 or os.environ.get(MPI_CHILD):
        return
    mpirun = Path(sys.prefix) / "bin" / "mpirun"
    if not mpirun.exists():
        raise LammpsUnavailableError(f"--np needs MPI's mpirun in {mpirun.parent}: pip install "
                                     "'virtualwheel[lammps]'")
    lib = str(Path(sys.prefix) / "lib")
    env = dict(os.environ, **{MPI_CHILD: "1"},
               LD_LIBRARY_PATH=os.pathsep.join(filter(None, [lib, os.environ.get(
                   "LD_LIBRARY_PATH")])))
    cmd = [str(mpirun), "-np", str(ranks), sys.executable, "-m", "virtualwheel.cli",
           *(sys.argv[1:] if argv is None else argv)]
    sys.exit(subprocess.run(cmd, env=env, check=False).returncode)
