r"""Kernel-summation volumes of a particle set and their spread near bodies.

The volume of particle :math:`i` among sources :math:`j` of volumes
:math:`w_j V_0` is :math:`V_i = 1/\sum_j w_j W_{ij}` ((3-2) with
:math:`m_j/\rho_j = V_j`). Its spread over the fluid particles near the
bodies (:func:`volume_spread`: standard deviation over mean, and largest
relative deviation from the mean, over the particles within ``band``
kernel supports of a body and at least one support inside the region, so
that their supports are complete) is the quality figure of a particle set:
of the packing (:mod:`sphvortex.sph.packing`, Colagrossi et al. 2012) and of
a wall's ghosts (:func:`sphvortex.sph.body_layers.wall_quality`).

The pair loop runs ``prange`` over the targets and sums each row of a
:class:`~sphvortex.core.neighbours.NeighbourList` in its fixed order, so the
result does not depend on the thread count.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from ..core.kernels import get_kernel, kernels, shape_by_code
from ..core.neighbours import NeighbourList
from ..errors import ConfigError, check_positive

__all__ = ["VolumeSpread", "compiled_kernel", "kernel_volumes", "volume_spread"]


@nb.njit(cache=True, parallel=True)
def _kernel_sum(kcode, c, h, rc2, xt, xs, ws, offsets, indices, out):
    r"""``out[i]`` = :math:`\sum_j w_j W_{ij}`, self term included (``c`` = :math:`\sigma h^{-2}`).

    ``ws`` are the sources' volumes over :math:`V_0`.
    """
    inv_h = 1.0 / h
    for i in nb.prange(xt.shape[0]):
        s = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            dx = xt[i, 0] - xs[j, 0]
            dy = xt[i, 1] - xs[j, 1]
            r2 = dx * dx + dy * dy
            if r2 >= rc2:
                continue
            f, _ = shape_by_code(kcode, math.sqrt(r2) * inv_h)
            s += c * f * ws[j]
        out[i] = s


@dataclass(frozen=True)
class VolumeSpread:
    r"""Spread of the kernel-summation volumes :math:`V_i = 1/\sum_j W_{ij}`.

    Attributes
    ----------
    std : float
        Standard deviation over mean, :math:`\sigma(V)/\bar V`.
    max : float
        Largest :math:`|V_i - \bar V| / \bar V`.
    mean : float
        :math:`\bar V / V_0`.
    n : int
        Particles measured.
    """

    std: float
    max: float
    mean: float
    n: int


def kernel_volumes(xt, xs, kernel, h: float, weights=None) -> np.ndarray:
    r"""Volumes :math:`V_i = 1/\sum_j w_j W(x_i - x_j, h)` of targets ``xt`` among sources ``xs``.

    The sources must include the targets themselves (the self term
    :math:`W(0)` belongs to the sum, (3-2) with :math:`m_j/\rho_j = V_j`).
    ``weights`` :math:`w_j` are the sources' volumes in units of the
    targets' (default 1: equal volumes).
    """
    xt = np.ascontiguousarray(xt, dtype=np.float64)
    xs = np.ascontiguousarray(xs, dtype=np.float64)
    ws = np.ones(xs.shape[0]) if weights is None else np.ascontiguousarray(weights, np.float64)
    rc = kernel.radius(h)
    nl = NeighbourList(xt, rc, sources=xs, geometry=False)
    s = np.empty(xt.shape[0])
    _kernel_sum(kernel.code, kernel.sigma / h**2, h, rc * rc, xt, xs, ws, nl.offsets, nl.indices, s)
    return 1.0 / s


def volume_spread(
    x, solid, bodies, dx, kernel="gaussian", h_over_dx=None, band=2.0, region=None,
    solid_volume=None,
):  # fmt: skip
    r"""Relative spread of :math:`V_i = 1/\sum_j W_{ij}` of the fluid particles near the bodies.

    Parameters
    ----------
    x : array_like, shape (N, 2)
        Fluid particles (all of them: they are the sources too).
    solid : array_like, shape (M, 2)
        Particles standing for the solid (e.g.
        :func:`~sphvortex.sph.packing.body_layer`) and any
        other frozen sources; they are sources only.
    bodies : sequence of Body
        Particles with :math:`0 < d(x) <` ``band`` :math:`\cdot r_c` to some
        body are measured (:math:`r_c` the kernel support).
    dx : float
        Spacing; :attr:`VolumeSpread.mean` is in units of :math:`\Delta x^2`.
    kernel : str
        Registered kernel name.
    h_over_dx : float, optional
        Smoothing length over spacing (default: the kernel's).
    band : float
        Width of the measured band, in kernel supports.
    region : Body, optional
        Fluid region: if given, only particles at least one kernel support
        inside it are measured (nearer its contour the support is cut).
    solid_volume : array_like, shape (M,), optional
        Volumes of the ``solid`` particles (default :math:`\Delta x^2`
        each), e.g. :attr:`~sphvortex.sph.body_layers.FittedLayer.volume`.

    Returns
    -------
    VolumeSpread
    """
    k = compiled_kernel(kernel)
    h = (k.h_over_dx if h_over_dx is None else check_positive("h_over_dx", h_over_dx)) * dx
    x = np.ascontiguousarray(x, dtype=np.float64)
    near = _near_bodies(x, bodies, check_positive("band", band) * k.radius(h))
    if region is not None:
        near &= region.signed_distance(x) < -k.radius(h)
    solid = np.asarray(solid, dtype=np.float64).reshape(-1, 2)
    src = np.concatenate([x, solid])
    if not near.any():
        return VolumeSpread(math.nan, math.nan, math.nan, 0)
    w = np.ones(src.shape[0])
    if solid_volume is not None:
        w[x.shape[0] :] = np.asarray(solid_volume, dtype=np.float64) / dx**2
    v = kernel_volumes(x[near], src, k, h, w)
    mean = float(v.mean())
    return VolumeSpread(
        float(v.std() / mean), float(np.max(np.abs(v - mean)) / mean), mean / dx**2, int(v.size)
    )


def _near_bodies(x, bodies, width):
    near = np.zeros(x.shape[0], dtype=bool)
    for b in bodies:
        d = b.signed_distance(x)
        near |= (d > 0.0) & (d < width)
    return near


def compiled_kernel(name):
    """The registered 2D kernel ``name`` (or a kernel object) with a compiled pair loop."""
    k = get_kernel(name, 2) if isinstance(name, str) else name
    if getattr(k, "code", -1) < 0:
        raise ConfigError("kernel", f"got {name!r}; allowed: one of {', '.join(kernels)}")
    return k
