"""The figures of the paper's study (its Figures 17-44), drawn from a study's tables.

Every figure takes the results table (one row per grit, seed, level, dressing and
surface depth definition) or the press curves, averages over seeds (error bars: the
seeds' standard deviation, where there are several), and draws one line per grit
with the paper's axes and units. A figure whose data the study did
not produce (no dressing sweep, no kept maps) is skipped and named in the list
that :func:`draw_all` returns.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ..measuring.wheel import SURFACE_DEPTHS
from ..io.atomic import atomic_path
from ..io.npz import NPZ_READ_ERRORS, read_npz
from ..study.spec import FIXED_DRESSING, MAX_LEVEL
from ..units import MM
from .figures import PAPER_MAX_PRESSURE_PSI, subplots

__all__ = ["FigureSpec", "FIGURES", "draw_all", "nominal_percent", "primary_dressing"]

MAP_LEVELS = (0.0, 50.0, 100.0)
"""Levels of the contour maps, % of the maximum feasible compression (Figures 38-41)."""
MAP_DRESSINGS = ("10 %", "30 %", "60 %")
"""Dressing depths of Figure 42."""


@dataclass(frozen=True)
class FigureSpec:
    number: str
    title: str
    draw: Callable  # (table, curves, cache dir, path) -> bool drawn


def _save(fig, path: Path) -> None:
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")


def primary_dressing(t: pd.DataFrame) -> str:
    """The dressing every level got: the one present at the most levels."""
    return t.groupby("dressing")["level_of_max_percent"].nunique().idxmax()


def _seed_stats(g: pd.DataFrame, key: str, columns: dict[str, str]) -> pd.DataFrame:
    """Per value of ``key``: each column's mean over the seeds, its sample standard
    deviation ("<name>_sd", NaN for one seed); ``columns`` maps names to columns."""
    per_seed = g.assign(**{n: g[c] for n, c in columns.items()}).groupby(
        [key, "seed"])[list(columns)].mean()
    by = per_seed.groupby(level=key)
    out = by.mean()
    for n in columns:
        out[f"{n}_sd"] = by[n].std(ddof=1)
    return out.sort_index()


def _by_grit(ax, df: pd.DataFrame, x: str, y: str, scale: float = 1.0,
             key: str | None = None) -> bool:
    """One line per grit: the seeds' means at each value of ``key`` (default: x), with
    their standard deviations as error bars where the study has several seeds."""
    if df.empty:
        return False
    for grit, g in df.groupby("grit"):
        m = _seed_stats(g, key or x, {"x": x, "y": y})
        ax.errorbar(m["x"], m["y"] * scale, yerr=m["y_sd"] * scale,
                    xerr=m["x_sd"] if key else None, fmt="o-", ms=3, lw=1.3, capsize=2,
                    label=f"grit {grit}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    return True


def _levels(t, y, xlabel, ylabel, path, x="compression_percent", layer="alternative",
            of_max_bonding=False, scale=1.0):
    d = t[(t.dressing == primary_dressing(t)) & (t.surface_depth_definition == layer)].copy()
    if of_max_bonding:
        top = d[d.level_of_max_percent == MAX_LEVEL].groupby(["grit", "seed"])[
            "mean_bonding_strength_n"].mean()
        ref = d.set_index(["grit", "seed"]).index.map(top.to_dict())
        d["bonding_of_max_percent"] = 100.0 * d["mean_bonding_strength_n"] / np.asarray(ref)
        x = "bonding_of_max_percent"
    fig, ax = subplots(figsize=(6.0, 4.2), dpi=110)
    ok = _by_grit(ax, d, x, y, scale, key="level_of_max_percent")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if ok:
        _save(fig, path)
    return ok


def _fig17(t, c, cache, path):
    fig, ax = subplots(figsize=(6.0, 4.2), dpi=110)
    for (grit, seed), g in c.groupby(["grit", "seed"]):
        ax.plot(g.compression_percent, g.pressure_psi, lw=1.0,
                label=f"grit {grit}" if seed == c.seed.min() else None)
    ax.axhspan(*PAPER_MAX_PRESSURE_PSI, color="0.85", zorder=0, label="paper at max.")
    ax.set_xlabel("compression (%)")
    ax.set_ylabel("compression pressure (PSI)")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    _save(fig, path)
    return True


def _at_max(t, layer="alternative"):
    return t[(t.level_of_max_percent == MAX_LEVEL) & (t.surface_depth_definition == layer)]


def nominal_percent(dressing: pd.Series) -> pd.Series:
    """The percentual dressing depth as written ("30 %" -> 30.0), for grouping: the
    depth in % of the sample's d_mean differs from it in the last digits."""
    return dressing.str.rstrip(" %").astype(float)


