"""virtualwheel: a virtual vitrified grinding wheel.

The stages are functions on typed, frozen results (SI units inside)::

    import numpy as np
    import virtualwheel as vw

    spec = vw.parse_marking("A46K5V")                     # marking -> WheelSpec
    mix = vw.mix_of(spec)                                 # -> Mix: grains, bond, mould
    bed = vw.pour(mix, np.random.default_rng(0), vw.PackingSettings(n_edge=8))
    pressed = vw.press(bed, vw.CompressionSettings())     # -> CompressionResult
    fired = vw.fire(pressed.snapshots[-1])                # -> FiredBody
    dressed = vw.dress(fired)                             # -> DressedBody
    measures = vw.measure(dressed)                        # -> WheelMeasures

or the whole chain in one call: ``vw.run("A46K5V", n_edge=8)`` -> WheelOutcome, with
``.to_dict()`` (the summary's sections) and ``.to_frame()`` (a table row per surface
depth). A measured surface: ``vw.measure_surface(vw.read_surface(path), d)``.
Grinding with the wheel: ``vw.grind_patches([vw.patch_of_dressed(dressed)],
vw.GrindingSettings(), np.random.default_rng(0))`` -> GrindingResult.

Saved states load with ``vw.load_snapshot``, ``vw.load_fired``, ``vw.load_dressed``
(or ``vw.load_state`` for any of them); the errors a caller may catch are exported
(``MarkingError``, ``ConfigError``, ``PackingError``, ``CompressionError``, ...).
Names are loaded on first use, so ``import virtualwheel`` itself does no work; the
stub ``__init__.pyi`` gives editors and type checkers their real signatures.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

_EXPORTS = {
    "parse_marking": "spec", "WheelSpec": "spec", "MarkingError": "spec",
    "mix_of": "mix", "Mix": "mix", "MouldSettings": "mix", "UnmodelledBondError": "mix",
    "Recipe": "grains", "GrainSizeDistribution": "grains", "GrainSizeError": "grains",
    "pour": "packing", "PackingSettings": "packing", "PackingResult": "packing",
    "PackingError": "packing",
    "press": "compression", "CompressionSettings": "compression",
    "CompressionResult": "compression", "CompressionError": "compression",
    "ReadingStop": "compression", "CORE_CRITERIA": "core_readings",
    "Snapshot": "states.snapshot", "load_snapshot": "states.snapshot",
    "save_snapshot": "states.snapshot", "SnapshotFormatError": "states.snapshot",
    "fire": "firing", "FiringSettings": "firing", "FiredBody": "firing",
    "dress": "dressing", "DressingSettings": "dressing", "DressedBody": "dressing",
    "load_fired": "states.stages", "load_dressed": "states.stages",
    "load_state": "states.stages", "fired_state": "states.stages",
    "dressed_state": "states.stages",
    "measure": "measuring.wheel", "MeasureSettings": "measuring.wheel",
    "WheelMeasures": "measuring.wheel",
    "read_surface": "states.topography", "MeasuredSurface": "measuring.height_map",
    "measure_surface": "measuring.measured_surface",
    "SurfaceMeasures": "measuring.measured_surface",
    "run": "pipeline", "run_press": "pipeline", "PressJob": "pipeline",
    "PressOutcome": "pipeline", "WheelOutcome": "pipeline", "measure_state": "pipeline",
    "SurfaceOutcome": "pipeline", "GroundOutcome": "pipeline",
    "RunConfig": "config", "load_config": "config", "with_overrides": "config",
    "ConfigError": "config",
    "measured_summary": "schema",
    "DemError": "dem.errors", "LammpsUnavailableError": "dem.lammps_engine",
    "GrindingSettings": "grinding.kinematics", "grind_patches": "grinding.stage",
    "GrindingResult": "grinding.stage", "patch_of_dressed": "grinding.wheel",
    "patch_of_measured": "grinding.wheel",
}
"""Each public name and the module it lives in."""

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'virtualwheel' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
