"""Large measured maps: the peak memory and wall time of ``virtualwheel measure`` on a
stitched-scan-sized map, whole, as a region and downsampled.

    python benchmarks/speed/measure_large.py [--sizes 1000 2000 4000] [--out DIR]

Each map is a synthetic grit-80 wheel surface as tests/validation/make_surfaces.py
makes it (its grains' sizes, protrusions and density, the analytic bond of
``sampled_surface``, then an instrument's tilt, noise, spikes and points not
measured), N x N points at PIXEL (4000 x 4000: a 10 mm square field, a stitched
confocal or Keyence scan), written as a float32 x3p (an instrument's usual storage).
``virtualwheel measure`` runs as a child process for each map and option under GNU
time, which gives its peak resident memory. A straight line through (nodes, peak)
gives the memory per node and the fixed part. Writes ``<out>/measure_large.json`` and
prints a table for benchmarks/RESULTS.md. Takes ~3 min on 2 cores (1000, 2000, 4000).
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
sys.path.insert(0, str(ROOT / "tests" / "validation"))
import make_surfaces as ms  # noqa: E402

PIXEL = 2.5e-6
"""Point spacing (m): d / 66 for grit 80, a 20x objective's lateral sampling."""
REGION_SHARE = 0.25
"""The region option's rectangle: this share of the field along each axis, centred."""
TIME = "/usr/bin/time"
"""GNU time, for each child's own peak memory (getrusage's children figure is the
largest child so far)."""
DOWNSAMPLE = 4
"""The downsample option's block: 4 x 4 points, 10 µm (d / 16, the validation set's)."""


def grains(n: int, rng: np.random.Generator) -> np.ndarray:
    """Grains (x, y, centre z, radius, protrusion) over an n x n field at PIXEL, placed
    at random without overlaps in plan, at the validation set's density."""
    from virtualwheel.mix import mix_of
    from virtualwheel.spec import parse_marking

    dist = mix_of(parse_marking(ms.MARKING)).grains
    side = n * PIXEL
    want = int(round(ms.GRAINS_PER_MM2 * (side * 1e3) ** 2))
    out = np.zeros((0, 5))
    for _ in range(100 * want):
        if len(out) >= want:
            break
        d = float(np.clip(rng.normal(dist.d_mean, dist.sigma), dist.d_min, dist.d_max))
        x, y, r = rng.uniform(0, side), rng.uniform(0, side), 0.5 * d
        if len(out) and np.any((out[:, 0] - x) ** 2 + (out[:, 1] - y) ** 2
                               < (out[:, 3] + r) ** 2):
            continue
        p = rng.uniform(*ms.PROTRUSION_OF_D) * d
        out = np.vstack([out, [x, y, p - r, r, p]])
    return out


def surface(n: int, rng: np.random.Generator) -> np.ndarray:
    """The n x n map (m), float32-representable, as an instrument gives it."""
    c = (np.arange(n) + 0.5) * PIXEL
    z = (ms.BOND_ROUGHNESS * np.sin(2 * np.pi * c / ms.BOND_WAVES[0]))[None, :] \
        * np.cos(2 * np.pi * c / ms.BOND_WAVES[1])[:, None]
    for gx, gy, gz, r, _ in grains(n, rng):
        i0, i1 = max(int((gx - r) / PIXEL), 0), min(int((gx + r) / PIXEL) + 2, n)
        j0, j1 = max(int((gy - r) / PIXEL), 0), min(int((gy + r) / PIXEL) + 2, n)
        X, Y = np.meshgrid(c[i0:i1], c[j0:j1])
        rr = r * r - (X - gx) ** 2 - (Y - gy) ** 2
        cap = np.where(rr > 0, gz + np.sqrt(np.maximum(rr, 0.0)), -np.inf)
        z[j0:j1, i0:i1] = np.maximum(z[j0:j1, i0:i1], cap)
    return ms.measured(z, rng, PIXEL).astype(np.float32)


def run_measure(path: Path, out: Path, *options: str) -> dict:
    """One ``measure`` in a child process: its wall time and its own peak memory (GNU
    time's maximum resident set size)."""
    t = time.perf_counter()
    res = subprocess.run([TIME, "-f", "%M", sys.executable, "-m", "virtualwheel.cli",
                          "measure", str(path), "--marking", ms.MARKING, "--out", str(out),
                          *options], capture_output=True, text=True)
    wall = time.perf_counter() - t
    if res.returncode != 0:
        raise SystemExit(res.stdout + res.stderr)
    peak = int(res.stderr.strip().splitlines()[-1]) * 1024  # KiB
    found = json.loads((out / "summary.json").read_text())["grains_found"]
    return {"wall_s": wall, "peak_bytes": peak, "grains_found": found}


def main() -> None:
    import x3pio

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 2000, 4000])
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "out" / "measure_large")
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    rows = []
    for n in sorted(a.sizes):
        path = a.out / f"scan-{n}.x3p"
        if not path.exists():
            x3pio.write(path, surface(n, np.random.default_rng(ms.SEED)), x_scale=PIXEL,
                        y_scale=PIXEL, z_type=x3pio.DataType.FLOAT32)
        side = n * PIXEL * 1e3
        lo, hi = (0.5 - REGION_SHARE / 2) * side, (0.5 + REGION_SHARE / 2) * side
        for label, opts in (("whole", ()), (f"downsample {DOWNSAMPLE}",
                                              ("--downsample", str(DOWNSAMPLE))),
                            ("region", ("--region", f"{lo:g},{lo:g},{hi:g},{hi:g}"))):
            r = run_measure(path, a.out / f"m-{n}-{label.replace(' ', '')}", *opts)
            rows.append({"points": n * n, "n": n, "case": label, **r})
            print(f"{n} x {n} {label}: {r['wall_s']:.1f} s, peak {r['peak_bytes'] / 2**30:.2f} "
                  f"GiB, {r['grains_found']} grains", flush=True)
    whole = [r for r in rows if r["case"] == "whole"]
    fit = np.polyfit([r["points"] for r in whole], [r["peak_bytes"] for r in whole], 1) \
        if len(whole) > 1 else (float("nan"), float("nan"))
    (a.out / "measure_large.json").write_text(json.dumps(
        {"date": time.strftime("%Y-%m-%d %H:%M"), "pixel_m": PIXEL, "rows": rows,
         "bytes_per_point": fit[0], "fixed_bytes": fit[1]}, indent=1))
    print("| map | case | wall | peak memory | grains found |\n|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['n']} x {r['n']} | {r['case']} | {r['wall_s']:.1f} s | "
              f"{r['peak_bytes'] / 2**30:.2f} GiB | {r['grains_found']} |")
    print(f"\npeak = {fit[0]:.0f} B per point + {fit[1] / 2**20:.0f} MiB (whole maps)")


if __name__ == "__main__":
    main()