def _sweep(t, y, ylabel, path, scale=1.0):
    d = _at_max(t)
    d = d[d.dressing.str.endswith("%")]
    swept = d.groupby("grit").dressing.transform("nunique") >= 2
    d = d[swept].assign(depth_percent=lambda x: nominal_percent(x.dressing))
    if d.empty:
        return False
    fig, ax = subplots(figsize=(6.0, 4.2), dpi=110)
    _by_grit(ax, d, "depth_percent", y, scale)
    ax.set_xlabel("percentual dressing depth (% of d_mean)")
    ax.set_ylabel(ylabel)
    _save(fig, path)
    return True


def _vs_grit(t, y, ylabel, path, dressing=None, layers=("alternative",), scale=1.0):
    fig, ax = subplots(figsize=(6.0, 4.2), dpi=110)
    drawn = False
    for layer in layers:
        d = _at_max(t, layer)
        d = d[d.dressing == (dressing or primary_dressing(t))]
        if d.empty:
            continue
        m = _seed_stats(d, "grit", {"y": y})
        ax.errorbar(m.index, m["y"] * scale, yerr=m["y_sd"] * scale, fmt="o-", capsize=2,
                    label=f"{layer} ({d.dressing.iloc[0]} dressing)")
        drawn = True
    if not drawn:
        return False
    ax.set_xlabel("grit")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    _save(fig, path)
    return True


def _map_rows(t, grit, dressing=None):
    d = t[(t.grit == grit) & t.maps_file.notna() & (t.surface_depth_definition == "alternative")]
    if dressing is not None:
        d = d[d.dressing == dressing]
    return d[d.seed == d.seed.min()] if not d.empty else d


def _maps(panels, cache, path, field, label, cmap):
    """panels: (title, maps file) each; one row of maps with a shared colour scale.
    Protrusion maps are shown in mm."""
    scale = 1.0 / MM if field.startswith("protrusion") else 1.0
    if not panels:
        return False
    data = []
    for title, f in panels:
        z = _read_maps(cache, f)
        data.append((title, z[field].astype(float) * scale, float(z["spacing"])))
    vals = np.concatenate([d[1][np.isfinite(d[1])] for d in data]) if data else np.zeros(1)
    vmin, vmax = (np.percentile(vals, [1, 99]) if vals.size else (0, 1))
    fig, axes = subplots(1, len(data), figsize=(4.0 * len(data), 3.8), dpi=100,
                             squeeze=False)
    for ax, (title, z, h) in zip(axes[0], data):
        ext = (0, z.shape[1] * h / MM, 0, z.shape[0] * h / MM)
        im = ax.imshow(np.ma.masked_invalid(z), origin="lower", extent=ext, cmap=cmap,
                       vmin=vmin, vmax=vmax, interpolation="nearest")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
    fig.colorbar(im, ax=list(axes[0]), label=label, shrink=0.85)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    return True


def _level_maps(t, cache, path, grit, field, label, cmap, scale_mm=True):
    d = _map_rows(t, grit, primary_dressing(t))
    panels = []
    for lv in MAP_LEVELS:
        near = d.iloc[(d.level_of_max_percent - lv).abs().argsort()[:1]] if not d.empty else d
        if not near.empty and abs(near.level_of_max_percent.iloc[0] - lv) <= 15:
            panels.append((f"grit {grit}, {near.level_of_max_percent.iloc[0]:g} % of max",
                           near.maps_file.iloc[0]))
    return _maps(panels, cache, path, field, label, cmap) if len(panels) >= 2 else False


def _fig42(t, c, cache, path):
    grit = 20 if 20 in set(t.grit) else int(t.grit.min())
    d = _map_rows(t, grit)
    d = d[d.level_of_max_percent == MAX_LEVEL]
    panels = [(f"grit {grit}, dressing {dr}", d[d.dressing == dr].maps_file.iloc[0])
              for dr in MAP_DRESSINGS if (d.dressing == dr).any()]
    return _maps(panels, cache, path, "protrusion_alternative", "alt. protrusion (mm)",
                 "magma") if len(panels) >= 2 else False


def _fig43(t, c, cache, path):
    grit = 20 if 20 in set(t.grit) else int(t.grit.min())
    d = _map_rows(t, grit, primary_dressing(t))
    d = d[d.level_of_max_percent == MAX_LEVEL]
    if d.empty:
        return False
    return _maps_two(cache, d.maps_file.iloc[0], path, grit)


