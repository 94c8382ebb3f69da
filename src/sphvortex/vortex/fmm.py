r"""Fast multipole summation of the regularized 2D Biot–Savart law (3-19).

The velocity of the viscous vortex method (Section 3.2, (3-19)) at targets
:math:`x_i`,

.. math::
    u(x_i) = \sum_j \Gamma_j K_\sigma(x_i - x_j), \qquad
    K_\sigma(x) = \frac{q(|x|/\sigma)}{2\pi|x|^2}\,(-x_2,\ x_1),

costs :math:`O(N_t N_s)` directly. The paper evaluates it with the adaptive
multipole summation of [Van Dommelen and Rundensteiner 1989] at
:math:`O(N \log N)`; this module implements the same idea in the
Greengard–Rokhlin form (Greengard & Rokhlin, J. Comput. Phys. 73 (1987)
325; Carrier, Greengard & Rokhlin, SIAM J. Sci. Stat. Comput. 9 (1988)
669), with a dual-tree interaction rule (Dehnen, J. Comput. Phys. 179
(2002) 27) so that targets and sources may be different point sets.

**Complex form.** With :math:`z = x + \mathrm{i}y` the point kernel is a
Cauchy kernel,

.. math::
    u_x - \mathrm{i}\,u_y = \frac{1}{2\pi\mathrm{i}} \sum_j \frac{\Gamma_j}{z - z_j},

so the far field is that of the complex potential
:math:`\sum_j \Gamma_j \log(z - z_j)` and every translation is exact
algebra on power series. A node of half-width :math:`h` and centre
:math:`c` stores the scaled multipole moments and local coefficients

.. math::
    \tilde a_k = \sum_j \Gamma_j \Big(\frac{z_j - c}{h}\Big)^k,\qquad
    f(z) = \sum_{k<p} \frac{\tilde a_k h^k}{(z - c)^{k+1}}, \qquad
    f(z) = \sum_{l<p} \tilde b_l \Big(\frac{z - c}{h}\Big)^l,

(scaling by :math:`h` keeps high powers away from over- and underflow) with
the translations

.. math::
    \text{M2M:}\ \tilde a'_l = \sum_{k\le l}\binom{l}{k}\rho^k\delta^{l-k}\tilde a_k,
    \quad
    \text{M2L:}\ \tilde b_l \mathrel{+}= \frac{1}{D}\Big(\frac{-h_t}{D}\Big)^l
        \sum_{k} \binom{k+l}{k}\Big(\frac{h_s}{D}\Big)^k \tilde a_k,
    \quad
    \text{L2L:}\ \tilde b'_m = \rho^m\sum_{l\ge m}\binom{l}{m}\delta^{l-m}\tilde b_l,

where :math:`D = c_t - c_s`, :math:`\delta = (c_{child} - c_{parent})/h_{parent}`
and :math:`\rho = h_{child}/h_{parent} = 1/2`. M2M and L2L are exact; the
only truncation is in M2L.

**Error control.** For a source node whose sources lie within :math:`R_s`
of its centre and a target node with targets within :math:`R_t`, the
truncated double series of :math:`1/(z - z_j)` has relative error (sum of
the dropped terms of :math:`\sum_{k,l}\binom{k+l}{k}\alpha^k\beta^l`,
:math:`\alpha + \beta \le \eta = (R_s + R_t)/D`)

.. math::
    \epsilon_{M2L} \le 2\,\frac{1+\eta}{1-\eta}\,x^{p},\qquad
    x = \max\Big(\frac{R_s}{D - R_t},\ \frac{R_t}{D - R_s}\Big) \le \eta .

A pair of nodes interacts through M2L when :math:`\eta < \theta`, and the
number of terms of that M2L is the smallest :math:`p` with
:math:`C_\theta x^p \le \mathrm{tol}/2`, where
:math:`C_\theta = 2(1+\theta)/(1-\theta)` bounds the prefactor; it never
exceeds :math:`p_{max} = \lceil \log(\mathrm{tol}/(2C_\theta)) / \log\theta \rceil`,
the order stored in the nodes (24 at tol = 1e-6, 37 at 1e-10 for the
default :math:`\theta = 1/2`).

**Regularized near field.** The expansions represent the point kernel
:math:`K`, and :math:`K_\sigma = q\,K` differs from it by the relative
amount :math:`|1 - q(r/\sigma)|`: :math:`e^{-r^2/\sigma^2}` for
``gaussian-2``, :math:`|1 - r^2/\sigma^2|e^{-r^2/\sigma^2}` for ``gaussian-4``,
:math:`(1 + r^2/\sigma^2)^{-1}` for ``algebraic-2`` and
:math:`\sim(r/\sigma)^{-4}` for ``algebraic-ho`` and ``algebraic-4``. The
near-field radius :math:`r_c = \rho_c\,\sigma_{max}` is the smallest radius
beyond which :math:`|1 - q| \le \mathrm{tol}/2`
(:func:`near_field_radius`; :math:`\rho_c = \sqrt{\ln(2/\mathrm{tol})}`,
about 3.8 at tol = 1e-6 and 4.9 at 1e-10, for ``gaussian-2``). Two nodes
interact through expansions only if, besides :math:`\eta < \theta`, every
target–source distance exceeds :math:`r_c` (:math:`D - R_s - R_t \ge r_c`);
otherwise they are opened, down to leaf pairs that are summed directly with
the regularized core (P2P). So small boxes automatically get a near-field
list that reaches out to :math:`r_c`. Both errors are relative to
:math:`\frac{1}{2\pi}\sum_j |\Gamma_j| / |x_i - x_j|`, so the total
error per target is at most ``tol`` times that sum.

Algebraic cores decay slowly: :math:`\rho_c = \sqrt{2/\mathrm{tol}}`
(1414 at tol = 1e-6) for ``algebraic-2`` and :math:`\approx
(2/\mathrm{tol})^{1/4}` (38 at 1e-6) for the other two. The near field is
then honestly that wide; with ``method="auto"``, :func:`biot_savart` falls
back to the direct sum when the planned near-field pairs exceed half of
:math:`N_t N_s`.

**Implementation.** The trees are built from 30-bit-per-axis Morton keys
(LSD radix sort, breadth-first splitting of boxes holding more than
``leaf_size`` points, tight radii :math:`R` per node); the interaction lists
are built one target level at a time (a counting pass and a filling pass).
The near-field loops run over the targets of a leaf, which LLVM vectorizes;
since numba has no vector ``exp``, the Gaussian cores use a branch-free
:math:`e^{-s}` (degree-14 polynomial after :math:`\ln 2` range reduction,
:math:`2^{-n}` from the exponent bits), equal to the cores of
:mod:`sphvortex.core.vortex_cores` to 1e-15, and sources farther than
:math:`r_c + R_t` from a leaf's centre use the cheaper point kernel.

**Determinism.** ``prange`` runs over target nodes (downward pass) and
target leaves (evaluation), source nodes (upward pass) gather their
children in a fixed order, and every target accumulates its interaction
lists in the order fixed by the tree, so the velocities are bitwise
independent of the number of threads. (The M2L dot products are compiled
with reassociation, which lets them vectorize; the compiled order is still
the same for every thread count.)

**Layout.** This module holds the error control and the public interface
(:class:`BiotSavartFMM`, :func:`biot_savart`); the stages live in
:mod:`~sphvortex.vortex.fmm_tree` (the quadtree and its reuse),
:mod:`~sphvortex.vortex.fmm_lists` (the interaction lists: the plan),
:mod:`~sphvortex.vortex.fmm_expansions` (P2M, M2M, M2L, L2L) and
:mod:`~sphvortex.vortex.fmm_evaluate` (L2P, the near field and its cost
model). The checks of the sources and the direct sum are
:mod:`sphvortex.vortex.direct`'s.
"""

