"""The run configuration: every setting of every stage, from a TOML file.

One section per stage; keys are the settings' names, quantities are written with
units (``"0.1 mm"``, ``"300 mm/min"``, ``"20 h"``, see :mod:`.quantities`).
Settings in % of something drop the ``_percent`` of their name (``target = "5 %"``).
The dressing depth is one key, absolute or percentual (``depth = "10 %"`` or
``depth = "0.1 mm"``). An unknown section or key, a unit that does not fit, an
out-of-range value or a fraction above 100 % is a :class:`ConfigError` whose one
line names the file, the section and the key.

``show_config()`` writes the defaults as a complete, commented file that
``load_config()`` reads back; the comments are the settings' docstrings.
"""

from __future__ import annotations

import ast
import dataclasses
import functools
import inspect
import os
import textwrap
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from .checkpoints import DEFAULT_INTERVAL_S
from .compression import CompressionSettings
from .dem.backends import ENGINES
from .dem.engine import check_thread_count
from .dressing import DressingSettings
from .measuring.wheel import MeasureSettings
from .firing import FiringSettings
from .grains import GrainSizeDistribution, Recipe
from .grinding.kinematics import GrindingSettings
from .mix import Mix, MouldSettings, mix_of
from .packing import PackingSettings
from .quantities import QuantityError, format_quantity, parse_quantity
from .spec import parse_marking

__all__ = ["RunConfig", "ConfigError", "load_config", "show_config", "config_from_dict",
           "settings_table", "dressing_depth", "with_overrides"]


class ConfigError(ValueError):
    """A configuration that cannot be used; the message names the key."""


@dataclass(frozen=True)
class SampleSettings:
    """Which sample to make."""

    marking: str = "A46K5V"
    """ISO 525 marking of the wheel, e.g. A46K5V, C30L5V, 51A46K5VBE."""
    seed: int = 0
    """Random seed of the sample: the same seed gives the same sample."""


@dataclass(frozen=True)
class RunSettings:
    """How the run goes: threads, and the compression whose snapshot is fired."""

    threads: int = 1
    """Engine threads (results depend on the thread count, not on anything else)."""
    compression_percent: float | None = None
    """Compression to fire, in %; leave out to use compression_of_max."""
    compression_of_max_percent: float | None = 100.0
    """Compression to fire, in % of the maximum feasible compression."""
    engine: str = "embedded"
    """Particle engine of the pour and press: embedded, or lammps (an optional extra)."""
    checkpoint_every: float = DEFAULT_INTERVAL_S
    """Wall time between checkpoints of the pour and press (embedded engine), from which
    a killed run resumes (--resume); 0 saves at every check."""

    def __post_init__(self) -> None:
        if (self.compression_percent is None) == (self.compression_of_max_percent is None):
            raise ValueError("give one of compression and compression_of_max")
        if self.engine not in ENGINES:
            raise ValueError(f"engine {self.engine!r}: expected one of {', '.join(ENGINES)}")
        if not self.checkpoint_every >= 0:
            raise ValueError(f"checkpoint_every {self.checkpoint_every!r} s must be >= 0")


@dataclass(frozen=True)
class GrainSettings:
    """A user's grain size distribution (truncated normal) instead of the grit's Table 2 row;
    give all four or none."""

    mean: float | None = None
    """Mean grain diameter, m."""
    sigma: float | None = None
    """Standard deviation of the grain diameter, m."""
    min: float | None = None
    """Smallest grain diameter, m."""
    max: float | None = None
    """Largest grain diameter, m."""

    def distribution(self) -> GrainSizeDistribution | None:
        vals = (self.mean, self.sigma, self.min, self.max)
        if all(v is None for v in vals):
            return None
        if any(v is None for v in vals):
            raise ValueError("give all four of mean, sigma, min, max, or none")
        return GrainSizeDistribution(self.mean, self.sigma, self.min, self.max,
                                     source="user (config)")


