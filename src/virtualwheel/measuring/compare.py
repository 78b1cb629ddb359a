"""Two wheel surfaces side by side: what ``virtualwheel compare A B`` shows.

A surface is either

- the output folder of ``virtualwheel run`` (a simulated sample) or of
  ``virtualwheel measure`` (a sample or a measured file): its summary.json holds
  the layer and areal measures, its surface.x3p the height map; a simulated
  sample's layer measures are those of its particle list;
- or a surface file (.x3p, .csv, .xyz, and with the 'measured' extra .sur, .gwy,
  .vk4/6/7): measured here as ``measure FILE`` does (prepared, grains found), for
  the grain size given.

The comparison is every measure of both (:data:`COMPARED_MEASURES`), the
difference B - A and the relative difference, and three curves: the height
distribution, the Abbott-Firestone curve and the grain count against depth. The
curves share one axis, the depth below the surface's highest grain tip (z_s, the
top of both surface layers): the wheel's cutting surface is the reference a
simulated and a measured surface have in common (a measured map's mean plane
depends on how deep its pores were seen).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import __version__
from .wheel import SURFACE_DEPTHS, MeasureSettings
from ..io.tables import to_jsonable
from ..states.topography import FORMATS, read_surface
from .measured_surface import measure_surface
from .preparation import PreprocessSettings
from ..schema import AREAL_FIELDS, LAYER_FIELDS, measured_summary
from ..units import CM, MM

__all__ = ["COMPARED_MEASURES", "ComparedSurface", "ComparisonRow", "is_surface_file",
           "surfaces_of",
           "surface_from_file", "surface_from_output", "compare_surfaces"]

UNCOMPARED_LAYER_KEYS = ("surface_height_mm", "bond_level_mm", "static_grain_count")
"""Layer fields not compared: a layer's levels and its raw count depend on where the
heights start and on the sample's area, which differ between two surfaces by
construction (the count per area is compared)."""
COMPARED_MEASURES: tuple[tuple[str, str, str, str], ...] = (
    (("", "grain_diameter_mm", "grain diameter d", "mm"),)
    + tuple((layer, f.key, f"{layer}: {f.name}", f.unit) for layer in SURFACE_DEPTHS
            for f in LAYER_FIELDS if f.key not in UNCOMPARED_LAYER_KEYS)
    + tuple(("areal", f.key, f"areal: {f.name}", f.unit) for f in AREAL_FIELDS))
"""The rows of the comparison: (summary section, key, name, unit); section "" is
the grain diameter, which the two kinds of summary keep in different places."""


@dataclass(frozen=True)
class ComparedSurface:
    """One side of a comparison (SI units in the arrays)."""

    label: str
    kind: str  # "simulated" or "measured"
    summary: dict  # the summary.json of the surface (the paper's units)
    grain_diameter: float  # m
    depth: np.ndarray  # m, the map's heights as depths below the highest grain tip (finite)
    depth_curve: tuple[np.ndarray, np.ndarray]  # depth (m), grains per m² within it


@dataclass(frozen=True)
class ComparisonRow:
    measure: str
    unit: str
    a: float | None
    b: float | None

    @property
    def difference(self) -> float | None:
        return None if self.a is None or self.b is None else self.b - self.a

    @property
    def relative_percent(self) -> float | None:
        """100 (B - A)/A, for measures of one sign (not for a skewness across zero)."""
        d = self.difference
        return None if d is None or not self.a * self.b > 0 else 100.0 * d / abs(self.a)


def _number(v) -> float | None:
    return float(v) if isinstance(v, (int, float)) and math.isfinite(v) else None


def _value(summary: dict, section: str, key: str) -> float | None:
    if section == "":
        body = summary.get("body", {})
        return _number(summary.get("grain_diameter_mm", body.get("mean_grain_diameter_mm")))
    return _number(summary.get(section, {}).get(key))


def _surface(label: str, summary: dict, heights: np.ndarray) -> ComparedSurface:
    """From a summary (run or measure) and its height map, in the summary's frame."""
    try:
        top = summary["standard"]["surface_height_mm"] * MM
        curve = summary["grain_count_against_depth"]
        depths = np.asarray(curve["depth_mm"], float) * MM
        counts = np.asarray(curve["grains_per_cm2"], float) / CM ** 2
    except (KeyError, TypeError) as exc:
        raise ValueError(f"{label}: its summary.json lacks {exc}: not a virtualwheel "
                         "run or measure summary") from None
    d = _value(summary, "", "")
    if d is None or len(depths) != len(counts):
        raise ValueError(f"{label}: its summary.json has no grain diameter or a broken "
                         "grain count against depth")
    z = np.asarray(heights, float)
    kind = "measured" if "source" in summary else "simulated"
    return ComparedSurface(label=label, kind=kind, summary=summary, grain_diameter=d * MM,
                           depth=top - z[np.isfinite(z)], depth_curve=(depths, counts))


