r"""SPH particle models of the isentropic Euler equations (2-1), Section 2.3.

For the pressure law :math:`p = \rho^{\alpha+2}/(\alpha+2)` the Euler system
(2-1) reads :math:`u_t + (u\cdot\nabla)u + \rho^\alpha\nabla\rho = 0`. With
particle masses :math:`m_j` (the paper takes :math:`m_j = 1/N`) and the form
factor :math:`\delta_\varepsilon` (a kernel of :mod:`sphvortex.core.kernels`,
:math:`\delta_\varepsilon(x) = W(|x|, \varepsilon)`), the SPH density at
particle :math:`i` is

.. math:: \rho_i = \sum_{k \ne i} m_k\, \delta_\varepsilon(x_i - x_k),

and the particle models are, for :math:`\alpha = 0`,

.. math::
    \dot x_i = v_i,\qquad
    \dot v_i = -\sum_{j \ne i} m_j\, \nabla\delta_\varepsilon(x_i - x_j), \tag{2-22}

and for general :math:`\alpha` (``form="2-26"``, the default)

.. math::
    \dot x_i = v_i,\qquad
    \dot v_i = -\rho_i^{\alpha} \sum_{j \ne i} m_j\, \nabla\delta_\varepsilon(x_i - x_j).
    \tag{2-26}

They approximate the regularized Euler system (2-27), which converges to
(2-1) as :math:`\varepsilon \to 0` (Di Lisio et al. 1997).

Invariants
----------
(2-22) is the Vlasov system (2-9) with :math:`\varphi = \delta_\varepsilon`,
hence Hamiltonian, with

.. math::
    H = \sum_i \frac{m_i |v_i|^2}{2}
        + \frac12 \sum_i \sum_{j \ne i} m_i m_j\, \delta_\varepsilon(x_i - x_j)
      = \sum_i \frac{m_i |v_i|^2}{2} + \frac12 \sum_i m_i \rho_i ,

since :math:`\partial H/\partial x_i = m_i \sum_{j\ne i} m_j
\nabla\delta_\varepsilon(x_i - x_j)` for an even :math:`\delta_\varepsilon`.
This is :math:`\sum_i m_i (|v_i|^2/2 + e(\rho_i))` with the specific internal
energy :math:`e = \int p/\rho^2\,d\rho = \rho/2` of :math:`p = \rho^2/2`
(the :math:`\mathcal E_k + \mathcal E_i` of (3-4)). The total momentum
:math:`\sum_i m_i v_i` is conserved because :math:`\nabla\delta_\varepsilon`
is odd.

**General α.** Write :math:`P(\rho) = e'(\rho) = p/\rho^2 =
\rho^\alpha/(\alpha+2)` and :math:`U = \sum_i m_i e(\rho_i)` with
:math:`e = \rho^{\alpha+1}/((\alpha+1)(\alpha+2))`. Because
:math:`\partial\rho_k/\partial x_i = m_i\nabla\delta_\varepsilon(x_i - x_k)`
for :math:`k \ne i`,

.. math::
    \frac{\partial U}{\partial x_i}
      = m_i \sum_{j \ne i} m_j\,\big(P(\rho_i) + P(\rho_j)\big)\,
        \nabla\delta_\varepsilon(x_i - x_j).

So the Hamiltonian particle system of the pressure law is the symmetric form
(3-5) of Section 3.1 (``form="3-5"``),

.. math::
    \dot v_i = -\sum_{j \ne i} m_j \left(\frac{p_i}{\rho_i^2} +
        \frac{p_j}{\rho_j^2}\right)\nabla\delta_\varepsilon(x_i - x_j)
      = -\sum_{j \ne i} m_j\,\frac{\rho_i^\alpha + \rho_j^\alpha}{\alpha+2}\,
        \nabla\delta_\varepsilon(x_i - x_j), \tag{3-5}

which conserves :math:`E = \sum_i m_i |v_i|^2/2 + U` and, its pair force
being antisymmetric, the momentum; for :math:`\alpha = 0` it is (2-22). The
paper's (2-26) uses :math:`\rho_i^\alpha` alone: its pair force is not
antisymmetric, so momentum is not conserved (as Section 3.1 notes), and the
force field :math:`-\rho_i^\alpha\partial_{x_i}\rho_i` has a non-vanishing
curl for three or more particles (the term :math:`\alpha\rho_i^{\alpha-1}
\partial_{x_k}\rho_i\,\partial_{x_i}\rho_i` is not symmetric in :math:`i, k`),
so no energy of the form kinetic + potential is conserved. The diagnostics
report :math:`E` for both forms; it is an invariant for α = 0 and for
``form="3-5"`` only.

Walls
-----
``wall = w`` adds a reflecting plane :math:`x_1 = w` by mirror particles:
every particle :math:`j` has an image :math:`x_j^* = x_j - 2(x_{j,1} - w)e_1`
of the same mass, which enters the density and force sums of every particle
(including its own image). The reflection is an isometry and an involution,
:math:`|x_i - x_j^*| = |x_j - x_i^*|`, so the system with images is still
Hamiltonian with the same :math:`U` (now :math:`\rho_i` includes the
images); momentum along :math:`e_1` is exchanged with the wall. A particle
that crosses the wall during a step is reflected specularly after it, which
leaves :math:`E` unchanged (see :meth:`SPHEuler.step`).

Pair sums run over the sources sorted by :math:`x_1` inside the window
:math:`|x_{i,1} - x_{j,1}| <` support, ``prange`` over all targets, each
target summing in a fixed order, so results do not depend on the thread count.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..core.kernels import get_kernel, shape_by_code
from ..core.model import Model
from ..core.parallel import prange_loop
from ..errors import ConfigError
from .vlasov import ParticleGroups, pairing

#: Right-hand sides: the paper's (2-26) and the energy-conserving (3-5).
FORMS = ("2-26", "3-5")

# Targets per chunk of the dynamically scheduled prange: members of an
# ensemble differ a lot in cost per particle (neighbours grow with N), and
# equal static slices would leave one thread idle.
_CHUNK = 64


@nb.njit(cache=True, inline="always")
def _shape(kid, shape, q):
    """``(f, df/dq)`` of shape number ``kid``, or of ``shape`` when it is not ``None``."""
    # Registered shapes go by code (see core.kernels.SHAPES), which keeps the
    # loops in numba's on-disk cache; other kernels through the argument.
    if shape is None:
        return shape_by_code(kid, q)
    else:
        return shape(q)


def _shape_args(kernel) -> tuple[int, object]:
    """``(kid, shape)`` arguments of the pair loops for ``kernel``."""
    return (kernel.code, None) if kernel.code >= 0 else (-1, kernel.shape)


@nb.njit(cache=True)
def _sweep_order(x, offsets, order, xs):
    """Per group, the particle indices sorted by :math:`x_1` and the sorted :math:`x_1`."""
    for grp in range(offsets.size - 1):
        lo = offsets[grp]
        hi = offsets[grp + 1]
        o = np.argsort(x[lo:hi, 0], kind="mergesort")
        for q in range(hi - lo):
            order[lo + q] = lo + o[q]
            xs[lo + q] = x[lo + o[q], 0]


@nb.njit(cache=True, inline="always")
def _window(xs, lo, hi, a, b):
    """Sorted positions ``q`` in ``[lo, hi)`` with ``a < xs[q] < b``, as a range."""
    return lo + np.searchsorted(xs[lo:hi], a, "right"), lo + np.searchsorted(xs[lo:hi], b, "left")


@nb.njit(cache=True, inline="always")
def _sep(p, i, x, j, dim, mirror, wall):
    """Separation ``p_i - x_j``, with ``x_j`` mirrored across ``x_1 = wall`` if ``mirror``."""
    xj0 = 2.0 * wall - x[j, 0] if mirror else x[j, 0]
    d0 = p[i, 0] - xj0
    d1 = 0.0
    d2 = 0.0
    if dim > 1:
        d1 = p[i, 1] - x[j, 1]
    if dim > 2:
        d2 = p[i, 2] - x[j, 2]
    return d0, d1, d2, d0 * d0 + d1 * d1 + d2 * d2


@nb.njit(cache=True, inline="always")
def _density_one(p, i, x, m, order, xs, lo, hi, h, rc, kid, shape, wall, has_wall, skip):
    r""":math:`\sum_j m_j f(|p_i - x_j|/h)` (+ images) over the :math:`x_1`-window of radius ``rc``.

    Source ``skip`` (the target itself) is left out of the direct sum, not of
    the images: a particle's own image is a neighbour like any other.
    """
    dim = x.shape[1]
    rc2 = rc * rc
    r = 0.0
    for pass_ in range(2 if has_wall else 1):
        mirror = pass_ == 1
        c = 2.0 * wall - p[i, 0] if mirror else p[i, 0]
        q0, q1 = _window(xs, lo, hi, c - rc, c + rc)
        for q in range(q0, q1):
            j = order[q]
            if j == skip and not mirror:
                continue
            _, _, _, r2 = _sep(p, i, x, j, dim, mirror, wall)
            if r2 < rc2:
                f, _ = _shape(kid, shape, math.sqrt(r2) / h)
                r += m[j] * f
    return r


@nb.njit(cache=True, inline="always")
def _target_density(
    i, x, m, group, offsets, order, xs, eps, kid, shape, sigma, support, wall, has_wall,
    self_term, f0,
):  # fmt: skip
    r""":math:`\rho_i = \sum_{k \ne i} m_k W(x_i - x_k)` in the group of ``i`` (+ images, self)."""
    grp = group[i]
    h = eps[grp]
    r = _density_one(
        x, i, x, m, order, xs, offsets[grp], offsets[grp + 1], h, support * h, kid, shape, wall,
        has_wall, i,
    )  # fmt: skip
    if self_term:
        r += m[i] * f0
    return sigma / h ** x.shape[1] * r


@nb.njit(cache=True, inline="always")
def _target_force(
    i, x, m, group, offsets, order, xs, eps, kid, shape, sigma, support, wall, has_wall,
    self_term, f0, two_pass, symmetric, pfac,
):  # fmt: skip
    r"""``(rho_i, a_i)`` of target ``i``: :math:`a_i = -\sum_{j\ne i} m_j c_{ij}\nabla_i W`.

    :math:`c_{ij} = 1` (α = 0, one pass: ``rho_i`` comes with it),
    ``pfac[i]`` (2-26) or ``pfac[i] + pfac[j]`` (3-5, ``symmetric``).
    """
    dim = x.shape[1]
    grp = group[i]
    lo = offsets[grp]
    hi = offsets[grp + 1]
    h = eps[grp]
    rc = support * h
    rc2 = rc * rc
    r = m[i] * f0 if self_term else 0.0
    a0 = 0.0
    a1 = 0.0
    a2 = 0.0
    for pass_ in range(2 if has_wall else 1):
        mirror = pass_ == 1
        c = 2.0 * wall - x[i, 0] if mirror else x[i, 0]
        q0, q1 = _window(xs, lo, hi, c - rc, c + rc)
        for q in range(q0, q1):
            j = order[q]
            if j == i and not mirror:
                continue
            d0, d1, d2, r2 = _sep(x, i, x, j, dim, mirror, wall)
            if r2 >= rc2:
                continue
            rij = math.sqrt(r2)
            f, df = _shape(kid, shape, rij / h)
            r += m[j] * f
            if rij == 0.0:
                continue
            # gradwij = dW/dr * xij / rij, with dW/dr = sigma / h^(dim+1) * df/dq
            cj = m[j] * df / rij
            if two_pass and symmetric:
                cj *= pfac[i] + pfac[j]
            a0 -= cj * d0
            a1 -= cj * d1
            a2 -= cj * d2
    scale = sigma / h ** (dim + 1)
    if two_pass and not symmetric:
        scale *= pfac[i]
    return sigma / h**dim * r, scale * a0, scale * a1, scale * a2


@nb.njit(cache=True, inline="always")
def _pressure_factor(rho, alpha, symmetric):
    r""":math:`p/\rho^2 = \rho^\alpha/(\alpha+2)` for (3-5), :math:`\rho^\alpha` for (2-26)."""
    return rho**alpha / (alpha + 2.0) if symmetric else rho**alpha


# Threaded for large ensembles, serial for small ones (core.parallel.SERIAL_PAIRS):
# one source compiled both ways, the same bits (core.parallel.PrangeLoop).
@prange_loop(chunksize=_CHUNK)
def _sph_sums(
    x, m, group, offsets, order, xs, eps, kid, shape, sigma, support, wall, has_wall, alpha,
    symmetric, self_term, rho, acc,
):  # fmt: skip
    r"""Densities and accelerations of (2-22), (2-26) or (3-5) for every particle.

    For α = 0 one pass gives both (the shape returns ``f`` and ``df/dq``
    together); otherwise the densities need a pass of their own first.
    """
    n, dim = x.shape
    two_pass = alpha != 0.0
    f0, _ = _shape(kid, shape, 0.0)
    pfac = np.ones(n)
    if two_pass:
        for i in nb.prange(n):
            rho[i] = _target_density(
                i, x, m, group, offsets, order, xs, eps, kid, shape, sigma, support, wall,
                has_wall, self_term, f0,
            )  # fmt: skip
            pfac[i] = _pressure_factor(rho[i], alpha, symmetric)
    for i in nb.prange(n):
        r, a0, a1, a2 = _target_force(
            i, x, m, group, offsets, order, xs, eps, kid, shape, sigma, support, wall, has_wall,
            self_term, f0, two_pass, symmetric, pfac,
        )  # fmt: skip
        if not two_pass:
            rho[i] = r
        acc[i, 0] = a0
        if dim > 1:
            acc[i, 1] = a1
        if dim > 2:
            acc[i, 2] = a2


@nb.njit(cache=True)
def _density_at(
    points, x, m, order, xs, lo, hi, h, kid, shape, sigma, support, wall, has_wall, out
):
    r"""Smoothed density :math:`\sum_j m_j W(p - x_j)` (+ images) at the ``points``.

    Serial: it serves post-processing grids, milliseconds of work.
    """
    wfac = sigma / h ** x.shape[1]
    for i in range(points.shape[0]):
        r = _density_one(
            points, i, x, m, order, xs, lo, hi, h, support * h, kid, shape, wall, has_wall, -1
        )
        out[i] = wfac * r


class SPHEuler(ParticleGroups, Model):
    r"""The SPH models (2-22), (2-26) and (3-5) of the isentropic Euler system (2-1).

    Parameters
    ----------
    x, v : array_like, shape (N, d)
        Initial positions and velocities (:math:`v_i = u_0(x_i)`), d = 1, 2, 3.
    mass : float or array_like, shape (N,)
        Particle masses :math:`m_i` (the paper's :math:`1/N`; a total mass
        :math:`M` is :math:`m_i = M/N`).
    offsets : array_like of int, optional
        Group boundaries ``[0, n_1, ..., N]`` of independent systems (an
        ensemble advanced with one time step); ``eps`` may then hold one value
        per group.
    integrator : str
        ``'verlet'`` (default, symplectic), ``'rk4'`` or ``'euler'``.
    kernel : str
        Name in the kernel registry (``gaussian`` is the paper's choice).
    eps : float or sequence of float
        Smoothing length :math:`\varepsilon` (the kernel's ``h``), per group.
    alpha : float
        Exponent of :math:`p = \rho^{\alpha+2}/(\alpha+2)`, :math:`\alpha \ge 0`.
    form : {'2-26', '3-5'}
        Right-hand side for α ≠ 0: the paper's (2-26), or the symmetric,
        energy- and momentum-conserving (3-5). Both are (2-22) for α = 0.
    wall : float or None
        Position of a reflecting wall :math:`x_1 = w` (mirror particles).
    self_density : bool
        Count :math:`k = i` in :math:`\rho_i`. The paper's (2-26) excludes it
        (default ``False``); the self term :math:`m_i\delta_\varepsilon(0)` is
        :math:`O(1/(N\varepsilon^d))`, large when few particles share a
        kernel. It does not change (2-22).
    """

    name = "sph-euler"
    parameters = {
        "kernel": "gaussian",
        "eps": 0.1,
        "alpha": 0.0,
        "form": "2-26",
        "wall": None,
        "self_density": False,
    }
    evolved = ("x", "v")
    drift = {"x": "v"}

    def __init__(self, x, v, mass, offsets=None, integrator: str = "verlet", **params):
        super().__init__(integrator=integrator, **params)
        x = np.asarray(x, dtype=np.float64)
        x = np.ascontiguousarray(x[:, None] if x.ndim == 1 else x)
        n, dim = x.shape
        if dim not in (1, 2, 3):
            raise ConfigError("dim", f"positions must have 1, 2 or 3 columns, got {dim}")
        v = np.asarray(v, dtype=np.float64)
        if v.size != x.size:
            raise ConfigError("v", f"velocities must have the shape of x {x.shape}, got {v.shape}")
        v = np.ascontiguousarray(v.reshape(x.shape))
        self._set_groups(offsets, n)
        mass = np.asarray(mass, dtype=np.float64)
        if mass.ndim > 1 or (mass.ndim == 1 and mass.size != n):
            raise ConfigError("mass", f"must be a number or have shape ({n},), got {mass.shape}")
        self.mass = np.ascontiguousarray(np.broadcast_to(mass, (n,)).copy())
        if not np.all(self.mass > 0.0):
            raise ConfigError("mass", "particle masses must be > 0")
        self.kernel = get_kernel(self.params["kernel"], dim)
        self._shape = _shape_args(self.kernel)
        eps = np.asarray(self.params["eps"], dtype=np.float64)
        if eps.ndim > 1 or (eps.ndim == 1 and eps.size != self.n_groups):
            raise ConfigError(
                "eps", f"must be a number or one value per group ({self.n_groups}), got {eps}"
            )
        if not np.all(np.isfinite(eps) & (eps > 0.0)):
            raise ConfigError("eps", f"got {self.params['eps']}; allowed: 0 < x")
        self.eps = np.ascontiguousarray(np.broadcast_to(eps, (self.n_groups,)).copy())
        self.alpha = float(self.params["alpha"])
        if not (math.isfinite(self.alpha) and self.alpha >= 0.0):
            raise ConfigError("alpha", f"got {self.alpha}; allowed: 0 <= x")
        if self.params["form"] not in FORMS:
            raise ConfigError("form", f"got {self.params['form']!r}; allowed: {', '.join(FORMS)}")
        wall = self.params["wall"]
        self.wall = None if wall is None else float(wall)
        if self.wall is not None and np.any(x[:, 0] < self.wall):
            raise ConfigError("wall", f"all particles must start at x_1 >= {self.wall}")
        self.state = {"x": x, "v": v, "id": np.arange(n, dtype=np.int64)}
        self._cache: tuple | None = None

    # ---- structure -----------------------------------------------------
    @property
    def symmetric(self) -> bool:
        """Whether the right-hand side is (3-5) (Hamiltonian for every α)."""
        return self.params["form"] == "3-5"

    # ---- physics -------------------------------------------------------
    def sums(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r"""``(rho, acc)``: SPH densities :math:`\rho_i` and accelerations at positions ``x``.

        Both depend on the positions only, so they are cached by the identity
        of ``x``: velocity Verlet's first kick reuses the previous step's last
        evaluation (integrators never modify state arrays in place), and
        :meth:`stable_dt` and the diagnostics reuse it too.
        """
        if self._cache is not None and self._cache[0] is x:
            return self._cache[1], self._cache[2]
        rho = np.zeros(len(x))
        acc = np.zeros_like(x)
        order, xs = self._sweep(x)
        k = self.kernel
        args = (
            x, self.mass, self.group, self.offsets, order, xs, self.eps, *self._shape, k.sigma,
            k.support, 0.0 if self.wall is None else self.wall, self.wall is not None,
            self.alpha, self.symmetric, bool(self.params["self_density"]), rho, acc,
        )  # fmt: skip
        _sph_sums(self.parallel, *args)
        self._cache = (x, rho, acc)
        return rho, acc

    def _sweep(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        order = np.empty(len(x), dtype=np.int64)
        xs = np.empty(len(x))
        _sweep_order(x, self.offsets, order, xs)
        return order, xs

    def rhs(self, t, state):
        """Derivatives of (2-22) / (2-26) / (3-5): ``x' = v``, ``v' = acc``."""
        _, acc = self.sums(state["x"])
        return {"x": state["v"], "v": acc}

    def step(self, t, dt, step):
        r"""One integrator step, then specular reflection of particles that crossed the wall.

        With images the potential energy is invariant under mirroring one
        particle (its direct and image pair terms swap), so the reflection
        :math:`x_1 \to 2w - x_1`, :math:`v_1 \to -v_1` conserves :math:`E`
        exactly: the wall is the symmetry plane of the unfolded system.
        """
        super().step(t, dt, step)
        if self.wall is None:
            return
        x, v = self.state["x"], self.state["v"]
        out = x[:, 0] < self.wall
        if np.any(out):
            # new arrays: the force cache is keyed on array identity
            x = x.copy()
            v = v.copy()
            x[out, 0] = 2.0 * self.wall - x[out, 0]
            v[out, 0] = -v[out, 0]
            self.state = {**self.state, "x": x, "v": v}

    def sound_speed(self) -> np.ndarray:
        r"""Local sound speed :math:`c_i = \sqrt{p'(\rho_i)} = \rho_i^{(\alpha+1)/2}`."""
        rho, _ = self.sums(self.state["x"])
        return np.power(np.maximum(rho, 0.0), 0.5 * (self.alpha + 1.0))

    def stable_dt(self, t):
        r""":math:`\min_k \varepsilon_k / \max_{i \in k} c_i`.

        Linearising (2-22) about a uniform state gives
        :math:`\omega^2 = c^2 k^2 \hat\delta_\varepsilon(k)`; for the Gaussian
        :math:`\omega_{\max} \approx 1.2\,c/\varepsilon`, so CFL numbers up to
        about 1.5 are stable with Verlet (:math:`\omega\Delta t < 2`).
        Advection sets no limit: the particles are Lagrangian.
        """
        c = self.sound_speed()
        cmax = np.maximum.reduceat(c, self.offsets[:-1])
        return float(np.min(self.eps / np.maximum(cmax, 1e-300)))

    # ---- observation ---------------------------------------------------
    def energy(self) -> dict[str, np.ndarray]:
        r"""Per-group ``kinetic``, ``internal`` and ``energy`` :math:`E`.

        :math:`E = \sum_i m_i |v_i|^2/2 + \sum_i m_i e(\rho_i)`,
        :math:`e = \rho^{\alpha+1}/((\alpha+1)(\alpha+2))`, with :math:`\rho_i`
        as in the dynamics (3-4). For α = 0 it is :math:`H` of (2-22),
        :math:`\rho_i` excluding the self term whatever ``self_density`` says
        (it is a constant there); :math:`E` is conserved for α = 0 and for
        ``form="3-5"``.
        """
        x, v = self.state["x"], self.state["v"]
        rho, _ = self.sums(x)
        if self.params["self_density"] and self.alpha == 0.0:
            # H of (2-22) counts j != i only; the self term is a constant shift
            k = self.kernel
            eps_i = self.eps[self.group]
            rho = rho - self.mass * k.sigma * k.shape(0.0)[0] / eps_i**self.dim
        a1 = self.alpha + 1.0
        kin = np.add.reduceat(0.5 * self.mass * np.sum(v * v, axis=1), self.offsets[:-1])
        e_int = self.mass * np.maximum(rho, 0.0) ** a1 / (a1 * (self.alpha + 2.0))
        internal = np.add.reduceat(e_int, self.offsets[:-1])
        return {"kinetic": kin, "internal": internal, "energy": kin + internal}

    def momentum(self) -> np.ndarray:
        r"""Per-group :math:`\sum_i m_i v_i`, shape (n_groups, d).

        Invariant without a wall for α = 0 and for ``form="3-5"``.
        """
        return np.add.reduceat(self.mass[:, None] * self.state["v"], self.offsets[:-1], axis=0)

    def pairing(self, names) -> dict[str, np.ndarray]:
        r"""Per-group :math:`\langle\mu_N(t), g\rangle = \sum_i m_i g(x_i, v_i)`, see (2-23).

        With :math:`m_i = 1/N` this is the weak form of the empirical measure
        (2-10) (the paper's (2-23) omits the :math:`1/N`).
        """
        return pairing(self.state["x"], self.state["v"], self.mass, self.offsets, names)

    def density_at(self, points, group: int = 0) -> np.ndarray:
        r"""Smoothed density :math:`\rho_\varepsilon(p) = \sum_j m_j\delta_\varepsilon(p - x_j)`.

        The field whose gradient drives (2-22) (the :math:`\delta_\varepsilon *
        \rho` of (2-16)), at arbitrary points, images included.
        """
        if not 0 <= group < self.n_groups:
            raise ConfigError("group", f"got {group}; allowed: 0 <= x < {self.n_groups}")
        pts = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, self.dim))
        out = np.empty(len(pts))
        s = self.group_slice(group)
        k = self.kernel
        order, xs = self._sweep(self.state["x"])
        _density_at(
            pts, self.state["x"], self.mass, order, xs, s.start, s.stop, float(self.eps[group]),
            *self._shape, k.sigma, k.support, 0.0 if self.wall is None else self.wall,
            self.wall is not None, out,
        )  # fmt: skip
        return out

    def diagnostics(self, t):
        """``kinetic``, ``internal``, ``energy``, ``momentum_x`` (``_y``, ``_z``), ``x_max``.

        ``energy`` is an invariant for α = 0 or ``form="3-5"``; ``momentum_*``
        too, without a wall. With several groups each key gets ``_<k>``.
        """
        en = self.energy()
        p = self.momentum()
        xmax = np.maximum.reduceat(self.state["x"][:, 0], self.offsets[:-1])
        out = {}
        for k in range(self.n_groups):
            sfx = "" if self.n_groups == 1 else f"_{k}"
            for key in ("kinetic", "internal", "energy"):
                out[key + sfx] = float(en[key][k])
            for c, axis in zip(range(self.dim), "xyz", strict=False):
                out[f"momentum_{axis}{sfx}"] = float(p[k, c])
            out["x_max" + sfx] = float(xmax[k])
        return out

    def snapshot(self):
        rho, _ = self.sums(self.state["x"])
        return {
            "particles": {**self.state, "mass": self.mass, "rho": rho, "group": self.group},
        }


def dam_break_particles(
    n: int,
    h0: float = 1.0,
    length: float = 1.0,
    x0: float = 0.0,
    sampling: str = "lattice",
    rng: np.random.Generator | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""Particles for the 1D dam break: depth ``h0`` on :math:`(x_0 - L, x_0)`, at rest.

    Samples :math:`\rho_0 = h_0\,\mathbf 1_{(x_0 - L, x_0)}` with equal masses
    :math:`m_i = h_0 L/n`, so that (2-11) holds as :math:`n \to \infty`.

    Parameters
    ----------
    n : int
        Number of particles (>= 1).
    h0, length, x0 : float
        Depth, reservoir length :math:`L` and dam position.
    sampling : {'lattice', 'random'}
        ``'lattice'``: :math:`x_i = x_0 - L + (i + 1/2) L/n`, the midpoint
        quantiles of :math:`\rho_0`, so :math:`\langle\mu_n, g\rangle` is the
        midpoint rule, :math:`O(n^{-2})`; ``'random'``: iid uniform on the
        reservoir from ``rng`` (sorted), with :math:`O(n^{-1/2})`
        fluctuations.
    rng : numpy Generator
        Needed for ``'random'`` (e.g. :func:`sphvortex.core.rng.sample_seed`).

    Returns
    -------
    x, v : ndarray, shape (n, 1)
    mass : ndarray, shape (n,)
    """
    if n < 1:
        raise ConfigError("n", f"got {n}; allowed: 1 <= x")
    if not (h0 > 0.0 and length > 0.0):
        raise ConfigError("h0" if not h0 > 0.0 else "length", "must be > 0")
    if sampling == "lattice":
        x = x0 - length + (np.arange(n) + 0.5) * (length / n)
    elif sampling == "random":
        if rng is None:
            raise ValueError("sampling='random' needs rng")
        x = np.sort(x0 - length + length * rng.random(n))
    else:
        raise ConfigError("sampling", f"got {sampling!r}; allowed: lattice, random")
    return x[:, None].copy(), np.zeros((n, 1)), np.full(n, h0 * length / n)
