r"""Pressure of a vortex-method state at arbitrary field points.

The Bernoulli function
----------------------
With :math:`B = p/\rho + |u|^2/2` the momentum equation reads, in the frame of
the body (a translating frame whose relative stream :math:`U_r(t)` is
uniform, so the frame only adds the uniform body force :math:`\dot U_r`),

.. math::
    \nabla B = -\frac{\partial u}{\partial t} + u\times\omega
               - \nu\,\nabla\times(\omega\,e_z) + \dot U_r ,

and :math:`p` is the pressure of the fluid at rest at infinity (the body
accelerated through it), bounded, :math:`B \to B_\infty = p_\infty/\rho +
|U_r|^2/2`. Taking the divergence, :math:`\partial u/\partial t` (solenoidal)
and the viscous term (a curl) drop out,

.. math::
    \nabla^2 B = \nabla\cdot(u\times\omega),

so :math:`B` needs no time derivative of the velocity inside the fluid:

.. math::
    B(x) = B_\infty + B_\omega(x) + B_h(x), \qquad
    B_\omega(x) = \int \nabla G(x - y)\cdot(u\times\omega)(y)\,dA_y, \quad
    G = \frac{\ln r}{2\pi},

with :math:`B_h` harmonic in the fluid, zero at infinity. Each vortex carries
:math:`\Gamma_j` and moves with :math:`u_j = u(x_j)` (3-14), so
:math:`(u\times\omega)\,dA \to \Gamma_j(v_j, -u_j)`, and the blob
:math:`\zeta_\varepsilon` regularises :math:`\nabla G` exactly as it does the
Biot–Savart kernel, :math:`\nabla G_\varepsilon = \nabla G\, q(r/\varepsilon)`
(the velocity's core and radius):

.. math::
    B_\omega(x) = \sum_j \Gamma_j\,q(|x - x_j|/\varepsilon)\,
        \frac{(x - x_j)\,v_j - (y - y_j)\,u_j}{2\pi|x - x_j|^2},

two Biot–Savart sums (3-19) with the strengths :math:`\Gamma_j u_j` and
:math:`\Gamma_j v_j` (:func:`sphvortex.vortex.fmm.biot_savart`). Neglected:
the variation of :math:`u` across a blob (second order in
:math:`\varepsilon`).

The body: a Dirichlet problem from the wall pressure (3-21)
-----------------------------------------------------------
On the wall, (3-21) with (3-22) gives the tangential derivative of the
pressure, i.e. the wall pressure :math:`p_w` up to one constant per body
(:func:`sphvortex.vortex.loads.wall_pressure`). That is the wall data of
:math:`B_h`:

.. math::
    B_h = \frac{p_w}{\rho} + \dot U_r\cdot(x - x_c) + \frac{|u_w|^2}{2}
          + C_b - B_\infty - B_\omega \quad\text{on body } b,

with :math:`|u_w|^2` the panel mean (4 Gauss points) of the state's
:math:`|u|^2` on the outer side of the wall (the slip :math:`g` plus the
body's motion and the near-wall blobs: the sheet is the vorticity about to be
released into a thin layer, across which the pressure is continuous, so the
wall data hold on its outer side), :math:`p_w` the pressure of the body at
rest in the stream :math:`U_r(t)` as the loads route computes it, and
:math:`\dot U_r\cdot(x - x_c)` the frame term that makes :math:`p` bounded.
The constant :math:`C_b` of each body is an unknown. :math:`B_h` is a double
layer of piecewise-constant density :math:`\mu_k` on the panels,

.. math::
    B_h(x) = \sum_k \mu_k\,\frac{\theta_k(x)}{2\pi},

:math:`\theta_k(x)` the angle panel :math:`k` subtends at :math:`x` (positive
on the fluid side; :mod:`sphvortex.vortex.panels`), collocated at the panel
midpoints (exterior limit :math:`\mu_i/2 + \sum_{k\ne i}\mu_k\theta_k(m_i)/2\pi`).
A double layer is :math:`O(1/r)` at infinity and has no flux through any
contour, as :math:`B` itself (:math:`\partial B/\partial n` integrates to zero
around a body at rest: no normal velocity, no vorticity flux around a closed
wall), and it leaves one null vector per body (a constant density) and one
missing direction of the range per body: one row
:math:`\sum_{k\in b}\mu_k\Delta s_k = 0` and the unknown :math:`C_b` per body
close the system, which is thus uniquely solvable. So the field fixes the
constant the wall route leaves open: :func:`pressure` returns the wall pressure
relative to :math:`p_\infty` as well.

Why the tangential balance (3-21) and not the normal one,
:math:`\partial B/\partial n = -\nu\,\partial\omega/\partial s` on a wall at
rest (a Neumann problem): the state knows the wall vorticity only through
the extrapolation of three body-fitted layers, whose derivative along the
wall is noisy, whereas the vorticity flux :math:`\gamma/\Delta t_d` of (3-22)
is exactly what the scheme releases; and with (3-21) the field pressure and
the reported loads and :math:`C_p(\theta)` agree at the wall. The flux of
:math:`B_\omega` through a contour vanishes only if no blob reaches into the
body; the first body-fitted layer (:math:`h/2` off the wall, radius
:math:`\varepsilon \sim h`) does, a small inconsistency the double layer
(no flux) cannot absorb.

Without a wall pressure (``wall_pressure=None``) the wall data are those of a
steady slip wall, :math:`p_w/\rho + |u_w|^2/2` constant on each body (steady
Euler flow along the wall): potential flow gives Bernoulli's
:math:`p = p_\infty + \rho(|U_r|^2 - |u|^2)/2` everywhere.

Time-derivative terms
---------------------
:math:`\partial u/\partial t` in the fluid never enters; on the wall its
tangential part enters through :math:`p_w`: the body's tangential
acceleration of (3-21) (the rotation pulse), and the vorticity flux (3-22),
which in the split scheme is the slip built up over the step divided by its
duration (see :mod:`sphvortex.vortex.scheme`, whose wall pressure is centred
half a step before the state). The frame acceleration :math:`\dot U_r` (smooth
start, translation pulse) is taken at the state's time.

Near the wall
-------------
Everything is evaluated on the fluid side: the blobs' velocity and
:math:`B_\omega` are regular, the double layer is in closed form (its
piecewise-constant density jumps at the panel ends, so within about a panel
length of a vertex it carries an :math:`O(\Delta s)` error). Points inside a
body get NaN.

Accuracy (``tests/test_vm_pressure.py``)
----------------------------------------
Potential flow past a circle: :math:`C_p` on :math:`r = 2R` to 3.8e-4 (128
panels) and 9.4e-5 (256), second order; the wall values
:math:`1 - 4\sin^2\theta` to 1.6e-3 and 4.0e-4. Circle accelerated through
fluid at rest: 1.2e-4 at 256 panels (first order: the panel mean of
:math:`|u|^2` on the polygon). Lamb–Oseen vortex from lattice particles with
:math:`\varepsilon = h`: :math:`2\,\varepsilon^2/4\nu t` of the peak
pressure. Impulsive start at Re = 100: the field tends to the wall route's
:math:`p_w` linearly in the distance from the wall (:math:`|\Delta C_p|`
0.019 at 0.002 D).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import scipy.linalg

from ..errors import ConfigError
from .fields import _points, velocity
from .fmm import biot_savart
from .panels import BodySet, Panels

__all__ = ["DirichletExterior", "bernoulli_source", "pressure"]

_INV2PI = 1.0 / (2.0 * math.pi)


@nb.njit(cache=True, parallel=True)
def _double_layer(a, t, L, mu, x, out):
    r""":math:`\sum_k \mu_k\,\theta_k(x_i)/2\pi` at every target."""
    for i in nb.prange(x.shape[0]):
        acc = 0.0
        for k in range(a.shape[0]):
            dx = x[i, 0] - a[k, 0]
            dy = x[i, 1] - a[k, 1]
            xi = dx * t[k, 0] + dy * t[k, 1]
            eta = dx * t[k, 1] - dy * t[k, 0]
            acc += mu[k] * math.atan2(eta * L[k], xi * (xi - L[k]) + eta * eta)
        out[i] = acc * _INV2PI


@nb.njit(cache=True)
def _double_layer_matrix(a, t, L, m, out):
    n = a.shape[0]
    for i in range(n):
        for k in range(n):
            if i == k:
                out[i, k] = 0.5
                continue
            dx = m[i, 0] - a[k, 0]
            dy = m[i, 1] - a[k, 1]
            xi = dx * t[k, 0] + dy * t[k, 1]
            eta = dx * t[k, 1] - dy * t[k, 0]
            out[i, k] = math.atan2(eta * L[k], xi * (xi - L[k]) + eta * eta) * _INV2PI


def _bodies(panels):
    if isinstance(panels, BodySet):
        return panels, panels.slices()
    if isinstance(panels, Panels):
        return panels, [slice(0, panels.n)]
    raise ConfigError("panels", f"got {type(panels).__name__}; allowed: a Panels or a BodySet")


class DirichletExterior:
    r"""Bounded harmonic function outside the bodies from wall data known up to a constant per body.

    Solves for the double-layer density :math:`\mu` and the constants
    :math:`C_b` in

    .. math::
        \frac{\mu_i}{2} + \sum_{k\ne i}\mu_k\frac{\theta_k(m_i)}{2\pi} - C_{b(i)} = f_i,
        \qquad \sum_{k\in b}\mu_k\Delta s_k = 0,

    so that :math:`\phi = \sum_k\mu_k\theta_k/2\pi` equals :math:`f + C_b` on
    body :math:`b`, vanishes at infinity and has no flux through any contour.
    The matrix depends on the shapes only and is factorised once.

    Parameters
    ----------
    panels : Panels or BodySet
    """

    def __init__(self, panels):
        self.panels, self.slices = _bodies(panels)
        P = self.panels
        n, nb_ = P.n, len(self.slices)
        A = np.zeros((n + nb_, n + nb_))
        _double_layer_matrix(P.start, P.tangent, P.length, P.midpoint, A[:n, :n])
        for b, sl in enumerate(self.slices):
            A[sl, n + b] = -1.0
            A[n + b, sl] = P.length[sl]
        self._lu = scipy.linalg.lu_factor(A, check_finite=False)

    def solve(self, f) -> tuple[np.ndarray, np.ndarray]:
        r"""Density :math:`\mu` (per panel) and constants :math:`C_b` (per body) for data ``f``."""
        P = self.panels
        f = np.asarray(f, dtype=np.float64)
        if f.shape != (P.n,) or not np.all(np.isfinite(f)):
            raise ConfigError("f", f"allowed: {P.n} finite values, one per panel")
        sol = scipy.linalg.lu_solve(
            self._lu, np.concatenate([f, np.zeros(len(self.slices))]), check_finite=False
        )
        return sol[: P.n], sol[P.n :]

    def evaluate(self, mu, points) -> np.ndarray:
        r""":math:`\phi(x) = \sum_k\mu_k\theta_k(x)/2\pi` (exterior limit on a panel itself)."""
        pts = _points(points)
        out = np.empty(len(pts))
        P = self.panels
        _double_layer(P.start, P.tangent, P.length, np.ascontiguousarray(mu, float), pts, out)
        return out


def bernoulli_source(
    points, x, gamma, u, sigma: float, core: str = "gaussian-2", tol: float = 1e-8, method="auto"
) -> np.ndarray:
    r"""Vortex part :math:`B_\omega` of the Bernoulli function at ``points``.

    .. math::
        B_\omega(x) = \sum_j \Gamma_j\,q(|x - x_j|/\varepsilon)\,
            \frac{(x - x_j)\,v_j - (y - y_j)\,u_j}{2\pi|x - x_j|^2}
        = \int\nabla G_\varepsilon(x - y)\cdot(u\times\omega)(y)\,dA_y

    Parameters
    ----------
    points : array_like, shape (m, 2)
    x, gamma : array_like
        Vortex positions ``(n, 2)`` and circulations ``(n,)``.
    u : array_like, shape (n, 2)
        Velocity (3-14) of each vortex.
    sigma, core : float, str
        Core radius and registered core of the velocity.
    tol, method
        As for :func:`sphvortex.vortex.fmm.biot_savart`.
    """
    pts = _points(points)
    xs = np.ascontiguousarray(np.asarray(x, dtype=np.float64).reshape(-1, 2))
    gs = np.asarray(gamma, dtype=np.float64).reshape(-1)
    uj = np.asarray(u, dtype=np.float64).reshape(-1, 2)
    if len(gs) != len(xs) or len(uj) != len(xs):
        raise ConfigError("u", f"allowed: one velocity per vortex ({len(xs)})")
    if len(xs) == 0:
        return np.zeros(len(pts))
    kw = {"targets": pts, "core": core, "tol": tol, "method": method}
    # the x-component of a Biot-Savart sum carries -(y - y_j), the y-component (x - x_j)
    a = biot_savart(xs, np.ascontiguousarray(gs * uj[:, 0]), sigma, **kw)[:, 0]
    b = biot_savart(xs, np.ascontiguousarray(gs * uj[:, 1]), sigma, **kw)[:, 1]
    return a + b


def pressure(
    points,
    x,
    gamma,
    sigma: float,
    core: str = "gaussian-2",
    panels=None,
    g=None,
    stream=(0.0, 0.0),
    *,
    stream_rate=(0.0, 0.0),
    wall_pressure=None,
    omega: float = 0.0,
    rho: float = 1.0,
    p_inf: float = 0.0,
    u_vortices=None,
    u_points=None,
    tol: float = 1e-8,
    method: str = "auto",
    solver: DirichletExterior | None = None,
) -> tuple[np.ndarray, np.ndarray | None]:
    r"""Pressure at ``points`` of a vortex-method state, :math:`p = \rho(B - |u|^2/2)`.

    See the module docstring for :math:`B = B_\infty + B_\omega + B_h`.

    Parameters
    ----------
    points : array_like, shape (m, 2)
    x, gamma, sigma, core
        Vortices and their core, as for :func:`sphvortex.vortex.fields.velocity`.
    panels, g : Panels or BodySet, array_like, optional
        The bodies and their bound sheet (one value per panel).
    stream : array_like, shape (2,)
        Relative free stream :math:`U_r(t)`.
    stream_rate : array_like, shape (2,)
        :math:`\dot U_r(t)`, the frame acceleration term.
    wall_pressure : array_like, shape (N,), optional
        Wall pressure of the bodies at rest in :math:`U_r(t)` at the panel
        midpoints, up to a constant per body (the loads route (3-21)); NaN or
        None: a steady slip wall (:math:`p_w/\rho + |u_w|^2/2` constant).
    omega : float
        Body rotation rate (its interior vorticity :math:`2\Omega` enters the velocity).
    rho, p_inf : float
        Density and the pressure at infinity.
    u_vortices, u_points : array_like, optional
        The velocity at the vortices and at ``points`` if already known.
    tol, method
        Fast-sum tolerance and method.
    solver : DirichletExterior, optional
        A factorised solver of ``panels`` to reuse.

    Returns
    -------
    p : ndarray, shape (m,)
        NaN inside the bodies.
    p_wall : ndarray, shape (N,) or None
        The wall pressure relative to :math:`p_\infty` (the constant fixed).
    """
    pts = _points(points)
    xs = np.ascontiguousarray(np.asarray(x, dtype=np.float64).reshape(-1, 2))
    gs = np.ascontiguousarray(np.asarray(gamma, dtype=np.float64).reshape(-1))
    Ur = np.asarray(stream, dtype=np.float64).reshape(2)
    dUr = np.asarray(stream_rate, dtype=np.float64).reshape(2)
    if not (np.all(np.isfinite(Ur)) and np.all(np.isfinite(dUr))):
        raise ConfigError("stream", "allowed: finite stream and stream rate")
    rho = float(rho)
    if not (math.isfinite(rho) and rho > 0.0):
        raise ConfigError("rho", f"got {rho!r}; allowed: a finite number > 0")

    def vel(at):
        return velocity(at, xs, gs, sigma, core, panels, g, Ur, tol=tol)

    if panels is not None and g is None:
        raise ConfigError("g", "the bound sheet is needed with panels")
    u = vel(pts) if u_points is None else np.asarray(u_points, dtype=np.float64)
    uj = (vel(xs) if len(xs) else np.zeros((0, 2))) if u_vortices is None else u_vortices
    if panels is not None and omega:
        # the interior vorticity 2 Omega of a rotating body (fields.velocity has the sheet only)
        P0 = _bodies(panels)[0]
        if not isinstance(P0, Panels):
            raise ConfigError("omega", "allowed: 0 for several bodies (rotation not implemented)")
        if u_points is None:
            u = u + P0.rotation_velocity(omega, pts, tol)
        if u_vortices is None and len(xs):
            uj = uj + P0.rotation_velocity(omega, xs, tol)
    b_inf = float(p_inf) / rho + 0.5 * float(Ur @ Ur)
    bw = bernoulli_source(pts, xs, gs, uj, sigma, core, tol, method)
    if panels is None:
        return rho * (b_inf + bw - 0.5 * np.sum(u * u, axis=1)), None
    P, slices = _bodies(panels)
    solver = DirichletExterior(P) if solver is None else solver
    m = P.midpoint
    # the field's own velocity on the outer side of each midpoint (the sheet jumps by g
    # across the panel): the data then match the limit of |u|^2 at the wall exactly
    # the panel mean of the field's own |u|^2 on the outer side of each panel (the sheet
    # jumps by g across it): the data then carry the kinetic energy the field has at the
    # wall, its variation along a panel (the blobs of the first layer) included, so the
    # field tends to p_w at the wall
    xq, wq = P.quadrature(4)
    xq = (xq + (1e-9 * P.length)[:, None, None] * P.normal[:, None, :]).reshape(-1, 2)
    uq = vel(xq)
    if omega:
        uq = uq + P.rotation_velocity(omega, xq, tol)
    uw2 = np.sum(wq * np.sum(uq * uq, axis=1).reshape(P.n, -1), axis=1) / P.length
    if wall_pressure is None:
        pw = np.full(P.n, math.nan)
    else:
        pw = np.asarray(wall_pressure, dtype=np.float64).reshape(-1)
        if pw.shape != (P.n,):
            raise ConfigError("wall_pressure", f"got shape {pw.shape}; allowed: ({P.n},)")
    bodies = P.bodies if isinstance(P, BodySet) else [P]
    data = np.empty(P.n)
    # |u|^2 of the reported wall pressure: the data's, or for a steady slip wall the panel
    # mean (second order, where the midpoint value has the polygon's first-order error)
    uw2_wall = uw2.copy()
    for B, sl in zip(bodies, slices, strict=True):
        frame = (m[sl] - B.center) @ dUr
        if np.all(np.isfinite(pw[sl])):
            data[sl] = pw[sl] / rho + frame + 0.5 * uw2[sl]
        else:
            # steady slip wall: B of the body at rest in U_r constant along the wall
            data[sl] = frame
            r = m[sl] - B.center
            ub = omega * np.column_stack([-r[:, 1], r[:, 0]])
            slip = np.asarray(g, dtype=np.float64)[sl] + np.sum(ub * B.tangent, axis=1)
            uw2_wall[sl] = slip**2 + np.sum(ub * B.normal, axis=1) ** 2
    bw_wall = bernoulli_source(m, xs, gs, uj, sigma, core, tol, method)
    mu, c = solver.solve(data - b_inf - bw_wall)
    bh = solver.evaluate(mu, pts)
    p = rho * (b_inf + bw + bh - 0.5 * np.sum(u * u, axis=1))
    _, d, _ = P.nearest(pts)
    p[d < 0.0] = math.nan
    cw = np.concatenate([np.full(sl.stop - sl.start, cb) for sl, cb in zip(slices, c, strict=True)])
    # data + C is the wall value of B itself, p_inf included through B_inf
    p_wall = rho * (data + cw - 0.5 * uw2_wall)
    return p, p_wall
