r"""Regularized 2D Biot–Savart cores :math:`K_\varepsilon` for the vortex models.

The singular kernel of (2-29) is

.. math::
    K(x) = \nabla^\perp g(x) = -\frac{1}{2\pi}\frac{x^\perp}{|x|^2}
         = \frac{1}{2\pi}\frac{(-x_2,\ x_1)}{|x|^2},
    \qquad g(x) = -\frac{1}{2\pi}\log|x| \quad (2-30),

where :math:`\nabla^\perp = (\partial_2, -\partial_1)` and
:math:`x^\perp = (x_2, -x_1)`, the convention under which
:math:`u = \nabla^\perp\psi`, :math:`\psi = -\Delta^{-1}\omega` has vorticity
:math:`\partial_1 u_2 - \partial_2 u_1 = \omega`. A vortex of positive
circulation then turns counter-clockwise.

A radial core replaces :math:`K` by :math:`K_\varepsilon = K\,q(|x|/\varepsilon)`
(used in (2-32)), so that the velocity induced at :math:`x_i` by vortices
:math:`\Gamma_j` at :math:`x_j` is

.. math::
    u_i = \sum_j \Gamma_j\, \frac{q(r_{ij})}{2\pi r_{ij}^2}\,(-y_{ij},\ x_{ij}),
    \qquad x_{ij} = x_i - x_j,\ r_{ij} = |x_{ij}|.

Every core comes as three numba functions of :math:`r^2` and
:math:`\varepsilon`:

``factor(r2, eps)``
    the velocity factor :math:`q(r)/(2\pi r^2)`, finite at :math:`r = 0`;
``stream(r2, eps)``
    the regularized Green's function :math:`G_\varepsilon(r)` with
    :math:`K_\varepsilon = \nabla^\perp G_\varepsilon`, i.e.
    :math:`G_\varepsilon'(r) = -q(r)/(2\pi r)`, normalized so that
    :math:`G_\varepsilon(r) - g(r) \to 0` as :math:`r\to\infty`; it is the
    pair energy of the Hamiltonian of (2-32);
``blob(r2, eps)``
    the vorticity blob :math:`\zeta_\varepsilon` with
    :math:`K_\varepsilon = K * \zeta_\varepsilon`, i.e.
    :math:`q(r) = \int_{|y|<r}\zeta_\varepsilon(y)\,dy`.

**ε convention.** Throughout, :math:`\rho = r/\varepsilon` and
:math:`s = \rho^2 = r^2/\varepsilon^2`. For the Gaussian cores
:math:`\varepsilon` is the :math:`1/e` radius of the blob,
:math:`\zeta_\varepsilon = e^{-r^2/\varepsilon^2}/(\pi\varepsilon^2)`, so a
blob of core :math:`\varepsilon` is a Lamb–Oseen vortex of age
:math:`\varepsilon^2/(4\nu)` (no factor 2 as in the
:math:`e^{-r^2/2\sigma^2}` convention).

Registered cores (``cores``):

================  ==========================================  =====
name              :math:`q(\rho)`                             order
================  ==========================================  =====
``gaussian-2``    :math:`1 - e^{-\rho^2}`                     2
``gaussian-4``    :math:`1 - (1 - \rho^2)e^{-\rho^2}`         4
``algebraic-2``   :math:`\rho^2/(\rho^2 + 1)`                 2 (log)
``algebraic-ho``  :math:`\rho^2(\rho^2 + 2)/(\rho^2 + 1)^2`   2
``algebraic-4``   :math:`1 - (1 - \rho^2)/(1 + \rho^2)^3`     4 (log)
================  ==========================================  =====

"(log)": the blob's last moment that should vanish diverges
logarithmically, so the smoothing error is
:math:`O(\varepsilon^p\log(1/\varepsilon))` rather than
:math:`O(\varepsilon^p)`. ``algebraic-ho`` (Winckelmans & Leonard's
"high-order algebraic" in 2D) has a positive blob and is therefore of order 2
only, but unlike Krasny's ``algebraic-2`` its second moment is finite and
its far field approaches :math:`K` as :math:`\rho^{-4}`. ``algebraic-4`` is
the fourth-order blob built from ``algebraic-ho`` by the Beale–Majda
construction :math:`\zeta_4 = 2\zeta + \tfrac12 r\zeta'(r)`, which also
turns ``gaussian-2`` into ``gaussian-4``.

The point-vortex models treat ``eps = 0`` as the singular kernel
:math:`K` of (2-29), whatever the core.

**Pair loops** call :func:`core_factor`, :func:`core_stream` and
:func:`core_blob` with the core's integer ``kind`` rather than receiving the
functions as arguments: numba cannot cache a function that takes another
jitted function as an argument (the dispatcher's type changes from session
to session, numba issues #6972, #9237), so such a loop would be recompiled
in every new process.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..errors import ConfigError
from ..registry import Registry

cores = Registry("vortex core")

_INV2PI = 1.0 / (2.0 * math.pi)
_INV4PI = 1.0 / (4.0 * math.pi)
_INVPI = 1.0 / math.pi
_EULER = 0.57721566490153286061
# beyond s = r^2/eps^2 = 40 the Gaussian tails (e^-40 = 4e-18) are below round-off,
# and skipping exp/E1 there makes far pairs as cheap as singular ones
_S_FAR = 40.0


# ---- exponential integral --------------------------------------------------
@nb.njit(cache=True)
def ein(x):
    r"""Entire exponential integral :math:`\mathrm{Ein}(x) = \sum_{k\ge1} (-1)^{k+1} x^k/(k\,k!)`.

    :math:`\mathrm{Ein}(x) = \gamma + \ln x + E_1(x)` for :math:`x > 0`; the
    series is used for :math:`x \le 2`, where its cancellation costs at most
    one digit.
    """
    term = x
    s = x
    k = 1
    while k < 200:
        k += 1
        term *= -x / k
        add = term / k
        s += add
        if abs(add) <= 1e-17 * abs(s):
            break
    return s


@nb.njit(cache=True)
def _e1_cf(x):
    # modified Lentz evaluation of the continued fraction of E1, fast for x >= 1
    # (Numerical Recipes, expint with n = 1)
    tiny = 1e-300
    b = x + 1.0
    c = 1.0 / tiny
    d = 1.0 / b
    h = d
    for i in range(1, 500):
        an = -float(i * i)
        b += 2.0
        d = 1.0 / (an * d + b)
        c = b + an / c
        de = c * d
        h *= de
        if abs(de - 1.0) < 1e-16:
            break
    return h * math.exp(-x)


@nb.njit(cache=True)
def e1(x):
    r"""Exponential integral :math:`E_1(x) = \int_x^\infty e^{-t}/t\,dt` for :math:`x > 0`.

    Relative error below 1e-14 against :func:`scipy.special.exp1` (series below 1,
    continued fraction above); numba-compiled so the Gaussian cores' energy
    can be evaluated inside pair loops.
    """
    if x <= 0.0:
        return math.inf
    if x <= 1.0:
        return ein(x) - _EULER - math.log(x)
    if x > 745.0:
        return 0.0
    return _e1_cf(x)


# ---- gaussian-2 -------------------------------------------------------------
@nb.njit(cache=True)
def gaussian2_factor(r2, eps):
    r"""Velocity factor of the second-order Gaussian core, for (2-32).

    .. math::
        \frac{q(r)}{2\pi r^2} = \frac{1 - e^{-s}}{2\pi\varepsilon^2 s},
        \qquad s = r^2/\varepsilon^2,

    so that :math:`K_\varepsilon(x) = \frac{q}{2\pi r^2}(-x_2,\ x_1)`; it tends
    to :math:`1/(2\pi\varepsilon^2)` at :math:`r = 0` and to the singular
    :math:`1/(2\pi r^2)` of (2-29) far away.

    Parameters
    ----------
    r2 : float
        Squared distance :math:`r^2 \ge 0`.
    eps : float
        Core radius :math:`\varepsilon > 0` (not checked: callers do).

    Returns
    -------
    float
    """
    e2 = eps * eps
    s = r2 / e2
    if s > _S_FAR:
        return _INV2PI / r2
    if s < 1e-300:
        return _INV2PI / e2
    return _INV2PI / e2 * (-math.expm1(-s) / s)


@nb.njit(cache=True)
def gaussian2_stream(r2, eps):
    r"""Regularized Green's function of the Gaussian core (exponential-integral form).

    .. math::
        G_\varepsilon(r) = -\frac{1}{4\pi}\left[\ln r^2 + E_1(s)\right]
        = -\frac{1}{4\pi}\left[\ln\varepsilon^2 - \gamma + \mathrm{Ein}(s)\right],

    the regularization of :math:`g` of (2-30) with
    :math:`K_\varepsilon = \nabla^\perp G_\varepsilon`; the second form is used
    for :math:`s \le 2`, where the first would cancel. Parameters as in
    :func:`gaussian2_factor`.
    """
    e2 = eps * eps
    s = r2 / e2
    if s > _S_FAR:
        return -_INV4PI * math.log(r2)
    if s <= 2.0:
        return -_INV4PI * (math.log(e2) - _EULER + ein(s))
    return -_INV4PI * (math.log(r2) + e1(s))


@nb.njit(cache=True)
def gaussian2_blob(r2, eps):
    r"""Vorticity blob :math:`\zeta_\varepsilon = e^{-s}/(\pi\varepsilon^2)`.

    :math:`K_\varepsilon = K * \zeta_\varepsilon` with :math:`K` of (2-29).

    Parameters as in :func:`gaussian2_factor`.
    """
    e2 = eps * eps
    s = r2 / e2
    if s > _S_FAR:
        return 0.0
    return _INVPI / e2 * math.exp(-s)


# ---- gaussian-4 -------------------------------------------------------------
@nb.njit(cache=True)
def gaussian4_factor(r2, eps):
    r"""Velocity factor of (2-32) for the fourth-order Gaussian core.

    .. math::
        \frac{q}{2\pi r^2} = \frac{1}{2\pi\varepsilon^2}
        \left[\frac{1 - e^{-s}}{s} + e^{-s}\right],\qquad q = 1 - (1 - s)e^{-s}.

    Parameters as in :func:`gaussian2_factor`.
    """
    e2 = eps * eps
    s = r2 / e2
    if s > _S_FAR:
        return _INV2PI / r2
    if s < 1e-300:
        return 2.0 * _INV2PI / e2
    return _INV2PI / e2 * (-math.expm1(-s) / s + math.exp(-s))


@nb.njit(cache=True)
def gaussian4_stream(r2, eps):
    r"""Regularized Green's function (2-30) of the fourth-order Gaussian core.

    .. math::
        G_\varepsilon = -\frac{1}{4\pi}\left[\ln r^2 + E_1(s) - e^{-s}\right].

    Parameters as in :func:`gaussian2_factor`.
    """
    e2 = eps * eps
    s = r2 / e2
    if s > _S_FAR:
        return -_INV4PI * math.log(r2)
    if s <= 2.0:
        return -_INV4PI * (math.log(e2) - _EULER + ein(s) - math.exp(-s))
    return -_INV4PI * (math.log(r2) + e1(s) - math.exp(-s))


@nb.njit(cache=True)
def gaussian4_blob(r2, eps):
    r"""Vorticity blob :math:`\zeta_\varepsilon = (2 - s)e^{-s}/(\pi\varepsilon^2)`.

    Its second moment vanishes, which makes the core fourth order.

    Parameters as in :func:`gaussian2_factor`.
    """
    e2 = eps * eps
    s = r2 / e2
    if s > _S_FAR:
        return 0.0
    return _INVPI / e2 * (2.0 - s) * math.exp(-s)


# ---- algebraic-2 (Rosenhead–Moore / Krasny) ---------------------------------
@nb.njit(cache=True)
def algebraic2_factor(r2, eps):
    r"""Velocity factor of (2-32), :math:`q/(2\pi r^2) = 1/(2\pi(r^2 + \varepsilon^2))`.

    Parameters as in :func:`gaussian2_factor`.
    """
    return _INV2PI / (r2 + eps * eps)


@nb.njit(cache=True)
def algebraic2_stream(r2, eps):
    r"""Regularized Green's function (2-30), :math:`-\frac{1}{4\pi}\ln(r^2 + \varepsilon^2)`.

    Parameters as in :func:`gaussian2_factor`.
    """
    return -_INV4PI * math.log(r2 + eps * eps)


@nb.njit(cache=True)
def algebraic2_blob(r2, eps):
    r"""Vorticity blob :math:`\zeta_\varepsilon = \varepsilon^2/(\pi(r^2 + \varepsilon^2)^2)`.

    Parameters as in :func:`gaussian2_factor`.
    """
    e2 = eps * eps
    d = r2 + e2
    return _INVPI * e2 / (d * d)


# ---- algebraic-ho (2D high-order algebraic, still second order) -------------
@nb.njit(cache=True)
def algebraicho_factor(r2, eps):
    r"""Velocity factor of (2-32), :math:`q/(2\pi r^2)` with :math:`q/s = (s + 2)/(s + 1)^2`.

    Parameters as in :func:`gaussian2_factor`.
    """
    e2 = eps * eps
    s = r2 / e2
    a = 1.0 + s
    return _INV2PI / e2 * (s + 2.0) / (a * a)


@nb.njit(cache=True)
def algebraicho_stream(r2, eps):
    r"""Regularized Green's function (2-30) of the high-order algebraic core.

    .. math::
        G_\varepsilon = -\frac{1}{4\pi}\left[\ln(r^2+\varepsilon^2) - \frac{1}{1+s}\right].

    Parameters as in :func:`gaussian2_factor`.
    """
    e2 = eps * eps
    return -_INV4PI * (math.log(r2 + e2) - e2 / (r2 + e2))


@nb.njit(cache=True)
def algebraicho_blob(r2, eps):
    r"""Vorticity blob :math:`\zeta_\varepsilon = 2/(\pi\varepsilon^2(1 + s)^3)`.

    Parameters as in :func:`gaussian2_factor`.
    """
    e2 = eps * eps
    a = 1.0 + r2 / e2
    return 2.0 * _INVPI / (e2 * a * a * a)


# ---- algebraic-4 --------------------------------------------------------------
@nb.njit(cache=True)
def algebraic4_factor(r2, eps):
    r"""Velocity factor of (2-32), :math:`q/(2\pi r^2)` with :math:`q/s = (s^2 + 3s + 4)/(1 + s)^3`.

    Parameters as in :func:`gaussian2_factor`.
    """
    e2 = eps * eps
    s = r2 / e2
    a = 1.0 + s
    return _INV2PI / e2 * (s * s + 3.0 * s + 4.0) / (a * a * a)


@nb.njit(cache=True)
def algebraic4_stream(r2, eps):
    r"""Regularized Green's function (2-30) of the fourth-order algebraic core.

    .. math::
        G_\varepsilon = -\frac{1}{4\pi}\left[\ln(r^2+\varepsilon^2) - \frac{1}{1+s}
        - \frac{1}{(1+s)^2}\right].

    Parameters as in :func:`gaussian2_factor`.
    """
    e2 = eps * eps
    b = e2 / (r2 + e2)
    return -_INV4PI * (math.log(r2 + e2) - b - b * b)


@nb.njit(cache=True)
def algebraic4_blob(r2, eps):
    r"""Vorticity blob :math:`\zeta_\varepsilon = (4 - 2s)/(\pi\varepsilon^2(1 + s)^4)`.

    Parameters as in :func:`gaussian2_factor`.
    """
    e2 = eps * eps
    s = r2 / e2
    a = 1.0 + s
    a2 = a * a
    return _INVPI / e2 * (4.0 - 2.0 * s) / (a2 * a2)


# ---- dispatch by kind (cacheable) ---------------------------------------------
GAUSSIAN2, GAUSSIAN4, ALGEBRAIC2, ALGEBRAICHO, ALGEBRAIC4 = range(5)


#: the quantity a dispatch by kind evaluates: velocity factor, Green's function, blob
FACTOR, STREAM, BLOB = range(3)


@nb.njit(cache=True, inline="always")
def _pick(what, factor, stream, blob, r2, eps):
    # one of a core's three functions; inlined, so no compiled function takes a
    # function argument (which numba could not cache)
    if what == FACTOR:
        return factor(r2, eps)
    if what == STREAM:
        return stream(r2, eps)
    return blob(r2, eps)


@nb.njit(cache=True, inline="always")
def _by_kind(what, kind, r2, eps):
    # quantity `what` of core number `kind`: the one table of kinds and their functions
    if kind == GAUSSIAN2:
        return _pick(what, gaussian2_factor, gaussian2_stream, gaussian2_blob, r2, eps)
    if kind == GAUSSIAN4:
        return _pick(what, gaussian4_factor, gaussian4_stream, gaussian4_blob, r2, eps)
    if kind == ALGEBRAIC2:
        return _pick(what, algebraic2_factor, algebraic2_stream, algebraic2_blob, r2, eps)
    if kind == ALGEBRAICHO:
        return _pick(what, algebraicho_factor, algebraicho_stream, algebraicho_blob, r2, eps)
    return _pick(what, algebraic4_factor, algebraic4_stream, algebraic4_blob, r2, eps)


@nb.njit(cache=True)
def core_factor(kind, r2, eps):
    r"""Velocity factor :math:`q/(2\pi r^2)` of core number ``kind`` (see :attr:`Core.kind`)."""
    return _by_kind(FACTOR, kind, r2, eps)


@nb.njit(cache=True)
def core_stream(kind, r2, eps):
    r"""Regularized Green's function :math:`G_\varepsilon` of core number ``kind``."""
    return _by_kind(STREAM, kind, r2, eps)


