"""The paper's findings (the paper's conclusions), checked against a study's table.

Each finding is a trend the paper reports. It is judged from the numbers by a
rule stated here, so that the verdict cannot be chosen to please:

- a trend *within* each grit (against compression or dressing depth) is
  **reproduced** when it holds for every grit the study has, **partly** when it
  holds for at least half of them, and **not** otherwise;
- a trend *across* grits is judged by Spearman's rank correlation ρ between the
  grit number and the measure: |ρ| ≥ :data:`STRONG_RANK_CORRELATION` in the
  paper's direction is reproduced, ≥ :data:`WEAK_RANK_CORRELATION` partly;
- a finding with a value (rising to 2500-3000 PSI) is reproduced when the trend
  holds and the value lies in the range, partly when only the trend holds;
- "highest for the finest grit" is partly reproduced when the finest grit comes
  within :data:`NEAR_MAXIMUM` of the highest; "grows in an S-shaped curve" when
  it grows for every grit but not as an S (an S is steady over the first third of
  the levels, within :data:`FLAT_TOLERANCE` of its start, and steepest in the
  middle third);
- a curve that falls "until about 3 %" and "then stays" (protrusion rising, pore
  volume falling) must do both, each judged the same way;
- a trend "beyond about 30 %" of dressing depth is reproduced when it holds over
  every depth from 30 % on (|ρ| ≥ :data:`STRONG_RANK_CORRELATION`), partly when it
  holds at first (the next depth beyond 30 % is lower) and turns later.

Some findings hold by construction in a model that scales with the grain (the
paper's too): bonding strength grows as R² (the necks scale with R), protrusion and
pore volume as d and d³, grains per area as 1/d². They are marked so
(:attr:`Finding.by_construction`), and the informative findings are counted apart.

Where the study lacks the data (no dressing sweep, one level) the finding is
"not tested". The verdict says *whether*, the text beside it *how much*; why a
trend is not reproduced is for the reader of the numbers (the README discusses it).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from ..study.spec import MAX_LEVEL
from .figures import PAPER_MAX_PRESSURE_PSI
from .study_figures import nominal_percent, primary_dressing

__all__ = ["Finding", "check_findings", "informative", "VERDICTS", "findings_table", "STRONG_RANK_CORRELATION",
           "WEAK_RANK_CORRELATION", "NEAR_MAXIMUM", "KNEE_COMPRESSION_PERCENT",
           "LINEAR_R2", "FLAT_TOLERANCE", "DEEP_DRESSING_PERCENT",
           "PAPER_FINE_GRIT_MIN_COMPRESSION"]

STRONG_RANK_CORRELATION = 0.8
"""|ρ| for a cross-grit trend to count as reproduced (9 grits: one-sided p ≈ 0.01)."""
WEAK_RANK_CORRELATION = 0.5
"""|ρ| for a cross-grit trend to count as partly reproduced."""
NEAR_MAXIMUM = 0.9
"""Share of the highest value within which the finest grit's count is 'nearly' highest."""
KNEE_COMPRESSION_PERCENT = 3.0
"""The paper's knee of the protrusion and pore volume curves, % compression."""
LINEAR_R2 = 0.9
"""R² of a straight line above which a curve is 'about linear'."""
FLAT_TOLERANCE = 0.15
"""A measure 'stays' when it changes by less than this fraction past the knee."""
DEEP_DRESSING_PERCENT = 30.0
"""The paper's 'beyond about 30 %' of dressing depth."""
PAPER_FINE_GRIT_MIN_COMPRESSION = {70: 7.0, 80: 7.0}
"""Grits 70 and 80 reach their protrusion maximum only at 7 % compression (Figure 22),
so their maximum feasible compression is at least that (%)."""

REPRODUCED, PARTLY, NOT, UNTESTED = "reproduced", "partly", "not", "not tested"
VERDICTS = (REPRODUCED, PARTLY, NOT, UNTESTED)


@dataclass(frozen=True)
class Finding:
    statement: str  # the paper's finding
    verdict: str  # reproduced, partly, not, not tested
    evidence: str  # the numbers behind the verdict
    by_construction: str = ""
    """Why the finding holds in any model that scales with the grain ("": it is
    informative: the model could have failed it)."""


SCALE_R2 = "the necks scale with the grain, so bonding grows as R²"
SCALE_D = "surface depth, protrusion and pores scale with the grain size d"
SCALE_AREA = "grains per area scale as 1/d²"


def _share_verdict(holds: list[bool]) -> str:
    if not holds:
        return UNTESTED
    share = sum(holds) / len(holds)
    return REPRODUCED if share == 1.0 else PARTLY if share >= 0.5 else NOT


