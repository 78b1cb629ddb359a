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
3. the dressing's reference plane: the grain count when the depth is measured from
   the highest top (the model), from the mean top of the bed's columns, or from the
   top that 90 % of the columns reach (a dresser that meets the whole top), with the
   dresser's force of the nominal depth in every case;
4. the bridge curve: every figure's quantity (body bonding, Figure 19; alternative
   grain count, 20; protrusion, 22; pore volume, 24) against the reach, level by
   level, and the largest change the reach makes to each over the levels.

Every table dresses flat, as the paper preset does (the diamond's thread off).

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
COLUMN_DIAMETERS = 1.0
"""Width of a column of the bed's top, in mean particle diameters: the top of a
column is the highest particle top within it."""
WHOLE_TOP_QUANTILE = 0.1
"""The reference "whole top": the height that 90 % of the columns' tops reach."""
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
    dcfg = _flat(cfg)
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


def _flat(cfg: RunConfig):
    """The dressing of the tables: DRESSING deep, a flat cut (the paper preset's)."""
    return replace(cfg.dressing, diamond_thread=False, **dressing_depth(DRESSING, "dressing"))


def column_tops(fired) -> np.ndarray:
    """The top of each column of the fired bed (columns COLUMN_DIAMETERS mean particle
    diameters wide; empty ones left out), m."""
    snap, r = fired.snapshot, fired.radii
    width = COLUMN_DIAMETERS * 2.0 * float(np.mean(r))
    n = max(int(snap.side // width), 1)
    cell = np.clip((snap.positions[:, :2] / (snap.side / n)).astype(int), 0, n - 1)
    tops = np.full(n * n, -np.inf)
    np.maximum.at(tops, cell[:, 0] * n + cell[:, 1], snap.positions[:, 2] + r)
    return tops[np.isfinite(tops)]


def reference_plane(study: Path, cfg: RunConfig, tolerance: float) -> None:
    """Table 3: the grain count with the dressing depth measured from three planes."""
    dcfg = _flat(cfg)
    real = dressing.dresser_force
    print(f"\nalternative grain count (1/cm²; pulled out), dressing {DRESSING} from each "
          f"plane, bridge {tolerance:g}; offset: the plane below the highest top, in mean "
          "grain diameters")
    print("| level of max | highest top (model) | mean column top: offset | count | whole "
          "top (90 % of columns): offset | count |")
    print("|---|---|---|---|---|---|")
    firing = replace(cfg.firing, bridge_tolerance=tolerance)
    try:
        for level, path in _snapshots(study).items():
            snap, _ = load_snapshot(path)
            fired = fire(snap, firing)
            d = 2.0 * float(np.mean(snap.grain_radii))
            nominal = dcfg.depth_for(d)
            dressing.dresser_force = lambda depth, speed: real(nominal, speed)
            z_top = float(np.max(snap.positions[:, 2] + fired.radii))
            tops = column_tops(fired)
            cells = []
            for plane in (z_top, float(np.mean(tops)),
                          float(np.quantile(tops, WHOLE_TOP_QUANTILE))):
                depth = nominal + (z_top - plane)
                dressed = dressing.dress(fired, replace(dcfg, depth=depth))
                st = count_states(dressed)
                count = f"{_per_cm2(measure(dressed, cfg.measures), snap):.0f} ({st['pulled_out']})"
                cells.append(count if plane == z_top else f"{(z_top - plane) / d:.2f} | {count}")
            print(f"| {level:g} % | " + " | ".join(cells) + " |", flush=True)
    finally:
        dressing.dresser_force = real


FIGURE_QUANTITIES = (
    ("body bonding (N), Fig. 19", lambda m, snap: m.mean_bonding_strength),
    ("alternative count (1/cm²), Fig. 20", lambda m, snap: _per_cm2(m, snap)),
    ("alternative protrusion (µm), Fig. 22",
     lambda m, snap: m.layers["alternative"].mean_protrusion / 1e-6),
    ("alternative pore volume (mm³/mm²), Fig. 24",
     lambda m, snap: m.layers["alternative"].total_pore_volume_per_area / 1e-3),
)
"""What the figures of the paper plot against the level, from one measured sample."""


def bridge_curve(study: Path, cfg: RunConfig, tolerances: tuple[float, ...]) -> None:
    """Table 4: the figures' quantities against the bridge reach, and the largest
    change each reach makes to each over the levels (against no bridge)."""
    dcfg = _flat(cfg)
    names = [name for name, _ in FIGURE_QUANTITIES]
    print("\n| level of max | reach t | " + " | ".join(names) + " | loose | pulled out | "
          "bridged necks |")
    print("|---|---|" + "---|" * (len(names) + 3))
    values: dict[tuple[float, float], list[float]] = {}
    for level, path in _snapshots(study).items():
        snap, _ = load_snapshot(path)
        for t in tolerances:
            fired = fire(snap, replace(cfg.firing, bridge_tolerance=t))
            dressed = dressing.dress(fired, dcfg)
            m = measure(dressed, cfg.measures)
            st = count_states(dressed)
            values[level, t] = [f(m, snap) for _, f in FIGURE_QUANTITIES]
            print(f"| {level:g} % | {t:g} | " + " | ".join(f"{v:.4g}" for v in values[level, t])
                  + f" | {st['loose']} | {st['pulled_out']} | {fired.bridged_necks} |",
                  flush=True)
    if 0.0 not in tolerances:
        return
    levels = sorted({lv for lv, _ in values})
    print("\nthe largest relative change over the levels against reach 0 (at which level)")
    print("| reach t | " + " | ".join(names) + " |")
    print("|---|" + "---|" * len(names))
    for t in tolerances:
        cells = []
        for k in range(len(names)):
            change = {lv: values[lv, t][k] / values[lv, 0.0][k] - 1.0 for lv in levels
                      if (lv, 0.0) in values and values[lv, 0.0][k]}
            worst = max(change, key=lambda lv: abs(change[lv]))
            cells.append(f"{change[worst]:+.1%} ({worst:g} %)")
        print(f"| {t:g} | " + " | ".join(cells) + " |")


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
    reference_plane(a.relaxed or a.study, cfg, cfg.firing.bridge_tolerance)
    bridge_curve(a.relaxed or a.study, cfg, tuple(a.tolerances))


if __name__ == "__main__":
    main()
