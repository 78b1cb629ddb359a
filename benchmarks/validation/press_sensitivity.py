"""What sets the press's stop, pressure and bonding strength: one bed per grit and
seed, pressed under variants of the model, side by side; prints the table for
docs/paper-comparison.md and benchmarks/RESULTS.md (mean and sample standard deviation
over the seeds).

    python benchmarks/validation/press_sensitivity.py --grits 20 46 80 --seeds 0 1 2 \\
        --variants steel bond mu=0.1 --threads 1 --out benchmarks/out/sensitivity

Every press is a survey: it goes on past the stop of "all" (the rows' max_percent,
the default reading before "pairs") to the latest stop of every
reading of the criterion (core_readings.CORE_CRITERIA) or the pressure limit, and each
reading's stop is fired: one press per bed gives every reading's compression, plate,
floor and mean pressure and body bonding strength. Variants, joined with "+" to combine
(e.g. "dt=2e-8+v=0.05"):
  steel        the model: mould and plate of steel
  bond         walls and plate of the bond's material (the paper's one-material Table 1;
               its own pour); its "pairs" reading is bond walls with the pairs-only criterion
  mono         every grain of the grit's mean size (Table 2's spread removed; own pour)
  mu=<x>       friction between particles and with the walls x (own pour)
  muw=<x>      friction with the walls alone x (own pour)
  e=<x>        coefficient of restitution x (own pour)
  rho=<x>      grain and bond densities times x (own pour)
  coh=<x>      cohesion between the coated grains: surface energy x J/m² (the DMT pull-off
               4 pi x R*, a length scale: ~ R against the weight's R^3 and the press's
               R^2; 0.072, water's, is a water bridge's largest force; own pour)
  roll=<x>     rolling friction mu_r = x on every contact (what a sphere lacks of a grain's
               shape; 0.05-0.3 from rounded to angular; own pour)
  slide=<r>    the sliding rule r: lammps (the default) or liggghts (the spring alone held
               to the Coulomb limit, as the paper's engine; own pour)
  drop=<x>     the insertion region x mould sides high above the bed (default 1: poured
               from height above 1, gently below; own pour)
  I=<x>        the plate at inertial number x (the plate's speed bound lifted)
  v=<x>        the plate at a fixed speed of x m/s, as a LIGGGHTS deck would move it
  dt=<x>       the press's time step fixed at x seconds, as a LIGGGHTS input gives it
               (the press refuses a step above 0.2 of the smallest particle's
               Rayleigh time; the rows of dt=1e-7 and dt=8.5e-8 at grit 80 in
               readings-n15/, pressed without that check, show why)
  shell=<x>    a bond shell at least x µm thick: the grit's bond fraction raised so that
               its mean grain has that shell (a length scale: thicker, relatively, on
               finer grains; own pour)
  shellplus=<x> every grit's Equation-1 bond shell plus x µm (t0 + k d: relatively
               thicker, smoothly, the finer the grain; own pour)
  mould=<x>    the mould's side (and fill) fixed at x mm, whatever the grit: n_edge
               = x / d_p,mean rounded (a length scale; own pour)
  tap=<n>      the settled pour tapped n times (each a lift of one mean diameter) before
               it is topped up: a denser bed (own pour)
  maxpour=<x>  a pour that has not settled after x simulated seconds is an error
               (default 2; a row whose pour or press fails records the error)

Every row is kept in ROWS (default benchmarks/validation/readings-n<N_EDGE>/, kept in the
repository) as it is done, with the processor that made it; the beds in OUT. A killed
run rerun with the same ROWS goes on where it stopped. On another processor the beds
poured again are other realisations (README, Reproducibility): the variants of one seed
are then no longer paired on one bed, so finish a table on one machine. The body
bonding strength is the mean bonding force of the fired state (every particle, firing's
defaults). The rows of benchmarks/validation/sensitivity/ are the older presses that
stopped at the model's stop (no survey).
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

from virtualwheel.compression import CompressionError, CompressionSettings, press
from virtualwheel.core_readings import CORE_CRITERIA
from virtualwheel.firing import fire
from virtualwheel.grains import GrainSizeDistribution
from virtualwheel.io.atomic import atomic_path
from virtualwheel.states.snapshot import load_snapshot
from virtualwheel.mix import Mix, MouldSettings, mix_of
from virtualwheel.packing import (PackingError, PackingSettings, packing_arrays,
                                  packing_from_arrays, pour)
from virtualwheel.spec import parse_marking
from virtualwheel.grains import Recipe
from virtualwheel.units import MM, PSI, UM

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


POUR_KEYS = ("bond", "mono", "mu", "muw", "e", "rho", "coh", "roll", "slide", "drop", "tap",
             "maxpour", "shell", "shellplus", "mould")
"""Variant parts that change the poured bed (each pours its own)."""


def _parts(variant: str) -> list[tuple[str, str]]:
    """"mu=0.1+dt=2e-8" -> [("mu", "0.1"), ("dt", "2e-8")]."""
    return [tuple(p.split("=", 1)) if "=" in p else (p, "") for p in variant.split("+")]


def _recipe_of_shell_factor(recipe: Recipe, factor: float) -> Recipe:
    """The recipe whose bond fraction gives particle / grain radius ``factor``:
    f_b = f_g (factor^3 - 1) (Equation 1)."""
    return replace(recipe, bond_fraction=recipe.grain_fraction * (factor ** 3 - 1.0))


def _shell_at_least(mix: Mix, thickness: float) -> Recipe:
    """The recipe whose bond fraction gives the grit's mean grain a shell at least
    ``thickness`` (m) thick: f_b = f_g ((1 + t / R_g)^3 - 1) where that exceeds the
    recipe's own (a grit's sizes lie within a few per cent of its mean)."""
    factor = max(mix.recipe.shell_factor, 1.0 + thickness / (0.5 * mix.grains.d_mean))
    return _recipe_of_shell_factor(mix.recipe, factor)


def _shell_thicker_by(mix: Mix, thickness: float) -> Recipe:
    """The recipe whose bond fraction gives the grit's mean grain its own shell plus
    ``thickness`` (m): a shell t0 + k d, relatively thicker the finer the grain."""
    factor = mix.recipe.shell_factor + thickness / (0.5 * mix.grains.d_mean)
    return _recipe_of_shell_factor(mix.recipe, factor)


def _mix_and_pour(variant: str, grit: int) -> tuple[Mix, PackingSettings, str]:
    """The mix and pour settings of ``variant``, and the name of its bed."""
    spec = parse_marking(marking(grit))
    mix = mix_of(spec)
    pour_settings = {}
    poured = []
    for key, value in _parts(variant):
        if key == "bond":
            mix = mix_of(spec, mould=BOND_WALLS)
        elif key == "mono":
            mix = replace(mix, grains=GrainSizeDistribution.monodisperse(mix.grains.d_mean))
        elif key == "mu":
            mix = replace(mix, friction=float(value), wall_friction=float(value))
        elif key == "muw":
            mix = replace(mix, wall_friction=float(value))
        elif key == "e":
            mix = replace(mix, restitution=float(value))
        elif key == "rho":
            mix = replace(mix, grain_density=mix.grain_density * float(value),
                          bond_density=mix.bond_density * float(value))
        elif key == "coh":
            mix = replace(mix, cohesion=float(value))
        elif key == "roll":
            mix = replace(mix, rolling_friction=float(value))
        elif key == "slide":
            mix = replace(mix, sliding_rule=value)
        elif key == "drop":
            pour_settings["batch_height_factor"] = float(value)
        elif key == "tap":
            pour_settings["taps"] = int(value)
        elif key == "maxpour":
            pour_settings["max_pour_time"] = float(value)
        elif key == "shell":
            mix = replace(mix, recipe=_shell_at_least(mix, float(value) * UM))
        elif key == "shellplus":
            mix = replace(mix, recipe=_shell_thicker_by(mix, float(value) * UM))
        elif key == "mould":
            pour_settings["n_edge"] = max(3, round(float(value) * MM
                                                   / mix.mean_particle_diameter))
        elif key not in ("steel", "I", "v", "dt"):
            raise SystemExit(f"unknown variant {key!r} in {variant!r}")
        if key in POUR_KEYS:
            poured.append(f"{key}{value}")
    return mix, pour_settings, "-".join(poured) or "steel"


def _bed(variant: str, grit: int, seed: int, n_edge: int, threads: int, out: Path):
    """The poured bed of (variant's pour, grit, seed), poured once and kept in OUT/beds/."""
    mix, extra, poured = _mix_and_pour(variant, grit)
    n_edge = extra.pop("n_edge", n_edge)  # a mould fixed in mm sets its own
    f = out / "beds" / f"{grit}-{seed}-{poured}-n{n_edge}.npz"
    settings = PackingSettings(n_edge=n_edge, frames=0, **extra)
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
    """The survey press of ``variant``: every reading's stop, each with its bed."""
    # the rows' "max_percent" and "pressure_psi" are the "all" reading's, as they were
    # before the default moved to "pairs" (each reading's stop is in "readings")
    base = CompressionSettings(core_criterion="all", press_on_to_every_reading=True,
                               keep_reading_states=True)
    for key, value in _parts(variant):
        if key == "I":
            base = replace(base, inertial_number=float(value),
                           max_strain_rate=UNBOUNDED_STRAIN_RATE)
        elif key == "v":
            h0 = float(np.max(bed.checkpoint.positions[:, 2] + bed.checkpoint.radii))
            rate = float(value) / h0
            base = replace(base, min_strain_rate=rate, max_strain_rate=rate)
        elif key == "dt":
            base = replace(base, time_step=float(value))
    return base


def _row_ours(grit, seed, variant, a) -> dict:
    bed = _bed(variant, grit, seed, a.n_edge, a.threads, Path(a.out))
    t0 = time.perf_counter()
    r = press(bed, _settings(variant, bed), threads=a.threads)
    press_seconds = time.perf_counter() - t0
    readings = {}
    for stop in r.reading_stops:
        readings[stop.criterion] = {
            "percent": stop.compression_percent, "plate_psi": stop.plate_pressure / PSI,
            "floor_psi": stop.floor_pressure / PSI, "mean_psi": stop.mean_pressure / PSI,
            "body_bonding_n": float(np.mean(fire(stop.snapshot).bonding_force)),
            "contacts": None if stop.contacts is None else stop.contacts.counts()}
    last = r.beyond if r.beyond is not None else r.record
    alone = readings.get("pairs")
    return {
        "max_percent": r.max_feasible_percent,
        "pressure_psi": None if r.max_feasible_pressure is None
        else r.max_feasible_pressure / PSI,
        "body_bonding_n": readings["all"]["body_bonding_n"] if "all" in readings else None,
        "pairs_alone_percent": None if alone is None else alone["percent"],
        "pairs_alone_psi": None if alone is None else alone["plate_psi"],
        "readings": readings,
        "readings_at_end": dict(zip(CORE_CRITERIA, last.readings[-1].tolist())),
        "end_percent": float(last.compression_percent[-1]),
        "end_psi": float(last.pressure[-1] / PSI),
        "packing_fraction": bed.packing_fraction, "time_step": r.time_step,
        "stop_contacts": r.stop_contacts.counts(), "particles": r.particle_count,
        "stop_reason": r.stop_reason, "press_steps": r.steps, "press_seconds": press_seconds,
        "n_edge": bed.settings.n_edge, "threads": a.threads,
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


PAPER_PSI = 2750.0
"""The middle of the paper's 2500-3000 PSI at the maximum feasible compression (Figure 17)."""
PAPER_BONDING_N = {20: 330.0, 80: 11.0}
"""The paper's body bonding strength at the maximum, grits 20 and 80 (Figure 19)."""


def _ratio(values, paper: float) -> str:
    v = np.array([x for x in values if x is not None], dtype=float)
    return "-" if not len(v) else f"{v.mean() / paper:.2f}"


def _not_passed(got: dict, grit: int, seeds) -> str:
    """The cell of a grit whose beds all ended the survey before the reading passed."""
    ends = [got[grit, s] for s in seeds if (grit, s) in got]
    if not ends:
        return "-"
    return (f"not passed by {min(r['end_percent'] for r in ends):.1f} % "
            f"({min(r['end_psi'] for r in ends):.0f} PSI)")


def readings_table(rows: dict, variants, grits, seeds) -> list[str]:
    """Every variant x reading: compression by grit, plate / floor / mean pressure over
    the paper's 2750 PSI (all grits), bonding over the paper's (grits 20, 80): the
    table's lines."""
    lines = ["| variant | reading | n | " + " | ".join(f"c grit {g} (%)" for g in grits)
             + " | plate p / paper | floor p / paper | mean p / paper | "
             + " | ".join(f"bonding {g} / paper" for g in PAPER_BONDING_N) + " |",
             "|---" * (6 + len(grits) + len(PAPER_BONDING_N)) + "|"]
    for variant in variants:
        got = {(g, s): rows[variant, g, s] for g in grits for s in seeds
               if (variant, g, s) in rows and "readings" in rows[variant, g, s]}
        failed = [rows[variant, g, s]["error"] for g in grits for s in seeds
                  if "error" in rows.get((variant, g, s), {})]
        if failed:
            lines.append(f"| {variant} | - | {len(failed)} failed | {failed[0]} |")
        if not got:
            continue
        for criterion in CORE_CRITERIA:
            at = {k: r["readings"].get(criterion) for k, r in got.items()}
            if not any(at.values()):
                ends = [r["end_psi"] for r in got.values()]
                lines.append(f"| {variant} | {criterion} | {len(got)} | not passed by "
                             f"{min(ends):.0f}-{max(ends):.0f} PSI (the end of the survey) |")
                continue
            cells = [_mean_sd([at[g, s]["percent"] for s in seeds if at.get((g, s))])
                     if any(at.get((g, s)) for s in seeds) else _not_passed(got, g, seeds)
                     for g in grits]
            for key in ("plate_psi", "floor_psi", "mean_psi"):
                cells.append(_ratio([x[key] for x in at.values() if x], PAPER_PSI))
            for g, paper in PAPER_BONDING_N.items():
                cells.append(_ratio([at[g, s]["body_bonding_n"] for s in seeds
                                     if at.get((g, s))], paper))
            n = sum(1 for x in at.values() if x)
            lines.append(f"| {variant} | {criterion} | {n} | " + " | ".join(cells) + " |")
    return lines


def pour_table(rows: dict, variants, grits, seeds) -> list[str]:
    """The poured bed's packing fraction (below its mean top, the wall zone included)
    by variant and grit, mean ± SD over the seeds: the table's lines."""
    lines = ["| variant | n | " + " | ".join(f"packing fraction, grit {g}" for g in grits)
             + " |", "|---" * (2 + len(grits)) + "|"]
    for variant in variants:
        got = {(g, s): rows[variant, g, s]["packing_fraction"] for g in grits for s in seeds
               if "packing_fraction" in rows.get((variant, g, s), {})}
        if got:
            cells = [_mean_sd([got[g, s] for s in seeds if (g, s) in got]) for g in grits]
            lines.append(f"| {variant} | {len(got)} | " + " | ".join(cells) + " |")
    return lines


def fill_document(doc: Path, start: str, table: list[str]) -> None:
    """``table`` into ``doc`` between the line ``start`` and the next <!-- end -->
    (see --into)."""
    end = "<!-- end -->"
    text = doc.read_text()
    if start not in text:
        raise SystemExit(f"{doc}: no line {start}")
    head, rest = text.split(start, 1)
    if end not in rest:
        raise SystemExit(f"{doc}: no {end} after {start}")
    tail = rest.split(end, 1)[1]
    with atomic_path(doc) as tmp:
        Path(tmp).write_text(head + start + "\n" + "\n".join(table) + "\n" + end + tail)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--grits", type=int, nargs="+", default=[20, 46, 80])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--variants", nargs="+", default=["steel", "bond"])
    ap.add_argument("--n-edge", type=int, default=25)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--before-src", default=None)
    ap.add_argument("--out", default="benchmarks/out/sensitivity")
    ap.add_argument("--rows", default=None, help="default: readings-n<N_EDGE>/ beside this file")
    ap.add_argument("--into", default=None, metavar="DOC",
                    help="also write the readings table into DOC, between its lines "
                    "<!-- readings-n<N_EDGE> --> and the next <!-- end -->, and the "
                    "packing fractions between <!-- pour-n<N_EDGE> --> and its <!-- end -->")
    ap.add_argument("--table-only", action="store_true",
                    help="print the table of the rows kept so far; press nothing")
    a = ap.parse_args()
    rows_dir = Path(a.rows or Path(__file__).parent / f"readings-n{a.n_edge}")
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
                try:
                    row = (_row_before(grit, seed, a) if variant == "before"
                           else _row_ours(grit, seed, variant, a))
                except (PackingError, CompressionError, ValueError) as exc:
                    row = {"error": f"{type(exc).__name__}: {exc}"}
                    print(f"{variant} grit {grit} seed {seed}: {row['error']}", flush=True)
                    with atomic_path(f) as tmp:
                        Path(tmp).write_text(json.dumps(row, indent=1))
                    rows[variant, grit, seed] = row
                    continue
                row["processor"] = processor()
                with atomic_path(f) as tmp:
                    Path(tmp).write_text(json.dumps(row, indent=1))
                rows[variant, grit, seed] = row
                stop = (f"{row['max_percent']:.3f} % at {row['pressure_psi']:.0f} PSI, body "
                        f"bonding {row['body_bonding_n']:.3g} N, stopped by "
                        f"{row.get('stop_contacts')}" if row["max_percent"] is not None
                        else f"the reading all not passed ({row['stop_reason']} at "
                        f"{row['end_percent']:.3f} %)")
                print(f"[{time.perf_counter() - t_start:7.0f} s] {variant:>8} grit {grit:>3} "
                      f"seed {seed}: {stop}; survey to {row.get('end_psi', 0):.0f} PSI",
                      flush=True)
    print(f"\nn_edge {a.n_edge}, {a.threads} threads, seeds {a.seeds}; mean ± SD over the "
          "seeds done (n)")
    table = readings_table(rows, a.variants, a.grits, a.seeds)
    print("\n".join(table))
    pours = pour_table(rows, a.variants, a.grits, a.seeds)
    print("\n".join(["", *pours]))
    if a.into:
        fill_document(Path(a.into), f"<!-- readings-n{a.n_edge} -->", table)
        fill_document(Path(a.into), f"<!-- pour-n{a.n_edge} -->", pours)
    print()
    print("| variant | grit | n | max feasible compression (%) | pressure there (PSI) | "
          "body bonding strength (N) | pairs alone: compression (%) | pairs alone: "
          "pressure (PSI) |")
    print("|---|---|---|---|---|---|---|---|")
    for variant in a.variants:
        for grit in a.grits:
            got = [rows[variant, grit, s] for s in a.seeds
                   if (variant, grit, s) in rows and "error" not in rows[variant, grit, s]]
            if got:
                cells = " | ".join(_mean_sd([g[k] for g in got]) for k in KEYS)
                print(f"| {variant} | {grit} | {len(got)} | {cells} |")


if __name__ == "__main__":
    main()
