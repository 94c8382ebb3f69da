r"""Contours and geometry queries of the panel bodies (:mod:`sphvortex.vortex.panels`).

Checking and resampling the contour a body is given as, the test that it is
simple, the nearest panel, signed wall distance and mirror image of points,
and the treecode's cost model per target point.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..errors import ConfigError, check_int


# ---- input helpers ---------------------------------------------------------------
def _points_array(name, points) -> np.ndarray:
    try:
        p = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError):
        raise ConfigError(name, "allowed: an (n, 2) array of finite contour points") from None
    if p.ndim != 2 or p.shape[1] != 2:
        raise ConfigError(name, f"got shape {p.shape}; allowed: an (n, 2) array of contour points")
    if not np.all(np.isfinite(p)):
        raise ConfigError(name, "contains NaN or inf; allowed: finite floats")
    if len(p) > 1 and np.array_equal(p[0], p[-1]):
        p = p[:-1]  # a closed polyline may repeat its first point
    if len(p) < 3:
        raise ConfigError(name, f"got {len(p)} distinct points; allowed: at least 3")
    return np.ascontiguousarray(p)


def _vector(name, v, n=None):
    try:
        a = np.asarray(v, dtype=np.float64)
    except (TypeError, ValueError):
        raise ConfigError(name, "allowed: a 2-vector of finite floats") from None
    if a.shape == (2,) and n is not None:
        a = np.broadcast_to(a, (n, 2))
    want = "(2,)" if n is None else f"(2,) or ({n}, 2)"
    if (n is None and a.shape != (2,)) or (n is not None and a.shape != (n, 2)):
        raise ConfigError(name, f"got shape {a.shape}; allowed: shape {want}")
    if not np.all(np.isfinite(a)):
        raise ConfigError(name, "contains NaN or inf; allowed: finite floats")
    return np.ascontiguousarray(a)


def resample_polygon(points, n: int) -> np.ndarray:
    r"""Vertices of ``n`` panels on the closed polyline ``points``.

    If ``n`` is at least the number of polyline edges, every original vertex
    is kept (corners stay sharp) and each edge is split into a number of equal
    panels proportional to its length (largest-remainder rounding, at least
    one). Otherwise the polyline is resampled at ``n`` equal arc lengths,
    which suits densely sampled smooth contours.
    """
    p = _points_array("points", points)
    n = check_int("n", n, 3, 10**6)
    q = np.roll(p, -1, axis=0)
    seg = np.hypot(*(q - p).T)
    if np.any(seg <= 0.0):
        raise ConfigError("points", "two consecutive contour points coincide")
    m = len(p)
    if n >= m:
        share = seg / seg.sum() * n
        k = np.maximum(1, np.floor(share).astype(np.int64))
        # largest remainder, deterministic tie-break by edge index
        order = np.argsort(-(share - np.floor(share)), kind="stable")
        i = 0
        while k.sum() < n:
            k[order[i % m]] += 1
            i += 1
        while k.sum() > n:
            j = np.argmax(np.where(k > 1, k - share, -np.inf))
            k[j] -= 1
        out = [p[e] + (q[e] - p[e]) * (np.arange(k[e])[:, None] / k[e]) for e in range(m)]
        return np.concatenate(out)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    st = np.arange(n) * (s[-1] / n)
    closed = np.vstack([p, p[:1]])
    return np.column_stack([np.interp(st, s, closed[:, 0]), np.interp(st, s, closed[:, 1])])


def _points_array_any(name, x) -> np.ndarray:
    """``x`` as an (m, 2) float64 array (m may be 0)."""
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise ConfigError(name, "allowed: an (m, 2) array of finite floats") from None
    if a.ndim == 1 and a.shape == (2,):
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != 2:
        raise ConfigError(name, f"got shape {a.shape}; allowed: an (m, 2) array")
    if not np.all(np.isfinite(a)):
        raise ConfigError(name, "contains NaN or inf; allowed: finite floats")
    return np.ascontiguousarray(a)


# ---- geometry queries -----------------------------------------------------------
@nb.njit(cache=True)
def _segments_cross(p, q, r, s):
    # proper intersection of segments pq and rs (shared end points excluded). An
    # orientation within round-off of zero counts as collinear, not as a side: the
    # panels of one straight oblique side are collinear, and their rounded cross
    # products took either sign and read as crossings
    tol = 1e-12 * (
        (q[0] - p[0]) ** 2 + (q[1] - p[1]) ** 2 + (s[0] - r[0]) ** 2 + (s[1] - r[1]) ** 2
    )
    d1 = (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
    d2 = (q[0] - p[0]) * (s[1] - p[1]) - (q[1] - p[1]) * (s[0] - p[0])
    d3 = (s[0] - r[0]) * (p[1] - r[1]) - (s[1] - r[1]) * (p[0] - r[0])
    d4 = (s[0] - r[0]) * (q[1] - r[1]) - (s[1] - r[1]) * (q[0] - r[0])
    if abs(d1) <= tol or abs(d2) <= tol or abs(d3) <= tol or abs(d4) <= tol:
        return False
    return d1 * d2 < 0.0 and d3 * d4 < 0.0


@nb.njit(cache=True)
def _first_crossing(v):
    n = v.shape[0]
    for i in range(n):
        for j in range(i + 2, n):
            if i == 0 and j == n - 1:
                continue
            if _segments_cross(v[i], v[(i + 1) % n], v[j], v[(j + 1) % n]):
                return i, j
    return -1, -1


@nb.njit(cache=True, parallel=True)
def _nearest(a, t, L, x, kmin, dist, xim):
    """Nearest panel, signed wall distance (< 0 inside) and mirror image of each point."""
    n = L.shape[0]
    for i in nb.prange(x.shape[0]):
        best = np.inf
        kb = 0
        sb = 0.0
        for k in range(n):
            dx = x[i, 0] - a[k, 0]
            dy = x[i, 1] - a[k, 1]
            s = dx * t[k, 0] + dy * t[k, 1]
            if s < 0.0:
                s = 0.0
            elif s > L[k]:
                s = L[k]
            ex = dx - s * t[k, 0]
            ey = dy - s * t[k, 1]
            d2 = ex * ex + ey * ey
            if d2 < best:
                best = d2
                kb = k
                sb = s
        kmin[i] = kb
        dx = x[i, 0] - a[kb, 0]
        dy = x[i, 1] - a[kb, 1]
        eta = dx * t[kb, 1] - dy * t[kb, 0]
        if 0.0 < sb < L[kb]:
            dist[i] = eta
            # reflection across the panel's line (the flat-wall image)
            xim[i, 0] = x[i, 0] - 2.0 * eta * t[kb, 1]
            xim[i, 1] = x[i, 1] + 2.0 * eta * t[kb, 0]
        else:
            # nearest point is a vertex: the sign comes from the bisector normal there
            if sb == 0.0:
                kp = kb - 1 if kb > 0 else n - 1
                vx = a[kb, 0]
                vy = a[kb, 1]
            else:
                kp = kb + 1 if kb < n - 1 else 0
                vx = a[kp, 0]
                vy = a[kp, 1]
            bx = t[kb, 1] + t[kp, 1]
            by = -t[kb, 0] - t[kp, 0]
            ex = x[i, 0] - vx
            ey = x[i, 1] - vy
            r = math.sqrt(ex * ex + ey * ey)
            dist[i] = r if ex * bx + ey * by >= 0.0 else -r
            # point reflection through the vertex (reflection across the tangent there)
            xim[i, 0] = 2.0 * vx - x[i, 0]
            xim[i, 1] = 2.0 * vy - x[i, 1]


@nb.njit(cache=True)
def _target_cost(x, cx, cy, R, out):
    # the model of Panels.target_cost, 1 + 23 max(0, 1 - s/R)^2, s clipped at 0
    for i in range(x.shape[0]):
        dx = x[i, 0] - cx
        dy = x[i, 1] - cy
        # sqrt, not hypot: less than half the time, and the model needs no overflow guard
        c = min(max(1.0 - (math.sqrt(dx * dx + dy * dy) - R) / R, 0.0), 1.0)
        out[i] = 1.0 + 23.0 * c * c
