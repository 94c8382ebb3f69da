"""Neighbour lists of the SPH pair sums, kept from step to step.

:class:`VerletList` holds the fluid's pairs (targets and sources the same
particles), :class:`WallPairList` the fluid targets against the fluid, the
open-boundary buffers and the ghosts of the walls. Both keep the cell-list
candidates within :math:`r_c` plus a skin and search again only when a
source moved half the skin; their rows are sorted by source index, so the
pair sums of :mod:`sphvortex.sph.equations` run over the true neighbours in
a fixed order whichever list is used: reusing a list changes the speed,
never the result.
"""

from __future__ import annotations

import numpy as np

from ..core.neighbours import NeighbourList
from . import equations as eq
from .domain import Domain

__all__ = ["VerletList", "WallPairList"]


def _rows_of(offsets, keep):
    """CSR offsets over all targets from the offsets of the targets ``keep`` selects.

    The other targets get empty rows; the indices are unchanged.
    """
    counts = np.zeros(len(keep), dtype=offsets.dtype)
    counts[keep] = np.diff(offsets)
    out = np.zeros(len(keep) + 1, dtype=offsets.dtype)
    np.cumsum(counts, out=out[1:])
    return out


class VerletList:
    """Cell-list candidates within ``rc + skin``, reused while no particle moved ``skin/2``.

    Rows are sorted by source index, so the pair sums run over the true
    neighbours in a fixed order whichever (super)list is used: reusing a
    list changes the speed, never the result.

    ``keep`` (a boolean mask over the targets, or ``None``) restricts the
    search to those targets and leaves the rows of the others empty: on
    several ranks the halo rows need no sums of their own. Changing it
    takes :meth:`invalidate`.
    """

    def __init__(self, rc: float, skin: float, domain: Domain):
        self.rc = rc
        self.skin = skin
        self.domain = domain
        self.nl: NeighbourList | None = None
        self.x0: np.ndarray | None = None
        self.keep: np.ndarray | None = None
        self.rows = None
        self.builds = 0

    def invalidate(self) -> None:
        """Rebuild at the next :meth:`get` (the rows now hold other particles or ``keep``)."""
        self.x0 = None

    def get(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = self.domain
        if (
            self.nl is not None
            and self.x0 is not None
            and self.x0.shape == x.shape
            and eq.max_displacement2(x, self.x0, d.period) <= (0.5 * self.skin) ** 2
        ):
            return self.rows
        xw = d.wrap(x)
        per = any(d.periodic)
        keep = self.keep
        # the targets among the sources: the self pair stays, as in the serial list
        tg, src = (xw, None) if keep is None else (np.ascontiguousarray(xw[keep]), xw)
        if self.nl is None:
            self.nl = NeighbourList(
                tg,
                self.rc + self.skin,
                box=(d.lower, d.upper) if per else None,
                periodic=d.periodic if per else False,
                sources=src,
                geometry=False,
            )
        else:
            self.nl.update(tg, sources=src)
        eq.sort_rows(self.nl.offsets, self.nl.indices)
        self.x0 = np.array(x, copy=True)
        self.builds += 1
        off = self.nl.offsets if keep is None else _rows_of(self.nl.offsets, keep)
        self.rows = (off, self.nl.indices)
        return self.rows


class WallPairList:
    """Fluid targets against fluid-plus-ghost sources, reused like :class:`VerletList`.

    Sources are the fluid (indices ``0..n_fluid-1``), the open-boundary
    buffers, then the ghosts; the list is rebuilt when any source (fluid or
    moving ghost) moved ``skin/2`` or the fluid was reordered.

    Open boundaries change the sets at nearly every step (fluid leaves into
    the outflow buffer, buffer particles join the fluid, layers are created
    and removed), which would cost a full search per step. :meth:`get` with
    the identities of the targets and sources instead *patches* the list:
    rows far from every source that is new since the last search keep their
    neighbours (re-indexed), and the rows within ``rc + 2 skin`` of a new
    source, or that lost a source, are searched again at that radius. The
    rows then hold every pair within ``rc`` until a source moves ``skin/2``
    from its reference position (a source moves at most ``skin`` from now,
    a new one at most ``skin/2``), and being sorted by source index they
    give the sums of a full search bit for bit.
    """

    def __init__(self, rc: float, skin: float, domain: Domain):
        self.rc = rc
        self.skin = skin
        self.domain = domain
        self.nl: NeighbourList | None = None
        self.xs0: np.ndarray | None = None
        self.keep: np.ndarray | None = None
        self.rows = None
        self.builds = 0
        self.patches = 0
        self.patching = True
        # the targets' CSR rows and the identities they were made for
        self._csr = None
        self._tkey = self._skey = None

    def invalidate(self) -> None:
        """Rebuild at the next :meth:`get` (see :meth:`VerletList.invalidate`)."""
        self.xs0 = None

    def get(self, x, xs, tkey=None, skey=None) -> tuple[np.ndarray, np.ndarray]:
        """CSR rows ``(offsets, indices)`` of the targets ``x`` over the sources ``xs``.

        ``tkey`` and ``skey`` identify the targets (particle ids, of the
        targets ``keep`` selects) and the sources (particle id; ``-1`` for a
        source without one, e.g. a buffer particle; other negative values
        for stable ones, e.g. ghost nodes). Without them a change of sets
        must be announced by :meth:`invalidate`.
        """
        d = self.domain
        if self.nl is not None and self.xs0 is not None:
            same = tkey is None or (
                np.array_equal(tkey, self._tkey) and np.array_equal(skey, self._skey)
            )
            if same and self.xs0.shape == xs.shape:
                if eq.max_displacement2(xs, self.xs0, d.period) <= (0.5 * self.skin) ** 2:
                    return self.rows
            elif not same and self.patching and self._patch(x, xs, tkey, skey):
                return self.rows
        if self.nl is None:
            self.nl = NeighbourList(
                self._targets(x), self.rc + self.skin, sources=d.wrap(xs), **self._box()
            )
        else:
            self.nl.update(self._targets(x), sources=d.wrap(xs))
        eq.sort_rows(self.nl.offsets, self.nl.indices)
        self.xs0 = np.array(xs, copy=True)
        self.builds += 1
        self._store(self.nl.offsets, self.nl.indices, tkey, skey)
        return self.rows

    def _box(self) -> dict:
        """The domain's box and periodic axes as :class:`NeighbourList` arguments."""
        d = self.domain
        per = any(d.periodic)
        return {
            "box": (d.lower, d.upper) if per else None,
            "periodic": d.periodic if per else False,
            "geometry": False,
        }

    def _targets(self, x):
        xw = self.domain.wrap(x)
        return xw if self.keep is None else np.ascontiguousarray(xw[self.keep])

    def _store(self, offsets, indices, tkey, skey) -> None:
        self._csr = (offsets, indices)
        self._tkey = None if tkey is None else np.array(tkey, copy=True)
        self._skey = None if skey is None else np.array(skey, copy=True)
        off = offsets if self.keep is None else _rows_of(offsets, self.keep)
        self.rows = (off, indices)

    def _patch(self, x, xs, tkey, skey) -> bool:
        """Re-index the rows for the new sets and search again near what changed.

        Returns False (the caller then rebuilds) when a kept source moved
        ``skin/2`` or the sets changed in a way re-indexing cannot follow.
        """
        if self._skey is None:
            return False  # the list was built without particle keys: nothing to follow
        d, s = self.domain, self.skin
        reach = self.rc + 2.0 * s
        if np.any(np.asarray(d.periodic) & (d.upper - d.lower < 2.0 * reach)):
            # the wider search would be ambiguous across a short periodic side
            return False
        smap = _match(self._skey, skey)  # old source -> new index, -1 if gone
        tmap = _match(tkey, self._tkey)  # new target -> old row, -1 if new
        kept = smap >= 0
        new_of_kept = smap[kept]
        # the kept rows stay sorted only if re-indexing keeps the sources' order
        if np.any(np.diff(new_of_kept) <= 0):
            return False
        if np.any(kept) and (
            eq.max_displacement2(xs[new_of_kept], self.xs0[kept], d.period) > (0.5 * s) ** 2
        ):
            return False
        fresh = np.ones(len(xs), dtype=np.bool_)
        fresh[new_of_kept] = False
        tg = self._targets(x)
        box = self._box()
        redo = tmap < 0
        if np.any(fresh) and len(tg):
            near = NeighbourList(d.wrap(xs[fresh]), reach, sources=tg, **box)
            redo[near.indices] = True
        off0, idx0 = self._csr
        lengths = np.zeros(len(tg), dtype=np.int64)
        eq.remap_rows(off0, idx0, smap, tmap, redo, lengths)
        rows = np.flatnonzero(redo)
        if len(rows):
            nr = NeighbourList(tg[rows], reach, sources=d.wrap(xs), **box)
            eq.sort_rows(nr.offsets, nr.indices)
            lengths[rows] = np.diff(nr.offsets)
            off_r, idx_r = nr.offsets, nr.indices
        else:
            off_r, idx_r = np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int32)
        offsets = np.zeros(len(tg) + 1, dtype=off0.dtype)
        np.cumsum(lengths, out=offsets[1:])
        indices = np.empty(int(offsets[-1]), dtype=idx0.dtype)
        eq.fill_rows(off0, idx0, smap, tmap, redo, off_r, idx_r, offsets, indices)
        xs0 = np.array(xs, copy=True)
        xs0[new_of_kept] = self.xs0[kept]
        self.xs0 = xs0
        self.patches += 1
        self._store(offsets, indices, tkey, skey)
        return True


def _match(keys, targets) -> np.ndarray:
    """For each of ``keys``, the index of the same key in ``targets`` (-1: absent, or a key -1)."""
    valid = np.flatnonzero(targets != -1)
    order = valid[np.argsort(targets[valid], kind="stable")]
    sorted_t = targets[order]
    pos = np.minimum(np.searchsorted(sorted_t, keys), max(len(order) - 1, 0))
    out = np.full(len(keys), -1, dtype=np.int64)
    if len(order):
        hit = (sorted_t[pos] == keys) & (keys != -1)
        out[hit] = order[pos[hit]]
    return out