def _rank_verdict(rho: float, sign: int) -> str:
    if not np.isfinite(rho):
        return UNTESTED
    r = sign * rho
    return (REPRODUCED if r >= STRONG_RANK_CORRELATION
            else PARTLY if r >= WEAK_RANK_CORRELATION else NOT)


def _spearman(x, y) -> float:
    s = pd.DataFrame({"x": np.asarray(x, float), "y": np.asarray(y, float)}).dropna()
    if len(s) < 3 or s.x.nunique() < 2:
        return float("nan")
    if s.y.nunique() < 2:
        return 0.0  # a measure that does not change has no trend
    return float(s.x.rank().corr(s.y.rank()))


def _levels(t: pd.DataFrame) -> pd.DataFrame:
    """Alternative surface depth, primary dressing, seeds averaged: one row per grit, level."""
    d = t[(t.dressing == primary_dressing(t)) & (t.surface_depth_definition == "alternative")]
    return d.groupby(["grit", "level_of_max_percent"], as_index=False).mean(numeric_only=True)


def _pressure(t: pd.DataFrame) -> Finding:
    lo, hi = PAPER_MAX_PRESSURE_PSI
    top = _levels(t)
    top = top[top.level_of_max_percent == MAX_LEVEL].set_index("grit").pressure_psi
    rising = [bool(np.all(np.diff(g.sort_values("level_of_max_percent").pressure_psi) > 0))
              for _, g in _levels(t).groupby("grit")]
    if top.empty or not rising:
        return Finding("pressure rises with compression, reaching 2500-3000 PSI at the "
                       "maximum", UNTESTED, "no level at 100 % of the maximum")
    inside = ((top >= lo) & (top <= hi)).all()
    verdict = (REPRODUCED if all(rising) and inside
               else PARTLY if all(rising) else NOT)
    evidence = (f"rises at every level for {sum(rising)} of {len(rising)} grits; "
                f"{top.min():.0f}-{top.max():.0f} PSI at the maximum "
                f"({top.mean() / np.mean(PAPER_MAX_PRESSURE_PSI):.2f} of the paper's mid-range)")
    return Finding("pressure rises with compression, reaching 2500-3000 PSI at the maximum",
                   verdict, evidence)


def _linear_in_compression(t: pd.DataFrame) -> Finding:
    fits = []
    for grit, g in _levels(t).groupby("grit"):
        if len(g) < 3:
            continue
        x, y = g.compression_percent.to_numpy(), g.mean_bonding_strength_n.to_numpy()
        slope, icpt = np.polyfit(x, y, 1)
        ss = np.sum((y - y.mean()) ** 2)
        r2 = 1.0 - np.sum((y - (slope * x + icpt)) ** 2) / ss if ss > 0 else 0.0
        fits.append((grit, slope, r2))
    holds = [s > 0 and r2 >= LINEAR_R2 for _, s, r2 in fits]
    evidence = ("R² of a straight line " + ", ".join(f"{r2:.2f}" for _, _, r2 in fits)
                + f" (grits {', '.join(str(g) for g, _, _ in fits)}); rising for "
                f"{sum(s > 0 for _, s, _ in fits)} of {len(fits)}"
                ) if fits else "fewer than 3 levels"
    return Finding("bonding strength grows about linearly with compression",
                   _share_verdict(holds), evidence)


def _at_max_by_grit(t: pd.DataFrame, column: str) -> pd.DataFrame:
    """Per grit at the maximum (alternative depth, primary dressing): the seeds' mean,
    their sample standard deviation (NaN for one seed) and their number."""
    d = t[(t.dressing == primary_dressing(t)) & (t.surface_depth_definition == "alternative")
          & (t.level_of_max_percent == MAX_LEVEL)]
    by_seed = d.groupby(["grit", "seed"])[column].mean()
    g = by_seed.groupby(level="grit")
    return pd.DataFrame({"mean": g.mean(), "sd": g.std(ddof=1), "n": g.size()}).sort_index()


def _values(top: pd.DataFrame, fmt: str) -> str:
    """'grit: mean ± sd' for each grit (the spread over seeds where there are several)."""
    return ", ".join(f"{grit}: {r['mean']:{fmt}}" + (f" ± {r['sd']:{fmt}}" if r["n"] > 1 else "")
                     for grit, r in top.iterrows())


def _seeds(top: pd.DataFrame) -> str:
    n = int(top["n"].max()) if len(top) else 0
    return f" (mean ± SD over {n} seeds)" if n > 1 else ""


def _across_grits(t: pd.DataFrame, column: str, statement: str, sign: int, unit: str,
                  fmt: str = ".3g") -> Finding:
    top = _at_max_by_grit(t, column)
    rho = _spearman(top.index, top["mean"])
    return Finding(statement, _rank_verdict(rho, sign),
                   f"ρ(grit, measure) = {rho:+.2f}; at the maximum {_values(top, fmt)} {unit}"
                   f"{_seeds(top)}" if np.isfinite(rho) else "fewer than 3 grits")


