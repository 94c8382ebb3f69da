r"""Body contour panels and the boundary integral equation (3-15) for the wall velocity.

Geometry
--------
A body is a closed polygon of :math:`N` straight panels whose vertices run
counter-clockwise. Panel :math:`k` goes from vertex :math:`a_k` to
:math:`a_{k+1}`, has length :math:`\Delta s_k`, unit tangent :math:`t_k`
(counter-clockwise) and outward unit normal :math:`n_k = (t_{k,y}, -t_{k,x})`,
so that :math:`t = \hat z \times n`; :math:`m_k` is the panel midpoint. In
local coordinates of panel :math:`k` a point :math:`x` has
:math:`\xi = (x - a_k)\cdot t_k`, :math:`\eta = (x - a_k)\cdot n_k`.

Sign convention (read this before using (3-15), (3-16))
-------------------------------------------------------
Vorticity is :math:`\omega = \partial_1 u_2 - \partial_2 u_1` and the kernel is
:math:`K(x) = (-x_2, x_1)/(2\pi|x|^2)` (2-29): positive circulation turns
counter-clockwise. Every tangential quantity here is taken along the
counter-clockwise tangent :math:`t` of the *body*. The paper's :math:`\tau` in
(3-15), (3-16) is the tangent of :math:`\partial\Omega` with the *fluid* on its
left, i.e. clockwise around the body, :math:`\tau = -t`; with that
orientation (3-16) gives the circulation density released into the fluid
with the correct sign, and in our orientation it reads
:math:`\gamma = u\cdot t - u_b\cdot t` (see :mod:`sphvortex.vortex.sheet`).

The integral representation and the discrete BIE
-------------------------------------------------
The fluid velocity is extended into the body by the rigid motion
:math:`u_b(x) = U_b + \Omega\,\hat z\times(x - x_c)`. The extended field is
divergence-free on the whole plane, its vorticity is the fluid vorticity, the
uniform vorticity :math:`2\Omega` inside the body, and a vortex sheet on the
wall of density :math:`g = (u_{\text{out}} - u_b)\cdot t` (the tangential jump),
so that (3-14) becomes

.. math::
    u(x) = u_\infty + \oint_{\partial\Omega} g(s)\, K(x - x(s))\, ds
         + 2\Omega \int_{B} K(x - y)\, dA_y
         + \sum_j \Gamma_j K_\varepsilon(x - x_j). \quad (3\text{-}14)

For a body at rest :math:`g` is the wall slip velocity, the :math:`u_\tau` of
(3-14). Its value follows from requiring that the interior limit of the
tangential velocity be the body's, a Fredholm equation of the second kind:
with the Plemelj jump :math:`\mp g/2` of the sheet,

.. math::
    -\frac{g(x_i)}{2} + \mathrm{PV}\!\oint g\, t_i\cdot K(x_i - x)\, ds
    = \bigl(u_b - u_\infty - u_\omega - u_{2\Omega}\bigr)(x_i)\cdot t_i,
    \quad (3\text{-}15)

where :math:`u_\omega` is the velocity induced by the vortices and
:math:`u_{2\Omega}` that of the interior vorticity. For a body at rest this is
the paper's (3-15), :math:`g_i/2 = u_{\infty\tau} + \sum_k g_k
\int_k \partial G/\partial n\, dl + \tau_i\cdot\sum_j \Gamma_j K`, because
:math:`t_i\cdot K(x_i - x)` is, up to the orientation convention of
:math:`\tau`, the normal derivative :math:`\partial G/\partial n` of the
Green's function.

Discretisation: :math:`g` is constant on each panel (piecewise-constant
vortex-sheet panels) and (3-15) is imposed in the mean over each panel, i.e.
integrated along panel :math:`i` (a Galerkin condition with piecewise-constant
test functions): the interior disturbance potential then takes the same value
at every vertex. With the exact panel integrals,

.. math::
    \sum_k B_{ik}\, g_k = \int_{\text{panel } i}
        \bigl(u_b - u_\infty - u_\omega - u_{2\Omega}\bigr)\cdot t_i\, d\sigma,
    \qquad
    B_{ik} = -\frac{1}{2\pi}\int_{\text{panel }k}\theta_i(y)\, ds_y,\quad
    B_{ii} = -\frac{\Delta s_i}{2},

where :math:`\theta_i(y)` is the angle panel :math:`i` subtends at :math:`y`
(the integral of :math:`t_i\cdot K` along panel :math:`i`), itself integrated in
closed form; the right-hand side is exact for the stream and the rigid motion
and uses the midpoint rule (or Gauss points) for the vortices. Pointwise
collocation at the midpoints is only first order on a polygon (measured: error
:math:`\approx 2.7\,U/N` on the circle, independent of the solver), because the
exact flow past an inscribed polygon differs from the smooth body's by
:math:`O(\Delta s)` at the panel midpoints (the corner singularities); the panel
means differ by :math:`O(\Delta s^2)` only.

A constant sheet :math:`g_k` on panel :math:`k` induces, at any point :math:`x`,

.. math::
    V_k(x) = \frac{g_k}{2\pi}\left[\theta_k(x)\, t_k
             + \tfrac12\ln\frac{|x - a_{k+1}|^2}{|x - a_k|^2}\; n_k\right],
    \qquad \theta_k = \operatorname{atan2}\!\bigl(\eta\,\Delta s_k,\
             \xi(\xi - \Delta s_k) + \eta^2\bigr),

the velocity of (3-14) used off the wall (:meth:`Panels.sheet_velocity`).

Kelvin's condition
------------------
On a closed contour the operator has a one-dimensional null space (the sheet
whose interior field vanishes: the circulatory flow), and its range is
:math:`\{b : \oint b\, ds = 0\}`. The system is closed by Kelvin's theorem for
the whole plane: the circulation at infinity :math:`\Gamma_\infty` (0 for a
start from rest) is the sum of the sheet, the interior vorticity and the
vortices,

.. math::
    \sum_k g_k\,\Delta s_k = \Gamma_\infty - \sum_j \Gamma_j - 2A\Omega,

added as one extra row, with one extra unknown :math:`\lambda` in every row
that absorbs the discrete incompatibility of the right-hand side (zero to
round-off for exact panel means, since the columns of :math:`B` sum to zero;
:math:`O(\Delta s^2)` with the midpoint rule for the vortices; reported as
``WallSolution.lam``). Equivalently the
body circulation :math:`\oint u\cdot t\, ds = \sum_k g_k\Delta s_k + 2A\Omega`
equals :math:`\Gamma_\infty - \sum_j\Gamma_j` (minus the total circulation
released, for :math:`\Gamma_\infty = 0`).

Accuracy
--------
The panel-mean wall velocity converges at second order in the panel length
(``tests/test_panels.py``): observed order 2.00 for the circle in a stream
(error 1.0e-4 U at 256 panels), 2.0 for the 2:1 ellipse at 0.3 rad incidence
(3.0e-4 U at 256), 2.0 for a point vortex near the circle against the image
solution; the velocity (3-14) off the wall and inside the body (the rigid
motion) converge at second order too. The dense system costs
:math:`O(N^2)` to build and :math:`O(N^3)` to factorise once (0.4 s each for
1200 panels on 2 cores); each solve is :math:`O(N^2)`. The sheet's velocity
at :math:`m` points costs :math:`O(mN)` exactly, or :math:`O(m\log N)` with
the treecode of :meth:`Panels.sheet_velocity` (``tol`` > 0): 0.03 s (a wake of
1.8e5 vortices) to 0.14 s (2e5 points spread around the body) instead of 5.5 s
with 300 panels, error below 0.1 ``tol``
(measured) relative to :math:`\frac{1}{2\pi}\sum_k|g_k|\int_k ds/|x - y|`.

The influence matrix depends only on the shape, so it is factorised once;
:meth:`Panels.moved` returns the rigidly displaced body sharing the
factorisation.

Several bodies
--------------
:class:`BodySet` holds :math:`B` closed contours (disjoint, none inside
another) and solves (3-15) for all their sheets together: panel :math:`i` of
body :math:`a` sees the sheets of every body, so the matrix is the full
:math:`B_{ik}` over all panels, computed with the same closed-form panel
integrals (the reciprocity formula holds for any two panels). Each closed
contour adds one null vector (the circulatory flow around that body, its
field inside the other bodies cancelled by their zero-circulation sheets), so
the system is closed by one Kelvin condition per body,

.. math::
    \sum_{k\in b} g_k\,\Delta s_k = -C_b, \qquad b = 1\dots B,

with one extra unknown :math:`\lambda_b` in the rows of body :math:`b`
(:meth:`BodySet.solve`). The columns of :math:`B` still sum to zero over the
panels of each body (the angle a closed contour subtends at a point outside it
is 0), so every :math:`\lambda_b` is a pure discretisation residual, as for
one body.

Layout
------
This module holds the bodies and the BIE (:class:`Panels`, :class:`BodySet`,
:class:`WallSolution`); the closed-form panel integrals and exact sums are in
:mod:`~sphvortex.vortex.panel_integrals`, the treecode in
:mod:`~sphvortex.vortex.panel_tree`, and the contour checks, resampling and
geometry queries in :mod:`~sphvortex.vortex.panel_geometry`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ..core.exact_sum import fsum
from ..errors import ConfigError, check_int, check_positive
from .panel_geometry import (
    _first_crossing,
    _nearest,
    _points_array,
    _points_array_any,
    _target_cost,
    _vector,
    resample_polygon,
)
from .panel_integrals import NO_SHEET, ROTATION, SHEET, _exact_velocity, _influence
from .panel_tree import panel_tree, tree_velocity

__all__ = ["BodySet", "Panels", "WallSolution"]


# ---- results ---------------------------------------------------------------------
@dataclass(frozen=True)
class WallSolution:
    r"""Solution of the BIE (3-15) on one body.

    Attributes
    ----------
    g : ndarray, shape (N,)
        Bound sheet density :math:`g_k = (u_{\text{out}} - u_b)\cdot t_k` on
        each panel (counter-clockwise :math:`t`; the panel mean).
    u_wall_t : ndarray, shape (N,)
        Fluid tangential velocity at the wall (outer limit, panel mean),
        :math:`u\cdot t = g + u_b\cdot t`.
    u_inf_t : ndarray, shape (N,)
        :math:`u_\infty\cdot t`.
    u_body_t : ndarray, shape (N,)
        Tangential body velocity :math:`u_b\cdot t` at the midpoints.
    omega : float
        Body rotation rate :math:`\Omega` (its interior vorticity is :math:`2\Omega`).
    lam : float
        The extra unknown of the bordered system (discrete incompatibility of
        the right-hand side, :math:`O(\Delta s^2)`).
    """

    g: np.ndarray
    u_wall_t: np.ndarray
    u_inf_t: np.ndarray
    u_body_t: np.ndarray
    omega: float
    lam: float

    @property
    def u_tau(self) -> np.ndarray:
        r"""The paper's perturbation tangent velocity :math:`u_\tau = (u - u_\infty)\cdot t`."""
        return self.u_wall_t - self.u_inf_t


