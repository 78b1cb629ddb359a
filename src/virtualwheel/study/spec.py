"""What a parameter study covers (the paper's Figures 17-44): grits x compression
levels x dressing depths x seeds, on top of one run configuration; and, beyond the
paper, grinding with the dressed samples at work speeds x depths of cut.

A study is a set of *presses*, one per (grit, seed), each pressed once with a
snapshot at every compression level, and of *points*, one per (grit, seed,
level): a point fires its snapshot once and dresses and measures it at each of
its dressing depths. Every level gets the study's ``dressings``; the level of
100 % of the maximum (the paper's "potential maximum") also gets the
``max_dressings`` for every grit, and the ``sweep_dressings`` for the grits in
``sweep_grits``. With ``work_speeds`` or ``depths_of_cut``, every dressed sample of
the ``grind_levels_of_max`` grinds a workpiece at each of their combinations, the
other grinding settings the base configuration's ``[grinding]``.
"""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path

from ..config import ConfigError, RunConfig, config_from_dict, dressing_depth, with_overrides
from ..grinding.kinematics import GrindingSettings
from ..quantities import parse_quantity
from ..units import MM

__all__ = ["StudySpec", "PressKey", "PointKey", "PRESETS", "preset", "load_study",
           "marking_for", "canonical_dressing", "PAPER_GRITS", "PRESS_THREADS"]

PAPER_GRITS = (20, 24, 30, 36, 46, 54, 60, 70, 80)
"""The grits of the paper's study (Table 2)."""
PAPER_SWEEP_GRITS = (20, 30, 46, 60, 70, 80)
"""The grits of the paper's dressing-depth study (Figures 31-37)."""
PAPER_SWEEP_DRESSINGS = ("5 %", "10 %", "20 %", "30 %", "40 %", "50 %", "60 %")
"""The paper's percentual dressing depths (Figures 31-37: 5 to 60 %)."""
FIXED_DRESSING = "0.1 mm"
"""The older studies' fixed dressing depth (Figures 33, 35, 37)."""
PRESS_THREADS = 2
"""Engine threads per press by default. On the project's 2-core machine the paper
study took as long this way as with two one-thread presses side by side (39 min
39 s against 40 min 1 s), with no idle core in a last round of one press and half
the memory (benchmarks/HISTORY.md, "The paper's whole study")."""
MAX_LEVEL = 100.0
"""The level of the potential maximum, % of the maximum feasible compression."""


