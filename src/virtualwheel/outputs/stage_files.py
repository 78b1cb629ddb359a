"""What ``virtualwheel fire`` and ``dress`` write beside their state files:

- ``fire``: ``fired.npz`` (the fired state, :mod:`..states.stages`), ``necks.vtp`` (the
  necks as lines between particle centres, with their radii, for ParaView) and
  ``fire.json`` (the firing's results by the results schema);
- ``dress``: ``dressed.npz`` and ``dress.json`` (the dressing's results).
"""

from __future__ import annotations

import os
from pathlib import Path

from ..dressing import DressedBody
from ..firing import FiredBody
from ..io.tables import write_json
from ..io.vtk import write_vtp
from ..schema import dressing_record, firing_record
from ..states.stages import save_dressed, save_fired

__all__ = ["write_fired_files", "write_dressed_files", "fired_text", "dressed_text"]


def write_fired_files(fired: FiredBody, source: str, out: str | os.PathLike) -> dict:
    """Write fired.npz, necks.vtp and fire.json into ``out``; returns fire.json's content."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    save_fired(out / "fired.npz", fired, {"source": source})
    snap = fired.snapshot
    write_vtp(out / "necks.vtp", snap.positions, None, fired.necks,
              {"neck_radius": fired.neck_radii, "initial_neck_radius": fired.initial_neck_radii})
    info = {"source": source, "particles": fired.count, **firing_record(fired)}
    write_json(out / "fire.json", info)
    return info


def fired_text(info: dict, out: str) -> str:
    """The line ``fire`` prints."""
    return (f"fired {info['particles']} particles, {info['necks']} necks grown x"
            f"{info['neck_growth_factor']:.4f}; mean bonding strength "
            f"{info['mean_bonding_strength_n']:.2f} N; mass balance "
            f"{info['mass_balance_residual']:.1e}; {out}/fired.npz")


def write_dressed_files(dressed: DressedBody, source: str, out: str | os.PathLike) -> dict:
    """Write dressed.npz and dress.json into ``out``; returns dress.json's content."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    save_dressed(out / "dressed.npz", dressed, {"source": source})
    info = {"source": source, **dressing_record(dressed)}
    write_json(out / "dress.json", info)
    return info


def dressed_text(info: dict, out: str) -> str:
    """The line ``dress`` prints."""
    return (f"dressed {info['dressing_depth_mm']:.4f} mm (F_t {info['dresser_force_n']:.2f} "
            f"N): {info['particles_cut']} cut, {info['particles_pulled_out']} pulled out, "
            f"{info['particles_removed']} removed, {info['particles_loose']} loose; "
            f"{out}/dressed.npz")
