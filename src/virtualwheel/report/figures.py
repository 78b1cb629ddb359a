"""Figures drawn with matplotlib's object-oriented API: a figure is a
``matplotlib.figure.Figure`` saved to PNG, outside pyplot, so no backend is chosen
and no display is needed (nothing is set at import)."""

from __future__ import annotations

import os

import numpy as np
from matplotlib.figure import Figure

from ..io.atomic import atomic_path
from ..units import N_PER_MM2, PSI

__all__ = ["plot_compression", "subplots"]

PAPER_MAX_PRESSURE_PSI = (2500.0, 3000.0)
"""The paper's range of pressures at the maximum feasible compression (Figure 17)."""


def subplots(nrows: int = 1, ncols: int = 1, squeeze: bool = True, **figure):
    """A figure and its axes, as ``pyplot.subplots`` gives them, kept out of pyplot's
    global state (``figure``: ``Figure``'s arguments, e.g. figsize and dpi)."""
    fig = Figure(**figure)
    return fig, fig.subplots(nrows, ncols, squeeze=squeeze)


def plot_compression(path: str | os.PathLike, curves: list[tuple[str, np.ndarray, np.ndarray]],
                     marks: list[tuple[str, float, float]] = (), title: str = "",
                     paper_band: bool = True) -> None:
    """Pressure (PSI, left; N/mm², right) against compression (%), like Figure 17.

    ``curves``: (label, compression %, pressure Pa); ``marks``: (label, c %, p Pa).
    """
    fig, ax = subplots(figsize=(6.4, 4.4), dpi=120)
    for label, c, p in curves:
        ax.plot(c, np.asarray(p) / PSI, lw=1.6, label=label)
    for label, c, p in marks:
        ax.plot([c], [p / PSI], "o", ms=5)
        ax.annotate(label, (c, p / PSI), textcoords="offset points", xytext=(4, 4), fontsize=8)
    if paper_band:
        ax.axhspan(*PAPER_MAX_PRESSURE_PSI, color="0.85", zorder=0,
                   label="paper: pressure at max. compression")
    ax.set_xlabel("compression (%)")
    ax.set_ylabel("compression pressure (PSI)")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    sec = ax.secondary_yaxis("right", functions=(lambda x: x * PSI / N_PER_MM2,
                                                 lambda y: y * N_PER_MM2 / PSI))
    sec.set_ylabel("pressure (N/mm²)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
