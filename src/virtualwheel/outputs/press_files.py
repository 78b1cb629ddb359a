"""The files of a press run (``virtualwheel press``):

- ``compression.csv``: the press curve, one row per record;
- ``press.json``: settings, results, timings, the snapshot list;
- ``snapshots/<label>.npz``: one snapshot per level (format: :mod:`.snapshot`);
- ``compression.png``: pressure against compression (the paper's Figure 17);
- ``particles.vtp``: the particles at the end of the press, for ParaView;
- ``series.pvd`` with ``frames/*.vtp``: the pour and the press as a time series.
"""

from __future__ import annotations

import dataclasses
import os
import platform
from pathlib import Path

import numpy as np

from .. import __version__
from ..dem.engine import Frame
from ..dem.lammps_engine import world_size
from ..geometry import sphere_volume
from ..states.snapshot import save_snapshot
from ..io.tables import write_csv, write_json
from ..io.vtk import write_pvd, write_vtp
from ..pipeline import PressOutcome
from ..report.figures import plot_compression
from ..units import MM, N_PER_MM2, PSI

__all__ = ["write_press_files", "frame_vtp"]


def frame_vtp(path: str | os.PathLike, frame: Frame) -> None:
    write_vtp(path, frame.positions, {
        "radius": frame.radii, "grain_radius": frame.core_radii,
        "contact_count": frame.contact_counts})


def _settings_dict(obj) -> dict:
    return {k: v for k, v in dataclasses.asdict(obj).items()}


def _stop_contacts(comp) -> dict:
    """press.json's record of which contacts reached grain cores at the stop, and where
    particle pairs alone would have passed the criterion's share."""
    def counts(core):
        return None if core is None else {"particles_in_bed": core.particles,
                                          "particles_over_the_criterion": core.counts()}
    return {
        "criterion": comp.settings.core_criterion,
        "at_stop": counts(comp.stop_contacts),
        "pairs_alone": None if comp.pairs_alone_percent is None else {
            "compression_percent": comp.pairs_alone_percent,
            "pressure_n_mm2": comp.pairs_alone_pressure / N_PER_MM2,
            "pressure_psi": comp.pairs_alone_pressure / PSI,
            **counts(comp.pairs_alone_contacts)},
    }


