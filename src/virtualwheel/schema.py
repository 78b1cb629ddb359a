"""The results schema: every result of a stage as a named field with its unit.

One table of fields per kind of result. A field has a key (the unit is its suffix:
``_mm``, ``_n``, ``_psi``, ``_percent``, ``_per_cm2``; none for a pure number), a
name for people, the unit, and how it is read off the typed result (SI inside, the
paper's units here). Everything that writes or reads results by name goes through
this module: ``summary.json`` of ``run`` and ``measure`` (:func:`wheel_summary`,
:func:`measured_summary`), the study's table (:func:`wheel_rows`), ``fire`` and
``dress`` (:func:`firing_record`, :func:`dressing_record`), ``compare``
(:data:`LAYER_FIELDS`, :data:`AREAL_FIELDS`) and the findings (the keys).

A key means one thing everywhere: the summary groups the fields by section
(``compression``, ``firing``, ``dressing``, ``body``, each surface depth, ``areal``),
a table row holds them side by side, and no key is in two sections.

Adding a measure: compute it in its stage (a property of the result), add a field
here, test it; the summary, the study table, ``compare`` and the Python API's
``to_dict`` / ``to_frame`` then carry it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from .measuring.areal import ArealParameters
from .states.snapshot import Snapshot
from .core_readings import CORE_CRITERIA
from .dressing import DressedBody, ParticleState
from .measuring.wheel import WheelMeasures
from .firing import FiredBody
from .geometry import sphere_volume
from .grinding.stage import GrindingResult
from .measuring.measured_surface import SurfaceMeasures
from .measuring.layers import LayerMeasures
from .units import CM, MM, N_PER_MM2, PSI, UM

__all__ = ["Field", "LayerView", "StudyPoint", "POINT_FIELDS", "DERIVED_FIELDS", "point_record", "PRESS_FIELDS", "CURVE_FIELDS", "READING_FIELDS",
           "MIX_FIELDS", "mix_record", "press_record", "curve_columns", "reading_records", "COMPRESSION_FIELDS", "FIRING_FIELDS", "DRESSING_FIELDS",
           "BODY_FIELDS", "LAYER_FIELDS", "AREAL_FIELDS", "GRINDING_FIELDS", "SECTIONS",
           "ALL_FIELDS", "grinding_record",
           "PROTRUSION_BINS", "record", "compression_record", "firing_record",
           "dressing_record", "body_record", "layer_record", "areal_record", "wheel_summary",
           "wheel_rows", "measured_summary", "field", "fields_table"]

PROTRUSION_BINS = 20
"""Bins of the protrusion height histogram in the summary, over 0 ... surface depth."""
M_TO_UM = 1e6
"""Micrometres in a metre (the areal parameters' unit)."""


@dataclass(frozen=True)
class Field:
    """One named result: ``get`` reads it (in ``unit``) off the typed result."""

    key: str
    name: str
    unit: str  # the paper's unit; "1" for a pure number, "" for a text
    get: Callable[[Any], Any]


@dataclass(frozen=True)
class LayerView:
    """What a surface layer's fields read: the layer, the sample's mean grain
    diameter (m) and the layer's mean bonding force (N; None for a measured surface)."""

    layer: LayerMeasures
    grain_diameter: float
    bonding: float | None = None


def _mean_diameter(snap: Snapshot) -> float:
    """The sample's mean grain diameter, as the measures compute it (m)."""
    return 2.0 * float(np.mean(snap.grain_radii))


def _initial_neck_share(f: FiredBody) -> float | None:
    if not len(f.necks):
        return None
    r = f.snapshot.radii
    return float(np.mean(f.initial_neck_radii / np.minimum(r[f.necks[:, 0]], r[f.necks[:, 1]])))


COMPRESSION_FIELDS: tuple[Field, ...] = (
    Field("label", "snapshot", "", lambda s: s.label),
    Field("compression_percent", "compression", "%", lambda s: s.compression_percent),
    Field("requested_percent", "level asked for", "%", lambda s: s.requested_percent),
    Field("requested_of_max_percent", "level asked for, of the maximum", "%",
          lambda s: s.requested_of_max_percent),
    Field("pressure_n_mm2", "pressure", "N/mm²", lambda s: s.pressure / N_PER_MM2),
    Field("pressure_psi", "pressure", "PSI", lambda s: s.pressure / PSI),
    Field("particle_count", "particles", "1", lambda s: s.count),
    Field("mould_side_mm", "mould side", "mm", lambda s: s.side / MM),
    Field("inertial_number", "inertial number of the press", "1", lambda s: s.inertial_number),
    Field("kinetic_to_elastic_energy", "kinetic / elastic energy of the bed", "1",
          lambda s: s.kinetic_ratio),
    Field("relaxation_steps", "relaxation steps at the held plate", "1",
          lambda s: s.relaxation_steps),
    Field("contacts", "contacts in the bed", "1", lambda s: int(len(s.contacts))),
    Field("bed_grain_fraction_percent", "grain volume / mould volume below the plate", "%",
          lambda s: 100.0 * float(np.sum(sphere_volume(s.grain_radii)))
          / (s.side ** 2 * s.plate_height)),
)
"""A pressed snapshot (:class:`~virtualwheel.compression.Snapshot`)."""

FIRING_FIELDS: tuple[Field, ...] = (
    Field("mean_bonding_strength_n", "body bonding strength (mean over the fired body)", "N",
          lambda f: float(np.mean(f.bonding_force))),
    Field("neck_growth_factor", "neck growth a/a0", "1", lambda f: f.growth_factor),
    Field("necks", "necks", "1", lambda f: int(len(f.necks))),
    Field("mean_necks_per_particle", "necks per particle", "1",
          lambda f: float(np.mean(f.neck_counts()))),
    Field("mean_initial_neck_radius_of_r", "initial neck radius / smaller radius", "1",
          _initial_neck_share),
    Field("mean_neck_radius_mm", "neck radius", "mm",
          lambda f: float(np.mean(f.neck_radii)) / MM if len(f.necks) else None),
    Field("clipped_necks", "necks clipped at the smaller radius", "1", lambda f: f.clipped_necks),
    Field("limited_particles", "particles whose neck growth was limited", "1",
          lambda f: f.limited_particles),
    Field("limited_necks", "necks grown less for that", "1", lambda f: f.limited_necks),
    Field("bridged_necks", "necks bridging a gap", "1", lambda f: f.bridged_necks),
    Field("raised_necks", "necks raised to the bridge's size", "1", lambda f: f.raised_necks),
    Field("mass_balance_residual", "mass balance residual", "1",
          lambda f: f.mass_balance_residual),
    Field("mean_radius_change_percent", "radius change in firing", "%",
          lambda f: 100.0 * float(np.mean(f.radii / f.snapshot.radii - 1.0))),
    Field("mean_fired_radius_mm", "fired particle radius", "mm",
          lambda f: float(np.mean(f.radii)) / MM),
)
"""A fired body (:class:`~virtualwheel.firing.FiredBody`)."""

def _pressure(value: float | None, unit: float) -> float | None:
    return None if value is None else value / unit


def _max_floor_pressure(o) -> float | None:
    """Pa: the floor's pressure at the record where the press stopped at its maximum."""
    c = o.compression
    if c.max_feasible_percent is None:
        return None
    return float(c.record.floor_force[-1]) / (c.side * c.side)


def _under_load(o) -> float | None:
    rec = o.compression.record
    loaded = rec.pressure > 0.01 * max(float(rec.pressure.max()), 1e-300)
    return float(rec.inertial_number[loaded].max()) if np.any(loaded) else None


MIX_FIELDS: tuple[Field, ...] = (
    Field("grain_d_mean_mm", "mean grain diameter of the distribution", "mm",
          lambda m: m.grains.d_mean / MM),
    Field("grain_sigma_mm", "spread of the grain diameters", "mm", lambda m: m.grains.sigma / MM),
    Field("grain_d_min_mm", "smallest grain diameter", "mm", lambda m: m.grains.d_min / MM),
    Field("grain_d_max_mm", "largest grain diameter", "mm", lambda m: m.grains.d_max / MM),
    Field("grain_size_source", "where the grain sizes come from", "", lambda m: m.grains.source),
    Field("particle_d_mean_mm", "mean particle diameter (grain and bond shell)", "mm",
          lambda m: m.mean_particle_diameter / MM),
    Field("particle_density_kg_m3", "particle density", "kg/m³", lambda m: m.particle_density),
    Field("bond_youngs_modulus_pa", "bond's Young's modulus", "Pa",
          lambda m: m.bond.youngs_modulus),
    Field("wall_youngs_modulus_pa", "walls' Young's modulus", "Pa",
          lambda m: m.wall.youngs_modulus),
    Field("wall_poisson_ratio", "walls' Poisson ratio", "1", lambda m: m.wall.poisson_ratio),
    Field("particle_share_of_wall_approach", "particle's share of a wall approach", "1",
          lambda m: m.law.particle_share_against_wall),
)
"""The composite particles of a sample (:class:`~virtualwheel.mix.Mix`)."""

PRESS_FIELDS: tuple[Field, ...] = (
    Field("inserted", "particles inserted", "1", lambda o: o.packing.inserted),
    Field("removed_above_fill_height", "particles removed above the fill height", "1",
          lambda o: o.packing.removed),
    Field("bed_height_h0_mm", "bed height at first contact h0", "mm",
          lambda o: o.compression.h0 / MM),
    Field("poured_packing_fraction", "poured packing fraction", "1",
          lambda o: o.packing.packing_fraction),
    Field("pour_time_s", "simulated time of the pour", "s", lambda o: o.packing.pour_time),
    Field("pour_steps", "steps of the pour", "1", lambda o: o.packing.pour_steps),
    Field("drain_steps", "steps of the drain", "1", lambda o: o.packing.drain_steps),
    Field("core_criterion", "reading of the stop criterion", "",
          lambda o: o.compression.settings.core_criterion),
    Field("stop_reason", "what stopped the press", "", lambda o: o.compression.stop_reason),
    Field("max_feasible_compression_percent", "maximum feasible compression", "%",
          lambda o: o.compression.max_feasible_percent),
    Field("pressure_at_max_n_mm2", "plate pressure at the maximum", "N/mm²",
          lambda o: _pressure(o.compression.max_feasible_pressure, N_PER_MM2)),
    Field("pressure_at_max_psi", "plate pressure at the maximum", "PSI",
          lambda o: _pressure(o.compression.max_feasible_pressure, PSI)),
    Field("floor_pressure_at_max_psi", "floor pressure at the maximum", "PSI",
          lambda o: _pressure(_max_floor_pressure(o), PSI)),
    Field("final_compression_percent", "compression at the press's end", "%",
          lambda o: float(o.compression.record.compression_percent[-1])),
    Field("final_pressure_n_mm2", "plate pressure at the press's end", "N/mm²",
          lambda o: float(o.compression.record.pressure[-1] / N_PER_MM2)),
    Field("inertial_number_max_under_load", "largest inertial number under load", "1",
          _under_load),
    Field("time_step_s", "time step of the press", "s", lambda o: o.compression.time_step),
    Field("press_steps", "steps of the press", "1", lambda o: o.compression.steps),
    Field("pairs_alone_compression_percent",
          "under all: where particle pairs alone pass the share", "%",
          lambda o: o.compression.pairs_alone_percent),
    Field("pairs_alone_pressure_n_mm2", "plate pressure there", "N/mm²",
          lambda o: _pressure(o.compression.pairs_alone_pressure, N_PER_MM2)),
    Field("pairs_alone_pressure_psi", "plate pressure there", "PSI",
          lambda o: _pressure(o.compression.pairs_alone_pressure, PSI)),
)
"""A pour and press (:class:`~virtualwheel.pipeline.PressOutcome`): ``press.json``'s
results, the study's press columns."""

PRESS_ROW_KEYS = ("max_feasible_compression_percent", "pressure_at_max_psi",
                  "pairs_alone_compression_percent", "poured_packing_fraction")
"""The press's fields every row of a study's table carries beside its point's."""
STUDY_CURVE_KEYS = ("compression_percent", "pressure_psi", "pressure_n_mm2")
"""The press curve's columns a study keeps (curves.parquet)."""

BED_KEYS = ("particle_count", "mould_side_mm")
"""The press's bed, read off its last snapshot (fields of the compression section)."""

CURVE_FIELDS: tuple[Field, ...] = (
    Field("time_s", "time since the press started", "s", lambda r: r.time),
    Field("plate_height_mm", "plate height", "mm", lambda r: r.plate_height / MM),
    Field("compression_percent", "compression", "%", lambda r: r.compression_percent),
    Field("plate_speed_mm_s", "plate speed", "mm/s", lambda r: r.plate_speed / MM),
    Field("plate_force_n", "plate force", "N", lambda r: r.plate_force),
    Field("floor_force_n", "floor force", "N", lambda r: r.floor_force),
    Field("pressure_n_mm2", "plate pressure", "N/mm²", lambda r: r.pressure / N_PER_MM2),
    Field("pressure_psi", "plate pressure", "PSI", lambda r: r.pressure / PSI),
    Field("inertial_number", "inertial number", "1", lambda r: r.inertial_number),
    Field("core_contact_share_percent", "the criterion's reading", "%",
          lambda r: 100.0 * r.core_share),
    Field("pair_core_contact_share_percent", "share of particles reached by pairs", "%",
          lambda r: 100.0 * r.pair_core_share),
    Field("max_overlap_ratio", "largest overlap / radius", "1", lambda r: r.max_overlap_ratio),
    Field("kinetic_to_elastic_energy", "kinetic / elastic energy of the bed", "1",
          lambda r: r.kinetic_ratio),
) + tuple(Field(f"reading_{c.replace('-', '_')}_percent", f"reading {c} of the criterion",
                "%", lambda r, k=k: 100.0 * r.readings[:, k])
          for k, c in enumerate(CORE_CRITERIA))
"""The press curve's columns (:class:`~virtualwheel.compression.CompressionRecord`):
``compression.csv``, a table, not a section."""

READING_FIELDS: tuple[Field, ...] = (
    Field("criterion", "reading of the stop criterion", "", lambda r: r.criterion),
    Field("compression_percent", "where it first passed the share", "%",
          lambda r: r.compression_percent),
    Field("plate_pressure_psi", "plate pressure there", "PSI", lambda r: r.plate_pressure / PSI),
    Field("floor_pressure_psi", "floor pressure there", "PSI", lambda r: r.floor_pressure / PSI),
    Field("mean_pressure_psi", "mean of plate and floor", "PSI", lambda r: r.mean_pressure / PSI),
)
"""One reading's stop (:class:`~virtualwheel.compression.ReadingStop`): the entries of
``press.json``'s ``reading_stops``, a table, not a section."""

DRESSING_FIELDS: tuple[Field, ...] = (
    Field("dressing_depth_mm", "dressing depth", "mm", lambda d: d.depth / MM),
    Field("dressing_depth_of_d_mean_percent", "dressing depth / mean grain diameter", "%",
          lambda d: 100.0 * d.depth / _mean_diameter(d.fired.snapshot)),
    Field("dresser_force_n", "dresser's tangential force F_t", "N", lambda d: d.dresser_force),
    Field("top_height_mm", "top before dressing", "mm", lambda d: d.top_height / MM),
    Field("cut_height_mm", "dresser's cut height (the thread's valleys)", "mm",
          lambda d: d.cut_height / MM),
    Field("thread_height_um", "diamond's thread height (0: flat cut)", "µm",
          lambda d: d.thread.height / UM),
    Field("dresser_overlap_ratio", "overlap ratio b_d / f_d (NaN: flat cut)", "1",
          lambda d: d.overlap_ratio),
) + tuple(Field(f"particles_{s.name.lower()}", f"particles {s.name.lower().replace('_', ' ')}",
                "1", lambda d, s=s: d.count(s)) for s in ParticleState)
"""A dressed body (:class:`~virtualwheel.dressing.DressedBody`)."""

BODY_FIELDS: tuple[Field, ...] = (
    Field("grain_fraction_percent", "grain fraction", "%", lambda m: 100.0 * m.fractions.grain),
    Field("bond_fraction_percent", "bond fraction", "%", lambda m: 100.0 * m.fractions.bond),
    Field("pore_fraction_percent", "pore fraction", "%", lambda m: 100.0 * m.fractions.pore),
    Field("structure_number", "structure number", "1", lambda m: m.fractions.structure_number),
    Field("mean_grain_diameter_mm", "mean grain diameter", "mm",
          lambda m: m.mean_grain_diameter / MM),
)
"""The whole measured body (:class:`~virtualwheel.measuring.wheel.WheelMeasures`)."""

LAYER_FIELDS: tuple[Field, ...] = (
    Field("surface_depth_mm", "surface depth", "mm", lambda v: v.layer.surface_depth / MM),
    Field("surface_height_mm", "surface height z_s", "mm", lambda v: v.layer.surface_height / MM),
    Field("bond_level_mm", "bond level z_b", "mm", lambda v: v.layer.bond_level / MM),
    Field("static_grain_count", "static grain count", "1", lambda v: v.layer.grain_count),
    Field("static_grain_count_per_cm2", "static grain count", "1/cm²",
          lambda v: v.layer.grains_per_area * CM ** 2),
    Field("mean_protrusion_mm", "mean protrusion height", "mm",
          lambda v: v.layer.mean_protrusion / MM),
    Field("mean_protrusion_of_d_mean", "mean protrusion / mean grain diameter", "1",
          lambda v: v.layer.mean_protrusion / v.grain_diameter),
    Field("median_protrusion_mm", "median protrusion height", "mm",
          lambda v: float(np.median(v.layer.protrusion)) / MM if v.layer.grain_count else None),
    Field("protrusion_spread_mm", "protrusion height spread (standard deviation)", "mm",
          lambda v: v.layer.protrusion_spread / MM),
    Field("mean_pore_volume_mm3", "mean effective pore volume", "mm³",
          lambda v: v.layer.mean_pore_volume / MM ** 3),
    Field("total_pore_volume_mm3_per_mm2", "total effective pore volume", "mm³/mm²",
          lambda v: v.layer.total_pore_volume_per_area / MM),
    Field("surface_bonding_strength_n", "surface bonding strength", "N", lambda v: v.bonding),
)
"""One surface layer (:class:`LayerView`)."""

AREAL_FIELDS: tuple[Field, ...] = (
    Field("Sa_um", "Sa", "µm", lambda a: a.Sa * M_TO_UM),
    Field("Sq_um", "Sq", "µm", lambda a: a.Sq * M_TO_UM),
    Field("Sp_um", "Sp", "µm", lambda a: a.Sp * M_TO_UM),
    Field("Sv_um", "Sv", "µm", lambda a: a.Sv * M_TO_UM),
    Field("Sz_um", "Sz", "µm", lambda a: a.Sz * M_TO_UM),
    Field("Ssk", "Ssk", "1", lambda a: a.Ssk),
    Field("Sku", "Sku", "1", lambda a: a.Sku),
    Field("Sdq", "Sdq (central differences)", "1", lambda a: a.Sdq),
    Field("Sdr_percent", "Sdr (central differences)", "%", lambda a: a.Sdr),
    Field("Sdq_forward", "Sdq (forward differences, as metrology software)", "1",
          lambda a: a.Sdq_forward),
    Field("Sdr_triangles_percent", "Sdr (triangulated area, as metrology software)", "%",
          lambda a: a.Sdr_triangles),
    Field("Sk_um", "Sk", "µm", lambda a: a.Sk * M_TO_UM),
    Field("Spk_um", "Spk", "µm", lambda a: a.Spk * M_TO_UM),
    Field("Svk_um", "Svk", "µm", lambda a: a.Svk * M_TO_UM),
    Field("Smr1_percent", "Smr1", "%", lambda a: a.Smr1),
    Field("Smr2_percent", "Smr2", "%", lambda a: a.Smr2),
)
"""ISO 25178-2 parameters (:class:`~virtualwheel.measuring.areal.ArealParameters`)."""

GRINDING_FIELDS: tuple[Field, ...] = (
    Field("equivalent_chip_thickness_um", "equivalent chip thickness h_eq", "µm",
          lambda g: g.equivalent_chip_thickness * M_TO_UM),
    Field("Ra_um", "Ra across the grinding direction", "µm", lambda g: g.roughness.Ra * M_TO_UM),
    Field("Rq_um", "Rq", "µm", lambda g: g.roughness.Rq * M_TO_UM),
    Field("Rz_um", "Rz", "µm", lambda g: g.roughness.Rz * M_TO_UM),
    Field("Rt_um", "Rt", "µm", lambda g: g.roughness.Rt * M_TO_UM),
    Field("cutoff_mm", "cut-off lambda_c used", "mm", lambda g: g.roughness.cutoff / MM),
    Field("iso_cutoff_mm", "cut-off ISO 4288 asks for", "mm", lambda g: g.iso_cutoff / MM),
    Field("profiles", "profiles averaged", "1", lambda g: g.roughness.profiles),
    Field("workpiece_Sa_um", "workpiece Sa", "µm", lambda g: g.areal.Sa * M_TO_UM),
    Field("workpiece_Sq_um", "workpiece Sq", "µm", lambda g: g.areal.Sq * M_TO_UM),
    Field("workpiece_Sz_um", "workpiece Sz", "µm", lambda g: g.areal.Sz * M_TO_UM),
    Field("kinematic_cutting_edges_per_mm2", "kinematic cutting-edge count", "1/mm²",
          lambda g: g.kinematic_edges_per_area * MM ** 2),
    Field("active_grains", "grains that cut", "1", lambda g: g.surface.active_grains),
    Field("wheel_grains", "grains within the depth of cut on the wheel", "1",
          lambda g: g.wheel.count),
    Field("cutting_passes", "passes that cut", "1", lambda g: len(g.surface.chip_thickness)),
    Field("mean_chip_thickness_um", "mean undeformed chip thickness", "µm",
          lambda g: g.mean_chip_thickness * M_TO_UM),
    Field("max_chip_thickness_um", "largest undeformed chip thickness", "µm",
          lambda g: g.max_chip_thickness * M_TO_UM),
    Field("wheel_copies", "copies of the sample round the wheel", "1", lambda g: g.wheel.copies),
)
"""A ground workpiece (:class:`~virtualwheel.grinding.stage.GrindingResult`)."""

@dataclass(frozen=True)
class StudyPoint:
    """Which point of a study a table row is."""

    grit: int
    seed: int
    marking: str
    level_of_max: float  # % of the maximum feasible compression
    dressing: str  # the depth as the study names it ("10 %", "0.1 mm")
    maps_file: str | None = None  # the point's maps in the study's cache


POINT_FIELDS: tuple[Field, ...] = (
    Field("grit", "grit", "1", lambda p: p.grit),
    Field("seed", "seed", "1", lambda p: p.seed),
    Field("marking", "marking", "", lambda p: p.marking),
    Field("level_of_max_percent", "compression level, of the maximum feasible", "%",
          lambda p: p.level_of_max),
    Field("dressing", "dressing depth as asked", "", lambda p: p.dressing),
    Field("maps_file", "the point's maps in the study's cache", "", lambda p: p.maps_file),
)
"""A study's point (:class:`StudyPoint`): the first columns of results.parquet."""


def _derived(_) -> None:
    raise TypeError("a derived column: the study's figures compute it from the table")


DERIVED_FIELDS: tuple[Field, ...] = (
    Field("bonding_of_max_percent", "bonding strength / its value at the maximum", "%",
          _derived),
    Field("depth_percent", "dressing depth as a number, % of the mean grain diameter", "%",
          _derived),
    Field("surface_depth_definition", "which surface depth a row measures", "", _derived),
)
"""Columns computed from other columns: by the study's figures from its table, and
the surface depth's name, which :func:`wheel_rows` writes beside each layer's fields."""

SECTIONS: dict[str, tuple[Field, ...]] = {
    "point": POINT_FIELDS, "derived": DERIVED_FIELDS,
    "mix": MIX_FIELDS, "press": PRESS_FIELDS, "compression": COMPRESSION_FIELDS, "firing": FIRING_FIELDS, "dressing": DRESSING_FIELDS,
    "body": BODY_FIELDS, "layer": LAYER_FIELDS, "areal": AREAL_FIELDS,
    "grinding": GRINDING_FIELDS}
"""The schema's sections; ``layer`` is the section of each surface depth."""
ALL_FIELDS: dict[str, Field] = {f.key: f for fields in SECTIONS.values() for f in fields}
"""Every field by its key (the keys are unique across the sections: tested)."""


def field(key: str) -> Field:
    """The field of ``key``; a KeyError naming the key where the schema has none."""
    try:
        return ALL_FIELDS[key]
    except KeyError:
        raise KeyError(f"the results schema has no field {key!r}") from None


def record(fields: tuple[Field, ...], result) -> dict:
    """``{key: value}`` of ``fields`` read off ``result``."""
    return {f.key: f.get(result) for f in fields}


def point_record(point: StudyPoint) -> dict:
    return record(POINT_FIELDS, point)


def compression_record(snap: Snapshot) -> dict:
    return record(COMPRESSION_FIELDS, snap)


def mix_record(mix) -> dict:
    return record(MIX_FIELDS, mix)


def press_record(outcome) -> dict:
    """A press's results (:class:`~virtualwheel.pipeline.PressOutcome`): its bed's
    particle count and mould side, then the press section."""
    final = outcome.compression.snapshots[-1]
    bed = {f.key: f.get(final) for f in COMPRESSION_FIELDS if f.key in BED_KEYS}
    return {**bed, **record(PRESS_FIELDS, outcome)}


def curve_columns(rec) -> dict[str, np.ndarray]:
    """The press curve as columns (compression.csv)."""
    return record(CURVE_FIELDS, rec)


def reading_records(stops) -> list[dict]:
    """Every reading's stop (press.json's reading_stops)."""
    return [record(READING_FIELDS, r) for r in stops]


def firing_record(fired: FiredBody) -> dict:
    return record(FIRING_FIELDS, fired)


def dressing_record(dressed: DressedBody) -> dict:
    return record(DRESSING_FIELDS, dressed)


def body_record(m: WheelMeasures) -> dict:
    return record(BODY_FIELDS, m)


def areal_record(a: ArealParameters) -> dict:
    return record(AREAL_FIELDS, a)


def grinding_record(g: GrindingResult) -> dict:
    return record(GRINDING_FIELDS, g)


def layer_record(lay: LayerMeasures, grain_diameter: float, bonding: float | None = None,
                 histogram: bool = False) -> dict:
    """One surface layer's fields; with ``histogram`` also its protrusion histogram."""
    out = record(LAYER_FIELDS, LayerView(lay, grain_diameter, bonding))
    if histogram:
        counts, edges = np.histogram(lay.protrusion, bins=PROTRUSION_BINS,
                                     range=(0.0, lay.surface_depth))
        out["protrusion_histogram"] = {"edges_mm": edges / MM, "counts": counts}
    return out


def _depth_curve(curve: tuple[np.ndarray, np.ndarray]) -> dict:
    return {"depth_mm": curve[0] / MM, "grains_per_cm2": curve[1] * CM ** 2}


def _layers(m: WheelMeasures, histogram: bool) -> dict[str, dict]:
    return {name: layer_record(lay, m.mean_grain_diameter, m.surface_bonding_strength[name],
                               histogram) for name, lay in m.layers.items()}


def _region(region: tuple[int, int, int, int], hm) -> dict:
    """Where on the map the areal parameters are computed (surface.x3p holds it)."""
    i0, i1, j0, j1 = region
    return {"x_from_mm": i0 * hm.dx / MM, "x_to_mm": i1 * hm.dx / MM,
            "y_from_mm": j0 * hm.dy / MM, "y_to_mm": j1 * hm.dy / MM,
            "nodes_x": i1 - i0, "nodes_y": j1 - j0}


def wheel_summary(snapshot: Snapshot, fired: FiredBody, dressed: DressedBody,
                  m: WheelMeasures) -> dict:
    """The measures of a simulated sample by section, as ``summary.json`` holds them."""
    hm = m.height_map
    return {
        "compression": compression_record(snapshot),
        "firing": firing_record(fired),
        "dressing": dressing_record(dressed),
        "body": body_record(m),
        **_layers(m, histogram=True),
        "areal": areal_record(m.areal),
        "height_map": {"spacing_mm": hm.spacing / MM, "nodes_x": hm.shape[1],
                       "nodes_y": hm.shape[0], "uncovered_nodes": m.uncovered_nodes,
                       "evaluated_region": _region(m.evaluated_region, hm)},
        "grain_count_against_depth": _depth_curve(m.depth_curve),
    }


DEPTH_NAME = "surface_depth_definition"
"""The column of a table row's surface depth (:data:`DERIVED_FIELDS`)."""


def wheel_rows(snapshot: Snapshot, fired: FiredBody, dressed: DressedBody,
               m: WheelMeasures) -> list[dict]:
    """The sample as table rows, one per surface depth definition (the study's table)."""
    common = {**compression_record(snapshot), **firing_record(fired),
              **dressing_record(dressed), **body_record(m), **areal_record(m.areal)}
    return [{**common, DEPTH_NAME: name, **lay}
            for name, lay in _layers(m, histogram=False).items()]


def measured_summary(m: SurfaceMeasures, version: str) -> dict:
    """The measures of a measured surface, as its ``summary.json`` holds them."""
    hm = m.height_map
    return {
        "virtualwheel_version": version,
        "source": m.source,
        "grain_diameter_mm": m.grain_diameter / MM,
        "measured_fraction_percent": 100.0 * m.measured_fraction,
        "preparation": [{"step": s.name, "detail": s.detail, "nodes": s.nodes_changed}
                        for s in m.steps],
        "grains_found": m.tips.count,
        "height_map": {"spacing_mm": hm.dx / MM, "spacing_y_mm": hm.dy / MM,
                       "nodes_x": hm.shape[1], "nodes_y": hm.shape[0],
                       "area_mm2": hm.area / MM ** 2},
        **{name: layer_record(lay, m.grain_diameter, None, histogram=True)
           for name, lay in m.layers.items()},
        "areal": areal_record(m.areal),
        "grain_count_against_depth": _depth_curve(m.depth_curve),
    }


def fields_table() -> str:
    """Every field as a Markdown table (section, key, unit, name): docs/outputs.md."""
    lines = ["| section | key | unit | what |", "|---|---|---|---|"]
    tables = {**SECTIONS, "press curve (compression.csv)": CURVE_FIELDS,
              "reading stops (press.json)": READING_FIELDS}
    for section, fields in tables.items():
        where = "each surface depth" if section == "layer" else section
        lines += [f"| {where} | `{f.key}` | {f.unit or 'text'} | {f.name} |" for f in fields]
    return "\n".join(lines)
