"""Shared factories and tolerances of the test suite."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np
import pytest

from virtualwheel.dem.contact import ContactLaw, ContactMaterial
from virtualwheel.dem.engine import Box, EngineSettings, Simulation, stable_time_step

BOND = ContactMaterial(6.2e9, 0.3)
"""The paper's vitrified bond (Table 1)."""
RHO = 3690.0
"""Composite density of alumina grain + vitrified bond at 49 % / 10 % (kg/m³)."""
R = 1.7e-4
"""A grit-46 particle radius (m)."""


def make_law(restitution=0.5, friction=0.5, wall_friction=None, modulus_factor=1.0):
    mat = BOND.scaled(modulus_factor)
    return ContactLaw(mat, mat, restitution, friction,
                      friction if wall_friction is None else wall_friction)


def make_sim(law=None, box_side=40 * R, dt_fraction=0.2, gravity=9.81, threads=1,
             side_walls=True, skin=0.1 * R, **kw):
    law = law or make_law()
    dt = stable_time_step(R, RHO, law, dt_fraction)
    box = Box(box_side, box_side, box_side * 10, side_walls=side_walls)
    return Simulation(box, law, RHO, dt, EngineSettings(skin=skin, threads=threads,
                                                        gravity=gravity, **kw))


def sphere_lattice(n: int, radius: float, grid: float):
    """n x n touching spheres of ``radius`` with centres at height 0, spacing 2 radius,
    from x, y = radius: their height map on a grid of ``grid`` and their grain tips."""
    from virtualwheel.measuring.layers import GrainTips
    from virtualwheel.measuring.height_map import height_map

    c = radius + 2 * radius * np.arange(n)
    X, Y = np.meshgrid(c, c)
    pos = np.stack([X.ravel(), Y.ravel(), np.zeros(X.size)], axis=1)
    hm = height_map(pos, np.full(len(pos), radius), None, 2 * radius * n, 2 * radius * n, grid)
    tips = GrainTips(x=pos[:, 0], y=pos[:, 1], tip=np.full(len(pos), radius),
                     centre_z=np.zeros(len(pos)), radius=np.full(len(pos), radius))
    return hm, tips


def lattice(n_side: int, spacing: float, origin, rng: np.random.Generator, jitter=0.0):
    """n_side³ points on a cubic lattice, optionally jittered (seeded)."""
    g = np.arange(n_side) * spacing
    pts = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3) + np.asarray(origin)
    return pts + jitter * spacing * (rng.random(pts.shape) - 0.5)


def walled_pile(threads, law=None):
    """A pile filling a narrow mould from wall to wall, landed, with a plate coming
    down on it faster than any press (so that the plate itself asks for rebuilds)."""
    rng = np.random.default_rng(5)
    sim = make_sim(law or make_law(), box_side=8.2 * R, threads=threads)
    pts = lattice(4, 2.05 * R, [1.05 * R, 1.05 * R, 1.05 * R], rng, jitter=0.02)
    sim.add(pts, np.full(len(pts), R), np.full(len(pts), R / 1.06))
    sim.run(2000)
    top = float(np.max(sim.x[:, 2] + sim.radius))
    sim.set_plate(top + 0.37 * R, -4.0)
    return sim


def exact_restore_goes_on_bit_for_bit(threads, law):
    """Restored exactly into a new simulation, the pile under the moving plate goes on
    as the one never stopped, through the contacts' histories and the rebuilds after
    it; returns the last checkpoints of both."""
    a = walled_pile(threads, law)
    a.run(100)
    cp = a.checkpoint()
    b = make_sim(law, box_side=8.2 * R, threads=threads)
    b.restore(cp, exact=True)
    rebuilds = a.rebuild_count
    for _ in range(10):
        ra, rb = a.run(25), b.run(25)
        assert np.array_equal(a.x, b.x) and np.array_equal(a.w, b.w), "diverged"
        assert np.array_equal(a.wall_shear, b.wall_shear) and ra == rb
        assert np.array_equal(a.wall_roll, b.wall_roll)
    assert a.rebuild_count > rebuilds  # the histories went through a rebuild
    ca, cb = a.checkpoint(), b.checkpoint()
    assert np.array_equal(ca.shear, cb.shear)
    assert (ca.roll is None and cb.roll is None) or np.array_equal(ca.roll, cb.roll)
    return ca, cb


