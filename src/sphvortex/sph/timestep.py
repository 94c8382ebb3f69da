"""Time step limit of the weakly compressible SPH scheme (the CFL conditions).

:meth:`sphvortex.sph.scheme.WCSPH.stable_dt` evaluates it with the largest
particle acceleration of the current state; the run multiplies it by its
``--cfl``.
"""

from __future__ import annotations

import math

__all__ = ["stable_timestep"]


def stable_timestep(h, c0, nu, amax, visc_coeff=0.125, force_coeff=0.25) -> float:
    r"""Time step limit at CFL number 1.

    .. math::
        \Delta t = \min\Big(\frac{h}{c_0},\ C_\nu\frac{h^2}{\nu},\
        C_f\sqrt{\frac{h}{|a|_{\max}}}\Big)

    (acoustic, viscous and force constraints; :math:`C_\nu = 0.125`,
    :math:`C_f = 0.25`). The run multiplies it by its ``--cfl``; RK4 is
    stable up to about 1.5 on the acoustic limit.
    """
    dt = h / c0
    if nu > 0.0:
        dt = min(dt, visc_coeff * h * h / nu)
    if amax > 0.0:
        dt = min(dt, force_coeff * math.sqrt(h / amax))
    return dt
