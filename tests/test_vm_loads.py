"""Loads of the vortex method (3-20)-(3-22) and the vorticity impulse, against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphvortex import ConfigError
from sphvortex.vortex import loads
from sphvortex.vortex.panels import Panels

R = 0.5
U = 1.0


def _theta(P):
    r = P.midpoint - P.center
    return np.arctan2(r[:, 1], r[:, 0])


def test_pressure_of_released_potential_slip():
    # releasing the slip g = -2U sin(theta) of potential flow in one step dt gives, by
    # (3-21)/(3-22), p = -(2 rho U R/dt) cos(theta) and F_x = 2 pi rho U R^2 / dt
    dt, rho = 0.01, 1.3
    errs = []
    for n in (64, 128):
        P = Panels.circle(R, n)
        g = -2.0 * U * np.sin(_theta(P))
        p = loads.wall_pressure(P, g, dt, rho)
        fp, _ = loads.surface_force(P, p, np.zeros(n), 0.0)
        exact = 2.0 * math.pi * rho * U * R**2 / dt
        errs.append(abs(fp[0] / exact - 1.0))
        assert abs(fp[1]) <= 1e-12 * exact
        # single valued and zero perimeter mean by construction
        assert abs(np.sum(p * P.length)) <= 1e-12 * exact
    # polygon + midpoint sampling: second order in the panel length
    assert errs[1] < 2e-3
    assert 3.5 < errs[0] / errs[1] < 4.5


def test_pressure_closure_residual_is_spread():
    # a sheet with net circulation cannot come from (3-21) alone; the residual must not
    # produce a force: a uniform sheet gives p = const, hence no force at all
    P = Panels.circle(R, 100)
    p = loads.wall_pressure(P, np.full(100, 0.7), 0.02)
    assert np.max(np.abs(p)) <= 1e-12


def test_friction_force_of_sinusoidal_wall_vorticity():
    # omega_w = w0 sin(theta): F_f = mu w0 R (-pi, 0) on the circle (counter-clockwise t)
    mu, w0 = 0.01, 3.0
    P = Panels.circle(R, 256)
    _, ff = loads.surface_force(P, np.zeros(256), w0 * np.sin(_theta(P)), mu)
    assert ff[0] == pytest.approx(-math.pi * mu * w0 * R, rel=1e-4)
    assert abs(ff[1]) < 1e-12


def test_wall_vorticity_extrapolation():
    P = Panels.circle(R, 16)
    dn = 0.01
    n = (np.arange(3) + 0.5) * dn
    # exact for an even quartic profile
    a, b, c = 2.0, -300.0, 1e5
    prof = a + b * n**2 + c * n**4
    w = loads.wall_vorticity(P, np.tile(prof, (16, 1)))
    np.testing.assert_allclose(w, a, rtol=1e-12)
    # a fresh Stokes layer exp(-n^2 / 4 nu dt) with dn = sqrt(2 nu dt): 2.8 % low
    nu_dt = dn**2 / 2.0
    w = loads.wall_vorticity(P, np.tile(np.exp(-(n**2) / (4 * nu_dt)), (16, 1)))
    assert w[0] == pytest.approx(0.9718, abs=1e-4)


def test_impulse_of_potential_flow_sheet():
    # bound sheet of the stream past a circle: g = -2U sin(theta), impulse (-2 pi U R^2, 0)
    errs = []
    for n in (64, 128):
        P = Panels.circle(R, n)
        wall = P.solve((U, 0.0))
        imp = loads.impulse(np.zeros((0, 2)), np.zeros(0), P, wall.g)
        exact = -2.0 * math.pi * U * R**2
        errs.append(abs(imp[0] / exact - 1.0))
        assert abs(imp[1]) < 1e-12
    assert errs[1] < 2e-3
    assert errs[0] / errs[1] > 3.5


def test_impulse_of_point_vortices():
    x = np.array([[1.0, 2.0], [-3.0, 0.5]])
    g = np.array([2.0, -1.0])
    np.testing.assert_allclose(loads.impulse(x, g), [2 * 2 - 0.5, -(2 * 1 + 3)], rtol=1e-15)


def test_coefficients_and_cp():
    assert loads.coefficients([2.0, -1.0], 2.0, 1.0, 2.0).tolist() == [1.0, -0.5]
    P = Panels.circle(R, 40)
    theta, cp = loads.pressure_coefficient(P, np.cos(_theta(P)), 1.0, 1.0)
    k = int(np.argmin(theta))
    assert cp[k] == 1.0 and theta[k] < 2 * math.pi / 40


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda P: loads.wall_pressure(P, np.zeros(3), 0.1), "gamma"),
        (lambda P: loads.wall_pressure(P, np.zeros(8), -0.1), "dt"),
        (lambda P: loads.surface_force(P, np.zeros(8), np.zeros(8), -1.0), "mu"),
        (lambda P: loads.wall_vorticity(P, np.zeros((8,))), "layer_vorticity"),
        (lambda P: loads.wall_pressure("circle", np.zeros(8), 0.1), "panels"),
        (lambda P: loads.coefficients([1, 0], 1.0, 0.0, 1.0), "speed"),
    ],
)
def test_bad_input(call, name):
    P = Panels.circle(R, 8)
    with pytest.raises(ConfigError) as exc:
        call(P)
    assert exc.value.parameter == name


def test_surface_moment_of_uniform_stresses_on_a_circle():
    # about the centre a pressure of any distribution has no moment on a circle (its normals
    # are radial), a uniform pressure none about any point; a uniform wall vorticity gives
    # M_f = mu omega R * (perimeter), the midpoint rule's R being the midpoints' radius
    P = Panels.circle(0.5, 64)
    rng = np.random.default_rng(3)
    mp, mf = loads.surface_moment(P, rng.normal(size=64), np.zeros(64), 0.01, (0.0, 0.0))
    assert abs(mp) < 1e-15 and mf == 0.0
    mp, _ = loads.surface_moment(P, np.full(64, 2.5), np.zeros(64), 0.01, (0.3, -0.7))
    assert abs(mp) < 1e-14
    r_mid = float(np.hypot(*P.midpoint[0]))
    _, mf = loads.surface_moment(P, np.zeros(64), np.full(64, 3.0), 0.01, (0.0, 0.0))
    assert mf == pytest.approx(0.01 * 3.0 * r_mid * P.perimeter, rel=1e-13)
    # about another point the friction moment adds that of the net friction force
    _, ff = loads.surface_force(P, np.zeros(64), np.full(64, 3.0), 0.01)
    _, mf2 = loads.surface_moment(P, np.zeros(64), np.full(64, 3.0), 0.01, (0.2, 0.1))
    assert mf2 == pytest.approx(mf - (0.2 * ff[1] - 0.1 * ff[0]), abs=1e-15)
    with pytest.raises(ConfigError) as e:
        loads.surface_moment(P, np.zeros(64), np.zeros(64), 0.01, (0.0, np.nan))
    assert e.value.parameter == "point"
