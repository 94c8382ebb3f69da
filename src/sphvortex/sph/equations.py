r"""Numba pair loops of the weakly compressible SPH scheme (Section 3.1).

Every loop runs ``prange`` over *target* particles ``i`` and sums over the
candidate sources ``j`` of a cell-list row (``offsets``/``indices``, see
:class:`sphvortex.core.neighbours.NeighbourList`). The rows may hold more
candidates than the support (a Verlet skin): pairs with
:math:`r_{ij} \ge r_c` and the self pair are skipped exactly, and rows are
sorted by ``j``, so each sum runs over the true neighbours in increasing
``j`` whatever list was used. The results are therefore independent of the
thread count and of when the list was rebuilt (bit for bit).

Targets and sources are separate arrays so that ghost particles (solid
walls) can later be appended to the sources only; for a fluid alone both are
the fluid arrays. Vectors are ``(N, dim)`` with ``dim`` 1, 2 or 3; the loops
carry three scalar components and ignore the missing ones.

Names follow ``docs/conventions.md``: ``xij`` = :math:`x_i - x_j`,
``rij``, ``uij`` = :math:`u_i - u_j`, ``wij``, ``dwij`` = :math:`dW/dr`,
``gradwij`` = :math:`\nabla_i W_{ij} = (dW/dr)\, x_{ij}/r_{ij}`. Kernels
:math:`W = \sigma h^{-d} f(r/h)` enter by an integer code (:func:`kernel_code`)
rather than as their numba ``shape`` function, which would defeat the
on-disk cache.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..core.kernels import shape_by_code
from ..errors import ConfigError

__all__ = [
    "continuity_momentum",
    "continuity_momentum_2d_specialised",
    "density_gradient",
    "density_gradient_2d_specialised",
    "kernel_value",
    "loops",
    "mls_interpolate_2d",
    "shepard",
    "shift_sum",
    "sort_rows",
    "vorticity_2d",
    "wall_loads_2d",
]


_E9 = math.exp(-9.0)


def kernel_code(kernel) -> int:
    """Code of ``kernel.shape`` for the pair loops (:class:`ConfigError` if unsupported)."""
    if kernel.code >= 0:
        return kernel.code
    raise ConfigError(
        "kernel",
        f"kernel {kernel.name!r} has no compiled SPH pair loop; "
        "supported: gaussian, wendland-c2, cubic-spline, quintic-spline",
    )


@nb.njit(cache=True, inline="always")
def _pair(kcode, r2, h, inv, c):
    r"""Kernel value :math:`W_{ij}` and gradient factor :math:`(dW/dr)/r_{ij}`.

    ``inv`` = :math:`\sigma h^{-d}`, ``c`` = :math:`\sigma h^{-d-2}`. The
    renormalized Gaussian (code 0) is evaluated in closed form without a
    square root: :math:`W = \sigma h^{-d}(e^{-r^2/h^2} - e^{-9})`,
    :math:`(dW/dr)/r = -2\sigma h^{-d-2} e^{-r^2/h^2}`.
    """
    # multiplications by loop-invariant reciprocals, which the compiler hoists
    if kcode == 0:
        e = math.exp(-r2 * (1.0 / (h * h)))
        return inv * (e - _E9), -2.0 * c * e
    q = math.sqrt(r2) * (1.0 / h)
    f, df = shape_by_code(kcode, q)
    return inv * f, c * df / q


@nb.njit(cache=True)
def kernel_value(kcode, sigma, h, dim, r):
    """:math:`W(r)` of kernel ``kcode`` in ``dim`` dimensions (the pair loops' own evaluation)."""
    inv = sigma / h**dim
    if r * r == 0.0:
        q = 0.0
        f, _ = shape_by_code(kcode, q)
        return inv * f
    w, _ = _pair(kcode, r * r, h, inv, sigma / h ** (dim + 2))
    return w


@nb.njit(cache=True, inline="always")
def _wrap1(d, period):
    # Minimum image along one axis (period 0: open axis). One shift suffices
    # because positions are wrapped into the box after every step.
    if period > 0.0:
        half = 0.5 * period
        if d > half:
            d -= period
        elif d < -half:
            d += period
    return d


@nb.njit(cache=True, inline="always")
def _sep(xt, i, xs, j, dim, period):
    """``xij`` = x_i - x_j (minimum image) as three components."""
    d0 = _wrap1(xt[i, 0] - xs[j, 0], period[0])
    d1 = 0.0
    d2 = 0.0
    if dim > 1:
        d1 = _wrap1(xt[i, 1] - xs[j, 1], period[1])
        if dim > 2:
            d2 = _wrap1(xt[i, 2] - xs[j, 2], period[2])
    return d0, d1, d2


@nb.njit(cache=True, inline="always")
def _get(a, i, dim):
    v0 = a[i, 0]
    v1 = a[i, 1] if dim > 1 else 0.0
    v2 = a[i, 2] if dim > 2 else 0.0
    return v0, v1, v2


@nb.njit(cache=True, inline="always")
def _put(a, i, dim, v0, v1, v2):
    a[i, 0] = v0
    if dim > 1:
        a[i, 1] = v1
        if dim > 2:
            a[i, 2] = v2


@nb.njit(cache=True, parallel=True)
def remap_rows(off0, idx0, smap, tmap, redo, lengths):
    """Mark for a new search (``redo``) the rows that lost a source; length of the others.

    Row ``i`` of the new list is row ``tmap[i]`` of the old one (CSR
    ``off0``, ``idx0``) with each source ``j`` renumbered ``smap[j]``; a
    source gone (``smap[j] < 0``) makes the row one to search again.
    """
    for i in nb.prange(redo.shape[0]):
        if redo[i]:
            continue
        o = tmap[i]
        for k in range(off0[o], off0[o + 1]):
            if smap[idx0[k]] < 0:
                redo[i] = True
                break
        if not redo[i]:
            lengths[i] = off0[o + 1] - off0[o]


@nb.njit(cache=True, parallel=True)
def fill_rows(off0, idx0, smap, tmap, redo, off_r, idx_r, offsets, indices):
    """Fill the patched CSR rows: renumbered old rows, or the new search's rows in order."""
    n = redo.shape[0]
    rpos = np.empty(n, dtype=np.int64)
    c = 0
    for i in range(n):
        rpos[i] = c
        if redo[i]:
            c += 1
    for i in nb.prange(n):
        k = offsets[i]
        if redo[i]:
            r = rpos[i]
            for q in range(off_r[r], off_r[r + 1]):
                indices[k] = idx_r[q]
                k += 1
        else:
            o = tmap[i]
            for q in range(off0[o], off0[o + 1]):
                indices[k] = smap[idx0[q]]
                k += 1


@nb.njit(cache=True, parallel=True)
def sort_rows(offsets, indices):
    """Sort every row of a CSR neighbour list by source index, in place.

    Fixes the summation order to increasing ``j`` (insertion sort: rows are
    short and already partly ordered by cell).
    """
    for i in nb.prange(offsets.shape[0] - 1):
        lo = offsets[i]
        hi = offsets[i + 1]
        for k in range(lo + 1, hi):
            v = indices[k]
            m = k - 1
            while m >= lo and indices[m] > v:
                indices[m + 1] = indices[m]
                m -= 1
            indices[m + 1] = v


@nb.njit(cache=True, parallel=True)
def shepard(kcode, sigma, h, rc2, xt, xs, vs, offsets, indices, period, out):
    r"""Kernel sum :math:`\sum_j W_{ij} V_j` (Shepard normalisation, 1 in the bulk).

    Includes the self term :math:`W(0) V_i` when the target is among the
    sources (same index).
    """
    dim = xt.shape[1]
    inv = sigma / h**dim
    c = sigma / h ** (dim + 2)
    for i in nb.prange(xt.shape[0]):
        acc = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            d0, d1, d2 = _sep(xt, i, xs, j, dim, period)
            r2 = d0 * d0 + d1 * d1 + d2 * d2
            if r2 >= rc2:
                continue
            wij, _ = _pair(kcode, r2, h, inv, c)
            acc += wij * vs[j]
        out[i] = acc


@nb.njit(cache=True, inline="always")
def _min_eig_sym(m00, m01, m02, m11, m12, m22, dim):
    # Smallest eigenvalue of a symmetric matrix of order 1, 2 or 3 (closed form).
    if dim == 1:
        return m00
    if dim == 2:
        half = 0.5 * (m00 + m11)
        det = m00 * m11 - m01 * m01
        return half - math.sqrt(max(half * half - det, 0.0))
    # Trigonometric solution of the characteristic cubic (Smith 1961).
    p1 = m01 * m01 + m02 * m02 + m12 * m12
    q = (m00 + m11 + m22) / 3.0
    p2 = (m00 - q) ** 2 + (m11 - q) ** 2 + (m22 - q) ** 2 + 2.0 * p1
    p = math.sqrt(p2 / 6.0)
    if p == 0.0:
        return q
    b00, b11, b22 = (m00 - q) / p, (m11 - q) / p, (m22 - q) / p
    b01, b02, b12 = m01 / p, m02 / p, m12 / p
    r = 0.5 * (
        b00 * (b11 * b22 - b12 * b12)
        - b01 * (b01 * b22 - b12 * b02)
        + b02 * (b01 * b12 - b11 * b02)
    )
    r = min(max(r, -1.0), 1.0)
    phi = math.acos(r) / 3.0
    return q + 2.0 * p * math.cos(phi + 2.0 * math.pi / 3.0)


@nb.njit(cache=True, parallel=True)
def density_gradient(
    kcode,
    sigma,
    h,
    rc2,
    xt,
    rhot,
    xs,
    rhos,
    vs,
    offsets,
    indices,
    period,
    eig_min,
    grad,
    ok,
    facs,
    w_dx,
    big_r,
    n_exp,
    shift,
):
    r"""Renormalized density gradient :math:`\langle\nabla\rho\rangle^L_i` of δ-SPH.

    .. math::
        \langle\nabla\rho\rangle^L_i = L_i \sum_j (\rho_j - \rho_i)\,\nabla_i W_{ij} V_j,
        \qquad
        L_i = \Big[\sum_j x_{ji} \otimes \nabla_i W_{ij} V_j\Big]^{-1}

    (Marrone et al. 2011). The matrix is symmetric, since
    :math:`\nabla_i W_{ij} \parallel x_{ji}`, and equals the identity for a
    full kernel support. Where its smallest eigenvalue is below ``eig_min``
    (few neighbours: free surface, splashes) the inverse is not trusted and
    :math:`L_i = I` is used instead, i.e. the plain SPH gradient; ``ok[i]``
    records which.

    Parameters
    ----------
    grad : ndarray, shape (n_targets, dim)
        Output gradient.
    ok : ndarray of bool, shape (n_targets,)
        Output: True where the renormalization was applied.
    facs : ndarray, shape (nnz,) or (0,)
        Output, if not empty: :math:`(dW/dr)/r` of every candidate pair, 0 for
        pairs outside the support and the self pair, for
        :func:`continuity_momentum` to reuse at the same positions.
    w_dx, big_r, n_exp, shift
        If ``shift`` has ``n_targets`` rows, the shifting sum of
        :func:`shift_sum` is accumulated into it in the same pass (it needs
        the same kernel values); pass an empty ``(0, dim)`` array to skip it.
    """
    dim = xt.shape[1]
    inv = sigma / h**dim
    c = sigma / h ** (dim + 2)
    with_shift = shift.shape[0] > 0
    keep = facs.shape[0] > 0
    for i in nb.prange(xt.shape[0]):
        rhoi = rhot[i]
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        g0 = 0.0
        g1 = 0.0
        g2 = 0.0
        m00 = 0.0
        m01 = 0.0
        m02 = 0.0
        m11 = 0.0
        m12 = 0.0
        m22 = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            d0, d1, d2 = _sep(xt, i, xs, j, dim, period)
            r2 = d0 * d0 + d1 * d1 + d2 * d2
            if r2 >= rc2 or r2 == 0.0:
                if keep:
                    facs[k] = 0.0
                continue
            wij, fac = _pair(kcode, r2, h, inv, c)
            if keep:
                facs[k] = fac
            # gradwij V_j = fac V_j xij
            fac *= vs[j]
            if with_shift:
                b = (1.0 + big_r * (wij / w_dx) ** n_exp) * fac
                s0 += b * d0
                s1 += b * d1
                s2 += b * d2
            a = (rhos[j] - rhoi) * fac
            g0 += a * d0
            g1 += a * d1
            g2 += a * d2
            # x_ji (x) gradwij V_j = -fac * xij (x) xij
            m00 -= fac * d0 * d0
            m01 -= fac * d0 * d1
            m02 -= fac * d0 * d2
            m11 -= fac * d1 * d1
            m12 -= fac * d1 * d2
            m22 -= fac * d2 * d2
        lam = _min_eig_sym(m00, m01, m02, m11, m12, m22, dim)
        if lam >= eig_min:
            ok[i] = True
            if dim == 1:
                g0 = g0 / m00
            elif dim == 2:
                det = m00 * m11 - m01 * m01
                t0 = (m11 * g0 - m01 * g1) / det
                t1 = (m00 * g1 - m01 * g0) / det
                g0, g1 = t0, t1
            else:
                c00 = m11 * m22 - m12 * m12
                c01 = m02 * m12 - m01 * m22
                c02 = m01 * m12 - m02 * m11
                c11 = m00 * m22 - m02 * m02
                c12 = m01 * m02 - m00 * m12
                c22 = m00 * m11 - m01 * m01
                det = m00 * c00 + m01 * c01 + m02 * c02
                t0 = (c00 * g0 + c01 * g1 + c02 * g2) / det
                t1 = (c01 * g0 + c11 * g1 + c12 * g2) / det
                t2 = (c02 * g0 + c12 * g1 + c22 * g2) / det
                g0, g1, g2 = t0, t1, t2
        else:
            ok[i] = False
        _put(grad, i, dim, g0, g1, g2)
        if with_shift:
            _put(shift, i, dim, s0, s1, s2)


@nb.njit(cache=True, parallel=True)
def continuity_momentum(
    kcode,
    sigma,
    h,
    rc2,
    xt,
    ut,
    rhot,
    prt,
    gradt,
    xs,
    us,
    us_visc,
    rhos,
    ms,
    prs,
    grads,
    offsets,
    indices,
    facs,
    period,
    visc,
    delta,
    body,
    drho,
    du,
    drho_delta,
):
    r"""Right-hand side of (3-6) with the δ-SPH density diffusion.

    .. math::
        \dot\rho_i = -\sum_j (u_j - u_i)\cdot\nabla_i W_{ij}\, m_j
            + \delta\,\varepsilon c_0 \sum_j \psi_{ji}\cdot\nabla_i W_{ij} V_j,

        \dot u_i = -\sum_j \Big(\frac{p_i}{\rho_i^2} + \frac{p_j}{\rho_j^2}\Big)
            \nabla_i W_{ij}\, m_j
            + \frac{\nu}{\rho_0} \sum_j \pi_{ij}\, \nabla_i W_{ij}\, m_j + f,

    with :math:`\pi_{ij} = 2(n+2)\,(u_j - u_i)\cdot(x_j - x_i)/|x_j - x_i|^2`
    (Monaghan & Gingold 1983) and
    :math:`\psi_{ji} = 2(\rho_j - \rho_i)\,x_{ji}/|x_{ji}|^2
    - (\langle\nabla\rho\rangle^L_i + \langle\nabla\rho\rangle^L_j)`
    (Antuono et al. 2010). ``delta`` = 0 gives (3-6) exactly (the δ sum is
    then not evaluated).

    Parameters
    ----------
    prt, prs : ndarray
        :math:`p/\rho^2` of targets and sources.
    facs : ndarray, shape (nnz,) or (0,)
        :math:`(dW/dr)/r` per candidate from :func:`density_gradient` at the
        same positions (0 marks skipped pairs), or empty to evaluate the
        kernel here; both give the same bits.
    us, us_visc : ndarray
        Source velocities entering the divergence (continuity) and the
        viscous term; the same array for fluid sources, different mirrors
        for ghosts (Section 3.1.1).
    visc : float
        :math:`2(n+2)\,\nu/\rho_0`.
    delta : float
        :math:`\delta\,\varepsilon\,c_0` (0 disables the term).
    body : ndarray, shape (dim,)
        Body force per unit mass :math:`f`.
    drho, du : ndarray
        Outputs, shapes (n_targets,) and (n_targets, dim).
    drho_delta : ndarray, shape (n_targets,) or (0,)
        Output, if not empty: the δ-SPH part of ``drho`` alone.
    """
    dim = xt.shape[1]
    inv = sigma / h**dim
    c = sigma / h ** (dim + 2)
    use_delta = delta != 0.0
    cached = facs.shape[0] > 0
    split = drho_delta.shape[0] > 0
    b0, b1, b2 = body[0], body[1] if dim > 1 else 0.0, body[2] if dim > 2 else 0.0
    for i in nb.prange(xt.shape[0]):
        ui0, ui1, ui2 = _get(ut, i, dim)
        gi0, gi1, gi2 = 0.0, 0.0, 0.0
        if use_delta:
            gi0, gi1, gi2 = _get(gradt, i, dim)
        rhoi = rhot[i]
        pri = prt[i]
        arho = 0.0
        adiff = 0.0
        ap0 = 0.0
        ap1 = 0.0
        ap2 = 0.0
        av0 = 0.0
        av1 = 0.0
        av2 = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            if cached:
                fac = facs[k]
                if fac == 0.0:
                    continue
            j = indices[k]
            d0, d1, d2 = _sep(xt, i, xs, j, dim, period)
            r2 = d0 * d0 + d1 * d1 + d2 * d2
            if not cached:
                if r2 >= rc2 or r2 == 0.0:
                    continue
                _, fac = _pair(kcode, r2, h, inv, c)
            # gradwij = fac * xij
            mj = ms[j]
            fm = fac * mj
            uj0, uj1, uj2 = _get(us, j, dim)
            # uij . gradwij m_j  (= -(u_j - u_i) . grad m_j)
            arho += fm * ((ui0 - uj0) * d0 + (ui1 - uj1) * d1 + (ui2 - uj2) * d2)
            pp = -(pri + prs[j]) * fm
            ap0 += pp * d0
            ap1 += pp * d1
            ap2 += pp * d2
            wj0, wj1, wj2 = _get(us_visc, j, dim)
            # pi_ij / (2(n+2)) = (u_j - u_i).(x_j - x_i) / r^2 = uij . xij / r^2
            piij = ((ui0 - wj0) * d0 + (ui1 - wj1) * d1 + (ui2 - wj2) * d2) / r2
            vv = piij * fm
            av0 += vv * d0
            av1 += vv * d1
            av2 += vv * d2
            if use_delta:
                gj0, gj1, gj2 = _get(grads, j, dim)
                # psi_ji . gradwij V_j with x_ji = -xij
                psi = -fac * (
                    2.0 * (rhos[j] - rhoi) + (gi0 + gj0) * d0 + (gi1 + gj1) * d1 + (gi2 + gj2) * d2
                )
                adiff += psi * mj / rhos[j]
        drho[i] = arho + delta * adiff
        if split:
            drho_delta[i] = delta * adiff
        _put(
            du,
            i,
            dim,
            ap0 + visc * av0 + b0,
            ap1 + visc * av1 + b1,
            ap2 + visc * av2 + b2,
        )


@nb.njit(cache=True, parallel=True)
def shift_sum(kcode, sigma, h, rc2, w_dx, big_r, n_exp, xt, xs, vs, offsets, indices, period, out):
    r"""Shifting sum of δ+-SPH (Sun et al. 2017).

    .. math::
        s_i = \sum_j \Big[1 + R\Big(\frac{W_{ij}}{W(\Delta x)}\Big)^n\Big]
        \nabla_i W_{ij} V_j,

    so that the shift is :math:`\delta r_i = -\mathrm{CFL}\,\mathrm{Ma}\,(2h)^2 s_i`
    (``w_dx`` is :math:`W(\Delta x)`, ``big_r`` is :math:`R`, ``n_exp`` is :math:`n`).
    The :math:`R` term is a repulsion between close pairs that counters
    clustering.
    """
    dim = xt.shape[1]
    inv = sigma / h**dim
    c = sigma / h ** (dim + 2)
    for i in nb.prange(xt.shape[0]):
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            d0, d1, d2 = _sep(xt, i, xs, j, dim, period)
            r2 = d0 * d0 + d1 * d1 + d2 * d2
            if r2 >= rc2 or r2 == 0.0:
                continue
            wij, fac = _pair(kcode, r2, h, inv, c)
            a = (1.0 + big_r * (wij / w_dx) ** n_exp) * fac * vs[j]
            s0 += a * d0
            s1 += a * d1
            s2 += a * d2
        _put(out, i, dim, s0, s1, s2)


@nb.njit(cache=True)
def max_displacement2(x, x0, period):
    """Largest squared displacement between two position sets (minimum image)."""
    dim = x.shape[1]
    best = 0.0
    for i in range(x.shape[0]):
        d0, d1, d2 = _sep(x, i, x0, i, dim, period)
        r2 = d0 * d0 + d1 * d1 + d2 * d2
        if r2 > best:
            best = r2
    return best


# ---------------------------------------------------------------------------
# Two-dimensional specialised copies of the two hot loops (the target case):
# the same arithmetic in the same order as the generic loops above, without
# the third component, hence the generic loops' results (bit for bit in the
# measurement below; tests/test_sph_scheme.py compares them). Kept as copies
# for speed: on a 100 x 100 periodic Taylor-Green lattice (10,000 particles,
# 690,000 candidate pairs), one thread, medians of 15 interleaved repeats,
# the generic loops take
#   continuity_momentum  1.17x (cached kernel factors), 1.10x (recomputed)
#   density_gradient     1.13x
# the time of these copies, so merging them into the generic loops would
# slow every 2D run by 10-17% in its two hottest loops.
# ---------------------------------------------------------------------------
@nb.njit(cache=True, parallel=True)
def density_gradient_2d_specialised(
    kcode,
    sigma,
    h,
    rc2,
    xt,
    rhot,
    xs,
    rhos,
    vs,
    offsets,
    indices,
    period,
    eig_min,
    grad,
    ok,
    facs,
    w_dx,
    big_r,
    n_exp,
    shift,
):
    """:func:`density_gradient` for ``dim == 2`` (same arguments, same results)."""
    inv = sigma / h**2
    c = sigma / h**4
    with_shift = shift.shape[0] > 0
    keep = facs.shape[0] > 0
    p0 = period[0]
    p1 = period[1]
    for i in nb.prange(xt.shape[0]):
        rhoi = rhot[i]
        xi0 = xt[i, 0]
        xi1 = xt[i, 1]
        s0 = 0.0
        s1 = 0.0
        g0 = 0.0
        g1 = 0.0
        m00 = 0.0
        m01 = 0.0
        m11 = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            d0 = _wrap1(xi0 - xs[j, 0], p0)
            d1 = _wrap1(xi1 - xs[j, 1], p1)
            r2 = d0 * d0 + d1 * d1
            if r2 >= rc2 or r2 == 0.0:
                if keep:
                    facs[k] = 0.0
                continue
            wij, fac = _pair(kcode, r2, h, inv, c)
            if keep:
                facs[k] = fac
            fac *= vs[j]
            if with_shift:
                b = (1.0 + big_r * (wij / w_dx) ** n_exp) * fac
                s0 += b * d0
                s1 += b * d1
            a = (rhos[j] - rhoi) * fac
            g0 += a * d0
            g1 += a * d1
            m00 -= fac * d0 * d0
            m01 -= fac * d0 * d1
            m11 -= fac * d1 * d1
        half = 0.5 * (m00 + m11)
        det = m00 * m11 - m01 * m01
        lam = half - math.sqrt(max(half * half - det, 0.0))
        if lam >= eig_min:
            ok[i] = True
            t0 = (m11 * g0 - m01 * g1) / det
            t1 = (m00 * g1 - m01 * g0) / det
            g0, g1 = t0, t1
        else:
            ok[i] = False
        grad[i, 0] = g0
        grad[i, 1] = g1
        if with_shift:
            shift[i, 0] = s0
            shift[i, 1] = s1


@nb.njit(cache=True, parallel=True)
def continuity_momentum_2d_specialised(
    kcode,
    sigma,
    h,
    rc2,
    xt,
    ut,
    rhot,
    prt,
    gradt,
    xs,
    us,
    us_visc,
    rhos,
    ms,
    prs,
    grads,
    offsets,
    indices,
    facs,
    period,
    visc,
    delta,
    body,
    drho,
    du,
    drho_delta,
):
    """:func:`continuity_momentum` for ``dim == 2`` (same arguments, same results)."""
    inv = sigma / h**2
    c = sigma / h**4
    use_delta = delta != 0.0
    cached = facs.shape[0] > 0
    split = drho_delta.shape[0] > 0
    b0 = body[0]
    b1 = body[1]
    p0 = period[0]
    p1 = period[1]
    for i in nb.prange(xt.shape[0]):
        xi0 = xt[i, 0]
        xi1 = xt[i, 1]
        ui0 = ut[i, 0]
        ui1 = ut[i, 1]
        gi0 = 0.0
        gi1 = 0.0
        if use_delta:
            gi0 = gradt[i, 0]
            gi1 = gradt[i, 1]
        rhoi = rhot[i]
        pri = prt[i]
        arho = 0.0
        adiff = 0.0
        ap0 = 0.0
        ap1 = 0.0
        av0 = 0.0
        av1 = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            if cached:
                fac = facs[k]
                if fac == 0.0:
                    continue
            j = indices[k]
            d0 = _wrap1(xi0 - xs[j, 0], p0)
            d1 = _wrap1(xi1 - xs[j, 1], p1)
            r2 = d0 * d0 + d1 * d1
            if not cached:
                if r2 >= rc2 or r2 == 0.0:
                    continue
                _, fac = _pair(kcode, r2, h, inv, c)
            mj = ms[j]
            fm = fac * mj
            arho += fm * ((ui0 - us[j, 0]) * d0 + (ui1 - us[j, 1]) * d1)
            pp = -(pri + prs[j]) * fm
            ap0 += pp * d0
            ap1 += pp * d1
            piij = ((ui0 - us_visc[j, 0]) * d0 + (ui1 - us_visc[j, 1]) * d1) / r2
            vv = piij * fm
            av0 += vv * d0
            av1 += vv * d1
            if use_delta:
                psi = -fac * (
                    2.0 * (rhos[j] - rhoi) + (gi0 + grads[j, 0]) * d0 + (gi1 + grads[j, 1]) * d1
                )
                adiff += psi * mj / rhos[j]
        drho[i] = arho + delta * adiff
        if split:
            drho_delta[i] = delta * adiff
        du[i, 0] = ap0 + visc * av0 + b0
        du[i, 1] = ap1 + visc * av1 + b1


def loops(dim: int):
    """``(density_gradient, continuity_momentum)`` for dimension ``dim``."""
    if dim == 2:
        return density_gradient_2d_specialised, continuity_momentum_2d_specialised
    return density_gradient, continuity_momentum


# ---------------------------------------------------------------------------
# Fixed ghost particles (Section 3.1.1): interpolation at the mirrored nodes
# and the loads of the fluid-ghost momentum exchange (3-9). Two-dimensional,
# like the body geometry.
# ---------------------------------------------------------------------------
@nb.njit(cache=True, inline="always")
def _eig_range_sym3(m00, m01, m02, m11, m12, m22):
    # Smallest and largest eigenvalue of a symmetric 3x3 matrix (Smith 1961).
    p1 = m01 * m01 + m02 * m02 + m12 * m12
    q = (m00 + m11 + m22) / 3.0
    p2 = (m00 - q) ** 2 + (m11 - q) ** 2 + (m22 - q) ** 2 + 2.0 * p1
    p = math.sqrt(p2 / 6.0)
    if p == 0.0:
        return q, q
    b00, b11, b22 = (m00 - q) / p, (m11 - q) / p, (m22 - q) / p
    b01, b02, b12 = m01 / p, m02 / p, m12 / p
    r = 0.5 * (
        b00 * (b11 * b22 - b12 * b12)
        - b01 * (b01 * b22 - b12 * b02)
        + b02 * (b01 * b12 - b11 * b02)
    )
    r = min(max(r, -1.0), 1.0)
    phi = math.acos(r) / 3.0
    return q + 2.0 * p * math.cos(phi + 2.0 * math.pi / 3.0), q + 2.0 * p * math.cos(phi)


@nb.njit(cache=True, parallel=True)
def mls_interpolate_2d(
    kcode, sigma, h, rc2, xn, xs, vs, fields, offsets, indices, period, cond_max, val, grad, info
):
    r"""First-order moving-least-squares interpolation at the nodes ``xn`` (2D).

    At each node :math:`x^*` the linear fit :math:`f(x) \approx a +
    b\cdot(x - x^*)` minimising :math:`\sum_j W_j V_j (f_j - a - b\cdot(x_j -
    x^*))^2` is solved from

    .. math::
        M\,(a, h b)^T = \sum_j W_j V_j f_j\, (1, \hat r_j)^T,\qquad
        M = \sum_j W_j V_j \begin{pmatrix} 1 & \hat r_j^T \\ \hat r_j &
        \hat r_j \hat r_j^T\end{pmatrix},\quad \hat r_j = (x_j - x^*)/h,

    which reproduces linear fields exactly (first-order consistency). Scaling
    by :math:`h` makes the condition number :math:`\kappa(M)` independent of
    the resolution (about 2 with a full kernel support). Where
    :math:`\kappa(M) >` ``cond_max`` (few or collinear neighbours: a node
    outside the fluid near a free surface) the Shepard average
    :math:`a = \sum_j W_j V_j f_j / \sum_j W_j V_j` is used instead, with
    :math:`b = 0`.

    Parameters
    ----------
    fields : ndarray, shape (n_sources, nf)
        Source values, one column per field.
    val : ndarray, shape (n_nodes, nf)
        Output values :math:`a`.
    grad : ndarray, shape (n_nodes, nf, 2)
        Output gradients :math:`b` (0 under the Shepard fallback).
    info : ndarray, shape (n_nodes, 2)
        Output: Shepard sum :math:`\sum_j W_j V_j` and 1.0 where MLS was used,
        0.0 where Shepard was (or nothing, if the sum is 0).
    """
    nf = fields.shape[1]
    inv = sigma / (h * h)
    c = sigma / h**4
    ih = 1.0 / h
    p0 = period[0]
    p1 = period[1]
    for k in nb.prange(xn.shape[0]):
        acc = np.zeros((nf, 3))
        m00 = 0.0
        m01 = 0.0
        m02 = 0.0
        m11 = 0.0
        m12 = 0.0
        m22 = 0.0
        for q in range(offsets[k], offsets[k + 1]):
            j = indices[q]
            # x_j - x* (the fit's own coordinate), minimum image
            d0 = _wrap1(xs[j, 0] - xn[k, 0], p0)
            d1 = _wrap1(xs[j, 1] - xn[k, 1], p1)
            r2 = d0 * d0 + d1 * d1
            if r2 >= rc2:
                continue
            wij, _ = _pair(kcode, r2, h, inv, c)
            w = wij * vs[j]
            r0 = d0 * ih
            r1 = d1 * ih
            m00 += w
            m01 += w * r0
            m02 += w * r1
            m11 += w * r0 * r0
            m12 += w * r0 * r1
            m22 += w * r1 * r1
            for f in range(nf):
                a = w * fields[j, f]
                acc[f, 0] += a
                acc[f, 1] += a * r0
                acc[f, 2] += a * r1
        info[k, 0] = m00
        lo, hi = _eig_range_sym3(m00, m01, m02, m11, m12, m22)
        if m00 > 0.0 and lo > 0.0 and hi <= cond_max * lo:
            info[k, 1] = 1.0
            c00 = m11 * m22 - m12 * m12
            c01 = m02 * m12 - m01 * m22
            c02 = m01 * m12 - m02 * m11
            c11 = m00 * m22 - m02 * m02
            c12 = m01 * m02 - m00 * m12
            c22 = m00 * m11 - m01 * m01
            det = m00 * c00 + m01 * c01 + m02 * c02
            for f in range(nf):
                g0, g1, g2 = acc[f, 0], acc[f, 1], acc[f, 2]
                val[k, f] = (c00 * g0 + c01 * g1 + c02 * g2) / det
                grad[k, f, 0] = (c01 * g0 + c11 * g1 + c12 * g2) / det * ih
                grad[k, f, 1] = (c02 * g0 + c12 * g1 + c22 * g2) / det * ih
        else:
            info[k, 1] = 0.0
            for f in range(nf):
                val[k, f] = acc[f, 0] / m00 if m00 > 0.0 else 0.0
                grad[k, f, 0] = 0.0
                grad[k, f, 1] = 0.0


@nb.njit(cache=True, parallel=True)
def vorticity_2d(kcode, sigma, h, rc2, xt, ut, xs, us, vs, offsets, indices, period, out):
    r"""Particle vorticity, the SPH curl of the velocity in difference form.

    .. math::
        \omega_i = \sum_j V_j\,\nabla_i W_{ij}\times(u_j - u_i)
        = \sum_j V_j \frac{1}{r_{ij}}\frac{dW}{dr}
          \big(y_{ij}\,u_{ij,x} - x_{ij}\,u_{ij,y}\big),

    the curl of the kernel interpolant of (2-23) with the value at
    :math:`x_i` subtracted, so a uniform stream gives zero exactly and a
    rigid rotation :math:`2\Omega` in the bulk. Ghost sources (no-slip
    mirrored velocity) complete the support at a wall, which gives the wall
    vorticity of the boundary layer.
    """
    inv = sigma / (h * h)
    c = sigma / h**4
    p0 = period[0]
    p1 = period[1]
    for i in nb.prange(xt.shape[0]):
        acc = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            xij = _wrap1(xt[i, 0] - xs[j, 0], p0)
            yij = _wrap1(xt[i, 1] - xs[j, 1], p1)
            r2 = xij * xij + yij * yij
            if r2 >= rc2 or r2 == 0.0:
                continue
            _, dwij_r = _pair(kcode, r2, h, inv, c)
            uij_x = ut[i, 0] - us[j, 0]
            uij_y = ut[i, 1] - us[j, 1]
            acc += vs[j] * dwij_r * (yij * uij_x - xij * uij_y)
        out[i] = acc


@nb.njit(cache=True, parallel=True)
def wall_loads_2d(
    kcode,
    sigma,
    h,
    rc2,
    xt,
    ut,
    prt,
    mt,
    xs,
    us_visc,
    ms,
    prs,
    n_fluid,
    ghost_wall,
    centre,
    offsets,
    indices,
    facs,
    period,
    visc,
    out,
):
    r"""Per-fluid-particle loads on every wall by the momentum exchange (3-9).

    .. math::
        F_b = -\sum_{i\in\text{fluid}}\sum_{j\in\text{ghosts of } b} m_i\Big[
        -\Big(\frac{p_i}{\rho_i^2} + \frac{p_j}{\rho_j^2}\Big)
        + \frac{\nu}{\rho_0}\pi_{ij}\Big]\nabla_i W_{ij}\, m_j,

    the force of the fluid on body :math:`b`: minus the force its ghosts
    exert on the fluid in (3-6), by the antisymmetry of the pair terms. The
    moment about ``centre[b]`` takes each pair force at its ghost.

    ``out[i, b]`` receives (pressure :math:`F_x, F_y, M_z`, viscous
    :math:`F_x, F_y, M_z`) of target ``i`` on wall ``b``; summing it over
    ``i`` in numpy keeps the total independent of the thread count. Sources
    ``j >= n_fluid`` are ghosts, ``ghost_wall[j - n_fluid]`` their wall; rows
    are sorted by ``j``, so the ghosts end each row.
    """
    inv = sigma / (h * h)
    c = sigma / h**4
    cached = facs.shape[0] > 0
    p0 = period[0]
    p1 = period[1]
    for i in nb.prange(xt.shape[0]):
        for b in range(out.shape[1]):
            for q in range(6):
                out[i, b, q] = 0.0
        for k in range(offsets[i + 1] - 1, offsets[i] - 1, -1):
            j = indices[k]
            if j < n_fluid:
                break
            if cached:
                fac = facs[k]
                if fac == 0.0:
                    continue
            d0 = _wrap1(xt[i, 0] - xs[j, 0], p0)
            d1 = _wrap1(xt[i, 1] - xs[j, 1], p1)
            r2 = d0 * d0 + d1 * d1
            if not cached:
                if r2 >= rc2 or r2 == 0.0:
                    continue
                _, fac = _pair(kcode, r2, h, inv, c)
            b = ghost_wall[j - n_fluid]
            fm = fac * ms[j] * mt[i]
            # minus the pair force on fluid particle i
            pp = (prt[i] + prs[j]) * fm
            piij = ((ut[i, 0] - us_visc[j, 0]) * d0 + (ut[i, 1] - us_visc[j, 1]) * d1) / r2
            vv = -visc * piij * fm
            a0 = xs[j, 0] - centre[b, 0]
            a1 = xs[j, 1] - centre[b, 1]
            out[i, b, 0] += pp * d0
            out[i, b, 1] += pp * d1
            out[i, b, 2] += pp * (a0 * d1 - a1 * d0)
            out[i, b, 3] += vv * d0
            out[i, b, 4] += vv * d1
            out[i, b, 5] += vv * (a0 * d1 - a1 * d0)
