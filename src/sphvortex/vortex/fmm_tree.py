r"""Adaptive quadtree of the fast multipole sum (:mod:`sphvortex.vortex.fmm`).

The points are sorted along 30-bit-per-axis Morton keys (LSD radix sort) and
boxes holding more than ``leaf_size`` points are split breadth-first, so each
level of the tree is a contiguous range of nodes and each node a contiguous
range of the sorted points; every node has a tight radius :math:`R` about its
centre (the :math:`R_s`, :math:`R_t` of the error bound in
:mod:`sphvortex.vortex.fmm`). The last trees built are kept, so a sum whose
targets are the previous sum's sources reuses that tree.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

# Morton keys use this many bits per axis, which also caps the tree depth:
# points closer than 2^-30 of the root box stay together in one leaf (correct,
# only slower).
_BITS = 30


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
