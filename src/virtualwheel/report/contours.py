"""Contour maps of a dressed surface, like the paper's Figures 38-43."""

from __future__ import annotations

import os

import numpy as np

from ..io.atomic import atomic_path
from ..measuring.height_map import HeightMap
from ..units import MM
from .figures import subplots

__all__ = ["plot_surface_map"]


def plot_surface_map(path: str | os.PathLike, hmap: HeightMap, values: np.ndarray, label: str,
                     title: str, cmap: str = "viridis", low_percentile: float = 0.0) -> None:
    """A filled map over the sample's top face (x: grinding direction, y: wheel axis, mm);
    NaN values are left white. The colour scale starts at ``low_percentile`` of the
    values, so that a few deep holes do not wash out the surface."""
    x0, y0 = hmap.origin
    extent = (x0 / MM, (x0 + hmap.shape[1] * hmap.dx) / MM,
              y0 / MM, (y0 + hmap.shape[0] * hmap.dy) / MM)
    fig, ax = subplots(figsize=(5.6, 4.8), dpi=130)
    finite = values[np.isfinite(values)]
    vmin = float(np.percentile(finite, low_percentile)) if finite.size else None
    im = ax.imshow(np.ma.masked_invalid(values), origin="lower", extent=extent, cmap=cmap,
                   interpolation="nearest", vmin=vmin)
    fig.colorbar(im, ax=ax, label=label, shrink=0.85)
    ax.set_xlabel("x, grinding direction (mm)")
    ax.set_ylabel("y, wheel axis (mm)")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
