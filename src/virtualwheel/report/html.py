"""A study's report: one self-contained HTML file (figures inlined, no network)."""

from __future__ import annotations

import base64
import html
import json
import os
from collections import Counter
from pathlib import Path

import pandas as pd

from ..io.atomic import atomic_open
from ..io.tables import write_csv
from ..schema import field
from ..study.spec import MAX_LEVEL
from .findings import (STRONG_RANK_CORRELATION, VERDICTS, WEAK_RANK_CORRELATION,
                       check_findings, findings_table, informative)
from .study_figures import draw_all, primary_dressing

__all__ = ["write_report", "summary_table", "study_text"]

SUMMARY_KEYS = ("grit", "compression_percent", "pressure_psi", "mean_bonding_strength_n",
                "static_grain_count_per_cm2", "mean_protrusion_mm", "mean_pore_volume_mm3",
                "total_pore_volume_mm3_per_mm2")
"""The summary table: the alternative measures at the maximum feasible compression, each
headed by its field's name and unit."""


def _heading(key: str) -> str:
    f = field(key)
    return f.name if f.unit in ("1", "") else f"{f.name} ({f.unit})"


def summary_table(table: pd.DataFrame) -> pd.DataFrame:
    """Per grit, means over seeds at 100 % of the maximum, the primary dressing."""
    d = table[(table.level_of_max_percent == MAX_LEVEL)
              & (table.dressing == primary_dressing(table))
              & (table.surface_depth_definition == "alternative")]
    cols = [c for c in SUMMARY_KEYS if c in d]
    return d[cols].groupby("grit", as_index=False).mean().rename(
        columns={k: _heading(k) for k in cols})


def _img(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f'<img alt="{html.escape(path.name)}" src="data:image/png;base64,{data}">'


def _read(path: Path, reader):
    """``reader(path)``; a damaged file is a ValueError that names it."""
    try:
        return reader(path)
    except (OSError, ValueError, TypeError) as exc:  # pyarrow's errors are ValueErrors
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ValueError(f"{path}: damaged or not a study file ({first})") from None


def write_report(study_dir: str | os.PathLike) -> tuple[Path, list[str], list[str]]:
    """Redraw every figure of a finished study and write ``report.html``.

    Returns (report path, figure numbers drawn, figure numbers skipped).
    """
    d = Path(study_dir)
    for name in ("results.parquet", "curves.parquet"):
        if not (d / name).exists():
            raise FileNotFoundError(f"{d}: no {name}: not a finished study folder")
    table = _read(d / "results.parquet", pd.read_parquet)
    curves = _read(d / "curves.parquet", pd.read_parquet)
    drawn, skipped = draw_all(table, curves, d / "cache", d / "figures")
    meta = _read(d / "study.json", lambda p: json.loads(p.read_text(encoding="utf-8"))) \
        if (d / "study.json").exists() else {}
    summary = summary_table(table)
    findings = findings_table(check_findings(table))
    write_csv(d / "findings.csv", {c: findings[c].tolist() for c in findings})
    parts = ["<!DOCTYPE html><html><head><meta charset='utf-8'>",
             "<title>virtualwheel study</title><style>body{font-family:sans-serif;max-width:"
             "1100px;margin:auto} img{max-width:100%} table{border-collapse:collapse}"
             " td,th{border:1px solid #bbb;padding:2px 6px;font-size:13px}"
             " pre{background:#f4f4f4;padding:8px;font-size:12px}</style></head><body>",
             "<h1>virtualwheel study</h1>",
             f"<p>{len(table)} rows: {table.grit.nunique()} grits, {table.seed.nunique()} "
             f"seed(s), {table.level_of_max_percent.nunique()} compression levels, "
             f"{table.dressing.nunique()} dressing depths, standard and alternative surface "
             f"depths. virtualwheel {html.escape(str(meta.get('virtualwheel_version', '')))}."
             "</p>", "<h2>Summary at the maximum feasible compression</h2>",
             summary.to_html(index=False, float_format=lambda v: f"{v:.4g}"),
             "<h2>The paper's findings</h2><p>Each judged by a stated rule "
             "(virtualwheel.report.findings): within-grit trends must hold for every grit "
             "(partly: for half), cross-grit trends need a rank correlation of "
             f"{STRONG_RANK_CORRELATION:g} (partly: {WEAK_RANK_CORRELATION:g}).</p>",
             findings.to_html(index=False),
             "<h2>Figures</h2>"]
    for spec, path in drawn:
        parts.append(f"<h3>Figure {spec.number}: {html.escape(spec.title)}</h3>{_img(path)}")
    if skipped:
        parts.append("<p>Not drawn (the study has no data for them): "
                     + ", ".join(f"Figure {s.number}" for s in skipped) + ".</p>")
    parts.append("<h2>Settings</h2><pre>"
                 + html.escape(json.dumps(meta, indent=1, ensure_ascii=False)) + "</pre>")
    parts.append("</body></html>")
    target = d / "report.html"
    with atomic_open(target, "w", encoding="utf-8") as fh:
        fh.write("\n".join(parts))
    return target, [s.number for s, _ in drawn], [s.number for s in skipped]


def study_text(result, out: str | os.PathLike, report, drawn, seconds: float) -> str:
    """What ``virtualwheel study`` prints at its end: the tables, the figures and the
    paper's findings judged on the table."""
    lines = [f"{len(result.table)} rows in {out}/results.parquet ({result.computed} points "
             f"computed, {result.cached} from the cache); {len(drawn)} figures and "
             f"{report} ({seconds:.0f} s)"]
    if len(result.grinding):
        lines.append(f"{len(result.grinding)} ground workpieces in {out}/grinding.parquet")
    found = check_findings(result.table)
    lines += [f"  {f.verdict:<11} {f.statement}"
              + (" (by construction)" if f.by_construction else "") for f in found]

    def tally(fs) -> str:
        counts = Counter(f.verdict for f in fs)
        return ", ".join(f"{counts[v]} {v}" for v in VERDICTS if counts[v])
    lines.append(f"the paper's findings: {tally(found)}; of the {len(informative(found))} "
                 f"that do not hold by construction: {tally(informative(found))} "
                 f"(evidence in {out}/findings.csv)")
    return "\n".join(lines)

