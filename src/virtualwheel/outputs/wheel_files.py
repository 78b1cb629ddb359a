"""The files of a measured wheel sample (``virtualwheel run`` and ``measure``):

- ``summary.json``: every setting (with its unit) and every measure (unit in the key),
  the measures under ``standard`` and ``alternative``;
- ``grains.csv``: one row per grain in either surface layer;
- ``particles.vtp``: every particle with its dressing state, bonding force,
  protrusion and surface-layer flag; ``necks.vtp``: the necks as lines with their radius;
- ``surface.vti`` (ParaView) of the height map; ``surface.x3p`` (ISO 25178-72) of the
  region the areal parameters are computed on (the map less the band along the mould
  walls: metrology software reading it gets the summary's Sa ... Sku, and Sdq, Sdr as
  its ``Sdq_forward``, ``Sdr_triangles``), ``surface-whole.x3p`` of the whole map;
- ``surface_height.png``, ``surface_protrusion.png``, ``surface_bonding.png``: contour
  maps like the paper's Figures 38-43;
- ``grain_count_vs_depth.csv``: the cumulative grain count against depth;
- ``dressed.npz``: the dressed state itself, for ``virtualwheel grind`` and the other
  stage commands.

VTK files are in SI units (m, N); tables and the summary in the paper's units.
"""

from __future__ import annotations

import math
import os
import platform
from pathlib import Path

import numpy as np

from .. import __version__
from ..config import RunConfig, settings_table
from ..dressing import ParticleState
from ..measuring.wheel import SURFACE_DEPTHS, WheelMeasures
from ..io.tables import write_csv, write_json
from ..states.stages import save_dressed
from ..states.topography import write_x3p
from ..io.vtk import write_vti, write_vtp
from ..measuring.layers import LayerMeasures
from ..pipeline import WheelOutcome
from ..report.contours import plot_surface_map
from ..schema import press_record, wheel_summary
from ..units import CM, MM

__all__ = ["write_wheel_files", "write_run_files", "print_table", "PRESS_FOLDER"]

HEIGHT_MAP_LOW_PERCENTILE = 2.0
"""The height map's colour scale starts at this percentile (deep holes go below it)."""


def _per_particle_layer(m: WheelMeasures, lay: LayerMeasures, values: np.ndarray, n: int):
    out = np.full(n, np.nan)
    out[m.tip_particles[lay.in_layer]] = values
    return out


PRESS_FOLDER = "press"
"""The folder of a run's press files inside its output folder."""


def write_wheel_files(o: WheelOutcome, cfg: RunConfig, out: str | os.PathLike,
                      extra: dict | None = None) -> dict:
    """Write every file of a measured sample into ``out``; returns the summary."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    m, d, f, snap = o.measures, o.dressed, o.fired, o.snapshot
    n = snap.count
    marking = cfg.sample.marking
    prot_alt = _per_particle_layer(m, m.alternative, m.alternative.protrusion, n)
    surface = np.isfinite(prot_alt)
    write_vtp(out / "particles.vtp", snap.positions, {
        "radius": f.radii, "grain_radius": snap.grain_radii, "state": d.state.astype(np.int32),
        "bonding_force": d.bonding_force, "fired_bonding_force": f.bonding_force,
        "protrusion": np.nan_to_num(prot_alt, nan=0.0), "surface_layer": surface,
        "neck_count": f.neck_counts()})
    write_vtp(out / "necks.vtp", snap.positions, None, f.necks,
              {"neck_radius": f.neck_radii, "initial_neck_radius": f.initial_neck_radii})
    hm = m.height_map
    owner = hm.owner
    has = owner >= 0
    z_b = m.alternative.bond_level
    above = hm.heights - z_b
    prot_map = np.where(has & surface[np.maximum(owner, 0)] & (above > 0), above, np.nan)
    bond_map = np.where(has, d.bonding_force[np.maximum(owner, 0)], np.nan)
    write_vti(out / "surface.vti", (hm.x[0], hm.y[0], 0.0), hm.spacing, hm.shape,
              {"height": np.nan_to_num(hm.heights, nan=np.nanmin(hm.heights)),
               "protrusion": np.nan_to_num(prot_map, nan=0.0),
               "bonding_force": np.nan_to_num(bond_map, nan=0.0),
               "particle": owner.astype(np.int64)})
    what = f"{marking}, seed {cfg.sample.seed}, {snap.label}, dressing {d.settings.describe()}"
    i0, i1, j0, j1 = m.evaluated_region
    write_x3p(out / "surface.x3p", m.evaluated_heights, hm.spacing, f"virtualwheel {__version__}",
              f"{what}; the evaluated region, x {i0 * hm.dx / MM:.4f}-{i1 * hm.dx / MM:.4f} mm, "
              f"y {j0 * hm.dy / MM:.4f}-{j1 * hm.dy / MM:.4f} mm of the sample (the band "
              "along the mould walls left out, as for the summary's areal parameters)",
              software_probe=True)
    write_x3p(out / "surface-whole.x3p", hm.heights, hm.spacing, f"virtualwheel {__version__}",
              f"{what}; the whole sample", software_probe=True)
    comp = f"{snap.compression_percent:.2f} %" if math.isfinite(snap.compression_percent) \
        else "unknown"
    title = (f"{marking}, {comp} compression, dressing "
             f"{d.settings.describe()}")
    plot_surface_map(out / "surface_height.png", hm, (hm.heights - m.standard.surface_height) / MM,
                     "height below the top (mm)", f"{title}: height",
                     low_percentile=HEIGHT_MAP_LOW_PERCENTILE)
    plot_surface_map(out / "surface_protrusion.png", hm, prot_map / MM,
                     "alternative protrusion height (mm)", f"{title}: protrusion", cmap="magma")
    plot_surface_map(out / "surface_bonding.png", hm, bond_map, "bonding force (N)",
                     f"{title}: bonding force", cmap="cividis")
    rows = np.flatnonzero(np.logical_or.reduce([lay.in_layer for lay in m.layers.values()]))
    p = m.tip_particles[rows]
    layers = m.layers.items()
    per_layer = {
        **{f"in_{k}_layer": lay.in_layer[rows].astype(int) for k, lay in layers},
        **{f"protrusion_{k}_mm": _per_particle_layer(m, lay, lay.protrusion, n)[p] / MM
           for k, lay in layers},
        **{f"pore_volume_{k}_mm3": _per_particle_layer(m, lay, lay.pore_volume, n)[p] / MM ** 3
           for k, lay in layers}}
    names = np.array([s.name.lower() for s in ParticleState])
    write_csv(out / "grains.csv", {
        "particle": p, "id": snap.ids[p],
        "x_mm": snap.positions[p, 0] / MM, "y_mm": snap.positions[p, 1] / MM,
        "z_mm": snap.positions[p, 2] / MM, "radius_mm": f.radii[p] / MM,
        "grain_radius_mm": snap.grain_radii[p] / MM, "tip_mm": m.tips.tip[rows] / MM,
        "state": names[d.state[p]], "bonding_force_n": d.bonding_force[p], **per_layer,
    })
    write_csv(out / "grain_count_vs_depth.csv", {
        "depth_mm": m.depth_curve[0] / MM, "grains_per_cm2": m.depth_curve[1] * CM ** 2})
    summary = {
        "virtualwheel_version": __version__,
        "python": platform.python_version(),
        "marking": marking,
        "seed": cfg.sample.seed,
        "threads": cfg.run.threads,
        "settings": settings_table(cfg),
        **wheel_summary(o.snapshot, o.fired, o.dressed, o.measures),
        **({} if o.press is None else {"press": {**press_record(o.press),
                                                 "files": f"{PRESS_FOLDER}/"}}),
        **(extra or {}),
        "wall_seconds": o.wall_seconds,
    }
    save_dressed(out / "dressed.npz", d, {"marking": marking, "seed": cfg.sample.seed})
    write_json(out / "summary.json", summary)
    return summary


def write_run_files(o: WheelOutcome, cfg: RunConfig, out: str | os.PathLike) -> dict:
    """Write every file of ``virtualwheel run``: the press's into ``out/press/`` (when
    the run made its bed), the sample's into ``out``; returns the summary."""
    from .press_files import write_press_files

    if o.press is not None:
        write_press_files(o.press, Path(out) / PRESS_FOLDER)
    return write_wheel_files(o, cfg, out)


