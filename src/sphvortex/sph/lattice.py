r"""Initial particle positions on a lattice.

Section 3.1 sets the particles so that all have about the same volume
:math:`V_0` and spacing :math:`\Delta x = V_0^{1/n}`. Here they sit at the
centres of the cells of a lattice of cell volume :math:`V_0`:

``square``
    Cells :math:`\Delta x \times \Delta x` (any dimension).
``hex``
    Hexagonal (triangular) lattice in 2D, rows :math:`a\sqrt3/2` apart and
    every other row shifted by :math:`a/2`, with :math:`a^2\sqrt3/2 = \Delta x^2`
    so that the volume per particle is still :math:`\Delta x^2`. Its fourth
    moments are isotropic, so the Monaghan–Gingold viscous term of (3-6)
    has no lattice bias on it; on the square lattice at
    :math:`\varepsilon/\Delta x = 1.33` the same operator overestimates the
    Laplacian of a Taylor–Green field by about 6%.

:func:`box_lattice` fits the lattice exactly into a box (an integer number of
cells along each axis, an even number of rows for ``hex``), as a periodic box
needs; the spacing then differs from the requested one by less than half a
cell over the box length. :func:`fill` keeps the cells of a box lattice whose
centres lie inside a region and outside every body.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.geometry import Body
from ..errors import ConfigError
from .domain import box_corners

__all__ = ["KINDS", "Lattice", "box_lattice", "fill", "hex_cell", "hex_rows"]

KINDS = ("square", "hex")


@dataclass(frozen=True)
class Lattice:
    r"""Lattice points and their cell volume.

    Attributes
    ----------
    x : ndarray, shape (N, dim)
        Cell centres.
    volume : float
        Cell volume :math:`V_0`.
    kind : str
        ``"square"`` or ``"hex"``.
    """

    x: np.ndarray
    volume: float
    kind: str

    @property
    def spacing(self) -> float:
        r""":math:`\Delta x = V_0^{1/n}`."""
        return self.volume ** (1.0 / self.x.shape[1])

    def __len__(self) -> int:
        return self.x.shape[0]


def _check(dx, kind, dim):
    dx = float(dx)
    if not (dx > 0.0 and math.isfinite(dx)):
        raise ConfigError("dx", f"particle spacing must be finite and > 0, got {dx}")
    if kind not in KINDS:
        raise ConfigError("lattice", f"got {kind!r}; allowed: one of {', '.join(KINDS)}")
    if kind == "hex" and dim != 2:
        raise ConfigError("lattice", f"'hex' is a 2D lattice, got dimension {dim}")
    return dx


def box_lattice(lower, upper, dx: float, kind: str = "square") -> Lattice:
    r"""Lattice filling the box ``[lower, upper]`` exactly.

    Parameters
    ----------
    lower, upper : array_like, shape (dim,)
        Box corners.
    dx : float
        Requested spacing :math:`\Delta x` (the volume per particle is
        :math:`\Delta x^n` up to the fit into the box).
    kind : {"square", "hex"}

    Returns
    -------
    Lattice
        Points ordered row by row (last axis slowest for ``square``).
    """
    lo, hi = box_corners(lower, upper, "box")
    dim = lo.size
    dx = _check(dx, kind, dim)
    length = hi - lo
    if kind == "square":
        n = np.maximum(1, np.rint(length / dx)).astype(np.int64)
        h = length / n
        axes = [lo[a] + (np.arange(n[a]) + 0.5) * h[a] for a in range(dim)]
        grid = np.meshgrid(*axes, indexing="ij")
        x = np.column_stack([g.ravel() for g in grid])
        return Lattice(np.ascontiguousarray(x), float(np.prod(h)), kind)
    ax, ay = hex_cell(lo, hi, dx)
    ncol, nrow = round(length[0] / ax), round(length[1] / ay)
    r, c = np.meshgrid(np.arange(nrow), np.arange(ncol), indexing="ij")
    # Offsets a/4 and 3a/4 keep the pattern symmetric in the cell and
    # periodic across the box (nrow is even).
    xs = lo[0] + (c + 0.25 + 0.5 * (r % 2)) * ax
    ys = lo[1] + (r + 0.5) * ay
    x = np.column_stack([xs.ravel(), ys.ravel()])
    return Lattice(np.ascontiguousarray(x), ax * ay, kind)


def hex_cell(lower, upper, dx: float) -> tuple[float, float]:
    r"""Cell ``(a_x, a_y)`` of the ``hex`` lattice :func:`box_lattice` fits into the box:
    the column spacing and the row spacing, :math:`a_x a_y = \Delta x^2` up to the fit
    (whole columns, an even number of rows), for a ghost lattice that continues it."""
    lo, hi = (np.asarray(b, dtype=np.float64) for b in (lower, upper))
    length = hi - lo
    ncol = max(1, round(length[0] / (float(dx) * math.sqrt(2.0 / math.sqrt(3.0)))))
    return float(length[0] / ncol), float(length[1] / hex_rows(length[1], dx))


def hex_rows(height: float, dx: float) -> int:
    r"""Rows of the ``hex`` lattice across ``height``: the even number nearest to
    :math:`h / (a\sqrt3/2)`, :math:`a^2\sqrt3/2 = \Delta x^2` (an inflow's layers
    continue them)."""
    a = float(dx) * math.sqrt(2.0 / math.sqrt(3.0))
    return max(2, 2 * round(float(height) / (a * math.sqrt(3.0) / 2.0) / 2.0))


def fill(region: Body, dx: float, bodies=(), kind: str = "square", clearance: float = 0.0):
    r"""Lattice points inside ``region`` and outside every body.

    Parameters
    ----------
    region : Body
        The fluid region (inside = fluid).
    dx : float
        Spacing :math:`\Delta x`.
    bodies : sequence of Body
        Solids cut out of the region.
    kind : {"square", "hex"}
        Lattice type, aligned with the region's bounding box.
    clearance : float
        Keep points at signed distance ``> clearance`` from every body
        (default 0: every cell whose centre is outside the solid).

    Returns
    -------
    Lattice
        With the cell volume of the box lattice; ``len(lattice) * volume``
        converges to the fluid area at first order in :math:`\Delta x`.
    """
    if not isinstance(region, Body):
        raise ConfigError("region", f"expected a geometry Body, got {type(region).__name__}")
    lo, hi = region.bounds
    lat = box_lattice(lo, hi, dx, kind)
    keep = region.contains(lat.x)
    for body in bodies:
        if not isinstance(body, Body):
            raise ConfigError("bodies", f"expected geometry Bodies, got {type(body).__name__}")
        keep &= body.signed_distance(lat.x) > clearance
    return Lattice(np.ascontiguousarray(lat.x[keep]), lat.volume, kind)