@nb.njit(cache=True)
def core_blob(kind, r2, eps):
    r"""Vorticity blob :math:`\zeta_\varepsilon` of core number ``kind``."""
    return _by_kind(BLOB, kind, r2, eps)


# ---- vectorized access ------------------------------------------------------
@nb.njit(cache=True)
def _map(what, kind, r2, eps, out):
    for i in range(r2.size):
        out[i] = _by_kind(what, kind, r2[i], eps)


def _apply(what, kind, r, eps):
    # quantity `what` of core `kind` at the distances r (array_like)
    r = np.asarray(r, dtype=np.float64)
    r2 = r * r
    try:
        e = float(eps)
    except (TypeError, ValueError):
        e = math.nan
    if not 0.0 < e < math.inf:
        raise ConfigError("eps", f"got {eps!r}; allowed: a number with 0 < x < inf")
    r2 = np.ascontiguousarray(r2, dtype=np.float64)
    out = np.empty_like(r2)
    _map(what, kind, r2.reshape(-1), e, out.reshape(-1))
    return out


class Core:
    r"""A regularized Biot–Savart core (see the module docstring).

    Class attributes
    ----------------
    name : str
        Registry name.
    order : int
        Order :math:`p` of the smoothing error :math:`K_\varepsilon * \omega
        - K * \omega = O(\varepsilon^p)` for smooth :math:`\omega`.
    log_order : bool
        The error carries an extra :math:`\log(1/\varepsilon)` factor.
    kind : int
        Index for :func:`core_factor`, :func:`core_stream`, :func:`core_blob`
        (what numba pair loops take).
    factor, stream, blob : numba dispatchers
        ``f(r2, eps)``: :math:`q/(2\pi r^2)`, :math:`G_\varepsilon`,
        :math:`\zeta_\varepsilon` of this core alone.
    """

    name = "core"
    kind = -1
    order = 0
    log_order = False
    factor = None
    stream = None
    blob = None

    @classmethod
    def velocity_factor(cls, r, eps):
        r""":math:`q(r)/(2\pi r^2)` at distances ``r`` (array)."""
        return _apply(FACTOR, cls.kind, r, eps)

    @classmethod
    def q(cls, r, eps):
        r"""Circulation fraction :math:`q(r/\varepsilon)` of the blob inside radius ``r``."""
        r = np.asarray(r, dtype=np.float64)
        return 2.0 * np.pi * r * r * _apply(FACTOR, cls.kind, r, eps)

    @classmethod
    def green(cls, r, eps):
        r"""Regularized Green's function :math:`G_\varepsilon(r)`."""
        return _apply(STREAM, cls.kind, r, eps)

    @classmethod
    def zeta(cls, r, eps):
        r"""Vorticity blob :math:`\zeta_\varepsilon(r)` (integrates to 1 over the plane)."""
        return _apply(BLOB, cls.kind, r, eps)