@dataclass(frozen=True)
class StudySpec:
    """Grits x levels x dressings x seeds over a base run configuration."""

    grits: tuple[int, ...] = (20, 46, 80)
    seeds: tuple[int, ...] = (0,)
    levels_of_max: tuple[float, ...] = (0.0, 25.0, 50.0, 75.0, 100.0)
    """Compression levels, % of the maximum feasible compression."""
    dressings: tuple[str, ...] = ("10 %",)
    """Dressing depths at every level ("10 %" of the mean grain diameter, or "0.1 mm")."""
    sweep_dressings: tuple[str, ...] = ()
    """More dressing depths at 100 % of the maximum only (the potential maximum)."""
    sweep_grits: tuple[int, ...] | None = None
    """Grits that get the sweep; None: all."""
    max_dressings: tuple[str, ...] = ()
    """More dressing depths at 100 % of the maximum for every grit (the paper's 0.1 mm)."""
    map_grits: tuple[int, ...] = ()
    """Grits whose surface maps are kept for the contour figures (38-43)."""
    work_speeds: tuple[float, ...] = ()
    """Work speeds v_w to grind at, m/s (empty: the base's, if depths_of_cut are set)."""
    depths_of_cut: tuple[float, ...] = ()
    """Depths of cut a_e to grind at, m (empty: the base's, if work_speeds are set)."""
    grind_levels_of_max: tuple[float, ...] = (100.0,)
    """Levels whose dressed samples grind, % of the maximum."""
    threads: int | None = None
    """Engine threads of each press; None: :data:`PRESS_THREADS`, or fewer on a
    smaller machine. Results depend on the count, so it is in the cache key."""
    abrasive: str = "A"
    grade: str = "K"
    structure: int | None = 5
    base: RunConfig = field(default_factory=RunConfig)
    """Every other setting; its marking and seed are replaced by the study's."""

    def __post_init__(self) -> None:
        if not self.grits or not self.seeds or not self.levels_of_max or not self.dressings:
            raise ValueError("a study needs at least one grit, seed, level and dressing")
        for lv in self.levels_of_max:
            if not (math.isfinite(lv) and 0.0 <= lv <= 100.0):
                raise ValueError(f"level {lv!r} % of the maximum must lie in [0, 100]")
        for g in self.grindings():
            g.check_steady()
        if self.grindings() and not set(self.grind_levels_of_max) & set(self.levels_of_max):
            raise ValueError(f"none of the grinding levels {list(self.grind_levels_of_max)} "
                             f"% of the maximum is a level of the study")
        # one spelling per depth ("10%" and "10 %" are one point, one cache entry)
        for name in ("dressings", "sweep_dressings", "max_dressings"):
            texts = dict.fromkeys(map(canonical_dressing, getattr(self, name)))
            object.__setattr__(self, name, tuple(texts))
        if len(set(self.grits)) != len(self.grits) or len(set(self.seeds)) != len(self.seeds):
            raise ValueError("grits and seeds must not repeat")
        if self.threads is not None and not (isinstance(self.threads, int)
                                             and self.threads >= 1):
            raise ValueError(f"threads {self.threads!r} must be a whole number >= 1")

    def with_options(self, *, grits: tuple[int, ...] | None = None,
                     seeds: tuple[int, ...] | None = None,
                     levels_of_max: tuple[float, ...] | None = None,
                     dressings: tuple[str, ...] | None = None,
                     work_speeds: tuple[float, ...] | None = None,
                     depths_of_cut: tuple[float, ...] | None = None,
                     threads: int | None = None, n_edge: int | None = None,
                     engine: str | None = None) -> "StudySpec":
        """The study with a command line's or a Python call's options (None: keep); the
        run options (n_edge, engine) go through config.with_overrides. Every grit's
        marking is checked before any work."""
        changes = {k: v for k, v in (
            ("grits", grits), ("seeds", seeds), ("levels_of_max", levels_of_max),
            ("dressings", dressings), ("work_speeds", work_speeds),
            ("depths_of_cut", depths_of_cut), ("threads", threads)) if v is not None}
        out = replace(self, base=with_overrides(self.base, n_edge=n_edge, engine=engine,
                                                where="--"), **changes)
        for g in out.grits:
            out.config(g, out.seeds[0]).mix()
        return out

    def grindings(self) -> tuple[GrindingSettings, ...]:
        """The grinding settings of every (v_w, a_e) combination; none without axes."""
        if not self.work_speeds and not self.depths_of_cut:
            return ()
        g = self.base.grinding
        return tuple(replace(g, work_speed=v, depth_of_cut=a)
                     for v in (self.work_speeds or (g.work_speed,))
                     for a in (self.depths_of_cut or (g.depth_of_cut,)))

    def grindings_at(self, level: float) -> tuple[GrindingSettings, ...]:
        return self.grindings() if level in self.grind_levels_of_max else ()

    def press_threads(self) -> int:
        return self.threads or min(PRESS_THREADS, os.cpu_count() or 1)

    def marking(self, grit: int) -> str:
        return marking_for(self.abrasive, grit, self.grade, self.structure)

    def config(self, grit: int, seed: int) -> RunConfig:
        """The run configuration of one press: the study's threads, every level a
        snapshot."""
        base = self.base
        return replace(
            base, sample=replace(base.sample, marking=self.marking(grit), seed=seed),
            run=replace(base.run, threads=self.press_threads()),
            compression=replace(base.compression, levels_percent=(),
                                levels_of_max_percent=tuple(sorted(set(self.levels_of_max)))))

    def presses(self) -> list["PressKey"]:
        return [PressKey(g, s) for g in self.grits for s in self.seeds]

    def dressings_at(self, grit: int, level: float) -> tuple[str, ...]:
        out = list(self.dressings)
        sweep = self.sweep_grits is None or grit in self.sweep_grits
        if level == MAX_LEVEL:
            more = self.max_dressings + (self.sweep_dressings if sweep else ())
            out += [d for d in more if d not in out]
        return tuple(out)

    def points(self) -> list["PointKey"]:
        return [PointKey(p.grit, p.seed, lv, self.dressings_at(p.grit, lv))
                for p in self.presses() for lv in sorted(set(self.levels_of_max))]


