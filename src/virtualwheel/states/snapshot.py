"""The pressed bed's state (:class:`Snapshot`) and its files: one compressed bed, for
firing, dressing and measuring later. The state sits below the stages (the press
makes it, firing reads it); the other state files above them.

Format (``.npz``, numpy's zip of arrays; version 1). SI units:

==================  ========  =====  =============================================
array               shape     dtype  meaning
==================  ========  =====  =============================================
``format``          ()        str    ``"virtualwheel-snapshot"``
``version``         ()        int    1
``ids``             (N,)      int64  particle id (stable through the whole run)
``positions``       (N, 3)    f8     centre, m; floor at z = 0, walls at 0 and L
``radii``           (N,)      f8     particle (grain + bond shell) radius, m
``grain_radii``     (N,)      f8     grain core radius, m
``contacts``        (M, 2)    int64  touching pairs (i < j), indices into the arrays
``plane_distances`` (M, 2)    f8     centre of i / of j to the radical plane, m
``meta``            ()        str    JSON: label, compression_percent, pressure_pa,
                                     plate_height_m, side_m, requested levels,
                                     inertial_number and kinetic_ratio
                                     (null: infinite), relaxation_steps, ...
==================  ========  =====  =============================================

Contacts are geometric (overlapping spheres) and can be recomputed from the
positions and radii; they are stored so that other tools need not.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core_readings import contact_plane_distances
from ..geometry import touching_pairs
from ..io.atomic import atomic_path
from ..io.npz import NPZ_READ_ERRORS, read_npz
from ..io.tables import to_jsonable

__all__ = ["Snapshot", "make_snapshot", "save_snapshot", "load_snapshot",
           "SnapshotFormatError"]

@dataclass(frozen=True)
class Snapshot:
    """The bed at one compression level, SI units. Contacts are pairs of particle
    indices into the arrays here (i < j), with the two contact-plane distances."""

    label: str
    requested_percent: float | None
    requested_of_max_percent: float | None
    compression_percent: float
    pressure: float  # Pa
    plate_height: float  # m
    side: float  # mould side L (m)
    ids: np.ndarray  # (N,)
    positions: np.ndarray  # (N, 3) m
    radii: np.ndarray  # (N,) m
    grain_radii: np.ndarray  # (N,) m
    contacts: np.ndarray  # (M, 2) int
    plane_distances: np.ndarray  # (M, 2) m: centre of i / of j to the contact plane
    inertial_number: float = math.nan  # of the press when the state was taken
    kinetic_ratio: float = math.nan  # non-affine kinetic / elastic energy, taken then
    relaxation_steps: int = 0  # steps of relaxation at the held plate (0: none)

    @property
    def count(self) -> int:
        return len(self.ids)

    def contact_counts(self) -> np.ndarray:
        return np.bincount(self.contacts.ravel(), minlength=self.count)


def make_snapshot(label: str, req: float | None, req_max: float | None, c: float, p: float,
                  plate_height: float, side: float, ids: np.ndarray, positions: np.ndarray,
                  radii: np.ndarray, grain_radii: np.ndarray, inertial_number: float = math.nan,
                  relaxation_steps: int = 0, kinetic_ratio: float = math.nan) -> Snapshot:
    """A :class:`Snapshot`, its contacts found from the geometry."""
    pairs, r = touching_pairs(positions, radii)
    d = contact_plane_distances(r, radii[pairs[:, 0]], radii[pairs[:, 1]])
    return Snapshot(
        label=label, requested_percent=req, requested_of_max_percent=req_max,
        compression_percent=c, pressure=p, plate_height=plate_height, side=side,
        ids=ids, positions=positions, radii=radii, grain_radii=grain_radii,
        contacts=pairs, plane_distances=d, inertial_number=inertial_number,
        kinetic_ratio=kinetic_ratio, relaxation_steps=relaxation_steps)


FORMAT = "virtualwheel-snapshot"
VERSION = 1


class SnapshotFormatError(ValueError):
    """A snapshot file that is not one, is truncated, or is inconsistent."""


def save_snapshot(path: str | os.PathLike, snap: Snapshot, extra: dict | None = None,
                  arrays: dict[str, np.ndarray] | None = None) -> None:
    """Write ``snap``; ``extra`` joins the metadata, ``arrays`` the arrays (later stages)."""
    meta = {
        "label": snap.label,
        "requested_percent": snap.requested_percent,
        "requested_of_max_percent": snap.requested_of_max_percent,
        "compression_percent": snap.compression_percent,
        "pressure_pa": snap.pressure,
        "plate_height_m": snap.plate_height,
        "side_m": snap.side,
        "inertial_number": snap.inertial_number,
        "kinetic_ratio": snap.kinetic_ratio,
        "relaxation_steps": snap.relaxation_steps,
        **(extra or {}),
    }
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez_compressed(
                fh, format=np.array(FORMAT), version=np.array(VERSION), ids=snap.ids,
                positions=snap.positions, radii=snap.radii, grain_radii=snap.grain_radii,
                contacts=snap.contacts, plane_distances=snap.plane_distances,
                meta=np.array(json.dumps(to_jsonable(meta))), **(arrays or {}))


def _ratio(meta: dict, key: str) -> float:
    """A ratio of the metadata that may be infinite (the inertial number of an unloaded
    plate, the kinetic ratio of a bed with no loaded contact): absent (older files) NaN;
    null infinite (JSON has no infinity)."""
    if key not in meta:
        return float("nan")
    v = meta[key]
    return float("inf") if v is None else float(v)


def _float(meta: dict, key: str) -> float:
    """A number of the metadata; absent or null (JSON's stand-in for NaN) is NaN."""
    v = meta.get(key)
    return float("nan") if v is None else float(v)


def load_snapshot(path: str | os.PathLike, with_arrays: bool = False):
    """Read a snapshot: (snapshot, metadata), and with ``with_arrays`` also every array
    by name. Raises :class:`SnapshotFormatError` naming the file and fault."""
    path = Path(path)
    try:
        data = read_npz(path)
    except FileNotFoundError:
        raise SnapshotFormatError(f"{path}: no such snapshot file") from None
    except NPZ_READ_ERRORS as exc:
        raise SnapshotFormatError(f"{path}: not a readable snapshot ({exc})") from None
    if str(data.get("format", "")) != FORMAT:
        raise SnapshotFormatError(f"{path}: not a virtualwheel snapshot")
    if int(data.get("version", -1)) != VERSION:
        raise SnapshotFormatError(f"{path}: snapshot version {data.get('version')} is not "
                                  f"supported (expected {VERSION})")
    need = ("ids", "positions", "radii", "grain_radii", "contacts", "plane_distances", "meta")
    missing = [k for k in need if k not in data]
    if missing:
        raise SnapshotFormatError(f"{path}: missing arrays {', '.join(missing)}")
    n = len(data["ids"])
    shapes = {"positions": (n, 3), "radii": (n,), "grain_radii": (n,)}
    for k, shape in shapes.items():
        if data[k].shape != shape:
            raise SnapshotFormatError(f"{path}: {k} has shape {data[k].shape}, expected {shape}")
    c = data["contacts"]
    if c.ndim != 2 or c.shape[1] != 2 or data["plane_distances"].shape != c.shape:
        raise SnapshotFormatError(f"{path}: contacts and plane_distances must be (M, 2)")
    if len(c) and (c.min() < 0 or c.max() >= n):
        raise SnapshotFormatError(f"{path}: contact indices outside 0..{n - 1}")
    if not (np.all(np.isfinite(data["positions"])) and np.all(data["radii"] > 0)):
        raise SnapshotFormatError(f"{path}: non-finite positions or non-positive radii")
    try:
        meta = json.loads(str(data["meta"]))
    except json.JSONDecodeError as exc:
        raise SnapshotFormatError(f"{path}: unreadable metadata ({exc})") from None
    snap = Snapshot(
        label=meta.get("label", ""), requested_percent=meta.get("requested_percent"),
        requested_of_max_percent=meta.get("requested_of_max_percent"),
        compression_percent=_float(meta, "compression_percent"),
        pressure=_float(meta, "pressure_pa"), plate_height=_float(meta, "plate_height_m"),
        side=_float(meta, "side_m"),
        ids=data["ids"], positions=data["positions"], radii=data["radii"],
        grain_radii=data["grain_radii"], contacts=c, plane_distances=data["plane_distances"],
        inertial_number=_ratio(meta, "inertial_number"),
        kinetic_ratio=_ratio(meta, "kinetic_ratio"),
        relaxation_steps=int(meta.get("relaxation_steps", 0)))
    return (snap, meta, data) if with_arrays else (snap, meta)
