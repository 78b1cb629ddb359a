"""How fast may the plate go? One drained bed pressed at several target inertial
numbers I (docs/model.md §5: quasi-static means I < 1e-3), compared as in the
convergence study (the compression at fixed pressures, the maximum feasible
compression and the pressure there). Prints a table for RESULTS.md.

    python benchmarks/validation/plate_speed.py --n-edge 25 --inertial 1e-4 2e-4 4e-4 8e-4
    python benchmarks/validation/plate_speed.py --inertial 5e-4 --time-step 0.2 0.3

``--time-step`` gives the press's time step as fractions of the Rayleigh time
(``CompressionSettings.time_step_fraction``; the pour and drain keep theirs): every
combination with the inertial numbers is pressed from the same drained bed.

The approach speed (``min_strain_rate``, bed heights per second while the pressure
is too low to set the speed) is kept at its default: it has its own measurement
in RESULTS.md.

Takes 20-40 min on 2 cores (one bed pressed at four inertial numbers, n_edge 25; the
slow plates take longest).
"""

import argparse
import time
from dataclasses import replace

import numpy as np

from virtualwheel.compression import CompressionSettings, press
from virtualwheel.convergence import PRESSURE_LEVELS, summarise
from virtualwheel.mix import mix_of
from virtualwheel.packing import PackingSettings, pour
from virtualwheel.spec import parse_marking
from virtualwheel.units import N_PER_MM2, PSI

ap = argparse.ArgumentParser()
ap.add_argument("--marking", default="A46K5V")
ap.add_argument("--n-edge", type=int, default=25)
ap.add_argument("--seed", type=int, default=0)
ap.add_argument("--threads", type=int, default=2)
ap.add_argument("--inertial", type=float, nargs="+", default=[1e-4, 2e-4, 4e-4, 8e-4])
ap.add_argument("--time-step", type=float, nargs="+",
                default=[CompressionSettings().time_step_fraction])
a = ap.parse_args()

mix = mix_of(parse_marking(a.marking))
t0 = time.perf_counter()
bed = pour(mix, np.random.default_rng(a.seed), PackingSettings(n_edge=a.n_edge, frames=0),
           threads=a.threads)
print(f"{a.marking}, n_edge {a.n_edge}, seed {a.seed}, {bed.count} particles, "
      f"threads {a.threads}; poured and drained in {time.perf_counter() - t0:.0f} s", flush=True)
head = " | ".join(f"c at {p / N_PER_MM2:g} N/mm² (%)" for p in PRESSURE_LEVELS)
print(f"| target I | dt / T_R | {head} | max feasible (%) | pressure there (PSI) | "
      f"largest I under load | press steps | press s |")
print("|---" * (8 + len(PRESSURE_LEVELS)) + "|", flush=True)
for inertial, fraction in ((i, f) for i in a.inertial for f in a.time_step):
    t = time.perf_counter()
    r = press(bed, replace(CompressionSettings(), inertial_number=inertial,
                           time_step_fraction=fraction), threads=a.threads)
    s = summarise(f"{inertial:g}", a.seed, r)
    rec = r.record
    loaded = rec.pressure > 0.01 * rec.pressure.max()  # as press.json's figure
    cs = " | ".join(f"{c:.3f}" for c in s.compression_at)
    print(f"| {inertial:g} | {fraction:g} | {cs} | {s.max_percent:.3f} | {s.max_pressure / PSI:.0f} | "
          f"{rec.inertial_number[loaded].max():.2g} | {s.steps} | {time.perf_counter() - t:.0f} |",
          flush=True)
