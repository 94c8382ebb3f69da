r"""Closed-form integrals of straight panels (:mod:`sphvortex.vortex.panels`).

The velocity :math:`V_k` of a constant unit sheet on one panel and the
single-layer integral :math:`\int_k G\,ds` behind the interior vorticity's
velocity, at a point; the influence matrix :math:`B_{ik}` of the discrete
(3-15) by the reciprocity formula; and the exact sums of (3-14) over all
panels, which the treecode of :mod:`sphvortex.vortex.panel_tree` also uses at
its leaves (:func:`_panel_sum`). Notation and signs as in
:mod:`sphvortex.vortex.panels`.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

_INV2PI = 1.0 / (2.0 * math.pi)
_INV4PI = 1.0 / (4.0 * math.pi)

#: what a sum of (3-14) over panels gives: the velocity of the bound sheet g (the
#: ``V_k`` of the module docstring of :mod:`sphvortex.vortex.panels`), or that of the
#: interior vorticity 2 Omega, omega0 sum_k t_k int_k G ds
SHEET, ROTATION = 0, 1
#: the sheet density passed with a ROTATION sum, which has none
NO_SHEET = np.zeros(0)


@nb.njit(cache=True, inline="always")
def _panel_unit(x, y, ax, ay, tx, ty, L):
    """Tangential and normal factors of the velocity of a unit sheet on one panel."""
    dx = x - ax
    dy = y - ay
    xi = dx * tx + dy * ty
    eta = dx * ty - dy * tx
    ra2 = xi * xi + eta * eta
    rb2 = (xi - L) * (xi - L) + eta * eta
    if eta == 0.0 and 0.0 < xi < L:
        # on the panel itself: the principal value (mean of the two sides)
        th = 0.0
    else:
        th = math.atan2(eta * L, xi * (xi - L) + eta * eta)
    return th * _INV2PI, math.log(rb2 / ra2) * _INV4PI


@nb.njit(cache=True, inline="always")
def _f_arg(u, v):
    # antiderivative in u of atan2(v, u): u atan2(v, u) + (v/2) ln(u^2 + v^2)
    s = u * u + v * v
    if s == 0.0:
        return 0.0
    return u * math.atan2(v, u) + 0.5 * v * math.log(s)


@nb.njit(cache=True)
def _subtended(yx, yy, px, py, qx, qy):
    # arg(y - q) - arg(y - p) in (-pi, pi]: minus the angle theta the panel p -> q
    # subtends at y (theta > 0 on the outer side, where (t, n) is left-handed)
    rax = yx - px
    ray = yy - py
    rbx = yx - qx
    rby = yy - qy
    return math.atan2(rax * rby - ray * rbx, rax * rbx + ray * rby)


@nb.njit(cache=True)
def _angle_integral(px, py, qx, qy, cx, cy, ex, ey, L):
    """Integral over the segment c + s e (0 <= s <= L) of arg(y - q) - arg(y - p).

    The angle is arg(y - q) - arg(y - p) (mod 2 pi); each arg is continuous
    along the segment, so the integral is that of the two atan2 terms in the
    segment's own frame, plus the constant multiple of 2 pi fixed at the
    segment's midpoint.
    """
    u1 = (cx - px) * ex + (cy - py) * ey
    v1 = -(cx - px) * ey + (cy - py) * ex
    u2 = (cx - qx) * ex + (cy - qy) * ey
    v2 = -(cx - qx) * ey + (cy - qy) * ex
    val = (_f_arg(u2 + L, v2) - _f_arg(u2, v2)) - (_f_arg(u1 + L, v1) - _f_arg(u1, v1))
    h = 0.5 * L
    split = math.atan2(v2, u2 + h) - math.atan2(v1, u1 + h)
    direct = _subtended(cx + h * ex, cy + h * ey, px, py, qx, qy)
    m = round((direct - split) / (2.0 * math.pi))
    return val + 2.0 * math.pi * m * L


@nb.njit(cache=True, parallel=True)
def _influence(a, b, t, L, out):
    n = L.shape[0]
    for i in nb.prange(n):
        for k in range(n):
            if k == i:
                # along its own panel the PV vanishes; the interior limit is the jump -1/2
                out[i, k] = -0.5 * L[i]
            else:
                # int_i t_i . V_k dsigma = -(1/2pi) int_k theta_i ds (reciprocity of the
                # double integral; theta_i = angle panel i subtends = -(arg difference))
                out[i, k] = _INV2PI * _angle_integral(
                    a[i, 0], a[i, 1], b[i, 0], b[i, 1], a[k, 0], a[k, 1], t[k, 0], t[k, 1], L[k]
                )


@nb.njit(cache=True, inline="always")
def _half_ulog(u, eta2):
    # u ln(u^2 + eta^2), with the limit 0 at u = eta = 0
    s = u * u + eta2
    if s == 0.0:
        return 0.0
    return u * math.log(s)


@nb.njit(cache=True, inline="always")
def _patch_unit(x, y, ax, ay, tx, ty, L):
    r""":math:`\int_k G(x - y)\,ds` of one panel, :math:`G = -\ln|x - y|/(2\pi)`."""
    dx = x - ax
    dy = y - ay
    xi = dx * tx + dy * ty
    eta = dx * ty - dy * tx
    u1 = -xi
    u2 = L - xi
    e2 = eta * eta
    th = 0.0
    if eta != 0.0:
        th = math.atan2(eta * L, xi * (xi - L) + e2)
    # int_{u1}^{u2} (1/2) ln(u^2 + eta^2) du
    p = 0.5 * (_half_ulog(u2, e2) - _half_ulog(u1, e2)) - L + eta * th
    return -_INV2PI * p


@nb.njit(cache=True, inline="always")
def _panel_sum(kind, zx, zy, a, t, L, g, omega0, k0, k1, ux, uy):
    # (ux, uy) plus the velocity at z of panels k0:k1, added panel by panel: the sheet
    # g (kind SHEET; omega0 unused) or the interior vorticity omega0 (ROTATION; g unused)
    if kind == SHEET:
        for k in range(k0, k1):
            ft, fn = _panel_unit(zx, zy, a[k, 0], a[k, 1], t[k, 0], t[k, 1], L[k])
            ux += g[k] * (ft * t[k, 0] + fn * t[k, 1])
            uy += g[k] * (ft * t[k, 1] - fn * t[k, 0])
    else:
        # u(x) = omega0 * sum_k t_k * int_k G(x - y) ds,  G = -(1/2pi) ln|x - y|
        for k in range(k0, k1):
            f = omega0 * _patch_unit(zx, zy, a[k, 0], a[k, 1], t[k, 0], t[k, 1], L[k])
            ux += f * t[k, 0]
            uy += f * t[k, 1]
    return ux, uy


@nb.njit(cache=True, parallel=True)
def _exact_velocity(kind, a, t, L, g, omega0, x, out):
    # the O(m N) sum over all panels at every point (see _panel_sum)
    n = L.shape[0]
    for i in nb.prange(x.shape[0]):
        ux, uy = _panel_sum(kind, x[i, 0], x[i, 1], a, t, L, g, omega0, 0, n, 0.0, 0.0)
        out[i, 0] = ux
        out[i, 1] = uy
