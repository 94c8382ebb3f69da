r"""Interaction lists of the fast multipole sum (:mod:`sphvortex.vortex.fmm`).

The dual-tree rule (Dehnen 2002) sorts, for every node of the target tree,
the source nodes into M2L (well separated, :math:`(R_s + R_t)/D < \theta`, and
beyond the near-field radius, :math:`D - R_s - R_t \ge r_c`), P2P (two
leaves, with a flag telling whether the pair reaches within :math:`r_c`), or
passes them on to its children. The lists are built one target level at a
time, each in a counting pass and a filling pass, as CSR arrays; with several
ranks the subtrees below one level are shared out and the lists gathered.
Together with the target tree they are the plan that
:meth:`sphvortex.vortex.fmm.BiotSavartFMM.evaluate` executes.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..core.parallel import partition
from .fmm_tree import _BITS, _Tree

#: ranks share the interaction lists from the first target level of this many nodes and
#: pass-list candidates on (each sorting the subtrees of a run of that level's nodes), for
#: source trees of this many nodes or more; the far wake's trees (a few sources, one
#: candidate per target node) sort faster than two gathers take
_SUBTREE_NODES = 128
_SUBTREE_CANDIDATES = 512
_SUBTREE_SOURCES = 64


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