@dataclass(frozen=True)
class RunConfig:
    """Every setting of a run, one field per section of the TOML file."""

    sample: SampleSettings = field(default_factory=SampleSettings)
    run: RunSettings = field(default_factory=RunSettings)
    recipe: Recipe = field(default_factory=Recipe)
    grains: GrainSettings = field(default_factory=GrainSettings)
    mould: MouldSettings = field(default_factory=MouldSettings)
    packing: PackingSettings = field(default_factory=PackingSettings)
    compression: CompressionSettings = field(default_factory=CompressionSettings)
    firing: FiringSettings = field(default_factory=FiringSettings)
    dressing: DressingSettings = field(default_factory=DressingSettings)
    measures: MeasureSettings = field(default_factory=MeasureSettings)
    grinding: GrindingSettings = field(default_factory=GrindingSettings)

    def mix(self) -> Mix:
        """The mix of the sample: its marking parsed, its recipe, grains and mould
        (a MarkingError, GrainSizeError or UnmodelledBondError where one is bad)."""
        return mix_of(parse_marking(self.sample.marking), recipe=self.recipe,
                      grains=self.grains.distribution(), mould=self.mould)


KINDS: dict[str, dict[str, str | tuple[str, str]]] = {
    "run": {"compression_percent": "percent", "compression_of_max_percent": "percent",
            "checkpoint_every": ("time", "s")},
    "recipe": {"grain_fraction": "fraction", "bond_fraction": "fraction"},
    "grains": {"mean": "length", "sigma": "length", "min": "length", "max": "length"},
    "mould": {"youngs_modulus": ("pressure", "GPa")},
    "packing": {"check_interval_time": ("time", "s"), "max_pour_time": ("time", "s")},
    "compression": {"min_strain_rate": "rate", "max_strain_rate": "rate",
                    "pressure_limit": "pressure", "core_share_limit": "fraction",
                    "target_percent": "percent", "levels_percent": "percent",
                    "levels_of_max_percent": "percent", "record_every_percent": "percent",
                    "keep_every_percent": "percent", "max_compression_percent": "percent",
                    "frame_every_percent": "percent"},
    "firing": {"time": "time", "diffusion_time": "time", "specific_bonding_force": "pressure"},
    "dressing": {"dresser_speed": "speed", "lead": "length", "diamond_radius": "length"},
    "measures": {"standard_depth": "length", "alternative_depth": "length"},
    "grinding": {"wheel_diameter": "length", "wheel_speed": ("speed", "m/s"),
                 "work_speed": ("speed", "m/min"), "depth_of_cut": ("length", "um"),
                 "length": "length", "width": "length", "grid_spacing": ("length", "um"),
                 "min_chip_thickness": ("length", "um"), "workpiece_diameter": "length"},
}
"""The kind (and display unit, where not the kind's) of each dimensional setting."""

HIDDEN = {"dressing": {"depth", "depth_percent"}}
"""Fields written under another key: the dressing depth is the one key ``depth``."""


def _kind(section: str, name: str) -> tuple[str | None, str | None]:
    k = KINDS.get(section, {}).get(name)
    if k is None:
        return None, None
    return (k, None) if isinstance(k, str) else k


def _key(section: str, name: str) -> str:
    kind, _ = _kind(section, name)
    return name[: -len("_percent")] if kind == "percent" and name.endswith("_percent") else name


@functools.cache
def _docstrings(cls: type) -> dict[str, str]:
    """The attribute docstrings of a dataclass (the string after each field)."""
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    except (OSError, TypeError):
        return {}
    body = tree.body[0].body
    docs = {}
    for a, b in zip(body, body[1:]):
        if (isinstance(a, ast.AnnAssign) and isinstance(a.target, ast.Name)
                and isinstance(b, ast.Expr) and isinstance(b.value, ast.Constant)
                and isinstance(b.value.value, str)):
            docs[a.target.id] = " ".join(b.value.value.split())
    return docs


def _parse_value(section: str, name: str, f: dataclasses.Field, value: Any, where: str) -> Any:
    kind, _ = _kind(section, name)
    if kind is not None:
        if isinstance(value, list):
            return tuple(parse_quantity(v, kind, where) for v in value)
        v = parse_quantity(value, kind, where)
        if kind == "fraction" and not 0.0 <= v <= 1.0:
            raise QuantityError(f"{where}: {value!r} is not a fraction between 0 and 100 %")
        return v
    default = f.default
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true or false, got {value!r}")
    elif isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected a whole number, got {value!r}")
    elif isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where}: expected a number, got {value!r}")
        value = float(value)
    elif isinstance(default, str) and not isinstance(value, str):
        raise ConfigError(f"{where}: expected a text, got {value!r}")
    return value


