r"""Flow fields of a vortex-method state and the wake quantities derived from them.

A state of the vortex method (vortices :math:`(x_j, \Gamma_j)` with core
radius :math:`\varepsilon`, the bound sheet :math:`g_k` on the panels and the
relative free stream :math:`U_r`) defines the flow everywhere:

- velocity by the integral representation (3-14), (3-19):
  :math:`u(x) = U_r + \sum_k g_k\int_k K(x - y)\,dl_y + \sum_j\Gamma_j K_\varepsilon(x - x_j)`
  (inside the body it is the rigid motion: zero for a body at rest);
- vorticity as the sum of the blobs,
  :math:`\omega(x) = \sum_j\Gamma_j\,\zeta_\varepsilon(x - x_j)`.

The pressure at field points, from the Bernoulli function with the wall
pressure (3-21) as wall data, is in :mod:`sphvortex.vortex.pressure`.

From these and the wall vorticity: the separation points (zeros of the wall
vorticity, the wall shear) and the recirculation length (where the velocity
on the wake axis changes sign). Everything works on a snapshot as well as on
a live model, so ``sphvortex post`` can compute them at any saved time.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.neighbours import NeighbourList
from ..core.vortex_cores import GAUSSIAN2, GAUSSIAN4, cores
from ..errors import ConfigError
from .fmm import biot_savart
from .panels import Panels

__all__ = [
    "blob_radius",
    "recirculation_length",
    "separation_angles",
    "velocity",
    "vorticity",
]


_CHUNK = 8192


def _points(p, name="points") -> np.ndarray:
    a = np.asarray(p, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 2 or not np.all(np.isfinite(a)):
        raise ConfigError(name, "allowed: an (m, 2) array of finite coordinates")
    return np.ascontiguousarray(a)


def velocity(
    points,
    x,
    gamma,
    sigma: float,
    core: str = "gaussian-2",
    panels: Panels | None = None,
    g=None,
    stream=(0.0, 0.0),
    tol: float = 1e-8,
) -> np.ndarray:
    r"""Velocity (3-14) at ``points``.

    .. math::
        u(x) = U_r + \sum_k g_k\int_k K(x - y)\,dl_y
               + \sum_j \Gamma_j K_\varepsilon(x - x_j)

    Parameters
    ----------
    points : array_like, shape (m, 2)
    x, gamma : array_like
        Vortex positions ``(n, 2)`` and circulations ``(n,)``.
    sigma : float
        Core radius :math:`\varepsilon` of the registered ``core``.
    panels, g : Panels and array_like, optional
        The body and its bound sheet density (one value per panel).
    stream : array_like, shape (2,)
        Free stream relative to the body, :math:`U_r`.
    tol : float
        Relative tolerance of the fast sums.

    Returns
    -------
    ndarray, shape (m, 2)
    """
    pts = _points(points)
    xs = np.ascontiguousarray(np.asarray(x, dtype=np.float64).reshape(-1, 2))
    gs = np.ascontiguousarray(np.asarray(gamma, dtype=np.float64).reshape(-1))
    u = np.tile(np.asarray(stream, dtype=np.float64).reshape(2), (len(pts), 1))
    if len(xs):
        u += biot_savart(xs, gs, sigma, targets=pts, core=core, tol=tol)
    if panels is not None:
        if g is None:
            raise ConfigError("g", "the bound sheet is needed with panels")
        u += panels.sheet_velocity(np.asarray(g, dtype=np.float64), pts, tol)
    return u


def blob_radius(core: str, sigma: float) -> float:
    r"""Radius beyond which the core's vorticity blob is dropped from :func:`vorticity`.

    :math:`6\varepsilon` for the Gaussian cores (:math:`e^{-36}` relative);
    the algebraic blobs decay like :math:`r^{-4}` or faster, and
    :math:`20\varepsilon` leaves :math:`\le 6\cdot 10^{-6}` of the peak.
    """
    kind = cores.get(core, "core").kind
    return (6.0 if kind in (GAUSSIAN2, GAUSSIAN4) else 20.0) * float(sigma)


def vorticity(points, x, gamma, sigma: float, core: str = "gaussian-2") -> np.ndarray:
    r"""Vorticity of the regularized vortices at ``points``.

    .. math::
        \omega(x) = \sum_j \Gamma_j\,\zeta_\varepsilon(|x - x_j|)

    summed over the vortices within :func:`blob_radius`.
    """
    pts = _points(points)
    xs = np.ascontiguousarray(np.asarray(x, dtype=np.float64).reshape(-1, 2))
    gs = np.asarray(gamma, dtype=np.float64).reshape(-1)
    if len(xs) == 0:
        return np.zeros(len(pts))
    c = cores.get(core, "core")
    out = np.empty(len(pts))
    # in chunks of targets: the pair list of a fine image grid would not fit in memory
    for a in range(0, len(pts), _CHUNK):
        p = pts[a : a + _CHUNK]
        nl = NeighbourList(p, blob_radius(core, sigma), sources=xs)
        rows = np.repeat(np.arange(len(p)), np.diff(nl.offsets))
        w = gs[nl.indices] * c.zeta(nl.rij, sigma)
        out[a : a + len(p)] = np.bincount(rows, weights=w, minlength=len(p))
    return out


def _zeros(s, f):
    """Positions where the sampled ``f(s)`` changes sign, by linear interpolation."""
    k = np.nonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0)[0]
    return s[k] - f[k] * (s[k + 1] - s[k]) / (f[k + 1] - f[k])


def separation_angles(theta, omega_wall, flow_angle: float = 0.0) -> tuple[float, float]:
    r"""Separation angles on the two sides of a circular body, in degrees from the front.

    The wall shear is :math:`\tau_w = \mu\,\omega_w`; attached flow leaves the
    front stagnation point with wall vorticity of one sign on each side, and
    separation is where it first changes sign going downstream. The angle
    :math:`\phi` is measured from the front stagnation point
    (:math:`\phi = 180^\circ - \theta_s` if :math:`\theta_s` is counted from
    the rear).

    Parameters
    ----------
    theta : array_like
        Polar angles of the wall samples about the body centre [rad].
    omega_wall : array_like
        Wall vorticity at those angles.
    flow_angle : float
        Direction of the free stream [rad]; the front is at ``flow_angle + π``.

    Returns
    -------
    upper, lower : float
        :math:`\phi` on the side of positive and negative :math:`y` (relative
        to the stream), NaN where the wall vorticity keeps its sign (no
        separation).
    """
    th = np.asarray(theta, dtype=np.float64).reshape(-1)
    om = np.asarray(omega_wall, dtype=np.float64).reshape(-1)
    if len(th) != len(om) or len(th) < 8:
        raise ConfigError("omega_wall", "allowed: one value per wall sample, at least 8")
    # angle from the front, positive towards the upper side, in (-pi, pi]
    phi = np.angle(np.exp(1j * (math.pi - (th - flow_angle))))
    order = np.argsort(phi)
    phi, om = phi[order], om[order]
    out = []
    for side in (1.0, -1.0):
        m = side * phi >= 0.0
        s, f = side * phi[m], om[m]
        o = np.argsort(s)
        s, f = s[o], f[o]
        # skip the stagnation point itself: its sign change is within the first samples
        start = np.searchsorted(s, math.radians(10.0))
        z = _zeros(s[start:], f[start:])
        out.append(math.degrees(z[0]) if len(z) else math.nan)
    return out[0], out[1]


def recirculation_length(s, u, rear: float = 0.5) -> float:
    r"""Length of the recirculation region behind a body, from the axis velocity.

    :math:`L_r = s_0 - s_{rear}` with :math:`s_0` the first point behind the
    body where the streamwise velocity on the wake axis turns from reverse
    (:math:`u < 0`) to forward flow; 0 if there is no reverse flow.

    Parameters
    ----------
    s : array_like
        Increasing distances from the body centre along the wake axis.
    u : array_like
        Streamwise velocity there.
    rear : float
        Distance of the rear point of the body from its centre (R for a circle).
    """
    s = np.asarray(s, dtype=np.float64).reshape(-1)
    u = np.asarray(u, dtype=np.float64).reshape(-1)
    if len(s) != len(u) or len(s) < 2 or np.any(np.diff(s) <= 0):
        raise ConfigError("s", "allowed: increasing axis positions, one per velocity sample")
    neg = np.nonzero(u < 0.0)[0]
    if len(neg) == 0:
        return 0.0
    k = neg[0] + np.argmax(u[neg[0] :] >= 0.0)
    if u[k] < 0.0:
        return math.nan  # reverse flow up to the end of the samples
    s0 = s[k - 1] - u[k - 1] * (s[k] - s[k - 1]) / (u[k] - u[k - 1])
    return float(s0 - rear)
