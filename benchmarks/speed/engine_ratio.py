"""The embedded engine against LAMMPS, each at its best, on the same bed, interleaved.

    python benchmarks/speed/engine_ratio.py [--steps 4000] [--rounds 3] [--skins 0.03 0.05 0.1]

The standard bed (benchmarks/out/bed-25.npz, A46K5V at n_edge 25, 16 783 particles,
drained), the plate 0.02 mean diameters into its top moving down at 0.2 m/s, 200
steps to settle, then ``--steps`` steps in one call, timed, for

- ``embedded:T``, the embedded engine on T threads;
- ``lammps:R``, LAMMPS itself on R ranks: the plain deck of lammps_deck.py (the
  backend's laws, one ``run``, no force record), the most LAMMPS does here;
- ``backend:R``, LAMMPS through :class:`LammpsSimulation`, as the stages run it;

for T, R = 1 and 2 (this machine's two cores), each at every neighbour skin of
``--skins`` (in mean particle diameters: the one setting both engines share that
trades list builds against list length), each case and skin a fresh child process
(``mpiexec -n 2`` for two ranks). ``--rounds`` rounds, every other one reversed, so
that a slow minute of this shared machine falls on all cases alike; each case's best
round at its best skin counts. Writes ``<out>/ratio.json`` and prints the tables for
benchmarks/RESULTS.md and the README. Takes ~18 min on 2 cores (3 rounds, 3 skins).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks" / "speed"))
from lammps_deck import PLATE_SPEED, SETTLE, _deck, bed_data_file, standard_bed  # noqa: E402

CASES = ("embedded:1", "lammps:1", "backend:1", "embedded:2", "lammps:2", "backend:2")


def run_one(case: str, skin_d: float, steps: int) -> float:
    """Particle-steps per second of one case at one skin (in this process's ranks)."""
    from virtualwheel.dem.backends import engine_factory
    from virtualwheel.dem.engine import Box, EngineSettings, stable_time_step

    cp, side, mix = standard_bed()
    kind, n = case.split(":")
    skin = skin_d * mix.mean_particle_diameter
    if kind == "lammps":
        return _deck("plain", cp, side, mix, str(bed_data_file(cp, side, mix)), steps,
                     skin=skin)
    dt = stable_time_step(float(cp.radii.min()), mix.particle_density, mix.law)
    factory = engine_factory("embedded" if kind == "embedded" else "lammps")
    sim = factory(Box(side, side, 4 * side), mix.law, mix.particle_density, dt,
                  EngineSettings(skin=skin, threads=int(n) if kind == "embedded" else 1))
    sim.restore(cp)
    top = float(np.max(sim.x[:, 2] + sim.radius))
    sim.set_plate(top - 0.02 * mix.mean_particle_diameter, -PLATE_SPEED)
    sim.run(SETTLE)
    t = time.perf_counter()
    sim.run(steps)
    return sim.count * steps / (time.perf_counter() - t)


def _child(case: str, skin_d: float, steps: int) -> float:
    cmd = [sys.executable, __file__, "--one", case, "--skin", repr(skin_d), "--steps",
           str(steps)]
    kind, n = case.split(":")
    if kind != "embedded" and n != "1":
        cmd = [str(Path(sys.prefix) / "bin" / "mpiexec"), "-n", n, *cmd]
    res = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return float(res.stdout.strip().splitlines()[-1])


def tables(best: dict[str, dict]) -> str:
    rows = ["| case | best skin (d) | particle-steps/s | of the embedded engine on as many cores |",
            "|---|---|---|---|"]
    for case in (c for c in CASES if c in best):
        b = best[case]
        ref = best.get(f"embedded:{case.split(':')[1]}")
        ratio = f"{b['rate'] / ref['rate']:.2f}" if ref else "-"
        rows.append(f"| {case} | {b['skin']:g} | {b['rate']:.3e} | {ratio} |")
    return "\n".join(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=4000)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--skins", type=float, nargs="+", default=[0.03, 0.05, 0.1])
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--one", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--skin", type=float, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "out" / "ratio")
    a = ap.parse_args()
    if a.one is not None:
        from virtualwheel.dem.lammps_engine import finish_ranks, is_root

        rate = run_one(a.one, a.skin, a.steps)
        if is_root():
            print(rate, flush=True)
        if not a.one.startswith("embedded"):
            finish_ranks()
        return
    runs = [(c, s) for c in a.cases.split(",") for s in a.skins]
    rounds: list[dict] = []
    for k in range(a.rounds):
        for case, skin in (runs if k % 2 == 0 else runs[::-1]):
            rate = _child(case, skin, a.steps)
            rounds.append({"round": k + 1, "case": case, "skin": skin, "rate": rate})
            print(f"round {k + 1} {case:>10} skin {skin:g} d: {rate:.3e} particle-steps/s",
                  flush=True)
    best: dict[str, dict] = {}
    for r in rounds:
        if r["case"] not in best or r["rate"] > best[r["case"]]["rate"]:
            best[r["case"]] = r
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "ratio.json").write_text(json.dumps(
        {"date": time.strftime("%Y-%m-%d %H:%M"), "steps": a.steps, "best": best,
         "rounds": rounds}, indent=1))
    print(tables(best))


if __name__ == "__main__":
    main()