def dressing_depth(value: Any, where: str = "dressing depth") -> dict:
    if isinstance(value, str) and value.strip().endswith("%"):
        return {"depth_percent": parse_quantity(value, "percent", where), "depth": None}
    try:
        return {"depth": parse_quantity(value, "length", where), "depth_percent": None}
    except QuantityError:
        raise QuantityError(f"{where}: {value!r} is neither a depth in % of the mean grain "
                            "diameter ('10 %') nor a length ('0.1 mm')") from None


def config_from_dict(data: dict, source: str = "config", base: RunConfig | None = None
                     ) -> RunConfig:
    """A :class:`RunConfig` from parsed TOML ``data``; ``source`` names it in errors."""
    base = base or RunConfig()
    sections = {f.name: f for f in dataclasses.fields(RunConfig)}
    out = {}
    for section, values in data.items():
        if section not in sections:
            raise ConfigError(f"{source}: unknown section [{section}]: expected one of "
                              f"{', '.join('[' + s + ']' for s in sections)}")
        if not isinstance(values, dict):
            raise ConfigError(f"{source}: {section} must be a section [{section}]")
        current = getattr(base, section)
        fields = {_key(section, f.name): f for f in dataclasses.fields(current)
                  if f.name not in HIDDEN.get(section, ())}
        extra = {"depth"} if section == "dressing" else set()
        changes = {}
        for key, value in values.items():
            where = f"{source}: [{section}] {key}"
            if key in extra:
                try:
                    changes.update(dressing_depth(value, where))
                except QuantityError as exc:
                    raise ConfigError(str(exc)) from None
                continue
            if key not in fields:
                raise ConfigError(f"{where}: unknown key: expected one of "
                                  f"{', '.join(sorted(set(fields) | extra))}")
            f = fields[key]
            try:
                changes[f.name] = _parse_value(section, f.name, f, value, where)
            except QuantityError as exc:
                raise ConfigError(str(exc)) from None
        if section == "run" and ("compression_percent" in changes) != (
                "compression_of_max_percent" in changes):
            # one of the two given: the other is off
            other = ("compression_of_max_percent" if "compression_percent" in changes
                     else "compression_percent")
            changes[other] = None
        try:
            out[section] = replace(current, **changes)
        except (ValueError, TypeError) as exc:
            raise ConfigError(f"{source}: [{section}] {exc}") from None
    cfg = replace(base, **out)
    for section, check in (("sample", lambda: parse_marking(cfg.sample.marking)),
                           ("grains", cfg.grains.distribution)):
        try:
            check()
        except ValueError as exc:
            raise ConfigError(f"{source}: [{section}] {exc}") from None
    return cfg


