"""Small pure functions of sphere geometry (SI units)."""

from __future__ import annotations

import numpy as np

__all__ = ["sphere_volume", "sphere_volume_below", "touching_pairs"]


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


def touching_pairs(positions: np.ndarray, radii: np.ndarray, reach: float = 0.0
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (M, 2), i < j, of overlapping spheres and their centre distances (m); with
    ``reach`` > 0, of spheres whose gap is below ``reach`` x their mean radius."""
    from scipy.spatial import cKDTree

    if len(radii) < 2:
        return np.zeros((0, 2), np.int64), np.zeros(0)
    tree = cKDTree(positions)
    pairs = tree.query_pairs((2.0 + reach) * float(radii.max()),
                             output_type="ndarray").astype(np.int64)
    r = np.linalg.norm(positions[pairs[:, 0]] - positions[pairs[:, 1]], axis=1)
    touch = r < (radii[pairs[:, 0]] + radii[pairs[:, 1]]) * (1.0 + 0.5 * reach)
    pairs, r = pairs[touch], r[touch]
    o = np.lexsort((pairs[:, 1], pairs[:, 0]))
    return pairs[o], r[o]
