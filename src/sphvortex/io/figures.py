r"""Figures: the drawing conventions every plot of the package follows.

A figure is an output like a snapshot, so its helpers live here, below the
cases that draw their runs and the post-processing that draws comparisons:
:func:`pyplot` (the file-only backend), :func:`finish` (lay out, save
atomically, close), :func:`field_colorbar` (a field's axes and colorbar),
:func:`fixed_scale_if_roundoff` (no autoscaled round-off) and
:func:`load_history` (a load coefficient by its routes and parts).
"""

from __future__ import annotations

from pathlib import Path

from .atomic import save_figure


def pyplot():
    """``matplotlib.pyplot`` on the file-only Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def finish(fig, path: str | Path, dpi: int = 110, layout: bool = True) -> Path:
    """Lay ``fig`` out, save it atomically to ``path``, close it; returns ``path``."""
    import matplotlib.pyplot as plt

    if layout:
        fig.tight_layout()
    try:
        return save_figure(fig, path, dpi=dpi)
    finally:
        plt.close(fig)


def field_colorbar(fig, ax, mappable, label: str, xlabel: str = "x/D", ylabel: str = "y/D"):
    """Equal aspect, axis labels and a labelled colorbar for a field drawn on ``ax``.

    ``label`` names the quantity and its unit, e.g. ``"ω [U/D]"``.
    """
    ax.set_aspect("equal")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    return fig.colorbar(mappable, ax=ax, label=label, shrink=0.9, pad=0.02)


def fixed_scale_if_roundoff(ax, values, half_range: float | None = 0.1, note: bool = True) -> bool:
    r"""A fixed y range when ``values`` are constant to round-off; returns whether it was fixed.

    A quantity that vanishes by symmetry (the lift of a symmetric start), or
    one that is conserved (a mass), would otherwise be autoscaled to its
    round-off, which reads as a signal. Zero to round-off (all
    :math:`|v| \le 10^{-9}`) gets ``±half_range``; a non-zero constant
    (spread :math:`\le 10^{-9}\max(1, |v|)`) gets its mean
    :math:`\pm 10^{-3}` of it. ``half_range=None`` gives zero the range
    :math:`\pm 1` (the diagnostics pages, whose columns have no common scale).
    """
    import numpy as np

    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if not v.size:
        return False
    top = float(np.max(np.abs(v)))
    if top <= 1e-9:
        mid, half, text = 0.0, (1.0 if half_range is None else half_range), "zero to round-off"
    elif float(np.ptp(v)) <= 1e-9 * max(1.0, top):
        mid = float(np.mean(v))
        half, text = max(1e-3 * abs(mid), 1e-6), "constant to round-off"
    else:
        return False
    ax.set_ylim(mid - half, mid + half)
    if note:
        ax.text(0.02, 0.95, text, transform=ax.transAxes, va="top", fontsize=7, color="0.4")
    return True


def load_history(ax, t, d, coeff: str) -> None:
    """Draw load coefficient ``coeff`` (e.g. ``"cd"``) against ``t`` from diagnostics ``d``.

    The wall-stress total (3-9) in black, its pressure and friction parts
    where the run has them, and the impulse route where it has it; the first
    row (the state before the first step) is left out, as ``t`` is.
    """
    ax.plot(t, d[coeff][1:], "k-", lw=1.2, label=f"{coeff} (wall stress)")
    for part, style in (("pressure", "b-"), ("friction", "g-")):
        if f"{coeff}_{part}" in d:
            ax.plot(t, d[f"{coeff}_{part}"][1:], style, lw=0.8, label=part)
    if f"{coeff}_impulse" in d:
        ax.plot(t, d[f"{coeff}_impulse"][1:], "r--", lw=0.8, label="impulse")


def plot_load_histories(
    d, panels, time_label: str, path: str | Path, references=(), drag_panel: bool = False
) -> list[Path]:
    """One panel per load coefficient against time (:func:`load_history`), saved to ``path``.

    Parameters
    ----------
    d : dict of str -> ndarray
        The run's diagnostics (``t`` and the coefficient columns).
    panels : sequence of (str, str, str)
        ``(column, y label, title)`` of each panel, e.g. ``("cd", "$C_d$", "drag")``.
    time_label : str
        The time axis' label with its unit, e.g. ``"t [D/U]"``.
    references : sequence of (str, ndarray, sequence, str)
        Reference curves ``(label, t, values per panel or None, style)``,
        labelled in the legends.
    drag_panel : bool
        The first panel is a drag: its range is set from the body of the
        signal (1st to 90th percentile), so the impulsive start's spike does
        not flatten the rest.

    Returns
    -------
    list of Path
        ``[path]``, or empty when there are fewer than two rows.
    """
    import numpy as np

    if len(d.get("t", ())) < 2:
        return []
    t = np.asarray(d["t"])[1:]
    plt = pyplot()
    fig, axes = plt.subplots(1, len(panels), figsize=(3.0 * len(panels) + 6.0, 4))
    axes = np.atleast_1d(axes)
    for ax, (column, _, _) in zip(axes, panels, strict=True):
        load_history(ax, t, d, column)
    for label, tr, values, style in references:
        for ax, y in zip(axes, values, strict=True):
            if y is not None:
                ax.plot(tr, y, style, label=label, ms=4)
    for k, (ax, (column, ylabel, title)) in enumerate(zip(axes, panels, strict=True)):
        if k == 0 and drag_panel:
            v = d[column][1:]
            ax.set_ylim(min(0.0, np.percentile(v, 1.0)), max(2.5, 1.2 * np.percentile(v, 90.0)))
        else:
            fixed_scale_if_roundoff(ax, d[column][1:])
        ax.set_xlabel(time_label)
        ax.set_ylabel(ylabel)
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=7, loc="best")  # where it covers the least of the curves
    return [finish(fig, path)]
