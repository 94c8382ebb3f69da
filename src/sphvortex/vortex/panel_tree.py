r"""Treecode for the velocities (3-14) of the panels (:mod:`sphvortex.vortex.panels`).

Nodes are contiguous panel ranges, halved down to leaves of at most
``_LEAF`` panels; a node whose vertices lie within :math:`R` of its centre
:math:`c` acts on a target with :math:`R/|z - c| \le 1/2` through a
truncated multipole series, and nearer targets open it, down to the exact
panel integrals at a leaf. A target then costs :math:`O(\log N)` panel-sized
work instead of :math:`O(N)`. One walk serves both expansions: the Cauchy
integral of the bound sheet (:meth:`~sphvortex.vortex.panels.Panels.sheet_velocity`)
and the logarithmic potential of the panels' line sources behind the
interior vorticity's velocity
(:meth:`~sphvortex.vortex.panels.Panels.rotation_velocity`).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .panel_integrals import _INV2PI, NO_SHEET, SHEET, _panel_sum

#: most panels in a leaf
_LEAF = 8
#: a node acts through its series on targets with R/|z - c| <= _THETA
_THETA = 0.5


@nb.njit(cache=True)
def _node_moments(a, b, tc, w, nstart, nend, ncx, ncy, nrad, p, mom):
    r"""Scaled moments :math:`\tilde a_n = R^{-n-1}\sum_k w_k\int_k(\zeta - c)^n ds`.

    Along panel :math:`k`, :math:`ds = d\zeta/\tau_k`, so each integral is
    :math:`R^{n+1}(w_b^{n+1} - w_a^{n+1})/((n+1)\tau_k)` in the scaled
    coordinate :math:`w = (\zeta - c)/R`, :math:`|w| \le 1`.
    """
    for i in range(nstart.shape[0]):
        c = complex(ncx[i], ncy[i])
        inv = 1.0 / nrad[i]
        for n in range(p):
            mom[i, n] = 0.0
        for k in range(nstart[i], nend[i]):
            wa = (complex(a[k, 0], a[k, 1]) - c) * inv
            wb = (complex(b[k, 0], b[k, 1]) - c) * inv
            f = w[k] / tc[k]
            pa = wa
            pb = wb
            for n in range(p):
                mom[i, n] += f * (pb - pa) / (n + 1)
                pa *= wa
                pb *= wb


@nb.njit(cache=True, inline="always")
def _terms(x, log_tol, pmax):
    # smallest p with x^p (1 + x)/(1 - x) <= tol: the dropped tail of the series relative
    # to the node's own reference sum, sum |w| ds / |z - zeta| >= sum |w| L / (r + R)
    if x <= 0.0:
        return 1
    p = math.ceil((log_tol - math.log((1.0 + x) / (1.0 - x))) / math.log(x))
    return max(1, min(p, pmax))


@nb.njit(cache=True, parallel=True)
def _tree_velocity(
    kind, a, t, L, g, omega0, nstart, nend, nleft, ncx, ncy, nrad, m1, m2, log_tol, x, out
):
    # The velocity (3-14) of the sheet g (kind SHEET: moments of g in m1, p terms; m2 and
    # omega0 unused) or of the interior vorticity omega0 (ROTATION: moments of t_x in m1,
    # of t_y in m2, p + 1 terms; g unused) at the points x. The kind's tests sit outside
    # the loops over terms and panels: one walk for both took as long as the two copies
    # it replaced (sheet 167.0 against 165.9 ms, rotation 277.8 against 276.0 ms, 2e5
    # points around 300 panels, tol 1e-6; medians of 8 interleaved runs, within noise).
    m = x.shape[0]
    pmax = m1.shape[1] if kind == SHEET else m1.shape[1] - 1
    for i in nb.prange(m):
        zx = x[i, 0]
        zy = x[i, 1]
        # depth-first in a fixed order (left child first): each target sums its nodes in
        # the same order whatever the thread count
        stack = np.empty(64, np.int64)
        top = 0
        stack[0] = 0
        f = 0.0j
        ux = 0.0
        uy = 0.0
        while top >= 0:
            nd = stack[top]
            top -= 1
            dz = complex(zx - ncx[nd], zy - ncy[nd])
            r = abs(dz)
            if nrad[nd] <= _THETA * r:
                p = _terms(nrad[nd] / r, log_tol, pmax)
                rho = nrad[nd] / dz
                if kind == SHEET:
                    f += _sheet_series(m1, nd, p, rho)
                else:
                    ux, uy = _rotation_series(m1, m2, nd, p, rho, r, nrad[nd], omega0, ux, uy)
            elif nleft[nd] < 0:
                ux, uy = _panel_sum(kind, zx, zy, a, t, L, g, omega0, nstart[nd], nend[nd], ux, uy)
            else:
                top += 1
                stack[top] = nleft[nd] + 1
                top += 1
                stack[top] = nleft[nd]
        if kind == SHEET:
            # u_x - i u_y = f / (2 pi i)
            out[i, 0] = ux + f.imag * _INV2PI
            out[i, 1] = uy + f.real * _INV2PI
        else:
            out[i, 0] = ux
            out[i, 1] = uy


@nb.njit(cache=True, inline="always")
def _sheet_series(mom, nd, p, rho):
    # the Cauchy integral sum_k g_k int_k ds / (z - zeta) of node nd, rho = R/(z - c)
    s = mom[nd, p - 1]
    for n in range(p - 2, -1, -1):
        s = s * rho + mom[nd, n]
    return s * rho


@nb.njit(cache=True, inline="always")
def _rotation_series(mx, my, nd, p, rho, r, R, omega0, ux, uy):
    # (ux, uy) plus omega0 sum_k t_k int_k G ds of node nd, G = -ln|z - zeta|/(2 pi); about
    # the node's centre int ln|z - zeta| ds = R Re[mu_0 ln(z - c) - sum_{n>=1} mu_n rho^n / n],
    # rho = R/(z - c), with mu_n the moments of _node_moments (weights t_x in mx, t_y in my)
    sx = mx[nd, p] / p
    sy = my[nd, p] / p
    for n in range(p - 1, 0, -1):
        sx = sx * rho + mx[nd, n] / n
        sy = sy * rho + my[nd, n] / n
    lr = math.log(r)
    c = -omega0 * _INV2PI * R
    ux += c * (mx[nd, 0].real * lr - (sx * rho).real)
    uy += c * (my[nd, 0].real * lr - (sy * rho).real)
    return ux, uy


def _series_order(tol: float) -> int:
    # terms for the worst accepted ratio R/r = _THETA (see _terms)
    th = _THETA
    return math.ceil(math.log(tol * (1.0 - th) / (1.0 + th)) / math.log(th))


def panel_tree(start: np.ndarray, end: np.ndarray, tangent: np.ndarray) -> dict[str, np.ndarray]:
    """The treecode's nodes over the panels ``start -> end``.

    Contiguous panel ranges, halved down to at most ``_LEAF`` panels, the two
    children of a node stored side by side (``left``: the first, -1 at a leaf);
    centres ``cx``, ``cy`` and enclosing radii ``rad`` of their vertices.
    """
    n = len(start)
    first, last, left = [0], [n], []
    i = 0
    while i < len(first):
        a, b = first[i], last[i]
        if b - a > _LEAF:
            h = (a + b) // 2
            left.append(len(first))
            first += [a, h]
            last += [h, b]
        else:
            left.append(-1)
        i += 1
    cx, cy, rad = [], [], []
    for a, b in zip(first, last, strict=True):
        v = np.vstack([start[a:b], end[a:b]])
        # the bounding-box centre: near the chord midpoint of an arc, where the
        # enclosing radius (and so the series length) is smallest
        c = 0.5 * (v.min(axis=0) + v.max(axis=0))
        cx.append(c[0])
        cy.append(c[1])
        rad.append(float(np.max(np.hypot(*(v - c).T))))
    return {
        "start": np.array(first, np.int64),
        "end": np.array(last, np.int64),
        "left": np.array(left, np.int64),
        "cx": np.array(cx),
        "cy": np.array(cy),
        "rad": np.array(rad),
        "tc": tangent[:, 0] + 1j * tangent[:, 1],
    }


def tree_velocity(kind, panels, tree, w, x: np.ndarray, tol: float, out: np.ndarray) -> None:
    r"""Velocity (3-14) at ``x`` into ``out`` by the treecode, ``tol`` in (0, 0.1].

    ``kind`` is ``SHEET`` (``w``: the sheet density ``g`` per panel) or
    ``ROTATION`` (``w``: :math:`2\Omega`); ``panels`` a
    :class:`~sphvortex.vortex.panels.Panels` and ``tree`` its :func:`panel_tree`.
    """
    a, b, t, L = panels.start, panels.end, panels.tangent, panels.length
    pmax = _series_order(tol)
    geo = tree["start"], tree["end"], tree["cx"], tree["cy"], tree["rad"]
    nodes = len(tree["start"])
    if kind == SHEET:
        g, omega0 = w, 0.0
        m1 = np.empty((nodes, pmax), np.complex128)
        _node_moments(a, b, tree["tc"], g, *geo, pmax, m1)
        m2 = m1
    else:
        # the log potential's series starts one term later: p + 1 moments
        g, omega0 = NO_SHEET, w
        m1 = np.empty((nodes, pmax + 1), np.complex128)
        m2 = np.empty_like(m1)
        _node_moments(a, b, tree["tc"], t[:, 0].copy(), *geo, pmax + 1, m1)
        _node_moments(a, b, tree["tc"], t[:, 1].copy(), *geo, pmax + 1, m2)
    _tree_velocity(kind, a, t, L, g, omega0, tree["start"], tree["end"], tree["left"],
                   tree["cx"], tree["cy"], tree["rad"], m1, m2, math.log(tol), x, out)  # fmt: skip
