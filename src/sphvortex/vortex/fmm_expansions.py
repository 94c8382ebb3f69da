r"""Multipole and local expansions of the fast multipole sum (:mod:`sphvortex.vortex.fmm`).

The upward pass forms the scaled multipole moments
:math:`\tilde a_k = \sum_j \Gamma_j ((z_j - c)/h)^k` of the leaves (P2M) and
translates them to their parents (M2M); the downward pass converts the
moments of every M2L source into the local coefficients :math:`\tilde b_l`
of a target node with the number of terms its error bound asks for, and
shifts them to the children (L2L). The formulas and the error bound are in
the docstring of :mod:`sphvortex.vortex.fmm`.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

#: most terms an expansion may have: the size of the binomial tables
_PMAX = 64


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