KILL_WAIT_S = 300
"""How long a kill test waits for the checkpoint it kills after: a bound, not a timing."""


def checkpoint_stage(path) -> str | None:
    """The stage a checkpoint file was saved in (None while there is none)."""
    try:
        with np.load(path) as z:
            return json.loads(str(z["meta"]))["stage"]
    except (OSError, ValueError, KeyError):
        return None  # not there yet


def kill_once_checkpointed(args: list[str], out, stage: str) -> None:
    """Run ``virtualwheel ARGS`` (which writes to ``out``) and SIGKILL its process group
    once it has saved a checkpoint in ``stage``: a real fault, mid-run."""
    proc = subprocess.Popen([sys.executable, "-m", "virtualwheel.cli", *args],
                            start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    ck = out / "checkpoint" / "checkpoint.npz"
    deadline = time.time() + KILL_WAIT_S
    while time.time() < deadline and proc.poll() is None and checkpoint_stage(ck) != stage:
        time.sleep(0.01)
    assert proc.poll() is None, "the run ended before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (out / "press.json").exists()


def press_files_of(out) -> dict:
    """What a press writes that must not depend on a kill: the curve and the beds."""
    got = {"compression.csv": (out / "compression.csv").read_bytes()}
    for f in sorted((out / "snapshots").glob("*.npz")):
        with np.load(f) as z:
            got[f.name] = {k: z[k] for k in z.files if k != "meta"}
    summary = json.loads((out / "press.json").read_text())
    got["results"] = {k: v for k, v in summary["results"].items()}
    return got


def assert_same_press_files(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for k in a:
        if isinstance(a[k], dict) and k != "results":
            for name in a[k]:
                assert np.array_equal(a[k][name], b[k][name]), (k, name)
        else:
            assert a[k] == b[k], k


LONGEST_FIRST = ("test_lammps_engine.py", "test_convergence.py", "test_lammps_resume.py",
                 "test_study.py", "test_resume.py", "test_cli.py", "test_compression.py",
                 "test_faults.py",
                 "test_packing.py")
"""Modules run first, longest first, so that the two workers of ``make test``
(``-n 2 --dist loadfile --no-loadscope-reorder``) end at about the same time. The two
files that start two-rank MPI presses come first and third, so that one worker takes
both, one after the other (each worker is sent two files at the start): run side by
side, four MPI ranks waiting busily on two cores slowed the whole suite to 12 min.
Order only: no test depends on it.

With two workers on two cores, an engine run on two threads shares its cores with the
other worker, and each parallel loop's end waits for a thread that is not running:
the suite took over 19 min that way (2026-12-14, benchmarks/HISTORY.md). So the tests
run one engine thread wherever the thread count is not what they test; those that
test it (tests/test_engine.py) run tiny piles for a few hundred steps."""


WARM_UP = ["run", "A46K5V", "--n-edge", "4", "--threads", "1", "--quiet"]
"""A tiny sample through the whole chain: it compiles the kernels into numba's cache
(43 s from a fresh clone, 2026-12-15; 4.7 s once they are there)."""


def pytest_configure(config):
    """With pytest workers (``-n``), compile the kernels once before they start. Else
    each test process, and each process those start (the convergence study's, Dask's
    workers), compiles the same kernels side by side at the start of a fresh clone's
    run; a failure here shows up again in the tests, so it is not checked. The fast
    subset (``-m "not slow"``) runs no engine and skips it."""
    fast = "not slow" in (getattr(config.option, "markexpr", "") or "")
    if getattr(config.option, "numprocesses", None) and not hasattr(config, "workerinput") \
            and not fast:
        with tempfile.TemporaryDirectory() as out:
            subprocess.run([sys.executable, "-m", "virtualwheel.cli", *WARM_UP, "--out", out],
                           capture_output=True, check=False)


SLOW = frozenset(LONGEST_FIRST) | {"test_core_readings.py", "test_api.py", "test_engine.py",
                                   "test_lammps_files.py", "test_kernel_cache.py",
                                   "test_rolling.py"}
"""Modules marked ``slow``: those that pour, press, run the engine or a command, or
compile. ``make test-fast`` runs the others (analytic and unit tests, no engine)."""


def pytest_collection_modifyitems(items):
    rank = {name: k for k, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))
    for item in items:
        if item.path.name in SLOW:
            item.add_marker(pytest.mark.slow)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
