r"""Fixed-radius neighbour search with a cell-linked list, in 1, 2 and 3 dimensions.

Every pair loop of the package (SPH sums, vortex near fields, mean-field
forces) needs, for each target particle :math:`i`, the source particles
:math:`j` with :math:`|x_i - x_j| < r_c`. :class:`NeighbourList` finds them
by binning the sources into cells of side at least :math:`r_c`, so only the
:math:`3^d` cells around a target are scanned.

Layout of the result (CSR, as in :class:`scipy.sparse.csr_matrix`): the
neighbours of target ``i`` are ``indices[offsets[i]:offsets[i + 1]]``, with
separations ``xij`` (:math:`x_i - x_j`, minimum image on periodic axes) and
distances ``rij`` in the same rows (names as in ``docs/conventions.md``).

Design notes
------------
- Internally every problem is 3D: missing axes are padded *in front* with a
  zero coordinate and a single cell, so one compiled loop serves 1D, 2D and
  3D, and the innermost cell loop runs along the last real axis, where cells
  are contiguous in memory.
- The search writes into a preallocated ``(n_targets, capacity + 1)`` int32
  buffer and keeps counting past the capacity; if any target overflowed, the
  buffer is reallocated to the exact maximum count and the search is redone,
  so no neighbour is ever dropped. The rows are then compacted *in place*
  into the CSR ``indices``, which is a view of that buffer: the list costs
  one buffer, about ``4 * (max count + 1/8 headroom)`` bytes per target,
  instead of a buffer plus a separate index array (at 1e6 SPH particles with
  a Verlet skin, ~400 B per particle instead of ~1 KB). The capacity is
  tightened to the maximum count plus 1/8 after each build whenever it had
  more than 1/4 slack.
- ``prange`` runs over targets and each target scans its cells in a fixed
  order, so the result (including the order of each target's neighbours) is
  independent of the thread count. That is also what allows small searches
  to run on one thread, where the pool's wake-up would dominate.
"""

from __future__ import annotations

import contextlib
import math

import numba as nb
import numpy as np

from ..errors import ConfigError, SimulationError

__all__ = ["NeighbourList", "wrap_positions"]

# Cells are made a little wider than the radius so that rounding in
# (x - lower) * inv_cell can never put two true neighbours two cells apart.
_CELL_MARGIN = 1e-8
# Upper bound on the number of cells per source particle: it keeps memory
# bounded when a few stray particles stretch an open box (cells then get
# wider than the radius, which stays correct, only slower).
_CELLS_PER_SOURCE = 4
_MIN_CELLS = 64
_INDEX_MAX = np.iinfo(np.int32).max
# Below this many targets the search runs on one thread: waking the thread
# pool costs more than the search (tens of microseconds idle, milliseconds on
# an oversubscribed machine), and the result is the same either way.
_PARALLEL_MIN_TARGETS = 512


@contextlib.contextmanager
def _threads_for(n_targets):
    threads = nb.get_num_threads()
    serial = threads > 1 and n_targets < _PARALLEL_MIN_TARGETS
    if serial:
        nb.set_num_threads(1)
    try:
        yield
    finally:
        if serial:
            nb.set_num_threads(threads)


# ---------------------------------------------------------------------------
# numba kernels
# ---------------------------------------------------------------------------
@nb.njit(cache=True, inline="always")
def _cell_of(v, n):
    # Clipping (rather than failing) is what lets targets lie outside the
    # sources' open-axis grid: every source within the radius of a clipped
    # target is still in the edge cell, because cells are >= radius wide.
    if v <= 0.0:
        return 0
    if v >= n:
        return n - 1
    return int(v)


@nb.njit(cache=True, inline="always")
def _stencil(c, n, periodic):
    # First cell and number of cells of the 3-cell stencil along one axis.
    # With fewer than 3 periodic cells the stencil would visit a cell twice
    # and report duplicates, so it then visits every cell once instead.
    if periodic:
        if n < 3:
            return 0, n
        return (c - 1) if c > 0 else (n - 1), 3
    first = c - 1 if c > 0 else 0
    last = c + 1 if c + 1 < n else n - 1
    return first, last - first + 1


