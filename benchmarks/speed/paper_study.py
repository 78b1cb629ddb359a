"""Benchmark: the paper's whole study (``virtualwheel study --preset paper``).

Runs the study in a fresh output folder as a child process and reports its wall
time, the peak of the summed resident memory of the whole process tree (the
command, the Dask scheduler and its workers), sampled every ``--every`` seconds,
and the CPU time the hypervisor took from this machine meanwhile (steal, from
/proc/stat), which on a shared machine explains a slow run.

    python benchmarks/speed/paper_study.py --out benchmarks/out/paper [--preset quick]

Takes 40 min a seed on 2 cores from an empty cache (39 min 39 s on 2026-12-13 14:12, one
worker of 2 threads); three seeds about 2 h.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

import psutil  # a dependency of dask.distributed

from machine import StealMeter


def _tree_rss(proc: psutil.Process) -> int:
    total = 0
    for p in [proc, *proc.children(recursive=True)]:
        try:
            total += p.memory_info().rss
        except psutil.Error:
            pass
    return total


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="paper", choices=["paper", "quick"])
    ap.add_argument("--out", default="benchmarks/out/paper")
    ap.add_argument("--every", type=float, default=2.0, help="memory sampling interval, s")
    args = ap.parse_args(argv)
    out = Path(args.out)
    shutil.rmtree(out, ignore_errors=True)  # a benchmark starts with an empty cache
    exe = Path(sys.executable).with_name("virtualwheel")
    steal = StealMeter()
    t0 = time.perf_counter()
    child = subprocess.Popen([str(exe), "study", "--preset", args.preset, "--out", str(out)])
    proc = psutil.Process(child.pid)
    peak = 0
    while child.poll() is None:
        peak = max(peak, _tree_rss(proc))
        time.sleep(args.every)
    wall = time.perf_counter() - t0
    result = {"preset": args.preset, "exit_code": child.returncode, "wall_seconds": wall,
              "peak_memory_gib": peak / 2**30, "cores": psutil.cpu_count(),
              "date": time.strftime("%Y-%m-%d")}
    stolen = steal.share()
    if stolen is not None:
        result["steal_percent"] = 100.0 * stolen
    print(json.dumps(result, indent=1))
    (out / "benchmark.json").write_text(json.dumps(result, indent=1))
    return child.returncode


if __name__ == "__main__":
    raise SystemExit(main())