def surface_from_output(folder: str | os.PathLike) -> ComparedSurface:
    """The surface of a ``run`` or ``measure`` output folder."""
    folder = Path(folder)
    summary_file, map_file = folder / "summary.json", folder / "surface.x3p"
    for f in (summary_file, map_file):
        if not f.is_file():
            raise ValueError(f"{folder}: not a run or measure output folder (no {f.name})")
    try:
        summary = json.loads(summary_file.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{summary_file}: not a readable summary ({exc})") from None
    if not isinstance(summary, dict):
        raise ValueError(f"{summary_file}: not a virtualwheel summary")
    label = summary.get("marking") or Path(str(summary.get("source", folder))).name
    return _surface(f"{label} ({folder.name}/)", summary, read_surface(map_file).heights)


def surface_from_file(path: str | os.PathLike, grain_diameter: float,
                      measures: MeasureSettings = MeasureSettings(),
                      prep: PreprocessSettings = PreprocessSettings(),
                      spacing: float | None = None) -> ComparedSurface:
    """A surface file, measured as ``measure FILE`` does, for grains of ``grain_diameter`` (m)."""
    m = measure_surface(read_surface(path, spacing), grain_diameter, measures, prep)
    # as measure FILE would write it: the same summary either way
    return _surface(Path(path).name, to_jsonable(measured_summary(m, __version__)),
                    m.height_map.heights)


def is_surface_file(path: str | os.PathLike) -> bool:
    """Whether ``path`` names a surface file (by its suffix), not a folder."""
    return Path(path).suffix.lower() in FORMATS and not Path(path).is_dir()


def surfaces_of(paths, grain_diameter: float, measures: MeasureSettings = MeasureSettings(),
                prep: PreprocessSettings = PreprocessSettings(), spacing: float | None = None,
                diameter_of_folder: bool = False) -> list[ComparedSurface]:
    """The surfaces of ``paths``: output folders of ``run`` or ``measure`` as they are,
    surface files measured as ``measure FILE`` does for grains of ``grain_diameter``
    (m; with ``diameter_of_folder``, that of the first folder among ``paths`` instead)."""
    folders = {p: surface_from_output(p) for p in paths if Path(p).is_dir()}
    if diameter_of_folder and folders:
        grain_diameter = next(iter(folders.values())).grain_diameter
    out = []
    for p in paths:
        if p not in folders and not is_surface_file(p):
            raise ValueError(f"{p}: neither an output folder of run or measure nor a "
                             "surface file")
        out.append(folders[p] if p in folders else
                   surface_from_file(p, grain_diameter, measures, prep, spacing))
    return out


def compare_surfaces(a: ComparedSurface, b: ComparedSurface) -> list[ComparisonRow]:
    """Every measure of :data:`COMPARED_MEASURES` for both surfaces."""
    return [ComparisonRow(measure=name, unit=unit, a=_value(a.summary, sec, key),
                          b=_value(b.summary, sec, key))
            for sec, key, name, unit in COMPARED_MEASURES]