def _fine_grits_compress_further(t: pd.DataFrame) -> Finding:
    statement = ("grits 70 and 80 reach at least 7 % compression (their protrusion "
                 "maximum, Figure 22)")
    top = _at_max_by_grit(t, "max_feasible_compression_percent")
    asked = {g: c for g, c in PAPER_FINE_GRIT_MIN_COMPRESSION.items() if g in top.index}
    if not asked:
        return Finding(statement, UNTESTED, "neither grit 70 nor 80 in the study")
    holds = [bool(top.loc[g, "mean"] >= c) for g, c in asked.items()]
    return Finding(statement, _share_verdict(holds),
                   f"maximum feasible compression {_values(top.loc[list(asked)], '.2f')} %"
                   f"{_seeds(top)}")


def _finest_highest(t: pd.DataFrame) -> Finding:
    top = _levels(t)
    top = top[top.level_of_max_percent == MAX_LEVEL].set_index("grit")
    if len(top) < 2:
        return Finding("grain count is highest for the finest grit", UNTESTED, "one grit")
    best = int(top.static_grain_count_per_cm2.idxmax())
    finest = int(top.index.max())
    c = top.static_grain_count_per_cm2
    near = c[finest] >= NEAR_MAXIMUM * c.max()
    verdict = REPRODUCED if best == finest else PARTLY if near else NOT
    return Finding("grain count is highest for the finest grit", verdict,
                   f"highest for grit {best} ({c.max():.0f}/cm²); grit {finest}: "
                   f"{c[finest]:.0f}/cm²")


def _s_shaped(t: pd.DataFrame) -> Finding:
    """Rising overall, and steepest in the middle third of the levels (an S)."""
    rises, s_shapes = [], []
    for _, g in _levels(t).groupby("grit"):
        g = g.sort_values("level_of_max_percent")
        if len(g) < 4:
            continue
        y = g.static_grain_count_per_cm2.to_numpy()
        lv = g.level_of_max_percent.to_numpy()
        rises.append(y[-1] > y[0])
        thirds = [np.interp(f, lv, y) for f in (0.0, 100 / 3, 200 / 3, 100.0)]
        steps = np.diff(thirds)
        steady = bool(np.all(y[lv <= 100 / 3] >= (1.0 - FLAT_TOLERANCE) * y[0]))
        s_shapes.append(steady and bool(steps[1] > max(steps[0], steps[2])))
    holds = [r and s for r, s in zip(rises, s_shapes)]
    verdict = _share_verdict(holds)
    if verdict == NOT and rises and all(rises):
        verdict = PARTLY  # it grows, but not as an S
    return Finding("grain count grows with compression in an S-shaped curve", verdict,
                   f"grows for {sum(rises)} of {len(rises)} grits; steady over the first "
                   f"third and steepest in the middle for {sum(s_shapes)}" if rises
                   else "fewer than 4 levels")


def _knee(t: pd.DataFrame, column: str, statement: str, falls: bool, then_stays: bool
          ) -> Finding:
    """Change from no compression to the knee (3 %), and from the knee to the maximum."""
    first, after, grits = [], [], []
    for grit, g in _levels(t).groupby("grit"):
        g = g.sort_values("compression_percent")
        x, y = g.compression_percent.to_numpy(), g[column].to_numpy()
        if len(g) < 3 or x[-1] <= KNEE_COMPRESSION_PERCENT:
            continue
        yk = np.interp(KNEE_COMPRESSION_PERCENT, x, y)
        first.append((yk - y[0]) / abs(y[0]) if y[0] else np.nan)
        after.append((y[-1] - yk) / abs(yk) if yk else np.nan)
        grits.append(grit)
    if not grits:
        return Finding(statement, UNTESTED, "no levels past 3 % compression")
    sign = -1.0 if falls else 1.0
    holds = [sign * f > 0 and (not then_stays or abs(a) < FLAT_TOLERANCE)
             for f, a in zip(first, after)]
    evidence = ("to 3 %: " + ", ".join(f"{100 * f:+.0f} %" for f in first)
                + "; 3 % to the maximum: " + ", ".join(f"{100 * a:+.0f} %" for a in after)
                + f" (grits {', '.join(map(str, grits))})")
    return Finding(statement, _share_verdict(holds), evidence)


