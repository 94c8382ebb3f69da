"""The box of an SPH computation: corners, periodic axes, wrapping.

:class:`Domain` is what every scheme, ghost layer, open boundary and slab
decomposition is given; :func:`box_corners` checks a box's corners for it
and for the lattice fills (:func:`~sphvortex.sph.lattice.box_lattice`).
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError

__all__ = ["Domain", "box_corners"]


def box_corners(lower, upper, parameter: str) -> tuple[np.ndarray, np.ndarray]:
    """Corners ``lower``, ``upper`` of a box as float arrays of length 1 to 3.

    Raises :class:`~sphvortex.errors.ConfigError` naming ``parameter``
    unless the two have the same length, 1 to 3, and are finite with
    ``lower < upper`` on every axis.
    """
    lo = np.atleast_1d(np.asarray(lower, dtype=np.float64))
    hi = np.atleast_1d(np.asarray(upper, dtype=np.float64))
    if lo.shape != hi.shape or lo.ndim != 1 or not 1 <= lo.size <= 3:
        raise ConfigError(parameter, f"need lower and upper of equal length 1..3, got {lo}, {hi}")
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(hi > lo)):
        raise ConfigError(parameter, f"need finite lower < upper, got {lo.tolist()}, {hi.tolist()}")
    return lo, hi


class Domain:
    """Box of the computation; periodic axes wrap, open axes only bound the output.

    Parameters
    ----------
    lower, upper : array_like, shape (dim,)
        Corners.
    periodic : bool or sequence of bool
        Periodicity, one flag or one per axis.
    """

    def __init__(self, lower, upper, periodic=False):
        lo, hi = box_corners(lower, upper, "domain")
        self.lower, self.upper = lo, hi
        self.periodic = tuple(bool(p) for p in np.broadcast_to(periodic, lo.shape))
        #: Period of each axis, 0 on open axes (the pair loops' convention).
        self.period = np.where(self.periodic, hi - lo, 0.0)

    @property
    def dim(self) -> int:
        return self.lower.size

    def __repr__(self):
        return f"Domain({self.lower.tolist()}, {self.upper.tolist()}, periodic={self.periodic})"

    def wrap(self, x: np.ndarray) -> np.ndarray:
        """Copy of ``x`` with periodic axes wrapped into ``[lower, upper)``."""
        x = np.array(x, dtype=np.float64)
        for a in range(self.dim):
            if self.periodic[a]:
                length = self.upper[a] - self.lower[a]
                y = self.lower[a] + np.mod(x[:, a] - self.lower[a], length)
                # lower + (L - tiny) can round up to the upper face.
                y[y >= self.upper[a]] = self.lower[a]
                x[:, a] = y
        return x
