r"""The N-particle Vlasov system (2-9) and its empirical measure (2-10).

Theorem 1 of the paper (Dobrušin 1979; Braun & Hepp 1977; Neunzert 1984)
concerns the mean-field particle system

.. math::
    \dot x_i = v_i,\qquad
    \dot v_i = -\frac1N \sum_{j \ne i} \nabla\varphi(x_i - x_j),
    \qquad i = 1, \dots, N, \tag{2-9}

for a smooth even pair potential :math:`\varphi` (force kernel
:math:`K = -\nabla\varphi`, (2-8)), and its empirical measure

.. math::
    \mu_N(dx, dv; t) = \frac1N \sum_{i=1}^N
        \delta(x - x_i(t))\,\delta(v - v_i(t))\,dx\,dv. \tag{2-10}

The theorem says that :math:`\langle\mu_N(t), g\rangle \to \langle f(t), g\rangle`
for bounded continuous :math:`g` whenever it holds at :math:`t = 0` (2-11),
(2-12), with :math:`f` the solution of the Vlasov equation (2-3), (2-7).

Potentials
----------
A potential is radial, :math:`\varphi(x) = \phi(|x|)`, with an amplitude
:math:`A` and a length :math:`s`. It is a numba function
``func(r2, A, s) -> (phi, g)`` of the squared distance :math:`r^2` returning
:math:`\phi(r)` and :math:`g = \phi'(r)/r`, so that
:math:`\nabla\varphi(x) = g\,x`. Registered (``potentials``):

``gaussian``
    :math:`\varphi = A\,e^{-|x|^2/(2s^2)}` (repulsive for :math:`A > 0`).
``plummer``
    :math:`\varphi = A\,(|x|^2 + s^2)^{-1/2}`, the softened Coulomb /
    gravitational potential (:math:`A < 0` attractive).
``harmonic``
    :math:`\varphi = A\,|x|^2/(2s^2)`; then (2-9) is linear and each
    :math:`x_i - \bar x` oscillates with :math:`\omega^2 = A/s^2`, an exact
    solution used in the tests.

A user potential is any ``@numba.njit`` function with that signature, wrapped in
:class:`Potential` and either passed directly (``Vlasov(..., potential=p)``)
or registered by name::

    @numba.njit(cache=True)
    def lorentzian(r2, a, s):
        q = 1.0 / (1.0 + r2 / (s * s))
        return a * q, -2.0 * a * q * q / (s * s)

    register_potential("lorentzian", lorentzian, "A / (1 + |x|^2/s^2)")

It must be even and smooth (:math:`g` bounded at :math:`r = 0`).

Test functions
--------------
:math:`\langle\mu_N, g\rangle = \sum_i w_i\, g(x_i, v_i)` (with
:math:`w_i = 1/N`, (2-10)) for the named test functions of
``test_functions``: numpy functions ``g(x, v) -> (N,)`` of the ``(N, d)``
arrays, :math:`x_1, v_1` denoting first components.

* ``one``: :math:`1` (total weight); ``x``, ``v``: :math:`x_1`, :math:`v_1`;
  ``x2``, ``v2``: :math:`|x|^2`, :math:`|v|^2` (moments, for monitoring);
* ``cos_x``, ``sin_x``, ``cos_2x``, ``sin_2x``: :math:`\cos x_1`, ...,
  :math:`\sin 2x_1`; ``cos_v``, ``sin_v``: :math:`\cos v_1`, :math:`\sin v_1`;
* ``cos_xv``, ``sin_xv``: :math:`\cos(x_1 + v_1)`, :math:`\sin(x_1 + v_1)`;
* ``gauss_x``, ``gauss_v``, ``gauss_xv``: :math:`e^{-|x|^2/2}`,
  :math:`e^{-|v|^2/2}`, :math:`e^{-(|x|^2 + |v|^2)/2}`.

Only the bounded ones (``BOUNDED_TEST_FUNCTIONS``) are test functions in the
sense of Theorem 1. Add one with ``test_functions.register("name")(g)``.

Ensembles
---------
One model can hold several independent systems (``offsets``): particles
``offsets[k]:offsets[k+1]`` form system ``k`` and interact only among
themselves, each with its own :math:`1/N_k`. Studies over ``N`` and seeds
advance them all with one time step.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numba as nb
import numpy as np
from scipy.special import ndtri

from ..core.model import Model
from ..core.parallel import SERIAL_PAIRS, prange_loop
from ..errors import ConfigError
from ..registry import Registry

# ---------------------------------------------------------------- potentials


@dataclass(frozen=True)
class Potential:
    r"""A radial pair potential :math:`\varphi(x) = \phi(|x|)` for (2-9).

    Parameters
    ----------
    name : str
        Name (for messages and the registry).
    func : numba dispatcher
        ``func(r2, A, s) -> (phi, g)`` with :math:`g = \phi'(r)/r`, so
        :math:`\nabla\varphi(x) = g\,x`; must be ``@numba.njit``.
    doc : str
        One-line description with the formula.
    """

    name: str
    func: Callable
    doc: str = ""


potentials = Registry("potential")


def register_potential(name: str, func: Callable, doc: str = "") -> Potential:
    """Register the numba potential ``func(r2, A, s) -> (phi, phi'(r)/r)`` as ``name``."""
    if not hasattr(func, "py_func"):
        raise TypeError(f"potential '{name}' must be a @numba.njit function")
    pot = Potential(name, func, doc)
    potentials.register(name)(pot)
    return pot


@nb.njit(cache=True)
def gaussian_potential(r2, a, s):
    r""":math:`A e^{-r^2/(2s^2)}` and :math:`\phi'/r = -A e^{-r^2/(2s^2)}/s^2`."""
    e = a * math.exp(-0.5 * r2 / (s * s))
    return e, -e / (s * s)


@nb.njit(cache=True)
def plummer_potential(r2, a, s):
    r""":math:`A (r^2 + s^2)^{-1/2}` and :math:`\phi'/r = -A (r^2 + s^2)^{-3/2}`."""
    q = 1.0 / math.sqrt(r2 + s * s)
    return a * q, -a * q * q * q


@nb.njit(cache=True)
def harmonic_potential(r2, a, s):
    r""":math:`A r^2/(2s^2)` and :math:`\phi'/r = A/s^2`."""
    k = a / (s * s)
    return 0.5 * k * r2, k


register_potential("gaussian", gaussian_potential, "A exp(-|x|^2/(2 s^2))")
register_potential("plummer", plummer_potential, "A (|x|^2 + s^2)^(-1/2)")
register_potential("harmonic", harmonic_potential, "A |x|^2/(2 s^2)")


# numba keys a cache entry on a function argument's address, which changes with
# every process (numba issue #6284), so a loop taking the potential as an
# argument recompiles each run. The built-in potentials are therefore called by
# number (the loop then takes ``func=None`` and stays cached); user potentials
# go through the argument, compiled once per process.
_POTENTIAL_IDS = {gaussian_potential: 0, plummer_potential: 1, harmonic_potential: 2}


@nb.njit(cache=True, inline="always")
def _potential(pid, func, r2, a, s):
    """``(phi, phi'/r)`` of built-in potential ``pid``, or of ``func`` when it is not ``None``."""
    if func is None:
        if pid == 0:
            return gaussian_potential(r2, a, s)
        if pid == 1:
            return plummer_potential(r2, a, s)
        return harmonic_potential(r2, a, s)
    else:
        return func(r2, a, s)


def curvature_bound(potential: Potential, amplitude: float, scale: float) -> float:
    r"""Largest Hessian eigenvalue :math:`\kappa` of :math:`\varphi` in modulus, sampled.

    The Hessian of :math:`\phi(|x|)` has the eigenvalues :math:`g = \phi'/r`
    (transverse) and :math:`\phi'' = g + r\,g'(r)` (radial); both are
    sampled on :math:`r \in [0, 20 s]` (:math:`g'` by central differences),
    which resolves any potential varying on the scale :math:`s`.
    """
    r = np.linspace(0.0, 20.0 * scale, 4001)
    g = np.array([potential.func(float(q * q), amplitude, scale)[1] for q in r])
    radial = g + r * np.gradient(g, r)
    return float(np.max(np.abs(np.concatenate([g, radial]))))


def get_potential(potential) -> Potential:
    """A :class:`Potential` from a registered name or a :class:`Potential`."""
    if isinstance(potential, Potential):
        if not hasattr(potential.func, "py_func"):
            raise ConfigError(
                "potential", f"'{potential.name}': func must be a @numba.njit function"
            )
        return potential
    return potentials.get(potential, "potential")


# ------------------------------------------------------------ test functions

test_functions = Registry("test function")


def _x1(x):
    return x[:, 0]


_TEST_FUNCTIONS = {
    "one": lambda x, v: np.ones(len(x)),
    "x": lambda x, v: _x1(x).copy(),
    "v": lambda x, v: _x1(v).copy(),
    "x2": lambda x, v: np.sum(x * x, axis=1),
    "v2": lambda x, v: np.sum(v * v, axis=1),
    "cos_x": lambda x, v: np.cos(_x1(x)),
    "sin_x": lambda x, v: np.sin(_x1(x)),
    "cos_2x": lambda x, v: np.cos(2.0 * _x1(x)),
    "sin_2x": lambda x, v: np.sin(2.0 * _x1(x)),
    "cos_v": lambda x, v: np.cos(_x1(v)),
    "sin_v": lambda x, v: np.sin(_x1(v)),
    "cos_xv": lambda x, v: np.cos(_x1(x) + _x1(v)),
    "sin_xv": lambda x, v: np.sin(_x1(x) + _x1(v)),
    "gauss_x": lambda x, v: np.exp(-0.5 * np.sum(x * x, axis=1)),
    "gauss_v": lambda x, v: np.exp(-0.5 * np.sum(v * v, axis=1)),
    "gauss_xv": lambda x, v: np.exp(-0.5 * (np.sum(x * x, axis=1) + np.sum(v * v, axis=1))),
}
for _name, _g in _TEST_FUNCTIONS.items():
    test_functions.register(_name)(_g)

#: The bounded test functions (Theorem 1 needs bounded continuous g).
BOUNDED_TEST_FUNCTIONS = (
    "cos_x",
    "sin_x",
    "cos_2x",
    "sin_2x",
    "cos_v",
    "sin_v",
    "cos_xv",
    "sin_xv",
    "gauss_x",
    "gauss_v",
    "gauss_xv",
)


def group_offsets(offsets, n: int) -> np.ndarray:
    """Validated group boundaries: ``[0, n]`` for ``None``, else increasing from 0 to ``n``."""
    if offsets is None:
        return np.array([0, n], dtype=np.int64)
    off = np.asarray(offsets, dtype=np.int64)
    if off.ndim != 1 or off.size < 2 or off[0] != 0 or off[-1] != n or np.any(np.diff(off) <= 0):
        raise ConfigError("offsets", f"got {offsets!r}; allowed: increasing strictly from 0 to {n}")
    return np.ascontiguousarray(off)


def pairing(x, v, weights, offsets, names) -> dict[str, np.ndarray]:
    r"""Weak moments :math:`\langle\mu_N, g\rangle = \sum_i w_i g(x_i, v_i)` per group.

    Parameters
    ----------
    x, v : ndarray, shape (N, d)
        Positions and velocities.
    weights : ndarray, shape (N,)
        Particle weights :math:`w_i` (:math:`1/N` in (2-10)).
    offsets : ndarray of int
        Group boundaries.
    names : iterable of str or callable
        Test functions, by name in ``test_functions`` or as ``g(x, v)``.

    Returns
    -------
    dict of str -> ndarray, shape (n_groups,)
    """
    out = {}
    for g in names:
        func = g if callable(g) else test_functions.get(g, "observables")
        key = g if isinstance(g, str) else getattr(g, "__name__", "g")
        vals = weights * np.asarray(func(x, v), dtype=float)
        out[key] = np.add.reduceat(vals, offsets[:-1])
    return out


class ParticleGroups:
    """Ensembles of the mean-field particle models (:class:`Vlasov`, :class:`.SPHEuler`).

    Particles ``offsets[k]:offsets[k+1]`` form the independent system ``k``
    (see Ensembles above); positions are ``state["x"]``, shape ``(N, d)``.
    """

    def _set_groups(self, offsets, n: int) -> None:
        """Set ``offsets`` (validated), ``group`` (each particle's system) and ``parallel``."""
        self.offsets = group_offsets(offsets, n)
        sizes = np.diff(self.offsets)
        self.group = np.repeat(np.arange(sizes.size, dtype=np.int64), sizes)
        #: run the pair sums in a prange loop (``False``: serial; same bits)
        self.parallel = int(np.sum(sizes**2)) > SERIAL_PAIRS

    @property
    def dim(self) -> int:
        """Space dimension :math:`d`."""
        return self.state["x"].shape[1]

    @property
    def n_groups(self) -> int:
        """Number of independent systems."""
        return self.offsets.size - 1

    def group_slice(self, k: int) -> slice:
        """Particles of group ``k``."""
        return slice(int(self.offsets[k]), int(self.offsets[k + 1]))


# ------------------------------------------------------------- pair sums


@nb.njit(cache=True, inline="always")
def _target_force(i, x, w, group, offsets, pid, func, amp, scale, rc2):
    r"""``(a_i, e_i)``: :math:`-\sum_{j\ne i} w_j\nabla\varphi(x_i - x_j)` and
    :math:`\sum_{j \ne i} w_j \varphi(x_i - x_j)` over the group of ``i``, in index order.

    Pairs with :math:`r^2 \ge` ``rc2`` are skipped.
    """
    dim = x.shape[1]
    grp = group[i]
    a0 = 0.0
    a1 = 0.0
    a2 = 0.0
    e = 0.0
    for j in range(offsets[grp], offsets[grp + 1]):
        if j == i:
            continue
        d0 = x[i, 0] - x[j, 0]
        d1 = 0.0
        d2 = 0.0
        r2 = d0 * d0
        if dim > 1:
            d1 = x[i, 1] - x[j, 1]
            r2 += d1 * d1
        if dim > 2:
            d2 = x[i, 2] - x[j, 2]
            r2 += d2 * d2
        if r2 >= rc2:
            continue
        phi, gfac = _potential(pid, func, r2, amp, scale)
        wj = w[j]
        e += wj * phi
        a0 -= wj * gfac * d0
        a1 -= wj * gfac * d1
        a2 -= wj * gfac * d2
    return a0, a1, a2, e


# Threaded for large ensembles, serial for small ones (see SERIAL_PAIRS):
# one source compiled both ways, the same bits (core.parallel.PrangeLoop).
@prange_loop
def _vlasov_forces(x, w, group, offsets, pid, func, amp, scale, rc2, acc, epot):
    """Accelerations of (2-9) and per-particle potentials (see :func:`_target_force`)."""
    dim = x.shape[1]
    for i in nb.prange(x.shape[0]):
        a0, a1, a2, e = _target_force(i, x, w, group, offsets, pid, func, amp, scale, rc2)
        acc[i, 0] = a0
        if dim > 1:
            acc[i, 1] = a1
        if dim > 2:
            acc[i, 2] = a2
        epot[i] = e


# ------------------------------------------------------------------ model


class Vlasov(ParticleGroups, Model):
    r"""The N-particle Vlasov system (2-9) with a smooth pair potential.

    With weights :math:`w_i` (:math:`1/N` in (2-9); a group's weights are
    :math:`1/N_k` by default)

    .. math::
        \dot x_i = v_i,\qquad
        \dot v_i = -\sum_{j \ne i} w_j\,\nabla\varphi(x_i - x_j).

    The system is Hamiltonian with the conserved energy and momentum

    .. math::
        E = \sum_i w_i \frac{|v_i|^2}{2}
            + \frac12 \sum_i \sum_{j \ne i} w_i w_j\, \varphi(x_i - x_j),
        \qquad P = \sum_i w_i v_i,

    i.e. for :math:`w = 1/N`, :math:`E = \langle\mu_N, |v|^2/2\rangle +
    \frac{1}{2N^2}\sum_{i \ne j}\varphi(x_i - x_j)` and
    :math:`P = \langle\mu_N, v\rangle`; :math:`P` is conserved because
    :math:`\nabla\varphi` is odd. With ``integrator='verlet'`` (symplectic)
    the energy error stays bounded, :math:`O(\Delta t^2)`.

    Parameters
    ----------
    x, v : array_like, shape (N, d)
        Initial positions and velocities, :math:`d = 1, 2, 3`.
    weights : array_like, shape (N,), optional
        Particle weights; default :math:`1/N_k` in group :math:`k`.
    offsets : array_like of int, optional
        Group boundaries ``[0, n_1, ..., N]`` of independent systems.
    integrator : str
        ``'verlet'`` (default), ``'rk4'`` or ``'euler'``.
    potential : str or Potential
        Registered name (``gaussian``, ``plummer``, ``harmonic``) or a
        :class:`Potential` holding a numba function.
    amplitude, scale : float
        :math:`A` and :math:`s` of the potential.
    cutoff : float or None
        Pairs farther apart than ``cutoff * scale`` are skipped (``None``:
        all pairs). ``8`` makes the Gaussian's neglected tail
        :math:`e^{-32} \approx 10^{-14}`.
    observables : sequence of str
        Test functions :math:`g` whose :math:`\langle\mu_N, g\rangle` the
        diagnostics report (names in ``test_functions``).
    """

    name = "vlasov"
    parameters = {
        "potential": "gaussian",
        "amplitude": 1.0,
        "scale": 1.0,
        "cutoff": None,
        "observables": ("cos_x", "gauss_xv", "x2", "v2"),
    }
    evolved = ("x", "v")
    drift = {"x": "v"}

    def __init__(self, x, v, weights=None, offsets=None, integrator: str = "verlet", **params):
        super().__init__(integrator=integrator, **params)
        x = np.asarray(x, dtype=np.float64)
        x = np.ascontiguousarray(x[:, None] if x.ndim == 1 else x)
        if x.ndim != 2 or x.shape[1] not in (1, 2, 3):
            raise ConfigError("dim", f"positions must have 1, 2 or 3 columns, got shape {x.shape}")
        v = np.asarray(v, dtype=np.float64)
        if v.size != x.size:
            raise ConfigError("v", f"velocities must have the shape of x {x.shape}, got {v.shape}")
        v = np.ascontiguousarray(v.reshape(x.shape))
        n = len(x)
        self._set_groups(offsets, n)
        sizes = np.diff(self.offsets)
        if weights is None:
            weights = np.repeat(1.0 / sizes, sizes)
        self.weights = np.ascontiguousarray(np.asarray(weights, dtype=np.float64))
        if self.weights.shape != (n,) or not np.all(np.isfinite(self.weights)):
            raise ConfigError(
                "weights", f"must be {n} finite numbers, got shape {self.weights.shape}"
            )
        self.potential = get_potential(self.params["potential"])
        pid = _POTENTIAL_IDS.get(self.potential.func, -1)
        self._pot_args = (pid, None) if pid >= 0 else (-1, self.potential.func)
        self.amplitude = float(self.params["amplitude"])
        if not math.isfinite(self.amplitude):
            raise ConfigError("amplitude", f"got {self.amplitude}; allowed: a finite number")
        self.scale = float(self.params["scale"])
        if not (math.isfinite(self.scale) and self.scale > 0.0):
            raise ConfigError("scale", f"got {self.scale}; allowed: 0 < x")
        cut = self.params["cutoff"]
        if cut is not None and not float(cut) > 0.0:
            raise ConfigError("cutoff", f"got {cut}; allowed: 0 < x, or None for all pairs")
        self._rc2 = np.inf if cut is None else (float(cut) * self.scale) ** 2
        wmax = float(np.max(np.add.reduceat(np.abs(self.weights), self.offsets[:-1])))
        kappa = curvature_bound(self.potential, self.amplitude, self.scale)
        self._omega = math.sqrt(kappa * wmax)
        for g in self.params["observables"]:
            test_functions.get(g, "observables")
        self.state = {"x": x, "v": v, "id": np.arange(n, dtype=np.int64)}
        self._cache: tuple | None = None

    def forces(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r"""Accelerations :math:`-\sum_{j\ne i} w_j\nabla\varphi(x_{ij})` and potentials.

        The result depends on the positions only, so it is cached by the
        identity of ``x``: velocity Verlet's first kick then reuses the
        previous step's last evaluation (integrators never modify state
        arrays in place), with bit-identical results.
        """
        if self._cache is not None and self._cache[0] is x:
            return self._cache[1], self._cache[2]
        acc = np.zeros_like(x)
        epot = np.zeros(len(x))
        _vlasov_forces(
            self.parallel, x, self.weights, self.group, self.offsets, *self._pot_args,
            self.amplitude, self.scale, self._rc2, acc, epot,
        )  # fmt: skip
        self._cache = (x, acc, epot)
        return acc, epot

    def rhs(self, t, state):
        """Derivatives of (2-9): ``x' = v``, ``v' = -sum_j w_j grad phi(x_i - x_j)``."""
        acc, _ = self.forces(state["x"])
        return {"x": state["v"], "v": acc}

    def stable_dt(self, t):
        r""":math:`1/(\omega_{\max} + \max_i|v_i|/s)`.

        :math:`\omega_{\max}^2 = \kappa \max_k \sum_{j \in k} |w_j|` bounds the
        linearised frequencies of (2-9), :math:`\kappa` being the largest
        Hessian eigenvalue of :math:`\varphi` (see :func:`curvature_bound`):
        the whole weight of a group sitting at the stiffest distance.
        :math:`s/\max|v|` resolves a fly-by.
        """
        vmax = float(np.sqrt(np.max(np.sum(self.state["v"] ** 2, axis=1))))
        return 1.0 / (self._omega + vmax / self.scale + 1e-300)

    # ---- observation ---------------------------------------------------
    def energy(self) -> np.ndarray:
        r"""Per-group energy :math:`\sum_i w_i |v_i|^2/2 + \frac12\sum_{i\ne j} w_i w_j\varphi`."""
        x, v = self.state["x"], self.state["v"]
        _, epot = self.forces(x)
        w = self.weights
        e = w * (0.5 * np.sum(v * v, axis=1) + 0.5 * epot)
        return np.add.reduceat(e, self.offsets[:-1])

    def momentum(self) -> np.ndarray:
        r"""Per-group momentum :math:`P = \sum_i w_i v_i`, shape (n_groups, d)."""
        return np.add.reduceat(self.weights[:, None] * self.state["v"], self.offsets[:-1], axis=0)

    def pairing(self, names=None) -> dict[str, np.ndarray]:
        r"""Per-group :math:`\langle\mu_N(t), g\rangle` for the test functions ``names``."""
        names = self.params["observables"] if names is None else names
        return pairing(self.state["x"], self.state["v"], self.weights, self.offsets, names)

    def diagnostics(self, t):
        """``energy``, ``momentum_x`` (``_y``, ``_z``) and ``g_<name>`` per test function.

        With several groups each key gets the suffix ``_<k>``.
        """
        e = self.energy()
        p = self.momentum()
        g = self.pairing()
        out = {}
        for k in range(self.n_groups):
            sfx = "" if self.n_groups == 1 else f"_{k}"
            out["energy" + sfx] = float(e[k])
            for c, axis in zip(range(self.dim), "xyz", strict=False):
                out[f"momentum_{axis}{sfx}"] = float(p[k, c])
            for name, vals in g.items():
                out[f"g_{name}{sfx}"] = float(vals[k])
        return out

    def snapshot(self):
        return {"particles": {**self.state, "weight": self.weights, "group": self.group}}


# ------------------------------------------------------------ initial data


def _rd_sequence(n: int, dim: int) -> np.ndarray:
    r"""First ``n`` points of the :math:`R_d` low-discrepancy sequence in :math:`[0,1)^{dim}`.

    :math:`u_k = \{1/2 + k\,(\varphi_d^{-1}, \varphi_d^{-2}, \dots)\}` with
    :math:`\varphi_d` the positive root of :math:`z^{d+1} = z + 1`
    (Roberts 2018): quasi-uniform for every ``n``, unlike a tensor lattice.
    """
    z = 2.0
    for _ in range(60):
        z = (1.0 + z) ** (1.0 / (dim + 1))
    alpha = z ** -np.arange(1, dim + 1)
    k = np.arange(1, n + 1)[:, None]
    return np.mod(0.5 + k * alpha[None, :], 1.0)


def gaussian_initial(
    n: int,
    dim: int,
    sigma_x: float = 1.0,
    sigma_v: float = 0.5,
    drift=0.0,
    sampling: str = "random",
    rng: np.random.Generator | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    r"""Samples of :math:`f_0 = \mathcal N(0, \sigma_x^2 I)\otimes\mathcal N(u, \sigma_v^2 I)`.

    Parameters
    ----------
    n, dim : int
        Number of particles and space dimension.
    sigma_x, sigma_v : float
        Standard deviations in position and velocity.
    drift : float or array_like
        Mean velocity :math:`u`.
    sampling : {'random', 'quasi'}
        ``'random'``: iid draws from ``rng`` (so (2-11) holds almost surely,
        with :math:`O(N^{-1/2})` fluctuations); ``'quasi'``: the
        :math:`R_{2d}` low-discrepancy sequence mapped through the normal
        quantile, deterministic and quasi-uniform.
    rng : numpy Generator
        Needed for ``'random'`` (e.g. :func:`sphvortex.core.rng.sample_seed`).
    """
    if sampling == "random":
        if rng is None:
            raise ValueError("sampling='random' needs rng")
        z = rng.standard_normal((n, 2 * dim))
    elif sampling == "quasi":
        z = ndtri(_rd_sequence(n, 2 * dim))
    else:
        raise ConfigError("sampling", f"unknown sampling {sampling!r}; allowed: random, quasi")
    x = sigma_x * z[:, :dim]
    v = sigma_v * z[:, dim:] + np.broadcast_to(np.asarray(drift, dtype=float), (dim,))
    return np.ascontiguousarray(x), np.ascontiguousarray(v)
