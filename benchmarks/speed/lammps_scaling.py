"""How the LAMMPS backend scales: weak and strong scaling on 1 and 2 ranks at about
250 000 particles, the press's per-record analysis beside it, and from them the
expected wall time of a pour, drain and press of 1e6 and 1e7 particles on N ranks.

    python benchmarks/speed/lammps_scaling.py [--tiles 1 3 4] [--steps 400] [--out DIR]
    python benchmarks/speed/lammps_scaling.py --table-only [--out DIR]

The beds are the standard bed (benchmarks/out/bed-25.npz, A46K5V at n_edge 25,
16 783 particles, drained; lammps_deck.py pours it if missing) laid k x k times side
by side in a mould k times as wide: every copy lies inside its own cell of the
mould, so the tiled bed has no overlaps, and its contacts are the standard bed's
(the copies meet along what were side walls, where nothing holds them). k = 3 gives
151 047 particles, k = 4 268 528. Cases (particles, ranks): each tiling on 1 rank,
the largest on 2 (strong scaling: the same bed on twice the ranks), and the tiling
with half the largest one's particles per rank, weak scaling: k = 3 on 1 rank
(151 047) against k = 4 on 2 (134 264 per rank) is within 12 % of fixed particles
per rank, and the rates are compared per particle-step.

Each case is a child process (``mpiexec -n 2`` for 2 ranks) that runs the backend as
the press does: :class:`LammpsSimulation`, the plate 0.02 mean diameters into the
top moving down at 0.2 m/s, 200 steps to settle, then ``--steps`` steps in ``run(20)``
calls, timed; then the press's record analysis (the gathers, ``core_contacts``,
``kinetic_ratio``) ``ANALYSES`` times, timed: it runs on every rank, on the whole
bed. The cases run ``--repeats`` rounds, every other one reversed; each case's best
round counts. Writes ``<out>/scaling.json`` and prints the tables for
benchmarks/RESULTS.md and the README. Takes ~7 min on 2 cores (two rounds; 2026-12-22).
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks" / "speed"))
from lammps_deck import CHUNK, PLATE_SPEED, SETTLE, standard_bed  # noqa: E402

ANALYSES = 5
"""Timed repeats of the press's per-record analysis in each case."""
STANDARD_RUN = ROOT / "benchmarks" / "out" / "standard-lammps"
"""Where the standard sample's whole command on LAMMPS wrote its files,
``virtualwheel press A46K5V --engine lammps --np 2 --out benchmarks/out/standard-lammps``:
the steps of its pour, drain and press and its records are the estimate's."""
EXTRAPOLATE = (1_000_000, 10_000_000)
RANKS = (1, 2, 16, 64, 256)


def tiled(cp, side: float, k: int):
    """The bed laid k x k times in a mould k times as wide: (checkpoint, side)."""
    from dataclasses import replace

    n = len(cp.ids)
    shifts = np.array([(i * side, j * side, 0.0) for i in range(k) for j in range(k)])
    pos = (cp.positions[None, :, :] + shifts[:, None, :]).reshape(-1, 3)

    def rep(a):
        return np.tile(a, (k * k,) + (1,) * (a.ndim - 1))

    ids = np.arange(n * k * k, dtype=np.int64)
    out = replace(cp, ids=ids, positions=pos, velocities=rep(cp.velocities),
                  angular_velocities=rep(cp.angular_velocities), radii=rep(cp.radii),
                  core_radii=rep(cp.core_radii), wall_shear=np.zeros((len(ids), 6, 3)),
                  forces=np.zeros((len(ids), 3)), torques=np.zeros((len(ids), 3)),
                  nbr_start=np.zeros(len(ids) + 1, np.int64), nbr=np.zeros(0, np.int64),
                  shear=np.zeros((0, 3)), next_id=len(ids), list_reference=None,
                  touched=None, params=None)
    return out, k * side


