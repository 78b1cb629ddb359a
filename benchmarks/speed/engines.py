"""The embedded engine and LAMMPS side by side, full size.

    python benchmarks/speed/engines.py [--out benchmarks/out/engines]

On the standard bed of throughput.py (A46K5V, n_edge 25, ~16 800 particles,
benchmarks/out/bed-25.npz, poured and drained by the embedded engine), for the
embedded engine on 1 and 2 threads and LAMMPS on 1 and 2 MPI ranks:

1. throughput: 4000 steps of the plate at 0.2 m/s in one call, particle-steps/s;
2. the whole press to the maximum feasible compression (compression.press with
   its defaults), its curve and wall time; ``--throughput-only`` leaves it out
   (the four throughputs took 48 s on 2026-12-15, the four presses 16 min on
   2026-12-13, most of it LAMMPS').

LAMMPS on 2 ranks runs as ``mpirun -np 2 python benchmarks/speed/engines.py --case
lammps:2``. Writes ``<out>/<case>.json`` and ``<out>/<case>-curve.csv`` per case,
then ``<out>/engines.png`` (pressure against compression, all cases) and prints a
table for benchmarks/RESULTS.md (with ``--throughput-only``:
``<out>/<case>-throughput.json`` per case and a table of the throughputs).
``--plot-only`` redraws the figure; a curve ``<out>/command-lammps-2-curve.csv`` (compression_percent,pressure_n_mm2 from the
compression.csv of ``virtualwheel press A46K5V --engine lammps --np 2``, a bed
LAMMPS poured itself) is drawn with them where present.

Takes about 17 min on 2 cores with the presses (48 s for the four throughputs alone,
`--throughput-only`; 2026-12-15).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
CASES = ("embedded:1", "embedded:2", "lammps:1", "lammps:2")
THROUGHPUT_STEPS = 4000
PLATE_SPEED = 0.2  # m/s, as throughput.py


def _bed():
    from virtualwheel.checkpoints import unpack
    from virtualwheel.dem.engine import EngineCheckpoint
    from virtualwheel.mix import mix_of
    from virtualwheel.packing import PackingResult, PackingSettings
    from virtualwheel.spec import parse_marking

    z = np.load(ROOT / "benchmarks" / "out" / "bed-25.npz")
    cp = unpack(EngineCheckpoint, z, "")
    side = float(z["side"])
    mix = mix_of(parse_marking("A46K5V"))
    top = float(np.max(cp.positions[:, 2] + cp.radii))
    return PackingResult(mix=mix, settings=PackingSettings(n_edge=25), side=side,
                         fill_height=side, checkpoint=cp, inserted=len(cp.ids), removed=0,
                         packing_fraction=float("nan"), bed_height=top, pour_time=0.0,
                         wall_seconds={}, frames=())


def run_case(case: str, out: Path, throughput_only: bool = False) -> None:
    from virtualwheel.compression import CompressionSettings, press
    from virtualwheel.dem.backends import engine_factory
    from virtualwheel.dem.engine import Box, EngineSettings, stable_time_step
    from virtualwheel.dem.lammps_engine import is_root

    engine, n = case.split(":")
    n = int(n)
    threads = n if engine == "embedded" else 1
    bed = _bed()
    mix = bed.mix
    factory = engine_factory(engine)
    dt = stable_time_step(float(bed.checkpoint.radii.min()), mix.particle_density, mix.law)
    sim = factory(Box(bed.side, bed.side, 4 * bed.side), mix.law, mix.particle_density, dt,
                  EngineSettings(skin=0.05 * mix.mean_particle_diameter, threads=threads))
    sim.restore(bed.checkpoint)
    top = float(np.max(sim.x[:, 2] + sim.radius))
    sim.set_plate(top - 0.02 * mix.mean_particle_diameter, -PLATE_SPEED)
    sim.run(200)
    t = time.perf_counter()
    sim.run(THROUGHPUT_STEPS)
    rate = sim.count * THROUGHPUT_STEPS / (time.perf_counter() - t)
    if throughput_only:
        if is_root():
            info = {"case": case, "date": time.strftime("%Y-%m-%d %H:%M"),
                    "particles": sim.count, "throughput_particle_steps_per_s": rate}
            out.mkdir(parents=True, exist_ok=True)
            (out / f"{case.replace(':', '-')}-throughput.json").write_text(
                json.dumps(info, indent=1))
            print(json.dumps(info), flush=True)
        return
    t = time.perf_counter()
    res = press(bed, CompressionSettings(levels_of_max_percent=()), threads=threads,
                engine=factory)
    wall = time.perf_counter() - t
    if not is_root():
        return
    rec = res.record
    info = {"case": case, "date": time.strftime("%Y-%m-%d %H:%M"), "particles": sim.count,
            "throughput_particle_steps_per_s": rate, "press_wall_s": wall,
            "press_steps": res.steps, "press_particle_steps_per_s": sim.count * res.steps / wall,
            "max_feasible_percent": res.max_feasible_percent,
            "pressure_at_max_n_mm2": (res.max_feasible_pressure or float("nan")) / 1e6}
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{case.replace(':', '-')}.json").write_text(json.dumps(info, indent=1))
    np.savetxt(out / f"{case.replace(':', '-')}-curve.csv",
               np.column_stack([rec.compression_percent, rec.pressure / 1e6]), delimiter=",",
               header="compression_percent,pressure_n_mm2", comments="")
    print(json.dumps(info), flush=True)


def _plot(out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for case in CASES:
        f = out / f"{case.replace(':', '-')}-curve.csv"
        if f.exists():
            c, p = np.loadtxt(f, delimiter=",", skiprows=1, unpack=True)
            eng, n = case.split(":")
            ax.plot(c, p, lw=1.2, ls="-" if eng == "embedded" else "--",
                    label=f"{eng}, {n} {'thread' if eng == 'embedded' else 'rank'}"
                          f"{'s' if n != '1' else ''}")
    own = out / "command-lammps-2-curve.csv"
    if own.exists():  # the whole command on LAMMPS: its own pour, another bed
        c, p = np.loadtxt(own, delimiter=",", skiprows=1, unpack=True)
        ax.plot(c, p, lw=1.0, ls=":", color="k",
                label="lammps, 2 ranks, its own pour (virtualwheel press)")
    ax.set_xlabel("compression (%)")
    ax.set_ylabel("pressure (N/mm²)")
    ax.set_title("A46K5V, n_edge 25: the same drained bed pressed by both engines")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "engines.png", dpi=120)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "out" / "engines"))
    ap.add_argument("--case", choices=CASES, default=None, help="one case only")
    ap.add_argument("--plot-only", action="store_true", help="redraw the figure")
    ap.add_argument("--throughput-only", action="store_true",
                    help="the throughputs alone, without the presses")
    a = ap.parse_args()
    out = Path(a.out)
    if a.plot_only:
        _plot(out)
        return 0
    if a.case:
        run_case(a.case, out, a.throughput_only)
        return 0
    only = ["--throughput-only"] if a.throughput_only else []
    for case in CASES:
        engine, n = case.split(":")
        args = [sys.executable, __file__, "--case", case, "--out", str(out), *only]
        if engine == "lammps" and n != "1":
            mpirun = Path(sys.prefix) / "bin" / "mpirun"
            env = dict(os.environ, LD_LIBRARY_PATH=str(Path(sys.prefix) / "lib"))
            subprocess.run([str(mpirun), "-np", n, *args], check=True, env=env)
        else:
            subprocess.run(args, check=True)
    if a.throughput_only:
        print("| case | throughput (particle-steps/s) |\n|---|---|")
        for case in CASES:
            d = json.loads((out / f"{case.replace(':', '-')}-throughput.json").read_text())
            print(f"| {case} | {d['throughput_particle_steps_per_s']:.3e} |")
        return 0
    _plot(out)
    print("| case | throughput (particle-steps/s) | press wall (s) | press steps | "
          "max feasible (%) | p there (N/mm²) |")
    print("|---|---|---|---|---|---|")
    for case in CASES:
        d = json.loads((out / f"{case.replace(':', '-')}.json").read_text())
        print(f"| {case} | {d['throughput_particle_steps_per_s']:.3e} | {d['press_wall_s']:.0f} "
              f"| {d['press_steps']} | {d['max_feasible_percent']:.3f} | "
              f"{d['pressure_at_max_n_mm2']:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