@nb.njit(cache=True, inline="always")
def _min_image(d, periodic, half, length):
    # Minimum image of the separation d along one axis, by the sign of the raw
    # difference (not by the image cell), so that it is the same float
    # arithmetic as a brute-force search.
    if periodic:
        if d > half:
            return d - length
        if d < -half:
            return d + length
    return d


@nb.njit(cache=True)
def _wrap(x3, lower, length, periodic):
    for i in range(x3.shape[0]):
        for a in range(3):
            if periodic[a]:
                y = lower[a] + (x3[i, a] - lower[a]) % length[a]
                # lower + (L - tiny) can round up to the upper face.
                if y >= lower[a] + length[a]:
                    y = lower[a]
                x3[i, a] = y


@nb.njit(cache=True)
def _cells(x3, lower, inv, nc):
    out = np.empty(x3.shape[0], dtype=np.int64)
    for i in range(x3.shape[0]):
        c0 = _cell_of((x3[i, 0] - lower[0]) * inv[0], nc[0])
        c1 = _cell_of((x3[i, 1] - lower[1]) * inv[1], nc[1])
        c2 = _cell_of((x3[i, 2] - lower[2]) * inv[2], nc[2])
        out[i] = (c0 * nc[1] + c1) * nc[2] + c2
    return out


@nb.njit(cache=True)
def _counting_sort(cell, ncells):
    # Stable, so particles of a cell keep their input order and the
    # neighbour order is a function of the input only.
    start = np.zeros(ncells + 1, dtype=np.int64)
    for i in range(cell.shape[0]):
        start[cell[i] + 1] += 1
    for c in range(ncells):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(cell.shape[0], dtype=np.int64)
    for i in range(cell.shape[0]):
        c = cell[i]
        order[fill[c]] = i
        fill[c] += 1
    return order, start


@nb.njit(cache=True, parallel=True)
def _scan(xt, torder, xs, sidx, start, lower, inv, nc, periodic, length, r2max, skip_self, buf):
    """Slots ``s`` (into the cell-sorted sources) of each target's neighbours.

    Keeps at most ``buf.shape[1] - 1`` slots per target (the last column is
    scratch) and returns the true counts, which may exceed that (overflow).
    """
    nt = xt.shape[0]
    last = buf.shape[1] - 1
    keep_self = not skip_self
    counts = np.empty(nt, dtype=np.int64)
    nc0, nc1, nc2 = nc[0], nc[1], nc[2]
    p0, p1, p2 = periodic[0], periodic[1], periodic[2]
    l0, l1, l2 = length[0], length[1], length[2]
    h0, h1, h2 = 0.5 * l0, 0.5 * l1, 0.5 * l2
    # Targets in cell order: consecutive targets scan the same source cells.
    for k in nb.prange(nt):
        i = torder[k]
        x0 = xt[i, 0]
        x1 = xt[i, 1]
        x2 = xt[i, 2]
        f0, n0 = _stencil(_cell_of((x0 - lower[0]) * inv[0], nc0), nc0, p0)
        f1, n1 = _stencil(_cell_of((x1 - lower[1]) * inv[1], nc1), nc1, p1)
        f2, n2 = _stencil(_cell_of((x2 - lower[2]) * inv[2], nc2), nc2, p2)
        e2 = f2 + n2
        cnt = 0
        for k0 in range(n0):
            a0 = f0 + k0
            if a0 >= nc0:
                a0 -= nc0
            for k1 in range(n1):
                a1 = f1 + k1
                if a1 >= nc1:
                    a1 -= nc1
                base = (a0 * nc1 + a1) * nc2
                # Along the last axis the stencil cells are contiguous in the
                # sorted sources: one run, or two when it wraps periodically.
                for run in range(2):
                    if run == 0:
                        s_lo = start[base + f2]
                        s_hi = start[base + min(e2, nc2)]
                    elif e2 > nc2:
                        s_lo = start[base]
                        s_hi = start[base + e2 - nc2]
                    else:
                        break
                    for s in range(s_lo, s_hi):
                        d0 = _min_image(x0 - xs[s, 0], p0, h0, l0)
                        d1 = _min_image(x1 - xs[s, 1], p1, h1, l1)
                        d2 = _min_image(x2 - xs[s, 2], p2, h2, l2)
                        r2 = d0 * d0 + d1 * d1 + d2 * d2
                        # Branch-free accept: about a third of the candidates
                        # are accepted, a branch on it would mispredict often.
                        # The slot is written anyway and kept only if accepted;
                        # the last column is scratch, so a full row is never
                        # overwritten (past it the search is redone). Self is excluded by
                        # index, not by r == 0, so coincident distinct
                        # particles still see each other.
                        buf[i, min(cnt, last)] = s
                        cnt += (r2 < r2max) & (keep_self | (sidx[s] != i))
        counts[i] = cnt
    return counts