# ---- the panel body --------------------------------------------------------------
class Panels:
    r"""Straight vortex-sheet panels on a closed counter-clockwise contour.

    Parameters
    ----------
    points : array_like, shape (N, 2)
        Contour vertices, in order; panel :math:`k` joins vertex :math:`k` to
        vertex :math:`k+1` (cyclically). A repeated closing point is dropped and a
        clockwise contour is reversed. The contour must be simple.
    center : array_like, shape (2,), optional
        Centre of rotation :math:`x_c` of the rigid motion; default the centroid.

    Attributes
    ----------
    n : int
        Number of panels.
    start, end, midpoint : ndarray, shape (N, 2)
        Panel end points :math:`a_k, a_{k+1}` and collocation points :math:`m_k`.
    length : ndarray, shape (N,)
        :math:`\Delta s_k`.
    tangent, normal : ndarray, shape (N, 2)
        Counter-clockwise unit tangent :math:`t_k` and outward normal :math:`n_k`.
    area, perimeter : float
        Polygon area :math:`A` (shoelace) and :math:`\sum_k \Delta s_k`.
    centroid, center : ndarray, shape (2,)
        Area centroid and rotation centre.
    turning : ndarray, shape (N,)
        Turning angle at vertex :math:`k` (from panel :math:`k-1` to panel
        :math:`k`), positive at convex corners; they sum to :math:`2\pi`.
    """

    def __init__(self, points, *, center=None):
        p = _points_array("points", points)
        area2 = float(np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]))
        if area2 < 0.0:
            p = np.ascontiguousarray(p[::-1])
            area2 = -area2
        if area2 == 0.0:
            raise ConfigError("points", "the contour encloses no area")
        q = np.roll(p, -1, axis=0)
        d = q - p
        L = np.hypot(d[:, 0], d[:, 1])
        if np.any(L <= 1e-14 * L.max()):
            raise ConfigError("points", "two consecutive contour points coincide")
        i, j = _first_crossing(p)
        if i >= 0:
            raise ConfigError("points", f"the contour crosses itself (panels {i} and {j})")
        self.start = p
        self.end = np.ascontiguousarray(q)
        self.length = L
        self.tangent = np.ascontiguousarray(d / L[:, None])
        self.normal = np.ascontiguousarray(
            np.column_stack([self.tangent[:, 1], -self.tangent[:, 0]])
        )
        self.midpoint = np.ascontiguousarray(0.5 * (p + q))
        self.n = len(p)
        self.perimeter = float(L.sum())
        self.area = 0.5 * area2
        cross = p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]
        self.centroid = np.array(
            [np.sum((p[:, 0] + q[:, 0]) * cross), np.sum((p[:, 1] + q[:, 1]) * cross)]
        ) / (3.0 * area2)
        self.center = self.centroid.copy() if center is None else _vector("center", center)
        tp = np.roll(self.tangent, 1, axis=0)
        self.turning = np.arctan2(
            tp[:, 0] * self.tangent[:, 1] - tp[:, 1] * self.tangent[:, 0],
            np.sum(tp * self.tangent, axis=1),
        )
        self._lu = None
        self._tree = None

    # ---- constructors --------------------------------------------------------
    @classmethod
    def circle(cls, radius: float, n: int, center=(0.0, 0.0), phase: float = 0.0) -> Panels:
        r"""Regular ``n``-gon inscribed in a circle.

        Vertices at :math:`\theta_k = 2\pi k/n + \text{phase}`.
        """
        radius = check_positive("radius", radius)
        n = check_int("n", n, 3, 10**6)
        c = _vector("center", center)
        th = 2.0 * np.pi * np.arange(n) / n + float(phase)
        return cls(c + radius * np.column_stack([np.cos(th), np.sin(th)]), center=c)

    @classmethod
    def ellipse(cls, a: float, b: float, n: int, center=(0.0, 0.0), angle: float = 0.0) -> Panels:
        r"""Polygon inscribed in the ellipse :math:`x = a\cos\vartheta,\ y = b\sin\vartheta`.

        Vertices at equal steps of the parameter :math:`\vartheta` (denser near
        the ends of the major axis, where the curvature is largest), then
        rotated by ``angle`` about ``center``.
        """
        a = check_positive("a", a)
        b = check_positive("b", b)
        n = check_int("n", n, 3, 10**6)
        c = _vector("center", center)
        th = 2.0 * np.pi * np.arange(n) / n
        ca, sa = math.cos(angle), math.sin(angle)
        x, y = a * np.cos(th), b * np.sin(th)
        return cls(c + np.column_stack([ca * x - sa * y, sa * x + ca * y]), center=c)

    @classmethod
    def polygon(cls, vertices, n: int | None = None, center=None) -> Panels:
        """Panels on a closed polyline, resampled to ``n`` panels (see :func:`resample_polygon`)."""
        pts = _points_array("vertices", vertices)
        if n is not None:
            pts = resample_polygon(pts, n)
        return cls(pts, center=center)

    @classmethod
    def from_body(cls, body, n: int) -> Panels:
        """``n`` panels on any body description.

        Accepted, in this order:

        - a :class:`Panels` (re-paneled on its vertices);
        - a circle (an object with ``radius`` and ``center``, such as
          :class:`sphvortex.core.geometry.Circle`): the inscribed regular ``n``-gon;
        - a polygon (an object with ``vertices``, such as
          :class:`~sphvortex.core.geometry.Polygon`, ``Rectangle`` or a CSV contour):
          :func:`resample_polygon`, which keeps the corners;
        - an object with ``discretize(ds)`` returning contour vertices (or an
          object holding them as ``vertices``), called with ``ds = perimeter/n``;
        - an object with ``contour(n)`` or ``contour_points(n)``;
        - an ``(m, 2)`` array of contour points.

        The contour is resampled to exactly ``n`` panels when needed. The
        body's ``center`` attribute, if any, is the centre of rotation.
        """
        n = check_int("n", n, 3, 10**6)
        if isinstance(body, Panels):
            return cls.polygon(body.start, n, center=body.center)
        if isinstance(body, np.ndarray | list | tuple):
            pts = _points_array("body", body)
            return cls(pts if len(pts) == n else resample_polygon(pts, n))
        c = getattr(body, "center", None)
        c = None if c is None or callable(c) else c
        radius = getattr(body, "radius", None)
        if radius is not None and c is not None and not callable(radius):
            return cls.circle(float(radius), n, center=c)
        pts = getattr(body, "vertices", None)
        if pts is None:
            disc = getattr(body, "discretize", None) or getattr(body, "discretise", None)
            per = getattr(body, "perimeter", None)
            per = per() if callable(per) else per
            if callable(disc) and per is not None:
                got = disc(float(per) / n)
                pts = getattr(got, "vertices", got)
            else:
                for meth in ("contour", "contour_points"):
                    f = getattr(body, meth, None)
                    if callable(f):
                        pts = f(n)
                        break
        if pts is None:
            raise ConfigError(
                "body",
                f"{type(body).__name__} gives no contour; allowed: an (m, 2) array, a Circle, "
                "a Polygon, or an object with discretize(ds) / contour(n)",
            )
        pts = _points_array("body", pts)
        return cls(pts if len(pts) == n else resample_polygon(pts, n), center=c)

    def moved(self, shift=(0.0, 0.0), angle: float = 0.0) -> Panels:
        r"""The body rigidly rotated by ``angle`` about :attr:`center`, then shifted by ``shift``.

        The influence matrix is invariant under rigid motions, so its
        factorisation is shared with ``self``.
        """
        s = _vector("shift", shift)
        ca, sa = math.cos(angle), math.sin(angle)
        rot = np.array([[ca, -sa], [sa, ca]])
        pts = (self.start - self.center) @ rot.T + self.center + s
        out = Panels(pts, center=self.center + s)
        out._lu = self._lu
        return out

    # ---- the BIE ----------------------------------------------------------------
    def influence_matrix(self) -> np.ndarray:
        r"""Matrix :math:`B_{ik}` of the discrete (3-15).

        :math:`B_{ik} = \int_{\text{panel }i} t_i\cdot V_k\, d\sigma` is the
        interior-limit tangential velocity of a unit sheet on panel :math:`k`
        integrated along panel :math:`i`; by reciprocity of the double integral

        .. math::
            B_{ik} = -\frac{1}{2\pi}\int_{\text{panel }k} \theta_i(y)\, ds_y,
            \qquad B_{ii} = -\frac{\Delta s_i}{2},

        with :math:`\theta_i(y)` the angle panel :math:`i` subtends at
        :math:`y`, integrated in closed form.
        """
        B = np.empty((self.n, self.n))
        _influence(self.start, self.end, self.tangent, self.length, B)
        return B

    def _factor(self):
        if self._lu is None:
            n = self.n
            M = np.zeros((n + 1, n + 1))
            M[:n, :n] = self.influence_matrix()
            # lambda enters every row as a uniform tangential velocity, i.e. times ds_i
            M[:n, n] = self.length
            M[n, :n] = self.length
            self._lu = scipy.linalg.lu_factor(M, check_finite=False)
        return self._lu

    def quadrature(self, q: int = 3):
        r"""Gauss–Legendre points and weights on every panel.

        Returns
        -------
        x : ndarray, shape (N, q, 2)
            Points :math:`a_k + \sigma_j t_k`.
        w : ndarray, shape (N, q)
            Weights, summing to :math:`\Delta s_k` on each panel.
        """
        q = check_int("q", q, 1, 64)
        z, wz = np.polynomial.legendre.leggauss(q)
        sig = 0.5 * (z + 1.0)
        x = (
            self.start[:, None, :]
            + (sig[None, :, None] * self.length[:, None, None]) * (self.tangent[:, None, :])
        )
        return np.ascontiguousarray(x), np.outer(self.length, 0.5 * wz)

    def body_velocity(self, x, u_body=(0.0, 0.0), omega: float = 0.0) -> np.ndarray:
        r"""Rigid-body velocity :math:`u_b(x) = U_b + \Omega\,\hat z\times(x - x_c)` at ``x``."""
        x = _points_array_any("x", x)
        ub = _vector("u_body", u_body)
        om = float(omega)
        r = x - self.center
        return ub + om * np.column_stack([-r[:, 1], r[:, 0]])

    def solve(
        self,
        u_inf=(0.0, 0.0),
        u_vortex=None,
        *,
        circulation: float = 0.0,
        u_body=(0.0, 0.0),
        omega: float = 0.0,
        gamma_inf: float = 0.0,
    ) -> WallSolution:
        r"""Solve (3-15) with Kelvin's condition for the bound sheet :math:`g`.

        Parameters
        ----------
        u_inf : array_like, shape (2,)
            Free stream :math:`u_\infty`.
        u_vortex : array_like, shape (N, 2) or (N, q, 2), optional
            Velocity induced by all vortices, e.g. from the fast sum (3-19):
            at the panel midpoints (:attr:`midpoint`; the panel mean by the
            midpoint rule) or at the ``q`` Gauss points of :meth:`quadrature`
            (for vortices closer to the wall than a panel length). Default none.
        circulation : float
            Total circulation of the vortices in the fluid,
            :math:`\sum_j\Gamma_j` (everything released so far, including
            circulation removed by population control, so that Kelvin's
            theorem keeps holding).
        u_body : array_like, shape (2,)
            Translation velocity :math:`U_b` of the body.
        omega : float
            Rotation rate :math:`\Omega` of the body about :attr:`center`.
        gamma_inf : float
            Circulation at infinity :math:`\Gamma_\infty` (0 for a start from rest).

        Returns
        -------
        WallSolution
            With :math:`\sum_k g_k\Delta s_k = \Gamma_\infty - \sum_j\Gamma_j - 2A\Omega`
            to round-off.
        """
        uinf = _vector("u_inf", u_inf)
        for name, v in (("circulation", circulation), ("omega", omega), ("gamma_inf", gamma_inf)):
            try:
                ok = np.isfinite(float(v))
            except (TypeError, ValueError):
                ok = False
            if not ok:
                raise ConfigError(name, f"got {v!r}; allowed: a finite number")
        om = float(omega)
        t = self.tangent
        L = self.length
        # u_b is linear along a panel: its panel mean is the midpoint value
        ub_t = np.sum(self.body_velocity(self.midpoint, u_body, om) * t, axis=1)
        uinf_t = t @ uinf
        rhs = L * (ub_t - uinf_t)
        if u_vortex is not None:
            rhs -= _vortex_tangential_flux(self, u_vortex)
        if om != 0.0:
            # the patch velocity has log-type corners at the vertices: Gauss points, not midpoints
            xq, w = self.quadrature(4)
            ur = self.rotation_velocity(om, xq.reshape(-1, 2)).reshape(self.n, 4, 2)
            rhs -= np.sum(w * np.einsum("kqd,kd->kq", ur, t), axis=1)
        b = np.append(rhs, float(gamma_inf) - float(circulation) - 2.0 * self.area * om)
        sol = scipy.linalg.lu_solve(self._factor(), b, check_finite=False)
        g = sol[:-1]
        return WallSolution(
            g=g, u_wall_t=g + ub_t, u_inf_t=uinf_t, u_body_t=ub_t, omega=om, lam=float(sol[-1])
        )

    # ---- velocities (3-14) -----------------------------------------------------------
    def sheet_velocity(self, g, x, tol: float = 0.0) -> np.ndarray:
        r"""Velocity at ``x`` of the piecewise-constant sheet ``g``.

        .. math::
            u(x) = \sum_k \frac{g_k}{2\pi}\left[\theta_k(x)\,t_k
                 + \tfrac12\ln\frac{|x - a_{k+1}|^2}{|x - a_k|^2}\,n_k\right]

        Points exactly on a panel get the principal value (the mean of both sides).

        Parameters
        ----------
        g : array_like, shape (N,)
            Sheet density per panel.
        x : array_like, shape (m, 2)
            Targets.
        tol : float
            0 (default): the exact sum over all panels, :math:`O(mN)`. In
            (0, 0.1]: a treecode, :math:`O(m\log N)`: panel groups (contiguous
            panels, halved down to 8) whose vertices lie within :math:`R` of their
            centre :math:`c` act on targets with :math:`R/|x - c| \le 1/2` by the
            multipole series of the sheet's Cauchy integral, with exact moments and
            enough terms that the error is at most ``tol`` times
            :math:`\frac{1}{2\pi}\sum_k |g_k|\int_k ds/|x - y|`; nearer groups are
            summed exactly.
        """
        g = np.ascontiguousarray(g, dtype=np.float64)
        if g.shape != (self.n,):
            raise ConfigError("g", f"got shape {g.shape}; allowed: ({self.n},)")
        x = _points_array_any("x", x)
        tol = _tolerance(tol)
        out = np.empty((len(x), 2))
        if not len(x):
            return out
        if tol == 0.0:
            _exact_velocity(SHEET, self.start, self.tangent, self.length, g, 0.0, x, out)
        else:
            tree_velocity(SHEET, self, self._panel_tree(), g, x, tol, out)
        return out

    def rotation_velocity(self, omega: float, x, tol: float = 0.0) -> np.ndarray:
        r"""Velocity at ``x`` of the uniform vorticity :math:`2\Omega` filling the body.

        By Green's theorem, with :math:`G = -\ln|x|/(2\pi)`,

        .. math::
            u(x) = 2\Omega\int_B K(x - y)\,dA_y
                 = 2\Omega \sum_k t_k \int_{\text{panel }k} G(x - y)\, ds_y,

        each panel integral in closed form. Continuous across the wall.

        ``tol`` > 0 selects the treecode of :meth:`sheet_velocity` for the
        panel line sources (series of :math:`\ln|x - y|` about each group
        centre); its error is at most about :math:`\mathrm{tol}\,|\Omega|\,
        \sum_k\Delta s_k/\pi`.
        """
        x = _points_array_any("x", x)
        tol = _tolerance(tol)
        out = np.empty((len(x), 2))
        if not len(x):
            return out
        om2 = 2.0 * float(omega)
        if tol == 0.0:
            _exact_velocity(ROTATION, self.start, self.tangent, self.length, NO_SHEET, om2, x, out)
        else:
            tree_velocity(ROTATION, self, self._panel_tree(), om2, x, tol, out)
        return out

    def induced_velocity(self, x, wall: WallSolution, tol: float = 0.0) -> np.ndarray:
        r"""Body part of (3-14) at ``x``: the bound sheet plus the interior vorticity.

        The full velocity is ``u_inf + induced_velocity(x, wall) + u_vortices(x)``;
        inside the body it is the rigid motion :math:`u_b`. ``tol`` as for
        :meth:`sheet_velocity` (0: exact panel sums).
        """
        u = self.sheet_velocity(wall.g, x, tol)
        if wall.omega != 0.0:
            u += self.rotation_velocity(wall.omega, x, tol)
        return u

    def _panel_tree(self) -> dict[str, np.ndarray]:
        """The treecode's nodes (:func:`sphvortex.vortex.panel_tree.panel_tree`), built once."""
        if self._tree is None:
            self._tree = panel_tree(self.start, self.end, self.tangent)
        return self._tree

    # ---- geometry queries -----------------------------------------------------------
    def nearest(self, x):
        r"""Nearest panel, signed distance to the wall (negative inside) and mirror image.

        Returns
        -------
        k : ndarray of int, shape (m,)
        d : ndarray, shape (m,)
        image : ndarray, shape (m, 2)
            Reflection of ``x`` across the nearest panel's line (through the
            nearest vertex when that is the closest point): the flat-wall image.
        """
        x = _points_array_any("x", x)
        k = np.empty(len(x), dtype=np.int64)
        d = np.empty(len(x))
        im = np.empty((len(x), 2))
        if len(x):
            _nearest(self.start, self.tangent, self.length, x, k, d, im)
        return k, d, im

    @property
    def radius(self) -> float:
        """Largest distance of a vertex from :attr:`center` (bounding circle radius)."""
        return float(np.max(np.hypot(*(self.start - self.center).T)))

    def target_cost(self, x) -> np.ndarray:
        r"""Relative cost of :meth:`sheet_velocity` (treecode) at each point of ``x``.

        For splitting targets between ranks by work: a point next to the wall
        opens many panel groups, one beyond the bounding circle's diameter few.
        Model :math:`1 + 23\max(0, 1 - s/R)^2`, :math:`s` the distance outside
        the bounding circle of radius :math:`R`, fitted to the measured cost on
        a 300-panel circle (24 times more at the wall than far away; within 15 %
        for :math:`s \le R`). It only balances work: results do not depend on it.
        """
        x = _points_array_any("x", x)
        out = np.empty(len(x))
        # a compiled loop: as numpy expressions this took 1 % of a 2-rank step
        _target_cost(x, float(self.center[0]), float(self.center[1]), self.radius, out)
        return out


