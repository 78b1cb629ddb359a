"""A pressed bed between a LAMMPS or LIGGGHTS particle frame (:mod:`.lammps_files`)
and a :class:`~virtualwheel.compression.Snapshot`: beds pressed elsewhere come in for
firing, dressing and measuring, and ours go out as dumps and data files."""

from __future__ import annotations

import math

import numpy as np

from .snapshot import Snapshot, make_snapshot
from ..io.lammps_files import LENGTH_UNITS, SQUARE_TOLERANCE, LammpsFileError, ParticleFrame

__all__ = ["frame_to_snapshot", "snapshot_to_frame"]


def frame_to_snapshot(frame: ParticleFrame, shell_factor: float, length_unit: str = "m",
                      label: str = "imported") -> Snapshot:
    """A snapshot of a dumped or saved bed, for firing, dressing and measuring.

    The box is taken as the mould: its x and y extents (equal: the mould is square)
    are the side, its lower bounds the walls and the floor (moved to 0). Grain radii
    come from a ``grain_radius`` column where the file has one (ours), else from the
    particle radii and the recipe's shell factor R_p / R_g (Equation 1). Compression,
    pressure and plate height are unknown (NaN: the measures take the top of the
    dressed bed instead of the plate); the contacts are found from the geometry.
    """
    if length_unit not in LENGTH_UNITS:
        raise ValueError(f"length unit {length_unit!r}: expected one of "
                         f"{', '.join(LENGTH_UNITS)}")
    if not (math.isfinite(shell_factor) and shell_factor >= 1.0):
        raise ValueError(f"shell factor {shell_factor!r}: expected R_p / R_g >= 1")
    scale = LENGTH_UNITS[length_unit]
    if frame.count == 0:
        raise LammpsFileError(f"{frame.source}: no particles")
    box = frame.box * scale
    lx, ly = box[0, 1] - box[0, 0], box[1, 1] - box[1, 0]
    if abs(lx - ly) > SQUARE_TOLERANCE * max(lx, ly):
        raise LammpsFileError(
            f"{frame.source}: the box is {lx / scale:g} x {ly / scale:g} {length_unit} in x "
            "and y: the mould must be square (crop the packing to a square first)")
    x = frame.positions * scale - box[:, 0]
    r = frame.radii * scale
    if not (np.all(np.isfinite(x)) and np.all(r > 0)):
        raise LammpsFileError(f"{frame.source}: non-finite positions or non-positive radii")
    outside = (x < -r[:, None]).any(axis=1) | (x[:, :2] > lx + r[:, None]).any(axis=1)
    if outside.any():
        k = int(np.flatnonzero(outside)[0])
        raise LammpsFileError(
            f"{frame.source}: particle {int(frame.ids[k])} lies outside the box (the box is "
            "taken as the mould)")
    if "grain_radius" in frame.columns:
        grain = frame.columns["grain_radius"].astype(float) * scale
        if not np.all((grain > 0) & (grain <= r)):
            raise LammpsFileError(f"{frame.source}: grain_radius must lie in (0, radius]")
    else:
        grain = r / shell_factor
    order = np.argsort(frame.ids, kind="stable")
    ids = frame.ids[order]
    return make_snapshot(label, None, None, math.nan, math.nan, math.nan, float(lx),
                         ids.astype(np.int64), x[order], r[order], grain[order])


def snapshot_to_frame(snap: Snapshot, timestep: int = 0) -> ParticleFrame:
    """A snapshot as a frame: id type x y z radius grain_radius contacts (SI); the
    box is the mould up to the plate (or the top of the bed)."""
    top = snap.plate_height if math.isfinite(snap.plate_height) else \
        float(np.max(snap.positions[:, 2] + snap.radii))
    cols = {
        "id": snap.ids.astype(np.int64) + 1,  # LAMMPS counts atoms from 1
        "type": np.ones(snap.count, np.int64),
        "x": snap.positions[:, 0], "y": snap.positions[:, 1], "z": snap.positions[:, 2],
        "radius": snap.radii, "grain_radius": snap.grain_radii,
        "contacts": snap.contact_counts().astype(float),
    }
    box = np.array([[0.0, snap.side], [0.0, snap.side], [0.0, top]])
    return ParticleFrame(timestep=timestep, box=box, columns=cols, boundary="ff ff ff",
                         source=snap.label)
