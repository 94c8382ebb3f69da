"""Plots every run gets, whatever its case."""

from __future__ import annotations

import math
from pathlib import Path

from ..io.figures import finish, fixed_scale_if_roundoff, pyplot

plt = pyplot()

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
    finish(fig, path, layout=False)
    return path
