r"""Two-dimensional body and region descriptions shared by SPH and the vortex method.

A :class:`Body` is a closed curve: a :class:`Circle`, an :class:`Ellipse`,
a :class:`Rectangle`, a :class:`Polygon`, or a polygon read from a CSV file of contour points
(:meth:`Polygon.from_csv`); the built-in sections are a NACA four-digit airfoil
(:class:`Naca`, a cosine-spaced polygon) and flat plates with square
(:class:`Plate`) or round (:class:`RoundedPlate`) ends. :func:`rotated` turns
any of them rigidly about a point. Every body answers the same queries, vectorised
over points ``x`` of shape ``(N, 2)``:

- :meth:`~Body.signed_distance` :math:`d(x)`, **negative inside** the body,
  positive outside (in the fluid around a solid, or outside a fluid region);
- :meth:`~Body.nearest_point` :math:`x_w`, the closest point of the contour;
- :meth:`~Body.normal` :math:`n = \nabla d`, the unit **outward** normal (out
  of the body; into the fluid around a solid), so that
  :math:`x = x_w + d\,n`;
- :meth:`~Body.contains`, strictly inside (:math:`d < 0`);
- :meth:`~Body.discretize`, a :class:`Contour` of straight panels with
  vertices on the curve, their midpoints, outward normals and arc lengths,
  counter-clockwise, for boundary-integral and sheet-release schemes.

The same objects describe fluid *regions* for the lattice fill
(:mod:`sphvortex.sph.lattice`): there "inside" means fluid.

:func:`geometry_from_config` turns configuration values (TOML tables or short
strings) into bodies, raising :class:`~sphvortex.errors.ConfigError` that names
the parameter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numba as nb
import numpy as np

from ..errors import ConfigError

__all__ = [
    "Body",
    "Circle",
    "Contour",
    "Ellipse",
    "Naca",
    "Plate",
    "Polygon",
    "Rectangle",
    "RoundedPlate",
    "geometry_from_config",
    "rotated",
    "scaled",
]


def _points(x) -> np.ndarray:
    x = np.asarray(x, dtype=np.float64)
    if x.ndim == 1 and x.shape[0] == 2:
        x = x[None, :]
    if x.ndim != 2 or x.shape[1] != 2:
        raise ConfigError("x", f"points must have shape (N, 2), got {x.shape}")
    return np.ascontiguousarray(x)


@dataclass(frozen=True)
class Contour:
    r"""A closed curve discretised into straight panels, counter-clockwise.

    Panel :math:`k` runs from ``vertices[k]`` to ``vertices[(k + 1) % M]``.

    Attributes
    ----------
    vertices : ndarray, shape (M, 2)
        Panel end points, on the exact curve.
    points : ndarray, shape (M, 2)
        Panel midpoints (collocation points).
    normals : ndarray, shape (M, 2)
        Unit outward normals of the panels.
    tangents : ndarray, shape (M, 2)
        Unit tangents, counter-clockwise: :math:`\tau = (-n_y, n_x)`.
    lengths : ndarray, shape (M,)
        Panel lengths :math:`\Delta s_k`.
    s : ndarray, shape (M,)
        Arc length from ``vertices[0]`` to each midpoint.
    """

    vertices: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    tangents: np.ndarray
    lengths: np.ndarray
    s: np.ndarray

    @classmethod
    def from_vertices(cls, vertices) -> Contour:
        """Panels joining consecutive ``vertices`` (counter-clockwise, closed)."""
        v = np.ascontiguousarray(vertices, dtype=np.float64)
        nxt = np.roll(v, -1, axis=0)
        edge = nxt - v
        lengths = np.hypot(edge[:, 0], edge[:, 1])
        tangents = edge / lengths[:, None]
        # Outward for a counter-clockwise curve: the tangent turned clockwise.
        normals = np.column_stack([tangents[:, 1], -tangents[:, 0]])
        s = np.cumsum(lengths) - 0.5 * lengths
        return cls(v, 0.5 * (v + nxt), normals, tangents, lengths, s)

    def __len__(self) -> int:
        return self.vertices.shape[0]

    @property
    def perimeter(self) -> float:
        """Sum of the panel lengths."""
        return float(self.lengths.sum())

    @property
    def area(self) -> float:
        """Enclosed area of the panel polygon (shoelace formula)."""
        v = self.vertices
        w = np.roll(v, -1, axis=0)
        return float(0.5 * np.sum(v[:, 0] * w[:, 1] - w[:, 0] * v[:, 1]))


class Body:
    """Base class of closed 2D curves (see the module docstring for conventions)."""

    kind = "body"

    def signed_distance(self, x) -> np.ndarray:
        """Signed distance to the contour, negative inside; shape (N,)."""
        return self.query(x)[0]

    def nearest_point(self, x) -> np.ndarray:
        """Closest contour point :math:`x_w` of each point; shape (N, 2)."""
        return self.query(x)[1]

    def normal(self, x) -> np.ndarray:
        r"""Unit outward normal :math:`\nabla d` at the nearest contour point; shape (N, 2)."""
        return self.query(x)[2]

    def contains(self, x) -> np.ndarray:
        """True strictly inside the body; shape (N,)."""
        return self.signed_distance(x) < 0.0

    def query(self, x) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(signed_distance, nearest_point, normal)`` in one pass."""
        raise NotImplementedError

    def discretize(self, ds: float) -> Contour:
        """Panels of length at most ``ds`` (vertices exactly on the curve)."""
        raise NotImplementedError

    @property
    def area(self) -> float:
        """Exact enclosed area."""
        raise NotImplementedError

    @property
    def perimeter(self) -> float:
        """Exact length of the contour."""
        raise NotImplementedError

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper corners of the bounding box."""
        raise NotImplementedError

    @property
    def min_curvature_radius(self) -> float:
        """Smallest radius of curvature of the smooth parts of the contour.

        ``inf`` for a contour of straight pieces (a polygon, whose corners
        are corners, not tight curves).
        """
        return math.inf

    @staticmethod
    def _check_ds(ds):
        ds = float(ds)
        if not (ds > 0.0 and math.isfinite(ds)):
            raise ConfigError("ds", f"panel length must be finite and > 0, got {ds}")
        return ds


class Circle(Body):
    r"""Circle of centre :math:`c` and radius :math:`R`: :math:`d(x) = |x - c| - R`.

    Parameters
    ----------
    center : (float, float)
    radius : float
        :math:`R > 0`.
    """

    kind = "circle"

    def __init__(self, center, radius: float):
        c = np.asarray(center, dtype=np.float64).reshape(-1)
        if c.shape != (2,) or not np.all(np.isfinite(c)):
            raise ConfigError("center", f"need two finite coordinates, got {center!r}")
        radius = float(radius)
        if not (radius > 0.0 and math.isfinite(radius)):
            raise ConfigError("radius", f"must be finite and > 0, got {radius}")
        self.center = c
        self.radius = radius

    def __repr__(self):
        return f"Circle(center={self.center.tolist()}, radius={self.radius:g})"

    def query(self, x):
        x = _points(x)
        rel = x - self.center
        r = np.hypot(rel[:, 0], rel[:, 1])
        n = np.empty_like(rel)
        ok = r > 0.0
        n[ok] = rel[ok] / r[ok, None]
        # The centre is equidistant from the whole circle: pick +x.
        n[~ok] = (1.0, 0.0)
        return r - self.radius, self.center + self.radius * n, n

    def discretize(self, ds):
        ds = self._check_ds(ds)
        m = max(3, math.ceil(2.0 * math.pi * self.radius / ds))
        th = 2.0 * math.pi * np.arange(m) / m
        v = self.center + self.radius * np.column_stack([np.cos(th), np.sin(th)])
        return Contour.from_vertices(v)

    @property
    def area(self):
        return math.pi * self.radius**2

    @property
    def perimeter(self):
        return 2.0 * math.pi * self.radius

    @property
    def bounds(self):
        return self.center - self.radius, self.center + self.radius

    @property
    def min_curvature_radius(self):
        return self.radius


def _query_in_frame(x, center, rot, kernel, *shape):
    """:meth:`Body.query` of a shape whose compiled ``kernel`` works in its own frame.

    The points go to the frame centred at ``center`` and turned by ``rot``
    (local = ``(x - center) @ rot``); ``kernel(*shape, y, dist, near,
    normal)`` fills the answers there, which are turned back.
    """
    x = _points(x)
    y = np.ascontiguousarray((x - center) @ rot)
    n = y.shape[0]
    dist, near, normal = np.empty(n), np.empty((n, 2)), np.empty((n, 2))
    kernel(*shape, y, dist, near, normal)
    return dist, near @ rot.T + center, normal @ rot.T


@nb.njit(cache=True)
def _ellipse_root(r0, z0, z1, g):
    # bisection for s with (r0 z0/(s + r0))^2 + (z1/(s + 1))^2 = 1 (Eberly 2013,
    # "Distance from a point to an ellipse"): robust for every point, including
    # those near the evolute where Newton's method on the angle stalls
    n0 = r0 * z0
    s0 = z1 - 1.0
    s1 = 0.0 if g < 0.0 else math.hypot(n0, z1) - 1.0
    s = 0.0
    for _ in range(160):
        s = 0.5 * (s0 + s1)
        if s == s0 or s == s1:
            break
        a = n0 / (s + r0)
        b = z1 / (s + 1.0)
        gs = a * a + b * b - 1.0
        if gs > 0.0:
            s0 = s
        elif gs < 0.0:
            s1 = s
        else:
            break
    return s


@nb.njit(cache=True, parallel=True)
def _ellipse_query(e0, e1, y, dist, near, normal):
    # e0 >= e1 > 0 the semi-axes along the local x and y; y in the local frame
    for p in nb.prange(y.shape[0]):
        sx = 1.0 if y[p, 0] >= 0.0 else -1.0
        sy = 1.0 if y[p, 1] >= 0.0 else -1.0
        y0 = abs(y[p, 0])
        y1 = abs(y[p, 1])
        if y1 > 0.0:
            if y0 > 0.0:
                z0 = y0 / e0
                z1 = y1 / e1
                g = z0 * z0 + z1 * z1 - 1.0
                if g != 0.0:
                    r0 = (e0 / e1) ** 2
                    s = _ellipse_root(r0, z0, z1, g)
                    x0 = r0 * y0 / (s + r0)
                    x1 = y1 / (s + 1.0)
                else:
                    x0, x1 = y0, y1
            else:
                x0, x1 = 0.0, e1
        else:
            num = e0 * y0
            den = e0 * e0 - e1 * e1
            if num < den:
                q = num / den
                x0 = e0 * q
                x1 = e1 * math.sqrt(max(1.0 - q * q, 0.0))
            else:
                x0, x1 = e0, 0.0
        inside = (y0 / e0) ** 2 + (y1 / e1) ** 2 < 1.0
        d = math.hypot(x0 - y0, x1 - y1)
        dist[p] = -d if inside else d
        # outward normal: the gradient of x^2/e0^2 + y^2/e1^2 at the wall point
        gx = x0 / (e0 * e0)
        gy = x1 / (e1 * e1)
        gn = math.hypot(gx, gy)
        near[p, 0] = sx * x0
        near[p, 1] = sy * x1
        normal[p, 0] = sx * gx / gn
        normal[p, 1] = sy * gy / gn


class Ellipse(Body):
    r"""Ellipse of centre :math:`c`, semi-axes :math:`a, b` and orientation :math:`\alpha`.

    In the body frame (axis :math:`a` along :math:`x'` after a
    counter-clockwise rotation by :math:`\alpha`) the contour is
    :math:`x'^2/a^2 + y'^2/b^2 = 1`. The signed distance is exact: the
    nearest contour point is the root of

    .. math:: \Big(\frac{a\,y'_0}{t + a^2}\Big)^2
              + \Big(\frac{b\,y'_1}{t + b^2}\Big)^2 = 1

    found by bisection (Eberly 2013), robust for every point, inside or
    outside, including those on the evolute. The curvature at the
    parameter :math:`\theta` (:math:`x' = a\cos\theta`,
    :math:`y' = b\sin\theta`) is

    .. math:: \kappa(\theta) = \frac{ab}{(a^2\sin^2\theta + b^2\cos^2\theta)^{3/2}},

    between :math:`\min(a,b)/\max(a,b)^2` and :math:`\max(a,b)/\min(a,b)^2`;
    the perimeter is :math:`4\max(a,b)\,E(1 - \min(a,b)^2/\max(a,b)^2)`
    (complete elliptic integral of the second kind).

    Parameters
    ----------
    center : (float, float)
    a, b : float
        Semi-axes > 0 (along the rotated :math:`x'` and :math:`y'`).
    angle : float
        Counter-clockwise rotation :math:`\alpha` [rad].
    """

    kind = "ellipse"

    def __init__(self, center, a: float, b: float, angle: float = 0.0):
        c = np.asarray(center, dtype=np.float64).reshape(-1)
        if c.shape != (2,) or not np.all(np.isfinite(c)):
            raise ConfigError("center", f"need two finite coordinates, got {center!r}")
        for name, v in (("a", a), ("b", b)):
            v = float(v)
            if not (v > 0.0 and math.isfinite(v)):
                raise ConfigError(name, f"semi-axis must be finite and > 0, got {v}")
        angle = float(angle)
        if not math.isfinite(angle):
            raise ConfigError("angle", f"must be finite, got {angle}")
        self.center, self.a, self.b, self.angle = c, float(a), float(b), angle
        # the query wants the longer semi-axis on the local x: turn by 90 degrees if not
        self._swap = self.b > self.a
        beta = angle + (0.5 * math.pi if self._swap else 0.0)
        ca, sa = math.cos(beta), math.sin(beta)
        self._rot = np.array([[ca, -sa], [sa, ca]])
        self._e = (max(self.a, self.b), min(self.a, self.b))

    def __repr__(self):
        return (
            f"Ellipse(center={self.center.tolist()}, a={self.a:g}, b={self.b:g}, "
            f"angle={self.angle:g})"
        )

    def query(self, x):
        return _query_in_frame(x, self.center, self._rot, _ellipse_query, self._e[0], self._e[1])

    def _arc_parameter(self, m: int):
        # parameter angles of m points equispaced in arc length (via a fine table)
        e0, e1 = self._e
        th = np.linspace(0.0, 2.0 * math.pi, 64 * m + 1)
        speed = np.hypot(e0 * np.sin(th), e1 * np.cos(th))
        s = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(th))])
        return np.interp(np.arange(m) * (s[-1] / m), s, th)

    def discretize(self, ds):
        ds = self._check_ds(ds)
        m = max(8, math.ceil(self.perimeter / ds))
        th = self._arc_parameter(m)
        e0, e1 = self._e
        local = np.column_stack([e0 * np.cos(th), e1 * np.sin(th)])
        return Contour.from_vertices(local @ self._rot.T + self.center)

    def curvature(self, x) -> np.ndarray:
        r"""Curvature :math:`\kappa` at the contour points nearest to ``x``; shape (N,)."""
        e0, e1 = self._e
        _, xw, _ = self.query(x)
        y = (xw - self.center) @ self._rot
        # kappa = e0 e1 / (e0^2 sin^2 + e1^2 cos^2)^(3/2), with cos = y0/e0, sin = y1/e1
        q = (e0 * y[:, 1] / e1) ** 2 + (e1 * y[:, 0] / e0) ** 2
        return e0 * e1 / q**1.5

    @property
    def area(self):
        return math.pi * self.a * self.b

    @property
    def perimeter(self):
        from scipy.special import ellipe

        e0, e1 = self._e
        return float(4.0 * e0 * ellipe(1.0 - (e1 / e0) ** 2))

    @property
    def bounds(self):
        ca, sa = math.cos(self.angle), math.sin(self.angle)
        hx = math.hypot(self.a * ca, self.b * sa)
        hy = math.hypot(self.a * sa, self.b * ca)
        h = np.array([hx, hy])
        return self.center - h, self.center + h

    @property
    def min_curvature_radius(self):
        e0, e1 = self._e
        return e1 * e1 / e0


@nb.njit(cache=True, parallel=True)
def _polygon_query(v, x, dist, near, normal):
    m = v.shape[0]
    for p in nb.prange(x.shape[0]):
        px = x[p, 0]
        py = x[p, 1]
        best = np.inf
        bx = 0.0
        by = 0.0
        be = 0
        inside = False
        for k in range(m):
            ax = v[k, 0]
            ay = v[k, 1]
            k1 = k + 1 if k + 1 < m else 0
            ex = v[k1, 0] - ax
            ey = v[k1, 1] - ay
            # Crossing number with a half-open rule, so a vertex on the ray
            # is counted once.
            if (ay > py) != (v[k1, 1] > py):
                xc = ax + (py - ay) * ex / ey
                if px < xc:
                    inside = not inside
            el2 = ex * ex + ey * ey
            t = ((px - ax) * ex + (py - ay) * ey) / el2
            t = min(max(t, 0.0), 1.0)
            qx = ax + t * ex
            qy = ay + t * ey
            d2 = (px - qx) ** 2 + (py - qy) ** 2
            if d2 < best:
                best = d2
                bx = qx
                by = qy
                be = k
        d = math.sqrt(best)
        near[p, 0] = bx
        near[p, 1] = by
        if d > 1e-14 * (abs(px) + abs(py) + 1.0):
            s = -1.0 if inside else 1.0
            normal[p, 0] = s * (px - bx) / d
            normal[p, 1] = s * (py - by) / d
        else:
            # On the contour: the panel's own outward normal.
            k1 = be + 1 if be + 1 < m else 0
            ex = v[k1, 0] - v[be, 0]
            ey = v[k1, 1] - v[be, 1]
            el = math.sqrt(ex * ex + ey * ey)
            normal[p, 0] = ey / el
            normal[p, 1] = -ex / el
        dist[p] = -d if inside else d


@nb.njit(cache=True)
def _first_crossing(v):
    # First pair of non-adjacent edges that cross properly (O(M^2): fine for
    # contours of a few thousand points); (-1, -1) for a simple polygon.
    m = v.shape[0]
    for a in range(m):
        a1 = (a + 1) % m
        p0x, p0y = v[a, 0], v[a, 1]
        p1x, p1y = v[a1, 0], v[a1, 1]
        for b in range(a + 2, m):
            if a == 0 and b == m - 1:
                continue
            b1 = (b + 1) % m
            q0x, q0y = v[b, 0], v[b, 1]
            q1x, q1y = v[b1, 0], v[b1, 1]
            d1 = (q1x - q0x) * (p0y - q0y) - (q1y - q0y) * (p0x - q0x)
            d2 = (q1x - q0x) * (p1y - q0y) - (q1y - q0y) * (p1x - q0x)
            d3 = (p1x - p0x) * (q0y - p0y) - (p1y - p0y) * (q0x - p0x)
            d4 = (p1x - p0x) * (q1y - p0y) - (p1y - p0y) * (q1x - p0x)
            if d1 * d2 < 0.0 and d3 * d4 < 0.0:
                return a, b
    return -1, -1


class Polygon(Body):
    """Simple polygon through ``vertices``, stored counter-clockwise.

    Parameters
    ----------
    vertices : array_like, shape (M, 2)
        At least 3 corners in order (either orientation); a closing point
        equal to the first and repeated consecutive points are dropped.
    name : str
        What the vertices came from (used in error messages).
    parameter : str
        Configuration parameter reported by :class:`ConfigError`.

    Raises
    ------
    ConfigError
        Fewer than 3 distinct points, non-finite values, zero area, or
        crossing edges.
    """

    kind = "polygon"

    def __init__(self, vertices, name: str = "polygon", parameter: str = "vertices"):
        try:
            v = np.asarray(vertices, dtype=np.float64)
        except (TypeError, ValueError):
            raise ConfigError(parameter, f"{name}: vertices must be numbers") from None
        if v.ndim != 2 or v.shape[1] != 2:
            raise ConfigError(parameter, f"{name}: need an (M, 2) list of points, got {v.shape}")
        if not np.all(np.isfinite(v)):
            raise ConfigError(parameter, f"{name}: non-finite coordinates")
        keep = np.ones(len(v), dtype=bool)
        keep[1:] = np.any(v[1:] != v[:-1], axis=1)
        v = v[keep]
        if len(v) > 1 and np.all(v[-1] == v[0]):
            v = v[:-1]
        if len(v) < 3:
            raise ConfigError(parameter, f"{name}: need at least 3 distinct points, got {len(v)}")
        w = np.roll(v, -1, axis=0)
        area2 = float(np.sum(v[:, 0] * w[:, 1] - w[:, 0] * v[:, 1]))
        scale = float(np.ptp(v, axis=0).max())
        if abs(area2) <= 1e-12 * scale * scale:
            raise ConfigError(parameter, f"{name}: the points enclose no area")
        if area2 < 0.0:
            v = v[::-1].copy()
        a, b = _first_crossing(np.ascontiguousarray(v))
        if a >= 0:
            raise ConfigError(
                parameter,
                f"{name}: edges {a} and {b} cross; the contour must be a simple closed curve",
            )
        self.vertices = np.ascontiguousarray(v)
        self.name = name

    def __repr__(self):
        return f"Polygon({len(self.vertices)} vertices, area={self.area:g})"

    @classmethod
    def from_csv(cls, path, parameter: str = "file") -> Polygon:
        """Polygon through the points of a CSV file.

        The file holds one point per line, ``x,y`` (commas or whitespace);
        blank lines, ``#`` comments and one header line (e.g. ``x,y``) are
        skipped. Columns named ``x`` and ``y`` in the header are used if
        present, else the first two.

        Raises
        ------
        ConfigError
            Missing or unreadable file, a bad line (reported by number), or a
            point set that is not a simple closed contour.
        """
        p = Path(path)
        try:
            text = p.read_text()
        except FileNotFoundError:
            raise ConfigError(parameter, f"contour file not found: {p}") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise ConfigError(parameter, f"cannot read contour file {p}: {exc}") from None
        cols = (0, 1)
        rows = []
        header_seen = False
        for lineno, raw in enumerate(text.splitlines(), start=1):
            line = raw.split("#", 1)[0].strip()
            if not line:
                continue
            fields = [f for f in line.replace(",", " ").replace(";", " ").split() if f]
            try:
                values = [float(f) for f in fields]
            except ValueError:
                if rows or header_seen:
                    raise ConfigError(
                        parameter, f"{p}: line {lineno}: not numbers: {raw.strip()!r}"
                    ) from None
                header_seen = True
                names = [f.strip().lower() for f in fields]
                if "x" in names and "y" in names:
                    cols = (names.index("x"), names.index("y"))
                continue
            if len(values) <= max(cols):
                raise ConfigError(
                    parameter, f"{p}: line {lineno}: need at least {max(cols) + 1} columns"
                )
            rows.append((values[cols[0]], values[cols[1]]))
        if not rows:
            raise ConfigError(parameter, f"{p}: no contour points found")
        return cls(np.array(rows), name=str(p), parameter=parameter)

    def query(self, x):
        x = _points(x)
        n = x.shape[0]
        dist = np.empty(n)
        near = np.empty((n, 2))
        normal = np.empty((n, 2))
        _polygon_query(self.vertices, x, dist, near, normal)
        return dist, near, normal

    def discretize(self, ds):
        ds = self._check_ds(ds)
        v = self.vertices
        w = np.roll(v, -1, axis=0)
        pts = []
        for a, b in zip(v, w, strict=True):
            k = max(1, math.ceil(np.hypot(*(b - a)) / ds))
            t = np.arange(k)[:, None] / k
            pts.append(a + t * (b - a))
        return Contour.from_vertices(np.concatenate(pts))

    @property
    def area(self):
        v = self.vertices
        w = np.roll(v, -1, axis=0)
        return float(0.5 * np.sum(v[:, 0] * w[:, 1] - w[:, 0] * v[:, 1]))

    @property
    def perimeter(self):
        e = np.roll(self.vertices, -1, axis=0) - self.vertices
        return float(np.hypot(e[:, 0], e[:, 1]).sum())

    @property
    def bounds(self):
        return self.vertices.min(axis=0), self.vertices.max(axis=0)


class Rectangle(Polygon):
    """Rectangle with corners ``lower`` and ``upper``, optionally rotated.

    Parameters
    ----------
    lower, upper : (float, float)
        Opposite corners before rotation, ``lower < upper`` on both axes.
    angle : float
        Counter-clockwise rotation about the centre [rad].
    """

    kind = "rectangle"

    def __init__(self, lower, upper, angle: float = 0.0):
        lo = np.asarray(lower, dtype=np.float64).reshape(-1)
        hi = np.asarray(upper, dtype=np.float64).reshape(-1)
        if lo.shape != (2,) or hi.shape != (2,):
            raise ConfigError("lower", f"need two coordinates each, got {lower!r}, {upper!r}")
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(hi > lo)):
            raise ConfigError(
                "upper", f"need finite lower < upper, got {lo.tolist()}, {hi.tolist()}"
            )
        angle = float(angle)
        if not math.isfinite(angle):
            raise ConfigError("angle", f"must be finite, got {angle}")
        c = 0.5 * (lo + hi)
        corners = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]]) - c
        ca, sa = math.cos(angle), math.sin(angle)
        rot = np.array([[ca, -sa], [sa, ca]])
        super().__init__(corners @ rot.T + c, name="rectangle", parameter="lower")
        self.lower, self.upper, self.angle = lo, hi, angle

    def __repr__(self):
        lo, hi = self.lower.tolist(), self.upper.tolist()
        return f"Rectangle(lower={lo}, upper={hi}, angle={self.angle:g})"


# ---- built-in sections: NACA airfoils and flat plates --------------------------------------
#: the x^4 coefficient of the NACA thickness law: the published one leaves a blunt trailing
#: edge of thickness 0.021 t c; the modified one closes it (Abbott & von Doenhoff 1959, 6.4)
NACA_TE_COEFFICIENT = {"blunt": 0.1015, "closed": 0.1036}
_NACA_THICKNESS = (0.2969, -0.1260, -0.3516, 0.2843)


def _aoa_rotation(aoa_deg: float, parameter: str = "aoa") -> float:
    """Counter-clockwise rotation [rad] of an angle of attack [deg], nose-up (clockwise) > 0."""
    aoa = float(aoa_deg)
    if not math.isfinite(aoa):
        raise ConfigError(parameter, f"angle of attack must be finite, got {aoa}")
    return -math.radians(aoa)


def _rotation_matrix(angle: float) -> np.ndarray:
    ca, sa = math.cos(angle), math.sin(angle)
    return np.array([[ca, -sa], [sa, ca]])


def _centre(center, parameter="center") -> np.ndarray:
    c = np.asarray(center, dtype=np.float64).reshape(-1)
    if c.shape != (2,) or not np.all(np.isfinite(c)):
        raise ConfigError(parameter, f"need two finite coordinates, got {center!r}")
    return c


class Naca(Polygon):
    r"""NACA four-digit section ``MPTT`` as a polygon through cosine-spaced points.

    With :math:`x \in [0, 1]` along the chord (leading edge at 0), the
    thickness ratio :math:`t = TT/100`, the maximum camber :math:`m = M/100` at
    :math:`p = P/10` of the chord (Abbott & von Doenhoff 1959, §6.4):

    .. math::
        y_t &= 5t\,\bigl(0.2969\sqrt{x} - 0.1260\,x - 0.3516\,x^2 + 0.2843\,x^3
               - a_4\,x^4\bigr),\\
        y_c &= \frac{m}{p^2}\,(2px - x^2)\ (x < p), \qquad
        y_c = \frac{m}{(1-p)^2}\,\bigl((1 - 2p) + 2px - x^2\bigr)\ (x \ge p),

    and the surfaces :math:`(x \mp y_t\sin\theta,\ y_c \pm y_t\cos\theta)`,
    :math:`\tan\theta = y_c'`, thickness laid off normal to the camber line.
    ``te="closed"`` (default) uses :math:`a_4 = 0.1036`, which closes the
    trailing edge to a sharp wedge (:math:`y_t(1) = 0`); ``te="blunt"`` the
    published :math:`a_4 = 0.1015`, a base of thickness :math:`0.021\,t\,c`
    closed by one straight panel.

    The points are at :math:`x_i = \tfrac12(1 - \cos(\pi i/m))`,
    :math:`i = 0\dots m` on each surface (cosine spacing): the step is
    :math:`O(m^{-2})` at both edges, so the polygon resolves the nose (radius
    of curvature :math:`1.1019\,t^2 c`) with the arc-length step it has on the
    rest of the section. The polygon has :math:`2m` vertices (closed) or
    :math:`2m + 1` (blunt), :math:`m` the largest that keeps their number at
    most ``points``.

    The exact (curve) area is :math:`c^2\int_0^1 2y_t\sec\theta\,dx`, for a
    symmetric section :math:`10\,t\,c^2(0.2969\cdot\tfrac23 - 0.1260/2 - 0.3516/3
    + 0.2843/4 - a_4/5)`, i.e. :math:`0.68088\,t\,c^2` closed and
    :math:`0.68508\,t\,c^2` blunt (:attr:`exact_area`);
    :attr:`area` and :attr:`perimeter` are the polygon's, consistent with its
    signed distance.

    Parameters
    ----------
    digits : str
        Four digits ``MPTT`` (``"0012"``; an integer is zero-padded).
    chord : float
        Chord :math:`c > 0`.
    center : (float, float)
        Position of the quarter-chord point, the pivot of the rotation.
    aoa : float
        Angle of attack [deg], positive nose-up: the section turns
        **clockwise** about the quarter chord (a stream along :math:`+x`
        then meets it at the incidence ``aoa``).
    te : {"closed", "blunt"}
        Trailing edge.
    points : int
        Upper bound of the number of vertices (at least 8).
    """

    kind = "naca"

    def __init__(
        self,
        digits="0012",
        chord: float = 1.0,
        center=(0.0, 0.0),
        aoa: float = 0.0,
        te: str = "closed",
        points: int = 200,
    ):
        text = f"{digits:04d}" if isinstance(digits, int) and not isinstance(digits, bool) else None
        text = str(digits).strip() if text is None else text
        if len(text) != 4 or not text.isdigit():
            raise ConfigError("digits", f"a NACA 4-digit section needs 4 digits, got {digits!r}")
        m, p, t = int(text[0]) / 100.0, int(text[1]) / 10.0, int(text[2:]) / 100.0
        if t <= 0.0:
            raise ConfigError("digits", f"NACA {text}: the thickness TT must be > 0")
        if m > 0.0 and p == 0.0:
            raise ConfigError(
                "digits", f"NACA {text}: a cambered section needs the camber position P > 0"
            )
        chord = float(chord)
        if not (chord > 0.0 and math.isfinite(chord)):
            raise ConfigError("chord", f"must be finite and > 0, got {chord}")
        if te not in NACA_TE_COEFFICIENT:
            raise ConfigError("te", f"got {te!r}; allowed: closed, blunt")
        if isinstance(points, bool) or int(points) != points or not 8 <= int(points) <= 100_000:
            raise ConfigError("points", f"got {points!r}; allowed: an integer in [8, 100000]")
        self.digits, self.m, self.p, self.t = text, m, p, t
        self.chord, self.te, self.a4 = chord, te, NACA_TE_COEFFICIENT[te]
        self.center = _centre(center)
        self.aoa = float(aoa)
        self.angle = _aoa_rotation(aoa)
        self.points = int(points)
        half = self.points // 2 if te == "closed" else (self.points - 1) // 2
        xi = 0.5 * (1.0 - np.cos(np.pi * np.arange(half + 1) / half))
        xu, yu, xl, yl = self.surfaces(xi)
        # counter-clockwise: from the trailing edge along the upper surface to the nose, back
        # along the lower one; a closed edge shares its trailing-edge point, a blunt one
        # closes with the base panel from the lower to the upper trailing-edge point
        upper = np.column_stack([xu, yu])[::-1]
        lower = np.column_stack([xl, yl])[1:-1] if te == "closed" else np.column_stack([xl, yl])[1:]
        local = np.vstack([upper, lower])
        super().__init__(self._place(local), name=f"NACA {text}", parameter="body")

    def _place(self, local):
        # chord coordinates (leading edge at 0, chord 1) to the plane: scale, put the
        # quarter chord on the pivot, turn
        q = (local - (0.25, 0.0)) * self.chord
        return q @ _rotation_matrix(self.angle).T + self.center

    def thickness(self, x):
        r"""Half thickness :math:`y_t(x)` in chords, ``x`` in chords."""
        x = np.asarray(x, dtype=np.float64)
        a, b, c, d = _NACA_THICKNESS
        return 5.0 * self.t * (a * np.sqrt(x) + x * (b + x * (c + x * (d - self.a4 * x))))

    def camber(self, x):
        r"""Camber line :math:`y_c(x)` and its slope :math:`y_c'(x)`, in chords."""
        x = np.asarray(x, dtype=np.float64)
        m, p = self.m, self.p
        if m == 0.0:
            return np.zeros_like(x), np.zeros_like(x)
        front = x < p
        yc = np.where(
            front,
            m / p**2 * (2 * p * x - x**2),
            m / (1 - p) ** 2 * ((1 - 2 * p) + 2 * p * x - x**2),
        )
        dyc = np.where(front, 2 * m / p**2 * (p - x), 2 * m / (1 - p) ** 2 * (p - x))
        return yc, dyc

    def surfaces(self, x):
        """Upper and lower surface points ``(xu, yu, xl, yl)`` at chord stations ``x`` [chords]."""
        yt = self.thickness(x)
        yc, dyc = self.camber(x)
        th = np.arctan(dyc)
        s, c = np.sin(th), np.cos(th)
        return x - yt * s, yc + yt * c, x + yt * s, yc - yt * c

    def with_points(self, points: int) -> Naca:
        """The same section through another number of points."""
        return Naca(self.digits, self.chord, self.center, self.aoa, self.te, points)

    @property
    def leading_edge(self) -> np.ndarray:
        """The nose, :math:`x = 0` of the chord, in the plane."""
        return self._place(np.array([[0.0, 0.0]]))[0]

    @property
    def trailing_edge(self) -> np.ndarray:
        """The end of the chord, :math:`x = 1`, in the plane."""
        return self._place(np.array([[1.0, 0.0]]))[0]

    @property
    def quarter_chord(self) -> np.ndarray:
        """The quarter-chord point (the pivot, :attr:`center`)."""
        return self.center.copy()

    def _quad(self, f) -> float:
        from scipy.integrate import quad

        # x = u^2 takes out the sqrt(x) of the nose; the camber law changes at x = p
        brk = [math.sqrt(self.p)] if 0.0 < self.p < 1.0 and self.m > 0.0 else None
        val, _ = quad(lambda u: f(u * u) * 2.0 * u, 0.0, 1.0, points=brk, epsabs=1e-14,
                      epsrel=1e-13, limit=200)  # fmt: skip
        return float(val)

    @property
    def exact_area(self) -> float:
        r"""Area of the smooth section, :math:`c^2\int_0^1 2y_t\sec\theta\,dx` (quadrature)."""
        if self.m == 0.0:
            a, b, c, d = _NACA_THICKNESS
            return 10.0 * self.t * (a * 2 / 3 + b / 2 + c / 3 + d / 4 - self.a4 / 5) * self.chord**2

        def f(x):
            return 2.0 * float(self.thickness(x)) * math.sqrt(1.0 + float(self.camber(x)[1]) ** 2)

        return self._quad(f) * self.chord**2

    @property
    def exact_perimeter(self) -> float:
        r"""Length of the smooth contour (quadrature; the blunt base included).

        Along the surface :math:`x \mapsto c(x) \pm y_t n(x)` the speed is
        :math:`\sqrt{(\sec\theta \mp y_t\theta')^2 + y_t'^2}`,
        :math:`\theta' = y_c''\cos^2\theta`.
        """
        a, b, c, d = _NACA_THICKNESS

        def f(x):
            if x <= 0.0:
                x = 1e-300
            yt = float(self.thickness(x))
            dyt = 5.0 * self.t * (0.5 * a / math.sqrt(x) + b + x * (2 * c + x * (3 * d
                                  - 4 * self.a4 * x)))  # fmt: skip
            _, dyc = self.camber(x)
            dyc = float(dyc)
            if self.m > 0.0:
                ddyc = -2.0 * self.m / (self.p**2 if x < self.p else (1.0 - self.p) ** 2)
            else:
                ddyc = 0.0
            sec = math.sqrt(1.0 + dyc * dyc)
            dth = ddyc / (1.0 + dyc * dyc)
            return math.hypot(sec - yt * dth, dyt) + math.hypot(sec + yt * dth, dyt)

        base = 2.0 * float(self.thickness(1.0))
        return (self._quad(f) + base) * self.chord

    def __repr__(self):
        return (
            f"Naca({self.digits!r}, chord={self.chord:g}, center={self.center.tolist()}, "
            f"aoa={self.aoa:g} deg, te={self.te}, {len(self.vertices)} vertices)"
        )


class Plate(Rectangle):
    r"""Flat plate with square ends: a rectangle of length :math:`L` and thickness :math:`T`.

    Parameters
    ----------
    length, thickness : float
        :math:`L, T > 0` (along the plate and across it).
    center : (float, float)
        Mid-point of the plate, the pivot of the rotation.
    aoa : float
        Angle of attack [deg], positive nose-up: the plate turns **clockwise**
        about its centre.
    """

    kind = "plate"
    ends = "square"

    def __init__(self, length: float, thickness: float, center=(0.0, 0.0), aoa: float = 0.0):
        length, thickness = _plate_sizes(length, thickness, "square")
        c = _centre(center)
        half = np.array([0.5 * length, 0.5 * thickness])
        super().__init__(c - half, c + half, angle=_aoa_rotation(aoa))
        self.length, self.thickness, self.center, self.aoa = length, thickness, c, float(aoa)

    def __repr__(self):
        return (
            f"Plate(length={self.length:g}, thickness={self.thickness:g}, "
            f"center={self.center.tolist()}, aoa={self.aoa:g} deg, square ends)"
        )


def _plate_sizes(length, thickness, ends):
    length, thickness = float(length), float(thickness)
    for name, v in (("length", length), ("thickness", thickness)):
        if not (v > 0.0 and math.isfinite(v)):
            raise ConfigError(name, f"plate {name} must be finite and > 0, got {v}")
    if ends == "round" and thickness > length:
        raise ConfigError(
            "thickness", f"a round-ended plate needs T <= L, got T = {thickness} > L = {length}"
        )
    return length, thickness


@nb.njit(cache=True, parallel=True)
def _capsule_query(h, r, y, dist, near, normal):
    # y in the plate's frame: the core segment is [-h, h] x {0}, the ends half circles of
    # radius r; the distance to the contour is the distance to the segment minus r
    for p in nb.prange(y.shape[0]):
        qx = min(max(y[p, 0], -h), h)
        ex = y[p, 0] - qx
        ey = y[p, 1]
        e = math.hypot(ex, ey)
        if e > 0.0:
            nx = ex / e
            ny = ey / e
        else:
            # on the core segment every direction across is nearest: pick +y
            nx = 0.0
            ny = 1.0
        dist[p] = e - r
        near[p, 0] = qx + r * nx
        near[p, 1] = r * ny
        normal[p, 0] = nx
        normal[p, 1] = ny


class RoundedPlate(Body):
    r"""Flat plate with round ends (a stadium): length :math:`L` tip to tip, thickness :math:`T`.

    The set of points within :math:`T/2` of the core segment of length
    :math:`L - T` (so :math:`T \le L`), with the exact signed distance
    :math:`d(x) = |x - \Pi(x)| - T/2`, :math:`\Pi` the projection on the
    segment. Area :math:`(L - T)\,T + \pi T^2/4`, perimeter
    :math:`2(L - T) + \pi T`, radius of curvature :math:`T/2` at the ends.

    Parameters
    ----------
    length, thickness : float
        :math:`L \ge T > 0`.
    center : (float, float)
        Mid-point, the pivot of the rotation.
    aoa : float
        Angle of attack [deg], positive nose-up (clockwise about the centre).
    """

    kind = "plate"
    ends = "round"

    def __init__(self, length: float, thickness: float, center=(0.0, 0.0), aoa: float = 0.0):
        self.length, self.thickness = _plate_sizes(length, thickness, "round")
        self.center = _centre(center)
        self.aoa = float(aoa)
        self.angle = _aoa_rotation(aoa)
        self._rot = _rotation_matrix(self.angle)
        self._h = 0.5 * (self.length - self.thickness)
        self._r = 0.5 * self.thickness

    def __repr__(self):
        return (
            f"RoundedPlate(length={self.length:g}, thickness={self.thickness:g}, "
            f"center={self.center.tolist()}, aoa={self.aoa:g} deg)"
        )

    def query(self, x):
        return _query_in_frame(x, self.center, self._rot, _capsule_query, self._h, self._r)

    def discretize(self, ds):
        ds = self._check_ds(ds)
        per = self.perimeter
        # the small margin keeps ds = perimeter / n at n panels despite round-off
        m = max(8, math.ceil(per / ds - 1e-9))
        h, r = self._h, self._r
        s = np.arange(m) * (per / m)
        # counter-clockwise from the upstream tip (-h - r, 0), so that the points are their
        # own mirror image about the plate's axis: lower half of the left end, lower side,
        # right end, upper side, upper half of the left end
        parts = (
            ("arc", (-h, 0.0), math.pi, 0.5 * math.pi * r),
            ("line", (-h, -r), 1.0, 2.0 * h),
            ("arc", (h, 0.0), -0.5 * math.pi, math.pi * r),
            ("line", (h, r), -1.0, 2.0 * h),
            ("arc", (-h, 0.0), 0.5 * math.pi, 0.5 * math.pi * r),
        )
        edge = np.concatenate([[0.0], np.cumsum([p[3] for p in parts])])
        k = np.minimum(np.searchsorted(edge, s, side="right") - 1, len(parts) - 1)
        u = s - edge[k]
        pts = np.empty((m, 2))
        for j, (kind, (cx, cy), a, _) in enumerate(parts):
            sel = k == j
            if kind == "line":
                pts[sel, 0] = cx + a * u[sel]
                pts[sel, 1] = cy
            else:
                th = a + u[sel] / r
                pts[sel, 0] = cx + r * np.cos(th)
                pts[sel, 1] = cy + r * np.sin(th)
        return Contour.from_vertices(pts @ self._rot.T + self.center)

    @property
    def area(self):
        return (self.length - self.thickness) * self.thickness + 0.25 * math.pi * self.thickness**2

    @property
    def perimeter(self):
        return 2.0 * (self.length - self.thickness) + math.pi * self.thickness

    @property
    def bounds(self):
        a = self._rot[:, 0] * self._h
        h = np.abs(a) + self._r
        return self.center - h, self.center + h

    @property
    def min_curvature_radius(self):
        return self._r


def rotated(body: Body, angle: float, about) -> Body:
    r"""``body`` turned rigidly by ``angle`` [rad, counter-clockwise] about the point ``about``.

    The result is a body of the same kind (its own centre and orientation
    turned): a circle's centre moves, an ellipse, rectangle or plate keeps its
    exact description with the angle added, a NACA section its angle of
    attack decreased by ``angle`` (nose-up is clockwise), a polygon its
    vertices turned.
    """
    angle = float(angle)
    if not math.isfinite(angle):
        raise ConfigError("angle", f"must be finite, got {angle}")
    o = _centre(about, "about")
    rot = _rotation_matrix(angle)

    def turn(p):
        return (np.asarray(p, dtype=np.float64) - o) @ rot.T + o

    aoa = -math.degrees(angle)
    if isinstance(body, Circle):
        return Circle(turn(body.center), body.radius)
    if isinstance(body, Ellipse):
        return Ellipse(turn(body.center), body.a, body.b, body.angle + angle)
    if isinstance(body, Naca):
        return Naca(body.digits, body.chord, turn(body.center), body.aoa + aoa, body.te,
                    body.points)  # fmt: skip
    if isinstance(body, RoundedPlate | Plate):
        return type(body)(body.length, body.thickness, turn(body.center), body.aoa + aoa)
    if isinstance(body, Rectangle):
        c = turn(0.5 * (body.lower + body.upper))
        half = 0.5 * (body.upper - body.lower)
        return Rectangle(c - half, c + half, body.angle + angle)
    if isinstance(body, Polygon):
        return Polygon(turn(body.vertices), name=body.name)
    raise ConfigError("body", f"cannot rotate a {type(body).__name__}")


def scaled(body: Body, factor: float) -> Body:
    r"""``body`` scaled by ``factor`` > 0 about the origin (every length and position times it).

    The result is of the same kind, as for :func:`rotated`; a factor of exactly
    1 returns ``body`` itself.
    """
    f = float(factor)
    if not (f > 0.0 and math.isfinite(f)):
        raise ConfigError("factor", f"must be finite and > 0, got {factor}")
    if f == 1.0:
        return body
    if isinstance(body, Circle):
        return Circle(body.center * f, body.radius * f)
    if isinstance(body, Ellipse):
        return Ellipse(body.center * f, body.a * f, body.b * f, body.angle)
    if isinstance(body, Naca):
        return Naca(body.digits, body.chord * f, body.center * f, body.aoa, body.te, body.points)
    if isinstance(body, RoundedPlate | Plate):
        return type(body)(body.length * f, body.thickness * f, body.center * f, body.aoa)
    if isinstance(body, Rectangle):
        return Rectangle(body.lower * f, body.upper * f, body.angle)
    if isinstance(body, Polygon):
        return Polygon(body.vertices * f, name=body.name)
    raise ConfigError("body", f"cannot scale a {type(body).__name__}")


_STRING_FORMS = (
    "circle:X,Y,R | ellipse:X,Y,A,B[,ANGLE] | ellipse:A,B[,OPTIONS] | "
    "naca:MPTT[,OPTIONS] | plate:L,T[,OPTIONS] | rectangle:X0,Y0,X1,Y1[,ANGLE] | "
    "polygon:X1,Y1,X2,Y2,... | csv:PATH"
)

#: the key=value options of the built-in sections' short strings (aoa in degrees, nose-up)
_SHAPE_OPTIONS = {
    "ellipse": {"aoa": float, "x": float, "y": float},
    "naca": {"chord": float, "aoa": float, "x": float, "y": float, "te": str, "points": int},
    "plate": {"aoa": float, "x": float, "y": float, "ends": str},
}


def _options(kind, tokens, parameter):
    """Split ``tokens`` into positional values and the ``key=value`` options of ``kind``."""
    allowed = _SHAPE_OPTIONS[kind]
    pos, opts = [], {}
    for tok in tokens:
        key, eq, val = tok.partition("=")
        if not eq:
            if opts:
                raise ConfigError(parameter, f"{kind}: {tok!r} after the key=value options")
            pos.append(tok)
            continue
        key = key.strip().lower()
        if key not in allowed:
            raise ConfigError(
                parameter, f"{kind}: unknown option {key!r}; allowed: {', '.join(allowed)}"
            )
        try:
            v = allowed[key](val.strip())
        except ValueError:
            raise ConfigError(
                parameter, f"{kind}: {key}={val!r} is not a {allowed[key].__name__}"
            ) from None
        opts[key] = v
    return pos, opts


def _numbers(text, parameter, what):
    try:
        return [float(t) for t in text.replace(" ", "").split(",") if t]
    except ValueError:
        raise ConfigError(parameter, f"{what}: expected numbers, got {text!r}") from None


def _from_string(spec: str, parameter: str, base: Path | None) -> Body:
    kind, sep, rest = spec.partition(":")
    kind = kind.strip().lower()
    if not sep:
        raise ConfigError(parameter, f"got {spec!r}; allowed: {_STRING_FORMS}")
    if kind in ("csv", "file"):
        path = Path(rest.strip())
        if base is not None and not path.is_absolute():
            path = base / path
        return Polygon.from_csv(path, parameter=parameter)
    if kind in ("naca", "plate") or (kind == "ellipse" and "=" in rest):
        return _shape_from_string(kind, rest, parameter)
    v = _numbers(rest, parameter, kind)
    if kind == "ellipse" and len(v) == 2:
        return _shape_from_string(kind, rest, parameter)
    if kind == "circle":
        if len(v) != 3:
            raise ConfigError(parameter, f"circle needs X,Y,R, got {len(v)} numbers")
        return _wrap_errors(lambda: Circle(v[:2], v[2]), parameter)
    if kind == "ellipse":
        if len(v) not in (4, 5):
            raise ConfigError(parameter, f"ellipse needs X,Y,A,B[,ANGLE], got {len(v)} numbers")
        return _wrap_errors(
            lambda: Ellipse(v[:2], v[2], v[3], v[4] if len(v) == 5 else 0.0), parameter
        )
    if kind == "rectangle":
        if len(v) not in (4, 5):
            raise ConfigError(parameter, f"rectangle needs X0,Y0,X1,Y1[,ANGLE], got {len(v)}")
        return _wrap_errors(
            lambda: Rectangle(v[:2], v[2:4], v[4] if len(v) == 5 else 0.0), parameter
        )
    if kind == "polygon":
        if len(v) % 2:
            raise ConfigError(parameter, "polygon needs pairs X,Y")
        return Polygon(np.reshape(v, (-1, 2)), parameter=parameter)
    raise ConfigError(parameter, f"unknown body type {kind!r}; allowed: {_STRING_FORMS}")


def _shape_from_string(kind, rest, parameter) -> Body:
    # ellipse:A,B / naca:MPTT / plate:L,T with key=value options (aoa in degrees, nose-up)
    tokens = [t.strip() for t in rest.split(",") if t.strip()]
    pos, o = _options(kind, tokens, parameter)
    center = (o.get("x", 0.0), o.get("y", 0.0))
    aoa = o.get("aoa", 0.0)
    if kind == "naca":
        if len(pos) != 1:
            raise ConfigError(parameter, f"naca needs one 4-digit code MPTT, got {rest!r}")
        return _wrap_errors(
            lambda: Naca(pos[0], o.get("chord", 1.0), center, aoa, o.get("te", "closed"),
                         o.get("points", 200)),
            parameter,
        )  # fmt: skip
    try:
        v = [float(t) for t in pos]
    except ValueError:
        raise ConfigError(parameter, f"{kind}: expected numbers, got {rest!r}") from None
    if kind == "ellipse":
        if len(v) != 2:
            raise ConfigError(parameter, f"ellipse:A,B[,aoa=..,x=..,y=..] needs A,B, got {rest!r}")
        return _wrap_errors(lambda: Ellipse(center, v[0], v[1], _aoa_rotation(aoa)), parameter)
    if len(v) != 2:
        raise ConfigError(parameter, f"plate needs L,T (length, thickness), got {rest!r}")
    return _wrap_errors(lambda: _plate(v[0], v[1], o.get("ends", "square"), center, aoa), parameter)


def _plate(length, thickness, ends, center, aoa) -> Body:
    if ends == "square":
        return Plate(length, thickness, center, aoa)
    if ends == "round":
        return RoundedPlate(length, thickness, center, aoa)
    raise ConfigError("ends", f"got {ends!r}; allowed: square, round")


def _wrap_errors(make, parameter):
    try:
        return make()
    except ConfigError as exc:
        raise ConfigError(parameter, str(exc)) from None


def _from_table(spec: dict, parameter: str, base: Path | None) -> Body:
    spec = dict(spec)
    kind = str(spec.pop("type", "")).lower()
    allowed = {
        "circle": {"center", "radius"},
        "ellipse": {"center", "a", "b", "angle", "aoa"},
        "naca": {"digits", "chord", "center", "aoa", "te", "points"},
        "plate": {"length", "thickness", "center", "aoa", "ends"},
        "rectangle": {"lower", "upper", "angle"},
        "polygon": {"vertices"},
        "csv": {"path"},
        "file": {"path"},
    }
    if kind not in allowed:
        raise ConfigError(
            parameter,
            f"unknown body type {kind!r}; allowed: circle, ellipse, naca, plate, rectangle, "
            "polygon, csv",
        )
    unknown = set(spec) - allowed[kind]
    if unknown:
        raise ConfigError(
            parameter,
            f"{kind}: unknown key {sorted(unknown)[0]!r}; "
            f"allowed: {', '.join(sorted(allowed[kind]))}",
        )
    try:
        if kind == "circle":
            return _wrap_errors(lambda: Circle(spec["center"], spec["radius"]), parameter)
        if kind == "ellipse":
            if "angle" in spec and "aoa" in spec:
                raise ConfigError(
                    parameter, "ellipse: give angle [rad, ccw] or aoa [deg], not both"
                )
            angle = _aoa_rotation(spec["aoa"]) if "aoa" in spec else spec.get("angle", 0.0)
            return _wrap_errors(
                lambda: Ellipse(spec["center"], spec["a"], spec["b"], angle), parameter
            )
        if kind == "naca":
            return _wrap_errors(
                lambda: Naca(spec["digits"], spec.get("chord", 1.0), spec.get("center", (0, 0)),
                             spec.get("aoa", 0.0), spec.get("te", "closed"),
                             spec.get("points", 200)),
                parameter,
            )  # fmt: skip
        if kind == "plate":
            return _wrap_errors(
                lambda: _plate(spec["length"], spec["thickness"], spec.get("ends", "square"),
                               spec.get("center", (0, 0)), spec.get("aoa", 0.0)),
                parameter,
            )  # fmt: skip
        if kind == "rectangle":
            return _wrap_errors(
                lambda: Rectangle(spec["lower"], spec["upper"], spec.get("angle", 0.0)), parameter
            )
        if kind == "polygon":
            return Polygon(spec["vertices"], parameter=parameter)
        path = Path(str(spec["path"]))
        if base is not None and not path.is_absolute():
            path = base / path
        return Polygon.from_csv(path, parameter=parameter)
    except KeyError as exc:
        raise ConfigError(parameter, f"{kind}: missing key {exc.args[0]!r}") from None
    except (TypeError, ValueError) as exc:
        if isinstance(exc, ConfigError):
            raise
        raise ConfigError(parameter, f"{kind}: {exc}") from None


def geometry_from_config(spec, parameter: str = "body", base=None) -> list[Body]:
    """Bodies described by a configuration value.

    Parameters
    ----------
    spec : str, dict, Body, or a list of them
        A TOML table such as ``{type = "circle", center = [0, 0], radius = 0.5}``
        (types ``circle``, ``ellipse`` with ``center``/``a``/``b`` and ``angle``
        [rad, counter-clockwise] or ``aoa``, ``naca`` with ``digits``/``chord``/
        ``center``/``aoa``/``te``/``points``, ``plate`` with ``length``/
        ``thickness``/``center``/``aoa``/``ends``, ``rectangle`` with
        ``lower``/``upper``/``angle``, ``polygon`` with ``vertices``, ``csv``
        with ``path``), or a string ``circle:X,Y,R``,
        ``ellipse:X,Y,A,B[,ANGLE]``, ``rectangle:X0,Y0,X1,Y1[,ANGLE]``,
        ``polygon:X1,Y1,X2,Y2,...``, ``csv:PATH``, or one of the built-in
        sections with ``key=value`` options after the sizes:
        ``ellipse:A,B`` (semi-axis ``A`` along :math:`x`; options ``aoa``,
        ``x``, ``y``), ``naca:MPTT`` (:class:`Naca`; ``chord``, ``aoa``,
        ``x``, ``y`` of the quarter chord, ``te=closed|blunt``, ``points``),
        ``plate:L,T`` (``ends=square|round``, ``aoa``, ``x``, ``y``).
        ``aoa`` is an angle of attack in degrees, positive nose-up (a
        clockwise turn about the section's pivot: the quarter chord of a NACA
        section, the centre otherwise), unlike ``ANGLE``/``angle`` (radians,
        counter-clockwise). Several bodies: a list, or strings joined by ``;``.
    parameter : str
        Name reported in errors.
    base : path, optional
        Directory that relative CSV paths are taken from.

    Returns
    -------
    list of Body
    """
    base = None if base is None else Path(base)
    if spec is None:
        return []
    if isinstance(spec, Body):
        return [spec]
    if isinstance(spec, str):
        parts = [s.strip() for s in spec.split(";") if s.strip()]
        return [_from_string(s, parameter, base) for s in parts]
    if isinstance(spec, dict):
        return [_from_table(spec, parameter, base)]
    if isinstance(spec, list | tuple):
        out: list[Body] = []
        for item in spec:
            out.extend(geometry_from_config(item, parameter, base))
        return out
    raise ConfigError(parameter, f"got {spec!r}; allowed: a table, a string ({_STRING_FORMS})")
