"""The low-compression dip of the grain count, measured to its cause; the bond bridge's
reach from a measured curve. Works on the snapshots of a finished study (its cache),
so it fires and dresses only: a few seconds a level.

    virtualwheel study --grits 80 --levels-of-max 0,10,20,30,40,50,70,100 \\
        --dressing 10% --out benchmarks/out/low80
    python benchmarks/validation/low_compression.py benchmarks/out/low80 \\
        [--relaxed benchmarks/out/low80-relaxed]

``--relaxed`` names the same study run with every kept level relaxed
(``[compression] relax_kinetic_ratio = 1e-9`` in a study file): the script then
shows, level by level, what relaxing changes. Tables, one grit and seed per study:

1. the kept levels: compression, the bed's kinetic ratio K when it was taken
   (non-affine kinetic / elastic energy), the relaxation steps, particles without
   a pair contact;
2. the alternative grain count after dressing with the dressing's rules switched
   off one at a time (no pull-out: F_t = 0; loose grains stay), fired without a
   bond bridge (--tolerance for another);
3. the bridge curve: the counts, loose grains and body bonding against the reach.

Takes a few seconds a level once the one-grit study it reads has run (~5 min for its
press).
"""

from __future__ import annotations

import argparse
import glob
import json
from dataclasses import replace
from pathlib import Path

import numpy as np

import virtualwheel.dressing as dressing
from virtualwheel.config import RunConfig, dressing_depth
from virtualwheel.measuring.wheel import count_states, measure
from virtualwheel.firing import fire
from virtualwheel.states.snapshot import load_snapshot
from virtualwheel.units import CM

DRESSING = "10%"
"""The paper's default dressing depth, as in its Figures 20-25."""
TOLERANCES = (0.0, 0.001, 0.003, 0.01, 0.03)
"""Bridge reaches of the curve, in mean particle radii."""


def _snapshots(study: Path) -> dict[float, Path]:
    presses = [p for p in glob.glob(str(study / "cache" / "press-*")) if Path(p).is_dir()
               and not p.endswith(".checkpoint")]
    if len(presses) != 1:
        raise SystemExit(f"{study}: {len(presses)} presses; the tables are of one grit and seed")
    found = {}
    for f in glob.glob(str(Path(presses[0]) / "snapshots" / "m[0-9]*.npz")):
        found[float(Path(f).stem[1:])] = Path(f)
    if not found:
        raise SystemExit(f"{study}: no kept levels under cache/press-*/snapshots")
    return dict(sorted(found.items()))


def _free(snap) -> int:
    """Particles without a pair contact (wall contacts make no necks)."""
    return int(np.sum(snap.contact_counts() == 0))


def _per_cm2(m, snap, layer="alternative") -> float:
    return m.layers[layer].grain_count / (snap.side / CM) ** 2


def kept_levels(study: Path, relaxed: Path | None) -> None:
    other = _snapshots(relaxed) if relaxed else {}
    print("| level of max | compression (%) | K when taken | relaxation steps | without a "
          "pair contact |" + (" relaxed: without a pair contact |" if other else ""))
    print("|---|---|---|---|---|" + ("---|" if other else ""))
    for level, path in _snapshots(study).items():
        snap, _ = load_snapshot(path)
        row = (f"| {level:g} % | {snap.compression_percent:.2f} | {snap.kinetic_ratio:.2g} | "
               f"{snap.relaxation_steps} | {_free(snap)} |")
        if level in other:
            row += f" {_free(load_snapshot(other[level])[0])} |"
        print(row)


def dip_cause(study: Path, cfg: RunConfig, tolerance: float) -> None:
    dcfg = replace(cfg.dressing, **dressing_depth(DRESSING, "dressing"))
    real = dressing.dresser_force
    variants = {"as modelled": (dcfg, real),
                "no pull-out (F_t = 0)": (dcfg, lambda depth, speed: 0.0),
                "loose grains stay": (replace(dcfg, remove_loose=False), real),
                "neither": (replace(dcfg, remove_loose=False), lambda depth, speed: 0.0)}
    print(f"\nalternative grain count (1/cm²), dressing {DRESSING}, bridge {tolerance:g}; "
          "(pulled out, loose)")
    print("| level of max | " + " | ".join(variants) + " |")
    print("|---|" + "---|" * len(variants))
    firing = replace(cfg.firing, bridge_tolerance=tolerance)
    try:
        for level, path in _snapshots(study).items():
            snap, _ = load_snapshot(path)
            fired = fire(snap, firing)
            cells = []
            for settings, force in variants.values():
                dressing.dresser_force = force
                dressed = dressing.dress(fired, settings)
                st = count_states(dressed)
                cells.append(f"{_per_cm2(measure(dressed, cfg.measures), snap):.0f} "
                             f"({st['pulled_out']}, {st['loose']})")
            print(f"| {level:g} % | " + " | ".join(cells) + " |", flush=True)
    finally:
        dressing.dresser_force = real


def bridge_curve(study: Path, cfg: RunConfig, tolerances: tuple[float, ...]) -> None:
    dcfg = replace(cfg.dressing, **dressing_depth(DRESSING, "dressing"))
    print("\n| level of max | reach t | alternative count (1/cm²) | alternative_35 count | "
          "loose | pulled out | body bonding (N) | bridged necks | raised necks |")
    print("|---|---|---|---|---|---|---|---|---|")
    for level, path in _snapshots(study).items():
        snap, _ = load_snapshot(path)
        for t in tolerances:
            fired = fire(snap, replace(cfg.firing, bridge_tolerance=t))
            dressed = dressing.dress(fired, dcfg)
            m = measure(dressed, cfg.measures)
            st = count_states(dressed)
            print(f"| {level:g} % | {t:g} | {_per_cm2(m, snap):.0f} | "
                  f"{_per_cm2(m, snap, 'alternative_35'):.0f} | {st['loose']} | "
                  f"{st['pulled_out']} | {m.mean_bonding_strength:.4g} | {fired.bridged_necks} | "
                  f"{fired.raised_necks} |", flush=True)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("study", type=Path, help="a finished study of one grit and seed")
    ap.add_argument("--relaxed", type=Path, help="the same study, every kept level relaxed")
    ap.add_argument("--tolerance", type=float, default=0.0,
                    help="bridge reach for the dip table (default 0: none)")
    ap.add_argument("--tolerances", type=float, nargs="+", default=list(TOLERANCES))
    a = ap.parse_args(argv)
    meta = json.loads((a.study / "study.json").read_text())
    print(f"study {a.study}: {meta['study']['grits']} seeds {meta['study']['seeds']}")
    cfg = RunConfig()
    kept_levels(a.study, a.relaxed)
    dip_cause(a.relaxed or a.study, cfg, a.tolerance)
    bridge_curve(a.relaxed or a.study, cfg, tuple(a.tolerances))


if __name__ == "__main__":
    main()
