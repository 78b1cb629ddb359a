"""The work of a study, as plain functions that a Dask worker runs.

Every result is cached under a hash of all of its inputs (the package version
and every setting, as the texts with units that ``summary.json`` shows):

- ``cache/press-<hash>/``: ``press.json`` (the press's results), ``curve.csv``
  (pressure against compression) and ``snapshots/m<level>.npz``;
- ``cache/point-<hash>.json``: the table rows of one (grit, seed, level), one row
  per dressing depth and surface depth definition;
- ``cache/maps-<hash>-<dressing>.npz``: surface maps, for the grits that keep them;
- ``cache/press-<hash>.checkpoint/``: while a press runs, its checkpoint
  (:mod:`virtualwheel.checkpoints`), so that a press killed with its study resumes
  where it stopped when the study is run again.

A press directory is built under a temporary name and renamed into place when
complete; a point file is written atomically. So a killed study leaves either a
finished result or none, and a rerun computes only what is missing.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import shutil
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from .. import __version__
from ..compression import level_of_max_label
from ..config import RunConfig, dressing_depth, settings_table
from ..dressing import dress
from ..measuring.wheel import measure
from ..firing import fire
from ..grinding.kinematics import GrindingSettings
from ..grinding.stage import grind_patches
from ..grinding.wheel import patch_of_dressed
from ..io.atomic import atomic_path
from ..states.snapshot import load_snapshot, save_snapshot
from ..io.tables import to_jsonable, write_csv, write_json
from ..checkpoints import Checkpoints
from ..pipeline import job_digest, press_job, run_press
from ..schema import (ALL_FIELDS, PRESS_ROW_KEYS, STUDY_CURVE_KEYS, curve_columns,
                      StudyPoint, field, grinding_record, point_record, press_record,
                      record, wheel_rows)
from ..units import MINUTE, UM

__all__ = ["press_hash", "point_hash", "run_press_task", "run_point_task", "CACHE"]

CACHE = "cache"
"""The cache folder inside a study's output folder."""
CHECKPOINT_SUFFIX = ".checkpoint"
"""``cache/press-<hash>.checkpoint/``: the checkpoint of a press under way."""
MAP_LAYERS = ("standard", "alternative")
"""Surface layers whose protrusion maps a point keeps: those the contour figures draw
(the paper's Figures 38-43)."""


def _digest(obj) -> str:
    text = json.dumps(to_jsonable(obj), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:20]


def _press_inputs(cfg: RunConfig) -> dict:
    t = settings_table(cfg)
    return {"version": __version__, "sample": t["sample"], "recipe": t["recipe"],
            "grains": t["grains"], "packing": t["packing"], "compression": t["compression"],
            "threads": t["run"]["threads"]}


