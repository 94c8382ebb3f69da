"""The vortex-method model: Kelvin's theorem, body condition, diffusion cadence, input checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphvortex import ConfigError, SimulationError
from sphvortex.vortex.diffusion import LambOseenGrid
from sphvortex.vortex.fmm import biot_savart
from sphvortex.vortex.panels import Panels
from sphvortex.vortex.scheme import VortexMethod


def _cylinder(n=48, re=100.0, dt=0.05, **kw):
    return VortexMethod(nu=1.0 / re, dt=dt, u_inf=(1.0, 0.0), panels=Panels.circle(0.5, n), **kw)


def test_kelvin_total_circulation_conserved():
    # fluid + bound sheet + body rotation + dropped stays 0 to round-off, through a rotation
    # pulse (which changes the body circulation) and with population control dropping
    m = _cylinder(
        perturbation="rotation",
        perturbation_amplitude=2.0,
        perturbation_start=0.1,
        perturbation_duration=0.2,
        diffusion_options={"drop_tol": 1e-4},
    )
    t, worst, dropped, body = 0.0, 0.0, 0.0, []
    for s in range(8):
        m.step(t, m.dt, s)
        t += m.dt
        d = m.diagnostics(t)
        worst = max(worst, abs(d["circulation"]))
        dropped = d["circulation_dropped"]
        body.append(m.body_circulation())
    assert worst < 1e-13
    # the test has teeth: the bookkeeping terms are far from round-off
    assert abs(dropped) > 1e-9
    assert np.ptp(body) > 0.1


def test_body_condition_inside_the_body():
    # (3-14) with the BIE (3-15) closed by Kelvin: the extended field inside the body is the
    # rigid motion (zero); vortices near the wall from a few steps of an impulsive start
    m = _cylinder(n=128, re=200.0, dt=0.04)
    t = 0.0
    for s in range(3):
        m.step(t, m.dt, s)
        t += m.dt
    r = np.linspace(0.0, 0.15, 6)
    xin = np.column_stack([r * np.cos(3 * r), r * np.sin(3 * r)])
    x, g = m.state["x"], m.state["gamma"]
    wall = m._solve(t, x, g)
    u = m.u_inf + m.panels.induced_velocity(xin, wall)
    u += biot_savart(x, g, m.sigma, targets=xin, core=m.core, method="direct")
    # second order in the panel length: 4e-4 U at 128 panels (measured)
    assert np.max(np.hypot(*u.T)) < 2e-3


def _lamb_oseen_model(k, dt=0.1, nu=0.01, gamma=0.1, t0=1.0):
    m = VortexMethod(nu=nu, dt=dt, u_inf=(0.0, 0.0), diffusion_every=k)
    init = LambOseenGrid(nu, t0, h=m.h)
    res = init.diffuse(np.zeros((1, 2)), np.array([gamma]))
    m.set_particles(res.x, res.gamma, res.area)
    return m


def test_diffusion_every_k_steps():
    # with dt_d = k dt the Stokes step runs on steps k-1, 2k-1, ... over k dt, and the peak
    # vorticity still follows Lamb-Oseen to 1e-4
    nu, gamma, t0, k = 0.01, 0.1, 1.0, 2
    m = _lamb_oseen_model(k)
    assert m.dt_d == pytest.approx(0.2)
    counts, t = [m.n_particles], 0.0
    for s in range(6):
        m.step(t, m.dt, s)
        t += m.dt
        counts.append(m.n_particles)
    # the lattice grows only when the Stokes step runs: after steps 1, 3 and 5
    changed = [s for s in range(6) if counts[s + 1] != counts[s]]
    assert changed == [1, 3, 5]
    peak = m.diagnostics(t)["omega_max"]
    exact = gamma / (4 * math.pi * nu * (t0 + t))
    assert abs(peak / exact - 1.0) < 1e-4


def test_short_landing_step_postpones_diffusion():
    m = _lamb_oseen_model(1)
    n0 = m.n_particles
    m.step(0.0, 0.01, 0)  # a tenth of the nominal step: postponed
    assert m.n_particles == n0 and m.sc["owed"] == pytest.approx(0.01)
    m.step(0.01, 0.1, 1)  # diffuses over 0.11 on the nominal lattice
    assert m.sc["tau_last"] == pytest.approx(0.11) and m.sc["owed"] == 0.0
    peak = m.diagnostics(0.11)["omega_max"]
    assert abs(peak / (0.1 / (4 * math.pi * 0.01 * 1.11)) - 1.0) < 1e-4


def test_max_particles_raises():
    m = _cylinder(max_particles=100)
    with pytest.raises(SimulationError, match="max_particles"):
        m.step(0.0, m.dt, 0)


@pytest.mark.parametrize(
    "kw, name",
    [
        ({"foo": 1}, "foo"),
        ({"nu": -1.0}, "nu"),
        ({"dt": 0.0}, "dt"),
        ({"core": "cubic"}, "core"),
        ({"diffusion": "pse"}, "diffusion"),
        ({"diffusion_every": 0}, "diffusion_every"),
        ({"perturbation": "shake"}, "perturbation"),
        ({"perturbation": "rotation"}, "perturbation"),  # no body
        ({"perturbation": "translation"}, "perturbation"),  # no body
        ({"start": "ramp"}, "start"),
        ({"start_time": 0.0}, "start_time"),
        ({"wake_cut": 5.0}, "wake_cut"),  # no body
        ({"fmm_tol": 0.5}, "fmm_tol"),
        ({"biot_savart": "tree"}, "biot_savart"),
        ({"u_inf": (1.0,)}, "u_inf"),
        ({"diffusion_options": {"bogus": 1}}, "diffusion_options"),
    ],
)
def test_bad_parameters(kw, name):
    base = {"nu": 0.01, "dt": 0.1}
    with pytest.raises(ConfigError) as exc:
        VortexMethod(**{**base, **kw})
    assert exc.value.parameter == name


def test_integrator_must_be_rk4():
    with pytest.raises(ConfigError) as exc:
        VortexMethod("verlet", nu=0.01, dt=0.1)
    assert exc.value.parameter == "integrator"


def test_direct_fallback_matches_fast_sum():
    from sphvortex.vortex.scheme import _direct_fallback

    rng = np.random.default_rng(3)
    x = rng.normal(size=(300, 2))
    g = rng.normal(size=300)
    t = rng.normal(size=(50, 2))
    ref = biot_savart(x, g, 0.05, targets=t, method="direct")
    np.testing.assert_allclose(_direct_fallback(x, g, 0.05, targets=t), ref, rtol=1e-12, atol=1e-14)


def test_random_walk_diffusion_conserves_circulation():
    # the registered alternative: Kelvin still holds; the wall vorticity (no cells) is NaN
    m = _cylinder(diffusion="random-walk")
    t = 0.0
    for s in range(3):
        m.step(t, m.dt, s)
        t += m.dt
    d = m.diagnostics(t)
    assert abs(d["circulation"]) < 1e-13
    assert m.check_finite() is None and math.isnan(d["cd_friction"])
    assert np.isfinite(d["cd_impulse"])


def _early_force(m, steps):
    """Force rows (t - dt/2, Cd, Cl, Cd_impulse, Cl_impulse) of the first ``steps`` steps."""
    t, rows = 0.0, []
    for s in range(steps):
        m.step(t, m.dt, s)
        t += m.dt
        d = m.diagnostics(t)
        rows.append((t - 0.5 * m.dt, d["cd"], d["cl"], d["cd_impulse"], d["cl_impulse"]))
    return np.array(rows)


def test_smooth_start_added_mass():
    # a cylinder accelerated from rest, U(t) = sin^2(pi t / 2): at early times the force is
    # the potential-flow added mass rho A U'(t) (coefficient 1 for a circle); the viscous
    # part grows like sqrt(nu t). Measured at Re = 1000, 64 panels: +1.4 % at t = 0.025
    m = _cylinder(n=64, re=1000.0, dt=0.01, start="smooth", start_time=1.0, speed=1.0)
    rows = _early_force(m, 3)
    tm, cd, cd_imp = rows[:, 0], rows[:, 1], rows[:, 3]
    ref = math.pi * 0.25 * (0.5 * math.pi) * np.sin(math.pi * tm) / 0.5
    assert np.max(np.abs(cd / ref - 1.0)) < 0.04
    # the impulse route, with the same frame term, agrees
    assert np.max(np.abs(cd_imp / cd - 1.0)) < 0.02
    # without the frame term -rho A dU/dt the force would be twice as large
    assert np.all(cd < 1.5 * ref)


def test_cross_stream_pulse_added_mass():
    # the body pushed across still fluid, V(t) = V0 sin(pi t / tau): lift = -rho A V'(t)
    m = VortexMethod(
        nu=1e-3,
        dt=0.01,
        u_inf=(0.0, 0.0),
        panels=Panels.circle(0.5, 64),
        perturbation="translation",
        perturbation_amplitude=0.5,
        perturbation_start=0.0,
        perturbation_duration=1.0,
        speed=1.0,
    )
    rows = _early_force(m, 3)
    tm, cl, cl_imp = rows[:, 0], rows[:, 2], rows[:, 4]
    ref = -math.pi * 0.25 * 0.5 * math.pi * np.cos(math.pi * tm) / 0.5
    assert np.max(np.abs(cl / ref - 1.0)) < 0.04
    assert np.max(np.abs(cl_imp / cl - 1.0)) < 0.02
    assert np.max(np.abs(rows[:, 1])) < 1e-3 * np.max(np.abs(ref))


def test_stream_law():
    m = _cylinder(start="smooth", start_time=2.0)
    assert np.allclose(m.stream_at(0.0), 0.0)
    assert np.allclose(m.stream_at(1.0), (0.5, 0.0))
    assert np.allclose(m.stream_at(2.5), (1.0, 0.0))
    # the rate is the derivative of the law
    h = 1e-6
    num = (m.stream_at(0.7 + h) - m.stream_at(0.7 - h)) / (2 * h)
    assert np.allclose(m.stream_dot_at(0.7), num, rtol=1e-8)


def test_wake_cut_keeps_kelvin_bookkeeping():
    # vortices past x = 0.7 are removed at each Stokes step; the circulation they carry goes
    # to the dropped total, so fluid + body + dropped stays at its initial 0
    # (the symmetric wake drops as much positive as negative circulation: perturb it)
    kw = {"perturbation": "rotation", "perturbation_amplitude": 1.0, "perturbation_duration": 0.2}
    ref = _cylinder(n=48, re=100.0, dt=0.05, **kw)
    m = _cylinder(n=48, re=100.0, dt=0.05, wake_cut=0.7, **kw)
    t, worst = 0.0, 0.0
    for s in range(10):
        m.step(t, m.dt, s)
        ref.step(t, m.dt, s)
        t += m.dt
        worst = max(worst, abs(m.diagnostics(t)["circulation"]))
    x = m.state["x"]
    # removal happens before the advection of the step: at most one step's travel beyond
    assert x[:, 0].max() < 0.7 + 2.0 * m.dt
    assert ref.state["x"][:, 0].max() > 0.9
    assert abs(m.sc["dropped"]) > 1e-4
    assert worst < 1e-13


@pytest.mark.parametrize("far_wake", ["dropped", "merged"])
def test_wake_cut_keeps_the_impulse_force_continuous(far_wake):
    # the removed vortices keep their impulse (carried on with the stream): the impulse
    # route still agrees with the wall-stress route as it does without the cut (1.6 % at
    # Re = 100, 64 panels; 1.7 % with the cut at 1.5 D; without the stored impulse a Re = 140
    # run showed Cd_impulse = -5.7 after a cut)
    kw = {"perturbation": "rotation", "perturbation_amplitude": 1.0, "perturbation_duration": 0.2}
    m = _cylinder(n=64, re=100.0, dt=0.05, wake_cut=1.5, far_wake=far_wake, **kw)
    t, gap = 0.0, []
    for s in range(40):
        m.step(t, m.dt, s)
        t += m.dt
        d = m.diagnostics(t)
        gap.append(d["cd_impulse"] / d["cd"] - 1.0)
    assert m.sc["cut_gamma"] != 0.0
    assert np.max(np.abs(gap[5:])) < 0.03


def test_far_wake_merge_keeps_circulation_and_centroid_per_sign():
    m = _cylinder(wake_cut=5.0, far_cell=0.5)
    rng = np.random.default_rng(3)
    xf = rng.uniform([5.0, -1.0], [6.0, 1.0], size=(400, 2))
    gf = rng.normal(size=400)
    m._merge_far(xf, gf, t=2.0)
    f = m.far
    assert len(f["gamma"]) <= 2 * 2 * 4  # 2 x 4 cells of 0.5, two signs
    for sign in (1.0, -1.0):
        a, b = gf * sign > 0, f["gamma"] * sign > 0
        assert abs(f["gamma"][b].sum() - gf[a].sum()) < 1e-12
        np.testing.assert_allclose(
            (f["gamma"][b, None] * f["x"][b]).sum(0), (gf[a, None] * xf[a]).sum(0), atol=1e-11
        )


def test_far_wake_induces_the_point_vortex_velocity_far_away():
    m = _cylinder(wake_cut=5.0, far_cell=0.5)
    m.far = {"x": np.array([[10.0, 0.0]]), "gamma": np.array([2.0])}
    u = m.far_velocity(0.0, np.array([[0.0, 0.0], [10.0, 3.0]]))
    # Gamma / (2 pi r), counter-clockwise; the Gaussian core of 0.25 is e^-(r/0.25)^2 off
    np.testing.assert_allclose(u[0], [0.0, -2.0 / (2 * np.pi * 10.0)], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(u[1], [-2.0 / (2 * np.pi * 3.0), 0.0], rtol=1e-9, atol=1e-12)


def test_far_wake_keeps_kelvin_and_acts_on_the_wall():
    # the merged far wake is counted in Kelvin's bookkeeping as the dropped circulation,
    # and its velocity reaches the wall solution: the wall sheet differs from a dropped wake
    kw = {"perturbation": "rotation", "perturbation_amplitude": 1.0, "perturbation_duration": 0.2}
    a = _cylinder(n=48, re=100.0, dt=0.05, wake_cut=0.9, far_wake="merged", **kw)
    b = _cylinder(n=48, re=100.0, dt=0.05, wake_cut=0.9, far_wake="dropped", **kw)
    t, worst = 0.0, 0.0
    for s in range(12):
        a.step(t, a.dt, s)
        b.step(t, b.dt, s)
        t += a.dt
        worst = max(worst, abs(a.diagnostics(t)["circulation"]))
    assert worst < 1e-13
    assert len(a.far["gamma"]) > 0 and len(b.far["gamma"]) == 0
    assert abs(a.far["gamma"].sum() - a.sc["cut_gamma"]) < 1e-12
    assert np.max(np.abs(a.wall.g - b.wall.g)) > 1e-6
