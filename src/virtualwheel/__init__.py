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

Names are loaded on first use, so ``import virtualwheel`` itself does no work.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

_EXPORTS = {
    "parse_marking": "spec", "WheelSpec": "spec",
    "mix_of": "mix", "Mix": "mix", "MouldSettings": "mix",
    "Recipe": "grains", "GrainSizeDistribution": "grains",
    "pour": "packing", "PackingSettings": "packing", "PackingResult": "packing",
    "press": "compression", "CompressionSettings": "compression",
    "CompressionResult": "compression", "Snapshot": "compression",
    "fire": "firing", "FiringSettings": "firing", "FiredBody": "firing",
    "dress": "dressing", "DressingSettings": "dressing", "DressedBody": "dressing",
    "measure": "evaluation", "MeasureSettings": "evaluation", "WheelMeasures": "evaluation",
    "read_surface": "states.topography", "MeasuredSurface": "surface",
    "measure_surface": "measured", "SurfaceMeasures": "measured",
    "run": "pipeline", "run_press": "pipeline", "PressJob": "pipeline",
    "PressOutcome": "pipeline", "WheelOutcome": "pipeline",
    "RunConfig": "config", "load_config": "config", "with_overrides": "config",
    "measured_summary": "schema",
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
