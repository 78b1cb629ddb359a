"""The engine of another commit against this one, side by side in one process.

    python benchmarks/speed/ab_engine.py COMMIT [--threads 1 2] [--rounds 8] [--steps 500] [--forces]
                                          [--n-edge 25]

COMMIT's ``src/virtualwheel`` is extracted (git archive) into a temporary folder as
the package ``vw_old``; both engines press the standard bed of throughput.py
(benchmarks/out/bed-25.npz, made by it; ``--n-edge`` another size that
``throughput.py --n-edge N`` has poured) from the same state, in alternating runs
of ``--steps`` steps. Printed: the best rate of each, the median and range of the
per-round ratios (this machine's speed drifts, so only ratios measured in the same
minute count) and the largest position difference at the end. With ``--forces``
only the force computation is timed, ``--steps`` calls of it on the same state per
run, and the rates are force computations of all particles per second. It is timed
through ``Simulation._compute_forces``, which also copies the tangential histories
at each call (~0.5 ms on the benchmark bed, about a third of the call): a ratio of
the kernels themselves is larger than the one printed.

Takes a few minutes: numba compiles the other commit's kernels (~2 min), then the rounds
(8 x 500 steps of each engine, ~10 s a round).
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import virtualwheel.dem.engine as new_engine
from virtualwheel.checkpoints import unpack
from virtualwheel.mix import mix_of
from virtualwheel.spec import parse_marking

from _commit import module_of_commit

ap = argparse.ArgumentParser()
ap.add_argument("commit")
ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
ap.add_argument("--rounds", type=int, default=8)
ap.add_argument("--steps", type=int, default=500)
ap.add_argument("--plate-speed", type=float, default=0.2, help="m/s")
ap.add_argument("--forces", action="store_true", help="time the force computation alone")
ap.add_argument("--n-edge", type=int, default=25, help="the bed of throughput.py --n-edge N")
a = ap.parse_args()

root = Path(__file__).resolve().parents[2]
bed = root / "benchmarks" / "out" / f"bed-{a.n_edge}.npz"
if not bed.exists():
    sys.exit(f"{bed} is missing: run benchmarks/speed/throughput.py once to pour it")
old_engine = module_of_commit(a.commit, "dem.engine")

mix = mix_of(parse_marking("A46K5V"))
z = np.load(bed)
side = float(z["side"])


def make(engine, threads):
    cp = unpack(engine.EngineCheckpoint, z, "")
    dt = engine.stable_time_step(float(cp.radii.min()), mix.particle_density, mix.law)
    sim = engine.Simulation(engine.Box(side, side, 4 * side), mix.law, mix.particle_density, dt,
                            engine.EngineSettings(skin=0.05 * mix.mean_particle_diameter,
                                                  threads=threads))
    sim.restore(cp)
    top = float(np.max(sim.x[:, 2] + sim.radius))
    sim.set_plate(top - 0.02 * mix.mean_particle_diameter, -a.plate_speed)
    sim.run(200)  # compile and warm the caches
    return sim


print(f"{time.strftime('%Y-%m-%d %H:%M')}: {a.commit} (old) against the working tree (new)"
      + (", the force computation alone" if a.forces else ""))
unit = "particle force computations/s" if a.forces else "particle-steps/s"
for th in a.threads:
    sims = {"old": make(old_engine, th), "new": make(new_engine, th)}
    best = dict.fromkeys(sims, 0.0)
    ratios = []
    for _ in range(a.rounds):
        rate = {}
        for name, sim in sims.items():
            t = time.perf_counter()
            if a.forces:
                for _ in range(a.steps):
                    sim._compute_forces()
            else:
                sim.run(a.steps)
            rate[name] = sim.count * a.steps / (time.perf_counter() - t)
            best[name] = max(best[name], rate[name])
        ratios.append(rate["new"] / rate["old"])
    d = np.abs(sims["old"].state().positions - sims["new"].state().positions).max()
    print(f"threads {th}: old {best['old']:.3e}, new {best['new']:.3e} {unit} "
          f"(best of {a.rounds} x {a.steps}); new/old per round: median "
          f"{np.median(ratios):.2f}, range {min(ratios):.2f}-{max(ratios):.2f}; largest "
          f"position difference at the end {d:.2e} m", flush=True)
