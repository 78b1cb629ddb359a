"""What sets the press's pressure and the bonding strength: one bed per grit and seed,
pressed under variants of the model, side by side; prints the table for the README
and benchmarks/RESULTS.md (mean and sample standard deviation over the seeds).

    python benchmarks/validation/press_sensitivity.py --grits 20 46 80 --seeds 0 1 2 \\
        --variants steel bond pairs --threads 2 --out benchmarks/out/sensitivity

Variants (each a press of the same poured bed, but `bond`, whose walls are poured too):
  steel        the model: mould and plate of steel, the core criterion over all contacts
  bond         walls and plate of the bond's material (the model before steel walls),
               the same criterion (the particle's share of a wall approach: 1/2)
  pairs        steel walls, the criterion over particle pairs only
  I=<x>        steel, the plate at inertial number x (the plate's speed bound lifted)
  v=<x>        steel, the plate at a fixed speed of x m/s, as a LIGGGHTS deck would
               move it (the strain rate then grows as the grain shrinks)
  mono         steel, every grain of the grit's mean size (Table 2's spread removed;
               its own pour)
  before       the code of another commit (--before-src: its src/ folder, e.g. of a
               `git worktree` at that commit), run as `virtualwheel press`; its
               maximum's snapshot is fired here

Every row is kept in ROWS (default benchmarks/validation/sensitivity/, kept in the repository)
as it is done, with the processor that made it; the beds in OUT. A killed run rerun
with the same ROWS goes on where it stopped. On another processor the beds poured
again are other realisations (README, Reproducibility): the variants of one seed are
then no longer paired on one bed, so finish a table on one machine. The body bonding strength is the mean bonding force of the
fired maximum (every particle, firing's defaults).

Takes about 5 min a press on 2 cores (n_edge 25): 9 presses, ~45 min, a variant of three
grits and three seeds; rows already kept are not pressed again.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from virtualwheel.compression import CompressionSettings, press
from virtualwheel.firing import fire
from virtualwheel.grains import GrainSizeDistribution
from virtualwheel.io.atomic import atomic_path
from virtualwheel.states.snapshot import load_snapshot
from virtualwheel.mix import Mix, MouldSettings, mix_of
from virtualwheel.packing import PackingSettings, packing_arrays, packing_from_arrays, pour
from virtualwheel.spec import parse_marking
from virtualwheel.units import PSI

BOND_WALLS = MouldSettings(youngs_modulus=6.2e9, poisson_ratio=0.3)
"""Walls of the paper's vitrified bond (Table 1): the model before steel walls."""
UNBOUNDED_STRAIN_RATE = 1e5
"""1/s: a bound the plate never meets, for the variants that set its speed."""
KEYS = ("max_percent", "pressure_psi", "body_bonding_n", "pairs_alone_percent",
        "pairs_alone_psi")


def processor() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def marking(grit: int) -> str:
    return f"A{grit}K5V"


def _bed(mix: Mix, grit: int, seed: int, n_edge: int, threads: int, walls: str, out: Path):
    """The poured bed of (grit, seed, walls), poured once and kept in OUT/beds/."""
    f = out / "beds" / f"{grit}-{seed}-{walls}.npz"
    settings = PackingSettings(n_edge=n_edge, frames=0)
    if f.exists():
        with np.load(f, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            arrays = {k: z[k] for k in z.files if k != "meta"}
        return packing_from_arrays(mix, settings, meta, arrays)
    bed = pour(mix, np.random.default_rng(seed), settings, threads=threads)
    meta, arrays = packing_arrays(bed)
    f.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(f) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, meta=json.dumps(meta), **arrays)
    return bed


def _settings(variant: str, bed) -> CompressionSettings:
    base = CompressionSettings()
    if variant in ("steel", "bond", "mono"):
        return base
    if variant == "pairs":
        return replace(base, core_criterion="pairs")
    if variant.startswith("I="):
        return replace(base, inertial_number=float(variant[2:]),
                       max_strain_rate=UNBOUNDED_STRAIN_RATE)
    if variant.startswith("v="):
        h0 = float(np.max(bed.checkpoint.positions[:, 2] + bed.checkpoint.radii))
        rate = float(variant[2:]) / h0
        return replace(base, min_strain_rate=rate, max_strain_rate=rate)
    raise SystemExit(f"unknown variant {variant!r}")


