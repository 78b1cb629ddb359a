"""The paper's numbers beside a study's: for every grit at 100 % of the maximum
feasible compression (dressing 10 %), the mean and the seeds' standard deviation of
the maximum feasible compression, the pressure there, the body's bonding strength,
the alternative static grain count and the mean protrusion / d_mean at both
alternative depths; then the rows of the README's comparison table with their
ratios to the paper's values.

    python benchmarks/validation/paper_table.py STUDY_DIR [STUDY_DIR ...]

Several folders (a study run in pieces, or one of a kept table's folders) are read
as one table, each (grit, seed) once. Takes a second: it reads results.parquet.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

PAPER = {
    "pressure_psi": (2500.0, 3000.0),  # Figure 17, every grit
    "bonding_20_n": 330.0,  # Figure 19
    "bonding_80_n": 11.0,  # Figure 19
    "fine_compression_percent": 7.0,  # grits 70 and 80, at least (Figure 22)
    "protrusion_54_mm": 0.0955,  # grit 54, "about 35 % of the grit diameter"
}
"""The paper's values the README compares with (its figures as cited)."""
LEVEL, DRESSING = 100.0, "10 %"
"""The state compared: the maximum feasible compression, the default dressing."""


def table(folders: list[str]) -> pd.DataFrame:
    parts = [pd.read_parquet(Path(f) / "results.parquet") for f in folders]
    t = pd.concat(parts, ignore_index=True)
    t = t[(t.level_of_max_percent == LEVEL) & (t.dressing == DRESSING)]
    return t.drop_duplicates(["grit", "seed", "surface_depth_definition"])


def _mean_sd(v: pd.Series, digits: int) -> str:
    v = v.dropna()
    sd = f" ± {v.std(ddof=1):.{digits}f}" if len(v) > 1 else ""
    return f"{v.mean():.{digits}f}{sd}"


def per_grit(t: pd.DataFrame) -> str:
    alt = t[t.surface_depth_definition == "alternative"].set_index(["grit", "seed"])
    a35 = t[t.surface_depth_definition == "alternative_35"].set_index(["grit", "seed"])
    lines = ["| grit | seeds | max feasible compression (%) | pressure there (PSI) | body "
             "bonding strength (N) | alternative grain count (1/cm²) | protrusion / d, mean "
             "radius depth (%) | protrusion / d, 35 % depth (%) |", "|---|---|---|---|---|---|---|---|"]
    for grit, g in alt.groupby(level="grit"):
        g35 = a35.loc[grit]
        lines.append(
            f"| {grit} | {len(g)} | {_mean_sd(g.max_feasible_compression_percent, 2)} | "
            f"{_mean_sd(g.pressure_psi, 0)} | {_mean_sd(g.mean_bonding_strength_n, 3 if grit >= 60 else 1)} | "
            f"{_mean_sd(g.static_grain_count_per_cm2, 0)} | "
            f"{_mean_sd(100 * g.mean_protrusion_of_d_mean, 1)} | "
            f"{_mean_sd(100 * g35.mean_protrusion_of_d_mean, 1)} |")
    return "\n".join(lines)


def ratios(t: pd.DataFrame) -> str:
    alt = t[t.surface_depth_definition == "alternative"]
    a35 = t[t.surface_depth_definition == "alternative_35"]
    lo, hi = PAPER["pressure_psi"]
    p = alt.groupby("grit").pressure_psi.mean()
    out = [f"pressure at the maximum: {p.min():.0f}-{p.max():.0f} PSI by grit (seed means), "
           f"{p.min() / hi:.2f}-{p.max() / lo:.2f} of 2500-3000, {p.mean() / (0.5 * (lo + hi)):.2f} "
           "of the mid-range"]
    for grit, key in ((20, "bonding_20_n"), (80, "bonding_80_n")):
        b = alt[alt.grit == grit].mean_bonding_strength_n
        if len(b):
            out.append(f"bonding grit {grit}: {_mean_sd(b, 2)} N, {b.mean() / PAPER[key]:.2f} "
                       f"of {PAPER[key]:g} N")
    for grit in (70, 80):
        c = alt[alt.grit == grit].max_feasible_compression_percent
        if len(c):
            out.append(f"max feasible compression grit {grit}: {_mean_sd(c, 2)} %, "
                       f"{c.mean() / PAPER['fine_compression_percent']:.2f} of 7 %")
    for name, d in (("mean radius", alt), ("35 %", a35)):
        m = d[d.grit == 54].mean_protrusion_mm
        if len(m):
            out.append(f"protrusion grit 54, {name} depth: {_mean_sd(m, 4)} mm, "
                       f"{m.mean() / PAPER['protrusion_54_mm']:.2f} of 0.0955 mm")
    c = alt.groupby("grit").max_feasible_compression_percent.mean()
    rho = pd.Series(c.index).corr(pd.Series(c.values), method="spearman")
    out.append(f"max feasible compression against grit: rank correlation {rho:+.2f} "
               f"(the paper: it grows for finer grits); {c.min():.2f}-{c.max():.2f} %")
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folders", nargs="+")
    a = ap.parse_args()
    t = table(a.folders)
    print(per_grit(t))
    print()
    print(ratios(t))
    n = t.groupby("grit").seed.nunique()
    print(f"\nseeds per grit: { {int(k): int(v) for k, v in n.items()} }; rows {len(t)}; "
          f"seeds {np.unique(t.seed).tolist()}")


if __name__ == "__main__":
    main()
