"""What ``virtualwheel compare A B`` writes: compare.csv and compare.json (the
table: every measure of both, the difference B - A and the relative difference)
and compare.png (the curves), and the table as text for the terminal."""

from __future__ import annotations

import os
from pathlib import Path

from .. import __version__
from ..measuring.compare import ComparedSurface, ComparisonRow
from ..io.tables import write_csv, write_json
from ..report.compare_figure import plot_comparison

__all__ = ["write_comparison", "comparison_text"]


def _cell(v: float | None, digits: int = 4) -> str:
    return "-" if v is None else f"{v:.{digits}g}"


def comparison_text(rows: list[ComparisonRow], a: ComparedSurface, b: ComparedSurface) -> str:
    """The table as Markdown: measure, unit, A, B, B - A, (B - A)/A."""
    lines = [f"A: {a.label} ({a.kind}); B: {b.label} ({b.kind})", "",
             "| measure | unit | A | B | B - A | (B - A)/A |", "|---|---|---:|---:|---:|---:|"]
    for r in rows:
        rel = "-" if r.relative_percent is None else f"{r.relative_percent:+.1f} %"
        lines.append(f"| {r.measure} | {r.unit} | {_cell(r.a)} | {_cell(r.b)} | "
                     f"{_cell(r.difference, 3)} | {rel} |")
    return "\n".join(lines)


def write_comparison(rows: list[ComparisonRow], a: ComparedSurface, b: ComparedSurface,
                     out: str | os.PathLike) -> None:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    nan = float("nan")

    def col(f):
        return [nan if (v := f(r)) is None else v for r in rows]

    write_csv(out / "compare.csv", {
        "measure": [r.measure for r in rows], "unit": [r.unit for r in rows],
        "a": col(lambda r: r.a), "b": col(lambda r: r.b),
        "b_minus_a": col(lambda r: r.difference),
        "relative_percent": col(lambda r: r.relative_percent)})
    write_json(out / "compare.json", {
        "virtualwheel_version": __version__,
        "a": {"label": a.label, "kind": a.kind}, "b": {"label": b.label, "kind": b.kind},
        "rows": [{"measure": r.measure, "unit": r.unit, "a": r.a, "b": r.b,
                  "b_minus_a": r.difference, "relative_percent": r.relative_percent}
                 for r in rows]})
    plot_comparison(out / "compare.png", a, b)
