"""What ``virtualwheel measure FILE`` writes for a measured surface: summary.json
(every measure with its unit, the preparation steps), preparation.md (the same
steps for a reader: the grid, crop, spikes, form removed, holes filled),
grains.csv (the grains found), grains_found.png (the prepared map with every grain
marked: tip, fitted radius, layer), abbott.csv (the Abbott-Firestone curve) and
surface.x3p (the prepared height map, heights above the bond level: what
``virtualwheel compare`` reads)."""

from __future__ import annotations

import os
from pathlib import Path

from .. import __version__
from ..io.tables import write_csv, write_json
from ..states.topography import write_x3p
from ..io.atomic import write_text
from ..measuring.measured_surface import SurfaceMeasures
from ..report.grains_found import plot_grains_found
from ..schema import measured_summary
from ..units import CM, MM, UM

__all__ = ["write_measured_files", "measured_text"]


def write_measured_files(m: SurfaceMeasures, out: str | os.PathLike) -> dict:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    summary = measured_summary(m, __version__)
    write_json(out / "summary.json", summary)
    t = m.tips
    write_csv(out / "grains.csv", {
        "x_mm": t.x / MM, "y_mm": t.y / MM, "tip_above_bond_mm": t.tip / MM,
        "radius_mm": t.radius / MM,
        **{f"in_{name}_layer": lay.in_layer.astype(int) for name, lay in m.layers.items()}})
    mr, z = m.material_ratio
    write_csv(out / "abbott.csv", {"material_ratio_percent": mr, "height_mm": z / MM})
    hm = m.height_map
    write_x3p(out / "surface.x3p", hm.heights, hm.dx, f"virtualwheel {__version__}",
              f"{m.source}, prepared: " + "; ".join(s.name for s in m.steps)
              + ", heights above the bond level", spacing_y=hm.dy)
    plot_grains_found(out / "grains_found.png", m)
    write_text(out / "preparation.md", preparation_report(m))
    return summary


def preparation_report(m: SurfaceMeasures) -> str:
    """What was done to the map before it was measured, as Markdown."""
    hm = m.height_map
    square = hm.dx == hm.dy
    lines = [f"# Preparation of {m.source}", "",
             f"- grid: {hm.shape[1]} x {hm.shape[0]} nodes after the crop, pixel "
             f"{hm.dx / UM:.6g} x {hm.dy / UM:.6g} µm"
             + ("" if square else " (not square: measured on its own grid, not resampled)"),
             f"- measured: {100.0 * m.measured_fraction:.2f} % of the file's points",
             f"- expected grain diameter d = {m.grain_diameter / MM:.4f} mm: "
             f"{m.grain_diameter / hm.dx:.1f} x {m.grain_diameter / hm.dy:.1f} nodes per grain",
             f"- grains found: {m.tips.count}", "",
             "| step | what it did | nodes |", "|---|---|---|"]
    lines += [f"| {s.name} | {s.detail} | {s.nodes_changed} |" for s in m.steps]
    return "\n".join(lines) + "\n"


def measured_text(m: SurfaceMeasures) -> str:
    """The lines ``virtualwheel measure FILE`` prints: the preparation's steps, each
    surface depth's measures, the areal parameters."""
    lines = [f"{st.name}: {st.detail}" for st in m.steps]
    for name, lay in m.layers.items():
        lines.append(f"{name:14s} depth {lay.surface_depth / MM:.4f} mm: "
                     f"{lay.grains_per_area * CM ** 2:.1f} grains/cm², mean protrusion "
                     f"{lay.mean_protrusion / MM:.4f} mm, mean pore volume "
                     f"{lay.mean_pore_volume / MM ** 3:.3e} mm³")
    a = m.areal
    lines.append(f"Sa / Sq / Sz {a.Sa / UM:.2f} / {a.Sq / UM:.2f} / {a.Sz / UM:.1f} um; "
                 f"{m.tips.count} grains found")
    return "\n".join(lines)