@cores.register()
class Gaussian2(Core):
    r"""Second-order Gaussian (Lamb–Oseen) core, :math:`q = 1 - e^{-\rho^2}`.

    .. math::
        \zeta_\varepsilon = \frac{e^{-r^2/\varepsilon^2}}{\pi\varepsilon^2},\qquad
        G_\varepsilon = -\frac{1}{4\pi}\left[\ln r^2
            + E_1\!\left(\frac{r^2}{\varepsilon^2}\right)\right].
    """

    name = "gaussian-2"
    kind = GAUSSIAN2
    order = 2
    factor = staticmethod(gaussian2_factor)
    stream = staticmethod(gaussian2_stream)
    blob = staticmethod(gaussian2_blob)


@cores.register()
class Gaussian4(Core):
    r"""Fourth-order Gaussian core (Beale & Majda 1985), :math:`q = 1 - (1-\rho^2)e^{-\rho^2}`.

    .. math::
        \zeta_\varepsilon = \frac{(2 - s)\,e^{-s}}{\pi\varepsilon^2},
        \qquad
        G_\varepsilon = -\frac{1}{4\pi}\left[\ln r^2 + E_1(s) - e^{-s}\right].
    """

    name = "gaussian-4"
    kind = GAUSSIAN4
    order = 4
    factor = staticmethod(gaussian4_factor)
    stream = staticmethod(gaussian4_stream)
    blob = staticmethod(gaussian4_blob)