# ---- several bodies ----------------------------------------------------------------
class BodySet:
    r"""Several rigid bodies, each a closed :class:`Panels` contour, in one BIE (3-15).

    The panels of all bodies are numbered body after body
    (:attr:`offset`); the concatenated arrays (:attr:`start`, :attr:`end`,
    :attr:`midpoint`, :attr:`length`, :attr:`tangent`, :attr:`normal`) have the
    meaning of :class:`Panels`' over all :attr:`n` panels, so a bound sheet
    ``g`` of the set is one array of length :attr:`n`.

    The coupled system of (3-15) with one Kelvin row per body is

    .. math::
        \sum_{k} B_{ik}\,g_k + \lambda_{b(i)}\,\Delta s_i = r_i, \qquad
        \sum_{k\in b} g_k\,\Delta s_k = -C_b \quad (b = 1\dots B),

    :math:`B_{ik}` over all pairs of panels (the sheet of body :math:`a` acts on
    the panels of body :math:`b`), :math:`r_i` the right-hand side of
    :meth:`Panels.solve` and :math:`C_b` the circulation passed for body
    :math:`b`. The matrix depends on the shapes and their placement only and is
    factorised once.

    Parameters
    ----------
    bodies : sequence of Panels
        At least one body. The contours must be disjoint and none may lie
        inside another.
    names : sequence of str, optional
        One name per body (default ``body0``, ``body1``, ...), used as the
        prefix of its load columns.

    Attributes
    ----------
    bodies : list of Panels
    count : int
        Number of bodies :math:`B`.
    offset : ndarray of int64, shape (B + 1,)
        First panel of each body.
    area : float
        Total area of the bodies.
    """

    def __init__(self, bodies, names=None):
        if isinstance(bodies, Panels):
            bodies = [bodies]
        try:
            bodies = list(bodies)
        except TypeError:
            raise ConfigError("panels", "allowed: a Panels or a sequence of Panels") from None
        if not bodies:
            raise ConfigError("panels", "got no body; allowed: at least one Panels")
        for b, P in enumerate(bodies):
            if not isinstance(P, Panels):
                raise ConfigError("panels", f"body {b} is a {type(P).__name__}; allowed: a Panels")
        if names is None:
            names = [f"body{b}" for b in range(len(bodies))]
        names = [str(v) for v in names]
        if len(names) != len(bodies) or len(set(names)) != len(names):
            raise ConfigError(
                "names", f"got {names!r}; allowed: {len(bodies)} distinct names, one per body"
            )
        self.bodies = bodies
        self.names = names
        self.count = len(bodies)
        for a in range(self.count):
            for b in range(a + 1, self.count):
                g = self.gap(a, b)
                if g <= 0.0:
                    raise ConfigError(
                        "panels",
                        f"bodies {a} and {b} overlap or one lies inside the other; allowed: "
                        "disjoint contours",
                    )
        self.offset = np.concatenate([[0], np.cumsum([P.n for P in bodies])]).astype(np.int64)
        self.n = int(self.offset[-1])
        cat = lambda k: np.ascontiguousarray(  # noqa: E731
            np.concatenate([getattr(P, k) for P in bodies])
        )
        self.start, self.end, self.midpoint = cat("start"), cat("end"), cat("midpoint")
        self.length, self.tangent, self.normal = cat("length"), cat("tangent"), cat("normal")
        self.body = np.repeat(np.arange(self.count), [P.n for P in bodies]).astype(np.int64)
        self.perimeter = float(sum(P.perimeter for P in bodies))
        self.area = float(sum(P.area for P in bodies))
        self._lu = None

    def slices(self) -> list[slice]:
        """The panel range of every body in the concatenated arrays."""
        return [slice(int(self.offset[b]), int(self.offset[b + 1])) for b in range(self.count)]

    def split(self, a) -> list[np.ndarray]:
        """Per-body views of a per-panel array ``a`` (first axis of length :attr:`n`)."""
        return [a[s] for s in self.slices()]

    def gap(self, a: int, b: int) -> float:
        """Smallest distance between the contours of bodies ``a`` and ``b`` (<= 0: they meet).

        Two disjoint segments are closest at an end point of one of them, so the
        smallest signed vertex-to-contour distance both ways is the gap; a
        negative value means a vertex of one body lies inside the other.
        """
        A, B = self.bodies[a], self.bodies[b]
        return float(min(np.min(B.nearest(A.start)[1]), np.min(A.nearest(B.start)[1])))

    def min_gap(self) -> tuple[float, int, int]:
        """The smallest gap between any two bodies and the pair (``inf`` for one body)."""
        best = (math.inf, -1, -1)
        for a in range(self.count):
            for b in range(a + 1, self.count):
                g = self.gap(a, b)
                if g < best[0]:
                    best = (g, a, b)
        return best

    # ---- the coupled BIE ------------------------------------------------------------
    def influence_matrix(self) -> np.ndarray:
        r"""Matrix :math:`B_{ik}` of the coupled (3-15) over all panels of all bodies.

        .. math::
            B_{ik} = -\frac{1}{2\pi}\int_{\text{panel }k}\theta_i(y)\,ds_y,
            \qquad B_{ii} = -\frac{\Delta s_i}{2},

        as :meth:`Panels.influence_matrix`, for panels on the same or on different
        bodies alike.
        """
        B = np.empty((self.n, self.n))
        _influence(self.start, self.end, self.tangent, self.length, B)
        return B

    def _factor(self):
        if self._lu is None:
            n, nb_ = self.n, self.count
            M = np.zeros((n + nb_, n + nb_))
            M[:n, :n] = self.influence_matrix()
            for b, s in enumerate(self.slices()):
                # lambda_b: a uniform tangential velocity on the panels of body b only
                M[s, n + b] = self.length[s]
                M[n + b, s] = self.length[s]
            self._lu = scipy.linalg.lu_factor(M, check_finite=False)
        return self._lu

    def quadrature(self, q: int = 3):
        """Gauss–Legendre points and weights on every panel (see :meth:`Panels.quadrature`)."""
        parts = [P.quadrature(q) for P in self.bodies]
        x = np.ascontiguousarray(np.concatenate([p[0] for p in parts]))
        return x, np.concatenate([p[1] for p in parts])

    def solve(
        self, u_inf=(0.0, 0.0), u_vortex=None, *, circulation=None, u_body=(0.0, 0.0), omega=0.0
    ) -> WallSolution:
        r"""Solve the coupled (3-15) with one Kelvin condition per body.

        Parameters
        ----------
        u_inf : array_like, shape (2,)
            Free stream :math:`u_\infty`.
        u_vortex : array_like, shape (N, 2) or (N, q, 2), optional
            Velocity of the vortices at the midpoints or Gauss points of all
            panels (as :meth:`Panels.solve`).
        circulation : array_like, shape (B,)
            :math:`C_b`, the circulation body :math:`b` has released into the
            fluid so far; its sheet then carries :math:`\sum_{k\in b} g_k\Delta
            s_k = -C_b`. Default zeros.
        u_body : array_like, shape (2,)
            Common translation velocity :math:`U_b` of the bodies (they move together).
        omega : float
            Must be 0: a rotation of several bodies is not implemented.

        Returns
        -------
        WallSolution
            Over all panels (concatenated, body after body), with ``lam`` the
            largest :math:`|\lambda_b|`; :meth:`walls` splits it per body.
        """
        uinf = _vector("u_inf", u_inf)
        ub = _vector("u_body", u_body)
        if float(omega) != 0.0:
            raise ConfigError("omega", f"got {omega!r}; allowed: 0 for several bodies")
        if circulation is None:
            c = np.zeros(self.count)
        else:
            c = np.asarray(circulation, dtype=np.float64).reshape(-1)
            if c.shape != (self.count,) or not np.all(np.isfinite(c)):
                raise ConfigError(
                    "circulation", f"allowed: {self.count} finite numbers, one per body"
                )
        t, L = self.tangent, self.length
        ub_t = t @ ub
        uinf_t = t @ uinf
        rhs = L * (ub_t - uinf_t)
        if u_vortex is not None:
            rhs -= _vortex_tangential_flux(self, u_vortex)
        sol = scipy.linalg.lu_solve(self._factor(), np.concatenate([rhs, -c]), check_finite=False)
        g = sol[: self.n]
        lam = sol[self.n :]
        return WallSolution(
            g=g,
            u_wall_t=g + ub_t,
            u_inf_t=uinf_t,
            u_body_t=ub_t,
            omega=0.0,
            lam=float(np.max(np.abs(lam))),
        )

    def walls(self, wall: WallSolution) -> list[WallSolution]:
        """Per-body views of a solution over all panels (``lam`` NaN: it is not stored per body)."""
        return [
            WallSolution(
                g=wall.g[s],
                u_wall_t=wall.u_wall_t[s],
                u_inf_t=wall.u_inf_t[s],
                u_body_t=wall.u_body_t[s],
                omega=wall.omega,
                lam=math.nan,
            )
            for s in self.slices()
        ]

    def circulations(self, g) -> np.ndarray:
        r"""Sheet circulation :math:`\sum_{k\in b} g_k\Delta s_k` of every body."""
        gl = np.asarray(g, dtype=np.float64) * self.length
        return np.array([fsum(gl[s]) for s in self.slices()])

    # ---- velocities (3-14) ---------------------------------------------------------
    def sheet_velocity(self, g, x, tol: float = 0.0) -> np.ndarray:
        """Velocity at ``x`` of the sheets ``g`` of all bodies (:meth:`Panels.sheet_velocity`)."""
        g = np.ascontiguousarray(g, dtype=np.float64)
        if g.shape != (self.n,):
            raise ConfigError("g", f"got shape {g.shape}; allowed: ({self.n},)")
        x = _points_array_any("x", x)
        out = np.zeros((len(x), 2))
        for P, s in zip(self.bodies, self.slices(), strict=True):
            out += P.sheet_velocity(g[s], x, tol)
        return out

    def induced_velocity(self, x, wall: WallSolution, tol: float = 0.0) -> np.ndarray:
        """Body part of (3-14) at ``x``: the bound sheets of all bodies."""
        return self.sheet_velocity(wall.g, x, tol)

    def target_cost(self, x) -> np.ndarray:
        """Relative cost of :meth:`sheet_velocity` at each point of ``x`` (sum over the bodies)."""
        return sum(P.target_cost(x) - 1.0 for P in self.bodies) + 1.0

    def nearest(self, x):
        """Nearest panel (global index), signed distance and mirror image, over all bodies.

        The body with the smallest signed distance wins: a point inside a body
        (negative distance) belongs to that body.
        """
        x = _points_array_any("x", x)
        best = np.full(len(x), np.inf)
        k = np.zeros(len(x), dtype=np.int64)
        im = np.array(x, copy=True)
        for b, P in enumerate(self.bodies):
            kb, db, ib = P.nearest(x)
            m = db < best
            best[m] = db[m]
            k[m] = kb[m] + self.offset[b]
            im[m] = ib[m]
        return k, best, im


