"""Peak memory of a press against its particle count, and the largest sample that fits.

    python benchmarks/speed/memory.py [--n-edge 12 18 25] [--engine embedded] [--threads 2]

Runs ``virtualwheel press A46K5V --n-edge N`` (the default levels, 0-100 % of the
maximum) as a child process for each size, in increasing order, and reads the
children's peak resident memory (getrusage: the largest child so far, so each new
size's peak is its own). A straight line through (particles, peak) gives the
memory per particle and the fixed part; the largest sample that fits in the
machine's memory follows from it.

Takes about 5 min on 2 cores for n_edge 12, 18 and 25 (22 s, 57 s and ~3 min,
2026-12-13).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--n-edge", type=int, nargs="+", default=[12, 18, 25])
ap.add_argument("--engine", default="embedded")
ap.add_argument("--threads", type=int, default=2)
a = ap.parse_args()

rows = []
for n_edge in sorted(a.n_edge):
    with tempfile.TemporaryDirectory() as out:
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "virtualwheel.cli", "press", "A46K5V",
                        "--n-edge", str(n_edge), "--threads", str(a.threads), "--engine",
                        a.engine, "--quiet", "--out", out], check=True,
                       stdout=subprocess.DEVNULL)
        wall = time.perf_counter() - t
        peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024  # KiB -> B
        n = json.loads((Path(out) / "press.json").read_text())["results"]["particle_count"]
    rows.append((n_edge, n, peak, wall))
    print(f"n_edge {n_edge}: {n} particles, peak {peak / 2**20:.0f} MiB, {wall:.0f} s",
          flush=True)
n = np.array([r[1] for r in rows], float)
peak = np.array([r[2] for r in rows], float)
per, fixed = np.polyfit(n, peak, 1)
total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
print(f"{time.strftime('%Y-%m-%d %H:%M')}, engine {a.engine}, {a.threads} threads: "
      f"{per:.0f} B per particle + {fixed / 2**20:.0f} MiB; in {total / 2**30:.1f} GiB: "
      f"~{(total - fixed) / per / 1e6:.1f} million particles")
