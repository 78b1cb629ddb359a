"""The figure of ``virtualwheel compare``: two surfaces' height distributions,
Abbott-Firestone curves and grain counts against depth, on one depth axis (the
depth below each surface's highest grain tip; see ``compare.py``)."""

from __future__ import annotations

import os

import numpy as np

from ..measuring.areal import material_ratio_curve
from ..measuring.compare import ComparedSurface
from ..io.atomic import atomic_path
from ..units import CM, UM
from .figures import subplots

__all__ = ["plot_comparison"]

HISTOGRAM_BINS = 60
"""Bins of the height distribution over the depth range shown."""


def plot_comparison(path: str | os.PathLike, a: ComparedSurface, b: ComparedSurface) -> None:
    """Three panels, A and B in each: the share of the map per µm of depth, the
    Abbott-Firestone curve, the grains per cm² within each depth."""
    reach = max(a.depth_curve[0][-1], b.depth_curve[0][-1])  # the grain count curves' range
    fig, axes = subplots(1, 3, figsize=(13.5, 4.2), dpi=120)
    hist, abbott, count = axes
    for s, colour in ((a, "C0"), (b, "C3")):
        label = f"{'A' if s is a else 'B'}: {s.label}, {s.kind}"
        dens, edges = np.histogram(s.depth, bins=HISTOGRAM_BINS, range=(0.0, reach))
        share = 100.0 * dens / (len(s.depth) * np.diff(edges) / UM)  # % of the map per µm
        hist.stairs(share, edges / UM, color=colour, lw=1.5, label=label)
        mr, z = material_ratio_curve(-s.depth)
        abbott.plot(mr, -z / UM, color=colour, lw=1.5, label=label)
        depth, grains = s.depth_curve
        count.plot(depth / UM, grains * CM ** 2, color=colour, lw=1.5, label=label)
    hist.set_xlabel("depth below the highest grain tip (µm)")
    hist.set_ylabel("share of the map (% per µm)")
    hist.set_yscale("log")  # a flat bond's narrow peak beside a wide spread of pores
    hist.set_title("height distribution", fontsize=10)
    abbott.set_xlabel("material ratio (%)")
    abbott.set_ylabel("depth below the highest grain tip (µm)")
    abbott.set_ylim(reach / UM, 0.0)
    abbott.set_xlim(0.0, 100.0)
    abbott.set_title("Abbott-Firestone curve", fontsize=10)
    count.set_xlabel("depth below the highest grain tip (µm)")
    count.set_ylabel("grains within the depth (1/cm²)")
    count.set_title("grain count against depth", fontsize=10)
    for ax in axes:
        ax.grid(alpha=0.3)
    count.set_xlim(0.0, reach / UM)
    hist.set_xlim(0.0, reach / UM)
    hist.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
