"""What ``virtualwheel measure FILE`` writes for a measured surface: summary.json
(every measure with its unit, the preparation steps), grains.csv (the grains
found), abbott.csv (the Abbott-Firestone curve) and surface.x3p (the prepared
height map, heights above the bond level: what ``virtualwheel compare`` reads)."""

from __future__ import annotations

import os
from pathlib import Path

from .. import __version__
from ..io.tables import write_csv, write_json
from ..states.topography import write_x3p
from ..measured import SurfaceMeasures
from ..schema import measured_summary
from ..units import MM

__all__ = ["write_measured_files"]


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
    return summary