@nb.njit(cache=True, parallel=True)
def _resolve(xt, xs, sidx, buf, offsets, periodic, length, first_axis, xij, rij):
    # Slots -> source indices, row by row in place (rows are independent);
    # geometry is recomputed for accepted pairs only (a fraction of the
    # scanned candidates), with the same arithmetic as _scan.
    nt = xt.shape[0]
    geometry = rij.shape[0] > 0
    for i in nb.prange(nt):
        o = offsets[i]
        for k in range(offsets[i + 1] - o):
            s = buf[i, k]
            buf[i, k] = sidx[s]
            if geometry:
                r2 = 0.0
                for a in range(3):
                    d = _min_image(xt[i, a] - xs[s, a], periodic[a], 0.5 * length[a], length[a])
                    r2 += d * d
                    if a >= first_axis:
                        xij[o + k, a - first_axis] = d
                rij[o + k] = math.sqrt(r2)


@nb.njit(cache=True)
def _pack_rows(flat, width, offsets):
    # Move row i from flat[i * width:] to flat[offsets[i]:], in increasing i.
    # Safe in place and serial: offsets[i] <= i * (width - 1) < i * width, so
    # each destination starts at or before its source, and it ends at
    # offsets[i + 1] <= (i + 1) * (width - 1), before the next row's source.
    for i in range(offsets.shape[0] - 1):
        o = offsets[i]
        src = i * width
        if o == src:
            continue
        for k in range(offsets[i + 1] - o):
            flat[o + k] = flat[src + k]


# ---------------------------------------------------------------------------
# Python API
# ---------------------------------------------------------------------------
def _as_positions(x, name, dim=None):
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 2 or not 1 <= x.shape[1] <= 3:
        raise ConfigError(name, f"positions must have shape (N, dim) with dim 1..3, got {x.shape}")
    if dim is not None and x.shape[1] != dim:
        raise ConfigError(name, f"expected dimension {dim}, got {x.shape[1]}")
    if x.shape[0] > _INDEX_MAX:
        raise ConfigError(name, f"at most {_INDEX_MAX} particles (int32 indices)")
    bad = int(np.count_nonzero(~np.isfinite(x).all(axis=1))) if x.size else 0
    if bad:
        raise SimulationError(f"{bad} of {x.shape[0]} particles have non-finite positions ({name})")
    return x


def _pad3(x):
    out = np.zeros((x.shape[0], 3))
    out[:, 3 - x.shape[1] :] = x
    return out


def _per_axis(value, dim, dtype, name):
    # A scalar or one value per axis; numpy's own broadcast error would not
    # say which argument was wrong.
    try:
        a = np.asarray(value, dtype=dtype)
    except (TypeError, ValueError):
        raise ConfigError(name, f"expected a scalar or {dim} values, got {value!r}") from None
    if a.ndim > 1 or (a.ndim == 1 and a.shape[0] not in (1, dim)):
        raise ConfigError(name, f"expected a scalar or {dim} values, got shape {a.shape}")
    return np.broadcast_to(a, (dim,)).copy()


