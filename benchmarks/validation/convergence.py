"""Convergence study (docs/model.md §4) at a chosen size; prints a table for RESULTS.md.

    python benchmarks/validation/convergence.py --n-edge 25 --seeds 0 1 2 --threads 2

Takes about 45 min on 2 cores at n_edge 25 and one seed (five variants, three of them
twice as many steps); seconds at the test's n_edge 8.
"""

import argparse
import time

from virtualwheel.compression import CompressionSettings
from virtualwheel.convergence import PRESSURE_LEVELS, run_convergence
from virtualwheel.mix import mix_of
from virtualwheel.packing import PackingSettings
from virtualwheel.spec import parse_marking
from virtualwheel.units import N_PER_MM2, PSI

ap = argparse.ArgumentParser()
ap.add_argument("--marking", default="A46K5V")
ap.add_argument("--n-edge", type=int, default=12)
ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
ap.add_argument("--threads", type=int, default=2)
ap.add_argument("--out", default=None, help="ignored; kept for make validate")
a = ap.parse_args()
t0 = time.perf_counter()
rows = run_convergence(mix_of(parse_marking(a.marking)), a.seeds,
                       PackingSettings(n_edge=a.n_edge, frames=0), CompressionSettings(),
                       threads=a.threads)
head = " | ".join(f"c at {p / N_PER_MM2:g} N/mm² (%)" for p in PRESSURE_LEVELS)
print(f"{a.marking}, n_edge {a.n_edge}, threads {a.threads}, {time.perf_counter() - t0:.0f} s")
print(f"| run | seed | {head} | max feasible (%) | pressure there (PSI) | press steps |")
print("|---" * (5 + len(PRESSURE_LEVELS)) + "|")
for r in rows:
    cs = " | ".join(f"{c:.3f}" for c in r.compression_at)
    print(f"| {r.name} | {r.seed} | {cs} | {r.max_percent:.3f} | {r.max_pressure / PSI:.0f} | {r.steps} |")
