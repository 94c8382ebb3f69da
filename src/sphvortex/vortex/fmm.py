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
"""

from __future__ import annotations

import functools
import math

import numba as nb
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from ..core.parallel import map_range, map_rows, partition
from ..core.vortex_cores import (
    ALGEBRAIC2,
    ALGEBRAIC4,
    ALGEBRAICHO,
    GAUSSIAN2,
    GAUSSIAN4,
    core_factor,
)
from ..errors import ConfigError
from .direct import biot_savart_direct, check_positions, check_sources

__all__ = ["BiotSavartFMM", "biot_savart", "expansion_order", "near_field_radius"]

_TWOPI = 2.0 * math.pi
_INV2PI = 1.0 / _TWOPI
# Morton keys use this many bits per axis, which also caps the tree depth:
# points closer than 2^-30 of the root box stay together in one leaf (correct,
# only slower).
_BITS = 30
_PMAX = 64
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
# quadtree
# ---------------------------------------------------------------------------
@nb.njit(cache=True)
def _spread(v):
    # interleave the low 32 bits of v with zeros (bit b -> bit 2b)
    v &= 0xFFFFFFFF
    v = (v | (v << 16)) & 0x0000FFFF0000FFFF
    v = (v | (v << 8)) & 0x00FF00FF00FF00FF
    v = (v | (v << 4)) & 0x0F0F0F0F0F0F0F0F
    v = (v | (v << 2)) & 0x3333333333333333
    v = (v | (v << 1)) & 0x5555555555555555
    return v


@nb.njit(cache=True, parallel=True)
def _morton_keys(x, x0, y0, scale, keys):
    nmax = (1 << _BITS) - 1
    for i in nb.prange(x.shape[0]):
        ix = min(max(int((x[i, 0] - x0) * scale), 0), nmax)
        iy = min(max(int((x[i, 1] - y0) * scale), 0), nmax)
        keys[i] = _spread(ix) | (_spread(iy) << 1)


@nb.njit(cache=True)
def _radix_argsort(keys):
    # Stable LSD radix sort of the 60-bit keys, 15 bits per pass; numpy's stable
    # argsort (timsort for int64) took 6 % of an N = 1e6 evaluation.
    n = keys.size
    k = keys.copy()
    perm = np.arange(n)
    k2 = np.empty(n, np.int64)
    perm2 = np.empty(n, np.int64)
    mask = (1 << 15) - 1
    cnt = np.empty(mask + 2, np.int64)
    for shift in range(0, 2 * _BITS, 15):
        for d in range(mask + 2):
            cnt[d] = 0
        for i in range(n):
            cnt[((k[i] >> shift) & mask) + 1] += 1
        if cnt[((k[0] >> shift) & mask) + 1] == n:
            continue  # one digit value: this pass would not move anything
        for d in range(mask + 1):
            cnt[d + 1] += cnt[d]
        for i in range(n):
            d = (k[i] >> shift) & mask
            pos = cnt[d]
            cnt[d] = pos + 1
            k2[pos] = k[i]
            perm2[pos] = perm[i]
        k, k2 = k2, k
        perm, perm2 = perm2, perm
    return perm, k


@nb.njit(cache=True)
def _grow(a, cap):
    # element loops: a slice assignment pulls in numba's shape-error machinery,
    # seconds of compile time
    b = np.empty((cap, a.shape[1]), a.dtype)
    for i in range(min(a.shape[0], cap)):
        for k in range(a.shape[1]):
            b[i, k] = a[i, k]
    return b


@nb.njit(cache=True)
def _build(keys, leaf_size, cx0, cy0, h0):
    # Breadth-first: children are appended after every node of their parent's
    # level, so each level is a contiguous index range.
    # ints: start, end, level, parent, first child, number of children
    n = keys.size
    cap = 64 + 8 * (n // leaf_size + 1)
    ints = np.empty((cap, 6), np.int64)
    flt = np.empty((cap, 3))  # cx, cy, h
    ints[0, 0] = 0
    ints[0, 1] = n
    ints[0, 2] = 0
    ints[0, 3] = -1
    flt[0, 0] = cx0
    flt[0, 1] = cy0
    flt[0, 2] = h0
    nn = 1
    i = 0
    while i < nn:
        a = ints[i, 0]
        b = ints[i, 1]
        lev = ints[i, 2]
        ints[i, 4] = -1
        ints[i, 5] = 0
        if b - a > leaf_size and lev < _BITS:
            if nn + 4 > ints.shape[0]:
                ints = _grow(ints, 2 * ints.shape[0])
                flt = _grow(flt, 2 * flt.shape[0])
            shift = 2 * (_BITS - lev - 1)
            hc = 0.5 * flt[i, 2]
            ints[i, 4] = nn
            lo = a
            for d in range(4):
                # keys in [a, b) share the parent's prefix, so their digit at
                # this level is sorted: binary search for the end of digit d
                l = lo
                r = b
                while l < r:
                    m = (l + r) >> 1
                    if ((keys[m] >> shift) & 3) <= d:
                        l = m + 1
                    else:
                        r = m
                if l > lo:
                    ints[nn, 0] = lo
                    ints[nn, 1] = l
                    ints[nn, 2] = lev + 1
                    ints[nn, 3] = i
                    flt[nn, 0] = flt[i, 0] + (hc if d & 1 else -hc)
                    flt[nn, 1] = flt[i, 1] + (hc if d & 2 else -hc)
                    flt[nn, 2] = hc
                    ints[i, 5] += 1
                    nn += 1
                lo = l
        i += 1
    return _grow(ints, nn), _grow(flt, nn)


@nb.njit(cache=True)
def _bounds(x):
    # numpy's min/max along axis 0 of an (n, 2) array took 40 % of a tree build
    lo = x[0].copy()
    hi = x[0].copy()
    for i in range(1, x.shape[0]):
        for d in range(x.shape[1]):
            v = x[i, d]
            if v < lo[d]:
                lo[d] = v
            elif v > hi[d]:
                hi[d] = v
    return lo, hi


@nb.njit(cache=True, parallel=True)
def _radii(x, start, end, cx, cy, out):
    for i in nb.prange(start.size):
        r2 = 0.0
        for j in range(start[i], end[i]):
            dx = x[j, 0] - cx[i]
            dy = x[j, 1] - cy[i]
            r2 = max(r2, dx * dx + dy * dy)
        out[i] = math.sqrt(r2)


class _Tree:
    """Adaptive quadtree over a point set (sorted copy ``x``, permutation ``perm``)."""

    def __init__(self, x: np.ndarray, leaf_size: int):
        lo, hi = _bounds(x)
        c = 0.5 * (lo + hi)
        # a slightly larger box keeps the extreme points off its boundary
        h = 0.5 * float(np.max(hi - lo)) * (1.0 + 1e-9)
        h = max(h, 1e-300, 1e-12 * float(np.max(np.abs(c))))
        scale = 2.0**_BITS / (2.0 * h)
        keys = np.empty(len(x), np.int64)
        _morton_keys(x, c[0] - h, c[1] - h, scale, keys)
        self.perm, keys = _radix_argsort(keys)
        self.x = np.ascontiguousarray(x[self.perm])
        # separate coordinate arrays make the pair loops unit-stride
        self.px = np.ascontiguousarray(self.x[:, 0])
        self.py = np.ascontiguousarray(self.x[:, 1])
        ints, flt = _build(keys, leaf_size, float(c[0]), float(c[1]), h)
        self.start = np.ascontiguousarray(ints[:, 0])
        self.end = np.ascontiguousarray(ints[:, 1])
        self.level = ints[:, 2]
        self.parent = np.ascontiguousarray(ints[:, 3])
        self.first = np.ascontiguousarray(ints[:, 4])
        self.nch = np.ascontiguousarray(ints[:, 5])
        self.cx = np.ascontiguousarray(flt[:, 0])
        self.cy = np.ascontiguousarray(flt[:, 1])
        self.h = np.ascontiguousarray(flt[:, 2])
        self.radius = np.empty(len(self.start))
        _radii(self.x, self.start, self.end, self.cx, self.cy, self.radius)
        nlev = int(self.level[-1]) + 1
        self.level_ptr = np.searchsorted(self.level, np.arange(nlev + 1)).astype(np.int64)
        self.leaves = np.ascontiguousarray(np.nonzero(self.nch == 0)[0])

    @property
    def n_nodes(self) -> int:
        return len(self.start)

    @property
    def count(self) -> np.ndarray:
        return self.end - self.start


#: trees kept for reuse, newest last: (copy of the points, leaf size, tree)
_recent_trees: list = []
#: how many: a vortex-method stage sums the vortices (tree A of vortices, Gauss points
#: and far wake), then the far wake at those points (its own small tree B, then the
#: target tree: A again). With one kept, B evicted A and A was built twice per stage.
_TREES_KEPT = 2


def _tree_of(x: np.ndarray, leaf_size: int) -> _Tree:
    """The tree of ``x``, reusing one of the last trees built if it was for the same points.

    A step of the vortex method sums the vortices and then the far wake at the
    same points (vortices, Gauss points, far wake): the second sum's target
    tree is the first sum's source tree. The points are kept as a copy, so an
    array changed in place since is not taken for the same points.
    """
    for ref, ls, tree in reversed(_recent_trees):
        if ls == leaf_size and ref.shape == x.shape and np.array_equal(ref, x):
            return tree
    tree = _Tree(x, leaf_size)
    _recent_trees.append((np.array(x, copy=True), leaf_size, tree))
    del _recent_trees[:-_TREES_KEPT]
    return tree


# ---------------------------------------------------------------------------
# interaction lists (dual-tree rule, one target level at a time)
# ---------------------------------------------------------------------------
@nb.njit(cache=True, parallel=True)
def _interact_level(
    fill,
    t_lo,
    t_hi,
    p_lo,
    tpar,
    tnch,
    tcx,
    tcy,
    th,
    trad,
    cand_ptr,
    cand_idx,
    sfirst,
    snch,
    scx,
    scy,
    sh,
    srad,
    theta,
    rc,
    counts,
    m2l_ptr,
    m2l_idx,
    p2p_ptr,
    p2p_idx,
    p2p_near,
    pas_ptr,
    pas_idx,
):
    # Each target node i takes the sources that its parent could not settle
    # (the parent's "pass" list) and sorts each into: M2L (well separated and
    # beyond the near-field radius), P2P (two leaves), open the source (it is
    # larger than the target, or the target is a leaf) or pass it on to the
    # target's children.
    for k in nb.prange(t_hi - t_lo):
        i = t_lo + k
        pk = tpar[i] - p_lo if tpar[i] >= 0 else 0
        c0 = cand_ptr[pk]
        c1 = cand_ptr[pk + 1]
        # opening a node replaces it by <= 4 children; depth <= _BITS bounds the stack
        stack = np.empty(c1 - c0 + 4 * (_BITS + 2), np.int64)
        ns = 0
        for c in range(c1 - 1, c0 - 1, -1):
            stack[ns] = cand_idx[c]
            ns += 1
        nm = 0
        npp = 0
        npa = 0
        tleaf = tnch[i] == 0
        rt = trad[i]
        while ns > 0:
            ns -= 1
            s = stack[ns]
            dx = tcx[i] - scx[s]
            dy = tcy[i] - scy[s]
            d = math.sqrt(dx * dx + dy * dy)
            rs = srad[s]
            # D >= 1e-3 h keeps (h/D)^k of the scaled M2L finite up to k = 64
            if rs + rt < theta * d and d - rs - rt >= rc and d >= 1e-3 * max(sh[s], th[i]):
                if fill:
                    m2l_idx[m2l_ptr[k] + nm] = s
                nm += 1
            elif snch[s] == 0 and tleaf:
                if fill:
                    p2p_idx[p2p_ptr[k] + npp] = s
                    p2p_near[p2p_ptr[k] + npp] = d - rs - rt < rc
                npp += 1
            elif snch[s] > 0 and (tleaf or sh[s] > th[i]):
                f = sfirst[s]
                for c in range(snch[s] - 1, -1, -1):
                    stack[ns] = f + c
                    ns += 1
            else:
                if fill:
                    pas_idx[pas_ptr[k] + npa] = s
                npa += 1
        if not fill:
            counts[k, 0] = nm
            counts[k, 1] = npp
            counts[k, 2] = npa


def _ptr(c):
    p = np.zeros(len(c) + 1, np.int64)
    np.cumsum(c, out=p[1:])
    return p


def _interaction_lists(tt: _Tree, st: _Tree, theta: float, rc: float, comm=None):
    """Global CSR M2L and P2P lists of the target-tree nodes (and P2P near flags).

    With several ranks (``comm``), the first level with many nodes and
    candidates is cut into runs of nodes; each rank sorts its run and every
    level of the subtrees below it, and the lists are gathered once at the
    end. A node's lists depend on its parent's pass list only, so they are
    the serial lists whoever makes them.
    """
    cand_ptr = np.array([0, 1], np.int64)
    cand_idx = np.zeros(1, np.int64)
    levels = []
    nlev = len(tt.level_ptr) - 1
    split = comm is not None and comm.size > 1 and st.n_nodes >= _SUBTREE_SOURCES
    for lev in range(nlev):
        t_lo, t_hi = int(tt.level_ptr[lev]), int(tt.level_ptr[lev + 1])
        p_lo = int(tt.level_ptr[lev - 1]) if lev > 0 else 0
        if split and t_hi - t_lo >= _SUBTREE_NODES and len(cand_idx) >= _SUBTREE_CANDIDATES:
            levels.append(_subtree_lists(tt, st, theta, rc, comm, lev, p_lo, cand_ptr, cand_idx))
            break
        counts, (mi, pi, pn, ai) = _sort_level(tt, st, theta, rc, t_lo, t_hi, p_lo, cand_ptr,
                                               cand_idx)  # fmt: skip
        levels.append((counts[:, 0], mi, counts[:, 1], pi, pn))
        cand_ptr, cand_idx = _ptr(counts[:, 2]), ai
    m2l_c, m2l_i, p2p_c, p2p_i, p2p_n = (np.concatenate(part) for part in zip(*levels, strict=True))
    return _ptr(m2l_c), m2l_i, _ptr(p2p_c), p2p_i, p2p_n


def _subtree_ranges(tt: _Tree, lev0: int, lo: int, hi: int) -> list[tuple[int, int]]:
    """Node ranges, level by level from ``lev0``, of the subtrees of its nodes lo:hi."""
    out = [(lo, hi)]
    for lev in range(lev0 + 1, len(tt.level_ptr) - 1):
        # children are stored in their parents' order: a run of parents has a run of children
        inner = np.flatnonzero(tt.nch[lo:hi] > 0) + lo
        if len(inner) == 0:
            lo = hi = int(tt.level_ptr[lev])
        else:
            lo, hi = int(tt.first[inner[0]]), int(tt.first[inner[-1]] + tt.nch[inner[-1]])
        out.append((lo, hi))
    return out


def _subtree_lists(tt, st, theta, rc, comm, lev0, p_lo, cand_ptr, cand_idx):
    """Lists of the nodes of levels lev0.. (see :func:`_interaction_lists`), ranks sharing subtrees.

    Every node of a deeper level descends from one node of level lev0, so the
    ranks' subtrees tile every level. Two gathers: the counts, then each
    rank's lists in one buffer; the gathered rows, by rank, are put in node
    order by their node ids.
    """
    t_lo, t_hi = int(tt.level_ptr[lev0]), int(tt.level_ptr[lev0 + 1])
    # a subtree's sorting grows with the targets below it
    b = t_lo + partition(1 + tt.count[t_lo:t_hi], comm.size)
    ranges = [_subtree_ranges(tt, lev0, int(b[r]), int(b[r + 1])) for r in range(comm.size)]
    mine_c, mine_m, mine_p, mine_n = [], [], [], []
    cp, ci, plo = cand_ptr, cand_idx, p_lo
    for lo, hi in ranges[comm.rank]:
        counts, (mi, pi, pn, ai) = _sort_level(tt, st, theta, rc, lo, hi, plo, cp, ci)
        mine_c.append(counts[:, :2])
        mine_m.append(mi)
        mine_p.append(pi)
        mine_n.append(pn)
        cp, ci, plo = _ptr(counts[:, 2]), ai, lo
    rows = np.array([sum(hi - lo for lo, hi in rr) for rr in ranges], dtype=np.int64)
    counts = comm.allgather_rows(np.concatenate(mine_c), rows)
    ends = np.concatenate([[0], np.cumsum(rows)])
    mq = np.concatenate([[[0, 0]], np.cumsum(counts, axis=0)])[ends]
    m, q = (np.ascontiguousarray(c) for c in np.diff(mq, axis=0).T)
    mine = np.concatenate([*mine_m, *mine_p, np.concatenate(mine_n).astype(np.int64)])
    flat = comm.allgather_rows(mine, m + 2 * q)
    # the gathered rows are the nodes of each rank's ranges, level by level, rank by rank;
    # each row's entries move from the gathered buffer to their node's place
    ids = np.concatenate([np.arange(lo, hi) for rr in ranges for lo, hi in rr]) - t_lo
    n_sub = tt.n_nodes - t_lo
    per_m = np.zeros(n_sub, np.int64)
    per_q = np.zeros(n_sub, np.int64)
    per_m[ids] = counts[:, 0]
    per_q[ids] = counts[:, 1]
    m2l = np.empty(int(m.sum()), np.int64)
    p2p = np.empty(int(q.sum()), np.int64)
    near = np.empty(int(q.sum()), np.bool_)
    _place_lists(flat, rows, m, q, ids, counts, _ptr(per_m), _ptr(per_q), m2l, p2p, near)
    return per_m, m2l, per_q, p2p, near


@nb.njit(cache=True)
def _place_lists(flat, rows, m, q, ids, counts, m_ptr, q_ptr, m2l, p2p, near):
    # flat holds, rank by rank, the M2L lists of the rank's rows, their P2P lists, then
    # their near flags; row k of the gathered counts is node ids[k]
    k = 0
    at = 0
    for r in range(rows.shape[0]):
        sm = at
        sp = at + m[r]
        sn = sp + q[r]
        for _ in range(rows[r]):
            i = ids[k]
            for e in range(counts[k, 0]):
                m2l[m_ptr[i] + e] = flat[sm + e]
            for e in range(counts[k, 1]):
                p2p[q_ptr[i] + e] = flat[sp + e]
                near[q_ptr[i] + e] = flat[sn + e] != 0
            sm += counts[k, 0]
            sp += counts[k, 1]
            sn += counts[k, 1]
            k += 1
        at += m[r] + 2 * q[r]


def _sort_level(tt, st, theta, rc, t_lo, t_hi, p_lo, cand_ptr, cand_idx):
    """Counts ``(t_hi - t_lo, 3)`` and the M2L, P2P, near-flag and pass lists of nodes t_lo:t_hi."""
    counts = np.zeros((t_hi - t_lo, 3), np.int64)
    args = (
        t_lo,
        t_hi,
        p_lo,
        tt.parent,
        tt.nch,
        tt.cx,
        tt.cy,
        tt.h,
        tt.radius,
        cand_ptr,
        cand_idx,
        st.first,
        st.nch,
        st.cx,
        st.cy,
        st.h,
        st.radius,
        theta,
        rc,
        counts,
    )
    # the counting pass only writes `counts`; the list arguments are placeholders
    e1 = np.zeros(1, np.int64)
    empty = np.zeros(0, np.int64)
    nofl = np.zeros(0, np.bool_)
    _interact_level(False, *args, e1, empty, e1, empty, nofl, e1, empty)
    mp, pp, ap = _ptr(counts[:, 0]), _ptr(counts[:, 1]), _ptr(counts[:, 2])
    mi = np.empty(mp[-1], np.int64)
    pi = np.empty(pp[-1], np.int64)
    ai = np.empty(ap[-1], np.int64)
    pn = np.empty(pp[-1], np.bool_)
    _interact_level(True, *args, mp, mi, pp, pi, pn, ap, ai)
    return counts, (mi, pi, pn, ai)


#: ranks share the interaction lists from the first target level of this many nodes and
#: pass-list candidates on (each sorting the subtrees of a run of that level's nodes), for
#: source trees of this many nodes or more; the far wake's trees (a few sources, one
#: candidate per target node) sort faster than two gathers take
_SUBTREE_NODES = 128
_SUBTREE_CANDIDATES = 512
_SUBTREE_SOURCES = 64


# ---------------------------------------------------------------------------
# expansions
# ---------------------------------------------------------------------------
#: cost model of a target leaf's near field and L2P, which splits the leaves between
#: ranks: least squares over groups of 8 leaves of the 61k-point cylinder sum (one
#: thread), 7 % rms error where counting every pair alike erred by 24 %
_NEAR_PAIR_NS = 2.9  # a pair whose source is within the near-field radius: the core
_POINT_PAIR_NS = 0.8  # a point-kernel pair
_L2P_TERM_NS = 6.0  # a target's L2P, per term of the expansion (140 ns at p = 24)

#: smallest level (nodes) whose M2M translations ranks share rather than all compute
_M2M_SPLIT = 256


def _binomials(n: int) -> np.ndarray:
    c = np.zeros((n, n))
    for i in range(n):
        c[i, 0] = 1.0
        for k in range(1, i + 1):
            c[i, k] = c[i - 1, k - 1] + c[i - 1, k]
    return c


_BINOM = _binomials(2 * _PMAX)
# M2L matrix C(k + l, k), rows l, contiguous in k
_M2L = np.ascontiguousarray(
    np.array([[_BINOM[k + l, k] for k in range(_PMAX)] for l in range(_PMAX)])
)


@nb.njit(cache=True, parallel=True)
def _p2m(x, g, start, end, cx, cy, h, leaves, p, out):
    # the multipole expansion of each leaf in ``leaves`` about its centre, into out[li]
    for li in nb.prange(leaves.size):
        s = leaves[li]
        inv = 1.0 / h[s]
        a = np.zeros(p, np.complex128)
        for j in range(start[s], end[s]):
            w = complex((x[j, 0] - cx[s]) * inv, (x[j, 1] - cy[s]) * inv)
            t = complex(g[j], 0.0)
            for k in range(p):
                a[k] += t
                t *= w
        for k in range(p):
            out[li, k] = a[k]


@nb.njit(cache=True, parallel=True)
def _m2m(first, nch, cx, cy, h, lo, hi, p, binom, mpole, out):
    # M2M into the nodes lo:hi of one level from their children's expansions in mpole
    # (a leaf keeps its own P2M expansion)
    for i in nb.prange(hi - lo):
        s = lo + i
        if nch[s] == 0:
            for k in range(p):
                out[i, k] = mpole[s, k]
            continue
        a = np.zeros(p, np.complex128)
        tmp = np.empty(p, np.complex128)
        dpow = np.empty(p, np.complex128)
        for c in range(first[s], first[s] + nch[s]):
            ratio = h[c] / h[s]
            delta = complex((cx[c] - cx[s]) / h[s], (cy[c] - cy[s]) / h[s])
            rk = 1.0
            dk = complex(1.0, 0.0)
            for k in range(p):
                tmp[k] = mpole[c, k] * rk
                dpow[k] = dk
                rk *= ratio
                dk *= delta
            for l in range(p):
                acc = complex(0.0, 0.0)
                for k in range(l + 1):
                    acc += binom[l, k] * tmp[k] * dpow[l - k]
                a[l] += acc
        for k in range(p):
            out[i, k] = a[k]


@nb.njit(cache=True)
def _order(rs, rt, d, log_tc, pmax):
    # smallest p with C_theta x^p <= tol/2, log_tc = log(tol / (2 C_theta)); as
    # eta < theta, C_theta bounds the pair's 2 (1 + eta)/(1 - eta) (one log less)
    x = max(rs / (d - rt), rt / (d - rs))
    if x <= 0.0:
        return 1
    p = math.ceil(log_tc / math.log(x))
    return min(max(p, 1), pmax)


# reassoc + contract only: no finite-math or reciprocal shortcuts
@nb.njit(cache=True, parallel=True, error_model="numpy", fastmath={"reassoc", "contract"})
def _downward(
    tpar,
    tcx,
    tcy,
    th,
    trad,
    tlevel_ptr,
    scx,
    scy,
    sh,
    srad,
    mpole,
    m2l_ptr,
    m2l_idx,
    p,
    log_tc,
    binom,
    m2l,
    need,
    local,
    order,
):
    # order[i]: the terms of node i's local expansion that can be non-zero (the highest
    # M2L order into it or any ancestor); the others are exactly 0, so the L2P's Horner
    # scheme may start there and give the same bits. (The L2L keeps all p terms: with
    # reassociation a shorter sum could be vectorized into other partial sums.)
    nlev = tlevel_ptr.size - 1
    for lev in range(nlev):
        for i in nb.prange(tlevel_ptr[lev], tlevel_ptr[lev + 1]):
            if not need[i]:
                # another rank's subtree: its expansions are never read here
                continue
            b = np.zeros(p, np.complex128)
            par = tpar[i]
            qi = 0
            if par >= 0:
                qi = order[par]
                # L2L from the parent: Taylor shift by delta, then rescale
                ratio = th[i] / th[par]
                delta = complex((tcx[i] - tcx[par]) / th[par], (tcy[i] - tcy[par]) / th[par])
                dpow = np.empty(p, np.complex128)
                dk = complex(1.0, 0.0)
                for k in range(p):
                    dpow[k] = dk
                    dk *= delta
                rm = 1.0
                for m in range(p):
                    acc = complex(0.0, 0.0)
                    for l in range(m, p):
                        acc += binom[l, m] * local[par, l] * dpow[l - m]
                    b[m] = acc * rm
                    rm *= ratio
            ar = np.empty(p)
            ai = np.empty(p)
            for e in range(m2l_ptr[i], m2l_ptr[i + 1]):
                s = m2l_idx[e]
                dx = tcx[i] - scx[s]
                dy = tcy[i] - scy[s]
                d2 = dx * dx + dy * dy
                q = _order(srad[s], trad[i], math.sqrt(d2), log_tc, p)
                qi = max(qi, q)
                # 1/D by hand: numba's complex division and abs guard against
                # overflow at several times the cost
                inv = complex(dx / d2, -dy / d2)
                us = sh[s] * inv
                vt = -th[i] * inv
                uk = complex(1.0, 0.0)
                for k in range(q):
                    a = mpole[s, k] * uk
                    ar[k] = a.real
                    ai[k] = a.imag
                    uk *= us
                # beta_l = sum_k C(k+l, k) alpha_k: reassociation (fastmath) lets these
                # dot products vectorize; the order is still fixed per pair
                vl = inv
                for l in range(q):
                    br = 0.0
                    bi = 0.0
                    for k in range(q):
                        c = m2l[l, k]
                        br += c * ar[k]
                        bi += c * ai[k]
                    b[l] += vl * complex(br, bi)
                    vl *= vt
            for k in range(p):
                local[i, k] = b[k]
            order[i] = qi


# ---- near field ---------------------------------------------------------------
# numba has no vector exp (no SVML) and libm's expm1 costs ~15 ns, which made the
# Gaussian near field 90 % of the run time. The branch-free polynomial below,
# the per-kind loops and error_model="numpy" (no ZeroDivisionError branch) let
# LLVM vectorize the pair loop over the targets of a leaf.
_LOG2E = 1.4426950408889634
_LN2_HI = 6.93147180369123816490e-01  # fdlibm split: n * _LN2_HI is exact for n < 2^20
_LN2_LO = 1.90821492927058770002e-10
# y = x + 1.5 * 2^52 rounds x to an integer n, kept in the low mantissa bits of y
_ROUND = 6755399441055744.0
_ROUND_BITS = int(np.array(_ROUND).view(np.int64))
# 1/(k+1)!, k = 0..13: (e^r - 1)/r to 1e-19 for |r| <= ln2/2
_EM1 = tuple(1.0 / math.factorial(k + 1) for k in range(14))


@intrinsic
def _fma(typingctx, a, b, c):
    # a * b + c with one rounding (llvm.fma): half the operations of the polynomial
    def codegen(context, builder, signature, args):
        return builder.fma(*args)

    return types.float64(types.float64, types.float64, types.float64), codegen


@intrinsic
def _float_bits(typingctx, x):
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return types.int64(types.float64), codegen


@intrinsic
def _bits_float(typingctx, x):
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return types.float64(types.int64), codegen


@nb.njit(cache=True, inline="always", error_model="numpy")
def _gauss_parts(s):
    r""":math:`(1 - e^{-s},\ e^{-s})` for :math:`0 \le s \le 44`, to a few ulp each.

    :math:`e^{-s} = 2^{-n}e^{r}` with :math:`n = \mathrm{round}(s/\ln 2)` and
    :math:`r = n\ln 2 - s \in [-\ln 2/2, \ln 2/2]`; :math:`e^r - 1` is a
    degree-14 Taylor polynomial, which for :math:`n = 0` gives
    :math:`1 - e^{-s} = -(e^{-s} - 1)` without cancellation, and :math:`2^{-n}`
    is assembled from the exponent bits.
    """
    y = s * _LOG2E + _ROUND
    n = y - _ROUND
    r = _fma(n, _LN2_HI, -s) + n * _LN2_LO
    t = _EM1[13]
    t = _fma(t, r, _EM1[12])
    t = _fma(t, r, _EM1[11])
    t = _fma(t, r, _EM1[10])
    t = _fma(t, r, _EM1[9])
    t = _fma(t, r, _EM1[8])
    t = _fma(t, r, _EM1[7])
    t = _fma(t, r, _EM1[6])
    t = _fma(t, r, _EM1[5])
    t = _fma(t, r, _EM1[4])
    t = _fma(t, r, _EM1[3])
    t = _fma(t, r, _EM1[2])
    t = _fma(t, r, _EM1[1])
    t = _fma(t, r, _EM1[0])
    em1 = t * r
    k = _float_bits(y) - _ROUND_BITS
    e = (1.0 + em1) * _bits_float((1023 - k) << 52)
    one_minus = -em1 if k == 0 else 1.0 - e
    return one_minus, e


@nb.njit(cache=True, inline="always", error_model="numpy")
def _near_factor(kind, r2, isg2, sig, s_c):
    # 2 pi times the velocity factor q/(2 pi r^2) of the core, the point kernel
    # 1/r^2 beyond s_c = (r_c/sigma)^2 (where |1 - q| <= tol/2). At r = 0 it is
    # finite (the caller multiplies it by x_ij = 0); for sigma = 0, s is inf
    # (NaN at r = 0) and the point branch, 1/r^2 or 0, is taken.
    s = r2 * isg2
    inv = 1.0 / r2 if r2 > 0.0 else 0.0
    sc = s if s < s_c else s_c
    if kind == GAUSSIAN2:
        q, _ = _gauss_parts(sc)
        core = q * inv if s >= 1e-300 else isg2
    elif kind == GAUSSIAN4:
        q, e = _gauss_parts(sc)
        core = (q + sc * e) * inv if s >= 1e-300 else 2.0 * isg2
    else:
        core = _other_factor(kind, r2, isg2, sig, sc)
    return core if s <= s_c else inv


@nb.njit(cache=True, inline="always", error_model="numpy")
def _other_factor(kind, r2, isg2, sig, sc):
    # the non-Gaussian cores at s = sc <= s_c
    if kind == ALGEBRAIC2:
        return 1.0 / (r2 + sig * sig)
    if kind == ALGEBRAICHO:
        a = 1.0 + sc
        return isg2 * (sc + 2.0) / (a * a)
    if kind == ALGEBRAIC4:
        a = 1.0 + sc
        return isg2 * (sc * sc + 3.0 * sc + 4.0) / (a * a * a)
    return _TWOPI * core_factor(kind, r2, sig)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _p2p_near(kind, lx, ly, n, xj, yj, gj, ij, sj, s_c, ax, ay):
    # Each Gaussian core, whose exp dominates the run time, gets a loop with the
    # kind fixed: a kind test inside the loop stops vectorization. The cheap
    # algebraic factors share one loop, as every copy costs seconds of compile time.
    if kind == GAUSSIAN2:
        for k in range(n):
            xij = lx[k] - xj
            yij = ly[k] - yj
            f = gj * _near_factor(GAUSSIAN2, xij * xij + yij * yij, ij, sj, s_c)
            ax[k] -= f * yij
            ay[k] += f * xij
    elif kind == GAUSSIAN4:
        for k in range(n):
            xij = lx[k] - xj
            yij = ly[k] - yj
            f = gj * _near_factor(GAUSSIAN4, xij * xij + yij * yij, ij, sj, s_c)
            ax[k] -= f * yij
            ay[k] += f * xij
    else:
        for k in range(n):
            xij = lx[k] - xj
            yij = ly[k] - yj
            r2 = xij * xij + yij * yij
            s = r2 * ij
            inv = 1.0 / r2 if r2 > 0.0 else 0.0
            sc = s if s < s_c else s_c
            core = _other_factor(kind, r2, ij, sj, sc)
            f = gj * (core if s <= s_c else inv)
            ax[k] -= f * yij
            ay[k] += f * xij


@nb.njit(cache=True, inline="always", error_model="numpy")
def _p2p_point(lx, ly, n, xj, yj, gj, ax, ay):
    for k in range(n):
        xij = lx[k] - xj
        yij = ly[k] - yj
        r2 = xij * xij + yij * yij
        f = gj / r2 if r2 > 0.0 else 0.0
        ax[k] -= f * yij
        ay[k] += f * xij


@nb.njit(cache=True, parallel=True, error_model="numpy")
def _evaluate(
    kind,
    tx,
    ty,
    tstart,
    tend,
    tcx,
    tcy,
    th,
    trad,
    tleaves,
    local,
    order,
    p,
    sx,
    sy,
    gs,
    sg,
    isg2,
    s_c,
    rc,
    sstart,
    send,
    p2p_ptr,
    p2p_idx,
    p2p_near,
    u,
):
    for li in nb.prange(tleaves.size):
        i = tleaves[li]
        t0 = tstart[i]
        nt = tend[i] - t0
        # The pair loops run over the leaf's targets, so they vectorize while every
        # target sums its sources in one fixed order. The targets are copied and
        # padded (with the last one) to a multiple of 4 lanes, which leaves no
        # scalar remainder iterations.
        n4 = (nt + 3) // 4 * 4
        lx = np.empty(n4)
        ly = np.empty(n4)
        for k in range(n4):
            kk = t0 + min(k, nt - 1)
            lx[k] = tx[kk]
            ly[k] = ty[kk]
        ax = np.zeros(n4)
        ay = np.zeros(n4)
        # a source farther than rc + R_t from the leaf centre is beyond r_c from
        # all its targets: point kernel, no core evaluation
        rf2 = (rc + trad[i]) ** 2
        cx = tcx[i]
        cy = tcy[i]
        for e in range(p2p_ptr[i], p2p_ptr[i + 1]):
            s = p2p_idx[e]
            near = p2p_near[e]
            for j in range(sstart[s], send[s]):
                xj = sx[j]
                yj = sy[j]
                if near and (xj - cx) ** 2 + (yj - cy) ** 2 < rf2:
                    _p2p_near(kind, lx, ly, n4, xj, yj, gs[j], isg2[j], sg[j], s_c, ax, ay)
                else:
                    _p2p_point(lx, ly, n4, xj, yj, gs[j], ax, ay)
        inv = 1.0 / th[i]
        for k in range(nt):
            # L2P by Horner; u_x - i u_y = f / (2 pi i)
            w = complex((lx[k] - cx) * inv, (ly[k] - cy) * inv)
            # the terms above order[i] are 0: Horner over them leaves f = 0 exactly
            q = max(order[i], 1)
            f = local[i, q - 1]
            for l in range(q - 2, -1, -1):
                f = f * w + local[i, l]
            u[t0 + k, 0] = (f.imag + ax[k]) * _INV2PI
            u[t0 + k, 1] = (f.real + ay[k]) * _INV2PI


# ---------------------------------------------------------------------------
# public interface
# ---------------------------------------------------------------------------
@nb.njit(cache=True)
def _leaf_work(leaves, tstart, tend, sstart, send, p2p_ptr, p2p_idx, p2p_near, p, work):
    # the cost model of _evaluate in ns: pairs in lanes of 4 targets, the core pairs
    # dearer, and the L2P of every target
    for k in range(leaves.size):
        i = leaves[k]
        nt = tend[i] - tstart[i]
        near = 0
        point = 0
        for e in range(p2p_ptr[i], p2p_ptr[i + 1]):
            s = p2p_idx[e]
            if p2p_near[e]:
                near += send[s] - sstart[s]
            else:
                point += send[s] - sstart[s]
        lanes = (nt + 3) // 4 * 4
        work[k] = lanes * (_NEAR_PAIR_NS * near + _POINT_PAIR_NS * point) + _L2P_TERM_NS * p * nt


@nb.njit(cache=True)
def _mark_ancestors(parent, nodes, need):
    # the nodes and every ancestor of theirs: the local expansions their L2P needs
    for i in nodes:
        j = i
        while j >= 0 and not need[j]:
            need[j] = True
            j = parent[j]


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
    xs : array_like, shape (n, 2)
        Vortex positions :math:`x_j`.
    gamma : float or array_like, shape (n,)
        Circulations :math:`\Gamma_j`.
    sigma : float or array_like, shape (n,)
        Core radii :math:`\sigma_j \ge 0` (``eps`` of
        :mod:`sphvortex.core.vortex_cores`; 0 is the singular kernel). The
        near-field radius follows from the largest.
    core : str
        Name in :data:`sphvortex.core.vortex_cores.cores`.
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

    def _share(self, tt, p2p_ptr, p2p_idx, p2p_near, comm):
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
