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

from .. import __version__
from ..dem.engine import Frame
from ..dem.lammps_engine import world_size
from ..states.snapshot import save_snapshot
from ..io.tables import write_csv, write_json
from ..io.vtk import write_pvd, write_vtp
from ..pipeline import PressOutcome
from ..report.figures import plot_compression
from ..schema import compression_record, mix_record, curve_columns, press_record, reading_records
from ..units import MM, N_PER_MM2, PSI

__all__ = ["write_press_files", "frame_vtp", "press_text"]


def frame_vtp(path: str | os.PathLike, frame: Frame) -> None:
    write_vtp(path, frame.positions, {
        "radius": frame.radii, "grain_radius": frame.core_radii,
        "contact_count": frame.contact_counts})


def _settings_dict(obj) -> dict:
    return {k: v for k, v in dataclasses.asdict(obj).items()}


def _stop_contacts(comp) -> dict:
    """press.json's record of which contacts reached grain cores at the stop, and at
    the record where particle pairs alone passed the criterion's share."""
    def counts(core):
        return None if core is None else {"particles_in_bed": core.particles,
                                          "particles_over_the_criterion": core.counts()}
    return {
        "criterion": comp.settings.core_criterion,
        "at_stop": counts(comp.stop_contacts),
        "pairs_alone": counts(comp.pairs_alone_contacts),
    }


def write_press_files(outcome: PressOutcome, out: str | os.PathLike) -> dict:
    """Write every file of a press run into ``out``; returns the press.json content."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    comp = outcome.compression
    rec = comp.record
    pack = outcome.packing
    write_csv(out / "compression.csv", curve_columns(rec))
    snap_dir = out / "snapshots"
    snaps = []
    for s in comp.snapshots:
        f = snap_dir / f"{s.label}.npz"
        save_snapshot(f, s, {"marking": outcome.spec.marking, "seed": outcome.job.seed})
        snaps.append({"file": str(f.relative_to(out)), **compression_record(s)})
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
        "mix": mix_record(outcome.mix),
        "results": {**press_record(outcome),
                    "what_stopped_the_press": _stop_contacts(comp),
                    "reading_stops": reading_records(comp.reading_stops)},
        "snapshots": snaps,
        "wall_seconds": {**outcome.wall_seconds, **{f"pack_{k}": v for k, v in
                                                    pack.wall_seconds.items()}},
    }
    write_json(out / "press.json", summary)
    return summary


def press_text(outcome: PressOutcome) -> str:
    """The lines ``virtualwheel press`` prints at its end."""
    c, pack = outcome.compression, outcome.packing
    lines = [f"{outcome.spec.marking}: {c.particle_count} particles in a {c.side / MM:.3f} mm "
             f"mould, poured packing fraction {pack.packing_fraction:.3f}"]
    if c.max_feasible_percent is not None:
        p = c.max_feasible_pressure
        lines.append(f"maximum feasible compression {c.max_feasible_percent:.2f} % at "
                     f"{p / N_PER_MM2:.2f} N/mm² = {p / PSI:.0f} PSI")
    else:
        lines.append(f"stopped at {c.record.compression_percent[-1]:.2f} % ({c.stop_reason})")
    return "\n".join(lines)
