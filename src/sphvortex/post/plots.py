"""Plots every run gets, whatever its case."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from ..io.atomic import save_figure


def diagnostics_plot(run, time_unit: str = "") -> Path | None:
    """``plots/diagnostics.png``: every diagnostics column against t."""
    d = run.diagnostics()
    cols = [c for c in d if c not in ("step", "t")]
    if not cols or len(d["t"]) < 2:
        return None
    ncol = 3
    nrow = math.ceil(len(cols) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4 * ncol, 2.6 * nrow), squeeze=False)
    for ax, c in zip(axes.flat, cols, strict=False):
        ax.plot(d["t"], d[c], lw=1)
        ax.set_title(c, fontsize=9)
        ax.tick_params(labelsize=7)
    for ax in axes.flat[len(cols) :]:
        ax.axis("off")
    fig.suptitle(f"{run.case_name}: diagnostics (t in {time_unit or 'case units'})", fontsize=10)
    # fixed margins: tight_layout measures every tick label of every panel, which took
    # most of the 20 s this plot needed for 24 columns
    fig.subplots_adjust(
        left=0.06, right=0.98, bottom=0.5 / (2.6 * nrow), top=1 - 0.6 / (2.6 * nrow), hspace=0.55
    )
    path = run.plots / "diagnostics.png"
    save_figure(fig, path)
    plt.close(fig)
    return path
