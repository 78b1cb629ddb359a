"""What ``virtualwheel grind`` writes: summary.json (every setting with its unit and
every result of the results schema's ``grinding`` section), workpiece.x3p (the
ground surface's steady region, ISO 25178-72), grinding.png (the surface, a profile
with its mean line, the chips), grains.csv (each grain that cut: where it is on the
wheel, how deep its tip lies, its passes and chips) and chips.csv (every cutting
pass in time order). Tables and the summary in µm and mm; the x3p in m."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .. import __version__
from ..grinding.stage import GrindingResult
from ..io.tables import write_csv, write_json
from ..report.grinding_figure import plot_grinding
from ..schema import grinding_record
from ..states.topography import write_x3p
from ..units import MM, UM

__all__ = ["write_grind_files", "grind_text"]


def _per_grain(g: GrindingResult) -> dict[str, np.ndarray]:
    s, w = g.surface, g.wheel
    grains = np.unique(s.pass_grain)
    cuts = np.bincount(s.pass_grain, minlength=w.count)[grains]
    mean = np.bincount(s.pass_grain, weights=s.chip_thickness, minlength=w.count)[grains] / cuts
    peak = np.zeros(w.count)
    np.maximum.at(peak, s.pass_grain, s.chip_thickness)
    return {"grain": grains, "copy": w.copy[grains], "angle_rad": w.angle[grains],
            "y_mm": w.y[grains] / MM,
            "tip_depth_um": (0.5 * w.diameter - w.tip_radius[grains]) / UM,
            "radius_mm": w.radius[grains] / MM, "flat_radius_mm": w.flat[grains] / MM,
            "grain_passes": cuts, "grain_mean_chip_um": mean / UM,
            "grain_max_chip_um": peak[grains] / UM}


def write_grind_files(g: GrindingResult, settings: dict, source: str,
                      out: str | os.PathLike) -> dict:
    """Write every file of a ground workpiece into ``out``; returns the summary."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    s = g.settings
    i0, i1 = g.evaluated
    summary = {"virtualwheel_version": __version__, "source": source, "settings": settings,
               "grinding": grinding_record(g),
               "evaluated_region_mm": {"x_from": i0 * s.grid_spacing / MM,
                                       "x_to": i1 * s.grid_spacing / MM,
                                       "y_from": 0.0, "y_to": s.shape[0] * s.grid_spacing / MM},
               "wheel": {"diameter_mm": g.wheel.diameter / MM, "copies": g.wheel.copies,
                         "distinct_copies": g.wheel.distinct,
                         "stretch_along_the_circumference": g.wheel.stretch}}
    write_json(out / "summary.json", summary)
    write_x3p(out / "workpiece.x3p", g.surface.heights[:, i0:i1], s.grid_spacing,
              f"virtualwheel {__version__}", f"ground with {source}: v_s {s.wheel_speed:g} "
              f"m/s, v_w {s.work_speed * 60:g} m/min, a_e {s.depth_of_cut / UM:g} um, "
              f"{s.mode}-cut", software_probe=True)
    kind = ("" if s.workpiece_diameter is None
            else f"cylindrical, d_w {s.workpiece_diameter / MM:g} mm, ")
    plot_grinding(out / "grinding.png", g, f"{source}: {kind}d_s {s.wheel_diameter / MM:g} "
                  f"mm, v_s {s.wheel_speed:g} m/s, v_w {s.work_speed * 60:g} m/min, "
                  f"a_e {s.depth_of_cut / UM:g} µm, {s.mode}-cut")
    write_csv(out / "grains.csv", _per_grain(g))
    c = g.surface
    write_csv(out / "chips.csv", {"pass_time_s": c.pass_time, "grain": c.pass_grain,
                                  "chip_thickness_um": c.chip_thickness / UM,
                                  "chip_volume_um3": c.chip_volume / UM ** 3})
    return summary


def grind_text(g: GrindingResult) -> str:
    """The line ``virtualwheel grind`` prints."""
    r = g.roughness
    return (f"Ra {r.Ra / UM:.3f} µm, Rz {r.Rz / UM:.2f} µm across (cut-off "
            f"{r.cutoff / MM:g} mm, {r.profiles} profiles); Sa {g.areal.Sa / UM:.3f} "
            f"µm; {g.surface.active_grains} grains cut in {len(g.surface.chip_thickness)} "
            f"passes, {g.kinematic_edges_per_area * MM ** 2:.2f} kinematic edges/mm²; chips "
            f"mean {g.mean_chip_thickness / UM:.3f} µm, max {g.max_chip_thickness / UM:.3f} "
            f"µm; h_eq {g.equivalent_chip_thickness / UM:.4f} µm")
