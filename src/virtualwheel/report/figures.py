"""Figures drawn with matplotlib's Agg backend (no display needed)."""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..io.atomic import atomic_path  # noqa: E402
from ..units import N_PER_MM2, PSI  # noqa: E402

__all__ = ["plot_compression"]

PAPER_MAX_PRESSURE_PSI = (2500.0, 3000.0)
"""The paper's range of pressures at the maximum feasible compression (Figure 17)."""


def plot_compression(path: str | os.PathLike, curves: list[tuple[str, np.ndarray, np.ndarray]],
                     marks: list[tuple[str, float, float]] = (), title: str = "",
                     paper_band: bool = True) -> None:
    """Pressure (PSI, left; N/mm², right) against compression (%), like Figure 17.

    ``curves``: (label, compression %, pressure Pa); ``marks``: (label, c %, p Pa).
    """
    fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=120)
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
    plt.close(fig)
