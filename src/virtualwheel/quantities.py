"""Quantities written with units, as in configuration files: ``"0.1 mm"``, ``"300 mm/min"``,
``"20 h"``, ``"35 N/mm²"``, ``"10 %"``.

Each setting has a kind (length, time, ...); a text is a number followed by one
of the units of its kind, converted to SI. The table is small on purpose: it
holds the units a grinding engineer writes, and a unit that does not fit the kind
is an error that lists those that do. (A general unit library would read ``h`` as
Planck's constant.)
"""

from __future__ import annotations

import math
import re

from .units import CM, HOUR, MINUTE, MM, N_PER_MM2, PSI

__all__ = ["QuantityError", "UNITS", "parse_quantity", "format_quantity"]


class QuantityError(ValueError):
    """A quantity that is not a number with a unit of the expected kind."""


UNITS: dict[str, dict[str, float]] = {
    "length": {"m": 1.0, "cm": CM, "mm": MM, "um": 1e-6, "µm": 1e-6},
    "time": {"s": 1.0, "min": MINUTE, "h": HOUR},
    "speed": {"m/s": 1.0, "mm/s": MM, "mm/min": MM / MINUTE, "m/min": 1.0 / MINUTE},
    "rate": {"1/s": 1.0},
    "pressure": {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9, "N/mm²": N_PER_MM2,
                 "N/mm2": N_PER_MM2, "psi": PSI, "PSI": PSI},
    "density": {"kg/m³": 1.0, "kg/m3": 1.0, "g/cm³": 1e3, "g/cm3": 1e3},
    "percent": {"%": 1.0},
    "fraction": {"%": 0.01},
}
"""Units of each kind and their factor to the stored value (SI; for ``percent`` the
stored value is the number of percent, for ``fraction`` the ratio)."""

_NUMBER = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(\S*)\s*$")


def parse_quantity(value: object, kind: str, what: str = "value") -> float:
    """``value`` (a text such as ``"0.1 mm"``) in the stored unit of ``kind``."""
    units = UNITS[kind]
    if isinstance(value, bool) or not isinstance(value, (str, int, float)):
        raise QuantityError(f"{what}: expected a quantity such as {example(kind)!r}, "
                            f"got {value!r}")
    if isinstance(value, (int, float)):
        raise QuantityError(f"{what}: {value!r} needs a unit, e.g. {example(kind)!r} "
                            f"(units: {', '.join(units)})")
    m = _NUMBER.match(value)
    if not m:
        raise QuantityError(f"{what}: {value!r} is not a number with a unit, e.g. "
                            f"{example(kind)!r}")
    number, unit = float(m.group(1)), m.group(2)
    if unit not in units:
        hint = "no unit" if not unit else f"unit {unit!r}"
        raise QuantityError(f"{what}: {hint} does not fit a {kind}: expected one of "
                            f"{', '.join(units)}")
    if not math.isfinite(number):
        raise QuantityError(f"{what}: {value!r} is not finite")
    return number * units[unit]


DISPLAY = {"length": "mm", "time": "h", "speed": "mm/min", "rate": "1/s", "pressure": "N/mm²",
           "density": "g/cm³", "percent": "%", "fraction": "%"}
"""The unit each kind is shown in: the paper's units."""


def format_quantity(stored: float, kind: str, unit: str | None = None) -> str:
    """The text of a stored value in ``unit`` (default: the kind's display unit)."""
    unit = unit or DISPLAY[kind]
    return f"{stored / UNITS[kind][unit]:.10g} {unit}"


def example(kind: str) -> str:
    return {"length": "0.1 mm", "time": "20 h", "speed": "300 mm/min", "rate": "5 1/s",
            "pressure": "35 N/mm²", "density": "3.95 g/cm³", "percent": "10 %",
            "fraction": "49 %"}[kind]
