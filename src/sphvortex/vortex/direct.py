r"""Direct :math:`O(N_t N_s)` regularized Biot–Savart sum (3-19), and input checks.

The velocity induced at targets :math:`x_i` by vortices of circulation
:math:`\Gamma_j` at :math:`x_j` with core radius :math:`\sigma_j` is

.. math::
    u(x_i) = \sum_j \Gamma_j K_{\sigma_j}(x_i - x_j), \qquad
    K_\sigma(x) = \frac{q(|x|/\sigma)}{2\pi |x|^2}\,(-x_2,\ x_1),
    \quad (3\text{-}19)

with the core :math:`q` of :mod:`sphvortex.core.vortex_cores` (``sigma`` is
that module's :math:`\varepsilon`: for the Gaussian cores the :math:`1/e`
radius of the blob). :math:`\sigma_j = 0` is the singular kernel
:math:`K` of (2-29). A source that coincides with a target contributes
nothing, for every core: :math:`K_\sigma(0) = 0` by symmetry, which also
removes the :math:`j = i` term of (3-19) when targets are the sources.

This module is the reference against which :mod:`sphvortex.vortex.fmm` is
tested, and the method of choice for small :math:`N_t N_s`. ``prange`` runs
over targets and each target sums its sources in index order, so the result
does not depend on the number of threads.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..core.vortex_cores import core_factor, cores
from ..errors import ConfigError

__all__ = ["biot_savart_direct"]

_INV2PI = 1.0 / (2.0 * math.pi)


@nb.njit(cache=True, parallel=True)
def _direct(kind, xt, xs, gs, sg, u):
    nt = xt.shape[0]
    ns = xs.shape[0]
    for i in nb.prange(nt):
        xi = xt[i, 0]
        yi = xt[i, 1]
        ux = 0.0
        uy = 0.0
        for j in range(ns):
            xij = xi - xs[j, 0]
            yij = yi - xs[j, 1]
            r2 = xij * xij + yij * yij
            # r2 == 0 would give 0 * finite (regularized) or 0 * inf (singular)
            if r2 > 0.0:
                if sg[j] > 0.0:
                    f = gs[j] * core_factor(kind, r2, sg[j])
                else:
                    f = gs[j] * (_INV2PI / r2)
                ux -= f * yij
                uy += f * xij
        u[i, 0] = ux
        u[i, 1] = uy


# ---- input checks shared with the FMM -----------------------------------------
def check_positions(name: str, x) -> np.ndarray:
    """``x`` as a C-contiguous float64 ``(n, 2)`` array of finite numbers."""
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise ConfigError(name, "allowed: an (n, 2) array of finite floats") from None
    if a.ndim != 2 or a.shape[1] != 2:
        raise ConfigError(name, f"got shape {a.shape}; allowed: an (n, 2) array of finite floats")
    if not np.all(np.isfinite(a)):
        raise ConfigError(name, "contains NaN or inf; allowed: finite floats")
    return np.ascontiguousarray(a)


def check_per_source(name: str, v, n: int, nonnegative: bool) -> np.ndarray:
    """``v`` (a scalar or ``n`` values) as a float64 ``(n,)`` array, finite (and >= 0)."""
    what = "a number >= 0" if nonnegative else "a finite number"
    try:
        a = np.asarray(v, dtype=np.float64)
    except (TypeError, ValueError):
        raise ConfigError(name, f"allowed: {what} or {n} of them") from None
    if a.ndim == 0:
        a = np.full(n, float(a))
    elif a.shape != (n,):
        raise ConfigError(name, f"got shape {a.shape}; allowed: {what} or an array of shape ({n},)")
    if not np.all(np.isfinite(a)) or (nonnegative and np.any(a < 0.0)):
        raise ConfigError(name, f"allowed: {what} (finite) for every source")
    return np.ascontiguousarray(a)


def check_sources(xs, gamma, sigma, core):
    """Checked ``(xs, gamma, sigma, core class)`` of a Biot–Savart call."""
    xs = check_positions("xs", xs)
    gamma = check_per_source("gamma", gamma, len(xs), nonnegative=False)
    sigma = check_per_source("sigma", sigma, len(xs), nonnegative=True)
    return xs, gamma, sigma, cores.get(core, "core")


def biot_savart_direct(xs, gamma, sigma, targets=None, core: str = "gaussian-2") -> np.ndarray:
    r"""Velocity (3-19) at ``targets`` by the direct sum over all sources.

    Parameters
    ----------
    xs : array_like, shape (n, 2)
        Vortex positions :math:`x_j`.
    gamma : float or array_like, shape (n,)
        Circulations :math:`\Gamma_j`.
    sigma : float or array_like, shape (n,)
        Core radii :math:`\sigma_j \ge 0` (``eps`` of
        :mod:`sphvortex.core.vortex_cores`; 0: the singular point vortex).
    targets : array_like, shape (m, 2), optional
        Evaluation points; default the sources themselves (then the
        :math:`j = i` term vanishes, as in (3-19)).
    core : str
        Name in :data:`sphvortex.core.vortex_cores.cores`.

    Returns
    -------
    numpy.ndarray, shape (m, 2)
        :math:`u(x_i) = \sum_j \Gamma_j\, q(r_{ij}/\sigma_j)\,(-y_{ij},\ x_{ij})
        / (2\pi r_{ij}^2)`, summed in source order.

    Notes
    -----
    Cost :math:`O(m n)`; the pair factor is
    :func:`sphvortex.core.vortex_cores.core_factor`, without the far-field
    cut-offs of the FMM's near field, so it is exact to round-off.
    """
    xs, gamma, sigma, c = check_sources(xs, gamma, sigma, core)
    xt = xs if targets is None else check_positions("targets", targets)
    u = np.zeros((len(xt), 2))
    if len(xt) and len(xs):
        _direct(c.kind, xt, xs, gamma, sigma, u)
    return u