def print_table(summary: dict) -> str:
    """The short table of the measures that ``virtualwheel run`` prints."""
    b = summary["body"]
    rows = (("surface depth (mm)", "surface_depth_mm", "{:.4f}"),
            ("static grain count (1/cm²)", "static_grain_count_per_cm2", "{:.1f}"),
            ("mean protrusion (mm)", "mean_protrusion_mm", "{:.4f}"),
            ("mean protrusion / d_mean", "mean_protrusion_of_d_mean", "{:.3f}"),
            ("mean pore volume (mm³)", "mean_pore_volume_mm3", "{:.3e}"),
            ("total pore volume (mm³/mm²)", "total_pore_volume_mm3_per_mm2", "{:.4f}"),
            ("surface bonding strength (N)", "surface_bonding_strength_n", "{:.2f}"))

    def fmt(spec, v):
        return "-" if v is None else spec.format(v)
    lines = [f"{'measure':<30}" + "".join(f" {name:>14}" for name in SURFACE_DEPTHS)]
    lines += [f"{label:<30}" + "".join(f" {fmt(spec, summary[name][key]):>14}"
                                       for name in SURFACE_DEPTHS)
              for label, key, spec in rows]
    c, dr = summary["compression"], summary["dressing"]
    lines.append(f"{'body bonding strength (N)':<30} "
                 f"{summary['firing']['mean_bonding_strength_n']:>12.2f}")
    lines.append(f"{'grain / bond / pore (%)':<30} {b['grain_fraction_percent']:>6.1f} / "
                 f"{b['bond_fraction_percent']:.1f} / {b['pore_fraction_percent']:.1f} "
                 f"(structure {b['structure_number']:.1f})")
    known = c["compression_percent"] is not None and math.isfinite(c["compression_percent"])
    lines.append(f"{'compression, pressure':<30} " + (
        f"{c['compression_percent']:.2f} % at {c['pressure_psi']:.0f} PSI" if known
        else "not known (a bed from a file)"))
    lines.append(f"{'dressing':<30} {dr['dressing_depth_mm']:.4f} mm, F_t "
                 f"{dr['dresser_force_n']:.2f} N: {dr['particles_cut']} cut, "
                 f"{dr['particles_pulled_out']} pulled out, {dr['particles_removed']} removed, "
                 f"{dr['particles_loose']} loose")
    if dr.get("thread_height_um"):
        lines.append(f"{'diamond thread':<30} {dr['thread_height_um']:.2f} um high, overlap "
                     f"ratio {dr['dresser_overlap_ratio']:.2f}")
    ar = summary["areal"]
    lines.append(f"{'Sa / Sq / Sz (um)':<30} {ar['Sa_um']:.1f} / {ar['Sq_um']:.1f} / "
                 f"{ar['Sz_um']:.1f}, Ssk {ar['Ssk']:.2f}, Sku {ar['Sku']:.1f}")
    return "\n".join(lines)
