"""Plots every run gets, whatever its case."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from ..io.atomic import save_figure

#: diagnostics families, in page order: (file suffix, title, column prefixes)
FAMILIES = (
    ("loads", "loads", ("cd", "cl", "cm", "fx", "fy", "moment")),
    (
        "conservation",
        "conserved quantities",
        (
            "mass",
            "volume",
            "momentum",
            "kinetic_energy",
            "internal_energy",
            "energy",
            "circulation",
            "impulse",
            "enstrophy",
            "angular",
        ),
    ),
    ("flow", "flow state", ("max_", "min_", "rho", "p_", "u_", "omega", "vorticity", "div")),
    (
        "particles",
        "particles and buffers",
        ("n_", "inflow", "outflow", "ghost", "mass_in", "mass_out"),
    ),
)
#: panels per diagnostics figure (3 columns, 4 rows stay legible at 110 dpi)
PANELS_PER_PAGE = 12


def _family(column: str) -> str:
    # the particles' family first: its exact names (mass_in) and prefixes (inflow_mass)
    # would otherwise land among the conserved quantities
    for key, _, prefixes in sorted(FAMILIES, key=lambda f: f[0] != "particles"):
        for p in prefixes:
            if column == p or column.startswith(p if p.endswith("_") else p + "_"):
                return key
    return "other"


def diagnostics_plot(run, time_unit: str = "") -> list[Path]:
    """``plots/diagnostics_<family>.png``: every diagnostics column against t.

    The columns are grouped by what they measure (:data:`FAMILIES`: loads,
    conserved quantities, flow state, particles and buffers, the rest), at most
    :data:`PANELS_PER_PAGE` panels per file (``_2``, ``_3`` ... when a family
    has more). A column that is constant to round-off (e.g. the lift of a
    symmetric start) is drawn on a fixed scale about its mean, so that its
    round-off does not read as a signal.
    """
    d = run.diagnostics()
    cols = [c for c in d if c not in ("step", "t")]
    if not cols or len(d["t"]) < 2:
        return []
    groups: dict[str, list[str]] = {}
    for c in cols:
        groups.setdefault(_family(c), []).append(c)
    titles = {key: title for key, title, _ in FAMILIES} | {"other": "other diagnostics"}
    order = [key for key, _, _ in FAMILIES] + ["other"]
    tlabel = f"t [{time_unit}]" if time_unit else "t"
    paths = []
    for key in (k for k in order if k in groups):
        # the columns of one quantity side by side (cd, cd_pressure, cd_friction ...)
        stems = list(dict.fromkeys(c.split("_")[0] for c in groups[key]))
        members = sorted(groups[key], key=lambda c: stems.index(c.split("_")[0]))
        for page in range(math.ceil(len(members) / PANELS_PER_PAGE)):
            chunk = members[page * PANELS_PER_PAGE : (page + 1) * PANELS_PER_PAGE]
            suffix = key if page == 0 else f"{key}_{page + 1}"
            paths.append(
                _diagnostics_page(
                    run, d, chunk, tlabel, f"{titles[key]}", f"diagnostics_{suffix}.png"
                )
            )
    return paths


def _diagnostics_page(run, d, cols, tlabel, title, filename) -> Path:
    import numpy as np

    ncol = min(3, len(cols))
    nrow = math.ceil(len(cols) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 2.7 * nrow + 0.6), squeeze=False)
    t = np.asarray(d["t"], dtype=float)
    for ax, c in zip(axes.flat, cols, strict=False):
        y = np.asarray(d[c], dtype=float)
        ax.plot(t, y, lw=1)
        ax.set_xlabel(tlabel, fontsize=8)
        ax.set_ylabel(c, fontsize=8)
        ax.tick_params(labelsize=7)
        fixed_scale_if_roundoff(ax, y, half_range=None)
    for ax in axes.flat[len(cols) :]:
        ax.axis("off")
    fig.suptitle(f"{run.case_name}: {title} (case units)", fontsize=10)
    # fixed margins: tight_layout measures every tick label of every panel, which took
    # most of the 20 s this plot needed for 24 columns
    height = 2.7 * nrow + 0.6
    width = 4.2 * ncol
    fig.subplots_adjust(
        left=0.85 / width,
        right=1 - 0.15 / width,
        bottom=0.55 / height,
        top=1 - 0.55 / height,
        hspace=0.6,
        wspace=0.42,
    )
    path = run.plots / filename
    save_figure(fig, path)
    plt.close(fig)
    return path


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