def run_case(k: int, steps: int) -> dict:
    """One case in this process (under mpiexec on every rank): rates and timings."""
    from virtualwheel.compression import core_contacts, kinetic_ratio
    from virtualwheel.dem.engine import Box, EngineSettings, stable_time_step
    from virtualwheel.dem.lammps_engine import LammpsSimulation, world_size

    cp0, side0, mix = standard_bed()
    cp, side = tiled(cp0, side0, k)
    dt = stable_time_step(float(cp.radii.min()), mix.particle_density, mix.law)
    t0 = time.perf_counter()
    sim = LammpsSimulation(Box(side, side, 4 * side0), mix.law, mix.particle_density, dt,
                           EngineSettings(skin=0.05 * mix.mean_particle_diameter))
    sim.restore(cp)
    top = float(np.max(sim.x[:, 2] + sim.radius))
    sim.set_plate(top - 0.02 * mix.mean_particle_diameter, -PLATE_SPEED)
    t_load = time.perf_counter() - t0
    sim.run(SETTLE)
    t = time.perf_counter()
    for _ in range(steps // CHUNK):
        sim.run(CHUNK)
    t_run = time.perf_counter() - t
    t = time.perf_counter()
    for _ in range(ANALYSES):
        sim._invalidate()  # a record after a run: the arrays gathered anew
        core_contacts(sim)
        kinetic_ratio(sim)
    t_analysis = (time.perf_counter() - t) / ANALYSES
    n = sim.count
    sim.close()
    return {"tiles": k, "particles": n, "ranks": world_size(), "steps": steps // CHUNK * CHUNK,
            "particle_steps_per_s": n * (steps // CHUNK * CHUNK) / t_run,
            "load_s": t_load, "analysis_s": t_analysis}


def _child(k: int, ranks: int, steps: int) -> dict:
    cmd = [sys.executable, __file__, "--case", str(k), "--steps", str(steps)]
    if ranks > 1:
        cmd = [str(Path(sys.prefix) / "bin" / "mpiexec"), "-n", str(ranks), *cmd]
    res = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def _table(rows: list[dict]) -> str:
    out = ["| particles | ranks | particle-steps/s | per rank | analysis per record |",
           "|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['particles']:,} | {r['ranks']} | {r['particle_steps_per_s']:.3e} | "
                   f"{r['particle_steps_per_s'] / r['ranks']:.3e} | {r['analysis_s']:.2f} s |"
                   .replace(",", " "))
    return "\n".join(out)


def scaling(rows: list[dict]) -> dict:
    """Strong- and weak-scaling efficiencies on 2 ranks, and what the estimate uses."""
    big = max(r["particles"] for r in rows)
    one = next(r for r in rows if r["particles"] == big and r["ranks"] == 1)
    two = next(r for r in rows if r["particles"] == big and r["ranks"] == 2)
    # weak: the 1-rank case nearest to half the largest (its particles per rank on 2)
    half = min((r for r in rows if r["ranks"] == 1),
               key=lambda r: abs(r["particles"] - big / 2))
    return {"strong_2": two["particle_steps_per_s"] / (2 * one["particle_steps_per_s"]),
            "weak_2": two["particle_steps_per_s"] / (2 * half["particle_steps_per_s"]),
            "rate_per_rank": one["particle_steps_per_s"],
            "analysis_per_particle_s": one["analysis_s"] / one["particles"],
            "weak_pair": (half["particles"], two["particles"])}


def standard_steps(folder: Path) -> dict:
    """The particles, pour, drain and press steps and press records of a press's files."""
    r = json.loads((folder / "press.json").read_text())["results"]
    with open(folder / "compression.csv", encoding="utf-8") as fh:
        records = sum(1 for _ in fh) - 1
    return {"particles": r["particle_count"], "pour_steps": r["pour_steps"],
            "drain_steps": r["drain_steps"], "press_steps": r["press_steps"],
            "records": records}


def estimate(n: int, ranks: int, s: dict, std: dict) -> dict:
    """Expected wall seconds of pour, drain and press of ``n`` particles on ``ranks``.

    Steps: the standard run's (``std``, :func:`standard_steps`), the pour's scaled by
    the square root of the mould's linear size (the fall and settle times), the
    drain's by the linear size (sound crosses the bed), the press's as they are (its
    strain rate sets them). Rate: the 1-rank rate per particle-step at ~250 000
    particles times the ranks times the 2-rank weak-scaling efficiency (an assumption
    beyond 2 ranks: a rank of an x-y grid has up to 8 neighbours, here 1). The
    press's record analysis runs on every rank over the whole bed: its time does not
    fall with the ranks."""
    size = (n / std["particles"]) ** (1.0 / 3.0)
    rate = s["rate_per_rank"] * ranks * (s["weak_2"] if ranks > 1 else 1.0)
    pour = std["pour_steps"] * math.sqrt(size) * n / rate
    drain = std["drain_steps"] * size * n / rate
    press = std["press_steps"] * n / rate
    analysis = std["records"] * s["analysis_per_particle_s"] * n
    return {"pour_s": pour, "drain_s": drain, "press_s": press + analysis,
            "analysis_s": analysis, "total_s": pour + drain + press + analysis}


def _hours(s: float) -> str:
    return f"{s / 3600:.1f} h" if s >= 3600 else f"{s / 60:.0f} min"


def estimate_table(s: dict, std: dict) -> str:
    out = ["| particles | ranks | pour | drain | press (of it analysis) | total |",
           "|---|---|---|---|---|---|"]
    for n in EXTRAPOLATE:
        for r in RANKS:
            e = estimate(n, r, s, std)
            out.append(f"| {n:.0e} | {r} | {_hours(e['pour_s'])} | {_hours(e['drain_s'])} | "
                       f"{_hours(e['press_s'])} ({_hours(e['analysis_s'])}) | "
                       f"{_hours(e['total_s'])} |")
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tiles", type=int, nargs="+", default=[1, 3, 4])
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--case", type=int, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--table-only", action="store_true")
    ap.add_argument("--standard-run", type=Path, default=STANDARD_RUN,
                    help="the standard sample's press folder on LAMMPS (its steps)")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "out" / "scaling")
    a = ap.parse_args()
    if a.case is not None:
        from virtualwheel.dem.lammps_engine import finish_ranks, is_root

        row = run_case(a.case, a.steps)
        if is_root():
            print(json.dumps(row), flush=True)
        finish_ranks()
        return
    path = a.out / "scaling.json"
    if a.table_only:
        info = json.loads(path.read_text())
    else:
        biggest = max(a.tiles)
        cases = [(k, 1) for k in sorted(a.tiles)] + [(biggest, 2)]
        best: dict[tuple[int, int], dict] = {}
        rounds: list[dict] = []
        for rnd in range(a.repeats):
            for k, ranks in (cases if rnd % 2 == 0 else cases[::-1]):
                row = _child(k, ranks, a.steps)
                rounds.append({**row, "round": rnd + 1})
                print(f"round {rnd + 1}: {row['particles']} particles on {ranks} rank(s): "
                      f"{row['particle_steps_per_s']:.3e} particle-steps/s, analysis "
                      f"{row['analysis_s']:.2f} s, load {row['load_s']:.1f} s", flush=True)
                key = (k, ranks)
                if key not in best or row["particle_steps_per_s"] > \
                        best[key]["particle_steps_per_s"]:
                    best[key] = row
        info = {"date": time.strftime("%Y-%m-%d %H:%M"), "steps": a.steps,
                "rows": [best[c] for c in cases], "rounds": rounds}
        a.out.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(info, indent=1))
    s = scaling(info["rows"])
    print(_table(info["rows"]))
    print(f"\nstrong scaling on 2 ranks: {s['strong_2']:.2f}; weak scaling ({s['weak_pair'][0]} "
          f"particles on 1 rank, {s['weak_pair'][1]} on 2): {s['weak_2']:.2f}\n")
    std = info.get("standard_run") or standard_steps(a.standard_run)
    info["standard_run"] = std
    path.write_text(json.dumps(info, indent=1))
    print(f"the standard run: {std}\n")
    print(estimate_table(s, std))


if __name__ == "__main__":
    main()
