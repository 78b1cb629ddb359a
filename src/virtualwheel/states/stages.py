"""Files of the later stages, so that ``virtualwheel fire``, ``dress`` and ``measure`` can
run one after another on saved states.

A fired or dressed file is a snapshot file (:mod:`.snapshot`, the same arrays and
checks) with the stage's arrays added (SI units):

==========================  =====  ==============================================
array                       shape  meaning
==========================  =====  ==============================================
``fired_radii``             (N,)   particle radius after firing R', m
``initial_neck_radii``      (M,)   a0 of each contact, m
``neck_radii``              (M,)   neck radius after growth, m
``bonding_force``           (N,)   F_b after firing, N
``state``                   (N,)   dressed files: ParticleState code
``dressed_bonding_force``   (N,)   dressed files: F_b over remaining necks, N
==========================  =====  ==============================================

``meta`` holds ``stage`` ("fired" or "dressed"), the stage settings (SI) and its
scalar results. Necks are the snapshot's contacts, in the same order.
"""

from __future__ import annotations

import dataclasses
import os

import numpy as np

from ..dressing import DressedBody, DressingSettings
from ..firing import FiredBody, FiringSettings
from .snapshot import SnapshotFormatError, load_snapshot, save_snapshot

__all__ = ["save_fired", "load_fired", "save_dressed", "load_dressed", "load_stage",
           "load_state", "fired_state", "dressed_state"]

_FIRED_SCALARS = ("growth_factor", "clipped_necks", "limited_particles", "limited_necks",
                  "mass_balance_residual", "bridged_necks", "raised_necks")
_FIRED_SINCE_BRIDGE = ("bridged_necks", "raised_necks")
"""Scalars that files written before the bond bridge lack (0 there: no bridge)."""
_DRESSED_SCALARS = ("depth", "dresser_force", "top_height", "cut_height")


def _fired_arrays(f: FiredBody) -> dict:
    return {"fired_radii": f.radii, "initial_neck_radii": f.initial_neck_radii,
            "neck_radii": f.neck_radii, "bonding_force": f.bonding_force,
            "necks": f.necks, "neck_plane_distances": f.neck_plane_distances}


def _fired_meta(f: FiredBody) -> dict:
    return {"firing_settings": dataclasses.asdict(f.settings),
            **{k: getattr(f, k) for k in _FIRED_SCALARS}}


def save_fired(path: str | os.PathLike, fired: FiredBody, extra: dict | None = None) -> None:
    save_snapshot(path, fired.snapshot, {"stage": "fired", **_fired_meta(fired), **(extra or {})},
                  arrays=_fired_arrays(fired))


def save_dressed(path: str | os.PathLike, dressed: DressedBody, extra: dict | None = None) -> None:
    meta = {"stage": "dressed", **_fired_meta(dressed.fired),
            "dressing_settings": dataclasses.asdict(dressed.settings),
            **{k: getattr(dressed, k) for k in _DRESSED_SCALARS}, **(extra or {})}
    save_snapshot(path, dressed.fired.snapshot, meta, arrays={
        **_fired_arrays(dressed.fired), "state": dressed.state.astype(np.int8),
        "dressed_bonding_force": dressed.bonding_force, "visit_order": dressed.visit_order})


def _need(path, arrays: dict, names: tuple[str, ...], shape_n: int, shape_m: int) -> None:
    missing = [k for k in names if k not in arrays]
    if missing:
        raise SnapshotFormatError(f"{path}: missing arrays {', '.join(missing)}")
    for k in names:
        want = shape_m if k in ("initial_neck_radii", "neck_radii") else shape_n
        if k != "visit_order" and arrays[k].shape != (want,):
            raise SnapshotFormatError(f"{path}: {k} has shape {arrays[k].shape}, expected ({want},)")