from __future__ import annotations

import functools
import math

import numba as nb
import numpy as np

from ..core.parallel import map_range, map_rows, partition
from ..errors import ConfigError
from .direct import biot_savart_direct, check_positions, check_sources
from .fmm_evaluate import _evaluate, _leaf_work, _mark_ancestors
from .fmm_expansions import _BINOM, _M2L, _PMAX, _downward, _m2m, _p2m
from .fmm_lists import _interaction_lists
from .fmm_tree import _Tree, _tree_of

__all__ = ["BiotSavartFMM", "biot_savart", "expansion_order", "near_field_radius"]

_TOL_RANGE = (1e-14, 0.1)
_THETA_RANGE = (0.05, 0.9)
_LEAF_RANGE = (1, 4096)
DEFAULT_THETA = 0.5
DEFAULT_LEAF_SIZE = 48
# below this many target-source pairs the direct sum is faster than building
# trees (measured: equal at N = 300 sources as targets, FMM 5x faster at 1000)
_AUTO_DIRECT_PAIRS = 100_000
METHODS = ("auto", "fmm", "direct")
# prange chunk (nodes or leaves) of the dynamic schedule of the downward pass and evaluation
_CHUNK = 16
#: smallest level (nodes) whose M2M translations ranks share rather than all compute
_M2M_SPLIT = 256


