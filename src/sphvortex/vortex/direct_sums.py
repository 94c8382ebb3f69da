r"""The direct sums of :class:`~sphvortex.vortex.scheme.VortexMethod` (numba kernels).

:func:`_near_wall_correction` exchanges, for the vortex–panel pairs close to
the wall, the Gauss-point quadrature of the wall slip (3-15) for the exact
panel mean of the point kernel (see
:meth:`~sphvortex.vortex.scheme.VortexMethod.wall_slip_velocity`);
:func:`_direct_sum` and :func:`_direct_fallback` are the direct (3-19), which
stands in for the fast sum (:func:`_biot_savart`) while
:mod:`sphvortex.vortex.fmm` cannot be imported.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..core.vortex_cores import core_factor, cores

# private to the vortex method (scheme.py re-exports what tests import)
__all__: list[str] = []


@nb.njit(cache=True, parallel=True)
def _near_wall_correction(kind, a, b, t, L, xq, wq, x, g, sig, dc, out):
    r"""Exchange, for vortex–panel pairs closer than ``dc``, the quadrature for the exact mean.

    ``out[k]`` already holds :math:`\frac{1}{\Delta s_k}\sum_q w_q\,t_k\cdot u(x_{kq})`
    with :math:`u` the regularized sum over all vortices; for each vortex within
    ``dc`` of panel :math:`k` its Gauss-point term is replaced by the exact panel
    mean of the point kernel, :math:`\theta_k(x_j)/(2\pi\Delta s_k)` (the angle
    the panel subtends).
    """
    nq = wq.shape[1]
    dc2 = dc * dc
    for k in nb.prange(a.shape[0]):
        acc = 0.0
        for j in range(x.shape[0]):
            dx = x[j, 0] - a[k, 0]
            dy = x[j, 1] - a[k, 1]
            s = min(max(dx * t[k, 0] + dy * t[k, 1], 0.0), L[k])
            ex = dx - s * t[k, 0]
            ey = dy - s * t[k, 1]
            if ex * ex + ey * ey > dc2:
                continue
            rax = a[k, 0] - x[j, 0]
            ray = a[k, 1] - x[j, 1]
            rbx = b[k, 0] - x[j, 0]
            rby = b[k, 1] - x[j, 1]
            exact = math.atan2(rax * rby - ray * rbx, rax * rbx + ray * rby) / (2.0 * math.pi)
            quad = 0.0
            for m in range(nq):
                qx = xq[k, m, 0] - x[j, 0]
                qy = xq[k, m, 1] - x[j, 1]
                r2 = qx * qx + qy * qy
                if r2 > 0.0:
                    quad += wq[k, m] * core_factor(kind, r2, sig) * (qx * t[k, 1] - qy * t[k, 0])
            acc += g[j] * (exact - quad)
        out[k] += acc / L[k]


@nb.njit(cache=True, parallel=True)
def _direct_sum(kind, xt, xs, gs, sig, u):
    for i in nb.prange(xt.shape[0]):
        ux = 0.0
        uy = 0.0
        for j in range(xs.shape[0]):
            dx = xt[i, 0] - xs[j, 0]
            dy = xt[i, 1] - xs[j, 1]
            r2 = dx * dx + dy * dy
            if r2 > 0.0:
                f = gs[j] * core_factor(kind, r2, sig)
                ux -= f * dy
                uy += f * dx
        u[i, 0] = ux
        u[i, 1] = uy


def _direct_fallback(
    xs, gamma, sigma, targets=None, core="gaussian-2", tol=1e-6, method="auto", comm=None
):
    """Direct (3-19) with the signature of :func:`sphvortex.vortex.fmm.biot_savart`."""
    xs = np.ascontiguousarray(xs, dtype=np.float64)
    xt = xs if targets is None else np.ascontiguousarray(targets, dtype=np.float64)
    u = np.zeros((len(xt), 2))
    _direct_sum(cores.get(core, "core").kind, xt, xs, np.asarray(gamma, float), sigma, u)
    return u


def _biot_savart():
    # the fast sum is swapped in here only; the private direct sum stands in while the
    # fast-multipole module cannot be imported (it is developed alongside)
    try:
        from .fmm import biot_savart
    except ImportError:  # pragma: no cover - depends on the sibling module's state
        return _direct_fallback
    return biot_savart
