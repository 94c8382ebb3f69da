r"""Kernel interpolation of particle values at arbitrary points (Shepard-normalised).

.. math:: f(x) = \frac{\sum_j V_j f_j W(x - x_j, h)}{\sum_j V_j W(x - x_j, h)},

the SPH approximation (2-23) divided by the kernel sum so that a constant is
reproduced exactly. The bulk value of the kernel sum is 1; where it falls
below one half the point lies inside a solid or outside the fluid, and the
result there is NaN rather than an extrapolation. Used for snapshot fields
(:meth:`~sphvortex.sph.scheme.WCSPH.fields`) and for plotting particle
fields on a grid without the holes of cell means.
"""

from __future__ import annotations

import numpy as np

from ..core.kernels import Kernel
from ..core.neighbours import NeighbourList
from . import equations as eq

#: the kernel sum below which a point is not in the fluid (its bulk value is 1)
MIN_KERNEL_SUM = 0.5


def kernel_interpolate(
    points,
    xs,
    vs,
    columns: dict,
    kernel: Kernel,
    h: float,
    lower=None,
    upper=None,
    periodic=None,
    weights: dict | None = None,
) -> dict[str, np.ndarray]:
    r"""Shepard-normalised kernel interpolation of particle columns at ``points``.

    Parameters
    ----------
    points : (n, d) array_like
        Where to evaluate.
    xs : (N, d) array_like
        Particle positions.
    vs : (N,) array_like
        Particle volumes :math:`V_j = m_j/\rho_j`.
    columns : dict of str to (N,) array_like
        The particle values :math:`f_j` to interpolate, one column each.
    kernel : Kernel
        The smoothing kernel (:func:`~sphvortex.core.kernels.get_kernel`).
    h : float
        Smoothing length.
    lower, upper, periodic : array_like, optional
        The domain box and its periodic axes (all three, or none).
    weights : dict of str to (N,) array_like, optional
        Per column, a 0/1 mask of the particles that carry it (e.g. the
        fluid among fluid and buffer particles): that column is normalised
        over those particles only.

    Returns
    -------
    dict of str to (n,) ndarray
        Each column at ``points``, NaN where the kernel sum is below
        :data:`MIN_KERNEL_SUM`.
    """
    points = np.ascontiguousarray(points, dtype=np.float64)
    xs = np.ascontiguousarray(xs, dtype=np.float64)
    vs = np.asarray(vs, dtype=np.float64)
    rc = kernel.radius(h)
    per = periodic is not None and any(periodic)
    # the separation wraps on periodic axes only (as Domain.period)
    period = (
        np.where(periodic, np.asarray(upper, float) - np.asarray(lower, float), 0.0)
        if per
        else np.zeros(points.shape[1])
    )
    nl = NeighbourList(
        points, rc, box=(lower, upper) if per else None,
        periodic=periodic if per else False, sources=xs, geometry=False,
    )  # fmt: skip
    args = (eq.kernel_code(kernel), kernel.sigma, h, rc**2, points, xs)

    def kernel_sum(v):
        out = np.empty(len(points))
        eq.shepard(
            *args, np.ascontiguousarray(v, dtype=np.float64), nl.offsets, nl.indices, period, out
        )
        return out

    def ratio(num, den):
        ok = den > MIN_KERNEL_SUM
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(ok, num / np.where(ok, den, 1.0), np.nan)

    den_all = kernel_sum(vs)
    out = {}
    for name, values in columns.items():
        values = np.asarray(values, dtype=np.float64)
        if weights and name in weights:
            w = vs * np.asarray(weights[name], dtype=np.float64)
            out[name] = ratio(kernel_sum(w * values), kernel_sum(w))
        else:
            out[name] = ratio(kernel_sum(vs * values), den_all)
    return out