def load_fired(path: str | os.PathLike) -> FiredBody:
    snap, meta, arrays = load_snapshot(path, with_arrays=True)
    if meta.get("stage") not in ("fired", "dressed"):
        raise SnapshotFormatError(f"{path}: a {meta.get('stage', 'pressed')} snapshot, not a "
                                  "fired one (run virtualwheel fire on it first)")
    # necks: the snapshot's contacts, unless a bond bridge added gaps (files of
    # earlier versions have only the contacts)
    necks = arrays.get("necks", snap.contacts)
    planes = arrays.get("neck_plane_distances", snap.plane_distances)
    if necks.shape != planes.shape or necks.ndim != 2 or necks.shape[1:] != (2,) \
            or (len(necks) and not 0 <= necks.min() <= necks.max() < snap.count):
        raise SnapshotFormatError(f"{path}: necks of shape {necks.shape} with plane distances "
                                  f"of shape {planes.shape} do not fit {snap.count} particles")
    _need(path, arrays, ("fired_radii", "initial_neck_radii", "neck_radii", "bonding_force"),
          snap.count, len(necks))
    try:
        settings = FiringSettings(**meta["firing_settings"])
        scalars = {k: meta.get(k, 0) if k in _FIRED_SINCE_BRIDGE else meta[k]
                   for k in _FIRED_SCALARS}
    except (KeyError, TypeError, ValueError) as exc:
        raise SnapshotFormatError(f"{path}: unreadable firing metadata ({exc})") from None
    return FiredBody(snapshot=snap, settings=settings, radii=arrays["fired_radii"],
                     necks=necks.astype(np.int64), neck_plane_distances=planes,
                     initial_neck_radii=arrays["initial_neck_radii"],
                     neck_radii=arrays["neck_radii"], bonding_force=arrays["bonding_force"],
                     **scalars)


def load_dressed(path: str | os.PathLike) -> DressedBody:
    fired = load_fired(path)
    _, meta, arrays = load_snapshot(path, with_arrays=True)
    if meta.get("stage") != "dressed":
        raise SnapshotFormatError(f"{path}: a fired snapshot, not a dressed one (run "
                                  "virtualwheel dress on it first)")
    _need(path, arrays, ("state", "dressed_bonding_force", "visit_order"), fired.count, 0)
    try:
        # files written before the diamond's thread was modelled were cut flat
        settings = DressingSettings(**{"diamond_thread": False, **meta["dressing_settings"]})
        scalars = {k: float(meta[k]) for k in _DRESSED_SCALARS}
    except (KeyError, TypeError, ValueError) as exc:
        raise SnapshotFormatError(f"{path}: unreadable dressing metadata ({exc})") from None
    return DressedBody(fired=fired, settings=settings, state=arrays["state"],
                       bonding_force=arrays["dressed_bonding_force"],
                       visit_order=arrays["visit_order"], **scalars)


def load_stage(path: str | os.PathLike) -> str:
    """The stage a snapshot file holds: "pressed", "fired" or "dressed"."""
    _, meta = load_snapshot(path)
    return meta.get("stage", "pressed")


def load_state(path: str | os.PathLike, want: str = "dressed"):
    """(stage, state) of a state file: a pressed one as its Snapshot, a fired one as its
    FiredBody, a dressed one as its DressedBody (or, with ``want="fired"``, as the
    FiredBody it was dressed from)."""
    stage = load_stage(path)
    if stage == "pressed":
        return stage, load_snapshot(path)[0]
    if stage == "fired" or want == "fired":
        return "fired", load_fired(path)
    return "dressed", load_dressed(path)


def fired_state(path: str | os.PathLike, firing: FiringSettings) -> FiredBody:
    """The fired body of any state file: a pressed one fired by ``firing``, a fired or
    dressed one as it was fired."""
    from ..firing import fire

    stage, state = load_state(path, "fired")
    return fire(state, firing) if stage == "pressed" else state


def dressed_state(path: str | os.PathLike, firing: FiringSettings,
                  dressing: DressingSettings) -> DressedBody:
    """The dressed body of any state file: a pressed one fired and dressed, a fired one
    dressed (by ``firing`` and ``dressing``), a dressed one as it is."""
    from ..dressing import dress

    stage, state = load_state(path, "dressed")
    if stage == "dressed":
        return state
    return dress(fired_state(path, firing) if stage == "pressed" else state, dressing)