@dataclass(frozen=True)
class PressKey:
    grit: int
    seed: int


@dataclass(frozen=True)
class PointKey:
    grit: int
    seed: int
    level_of_max: float
    dressings: tuple[str, ...]


def canonical_dressing(text: str) -> str:
    """A dressing depth as the results table writes it: "10 %" or "0.1 mm"."""
    d = dressing_depth(text, f"dressing {text!r}")
    return (f"{d['depth_percent']:g} %" if d["depth"] is None
            else f"{d['depth'] / MM:g} mm")


def marking_for(abrasive: str, grit: int, grade: str, structure: int | None) -> str:
    return f"{abrasive}{grit}{grade}{'' if structure is None else structure}V"


def _paper(base: RunConfig) -> StudySpec:
    return StudySpec(grits=PAPER_GRITS, levels_of_max=tuple(float(x) for x in range(0, 101, 10)),
                     dressings=("10 %",), sweep_dressings=PAPER_SWEEP_DRESSINGS,
                     sweep_grits=PAPER_SWEEP_GRITS, max_dressings=(FIXED_DRESSING,),
                     map_grits=(20, 80), abrasive="C",
                     base=replace(base, dressing=replace(base.dressing, diamond_thread=False)))


def _quick(base: RunConfig) -> StudySpec:
    return StudySpec(grits=(20, 46, 80), levels_of_max=(0.0, 50.0, 100.0),
                     dressings=("10 %",), sweep_dressings=("30 %", "60 %"),
                     max_dressings=(FIXED_DRESSING,), map_grits=(20, 80), abrasive="C",
                     base=replace(base, packing=replace(base.packing, n_edge=10)))


PRESETS = {"paper": _paper, "quick": _quick}
"""Named studies: ``paper`` is the paper's whole study with the paper's model (its
wheels are silicon carbide, C; its dresser cuts flat, without the diamond's thread);
``quick`` a small one that runs in minutes."""


def preset(name: str, base: RunConfig | None = None) -> StudySpec:
    if name not in PRESETS:
        raise ValueError(f"unknown preset {name!r}: expected one of {', '.join(PRESETS)}")
    return PRESETS[name](base or RunConfig())


_LIST_KEYS = {"grits": int, "seeds": int, "levels_of_max": None, "dressings": str,
              "sweep_dressings": str, "sweep_grits": int, "max_dressings": str,
              "map_grits": int, "work_speeds": None, "depths_of_cut": None,
              "grind_levels_of_max": None}
_QUANTITY_KEYS = {"levels_of_max": "percent", "grind_levels_of_max": "percent",
                  "work_speeds": "speed", "depths_of_cut": "length"}
"""List keys read as quantities (a level may also be a bare number of %)."""


def load_study(path: str | Path, spec: StudySpec | None = None) -> StudySpec:
    """A study from a TOML file: a ``[study]`` section and any run sections."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such study file") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: not valid TOML ({exc})") from None
    study = data.pop("study", {})
    spec = spec or StudySpec()
    base = config_from_dict(data, str(path), spec.base)
    changes = {}
    for key, value in study.items():
        where = f"{path}: [study] {key}"
        if key == "preset":
            spec = preset(value, base)
            continue
        if key in ("abrasive", "grade"):
            changes[key] = str(value)
            continue
        if key == "threads":
            changes[key] = value
            continue
        if key == "structure":
            changes[key] = None if value in ("", None) else int(value)
            continue
        if key not in _LIST_KEYS:
            raise ConfigError(f"{where}: unknown key: expected one of preset, abrasive, grade, "
                              f"structure, threads, {', '.join(_LIST_KEYS)}")
        if not isinstance(value, list):
            raise ConfigError(f"{where}: expected a list, e.g. [20, 46, 80]")
        try:
            if key in _QUANTITY_KEYS:
                kind = _QUANTITY_KEYS[key]
                changes[key] = tuple(parse_quantity(v, kind, where)
                                     if isinstance(v, str) or kind != "percent"
                                     else float(v) for v in value)
            else:
                changes[key] = tuple(_LIST_KEYS[key](v) for v in value)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"{where}: {exc}") from None
    try:
        return replace(spec, base=base, **changes)
    except ValueError as exc:
        raise ConfigError(f"{path}: [study] {exc}") from None