def _cached(path: Path) -> dict | None:
    """A cache entry's JSON, or None where it is missing or damaged (then the work is
    done again: a cache entry is written whole, so damage is the disk's, not ours)."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def press_hash(cfg: RunConfig) -> str:
    """Hash of everything the pour and press depend on."""
    return _digest(_press_inputs(cfg))


def point_hash(cfg: RunConfig, level: float, dressings: tuple[str, ...], maps: bool,
               grindings: tuple[GrindingSettings, ...] = ()) -> str:
    t = settings_table(cfg)
    return _digest({"press": _press_inputs(cfg), "level_of_max": level,
                    "dressings": list(dressings), "firing": t["firing"],
                    "dressing": {k: v for k, v in t["dressing"].items() if k != "depth"},
                    "measures": t["measures"], "maps": maps,
                    "grindings": [dataclasses.asdict(g) for g in grindings],
                    # a row cached under another schema is not reused
                    "fields": sorted(ALL_FIELDS)})


def run_press_task(cfg: RunConfig, out: str) -> dict:
    """Pour and press one (grit, seed) unless its cache entry exists; its press.json."""
    cache = Path(out) / CACHE
    final = cache / f"press-{press_hash(cfg)}"
    done = final / "press.json"
    info = _cached(done)
    if info is not None:
        return {**info, "cached": True}
    if final.exists():  # damaged (a finished entry is renamed into place whole): redo it
        shutil.rmtree(final, ignore_errors=True)
    t0 = time.perf_counter()
    job = press_job(cfg)
    # a press killed with its study resumes from its checkpoint when the study reruns
    ckpt = Checkpoints(cache / f"{final.name}{CHECKPOINT_SUFFIX}", job_digest(job),
                       cfg.run.checkpoint_every) if cfg.run.engine == "embedded" else None
    outcome = run_press(job, checkpoints=ckpt)
    comp = outcome.compression
    cache.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.", dir=cache))
    try:
        for s in comp.snapshots:
            save_snapshot(tmp / "snapshots" / f"{s.label}.npz", s,
                          {"marking": cfg.sample.marking, "seed": cfg.sample.seed})
        curve = curve_columns(comp.record)
        write_csv(tmp / "curve.csv", {k: curve[k] for k in STUDY_CURVE_KEYS})
        info = {
            "dir": final.name, "marking": cfg.sample.marking, "seed": cfg.sample.seed,
            "grit": outcome.spec.grit, **press_record(outcome),
            "stop_contacts": None if comp.stop_contacts is None
            else comp.stop_contacts.counts(),
            "labels": [s.label for s in comp.snapshots],
            "wall_seconds": time.perf_counter() - t0, "cached": False,
        }
        write_json(tmp / "press.json", info)
        try:
            os.replace(tmp, final)
        except OSError:  # another run finished the same press first: keep that one
            shutil.rmtree(tmp, ignore_errors=True)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    if ckpt is not None:
        ckpt.clear()
    return info


def run_point_task(press: dict, cfg: RunConfig, level: float, dressings: tuple[str, ...],
                   grit: int, maps: bool, out: str,
                   grindings: tuple[GrindingSettings, ...] = ()) -> dict:
    """Fire the snapshot of one level, dress and measure it at every depth, and grind
    with each dressed sample at every one of ``grindings``: its rows and grinding rows
    (a wheel's random copies drawn with the sample's seed)."""
    cache = Path(out) / CACHE
    key = point_hash(cfg, level, dressings, maps, grindings)
    target = cache / f"point-{key}.json"
    hit = _cached(target)
    if hit is not None:
        return {**hit, "cached": True}
    t0 = time.perf_counter()
    snap, _ = load_snapshot(cache / press["dir"] / "snapshots" / f"{level_of_max_label(level)}.npz")
    fired = fire(snap, cfg.firing)
    rows, ground = [], []
    for d in dressings:
        dcfg = replace(cfg.dressing, **dressing_depth(d, f"dressing {d!r}"))
        dressed = dress(fired, dcfg)
        m = measure(dressed, cfg.measures)
        maps_file = None
        if maps:
            maps_file = f"maps-{key}-{dcfg.describe().replace(' ', '')}.npz"
            _save_maps(cache / maps_file, m, dressed)
        point = {**point_record(StudyPoint(grit, cfg.sample.seed, cfg.sample.marking, level,
                                           dcfg.describe(), maps_file)),
                 **{k: press.get(k) for k in PRESS_ROW_KEYS}}
        rows += [{**point, **row} for row in wheel_rows(snap, fired, dressed, m)]
        if grindings:
            patch = patch_of_dressed(dressed)
            thread = record((field("thread_height_um"),), dressed)
        for g in grindings:
            res = grind_patches([patch], g, np.random.default_rng(cfg.sample.seed))
            ground.append({**point, "work_speed_m_min": g.work_speed * MINUTE,
                           "depth_of_cut_um": g.depth_of_cut / UM,
                           **thread, **grinding_record(res)})
    # the rows as the cache gives them back (non-finite as None), so that a study run
    # from the cache and one computed now give the same table
    result = to_jsonable({"rows": rows, "grinding_rows": ground,
                          "wall_seconds": time.perf_counter() - t0})
    write_json(target, result)
    return {**result, "cached": False}


def _save_maps(path: Path, m, dressed) -> None:
    hm = m.height_map
    owner = hm.owner
    has = owner >= 0
    idx = np.maximum(owner, 0)
    maps = {"height": hm.heights.astype(np.float32),
            "bonding_force": np.where(has, dressed.bonding_force[idx], np.nan).astype(np.float32),
            "spacing": np.array(hm.spacing), "origin": np.array(hm.origin)}
    for name in MAP_LAYERS:
        lay = m.layers[name]
        inlayer = np.zeros(dressed.fired.count, dtype=bool)
        inlayer[m.tip_particles[lay.in_layer]] = True
        above = hm.heights - lay.bond_level
        maps[f"protrusion_{name}"] = np.where(has & inlayer[idx] & (above > 0), above,
                                              np.nan).astype(np.float32)
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, **maps)
