"""Running a study on Dask: a LocalCluster on this machine, or an existing cluster.

Each press and each point is one Dask task (:mod:`.tasks`); points depend on
their press. A LocalCluster gets ``cores // threads`` worker processes (each
press runs the engine on the study's ``threads``), one task at a time each, its
dashboard off and everything bound to 127.0.0.1; ``scheduler="tcp://HOST:PORT"``
sends the same tasks to a running cluster, whose workers must see the output
folder (a shared file system).

The results are assembled from the cache in the order of the study's plan, so a
rerun, a resumed study and an uninterrupted one give the same table.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterator

import pandas as pd

from .. import __version__
from ..config import settings_table
from ..io.atomic import atomic_path
from ..io.tables import write_json
from .spec import PressKey, StudySpec
from .tasks import CACHE, point_hash, press_hash, run_point_task, run_press_task

__all__ = ["StudyResult", "run_study", "ROW_ORDER", "default_workers",
           "oversubscription_warning"]

ROW_ORDER = ["grit", "seed", "level_of_max_percent", "dressing_depth_mm",
             "surface_depth_definition"]
"""The table's sort order."""


def default_workers(threads: int = 1, cores: int | None = None) -> int:
    """Worker processes that fit the cores (this machine's by default) with ``threads``
    engine threads each."""
    return max((cores or os.cpu_count() or 1) // max(threads, 1), 1)


def oversubscription_warning(workers: int, threads: int, cores: int) -> str | None:
    """The progress line for more engine threads than cores on a LocalCluster, or None."""
    if workers * threads <= cores:
        return None
    return (f"[warning] {workers} workers x {threads} engine threads on {cores} cores: "
            "the engine's spinning thread barriers make oversubscribed presses many "
            f"times slower; use --workers {default_workers(threads, cores)}")


@dataclass(frozen=True)
class StudyResult:
    table: pd.DataFrame  # one row per (grit, seed, level, dressing, surface depth)
    curves: pd.DataFrame  # the press curves: grit, seed, compression %, pressure
    presses: list[dict]
    computed: int  # points computed in this run
    cached: int  # points found in the cache
    wall_seconds: float
    grinding: pd.DataFrame = dataclasses.field(default_factory=pd.DataFrame)
    """One row per (grit, seed, level, dressing, v_w, a_e) where the study grinds."""


@contextlib.contextmanager
def _client(scheduler: str | None, workers: int) -> Iterator:
    from dask.distributed import Client, LocalCluster

    if scheduler:
        with Client(scheduler) as client:
            yield client
        return
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, silence_logs=logging.ERROR) as cluster, \
            Client(cluster) as client:
        yield client


def _write_parquet(path: Path, df: pd.DataFrame) -> None:
    with atomic_path(path) as tmp:
        df.to_parquet(tmp, index=False)


def _press_line(key: PressKey, info: dict, total: int) -> str:
    how = "cached" if info.get("cached") else f"{info['wall_seconds']:.0f} s"
    at = info.get("max_feasible_compression_percent")
    where = (f"maximum feasible compression {at:.2f} % at {info['pressure_at_max_psi']:.0f} PSI"
             if at is not None else f"stopped: {info['stop_reason']}")
    return (f"[press] grit {key.grit}, seed {key.seed}: {info['particle_count']} particles, "
            f"{where} ({how}; {total} presses in all)")


def run_study(spec: StudySpec, out: str | os.PathLike, scheduler: str | None = None,
              workers: int | None = None,
              progress: Callable[[str], None] = lambda line: None) -> StudyResult:
    """Run (or resume) the study into ``out``; writes results.parquet, curves.parquet,
    study.json, presses.json and, where it grinds, grinding.parquet."""
    from dask.distributed import as_completed

    t0 = time.perf_counter()
    out = Path(out).resolve()
    (out / CACHE).mkdir(parents=True, exist_ok=True)
    write_json(out / "study.json", {
        "virtualwheel_version": __version__,
        "study": {k: v for k, v in dataclasses.asdict(spec).items() if k != "base"},
        "settings": settings_table(spec.config(spec.grits[0], spec.seeds[0])),
    })
    points = spec.points()
    threads = spec.press_threads()
    workers = workers or default_workers(threads)
    warning = None if scheduler else oversubscription_warning(workers, threads,
                                                              os.cpu_count() or 1)
    if warning:
        progress(warning)
    with _client(scheduler, workers) as client:
        press_futures = {}
        for p in spec.presses():
            cfg = spec.config(p.grit, p.seed)
            press_futures[p] = client.submit(run_press_task, cfg, str(out),
                                             key=f"press-{press_hash(cfg)}")
        futures = {}
        for pt in points:
            cfg = spec.config(pt.grit, pt.seed)
            maps = pt.grit in spec.map_grits
            grinds = spec.grindings_at(pt.level_of_max)
            key = f"point-{point_hash(cfg, pt.level_of_max, pt.dressings, maps, grinds)}"
            fut = client.submit(run_point_task, press_futures[PressKey(pt.grit, pt.seed)], cfg,
                                pt.level_of_max, pt.dressings, pt.grit, maps, str(out),
                                grinds, key=key)
            futures[fut] = pt
        results = {}
        computed = cached = 0
        pressing = {fut: key for key, fut in press_futures.items()}
        k = 0
        for fut in as_completed(list(pressing) + list(futures)):
            if fut in pressing:
                progress(_press_line(pressing[fut], fut.result(), len(pressing)))
                continue
            k += 1
            pt = futures[fut]
            res = fut.result()
            results[pt] = res
            if res.get("cached"):
                cached += 1
                how = "cached"
            else:
                computed += 1
                how = f"{res['wall_seconds']:.1f} s"
            progress(f"[{k}/{len(points)}] grit {pt.grit}, seed {pt.seed}, "
                     f"{pt.level_of_max:g} % of max: {len(pt.dressings)} dressing(s) ({how})")
        presses = client.gather(list(press_futures.values()))
    rows = [r for pt in points for r in results[pt]["rows"]]
    table = pd.DataFrame(rows).sort_values(ROW_ORDER, kind="stable").reset_index(drop=True)
    curves = []
    for info in presses:
        c = pd.read_csv(out / CACHE / info["dir"] / "curve.csv")
        c.insert(0, "seed", info["seed"])
        c.insert(0, "grit", info["grit"])
        curves.append(c)
    curves_df = pd.concat(curves, ignore_index=True)
    _write_parquet(out / "results.parquet", table)
    _write_parquet(out / "curves.parquet", curves_df)
    ground = [r for pt in points for r in results[pt].get("grinding_rows", [])]
    grinding = pd.DataFrame(ground)
    if ground:
        _write_parquet(out / "grinding.parquet", grinding)
    write_json(out / "presses.json", presses)
    return StudyResult(table=table, curves=curves_df, presses=presses, computed=computed,
                       cached=cached, wall_seconds=time.perf_counter() - t0, grinding=grinding)