def _read_maps(cache, f) -> dict[str, np.ndarray]:
    """A cached surface-map file; a damaged one is a ValueError naming it."""
    path = Path(cache) / f
    try:
        return read_npz(path)
    except NPZ_READ_ERRORS as exc:
        raise ValueError(f"{path}: damaged surface maps ({exc}); delete it and rerun "
                         "the study to make it again") from None


def _maps_two(cache, f, path, grit):
    z = _read_maps(cache, f)
    a, b, h = z["protrusion_standard"], z["protrusion_alternative"], float(z["spacing"])
    fig, axes = subplots(1, 2, figsize=(8.0, 3.8), dpi=100)
    for ax, (title, m) in zip(axes, (("(a) protrusion height (0.1 mm)", a),
                                     ("(b) alternative protrusion height", b))):
        ext = (0, m.shape[1] * h / MM, 0, m.shape[0] * h / MM)
        im = ax.imshow(np.ma.masked_invalid(m / MM), origin="lower", extent=ext, cmap="magma",
                       interpolation="nearest")
        fig.colorbar(im, ax=ax, label="mm", shrink=0.8)
        ax.set_title(f"grit {grit}: {title}", fontsize=9)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    return True


def _fig44(t, c, cache, path):
    d = _at_max(t)
    d = d[d.dressing == primary_dressing(t)]
    if d.empty:
        return False
    measures = [("mean_bonding_strength_n", "bonding strength"),
                ("static_grain_count_per_cm2", "grain count"),
                ("mean_protrusion_mm", "protrusion"),
                ("total_pore_volume_mm3_per_mm2", "pore volume")]
    m = d.groupby("grit")[[k for k, _ in measures]].mean()
    pct = 100.0 * m / m.max()
    ang = np.linspace(0, 2 * np.pi, len(measures), endpoint=False)
    fig = Figure(figsize=(5.4, 5.0), dpi=110)
    ax = fig.add_subplot(projection="polar")
    for grit, row in pct.iterrows():
        vals = np.r_[row.values, row.values[:1]]
        ax.plot(np.r_[ang, ang[:1]], vals, lw=1.2, label=f"grit {grit}")
    ax.set_xticks(ang)
    ax.set_xticklabels([n for _, n in measures], fontsize=8)
    ax.tick_params(axis="x", pad=12)
    ax.set_rlabel_position(45)
    ax.set_ylim(0, 100)
    ax.legend(fontsize=7, loc="upper right", bbox_to_anchor=(1.3, 1.1))
    _save(fig, path)
    return True