def _parse_box(box, periodic, dim):
    per = _per_axis(periodic, dim, np.bool_, "periodic")
    if box is None:
        if per.any():
            raise ConfigError("periodic", "periodic axes need a box=(lower, upper)")
        return None, None, per
    try:
        lower, upper = box
    except (TypeError, ValueError):
        raise ConfigError("box", "expected (lower, upper)") from None
    lower = _per_axis(lower, dim, np.float64, "box")
    upper = _per_axis(upper, dim, np.float64, "box")
    if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper)) and np.all(upper > lower)):
        raise ConfigError("box", f"need finite lower < upper, got {lower} and {upper}")
    return lower, upper, per


def wrap_positions(x, box, periodic=True) -> np.ndarray:
    """Copy of ``x`` with the periodic axes wrapped into ``[lower, upper)``.

    Parameters
    ----------
    x : array_like, shape (N, dim)
        Positions.
    box : (array_like, array_like)
        Lower and upper corners, each of length ``dim`` (or scalars).
    periodic : bool or sequence of bool
        Which axes are periodic (one flag, or one per axis); the others are
        copied unchanged.

    Returns
    -------
    ndarray, shape (N, dim)
    """
    x = _as_positions(x, "x")
    dim = x.shape[1]
    lower, upper, per = _parse_box(box, periodic, dim)
    if lower is None:  # no box, hence no periodic axis
        return x.copy()
    x3 = _pad3(x)
    lo3, len3, per3 = np.zeros(3), np.ones(3), np.zeros(3, dtype=np.bool_)
    lo3[3 - dim :], len3[3 - dim :], per3[3 - dim :] = lower, upper - lower, per
    _wrap(x3, lo3, len3, per3)
    return x3[:, 3 - dim :].copy()