# ---------------------------------------------------------------------------
# error control
# ---------------------------------------------------------------------------
def _c_theta(theta: float) -> float:
    return 2.0 * (1.0 + theta) / (1.0 - theta)


def expansion_order(tol: float, theta: float = DEFAULT_THETA) -> int:
    r"""Largest number of terms :math:`p_{max}` used for tolerance ``tol``.

    .. math::
        p_{max} = \Big\lceil \frac{\log(\mathrm{tol}/(2 C_\theta))}{\log\theta} \Big\rceil,
        \qquad C_\theta = 2\,\frac{1+\theta}{1-\theta},

    half of ``tol`` being the budget of the expansions (the other half goes to
    the near-field cut-off, :func:`near_field_radius`). A combination that
    needs more than 64 terms raises :class:`ConfigError`.
    """
    p = max(1, math.ceil(math.log(0.5 * tol / _c_theta(theta)) / math.log(theta)))
    if p > _PMAX:
        raise ConfigError(
            "theta",
            f"theta = {theta:g} needs {p} terms for tol = {tol:g}; allowed: at most "
            f"{_PMAX} terms, i.e. a smaller theta or a larger tol",
        )
    return p


def near_field_radius(core, tol: float) -> float:
    r"""Near-field radius :math:`\rho_c = r_c/\sigma` of ``core`` for tolerance ``tol``.

    The smallest :math:`\rho_c` with :math:`|1 - q(\rho)| \le \mathrm{tol}/2` for
    all :math:`\rho \ge \rho_c`, i.e. beyond which the regularized kernel
    :math:`K_\sigma = qK` may be replaced by the point kernel :math:`K`. For
    ``gaussian-2`` it is :math:`\sqrt{\ln(2/\mathrm{tol})}`, for
    ``algebraic-2`` :math:`\sqrt{2/\mathrm{tol} - 1}`.

    Parameters
    ----------
    core : Core subclass
        An entry of :data:`sphvortex.core.vortex_cores.cores`.
    tol : float
        Requested relative tolerance.
    """
    return _near_field_radius(core, float(tol))


@functools.lru_cache(maxsize=64)
def _near_field_radius(core, tol: float) -> float:
    # a pure function of (core, tol), asked for by every fast sum (81 kernel evaluations)
    t = 0.5 * tol
    rho = np.geomspace(1e-3, 1e9, 3001)

    def dev(r):
        return np.abs(1.0 - core.q(np.atleast_1d(r), 1.0))

    bad = np.nonzero(dev(rho) > t)[0]
    if bad.size == 0:
        return 0.0
    k = bad[-1]
    if k == rho.size - 1:
        raise ConfigError("tol", f"{tol:g} is too small for core {core.name!r}")
    lo, hi = rho[k], rho[k + 1]
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if dev(mid)[0] > t:
            lo = mid
        else:
            hi = mid
    return float(hi)


# ---------------------------------------------------------------------------
# public interface
# ---------------------------------------------------------------------------
def _check_range(name, value, lo, hi, kind=float):
    try:
        v = kind(value)
    except (TypeError, ValueError):
        raise ConfigError(name, f"got {value!r}; allowed: {lo:g} <= {name} <= {hi:g}") from None
    if kind is int and v != value:
        raise ConfigError(name, f"got {value!r}; allowed: an integer in [{lo}, {hi}]")
    if not (lo <= v <= hi):
        raise ConfigError(name, f"got {value!r}; allowed: {lo:g} <= {name} <= {hi:g}")
    return v


