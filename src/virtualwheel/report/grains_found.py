"""The picture a user checks a measured surface's grain finder by: the prepared
height map with every grain it found marked (``virtualwheel measure FILE`` writes it
as grains_found.png).

Each grain: its tip (a dot) and the circle of its fitted sphere's radius about it,
coloured by layer: in the standard layer, in the alternative layer only, or in
neither (deeper than both). Lengths in mm, heights above the bond level in µm; the
axes keep the grid's own spacings, so a rectangular pixel shows as one.
"""

from __future__ import annotations

import os

import numpy as np
from matplotlib.patches import Circle

from ..io.atomic import atomic_path
from ..measuring.measured_surface import SurfaceMeasures
from ..units import MM, UM
from .figures import subplots

__all__ = ["plot_grains_found", "LAYER_COLOURS"]

LAYER_COLOURS = {"standard": "#d62728", "alternative": "#ff7f0e", "neither": "#17becf"}
"""Marker colours: in the standard layer, in the alternative layer only, in neither."""
HEIGHT_PERCENTILES = (1.0, 99.5)
"""The colour scale spans these percentiles of the heights (spikes left out)."""


def plot_grains_found(path: str | os.PathLike, m: SurfaceMeasures, title: str = "") -> None:
    hm, t = m.height_map, m.tips
    extent = (0.0, hm.shape[1] * hm.dx / MM, 0.0, hm.shape[0] * hm.dy / MM)
    width = 6.4
    aspect = (extent[3] / extent[1]) if extent[1] > 0 else 1.0
    fig, ax = subplots(figsize=(width, min(max(width * aspect * 0.8 + 1.4, 3.4), 9.4)),
                       dpi=140)
    z = hm.heights / UM
    lo, hi = np.nanpercentile(z, HEIGHT_PERCENTILES)
    im = ax.imshow(z, origin="lower", extent=extent, cmap="gray", vmin=lo, vmax=hi,
                   interpolation="nearest", aspect="equal")
    fig.colorbar(im, ax=ax, label="height above the bond level (µm)", shrink=0.85)
    standard, alternative = m.standard.in_layer, m.alternative.in_layer
    kinds = np.where(standard, "standard", np.where(alternative, "alternative", "neither"))
    for kind, colour in LAYER_COLOURS.items():
        sel = kinds == kind
        label = {"standard": f"standard layer ({int(sel.sum())})",
                 "alternative": f"alternative layer only ({int(sel.sum())})",
                 "neither": f"deeper ({int(sel.sum())})"}[kind]
        ax.plot(t.x[sel] / MM, t.y[sel] / MM, "o", ms=2.5, color=colour, label=label)
        for x, y, r in zip(t.x[sel], t.y[sel], t.radius[sel]):
            ax.add_patch(Circle((x / MM, y / MM), r / MM, fill=False, lw=0.7, color=colour))
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=3, fontsize=7,
              frameon=False)
    ax.set_title(title or f"{t.count} grains found, d = {m.grain_diameter / MM:.3f} mm; "
                 f"pixel {hm.dx / UM:.4g} x {hm.dy / UM:.4g} µm", fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
