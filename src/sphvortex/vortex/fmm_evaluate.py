r"""Evaluation of the fast multipole sum (:mod:`sphvortex.vortex.fmm`): L2P and the near field.

Every target leaf sums its P2P lists directly (sources within the near-field
radius :math:`r_c` with the regularized core, the others with the point
kernel) and adds its local expansion by Horner's scheme (L2P). The pair
loops run over the targets of a leaf, which LLVM vectorizes; since numba has
no vector ``exp``, the Gaussian cores use a branch-free :math:`e^{-s}`
(:func:`_gauss_parts`). The cost model of this evaluation splits the leaves
between ranks (:func:`_leaf_work`).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from ..core.vortex_cores import (
    ALGEBRAIC2,
    ALGEBRAIC4,
    ALGEBRAICHO,
    GAUSSIAN2,
    GAUSSIAN4,
    core_factor,
)

_TWOPI = 2.0 * math.pi
_INV2PI = 1.0 / _TWOPI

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
    for k in range(12, -1, -1):
        t = _fma(t, r, _EM1[k])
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
    # kind fixed (a constant once inlined): a kind test inside the loop stops
    # vectorization. The cheap algebraic factors share one loop, as every copy
    # costs seconds of compile time. (_evaluate compiles to the same machine code
    # as with the three loops written out, checked on its assembly.)
    if kind == GAUSSIAN2:
        _p2p_core(GAUSSIAN2, lx, ly, n, xj, yj, gj, ij, sj, s_c, ax, ay)
    elif kind == GAUSSIAN4:
        _p2p_core(GAUSSIAN4, lx, ly, n, xj, yj, gj, ij, sj, s_c, ax, ay)
    else:
        _p2p_core(kind, lx, ly, n, xj, yj, gj, ij, sj, s_c, ax, ay)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _p2p_core(kind, lx, ly, n, xj, yj, gj, ij, sj, s_c, ax, ay):
    # the regularized pairs of one source with the n targets of a leaf
    for k in range(n):
        xij = lx[k] - xj
        yij = ly[k] - yj
        f = gj * _near_factor(kind, xij * xij + yij * yij, ij, sj, s_c)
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


# ---- cost model and ranks ----------------------------------------------------------
#: cost model of a target leaf's near field and L2P, which splits the leaves between
#: ranks: least squares over groups of 8 leaves of the 61k-point cylinder sum (one
#: thread), 7 % rms error where counting every pair alike erred by 24 %
_NEAR_PAIR_NS = 2.9  # a pair whose source is within the near-field radius: the core
_POINT_PAIR_NS = 0.8  # a point-kernel pair
_L2P_TERM_NS = 6.0  # a target's L2P, per term of the expansion (140 ns at p = 24)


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