class BiotSavartFMM:
    r"""Fast multipole evaluator of (3-19) for one set of sources.

    Building it sorts the sources into an adaptive quadtree and forms the
    multipole expansions (P2M, M2M); each call then builds the target tree,
    the interaction lists, the local expansions (M2L, L2L) and evaluates them
    with the near field (L2P, P2P). Reuse one instance to evaluate the same
    sources at several target sets (particles, panel midpoints, grid nodes).

    Parameters
    ----------
    xs, gamma, sigma, core
        The sources and their core, as for
        :func:`sphvortex.vortex.direct.biot_savart_direct`; the near-field
        radius follows from the largest ``sigma``.
    tol : float
        Relative tolerance, :math:`10^{-14} \le \mathrm{tol} \le 0.1`: the
        error at each target is at most
        :math:`\mathrm{tol}\cdot\frac{1}{2\pi}\sum_j|\Gamma_j|/|x_i-x_j|`
        (module docstring).
    leaf_size : int
        Largest number of points in a leaf (1 to 4096); deeper splitting
        trades near-field pairs for expansions.
    theta : float
        Separation parameter :math:`\theta` of the interaction rule
        :math:`(R_s + R_t)/D < \theta` (0.05 to 0.9).
    comm : communicator, optional
        Ranks sharing the leaves' multipole expansions (P2M); every rank gets
        all of them, bitwise the serial ones.

    Attributes
    ----------
    p : int
        Stored expansion order :math:`p_{max}` (:func:`expansion_order`).
    rc : float
        Near-field radius :math:`r_c = \rho_c\sigma_{max}` (:func:`near_field_radius`).
    stats : dict
        Counts of the last evaluation: ``m2l`` node pairs, ``p2p_pairs``
        particle pairs summed directly, tree sizes.
    """

    def __init__(
        self,
        xs,
        gamma,
        sigma=0.0,
        core: str = "gaussian-2",
        tol: float = 1e-6,
        leaf_size: int = DEFAULT_LEAF_SIZE,
        theta: float = DEFAULT_THETA,
        comm=None,
    ):
        xs, gamma, sigma, self.core = check_sources(xs, gamma, sigma, core)
        self.tol = _check_range("tol", tol, *_TOL_RANGE)
        self.leaf_size = _check_range("leaf_size", leaf_size, *_LEAF_RANGE, kind=int)
        self.theta = _check_range("theta", theta, *_THETA_RANGE)
        self.n_sources = len(xs)
        self.p = expansion_order(self.tol, self.theta)
        smax = float(sigma.max()) if len(sigma) else 0.0
        self.rho_c = near_field_radius(self.core, self.tol) if smax > 0.0 else 0.0
        self.rc = self.rho_c * smax
        self.stats: dict = {}
        if self.n_sources == 0:
            return
        self._tree = st = _tree_of(xs, self.leaf_size)
        self._gamma = np.ascontiguousarray(gamma[st.perm])
        self._sigma = np.ascontiguousarray(sigma[st.perm])
        with np.errstate(divide="ignore"):
            self._isg2 = np.ascontiguousarray(1.0 / self._sigma**2)
        self._mpole = np.zeros((st.n_nodes, self.p), np.complex128)

        # a leaf's expansion depends on its own points only: ranks take contiguous runs
        # of leaves (weighed by their points) and the gathered rows are the serial ones
        def p2m(leaves):
            out = np.empty((len(leaves), self.p), np.complex128)
            _p2m(st.x, self._gamma, st.start, st.end, st.cx, st.cy, st.h,
                 np.ascontiguousarray(leaves), self.p, out)  # fmt: skip
            return out

        self._mpole[st.leaves] = map_rows(comm, p2m, st.leaves, st.count[st.leaves])
        # M2M level by level, finest first; a level's nodes depend on the level below only
        for lev in range(len(st.level_ptr) - 3, -1, -1):
            a, b = int(st.level_ptr[lev]), int(st.level_ptr[lev + 1])

            def m2m(lo, hi, a=a):
                out = np.empty((hi - lo, self.p), np.complex128)
                _m2m(st.first, st.nch, st.cx, st.cy, st.h, a + lo, a + hi, self.p, _BINOM,
                     self._mpole, out)  # fmt: skip
                return out

            # a small level costs less than a gather
            self._mpole[a:b] = map_range(comm if b - a >= _M2M_SPLIT else None, m2m, b - a)

    def plan(self, targets=None, comm=None):
        """Target tree and interaction lists for ``targets`` (default: the sources).

        Returns an opaque plan for :meth:`evaluate`; ``stats`` is updated, so
        ``stats["p2p_pairs"]`` tells the near-field cost before evaluating.
        With a communicator of several ranks, they share the sorting of the
        interaction lists; every rank gets the whole plan, bitwise the serial one.
        """
        st = self._tree
        if targets is None:
            tt = st
        else:
            xt = check_positions("targets", targets)
            tt = _tree_of(xt, self.leaf_size) if len(xt) else None
        if tt is None:
            return None
        lists = _interaction_lists(tt, st, self.theta, self.rc, comm)
        m2l_ptr, _, p2p_ptr, p2p_idx, _ = lists
        owner = np.repeat(np.arange(tt.n_nodes), np.diff(p2p_ptr))
        pairs = int(np.sum(tt.count[owner] * st.count[p2p_idx]))
        self.stats = {
            "p": self.p,
            "rc": self.rc,
            "source_nodes": st.n_nodes,
            "target_nodes": tt.n_nodes,
            "m2l": int(m2l_ptr[-1]),
            "p2p_pairs": pairs,
            "direct_pairs": self.n_sources * (tt.end[0] - tt.start[0]),
        }
        return tt, lists

    def _share(self, tt: _Tree, p2p_ptr, p2p_idx, p2p_near, comm):
        """This rank's target leaves, the nodes whose expansions they need, its rows."""
        leaves = tt.leaves[np.argsort(tt.start[tt.leaves], kind="stable")]
        # leaves in Morton order tile the sorted targets; the work of a leaf: its pairs
        # (in lanes of 4 targets), a core evaluation costing 3.7 point kernels, and L2P
        work = np.empty(len(leaves))
        _leaf_work(leaves, tt.start, tt.end, self._tree.start, self._tree.end, p2p_ptr, p2p_idx,
                   p2p_near, self.p, work)  # fmt: skip
        b = partition(work, comm.size)
        rows = np.array(
            [tt.end[leaves[b[r + 1] - 1]] - tt.start[leaves[b[r]]] if b[r + 1] > b[r] else 0
             for r in range(comm.size)],
            dtype=np.int64,
        )  # fmt: skip
        mine = np.ascontiguousarray(leaves[b[comm.rank] : b[comm.rank + 1]])
        need = np.zeros(tt.n_nodes, dtype=np.bool_)
        _mark_ancestors(tt.parent, mine, need)
        lo = int(tt.start[mine[0]]) if len(mine) else 0
        return mine, need, lo, rows

    def evaluate(self, plan, comm=None) -> np.ndarray:
        """Velocities ``(m, 2)`` for a plan made by :meth:`plan`.

        With a communicator of several ranks (:mod:`sphvortex.core.parallel`)
        each rank evaluates a contiguous share of the target leaves (and the
        local expansions above them) and the rows are gathered on all ranks:
        every target is summed exactly as in a serial run, so the result is
        bitwise the serial one.
        """
        if plan is None:
            return np.zeros((0, 2))
        tt, (m2l_ptr, m2l_idx, p2p_ptr, p2p_idx, p2p_near) = plan
        st = self._tree
        local = np.empty((tt.n_nodes, self.p), np.complex128)
        order = np.zeros(tt.n_nodes, np.int64)
        us = np.empty((len(tt.x), 2))
        if comm is None or comm.size == 1:
            leaves, need, lo, rows = tt.leaves, np.ones(tt.n_nodes, dtype=np.bool_), 0, None
        else:
            leaves, need, lo, rows = self._share(tt, p2p_ptr, p2p_idx, p2p_near, comm)
        s_c = self.rho_c**2 if self.rc > 0.0 else 0.0
        log_tc = math.log(0.5 * self.tol / _c_theta(self.theta))
        # Dynamic chunks balance the threads where the work per node varies
        # (clustered sets: 2/3 of the near field fell in one half of the leaves);
        # a node's result does not depend on which thread computes it.
        with nb.parallel_chunksize(_CHUNK):
            _downward(
                tt.parent,
                tt.cx,
                tt.cy,
                tt.h,
                tt.radius,
                tt.level_ptr,
                st.cx,
                st.cy,
                st.h,
                st.radius,
                self._mpole,
                m2l_ptr,
                m2l_idx,
                self.p,
                log_tc,
                _BINOM,
                _M2L,
                need,
                local,
                order,
            )
            _evaluate(
                self.core.kind,
                tt.px,
                tt.py,
                tt.start,
                tt.end,
                tt.cx,
                tt.cy,
                tt.h,
                tt.radius,
                leaves,
                local,
                order,
                self.p,
                st.px,
                st.py,
                self._gamma,
                self._sigma,
                self._isg2,
                s_c,
                self.rc,
                st.start,
                st.end,
                p2p_ptr,
                p2p_idx,
                p2p_near,
                us,
            )
        if rows is not None:
            us = comm.allgather_rows(us[lo : lo + rows[comm.rank]], rows)
        u = np.empty_like(us)
        u[tt.perm] = us
        return u

    def __call__(self, targets=None, comm=None) -> np.ndarray:
        r"""Velocities :math:`u(x_i)`, shape ``(m, 2)``, at ``targets`` (default: the sources)."""
        if self.n_sources == 0:
            m = 0 if targets is None else len(check_positions("targets", targets))
            return np.zeros((m, 2))
        return self.evaluate(self.plan(targets, comm), comm)


