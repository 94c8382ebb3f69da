r"""The regularized point-vortex model (2-32) in the plane and in a disk (2-35).

Particles :math:`x_i \in \mathbb{R}^2` carry signed circulations
:math:`\Gamma_i` (the paper's (2-31)–(2-32) take :math:`\Gamma_i = 1/N`) and
move with

.. math::
    \dot x_i = \sum_{j \ne i} \Gamma_j\, K_\varepsilon(x_i - x_j), \qquad
    K_\varepsilon(x) = \frac{q(|x|)}{2\pi |x|^2}(-x_2,\ x_1), \quad (2-32)

with a core :math:`q` from :mod:`sphvortex.core.vortex_cores`
(``eps = 0``: the singular :math:`K` of (2-29), i.e. (2-31)). The system is
Hamiltonian, :math:`\Gamma_i \dot x_i = \partial H/\partial y_i`,
:math:`\Gamma_i \dot y_i = -\partial H/\partial x_i`, with the interaction
energy

.. math::
    H = \frac12 \sum_{i \ne j} \Gamma_i \Gamma_j\, G_\varepsilon(r_{ij}),
    \qquad G_\varepsilon \to g = -\frac{1}{2\pi}\log r \quad (2-30),

which is the kinetic energy :math:`\frac12\int\psi\omega` without the
(infinite or constant) self-energies. Besides :math:`H`, the plane flow
conserves the circulation :math:`\sum_i\Gamma_i`, the linear impulse
:math:`\sum_i \Gamma_i x_i` and the angular impulse
:math:`\sum_i \Gamma_i |x_i|^2`, for any radial core.

**Disk.** In the disk :math:`\Omega = \{|x| < R\}` the kernel is
:math:`K_\Omega = \nabla^\perp g_\Omega` (2-35) with the Dirichlet Green's
function built from the image :math:`x^* = R^2 x/|x|^2` of circulation
:math:`-\Gamma`,

.. math::
    g_\Omega(x, y) = g(x - y) - g(\rho(x, y)), \qquad
    \rho(x, y)^2 = \frac{|x - y^*|^2 |y|^2}{R^2}
        = |x - y|^2 + \frac{(R^2 - |x|^2)(R^2 - |y|^2)}{R^2},

which is symmetric in :math:`x, y` and equals :math:`|x - y|` on the wall.
The image term is regularized through this symmetric distance,
:math:`g(\rho) \to G_\varepsilon(\rho)`, giving the velocity

.. math::
    \dot x_i = \sum_{j \ne i} \Gamma_j K_\varepsilon(x_i - x_j)
        - \sum_j \Gamma_j\, \frac{q(\rho_{ij})}{2\pi\rho_{ij}^2}
          \Big(\frac{|x_j|^2}{R^2} x_i - x_j\Big)^\perp,
    \qquad v^\perp = (-v_2, v_1),

where :math:`j = i` is the self-image (Robin) term. Because
:math:`\rho_{ij} = r_{ij}` on the wall, the normal velocity vanishes there
for every core, and the system stays Hamiltonian with

.. math::
    H_\Omega = \frac12 \sum_{i \ne j} \Gamma_i\Gamma_j G_\varepsilon(r_{ij})
        - \frac12 \sum_{i, j} \Gamma_i\Gamma_j G_\varepsilon(\rho_{ij}).

:math:`H_\Omega` (its :math:`i = j` terms are the Robin, self-image,
energies), the circulation and the angular impulse are conserved; the
linear impulse is not (the wall exchanges momentum with the fluid), and is
reported as a non-invariant. A single vortex at radius :math:`r_0` orbits
at the angular velocity
:math:`\Omega = \Gamma\,q(\rho_0/\varepsilon)/(2\pi(R^2 - r_0^2))`,
:math:`\rho_0 = (R^2 - r_0^2)/R`, i.e. with the speed
:math:`\Gamma r_0/(2\pi(R^2 - r_0^2))` induced by its image at
:math:`R^2/r_0` when the core is small.

Pair sums are direct, :math:`O(N^2)`, compiled with numba and parallel over
targets (``prange``), each target summing its sources in index order, so
the result does not depend on the thread count.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..core.model import Model
from ..core.parallel import SERIAL_PAIRS, prange_loop
from ..core.vortex_cores import core_blob, core_factor, core_stream, cores
from ..errors import ConfigError, SimulationError

_INV2PI = 1.0 / (2.0 * math.pi)
_INV4PI = 1.0 / (4.0 * math.pi)

DOMAINS = ("plane", "disk")


@nb.njit(cache=True)
def _kfac(kind, r2, eps):
    r"""Velocity factor :math:`q/(2\pi r^2)` of (2-32); :math:`1/(2\pi r^2)` (2-29) at eps 0."""
    # eps = 0 is the singular kernel of (2-29); coincident singular vortices
    # exert no force on each other (the only finite, antisymmetric choice)
    if eps > 0.0:
        return core_factor(kind, r2, eps)
    if r2 > 0.0:
        return _INV2PI / r2
    return 0.0


@nb.njit(cache=True)
def _gfun(kind, r2, eps):
    r"""Pair energy :math:`G_\varepsilon(r)`; :math:`g = -\ln(r)/(2\pi)` of (2-30) if eps = 0."""
    if eps > 0.0:
        return core_stream(kind, r2, eps)
    if r2 > 0.0:
        return -_INV4PI * math.log(r2)
    return math.inf


@nb.njit(cache=True)
def _induced_one(kind, xi, yi, xs, gs, eps, radius, skip):
    r"""Velocity (2-32) at the point ``(xi, yi)`` from the sources ``(xs, gs)``.

    ``radius > 0`` adds the image terms of :math:`K_\Omega` (2-35); source
    ``skip`` (-1: none) is left out of the direct sum, not of the images.
    """
    rw2 = radius * radius
    ai = xi * xi + yi * yi
    ux = 0.0
    uy = 0.0
    for j in range(xs.shape[0]):
        xj = xs[j, 0]
        yj = xs[j, 1]
        xij = xi - xj
        yij = yi - yj
        r2 = xij * xij + yij * yij
        if j != skip:
            f = gs[j] * _kfac(kind, r2, eps)
            ux -= f * yij
            uy += f * xij
        if radius > 0.0:
            aj = xj * xj + yj * yj
            rho2 = r2 + (rw2 - ai) * (rw2 - aj) / rw2
            c = aj / rw2
            wx = c * xi - xj
            wy = c * yi - yj
            f = gs[j] * _kfac(kind, rho2, eps)
            ux += f * wy
            uy -= f * wx
    return ux, uy


@nb.njit(cache=True)
def _energy_one(kind, i, x, g, eps, radius):
    """``sum_{j!=i} G_j G(r_ij) - sum_j G_j G(rho_ij)`` (images only if radius > 0)."""
    rw2 = radius * radius
    xi = x[i, 0]
    yi = x[i, 1]
    ai = xi * xi + yi * yi
    e = 0.0
    for j in range(x.shape[0]):
        xij = xi - x[j, 0]
        yij = yi - x[j, 1]
        r2 = xij * xij + yij * yij
        if j != i:
            e += g[j] * _gfun(kind, r2, eps)
        if radius > 0.0:
            aj = x[j, 0] * x[j, 0] + x[j, 1] * x[j, 1]
            rho2 = r2 + (rw2 - ai) * (rw2 - aj) / rw2
            e -= g[j] * _gfun(kind, rho2, eps)
    return e


@nb.njit(cache=True)
def _rate_one(kind, i, x, g, eps, radius):
    """Fastest local rotation rate at particle ``i`` (pair orbits, smoothed vorticity / 2)."""
    rw2 = radius * radius
    e2 = eps * eps
    xi = x[i, 0]
    yi = x[i, 1]
    ai = xi * xi + yi * yi
    gi = abs(g[i])
    rmax = 0.0
    w = 0.0
    for j in range(x.shape[0]):
        xij = xi - x[j, 0]
        yij = yi - x[j, 1]
        r2 = xij * xij + yij * yij
        gj = abs(g[j])
        # coincident singular vortices exert no force (see _kfac), so they
        # impose no rate either; skipping them keeps dt finite at t = 0 of
        # a random walk started from a point
        if j != i and r2 + e2 > 0.0:
            # angular velocity of the two-vortex orbit, (|G_i| + |G_j|)/(2 pi d^2)
            rmax = max(rmax, (gi + gj) * _INV2PI / (r2 + e2))
            if eps > 0.0:
                w += gj * abs(core_blob(kind, r2, eps))
        if radius > 0.0:
            aj = x[j, 0] * x[j, 0] + x[j, 1] * x[j, 1]
            rho2 = r2 + (rw2 - ai) * (rw2 - aj) / rw2
            if rho2 + e2 > 0.0:
                rmax = max(rmax, (gi + gj) * _INV2PI / (rho2 + e2))
    return max(rmax, 0.5 * w)


# Threaded for large problems, serial for small ones (SERIAL_PAIRS): one
# source compiled both ways gives the same bits (core.parallel.PrangeLoop;
# tests/test_point_vortex.py checks it).
@prange_loop
def _induced_loop(kind, xt, xs, gs, eps, radius, skip_self, u):
    for i in nb.prange(xt.shape[0]):
        ux, uy = _induced_one(kind, xt[i, 0], xt[i, 1], xs, gs, eps, radius, i if skip_self else -1)
        u[i, 0] = ux
        u[i, 1] = uy


@prange_loop
def _energy_loop(kind, x, g, eps, radius, out):
    for i in nb.prange(x.shape[0]):
        out[i] = _energy_one(kind, i, x, g, eps, radius)


@prange_loop
def _rates_loop(kind, x, g, eps, radius, out):
    for i in nb.prange(x.shape[0]):
        out[i] = _rate_one(kind, i, x, g, eps, radius)


def _induced(kind, xt, xs, gs, eps, radius, skip_self, u, parallel=None):
    """Velocity at targets ``xt`` from sources ``(xs, gs)`` into ``u``; see :func:`_induced_one`."""
    if parallel is None:
        parallel = xt.shape[0] * xs.shape[0] > SERIAL_PAIRS
    _induced_loop(parallel, kind, xt, xs, gs, eps, radius, skip_self, u)


def _pair_energy(kind, x, g, eps, radius, out, parallel=None):
    """Per-particle interaction energies into ``out`` (see :func:`_energy_one`)."""
    if parallel is None:
        parallel = x.shape[0] ** 2 > SERIAL_PAIRS
    _energy_loop(parallel, kind, x, g, eps, radius, out)


def _rates(kind, x, g, eps, radius, out, parallel=None):
    """Per-particle rotation rates into ``out`` (see :func:`_rate_one`)."""
    if parallel is None:
        parallel = x.shape[0] ** 2 > SERIAL_PAIRS
    _rates_loop(parallel, kind, x, g, eps, radius, out)


class PointVortex(Model):
    r"""Regularized point vortices (2-32), in the plane or in a disk (2-35).

    Parameters
    ----------
    integrator : str
        A first-order-system integrator (``"rk4"``, ``"euler"``).
    core : str
        Name in :data:`sphvortex.core.vortex_cores.cores` (default ``"gaussian-2"``).
    eps : float
        Core radius :math:`\varepsilon \ge 0`; 0 gives the singular point
        vortices of (2-31).
    domain : str
        ``"plane"`` or ``"disk"``.
    radius : float
        Disk radius :math:`R > 0` (ignored in the plane).

    Raises
    ------
    ConfigError
        For an unknown core or domain, or a value out of range.

    Notes
    -----
    ``state`` holds ``x`` (N, 2), ``gamma`` (N,) and ``id`` (N,) int64; only
    ``x`` is evolved. Set the particles with :meth:`set_particles`.
    """

    name = "point-vortex"
    parameters = {"core": "gaussian-2", "eps": 0.0, "domain": "plane", "radius": 1.0}
    evolved = ("x",)

    def __init__(self, integrator: str = "rk4", **params):
        super().__init__(integrator, **params)
        p = self.params
        self.core = cores.get(p["core"], "core")
        if p["domain"] not in DOMAINS:
            raise ConfigError("domain", f"unknown domain {p['domain']!r}; allowed: plane, disk")
        self.eps = _number(p["eps"], "eps", 0.0, "a number with 0 <= x < inf")
        self.disk = p["domain"] == "disk"
        self.radius = float("nan")
        if self.disk:
            self.radius = _number(p["radius"], "radius", 0.0, "a number with 0 < x < inf", True)
        self.state = {
            "x": np.zeros((0, 2)),
            "gamma": np.zeros(0),
            "id": np.zeros(0, dtype=np.int64),
        }

    # ---- set-up ----------------------------------------------------------
    def set_particles(self, x, gamma, ids=None) -> None:
        r"""Set positions, circulations :math:`\Gamma_i` and ids.

        Parameters
        ----------
        x : array_like, shape (N, 2)
            Positions; inside :math:`|x| < R` for the disk.
        gamma : array_like, shape (N,) or scalar
            Circulations (the paper's :math:`1/N` is ``gamma=1/N``).
        ids : array_like of int, optional
            Unique non-negative global ids (default ``0..N-1``); the random
            walk of :mod:`.random_vortex` is keyed by them.

        Raises
        ------
        ConfigError
            For bad shapes, non-finite values, duplicate ids or vortices
            outside the disk.
        """
        # private writable copies: a read-only view (np.broadcast_to) would be a
        # different numba type and compile every kernel a second time
        x = np.array(x, dtype=np.float64, order="C", copy=True)
        if x.ndim != 2 or x.shape[1] != 2:
            raise ConfigError("x", f"got shape {x.shape}; allowed: (N, 2)")
        try:
            gamma = np.array(np.broadcast_to(gamma, (len(x),)), dtype=np.float64, copy=True)
        except ValueError:
            raise ConfigError(
                "gamma", f"got shape {np.shape(gamma)}; allowed: a scalar or ({len(x)},)"
            ) from None
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(gamma))):
            raise ConfigError("x", "positions and circulations must be finite")
        ids = np.arange(len(x), dtype=np.int64) if ids is None else np.asarray(ids)
        if ids.shape != (len(x),) or ids.dtype.kind not in "iu" or (len(ids) and ids.min() < 0):
            raise ConfigError("ids", f"allowed: {len(x)} non-negative integers")
        if len(np.unique(ids)) != len(ids):
            raise ConfigError("ids", "particle ids must be unique")
        if self.disk and len(x) and np.max(np.sum(x * x, axis=1)) >= self.radius**2:
            raise ConfigError("x", f"allowed: every vortex inside |x| < R = {self.radius}")
        self.state = {"x": x, "gamma": gamma, "id": np.ascontiguousarray(ids, dtype=np.int64)}

    # ---- physics -----------------------------------------------------------
    @property
    def _r(self) -> float:
        # the kernels read radius 0 as "no wall"
        return self.radius if self.disk else 0.0

    def velocity(self, x=None, gamma=None) -> np.ndarray:
        r"""Velocity :math:`\dot x_i` of (2-32), with the images of (2-35) in the disk.

        .. math::
            \dot x_i = \sum_{j \ne i} \Gamma_j K_\varepsilon(x_i - x_j)
            \;\Big[- \sum_j \Gamma_j \frac{q(\rho_{ij})}{2\pi\rho_{ij}^2}
            \Big(\frac{|x_j|^2}{R^2} x_i - x_j\Big)^\perp\Big]_{\text{disk}}

        Parameters
        ----------
        x, gamma : ndarray, optional
            Positions (N, 2) and circulations (N,); default: the current state.

        Returns
        -------
        ndarray, shape (N, 2)
        """
        x = self.state["x"] if x is None else np.ascontiguousarray(x, dtype=np.float64)
        gamma = self.state["gamma"] if gamma is None else np.ascontiguousarray(gamma, np.float64)
        u = np.empty_like(x)
        _induced(self.core.kind, x, x, gamma, self.eps, self._r, True, u)
        return u

    def velocity_at(self, points) -> np.ndarray:
        r"""Velocity field :math:`u_\varepsilon(p) = \sum_j \Gamma_j K_\varepsilon(p - x_j)`.

        The field of (2-32), plus the images of (2-35) in the disk, at
        arbitrary points, every vortex counted
        (a point on a vortex gets its :math:`K_\varepsilon(0) = 0`).

        Parameters
        ----------
        points : array_like, shape (M, 2)

        Returns
        -------
        ndarray, shape (M, 2)
        """
        p = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 2)
        u = np.empty_like(p)
        _induced(
            self.core.kind, p, self.state["x"], self.state["gamma"], self.eps, self._r, False, u
        )
        return u

    def rhs(self, t, state):
        """``{"x": velocity}`` of (2-32) for the integrator."""
        return {"x": self.velocity(state["x"], state["gamma"])}

    def step(self, t: float, dt: float, step: int) -> None:
        """One integrator step; in the disk a vortex that crossed the wall is an error.

        Raises
        ------
        SimulationError
            If a vortex ends the step on or outside :math:`|x| = R` (the time
            step was too large for the flow near the wall).
        """
        super().step(t, dt, step)
        if self.disk:
            r2 = np.sum(self.state["x"] ** 2, axis=1)
            if len(r2) and r2.max() >= self.radius**2:
                i = int(np.argmax(r2))
                raise SimulationError(
                    f"vortex id {int(self.state['id'][i])} left the disk (|x| = "
                    f"{math.sqrt(r2[i]):.6g} >= R = {self.radius:g}) at step {step + 1}; "
                    "reduce --cfl or --dt"
                )

    def stable_dt(self, t: float) -> float:
        r"""Inverse of the fastest local rotation rate: one radian per step at CFL 1.

        The rate at particle :math:`i` is the larger of the two-vortex orbit
        rate :math:`\max_j (|\Gamma_i| + |\Gamma_j|)/(2\pi(r_{ij}^2 + \varepsilon^2))`
        (images included) and half the smoothed vorticity of the others,
        :math:`\frac12\sum_{j\ne i} |\Gamma_j \zeta_\varepsilon(r_{ij})|`, the rigid
        rotation rate of a vortex patch. RK4 is stable up to about 2.8
        radians per step.
        """
        x, g = self.state["x"], self.state["gamma"]
        if len(x) == 0:
            return np.inf
        out = np.empty(len(x))
        _rates(self.core.kind, x, g, self.eps, self._r, out)
        m = float(out.max())
        return 1.0 / m if m > 0.0 else np.inf

    # ---- observation ---------------------------------------------------------
    def hamiltonian(self) -> float:
        r"""Interaction energy :math:`H` (plane) or :math:`H_\Omega` (disk).

        .. math::
            H = \frac12 \sum_{i \ne j} \Gamma_i \Gamma_j G_\varepsilon(r_{ij})
            \;\Big[- \frac12 \sum_{i, j} \Gamma_i\Gamma_j G_\varepsilon(\rho_{ij})
            \Big]_{\text{disk}},

        with :math:`G_\varepsilon` the core's regularized Green's function
        (the exponential-integral form for the Gaussian cores) and the
        :math:`i = j` image terms the Robin (self-image) energy of each
        vortex. :math:`\Gamma_i \dot x_i = \partial H/\partial y_i`,
        :math:`\Gamma_i \dot y_i = -\partial H/\partial x_i`.
        """
        x, g = self.state["x"], self.state["gamma"]
        out = np.empty(len(x))
        _pair_energy(self.core.kind, x, g, self.eps, self._r, out)
        return 0.5 * float(np.sum(g * out))

    @property
    def invariants(self) -> tuple[str, ...]:
        """The diagnostics keys that the exact flow conserves."""
        if self.disk:
            return ("circulation", "angular_impulse", "hamiltonian")
        return ("circulation", "impulse_x", "impulse_y", "angular_impulse", "hamiltonian")

    def diagnostics(self, t: float) -> dict[str, float]:
        r"""Invariants and vorticity moments (the same columns in both domains).

        ``circulation`` :math:`\sum_i\Gamma_i`, ``impulse_x``, ``impulse_y``
        :math:`\sum_i\Gamma_i x_i`, ``angular_impulse``
        :math:`\sum_i\Gamma_i|x_i|^2`, ``hamiltonian`` (:meth:`hamiltonian`),
        then the moments ``moment_x``, ``moment_y`` (the impulse again, under
        the vortex method's names) and ``moment_xx``, ``moment_xy``, ``moment_yy``
        (:math:`\sum_i\Gamma_i x_i x_i^T`, not conserved). In the disk the
        linear impulse is reported but is not an invariant (see
        :attr:`invariants`): the wall exchanges momentum with the fluid.
        """
        x, g = self.state["x"], self.state["gamma"]
        mxx = float(np.sum(g * x[:, 0] ** 2))
        myy = float(np.sum(g * x[:, 1] ** 2))
        return {
            "circulation": float(np.sum(g)),
            "impulse_x": float(np.sum(g * x[:, 0])),
            "impulse_y": float(np.sum(g * x[:, 1])),
            "angular_impulse": mxx + myy,
            "hamiltonian": self.hamiltonian(),
            "moment_x": float(np.sum(g * x[:, 0])),
            "moment_y": float(np.sum(g * x[:, 1])),
            "moment_xx": mxx,
            "moment_xy": float(np.sum(g * x[:, 0] * x[:, 1])),
            "moment_yy": myy,
        }

    def snapshot(self):
        """``particles``: ``x``, ``gamma``, ``id`` and the velocity ``u``."""
        s = self.state
        return {
            "particles": {"x": s["x"], "gamma": s["gamma"], "id": s["id"], "u": self.velocity()}
        }


def _number(value, name: str, low: float, allowed: str, low_open: bool = False) -> float:
    """``value`` as a finite float >= ``low`` (> if ``low_open``), else :class:`ConfigError`."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = math.nan
    if isinstance(value, bool) or not math.isfinite(v) or v < low or (low_open and v == low):
        raise ConfigError(name, f"got {value!r}; allowed: {allowed}")
    return v


def ring_patch(radius: float, h: float, center=(0.0, 0.0)):
    r"""Concentric-ring discretization of the disk :math:`|x - c| < R` with spacing ``h``.

    Ring :math:`k = 1..M` (:math:`M = \lceil R/h\rceil`) covers
    :math:`(k-1)R/M < r < kR/M`; its particles sit on the radius
    :math:`r_k = R\sqrt{((k-1)^2 + k^2)/2}/M` that keeps the ring's second
    moment, and the innermost cell is one particle at the centre. Each
    particle gets the area of its cell, so the areas sum to :math:`\pi R^2`
    exactly, and the second moment :math:`\int |x-c|^2` is exact but for the
    central cell's share, a relative :math:`(h/R)^4`.

    Returns
    -------
    x : ndarray, shape (N, 2)
    area : ndarray, shape (N,)
    """
    m = max(1, math.ceil(radius / h - 1e-9))
    dr = radius / m
    pts = [np.zeros((1, 2))]
    areas = [np.array([math.pi * dr * dr])]
    for k in range(2, m + 1):
        rk = dr * math.sqrt(0.5 * ((k - 1) ** 2 + k**2))
        nk = max(6, round(2.0 * math.pi * rk / dr))
        # alternate the rings' phase so neighbouring rings do not align radially
        th = 2.0 * math.pi * (np.arange(nk) + 0.5 * (k % 2)) / nk
        pts.append(np.column_stack((rk * np.cos(th), rk * np.sin(th))))
        areas.append(np.full(nk, math.pi * dr * dr * (2 * k - 1) / nk))
    x = np.concatenate(pts) + np.asarray(center, dtype=np.float64)
    return x, np.concatenate(areas)
