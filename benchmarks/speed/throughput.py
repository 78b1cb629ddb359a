"""Engine throughput on the standard problem: ~17 000 grit-46 particles pressed at
the real modulus (n_edge 25), in particle-steps per second.

    python benchmarks/speed/throughput.py --threads 1 2 [--steps 4000] [--repeats 3]

The bed is poured once and kept in benchmarks/out/bed-<n_edge>.npz. Thread counts
are measured in turns, several times, on the same bed from the same state; the
best of the repeats is reported with the ratio between thread counts, since this
machine is shared and noisy, and the median beside it. Before and after, the
machine's state (machine.py: two fixed reference loops), and per thread count the
share of CPU time stolen by the hypervisor during its runs.

Takes about 2 min on 2 cores: a pour the first time (kept), then 3 runs of 4000 steps
per thread count (~10 s each at ~1e7 particle-steps/s).
"""

import argparse
import os
import platform
import time
from pathlib import Path

import numba
import numpy as np

from virtualwheel.checkpoints import pack, unpack
from virtualwheel.dem.engine import Box, EngineCheckpoint, EngineSettings, Simulation, stable_time_step
from virtualwheel.mix import mix_of
from virtualwheel.packing import PackingSettings, pour
from virtualwheel.spec import parse_marking

from machine import StealMeter, machine_state

ap = argparse.ArgumentParser()
ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
ap.add_argument("--steps", type=int, default=4000)
ap.add_argument("--repeats", type=int, default=3)
ap.add_argument("--n-edge", type=int, default=25)
ap.add_argument("--plate-speed", type=float, default=0.2, help="m/s")
a = ap.parse_args()

mix = mix_of(parse_marking("A46K5V"))
cache = Path(__file__).resolve().parents[1] / "out" / f"bed-{a.n_edge}.npz"
if cache.exists():
    z = np.load(cache)
    cp = unpack(EngineCheckpoint, z, "")
    side = float(z["side"])
else:
    t = time.perf_counter()
    bed = pour(mix, np.random.default_rng(0), PackingSettings(n_edge=a.n_edge, frames=0),
               threads=max(a.threads))
    print(f"poured {bed.count} particles in {time.perf_counter() - t:.0f} s")
    cp, side = bed.checkpoint, bed.side
    cache.parent.mkdir(parents=True, exist_ok=True)
    np.savez(cache, side=side, **pack(cp, ""))

law = mix.law
dt = stable_time_step(float(cp.radii.min()), mix.particle_density, law)
skin = 0.05 * mix.mean_particle_diameter  # the press default


def measure(threads: int) -> tuple[float, int, int]:
    sim = Simulation(Box(side, side, 4 * side), law, mix.particle_density, dt,
                     EngineSettings(skin=skin, threads=threads))
    sim.restore(cp)
    top = float(np.max(sim.x[:, 2] + sim.radius))
    sim.set_plate(top - 0.02 * mix.mean_particle_diameter, -a.plate_speed)
    sim.run(200)  # compile and warm the caches
    t = time.perf_counter()
    st = sim.run(a.steps)
    el = time.perf_counter() - t
    return sim.count * a.steps / el, st.rebuilds, len(sim.contact_pairs()[0])


before = machine_state()
rates = {th: [] for th in a.threads}
stolen = {th: [] for th in a.threads}
info = {}
for _ in range(a.repeats):
    for th in a.threads:
        meter = StealMeter()
        rate, rebuilds, contacts = measure(th)
        rates[th].append(rate)
        stolen[th].append(meter.share())
        info[th] = (rebuilds, contacts)
after = machine_state()
best = {th: max(r) for th, r in rates.items()}
print(f"{time.strftime('%Y-%m-%d')}, {platform.processor() or platform.machine()}, "
      f"{os.cpu_count()} CPUs, numba {numba.__version__}, threading layer "
      f"{numba.threading_layer()}")
print(f"{len(cp.ids)} particles, {a.steps} steps x {a.repeats} repeats, dt {dt:.3g} s, "
      f"skin {skin * 1e3:.4f} mm, plate {a.plate_speed} m/s")
print(f"the machine (benchmarks/speed/machine.py) before: {before.line()}; after: {after.line()}")
for th in a.threads:
    shares = [s for s in stolen[th] if s is not None]
    steal = f"; {100 * max(shares):.1f} % stolen at most" if shares else ""
    print(f"threads {th}: {best[th]:.3e} particle-steps/s (best of {a.repeats}; median "
          f"{float(np.median(rates[th])):.3e}); {info[th][0]} list rebuilds in the last run, "
          f"{info[th][1]} contacts; x{best[th] / best[a.threads[0]]:.2f} vs "
          f"{a.threads[0]} thread(s){steal}")
