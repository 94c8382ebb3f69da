"""SPH particle vorticity (the curl of :func:`sphvortex.sph.equations.vorticity_2d`).

Exact fields: the Taylor–Green vortex, :math:`\\omega = 2kU\\cos kx\\cos ky`, where the
kernel smoothing error is :math:`1 - e^{-k^2h^2/2} = O(h^2)` at fixed :math:`h/\\Delta x`
(measured on the square lattice: 12.8 %, 3.4 %, 0.94 % at nx = 16, 32, 64, order
1.9; the Gaussian's smoothing alone predicts 3.4 % at nx = 32); and the linear
Couette profile :math:`u = Uy/H`, :math:`\\omega = -U/H`, which the no-slip ghosts
continue linearly, so the curl is the same at every particle up to both walls (to
round-off), off by the lattice sum of the truncated kernel's moment, 8.6e-4.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphvortex.cases.sph_cases import Couette, TaylorGreen
from sphvortex.config import resolve


def _taylor_green_error(nx):
    case = TaylorGreen()
    cfg = resolve(case, {}, {"nx": nx, "lattice": "square"})
    model = case.build(cfg)
    x = model.state["x"]
    k = 2.0 * math.pi / case.L
    exact = 2.0 * k * case.U * np.cos(k * x[:, 0]) * np.cos(k * x[:, 1])
    return float(np.max(np.abs(model.vorticity() - exact)) / np.max(np.abs(exact)))


def test_taylor_green_vorticity_converges_at_second_order():
    e32, e64 = _taylor_green_error(32), _taylor_green_error(64)
    assert e32 < 0.04
    order = math.log2(e32 / e64)
    assert 1.7 < order < 2.3, (e32, e64, order)


def test_couette_profile_has_exact_vorticity_up_to_the_walls():
    case = Couette()
    cfg = resolve(case, {}, {"nx": 12})
    model = case.build(cfg)
    y = model.state["x"][:, 1]
    model.state["u"][:, 0] = case.U * y / case.H
    model.state["u"][:, 1] = 0.0
    model._cache = None  # the state was edited in place
    omega = model.vorticity()
    ref = -case.U / case.H
    # the same value at every particle, first row next to a wall included ...
    assert np.ptp(omega) < 1e-12 * abs(ref)
    # ... off by the lattice sum of the truncated kernel's second moment (measured 8.6e-4)
    assert abs(omega.mean() / ref - 1.0) < 1.5e-3


def test_vorticity_is_part_of_the_2d_snapshot():
    case = TaylorGreen()
    model = case.build(resolve(case, {}, {"nx": 16}))
    snap = model.snapshot()
    assert snap["fluid"]["vorticity"].shape == (model.state["x"].shape[0],)
    assert np.array_equal(snap["fluid"]["vorticity"], model.vorticity())


@pytest.mark.parametrize("u0", [(1.0, 0.0), (0.3, -0.7)])
def test_uniform_stream_has_zero_vorticity(u0):
    case = TaylorGreen()
    model = case.build(resolve(case, {}, {"nx": 16}))
    model.state["u"][:] = u0
    model._cache = None
    assert np.max(np.abs(model.vorticity())) < 1e-12