@cores.register()
class Algebraic2(Core):
    r"""Rosenhead–Moore / Krasny core, :math:`K_\varepsilon = K\,r^2/(r^2 + \varepsilon^2)`.

    .. math::
        \zeta_\varepsilon = \frac{\varepsilon^2}{\pi (r^2+\varepsilon^2)^2},\qquad
        G_\varepsilon = -\frac{1}{4\pi}\ln(r^2 + \varepsilon^2).

    The far field differs from :math:`K` by the relative amount
    :math:`\varepsilon^2/(r^2 + \varepsilon^2)` (1 % at :math:`r = 10\varepsilon`),
    and the blob's second moment diverges, so the smoothing error is
    :math:`O(\varepsilon^2\log(1/\varepsilon))`.
    """

    name = "algebraic-2"
    kind = ALGEBRAIC2
    order = 2
    log_order = True
    factor = staticmethod(algebraic2_factor)
    stream = staticmethod(algebraic2_stream)
    blob = staticmethod(algebraic2_blob)


@cores.register()
class AlgebraicHO(Core):
    r"""High-order algebraic core, :math:`q = \rho^2(\rho^2 + 2)/(\rho^2 + 1)^2`.

    .. math::
        \zeta_\varepsilon = \frac{2\varepsilon^4}{\pi (r^2+\varepsilon^2)^3},\qquad
        G_\varepsilon = -\frac{1}{4\pi}\left[\ln(r^2+\varepsilon^2)
            - \frac{\varepsilon^2}{r^2+\varepsilon^2}\right].

    Its blob is positive, so despite the name it is second order; the far
    field approaches :math:`K` with relative error :math:`(1+\rho^2)^{-2}`.
    """

    name = "algebraic-ho"
    kind = ALGEBRAICHO
    order = 2
    factor = staticmethod(algebraicho_factor)
    stream = staticmethod(algebraicho_stream)
    blob = staticmethod(algebraicho_blob)


@cores.register()
class Algebraic4(Core):
    r"""Fourth-order algebraic core, :math:`q = 1 - (1 - \rho^2)/(1 + \rho^2)^3`.

    .. math::
        \zeta_\varepsilon = \frac{4 - 2\rho^2}{\pi\varepsilon^2 (1+\rho^2)^4},\qquad
        G_\varepsilon = -\frac{1}{4\pi}\left[\ln(r^2+\varepsilon^2)
            - \frac{\varepsilon^2}{r^2+\varepsilon^2}
            - \frac{\varepsilon^4}{(r^2+\varepsilon^2)^2}\right].

    The blob has unit mass and zero second moment; its fourth moment diverges
    logarithmically (error :math:`O(\varepsilon^4\log(1/\varepsilon))`). Far
    field: relative error :math:`(\rho^2 - 1)/(1+\rho^2)^3 \sim \rho^{-4}`.
    """

    name = "algebraic-4"
    kind = ALGEBRAIC4
    order = 4
    log_order = True
    factor = staticmethod(algebraic4_factor)
    stream = staticmethod(algebraic4_stream)
    blob = staticmethod(algebraic4_blob)