def biot_savart(
    xs,
    gamma,
    sigma=0.0,
    targets=None,
    core: str = "gaussian-2",
    tol: float = 1e-6,
    method: str = "auto",
    leaf_size: int = DEFAULT_LEAF_SIZE,
    theta: float = DEFAULT_THETA,
    comm=None,
) -> np.ndarray:
    r"""Regularized Biot–Savart velocity (3-19) at ``targets``.

    .. math::
        u(x_i) = \sum_j \Gamma_j\,\frac{q(r_{ij}/\sigma_j)}{2\pi r_{ij}^2}\,(-y_{ij},\ x_{ij})

    Parameters
    ----------
    xs, gamma, sigma, core, tol, leaf_size, theta
        As for :class:`BiotSavartFMM`.
    targets : array_like, shape (m, 2), optional
        Evaluation points; default the sources (the :math:`j = i` term of
        (3-19) vanishes).
    method : str
        ``"fmm"``, ``"direct"`` (:func:`sphvortex.vortex.direct.biot_savart_direct`)
        or ``"auto"``: direct below :math:`10^5` target–source pairs or
        when the planned near field exceeds half of them (wide algebraic
        cores, see the module docstring), FMM otherwise.
    comm : communicator, optional
        Ranks sharing the work (:mod:`sphvortex.core.parallel`); the result
        is the same on every rank and bitwise the serial one.

    Returns
    -------
    numpy.ndarray, shape (m, 2)
    """
    if method not in METHODS:
        raise ConfigError("method", f"unknown method {method!r}; allowed: {', '.join(METHODS)}")
    # every parameter is checked whichever method runs, so a bad one never
    # passes silently because the problem happened to be small
    _check_range("tol", tol, *_TOL_RANGE)
    _check_range("leaf_size", leaf_size, *_LEAF_RANGE, kind=int)
    expansion_order(tol, _check_range("theta", theta, *_THETA_RANGE))
    if method != "fmm":
        xs, gamma, sigma, _ = check_sources(xs, gamma, sigma, core)
        nt = len(xs) if targets is None else len(check_positions("targets", targets))
        if method == "direct" or nt * len(xs) <= _AUTO_DIRECT_PAIRS:
            return _direct_rows(xs, gamma, sigma, targets, core, comm)
    fmm = BiotSavartFMM(xs, gamma, sigma, core, tol, leaf_size, theta, comm)
    if fmm.n_sources == 0:
        return fmm(targets)
    plan = fmm.plan(targets, comm)
    if method == "auto" and plan is not None:
        if fmm.stats["p2p_pairs"] > 0.5 * fmm.stats["direct_pairs"]:
            return _direct_rows(xs, gamma, sigma, targets, core, comm)
    return fmm.evaluate(plan, comm)


def _direct_rows(xs, gamma, sigma, targets, core, comm):
    # each target's direct sum runs over the sources in index order: rows split freely
    xt = xs if targets is None else check_positions("targets", targets)
    if comm is None or comm.size == 1 or len(xt) < comm.size:
        return biot_savart_direct(xs, gamma, sigma, targets, core)
    return map_rows(comm, lambda rows: biot_savart_direct(xs, gamma, sigma, rows, core), xt)