def write_press_files(outcome: PressOutcome, out: str | os.PathLike) -> dict:
    """Write every file of a press run into ``out``; returns the press.json content."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    comp = outcome.compression
    rec = comp.record
    pack = outcome.packing
    write_csv(out / "compression.csv", {
        "time_s": rec.time,
        "plate_height_mm": rec.plate_height / MM,
        "compression_percent": rec.compression_percent,
        "plate_speed_mm_s": rec.plate_speed / MM,
        "plate_force_n": rec.plate_force,
        "floor_force_n": rec.floor_force,
        "pressure_n_mm2": rec.pressure / N_PER_MM2,
        "pressure_psi": rec.pressure / PSI,
        "inertial_number": rec.inertial_number,
        "core_contact_share_percent": 100.0 * rec.core_share,
        "pair_core_contact_share_percent": 100.0 * rec.pair_core_share,
        "max_overlap_ratio": rec.max_overlap_ratio,
        "kinetic_to_elastic_energy": rec.kinetic_ratio,
    })
    snap_dir = out / "snapshots"
    snaps = []
    grain_volume = float(np.sum(sphere_volume(comp.snapshots[-1].grain_radii)))
    for s in comp.snapshots:
        f = snap_dir / f"{s.label}.npz"
        save_snapshot(f, s, {"marking": outcome.spec.marking, "seed": outcome.job.seed})
        snaps.append({
            "file": str(f.relative_to(out)), "label": s.label,
            "requested_percent": s.requested_percent,
            "requested_of_max_percent": s.requested_of_max_percent,
            "compression_percent": s.compression_percent,
            "pressure_n_mm2": s.pressure / N_PER_MM2, "pressure_psi": s.pressure / PSI,
            "grain_fraction_percent": 100.0 * grain_volume / (s.side ** 2 * s.plate_height),
            "contacts": int(len(s.contacts)),
            "inertial_number": s.inertial_number,
            "kinetic_to_elastic_energy": s.kinetic_ratio,
            "relaxation_steps": s.relaxation_steps,
        })
    marks = [(f"max {comp.max_feasible_percent:.2f} %", comp.max_feasible_percent,
              comp.max_feasible_pressure)] if comp.max_feasible_percent is not None else []
    plot_compression(out / "compression.png",
                     [(f"{outcome.spec.marking}, seed {outcome.job.seed}",
                       rec.compression_percent, rec.pressure)], marks,
                     title=f"{outcome.spec.marking}: {comp.particle_count} particles, "
                           f"L = {comp.side / MM:.2f} mm")
    final = comp.frames[-1] if comp.frames else None
    if final is not None:
        frame_vtp(out / "particles.vtp", final)
    entries = []
    frame_dir = out / "frames"
    t_pour_end = pack.pour_time
    for k, fr in enumerate(pack.frames):
        f = frame_dir / f"pour_{k:03d}.vtp"
        frame_vtp(f, fr)
        entries.append((fr.time, f.relative_to(out)))
    for k, fr in enumerate(comp.frames):
        f = frame_dir / f"press_{k:03d}.vtp"
        frame_vtp(f, fr)
        entries.append((t_pour_end + fr.time, f.relative_to(out)))
    write_pvd(out / "series.pvd", entries)
    loaded = rec.pressure > 0.01 * max(float(rec.pressure.max()), 1e-300)
    spec = outcome.spec
    summary = {
        "virtualwheel_version": __version__,
        "python": platform.python_version(),
        "marking": spec.marking,
        "spec": {"abrasive": spec.abrasive.name, "abrasive_code": spec.abrasive_code,
                 "grit": spec.grit, "grade": spec.grade, "structure": spec.structure,
                 "bond": spec.bond.name, "prefix": spec.prefix, "suffix": spec.suffix,
                 "target_grain_fraction_percent": None if spec.target_grain_fraction is None
                 else 100.0 * spec.target_grain_fraction},
        "seed": outcome.job.seed,
        "threads": outcome.job.threads,
        "engine": outcome.job.engine,
        "mpi_ranks": world_size(),
        "settings": {
            "recipe": _settings_dict(outcome.job.recipe),
            "packing": _settings_dict(outcome.job.packing),
            "compression": _settings_dict(outcome.job.compression),
            "mould": _settings_dict(outcome.job.mould),
        },
        "mix": {
            "grain_d_mean_mm": outcome.mix.grains.d_mean / MM,
            "grain_sigma_mm": outcome.mix.grains.sigma / MM,
            "grain_d_min_mm": outcome.mix.grains.d_min / MM,
            "grain_d_max_mm": outcome.mix.grains.d_max / MM,
            "grain_size_source": outcome.mix.grains.source,
            "particle_d_mean_mm": outcome.mix.mean_particle_diameter / MM,
            "particle_density_kg_m3": outcome.mix.particle_density,
            "bond_youngs_modulus_pa": outcome.mix.bond.youngs_modulus,
            "wall_youngs_modulus_pa": outcome.mix.wall.youngs_modulus,
            "wall_poisson_ratio": outcome.mix.wall.poisson_ratio,
            "particle_share_of_wall_approach": outcome.mix.law.particle_share_against_wall,
        },
        "results": {
            "particle_count": comp.particle_count,
            "inserted": pack.inserted,
            "removed_above_fill_height": pack.removed,
            "mould_side_mm": pack.side / MM,
            "bed_height_h0_mm": comp.h0 / MM,
            "poured_packing_fraction": pack.packing_fraction,
            "pour_time_s": pack.pour_time,
            "pour_steps": pack.pour_steps,
            "drain_steps": pack.drain_steps,
            "stop_reason": comp.stop_reason,
            "max_feasible_compression_percent": comp.max_feasible_percent,
            "pressure_at_max_n_mm2": None if comp.max_feasible_pressure is None
            else comp.max_feasible_pressure / N_PER_MM2,
            "pressure_at_max_psi": None if comp.max_feasible_pressure is None
            else comp.max_feasible_pressure / PSI,
            "final_compression_percent": float(rec.compression_percent[-1]),
            "final_pressure_n_mm2": float(rec.pressure[-1] / N_PER_MM2),
            "inertial_number_max_under_load": float(rec.inertial_number[loaded].max())
            if np.any(loaded) else None,
            "time_step_s": comp.time_step,
            "press_steps": comp.steps,
            "what_stopped_the_press": _stop_contacts(comp),
        },
        "snapshots": snaps,
        "wall_seconds": {**outcome.wall_seconds, **{f"pack_{k}": v for k, v in
                                                    pack.wall_seconds.items()}},
    }
    write_json(out / "press.json", summary)
    return summary