def _vortex_tangential_flux(panels, u_vortex) -> np.ndarray:
    r"""Panel integrals :math:`\int_{P_k} u_v\cdot\tau\,ds` of the vortex velocity in (3-15).

    ``u_vortex`` is ``(n, 2)`` (midpoint values, times the panel length) or
    ``(n, q, 2)`` (values at the ``q`` Gauss points of :meth:`quadrature`);
    ``panels`` is a :class:`Panels` or a :class:`BodySet`.
    """
    n, t, L = panels.n, panels.tangent, panels.length
    uv = np.asarray(u_vortex, dtype=np.float64)
    if uv.shape == (n, 2):
        out = L * np.sum(uv * t, axis=1)
    elif uv.ndim == 3 and uv.shape[0] == n and uv.shape[2] == 2:
        _, w = panels.quadrature(uv.shape[1])
        out = np.sum(w * np.einsum("kqd,kd->kq", uv, t), axis=1)
    else:
        raise ConfigError("u_vortex", f"got shape {uv.shape}; allowed: ({n}, 2) or ({n}, q, 2)")
    if not np.all(np.isfinite(uv)):
        raise ConfigError("u_vortex", "contains NaN or inf; allowed: finite floats")
    return out


def _tolerance(tol) -> float:
    try:
        v = float(tol)
    except (TypeError, ValueError):
        raise ConfigError("tol", f"got {tol!r}; allowed: 0 or a number in [1e-14, 0.1]") from None
    if not (v == 0.0 or 1e-14 <= v <= 0.1):
        raise ConfigError("tol", f"got {tol!r}; allowed: 0 or a number in [1e-14, 0.1]")
    return v
