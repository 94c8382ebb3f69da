r"""Reference loads for the ghost-particle bodies: the added mass of a confined body, and the
viscous moment on a cylinder spun up inside a concentric one (:func:`spin_up_moment`).

The loads themselves, (3-9), are summed by
:func:`sphvortex.sph.equations.wall_loads_2d` and reported by
:meth:`sphvortex.sph.scheme.WCSPH.loads`. This module computes what they are
compared with when a body accelerates from rest in a fluid at rest: in
potential flow the force is :math:`F = -m_a \dot U` (plus terms in
:math:`U^2` that vanish at first order), with the added mass

.. math::
    m_a = -\rho \oint_{\partial B} \phi\, n_x\, ds ,

:math:`\phi` the potential of the body moving at unit speed along
:math:`x` (:math:`\partial\phi/\partial n = n_x` on the body,
:math:`\partial\phi/\partial n = 0` on the tank walls, :math:`n` out of the
body). For a circle in unbounded fluid :math:`m_a = \rho\pi R^2`; walls
raise it. :func:`added_mass_coefficient` solves the potential problem with
constant-strength source panels on the body and the tank (exact panel
integrals, a dense direct solve: the interior Neumann problem is
determined up to a constant, which :math:`\oint n_x\,ds = 0` makes
irrelevant).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ..core.geometry import Circle, Rectangle
from ..errors import ConfigError

__all__ = ["added_mass_coefficient", "spin_up_moment"]


def _panels(vertices):
    v = np.asarray(vertices, dtype=np.float64)
    w = np.roll(v, -1, axis=0)
    mid = 0.5 * (v + w)
    t = w - v
    length = np.hypot(t[:, 0], t[:, 1])
    t = t / length[:, None]
    return mid, t, length


def _influence(x, mid, t, length):
    r"""Velocity and potential at points ``x`` of unit source panels (exact integrals).

    In panel coordinates :math:`(\xi, \eta)`, a panel of length :math:`l`
    along :math:`\xi \in [-l/2, l/2]` with strength 1 induces
    :math:`u_\xi = \ln(r_1/r_2)/2\pi`, :math:`u_\eta = (\theta_1 -
    \theta_2)/2\pi` and :math:`\phi = \frac{1}{2\pi}[a\ln r - a + \eta
    \arctan(a/\eta)]_{a_1}^{a_2}`, :math:`a = s - \xi`.
    """
    d = x[:, None, :] - mid[None, :, :]
    nrm = np.stack([-t[:, 1], t[:, 0]], axis=1)
    xi = d[..., 0] * t[None, :, 0] + d[..., 1] * t[None, :, 1]
    eta = d[..., 0] * nrm[None, :, 0] + d[..., 1] * nrm[None, :, 1]
    half = 0.5 * length[None, :]
    r1 = np.hypot(xi + half, eta)
    r2 = np.hypot(xi - half, eta)
    u_xi = np.log(r1 / r2) / (2.0 * math.pi)
    u_eta = (np.arctan2(eta, xi - half) - np.arctan2(eta, xi + half)) / (2.0 * math.pi)
    ux = u_xi * t[None, :, 0] + u_eta * nrm[None, :, 0]
    uy = u_xi * t[None, :, 1] + u_eta * nrm[None, :, 1]

    def prim(a, r):
        with np.errstate(divide="ignore", invalid="ignore"):
            at = np.where(np.abs(eta) > 0.0, eta * np.arctan(a / eta), 0.0)
            lg = np.where(r > 0.0, a * np.log(r), 0.0)
        return lg - a + at

    phi = (prim(half - xi, r2) - prim(-half - xi, r1)) / (2.0 * math.pi)
    return ux, uy, phi


def _coefficient(radius, centre, tank_lower, tank_upper, panels):
    circle = Circle(centre, radius)
    tank = Rectangle(tank_lower, tank_upper)
    ds = 2.0 * math.pi * radius / int(panels)
    body = circle.discretize(ds)
    wall = tank.discretize(ds)
    mid_b, t_b, l_b = _panels(body.vertices)
    mid_w, t_w, l_w = _panels(wall.vertices)
    mid = np.concatenate([mid_b, mid_w])
    t = np.concatenate([t_b, t_w])
    length = np.concatenate([l_b, l_w])
    # both contours run counter-clockwise, their left normals point into what
    # they enclose: into the fluid for the tank, into the solid for the circle
    n_fluid = np.stack([-t[:, 1], t[:, 0]], axis=1)
    nb = len(mid_b)
    n_fluid[:nb] *= -1.0
    ux, uy, phi = _influence(mid, mid, t, length)
    a = ux * n_fluid[:, 0:1] + uy * n_fluid[:, 1:2]
    # the fluid-side limit of a source sheet's normal velocity is sigma/2 (the
    # formula's own value at eta = 0 is the left side's, wrong on the circle)
    np.fill_diagonal(a, 0.5)
    b = np.zeros(len(mid))
    b[:nb] = n_fluid[:nb, 0]
    # the interior Neumann problem is singular by one (a constant potential);
    # discretised, that mode only leaves a small singular value (2e-3 of the
    # largest), along which b has no component, so a direct solve is fine
    sigma = np.linalg.solve(a, b)
    phi_b = phi[:nb] @ sigma
    m_a = -float(np.sum(phi_b * n_fluid[:nb, 0] * l_b))
    return m_a / (math.pi * radius**2)


def added_mass_coefficient(radius: float, centre, tank_lower, tank_upper, panels: int = 64):
    r"""Added-mass coefficient :math:`C_a = m_a/(\rho\pi R^2)` of a circle in a rectangular tank.

    For motion along :math:`x`: 1 in unbounded fluid, larger with walls
    (the fluid the body pushes must flow back past it).

    The panel solution converges at first order in the panel length (error
    1.4%, 0.72%, 0.36% with 128, 256, 512 panels for a circle inside a
    circle of twice its radius, whose exact value is
    :math:`(R_2^2 + R^2)/(R_2^2 - R^2)`), so the result is the Richardson
    extrapolation :math:`2C(2n) - C(n)` of ``panels`` and twice as many
    (error 3e-5 there). Tank panels have the circle's panel length. For
    :math:`R = 0.25` centred in a tank :math:`2 \times 1.5`: 1.20276 with
    64 and 128 panels, 1.20228 with 128 and 256.

    Parameters
    ----------
    radius : float
        Circle radius :math:`R`.
    centre : pair
        Its centre, inside the tank.
    tank_lower, tank_upper : pair
        Tank corners.
    panels : int
        Panels on the circle for the coarser of the two solutions.
    """
    c = np.asarray(centre, dtype=np.float64)
    lo = np.asarray(tank_lower, dtype=np.float64)
    hi = np.asarray(tank_upper, dtype=np.float64)
    if not (float(radius) > 0.0 and np.all(c - radius > lo) and np.all(c + radius < hi)):
        raise ConfigError("radius", "need a radius > 0 and the circle inside the tank, clear of it")
    if int(panels) < 16:
        raise ConfigError("panels", f"got {panels}; allowed: an integer >= 16")
    return _extrapolated(float(radius), tuple(c), tuple(lo), tuple(hi), int(panels))


@lru_cache(maxsize=32)
def _extrapolated(radius, centre, lower, upper, panels):
    coarse = _coefficient(radius, centre, lower, upper, panels)
    fine = _coefficient(radius, centre, lower, upper, 2 * panels)
    return 2.0 * fine - coarse


def spin_up_moment(times, r1: float, r2: float, nu: float, omega, cells: int = 4000, dt=2e-4):
    r"""Moment of the fluid on an inner cylinder spun up inside a fixed concentric one.

    Fluid at rest between radii :math:`r_1 < r_2`; from :math:`t = 0` the inner
    wall turns at :math:`\Omega(t)` (``omega``, a callable), the outer one is
    fixed. The flow stays azimuthal, :math:`u_\theta(r, t)`, with

    .. math::
        \partial_t u = \nu\Big(\partial_{rr}u + \frac{\partial_r u}{r}
        - \frac{u}{r^2}\Big),\qquad u(r_1) = \Omega r_1,\ u(r_2) = 0,

    solved by Crank–Nicolson on ``cells`` radial cells (second order in
    space and time; the moment changes by under 2e-5 from 2000 to 4000
    cells). The moment per unit length and density on the inner cylinder is
    :math:`M = 2\pi r_1^2\,\nu\, r\,\partial_r(u/r)|_{r_1}`, negative
    (it opposes the spin). Steady: :math:`M \to -4\pi\nu\Omega
    r_1^2 r_2^2/(r_2^2 - r_1^2)` (Taylor–Couette).

    Parameters
    ----------
    times : array_like
        Increasing times at which to return :math:`M`.
    r1, r2, nu : float
        Radii and kinematic viscosity.
    omega : callable
        :math:`\Omega(t)`.
    """
    from scipy.linalg import solve_banded

    times = np.asarray(times, dtype=np.float64)
    if not (0.0 < r1 < r2 and nu > 0.0):
        raise ConfigError("r1", "need 0 < r1 < r2 and nu > 0")
    if times.size and np.any(np.diff(times) < 0.0):
        raise ConfigError("times", "times must be increasing")
    n = int(cells)
    r = np.linspace(r1, r2, n + 1)
    h = r[1] - r[0]
    ri = r[1:-1]
    lo = 1.0 / h**2 - 1.0 / (2.0 * h * ri)
    di = -2.0 / h**2 - 1.0 / ri**2
    up = 1.0 / h**2 + 1.0 / (2.0 * h * ri)
    a = 0.5 * dt * nu
    ab = np.zeros((3, n - 1))
    ab[0, 1:] = -a * up[:-1]
    ab[1] = 1.0 - a * di
    ab[2, :-1] = -a * lo[1:]
    u = np.zeros(n + 1)
    out = np.empty(times.size)
    t, k = 0.0, 0
    while k < times.size:
        t1 = t + dt
        rhs = u[1:-1] + a * (lo * u[:-2] + di * u[1:-1] + up * u[2:])
        u0 = float(omega(t1)) * r1
        rhs[0] += a * lo[0] * u0
        u[1:-1] = solve_banded((1, 1), ab, rhs)
        u[0] = u0
        t = t1
        while k < times.size and t >= times[k] - 1e-12:
            w = u / r
            dwdr = (-3.0 * w[0] + 4.0 * w[1] - w[2]) / (2.0 * h)
            out[k] = 2.0 * math.pi * r1 * r1 * nu * r1 * dwdr
            k += 1
    return out
