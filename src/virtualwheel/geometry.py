"""Small pure functions of sphere geometry (SI units)."""

from __future__ import annotations

import numpy as np

__all__ = ["sphere_volume", "sphere_volume_below"]


def sphere_volume(r: np.ndarray | float) -> np.ndarray | float:
    """(4/3) pi r³."""
    return 4.0 / 3.0 * np.pi * np.asarray(r) ** 3


def sphere_volume_below(z: np.ndarray, r: np.ndarray, plane: float) -> np.ndarray:
    """Volume of each sphere (centre height ``z``, radius ``r``) below z = ``plane``.

    A cap of height t = plane - (z - r) has volume pi t² (3 r - t) / 3.
    """
    z = np.asarray(z, dtype=float)
    r = np.asarray(r, dtype=float)
    t = np.clip(plane - (z - r), 0.0, 2.0 * r)
    return np.pi * t * t * (3.0 * r - t) / 3.0
