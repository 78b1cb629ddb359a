"""What ``virtualwheel measure FILE`` writes for a measured surface: summary.json
(every measure with its unit, the preparation steps), grains.csv (the grains
found), abbott.csv (the Abbott-Firestone curve) and surface.x3p (the prepared
height map, heights above the bond level: what ``virtualwheel compare`` reads)."""

from __future__ import annotations

import os
from pathlib import Path

from .. import __version__
from ..measured import SurfaceMeasures
from ..units import CM, MM
from .tables import write_csv, write_json
from .topography import write_x3p
from .wheel_files import areal_summary, layer_summary

__all__ = ["write_measured_files", "measured_summary"]


def measured_summary(m: SurfaceMeasures) -> dict:
    hm = m.height_map
    return {
        "virtualwheel_version": __version__,
        "source": m.source,
        "grain_diameter_mm": m.grain_diameter / MM,
        "measured_fraction_percent": 100.0 * m.measured_fraction,
        "preparation": [{"step": s.name, "detail": s.detail, "nodes": s.nodes_changed}
                        for s in m.steps],
        "grains_found": m.tips.count,
        "height_map": {"spacing_mm": hm.spacing / MM, "nodes_x": hm.shape[1],
                       "nodes_y": hm.shape[0], "area_mm2": hm.area / MM ** 2},
        **{name: layer_summary(lay, m.grain_diameter, None) for name, lay in m.layers.items()},
        "areal": areal_summary(m.areal),
        "grain_count_against_depth": {"depth_mm": m.depth_curve[0] / MM,
                                      "grains_per_cm2": m.depth_curve[1] * CM ** 2},
    }


def write_measured_files(m: SurfaceMeasures, out: str | os.PathLike) -> dict:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    summary = measured_summary(m)
    write_json(out / "summary.json", summary)
    t = m.tips
    write_csv(out / "grains.csv", {
        "x_mm": t.x / MM, "y_mm": t.y / MM, "tip_above_bond_mm": t.tip / MM,
        "radius_mm": t.radius / MM,
        **{f"in_{name}_layer": lay.in_layer.astype(int) for name, lay in m.layers.items()}})
    mr, z = m.material_ratio
    write_csv(out / "abbott.csv", {"material_ratio_percent": mr, "height_mm": z / MM})
    hm = m.height_map
    write_x3p(out / "surface.x3p", hm.heights, hm.spacing, f"virtualwheel {__version__}",
              f"{m.source}, prepared: " + "; ".join(s.name for s in m.steps)
              + ", heights above the bond level")
    return summary