FIGURES = [
    FigureSpec("17", "Compression pressure against compression", _fig17),
    FigureSpec("18", "Mean bonding strength against compression",
               lambda t, c, k, p: _levels(t, "mean_bonding_strength_n", "compression (%)",
                                          "mean bonding strength (N)", p)),
    FigureSpec("19", "Mean bonding strength against % of the maximum feasible compression",
               lambda t, c, k, p: _levels(t, "mean_bonding_strength_n",
                                          "% of maximum feasible compression",
                                          "mean bonding strength (N)", p,
                                          x="level_of_max_percent")),
    FigureSpec("20", "Alternative static grain count against compression",
               lambda t, c, k, p: _levels(t, "static_grain_count_per_cm2", "compression (%)",
                                          "alt. static grain count (1/cm²)", p)),
    FigureSpec("21", "Alternative static grain count against % of max. bonding strength",
               lambda t, c, k, p: _levels(t, "static_grain_count_per_cm2",
                                          "% of max. feasible mean bonding strength",
                                          "alt. static grain count (1/cm²)", p,
                                          of_max_bonding=True)),
    FigureSpec("22", "Alternative mean protrusion height against compression",
               lambda t, c, k, p: _levels(t, "mean_protrusion_mm", "compression (%)",
                                          "alt. mean protrusion height (mm)", p)),
    FigureSpec("23", "Alternative mean protrusion height against % of max. bonding strength",
               lambda t, c, k, p: _levels(t, "mean_protrusion_mm",
                                          "% of max. feasible mean bonding strength",
                                          "alt. mean protrusion height (mm)", p,
                                          of_max_bonding=True)),
    FigureSpec("24", "Alternative mean effective pore volume against compression",
               lambda t, c, k, p: _levels(t, "mean_pore_volume_mm3", "compression (%)",
                                          "alt. mean effective pore volume (mm³)", p)),
    FigureSpec("25", "Total alternative effective pore volume against % of max. bonding",
               lambda t, c, k, p: _levels(t, "total_pore_volume_mm3_per_mm2",
                                          "% of max. feasible mean bonding strength",
                                          "total alt. effective pore volume (mm³/mm²)", p,
                                          of_max_bonding=True)),
    FigureSpec("29", "Static grain count against grit at the maximum compression",
               lambda t, c, k, p: _vs_grit(t, "static_grain_count_per_cm2",
                                           "static grain count (1/cm²)", p,
                                           layers=SURFACE_DEPTHS)),
    FigureSpec("30", "Protrusion height against grit at the maximum compression",
               lambda t, c, k, p: _vs_grit(t, "mean_protrusion_mm", "mean protrusion (mm)", p,
                                           layers=SURFACE_DEPTHS)),
    FigureSpec("31", "Surface bonding strength against the percentual dressing depth",
               lambda t, c, k, p: _sweep(t, "surface_bonding_strength_n",
                                         "surface bonding strength (N)", p)),
    FigureSpec("32", "Alternative static grain count against the percentual dressing depth",
               lambda t, c, k, p: _sweep(t, "static_grain_count_per_cm2",
                                         "alt. static grain count (1/cm²)", p)),
    FigureSpec("33", "Alternative static grain count against grit, 0.1 mm dressing",
               lambda t, c, k, p: _vs_grit(t, "static_grain_count_per_cm2",
                                           "alt. static grain count (1/cm²)", p,
                                           dressing=FIXED_DRESSING)),
    FigureSpec("34", "Alternative protrusion height against the percentual dressing depth",
               lambda t, c, k, p: _sweep(t, "mean_protrusion_mm",
                                         "alt. mean protrusion (mm)", p)),
    FigureSpec("35", "Alternative protrusion height against grit, 0.1 mm dressing",
               lambda t, c, k, p: _vs_grit(t, "mean_protrusion_mm", "alt. mean protrusion (mm)",
                                           p, dressing=FIXED_DRESSING)),
    FigureSpec("36", "Alternative pore volume against the percentual dressing depth",
               lambda t, c, k, p: _sweep(t, "mean_pore_volume_mm3",
                                         "alt. mean effective pore volume (mm³)", p)),
    FigureSpec("37", "Alternative pore volume against grit, 0.1 mm dressing",
               lambda t, c, k, p: _vs_grit(t, "mean_pore_volume_mm3",
                                           "alt. mean effective pore volume (mm³)", p,
                                           dressing=FIXED_DRESSING)),
    FigureSpec("38", "Grit 20 alternative protrusion at 0, 50, 100 % of max. compression",
               lambda t, c, k, p: _level_maps(t, k, p, 20, "protrusion_alternative",
                                              "alt. protrusion (mm)", "magma")),
    FigureSpec("39", "Grit 80 alternative protrusion at 0, 50, 100 % of max. compression",
               lambda t, c, k, p: _level_maps(t, k, p, 80, "protrusion_alternative",
                                              "alt. protrusion (mm)", "magma")),
    FigureSpec("40", "Grit 20 bonding force at 0, 50, 100 % of max. compression",
               lambda t, c, k, p: _level_maps(t, k, p, 20, "bonding_force", "bonding force (N)",
                                              "cividis")),
    FigureSpec("41", "Grit 80 bonding force at 0, 50, 100 % of max. compression",
               lambda t, c, k, p: _level_maps(t, k, p, 80, "bonding_force", "bonding force (N)",
                                              "cividis")),
    FigureSpec("42", "Grit 20 surface at 10, 30, 60 % dressing", _fig42),
    FigureSpec("43", "Grit 20 protrusion: standard against alternative", _fig43),
    FigureSpec("44", "Radar chart at the maximum compression, % of the largest value", _fig44),
]
"""The paper's study figures, in order."""


def draw_all(table: pd.DataFrame, curves: pd.DataFrame, cache: str | os.PathLike,
             out: str | os.PathLike) -> tuple[list[tuple[FigureSpec, Path]], list[FigureSpec]]:
    """Draw every figure into ``out``: (drawn (spec, file), skipped specs)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if "maps_file" not in table:
        table = table.assign(maps_file=None)
    drawn, skipped = [], []
    for f in FIGURES:
        path = out / f"figure{f.number}.png"
        if f.draw(table, curves, cache, path):
            drawn.append((f, path))
        else:
            skipped.append(f)
    return drawn, skipped