def load_config(path: str | os.PathLike, base: RunConfig | None = None) -> RunConfig:
    """Read a TOML configuration; settings it leaves out keep ``base``'s (the defaults)."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such configuration file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML ({exc})") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: not a UTF-8 text file") from None
    return config_from_dict(data, str(path), base)


def _toml_value(section: str, name: str, value: Any) -> str:
    kind, unit = _kind(section, name)
    if kind is not None:
        if isinstance(value, tuple):
            return "[" + ", ".join(f'"{format_quantity(v, kind, unit)}"' for v in value) + "]"
        return f'"{format_quantity(value, kind, unit)}"'
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, float):
        text = f"{value:.10g}"
        return text if any(c in text for c in ".e") else text + ".0"
    return str(value)


def show_config(cfg: RunConfig | None = None) -> str:
    """The configuration as a complete, commented TOML text that ``load_config`` reads."""
    cfg = cfg or RunConfig()
    lines = ["# virtualwheel configuration: every setting of every stage, with its default.",
             "# Quantities carry units; edit and pass with --config FILE.", ""]
    for sf in dataclasses.fields(RunConfig):
        section = sf.name
        obj = getattr(cfg, section)
        doc = " ".join((type(obj).__doc__ or "").split())
        lines.append(f"# {doc}")
        lines.append(f"[{section}]")
        docs = _docstrings(type(obj))
        if section == "dressing":
            lines.append("# Dressing depth: in % of the mean grain diameter (\"10 %\") or "
                         "absolute (\"0.1 mm\").")
            lines.append(f'depth = "{obj.describe()}"')
        for f in dataclasses.fields(obj):
            if f.name in HIDDEN.get(section, ()):
                continue
            value = getattr(obj, f.name)
            doc = docs.get(f.name, "")
            for chunk in textwrap.wrap(doc, 86) or [""]:
                if chunk:
                    lines.append(f"# {chunk}")
            key = _key(section, f.name)
            if value is None:
                lines.append(f"# {key} = (not set)")
            else:
                lines.append(f"{key} = {_toml_value(section, f.name, value)}")
        lines.append("")
    return "\n".join(lines)


def settings_table(cfg: RunConfig) -> dict[str, dict[str, Any]]:
    """Every setting by section and key, quantities as texts with their units (as in TOML)."""
    table: dict[str, dict[str, Any]] = {}
    for sf in dataclasses.fields(RunConfig):
        section = sf.name
        obj = getattr(cfg, section)
        rows: dict[str, Any] = {}
        if section == "dressing":
            rows["depth"] = obj.describe()
        for f in dataclasses.fields(obj):
            if f.name in HIDDEN.get(section, ()):
                continue
            value = getattr(obj, f.name)
            kind, unit = _kind(section, f.name)
            if kind is not None and value is not None:
                value = ([format_quantity(v, kind, unit) for v in value]
                         if isinstance(value, tuple) else format_quantity(value, kind, unit))
            rows[_key(section, f.name)] = value
        table[section] = rows
    return table


def with_overrides(cfg: RunConfig, *, marking: str | None = None, seed: int | None = None,
                   threads: int | None = None, n_edge: int | None = None,
                   compression_percent: float | None = None,
                   compression_of_max_percent: float | None = None,
                   dressing: str | float | None = None, engine: str | None = None,
                   levels_percent: tuple[float, ...] | None = None,
                   levels_of_max_percent: tuple[float, ...] | None = None,
                   grains: tuple[float, float, float, float] | None = None,
                   grinding: dict[str, Any] | None = None, where: str = "") -> RunConfig:
    """``cfg`` with the settings a command line or a Python call names (None: keep),
    checked: the marking, the recipe's mix and the thread count. The one way every
    command lays its options over a configuration.

    ``dressing`` is a depth text ("10 %", "0.1 mm") or a percentage; ``levels_percent``
    and ``levels_of_max_percent`` the press's snapshot levels (either replaces both);
    ``grains`` a truncated normal distribution (mean, sigma, min, max in m);
    ``grinding`` changes to the grinding settings by name (SI); ``where`` prefixes
    option names in messages (the command line gives ``"--"``)."""
    if compression_percent is not None and compression_of_max_percent is not None:
        raise ConfigError(f"give {where}compression or {where}compression-of-max, not both"
                          if where else "give compression_percent or "
                          "compression_of_max_percent, not both")
    sample = replace(cfg.sample, **{k: v for k, v in (("marking", marking), ("seed", seed))
                                    if v is not None})
    run = cfg.run
    if threads is not None:
        run = replace(run, threads=threads)
    if engine is not None:
        run = replace(run, engine=engine)
    if compression_percent is not None:
        run = replace(run, compression_percent=compression_percent,
                      compression_of_max_percent=None)
    if compression_of_max_percent is not None:
        run = replace(run, compression_percent=None,
                      compression_of_max_percent=compression_of_max_percent)
    packing = cfg.packing if n_edge is None else replace(cfg.packing, n_edge=n_edge)
    compression = cfg.compression
    if levels_percent is not None or levels_of_max_percent is not None:
        compression = replace(compression, levels_percent=levels_percent or (),
                              levels_of_max_percent=levels_of_max_percent or ())
    dressing_cfg = cfg.dressing
    if dressing is not None:
        text = f"{dressing:g} %" if isinstance(dressing, (int, float)) else dressing
        dressing_cfg = replace(cfg.dressing, **dressing_depth(text, f"{where}dressing"))
    out = replace(cfg, sample=sample, run=run, packing=packing, compression=compression,
                  dressing=dressing_cfg,
                  grains=cfg.grains if grains is None else GrainSettings(*grains),
                  grinding=cfg.grinding if not grinding else replace(cfg.grinding, **grinding))
    out.mix()
    check_thread_count(out.run.threads)
    return out
