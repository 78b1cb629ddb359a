"""What the body's bonding strength at the maximum is made of: necks per particle and
their size, against the scale check of the model (six to seven necks of a0 = 0.2 R,
grown by Equation 2, give the paper's 330 N for grit 20 and 11 N for grit 80).

    python benchmarks/validation/neck_census.py STUDY_DIR

Reads the maximum's snapshot of every press in a finished study's cache and fires
it with the paper's necks (no bond bridge); a few seconds a press.

Takes a few seconds a press, on the snapshots of a finished study's cache.
"""

from __future__ import annotations

import argparse
import glob
import json
from pathlib import Path

import numpy as np

from virtualwheel.firing import FiringSettings, fire
from virtualwheel.states.snapshot import load_snapshot

CHECK_NECKS = 6.5
"""Necks per particle of the scale check (six to seven)."""
CHECK_RATIO = 0.2
"""a0 / R of the scale check."""


def census(press_dir: Path) -> dict:
    info = json.loads((press_dir / "press.json").read_text())
    snap, _ = load_snapshot(press_dir / "snapshots" / "max.npz")
    settings = FiringSettings(bridge_tolerance=0.0)
    fired = fire(snap, settings)
    r = snap.radii
    ratio = fired.initial_neck_radii / np.minimum(r[fired.necks[:, 0]], r[fired.necks[:, 1]])
    rms = float(np.sqrt(np.mean(ratio ** 2)))
    necks = float(np.mean(fired.neck_counts()))
    check = (settings.specific_bonding_force * CHECK_NECKS * np.pi
             * (CHECK_RATIO * float(np.mean(r)) * fired.growth_factor) ** 2)
    return {"grit": info["grit"], "seed": info["seed"], "necks": necks, "rms": rms,
            "bonding": float(np.mean(fired.bonding_force)), "check": float(check)}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("study", type=Path)
    a = ap.parse_args(argv)
    rows = [census(Path(p)) for p in sorted(glob.glob(str(a.study / "cache" / "press-*")))
            if Path(p).is_dir() and not p.endswith(".checkpoint")
            and (Path(p) / "snapshots" / "max.npz").exists()]
    print("| grit | seed | necks per particle | rms a0/R | body bonding (N) | scale check (N) | "
          "necks / 6.5 | (rms a0/R / 0.2)² |")
    print("|---|---|---|---|---|---|---|---|")
    for c in sorted(rows, key=lambda c: (c["grit"], c["seed"])):
        print(f"| {c['grit']} | {c['seed']} | {c['necks']:.2f} | {c['rms']:.3f} | "
              f"{c['bonding']:.4g} | {c['check']:.3g} | {c['necks'] / CHECK_NECKS:.2f} | "
              f"{(c['rms'] / CHECK_RATIO) ** 2:.2f} |")


if __name__ == "__main__":
    main()