class NeighbourList:
    r"""All source particles within ``radius`` of each target particle.

    Parameters
    ----------
    x : array_like, shape (N, dim)
        Target positions, ``dim`` = 1, 2 or 3.
    radius : float
        Search radius :math:`r_c > 0`; pairs with :math:`|x_i - x_j| < r_c`
        (strictly) are neighbours, matching kernels that vanish at the
        support radius.
    box : (array_like, array_like), optional
        Lower and upper corners of the domain. Required if any axis is
        periodic; on open axes it is only used by ``outside="raise"``.
    periodic : bool or sequence of bool
        Periodicity, one flag or one per axis. Positions are wrapped into the
        box along periodic axes and separations use the minimum image, which
        needs ``2 * radius <= upper - lower`` on those axes.
    sources : array_like, shape (M, dim), optional
        Source positions (e.g. SPH ghosts, vortex blobs seen from grid nodes);
        default: the targets themselves.
    include_self : bool
        Whether target ``i`` lists itself (only when ``sources`` is None).
        True suits SPH sums, which include the self term :math:`W(0)`;
        False suits singular pair sums (Biot–Savart).
    geometry : bool
        Whether to store ``xij`` and ``rij`` (``(nnz, dim)`` and ``(nnz,)``
        floats, the bulk of the memory); if False they are empty.
    outside : {"grow", "raise"}
        What to do with particles outside ``box`` along open axes: "grow"
        lets the cell grid cover wherever the particles are; "raise" raises
        :class:`SimulationError` saying how many left the domain (it needs
        ``box``).
    capacity : int, optional
        Initial neighbours-per-target storage; estimated from the density if
        None. Too small only costs a second pass, never drops neighbours.

    Attributes
    ----------
    offsets : ndarray of int64, shape (N + 1,)
        Neighbours of target ``i`` are rows ``offsets[i]:offsets[i + 1]``.
    indices : ndarray of int32, shape (nnz,)
        Source index ``j`` of every pair, in a fixed order per target that
        depends on the input only (not on the thread count).
    xij : ndarray, shape (nnz, dim)
        :math:`x_i - x_j`, minimum image on periodic axes.
    rij : ndarray, shape (nnz,)
        :math:`|x_i - x_j|`.
    counts : ndarray of int64, shape (N,)
        Number of neighbours of each target.
    capacity : int
        Per-target storage used by the next :meth:`update`.
    n_overflows : int
        Searches redone in the last build because the capacity was exceeded
        (0 or 1).

    Notes
    -----
    The arrays are views into storage that :meth:`update` overwrites in
    place (reusing it saves the page faults of fresh allocations): copy them
    to keep an old list.

    Examples
    --------
    >>> x = np.random.default_rng(0).random((1000, 2))
    >>> nl = NeighbourList(x, 0.05, box=([0, 0], [1, 1]), periodic=True)
    >>> j = nl[0]                       # neighbours of particle 0
    >>> i, j = nl.pairs()               # all pairs, for vectorised sums
    """

    def __init__(
        self,
        x,
        radius: float,
        box=None,
        periodic=False,
        *,
        sources=None,
        include_self: bool = True,
        geometry: bool = True,
        outside: str = "grow",
        capacity: int | None = None,
    ):
        radius = float(radius)
        # radius**2 must be finite too: the search compares squared distances.
        if not (radius > 0.0 and math.isfinite(radius * radius)):
            raise ConfigError("radius", f"must be > 0 with a finite square, got {radius}")
        if outside not in ("grow", "raise"):
            raise ConfigError("outside", f"expected 'grow' or 'raise', got {outside!r}")
        if outside == "raise" and box is None:
            raise ConfigError("outside", "'raise' needs a box=(lower, upper) to check against")
        if sources is not None and not include_self:
            raise ConfigError(
                "include_self", "only applies when the sources are the targets (sources=None)"
            )
        if capacity is not None and int(capacity) < 1:
            raise ConfigError("capacity", f"must be >= 1, got {capacity}")
        x = _as_positions(x, "x")
        self.dim = x.shape[1]
        self.radius = radius
        self.lower, self.upper, per = _parse_box(box, periodic, self.dim)
        self.periodic = tuple(bool(p) for p in per)
        if self.lower is not None:
            length = self.upper - self.lower
            short = per & (length < 2.0 * radius)
            if short.any():
                raise ConfigError(
                    "radius",
                    f"2 * radius = {2 * radius:g} exceeds the periodic box length "
                    f"{length[short].min():g}: the minimum image would be ambiguous",
                )
        self.include_self = bool(include_self)
        self.geometry = bool(geometry)
        self.outside = outside
        self.capacity = None if capacity is None else int(capacity)
        self.n_overflows = 0
        self._buf = np.empty((0, 0), dtype=np.int32)
        self._xij, self._rij = np.empty((0, self.dim)), np.empty(0)
        self.indices = np.empty(0, dtype=np.int32)
        self.update(x, sources)

    # ---- building --------------------------------------------------------
    def update(self, x, sources=None) -> NeighbourList:
        """Redo the search for new positions, keeping the settings and storage.

        Parameters
        ----------
        x : array_like, shape (N, dim)
            Target positions (N may change).
        sources : array_like, shape (M, dim), optional
            Source positions; None means the targets themselves.

        Returns
        -------
        NeighbourList
            ``self``, for chaining.
        """
        dim = self.dim
        xt = _as_positions(x, "x", dim)
        same = sources is None
        if not same and not self.include_self:
            raise ConfigError("include_self", "only applies when sources=None")
        xs = xt if same else _as_positions(sources, "sources", dim)
        self._check_outside(xt, None if same else xs)

        off = 3 - dim
        per3 = np.zeros(3, dtype=np.bool_)
        per3[off:] = self.periodic
        lo3, len3 = np.zeros(3), np.ones(3)
        if self.lower is not None:
            lo3[off:], len3[off:] = self.lower, self.upper - self.lower

        xt3 = _pad3(xt)
        _wrap(xt3, lo3, len3, per3)
        if same:
            xs3 = xt3
        else:
            xs3 = _pad3(xs)
            _wrap(xs3, lo3, len3, per3)
        nt, ns = xt3.shape[0], xs3.shape[0]

        grid_lo, inv, nc = self._grid(xs3 if ns else xt3, lo3, len3, per3, off, max(ns, 1))
        ncells = int(np.prod(nc))
        sorder, start = _counting_sort(_cells(xs3, grid_lo, inv, nc), ncells)
        if same:
            torder = sorder
        else:
            torder, _ = _counting_sort(_cells(xt3, grid_lo, inv, nc), ncells)
        xs_sorted = np.ascontiguousarray(xs3[sorder])
        sidx = sorder.astype(np.int32)
        r2max = self.radius * self.radius
        skip_self = same and not self.include_self

        if self.capacity is None:
            self.capacity = self._estimate_capacity(nt, ns, nc, inv, off)
        cap = max(1, min(self.capacity, ns))
        self.n_overflows = 0
        while True:
            if self._buf.shape != (nt, cap + 1):
                # drop the old buffer (and the index view of it) first, so the
                # two never coexist at the memory peak
                self._buf = self.indices = None
                self._buf = np.empty((nt, cap + 1), dtype=np.int32)
            with _threads_for(nt):
                counts = _scan(
                    xt3,
                    torder,
                    xs_sorted,
                    sidx,
                    start,
                    grid_lo,
                    inv,
                    nc,
                    per3,
                    len3,
                    r2max,
                    skip_self,
                    self._buf,
                )
            maxc = int(counts.max()) if nt else 0
            if maxc <= cap:
                break
            # Exact maximum is known, so one more pass always suffices; the
            # headroom spares a reallocation when particles move a little.
            self.n_overflows += 1
            cap = min(maxc + maxc // 8 + 2, max(ns, 1))
        # Tighten storage with more than 1/4 slack (a first estimate, or after a
        # splash spreads out) to the maximum plus 1/8: the buffer is the list.
        tight = max(1, maxc + maxc // 8 + 2)
        self.capacity = cap if cap <= maxc + maxc // 4 + 2 else tight

        offsets = np.zeros(nt + 1, dtype=np.int64)
        np.cumsum(counts, out=offsets[1:])
        nnz = int(offsets[-1])
        if self.geometry and (self._rij.shape[0] < nnz or self._rij.shape[0] > 2 * nnz + 1024):
            # Reused between updates: first-touch page faults on fresh
            # arrays cost a sizeable part of the search.
            size = nnz + nnz // 8 + 16
            self._xij = np.empty((size, dim))
            self._rij = np.empty(size)
        xij = self._xij[: nnz if self.geometry else 0]
        rij = self._rij[: nnz if self.geometry else 0]
        with _threads_for(nt):
            _resolve(xt3, xs_sorted, sidx, self._buf, offsets, per3, len3, off, xij, rij)
        flat = self._buf.reshape(-1)
        _pack_rows(flat, self._buf.shape[1], offsets)
        indices = flat[:nnz]
        self.offsets, self.indices, self.counts = offsets, indices, counts
        self.xij, self.rij = xij, rij
        self.n_sources = ns
        return self

    def _check_outside(self, xt, xs=None):
        if self.outside != "raise" or self.lower is None:
            return
        open_ax = ~np.asarray(self.periodic)
        if not open_ax.any():
            return
        bad, total = 0, 0
        for x in (xt,) if xs is None else (xt, xs):
            xo = x[:, open_ax]
            lo, hi = self.lower[open_ax], self.upper[open_ax]
            bad += int(np.count_nonzero(((xo < lo) | (xo > hi)).any(axis=1)))
            total += x.shape[0]
        if bad:
            raise SimulationError(
                f"{bad} of {total} particles left the domain "
                f"[{self.lower.tolist()}, {self.upper.tolist()}] along open axes"
            )

    def _grid(self, xs3, lo3, len3, per3, off, ns):
        """Grid origin, inverse cell width and cell count per (padded) axis."""
        wide = self.radius * (1.0 + _CELL_MARGIN)
        grid_lo = np.zeros(3)
        extent = np.zeros(3)
        for a in range(off, 3):
            if per3[a]:
                grid_lo[a], extent[a] = lo3[a], len3[a]
            elif xs3.shape[0]:
                grid_lo[a] = xs3[:, a].min()
                extent[a] = xs3[:, a].max() - grid_lo[a]
        cap = _CELLS_PER_SOURCE * ns + _MIN_CELLS
        nc = np.ones(3, dtype=np.int64)
        for a in range(off, 3):
            # min() first: extent / wide may overflow to inf for stray particles.
            nc[a] = max(1, int(min(extent[a] / wide, cap)))
        active = max(1, int(np.count_nonzero(nc > 1)))
        while np.prod(nc.astype(np.float64)) > cap:
            shrink = (np.prod(nc.astype(np.float64)) / cap) ** (1.0 / active)
            nc = np.maximum(1, (nc / max(shrink, 1.01)).astype(np.int64))
        inv = np.zeros(3)
        for a in range(off, 3):
            if nc[a] > 1:
                inv[a] = nc[a] / extent[a]
        return grid_lo, inv, nc

    def _estimate_capacity(self, nt, ns, nc, inv, off):
        if ns == 0 or nt == 0:
            return 1
        # Mean count for sources spread evenly over their grid, plus half for
        # fluctuations (the buffer is the list, so its slack is memory); an
        # underestimate only costs one extra pass. The ball
        # to grid volume ratio is built from per-axis ratios <= 1, since
        # radius**dim alone may overflow.
        r = self.radius
        ratio = {1: 1.0, 2: math.pi / 4.0, 3: math.pi / 6.0}[self.dim]
        for a in range(off, 3):
            width = nc[a] / inv[a] if inv[a] > 0 else 0.0
            ratio *= r / max(0.5 * width, r)
        return int(min(ns, 1.5 * ns * ratio + 8))

    # ---- access ----------------------------------------------------------
    @property
    def n_targets(self) -> int:
        """Number of target particles."""
        return self.counts.shape[0]

    @property
    def nnz(self) -> int:
        """Total number of (target, source) pairs."""
        return self.indices.shape[0]

    def __len__(self) -> int:
        return self.n_targets

    def __getitem__(self, i: int) -> np.ndarray:
        """Source indices of the neighbours of target ``i`` (a view)."""
        return self.indices[self.offsets[i] : self.offsets[i + 1]]

    def pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """Target and source index of every pair, ``(i, j)``, each of shape (nnz,)."""
        i = np.repeat(np.arange(self.n_targets, dtype=np.int32), self.counts)
        return i, self.indices

    def to_sparse(self, values=None):
        """The pairs as a :class:`scipy.sparse.csr_matrix` of shape (n_targets, n_sources).

        Parameters
        ----------
        values : array_like, shape (nnz,), optional
            Entry of each pair (e.g. kernel values); default ``rij``. Zero
            entries (the self pair) are stored explicitly.
        """
        from scipy.sparse import csr_matrix

        data = self.rij if values is None else np.asarray(values)
        if data.shape != (self.nnz,):
            raise ConfigError("values", f"need shape ({self.nnz},), got {data.shape}")
        return csr_matrix(
            (data, self.indices, self.offsets), shape=(self.n_targets, self.n_sources)
        )

    def __repr__(self) -> str:
        return (
            f"NeighbourList(dim={self.dim}, radius={self.radius:g}, targets={self.n_targets}, "
            f"sources={self.n_sources}, pairs={self.nnz}, periodic={self.periodic})"
        )