def _row_ours(grit, seed, variant, a) -> dict:
    spec = parse_marking(marking(grit))
    mix = mix_of(spec, mould=BOND_WALLS if variant == "bond" else None)
    if variant == "mono":
        mix = replace(mix, grains=GrainSizeDistribution.monodisperse(mix.grains.d_mean))
    poured = variant if variant in ("bond", "mono") else "steel"
    bed = _bed(mix, grit, seed, a.n_edge, a.threads, poured, Path(a.out))
    t0 = time.perf_counter()
    r = press(bed, _settings(variant, bed), threads=a.threads)
    maximum = r.snapshots[-1]
    core = r.stop_contacts
    return {
        "max_percent": r.max_feasible_percent,
        "pressure_psi": None if r.max_feasible_pressure is None
        else r.max_feasible_pressure / PSI,
        "body_bonding_n": float(np.mean(fire(maximum).bonding_force)),
        "pairs_alone_percent": r.pairs_alone_percent,
        "pairs_alone_psi": None if r.pairs_alone_pressure is None
        else r.pairs_alone_pressure / PSI,
        "stop_contacts": core.counts(), "particles": r.particle_count,
        "stop_reason": r.stop_reason, "press_steps": r.steps,
        "press_seconds": time.perf_counter() - t0,
    }


def _row_before(grit, seed, a) -> dict:
    out = Path(a.out) / "before" / f"{grit}-{seed}"
    env = dict(os.environ, PYTHONPATH=str(Path(a.before_src).resolve()))
    t0 = time.perf_counter()
    if not (out / "press.json").exists():
        subprocess.run([sys.executable, "-m", "virtualwheel.cli", "press", marking(grit),
                        "--n-edge", str(a.n_edge), "--seed", str(seed), "--threads",
                        str(a.threads), "--levels-of-max", "100", "--out", str(out),
                        "--quiet"], env=env, check=True)
    res = json.loads((out / "press.json").read_text())["results"]
    snap, _ = load_snapshot(out / "snapshots" / "max.npz")
    return {"max_percent": res["max_feasible_compression_percent"],
            "pressure_psi": res["pressure_at_max_psi"],
            "body_bonding_n": float(np.mean(fire(snap).bonding_force)),
            "pairs_alone_percent": None, "pairs_alone_psi": None,
            "particles": res["particle_count"], "stop_reason": res["stop_reason"],
            "press_steps": res["press_steps"], "press_seconds": time.perf_counter() - t0}


def _mean_sd(values) -> str:
    v = np.array([x for x in values if x is not None], dtype=float)
    if not len(v):
        return "-"
    digits = 0 if np.abs(v).max() >= 100 else 2 if np.abs(v).max() >= 1 else 3
    sd = f" ± {np.std(v, ddof=1):.{digits}f}" if len(v) > 1 else ""
    return f"{v.mean():.{digits}f}{sd}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--grits", type=int, nargs="+", default=[20, 46, 80])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--variants", nargs="+", default=["steel", "bond", "pairs"])
    ap.add_argument("--n-edge", type=int, default=25)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--before-src", default=None)
    ap.add_argument("--out", default="benchmarks/out/sensitivity")
    ap.add_argument("--rows", default=str(Path(__file__).parent / "sensitivity"))
    ap.add_argument("--table-only", action="store_true",
                    help="print the table of the rows kept so far; press nothing")
    a = ap.parse_args()
    rows_dir = Path(a.rows)
    rows_dir.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    rows = {}
    for variant in a.variants:  # variant by variant: the table fills in that order
        for grit in a.grits:
            for seed in a.seeds:
                f = rows_dir / f"{variant}-{grit}-{seed}.json"
                if f.exists():
                    rows[variant, grit, seed] = json.loads(f.read_text())
                    continue
                if a.table_only:
                    continue
                if variant == "before" and a.before_src is None:
                    raise SystemExit("the variant 'before' needs --before-src")
                row = (_row_before(grit, seed, a) if variant == "before"
                       else _row_ours(grit, seed, variant, a))
                row["processor"] = processor()
                with atomic_path(f) as tmp:
                    Path(tmp).write_text(json.dumps(row, indent=1))
                rows[variant, grit, seed] = row
                print(f"[{time.perf_counter() - t_start:7.0f} s] {variant:>8} grit {grit:>3} "
                      f"seed {seed}: {row['max_percent']:.3f} % at {row['pressure_psi']:.0f} "
                      f"PSI, body bonding {row['body_bonding_n']:.3g} N, stopped by "
                      f"{row.get('stop_contacts')}", flush=True)
    print(f"\nn_edge {a.n_edge}, {a.threads} threads, seeds {a.seeds}; mean ± SD over the "
          "seeds done (n)")
    print("| variant | grit | n | max feasible compression (%) | pressure there (PSI) | "
          "body bonding strength (N) | pairs alone: compression (%) | pairs alone: "
          "pressure (PSI) |")
    print("|---|---|---|---|---|---|---|---|")
    for variant in a.variants:
        for grit in a.grits:
            got = [rows[variant, grit, s] for s in a.seeds if (variant, grit, s) in rows]
            if got:
                cells = " | ".join(_mean_sd([g[k] for g in got]) for k in KEYS)
                print(f"| {variant} | {grit} | {len(got)} | {cells} |")


if __name__ == "__main__":
    main()
