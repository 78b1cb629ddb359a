"""The figure of a ground workpiece: its surface, a profile across the grinding
direction with the Gaussian filter's mean line, and the chips' thickness."""

from __future__ import annotations

import os

import numpy as np

from ..grinding.roughness import gaussian_mean_line
from ..grinding.stage import GrindingResult
from ..io.atomic import atomic_path
from ..units import MM, UM
from .figures import subplots

__all__ = ["plot_grinding"]

CHIP_BINS = 40
"""Bins of the chip-thickness histogram."""


def plot_grinding(path: str | os.PathLike, g: GrindingResult, title: str) -> None:
    s = g.settings
    i0, i1 = g.evaluated
    z = g.surface.heights[:, i0:i1] / UM
    h = s.grid_spacing
    fig, (a, b, c) = subplots(1, 3, figsize=(15.0, 4.2), dpi=110)
    ext = (i0 * h / MM, i1 * h / MM, 0.0, z.shape[0] * h / MM)
    im = a.imshow(z, origin="lower", extent=ext, cmap="viridis", interpolation="nearest",
                  aspect="auto")
    fig.colorbar(im, ax=a, label="height (µm)", shrink=0.85)
    a.set_xlabel("x, grinding direction (mm)")
    a.set_ylabel("y, across (mm)")
    a.set_title("ground surface (the steady region)", fontsize=9)
    prof = g.surface.heights[:, (i0 + i1) // 2]
    y = (np.arange(len(prof)) + 0.5) * h / MM
    b.plot(y, prof / UM, lw=0.7, label="profile across")
    b.plot(y, gaussian_mean_line(prof, h, g.roughness.cutoff) / UM, lw=1.2,
           label=f"mean line (Gaussian, λc {g.roughness.cutoff / MM:g} mm)")
    b.set_xlabel("y (mm)")
    b.set_ylabel("height (µm)")
    r = g.roughness
    b.set_title(f"Ra {r.Ra / UM:.3f} µm, Rz {r.Rz / UM:.2f} µm ({r.profiles} profiles)",
                fontsize=9)
    b.legend(fontsize=7)
    chips = g.surface.chip_thickness / UM
    if len(chips):
        c.hist(chips, bins=CHIP_BINS, color="0.4")
    c.set_xlabel("undeformed chip thickness (µm)")
    c.set_ylabel("passes")
    c.set_title(f"mean {g.mean_chip_thickness / UM:.3f} µm, max "
                f"{g.max_chip_thickness / UM:.3f} µm; h_eq {g.equivalent_chip_thickness / UM:.4f}"
                " µm", fontsize=9)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
