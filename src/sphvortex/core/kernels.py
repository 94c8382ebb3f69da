r"""SPH smoothing kernels :math:`\delta_\varepsilon` in 1, 2 and 3 dimensions.

Every kernel is written :math:`W(r, h) = \sigma_d h^{-d} f(r/h)` with a
dimensionless shape :math:`f(q)` of compact support :math:`q < q_s`. The
shape is a numba function returning ``(f, df/dq)``; pair loops receive it as
an argument (see ``docs/conventions.md``) and multiply by ``sigma / h**dim``.

Registered kernels (``sv.kernels``):

``gaussian``
    The renormalized Gaussian of Molteni & Colagrossi (2009), the paper's
    choice (Section 3.1): :math:`f = e^{-q^2} - e^{-9}` for :math:`q < 3`,
    with :math:`h = \varepsilon`, support :math:`3\varepsilon` and
    :math:`\varepsilon/\Delta x = 1.33` by default.
``wendland-c2``, ``cubic-spline``, ``quintic-spline``
    Wendland (1995) C2, and the M4 and M6 B-splines (Monaghan 1992).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..errors import ConfigError
from ..registry import Registry

kernels = Registry("kernel")

_E9 = math.exp(-9.0)


@nb.njit(cache=True)
def gaussian_shape(q):
    r"""Renormalized Gaussian shape :math:`e^{-q^2} - e^{-9}` on :math:`q < 3`."""
    if q >= 3.0:
        return 0.0, 0.0
    e = math.exp(-q * q)
    return e - _E9, -2.0 * q * e


@nb.njit(cache=True)
def wendland_c2_shape(q):
    r"""Wendland C2 shape :math:`(1 - q/2)^4 (2q + 1)` on :math:`q < 2` (2D/3D form)."""
    if q >= 2.0:
        return 0.0, 0.0
    a = 1.0 - 0.5 * q
    a3 = a * a * a
    return a3 * a * (2.0 * q + 1.0), -5.0 * q * a3


@nb.njit(cache=True)
def wendland_c2_1d_shape(q):
    r"""Wendland C2 shape in 1D, :math:`(1 - q/2)^3 (1.5 q + 1)` on :math:`q < 2`."""
    if q >= 2.0:
        return 0.0, 0.0
    a = 1.0 - 0.5 * q
    return a * a * a * (1.5 * q + 1.0), -3.0 * q * a * a


@nb.njit(cache=True)
def cubic_spline_shape(q):
    r"""M4 cubic B-spline shape on :math:`q < 2`.

    :math:`1 - \tfrac32 q^2 + \tfrac34 q^3` for :math:`q < 1`, :math:`\tfrac14(2-q)^3` beyond.
    """
    if q >= 2.0:
        return 0.0, 0.0
    if q < 1.0:
        return 1.0 - 1.5 * q * q + 0.75 * q * q * q, -3.0 * q + 2.25 * q * q
    b = 2.0 - q
    return 0.25 * b * b * b, -0.75 * b * b


@nb.njit(cache=True)
def quintic_spline_shape(q):
    r"""M6 quintic B-spline :math:`(3-q)_+^5 - 6(2-q)_+^5 + 15(1-q)_+^5` on :math:`q < 3`."""
    if q >= 3.0:
        return 0.0, 0.0
    a = 3.0 - q
    f = a**5
    df = -5.0 * a**4
    if q < 2.0:
        b = 2.0 - q
        f -= 6.0 * b**5
        df += 30.0 * b**4
        if q < 1.0:
            c = 1.0 - q
            f += 15.0 * c**5
            df -= 75.0 * c**4
    return f, df


#: The registered shapes, by integer code. Compiled pair loops take the code and
#: call :func:`shape_by_code`, never the shape function itself: numba keys a
#: cache entry on a function argument's address, which changes with every
#: process (numba issue #6284), so such loops would recompile on every run and
#: pile up stale cache entries.
SHAPES = (
    gaussian_shape,
    wendland_c2_shape,
    wendland_c2_1d_shape,
    cubic_spline_shape,
    quintic_spline_shape,
)


@nb.njit(cache=True, inline="always")
def shape_by_code(code, q):
    """``(f, df/dq)`` of the shape with index ``code`` in :data:`SHAPES`."""
    if code == 0:
        return gaussian_shape(q)
    if code == 1:
        return wendland_c2_shape(q)
    if code == 2:
        return wendland_c2_1d_shape(q)
    if code == 3:
        return cubic_spline_shape(q)
    return quintic_spline_shape(q)


@nb.njit(cache=True)
def _evaluate_code(code, sigma, dim, r, h, w, dw):
    inv = sigma / h**dim
    for i in range(r.size):
        f, df = shape_by_code(code, r.flat[i] / h)
        w.flat[i] = inv * f
        dw.flat[i] = inv * df / h


# Not cached on purpose (see SHAPES): only kernels registered by users, whose
# shapes have no code, come through here, compiled once per process.
@nb.njit(cache=False)
def _evaluate_shape(shape, sigma, dim, r, h, w, dw):
    inv = sigma / h**dim
    for i in range(r.size):
        f, df = shape(r.flat[i] / h)
        w.flat[i] = inv * f
        dw.flat[i] = inv * df / h


class Kernel:
    r"""A radially symmetric smoothing kernel in ``dim`` dimensions.

    Parameters
    ----------
    dim : int
        Spatial dimension, 1, 2 or 3.

    Attributes
    ----------
    support : float
        Support radius in units of ``h``: :math:`W = 0` for :math:`r \ge` ``support * h``.
    h_over_dx : float
        Default ratio of smoothing length to particle spacing.
    sigma : float
        Normalisation :math:`\sigma_d` so that :math:`\int W\,dV = 1` exactly.
    shape : numba dispatcher
        ``shape(q) -> (f, df/dq)``.
    code : int
        Index of ``shape`` in :data:`SHAPES` (-1 for a shape outside it):
        what compiled pair loops take, through :func:`shape_by_code`.

    Notes
    -----
    A subclass sets ``name``, ``support``, ``h_over_dx`` and, per dimension,
    ``_sigma`` (dim -> :math:`\sigma_d`) and ``_shapes`` (dim -> shape).
    """

    name = "kernel"
    support = 0.0
    h_over_dx = 1.0
    _sigma: dict[int, float] = {}
    _shapes: dict = {}

    def __init__(self, dim: int = 2):
        if dim not in (1, 2, 3):
            raise ConfigError("dim", f"got {dim}; allowed: 1, 2 or 3")
        self.dim = dim
        self.sigma = self._sigma[dim]
        self.shape = self._shapes[dim]
        self.code = next((k for k, fn in enumerate(SHAPES) if fn is self.shape), -1)

    def __repr__(self):
        return f"{type(self).__name__}(dim={self.dim})"

    def radius(self, h: float) -> float:
        """Support radius for smoothing length ``h``."""
        return self.support * h

    def evaluate(self, r, h):
        """Values :math:`W(r)` and radial derivatives :math:`dW/dr` at distances ``r``."""
        r = np.ascontiguousarray(r, dtype=np.float64)
        w = np.empty_like(r)
        dw = np.empty_like(r)
        if self.code >= 0:
            _evaluate_code(self.code, self.sigma, self.dim, r, float(h), w, dw)
        else:
            _evaluate_shape(self.shape, self.sigma, self.dim, r, float(h), w, dw)
        return w, dw

    def w(self, r, h):
        r"""Kernel value :math:`W(r, h)`."""
        return self.evaluate(r, h)[0]

    def dwdr(self, r, h):
        r""":math:`\partial W / \partial r`."""
        return self.evaluate(r, h)[1]

    def gradient(self, xij, h):
        r"""Gradient :math:`\nabla_i W(x_i - x_j) = \frac{dW}{dr}\frac{x_{ij}}{r_{ij}}`.

        Parameters
        ----------
        xij : ndarray, shape (N, dim)
            Separations :math:`x_i - x_j`.
        """
        xij = np.atleast_2d(np.asarray(xij, dtype=np.float64))
        rij = np.sqrt(np.sum(xij * xij, axis=1))
        dw = self.dwdr(rij, h)
        with np.errstate(invalid="ignore", divide="ignore"):
            fac = np.where(rij > 0.0, dw / rij, 0.0)
        return fac[:, None] * xij


def _sphere_measure(dim):
    return {1: 2.0, 2: 2.0 * math.pi, 3: 4.0 * math.pi}[dim]


@kernels.register()
class Gaussian(Kernel):
    r"""Renormalized Gaussian (Molteni & Colagrossi 2009), support :math:`3\varepsilon`.

    .. math::
        W(r) = \frac{\sigma_d}{\varepsilon^d}\left(e^{-r^2/\varepsilon^2} - e^{-9}\right),
        \quad r < 3\varepsilon,

    with :math:`\sigma_1 = 1/(\sqrt\pi\,\mathrm{erf}\,3 - 6e^{-9})`,
    :math:`\sigma_2 = 1/(\pi(1 - 10e^{-9}))`,
    :math:`\sigma_3 = 1/(4\pi(\tfrac{\sqrt\pi}{4}\mathrm{erf}\,3 - \tfrac{21}{2}e^{-9}))`,
    so that it integrates to exactly 1 over its support (Section 3.1, kernel of (3-2)).
    """

    name = "gaussian"
    support = 3.0
    h_over_dx = 1.33
    _sigma = {
        1: 1.0 / (math.sqrt(math.pi) * math.erf(3.0) - 6.0 * _E9),
        2: 1.0 / (math.pi * (1.0 - 10.0 * _E9)),
        3: 1.0 / (4.0 * math.pi * (0.25 * math.sqrt(math.pi) * math.erf(3.0) - 10.5 * _E9)),
    }

    _shapes = dict.fromkeys((1, 2, 3), gaussian_shape)


@kernels.register()
class WendlandC2(Kernel):
    r"""Wendland C2, support :math:`2h`.

    .. math:: W = \frac{\sigma_d}{h^d}\left(1 - \tfrac{q}{2}\right)^4(2q + 1)\ (2D, 3D),\qquad
        \frac{\sigma_1}{h}\left(1 - \tfrac{q}{2}\right)^3\left(\tfrac32 q + 1\right)\ (1D)

    with :math:`\sigma_1 = 5/8`, :math:`\sigma_2 = 7/(4\pi)`, :math:`\sigma_3 = 21/(16\pi)`.
    """

    name = "wendland-c2"
    support = 2.0
    h_over_dx = 1.3
    _sigma = {1: 5.0 / 8.0, 2: 7.0 / (4.0 * math.pi), 3: 21.0 / (16.0 * math.pi)}

    _shapes = {1: wendland_c2_1d_shape, 2: wendland_c2_shape, 3: wendland_c2_shape}


@kernels.register()
class CubicSpline(Kernel):
    r"""M4 cubic B-spline, support :math:`2h`; :math:`\sigma_d = 2/3,\ 10/(7\pi),\ 1/\pi`."""

    name = "cubic-spline"
    support = 2.0
    h_over_dx = 1.3
    _sigma = {1: 2.0 / 3.0, 2: 10.0 / (7.0 * math.pi), 3: 1.0 / math.pi}

    _shapes = dict.fromkeys((1, 2, 3), cubic_spline_shape)


@kernels.register()
class QuinticSpline(Kernel):
    r"""M6 quintic B-spline, support :math:`3h`.

    :math:`\sigma_d = 1/120,\ 7/(478\pi),\ 1/(120\pi)` in 1, 2, 3 dimensions.
    """

    name = "quintic-spline"
    support = 3.0
    h_over_dx = 1.0
    _sigma = {1: 1.0 / 120.0, 2: 7.0 / (478.0 * math.pi), 3: 1.0 / (120.0 * math.pi)}

    _shapes = dict.fromkeys((1, 2, 3), quintic_spline_shape)


def get_kernel(name: str, dim: int) -> Kernel:
    """The registered kernel ``name`` in ``dim`` dimensions."""
    return kernels.get(name, "kernel")(dim)