def _dressing_trend(t: pd.DataFrame, column: str, statement: str, sign: int,
                    beyond: float = 0.0) -> Finding:
    d = t[(t.level_of_max_percent == MAX_LEVEL) & (t.surface_depth_definition == "alternative")
          & t.dressing.str.endswith("%")]
    d = d.assign(depth_percent=nominal_percent(d.dressing))
    d = d.groupby(["grit", "depth_percent"], as_index=False).mean(numeric_only=True)
    d = d[d.depth_percent >= beyond]
    rhos = {g: _spearman(x.depth_percent, x[column])
            for g, x in d.groupby("grit")}
    rhos = {g: r for g, r in rhos.items() if np.isfinite(r)}
    if not rhos:
        return Finding(statement, UNTESTED, "no sweep of percentual dressing depths")
    holds = [sign * r >= STRONG_RANK_CORRELATION for r in rhos.values()]
    verdict = _share_verdict(holds)
    at_first = []
    if beyond > 0:  # holds at first: the next depth beyond the start goes the paper's way
        for _, x in d.groupby("grit"):
            y = x.sort_values("depth_percent")[column].to_numpy()
            at_first.append(len(y) > 1 and sign * (y[1] - y[0]) > 0)
        if verdict == NOT and at_first and all(at_first):
            verdict = PARTLY
    return Finding(statement, verdict,
                   "ρ(depth, measure) " + ", ".join(f"grit {g}: {r:+.2f}"
                                                   for g, r in rhos.items())
                   + (f"; the next depth goes the paper's way for {sum(at_first)} of "
                      f"{len(at_first)}" if beyond > 0 else ""))


FIGURE_29_30_GRITS = (60, 80)
"""The grits of the paper's validation against measured wheels (Figures 29-30: static
grain count and protrusion "within 5 %"; the measured values are not in its text)."""


def _measured_wheels(t: pd.DataFrame, column: str, statement: str, sign: int,
                     reason: str) -> Finding:
    """The trend between grits 60 and 80 that the paper's measured wheels show."""
    top = _at_max_by_grit(t, column)
    if not all(g in top.index for g in FIGURE_29_30_GRITS):
        return Finding(statement, UNTESTED, "grits 60 and 80 not both in the study",
                       reason)
    a, b = (top.loc[g, "mean"] for g in FIGURE_29_30_GRITS)
    return Finding(statement, REPRODUCED if sign * (b - a) > 0 else NOT,
                   f"grit 60: {a:.4g}, grit 80: {b:.4g}; the trend only: the paper's measured "
                   "values (within 5 % of its simulation) are not in its text", reason)


def check_findings(table: pd.DataFrame) -> list[Finding]:
    """Every finding of the paper with its verdict and evidence."""
    t = table
    return [
        _pressure(t),
        _linear_in_compression(t),
        _across_grits(t, "max_feasible_compression_percent",
                      "maximum feasible compression grows for finer grits", +1, "%", ".2f"),
        _fine_grits_compress_further(t),
        replace(_across_grits(t, "mean_bonding_strength_n",
                              "bonding strength grows with particle size", -1, "N"),
                by_construction=SCALE_R2),
        _s_shaped(t),
        replace(_finest_highest(t), by_construction=SCALE_AREA),
        _knee(t, "mean_protrusion_mm", "protrusion rises until about 3 % compression, then "
              "stays", falls=False, then_stays=True),
        replace(_across_grits(t, "mean_protrusion_mm", "protrusion falls with finer grit", -1,
                              "mm", ".4f"), by_construction=SCALE_D),
        _knee(t, "mean_pore_volume_mm3", "pore volume falls until about 3 % compression, "
              "then stays", falls=True, then_stays=True),
        replace(_across_grits(t, "mean_pore_volume_mm3", "pore volume falls with finer grit",
                              -1, "mm³", ".2e"), by_construction=SCALE_D),
        _dressing_trend(t, "surface_bonding_strength_n",
                        "deeper dressing raises surface bonding strength", +1),
        _dressing_trend(t, "static_grain_count_per_cm2", "deeper dressing raises grain count",
                        +1),
        _dressing_trend(t, "mean_protrusion_mm",
                        "deeper dressing lowers protrusion beyond about 30 %", -1,
                        DEEP_DRESSING_PERCENT),
        _dressing_trend(t, "mean_pore_volume_mm3",
                        "deeper dressing lowers pore volume beyond about 30 %", -1,
                        DEEP_DRESSING_PERCENT),
        _measured_wheels(t, "static_grain_count_per_cm2", "measured wheels: more grains "
                         "in the surface for grit 80 than 60 (Figure 29)", +1, SCALE_AREA),
        _measured_wheels(t, "mean_protrusion_mm", "measured wheels: lower protrusion for "
                         "grit 80 than 60 (Figure 30)", -1, SCALE_D),
    ]


def informative(findings: list[Finding]) -> list[Finding]:
    """The findings the model could have failed (not by construction)."""
    return [f for f in findings if not f.by_construction]


def findings_table(findings: list[Finding]) -> pd.DataFrame:
    return pd.DataFrame([{"finding of the paper": f.statement, "here": f.verdict,
                          "evidence": f.evidence, "by construction": f.by_construction}
                         for f in findings])
