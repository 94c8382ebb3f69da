"""The vortex method with several rigid bodies: coupled BIE, Kelvin per body, loads per body."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphvortex import ConfigError
from sphvortex.vortex.diffusion import LambOseenGrid
from sphvortex.vortex.panels import BodySet, Panels
from sphvortex.vortex.scheme import VortexMethod

U = np.array([1.0, 0.0])


def _pair(n=48, half_spacing=1.0, re=100.0, dt=0.05, **kw):
    """Two equal circles side by side, symmetric about the stream axis y = 0."""
    bodies = [
        Panels.circle(0.5, n, center=(0.0, half_spacing)),
        Panels.circle(0.5, n, center=(0.0, -half_spacing)),
    ]
    return VortexMethod(nu=1.0 / re, dt=dt, u_inf=(1.0, 0.0), panels=bodies, **kw)


@pytest.mark.parametrize("d", [25.0, 50.0])
def test_far_body_recovers_the_single_body_solution(d):
    # a circle of radius R in the stream U disturbs it by a doublet, |u'| = U R^2/d^2 at the
    # distance d; the wall of the other circle doubles a uniform disturbance, so the slip on
    # body A moves by 2 U R^2/d^2 to leading order (2e-4 U at 50 D): the coupled solution
    # must match the single-body one to that, and the change must be that interference (it
    # falls like 1/d^2), not discretisation noise
    n, R = 128, 0.5
    A = Panels.circle(R, n)
    B = Panels.circle(R, n, center=(0.0, d))
    two = BodySet([A, B]).solve(U, circulation=[0.0, 0.0])
    one = A.solve(U)
    dev = np.max(np.abs(two.u_tau[:n] - one.u_tau))
    lead = 2.0 * U[0] * R**2 / d**2
    assert 0.9 * lead < dev < 1.1 * lead


def test_potential_flow_no_penetration_and_kelvin_per_body():
    # a circle and an inclined ellipse half a diameter apart in an oblique stream, prescribed
    # body circulations: each body's sheet carries minus its C_b to round-off; inside both
    # bodies the extended field is the rest state (the BIE's own condition, second order);
    # the normal velocity at the panel midpoints is the polygon's first-order pointwise error
    # (about 1.4 U/N measured on one circle, 2.2 U/N here at N = 128): bound 3 U/N, and it
    # halves with N
    u_inf = np.array([1.0, 0.2])
    C = np.array([0.3, -0.1])
    worst = []
    for n in (128, 256):
        A = Panels.circle(0.5, n, center=(0.0, 0.75))
        B = Panels.ellipse(0.6, 0.3, n, center=(0.3, -0.75), angle=0.3)
        S = BodySet([A, B])
        w = S.solve(u_inf, circulation=C)
        np.testing.assert_allclose(S.circulations(w.g), -C, rtol=0.0, atol=1e-14)
        um = u_inf + S.sheet_velocity(w.g, S.midpoint)
        un = np.max(np.abs(np.sum(um * S.normal, axis=1)))
        assert un < 3.0 * np.hypot(*u_inf) / n
        worst.append(un)
        r = np.linspace(0.0, 0.2, 5)
        spiral = np.column_stack([r * np.cos(3 * r), r * np.sin(3 * r)])
        inside = np.vstack([A.center + spiral, B.center + 0.5 * spiral])
        ui = u_inf + S.sheet_velocity(w.g, inside)
        # 2.2e-4 measured at 128 panels
        assert np.max(np.hypot(*ui.T)) < 1e-3
    assert worst[0] / worst[1] > 1.8


def test_initial_vortices_count_for_the_first_body():
    m = _pair()
    m.set_particles([[2.0, 0.0], [3.0, 0.5]], [0.4, -0.1])
    np.testing.assert_allclose(m.body_circulations(), [-0.3, 0.0], rtol=0.0, atol=1e-14)


def test_circulation_bookkeeping_of_a_two_body_run():
    # fluid + both bodies + dropped stays 0 (Gamma_inf) through full viscous steps,
    # and each body's bound circulation is minus what it released (plus the initial vortex,
    # counted for body 0); population control drops circulation, so every term is live
    m = _pair(diffusion_options={"drop_tol": 1e-4})
    m.set_particles([[1.5, 0.2]], [0.25])
    # the first release hands body 0's bound -0.25 to the fluid: its C_0 is then 0.25 - 0.25
    np.testing.assert_allclose(m.body_circulations(), [-0.25, 0.0], rtol=0.0, atol=1e-14)
    t = 0.0
    worst, kelvin, absolute = 0.0, 0.0, 0.0
    for s in range(3):
        m.step(t, m.dt, s)
        t += m.dt
        d = m.diagnostics(t)
        worst = max(worst, abs(d["circulation"]))
        for b in ("body0", "body1"):
            kelvin = max(kelvin, abs(d[f"{b}_circulation"] + d[f"{b}_released"]))
        absolute = max(absolute, float(np.sum(np.abs(m.sheet) * m.panels.length)))
    assert worst < 1e-13
    assert kelvin < 1e-13
    # teeth: the terms are far from round-off
    assert abs(d["circulation_dropped"]) > 1e-8
    assert absolute > 0.1


def test_symmetric_pair_has_mirror_symmetric_loads():
    # two circles side by side, mirror images about the stream axis (lattice and contours
    # alike), impulsive start: Cd equal and Cl opposite. Measured to 3e-15 of the drag (the
    # panels of the two bodies run in opposite senses, so the sums differ in order); the
    # bound 1e-10 keeps a margin for round-off growth while any mix-up of the bodies' panels,
    # sheets or grids breaks the symmetry at the level of the loads
    m = _pair()
    t = 0.0
    for s in range(3):
        m.step(t, m.dt, s)
        t += m.dt
        d = m.diagnostics(t)
        scale = abs(d["body0_cd"])
        assert abs(d["body0_cd"] - d["body1_cd"]) < 1e-10 * scale
        assert abs(d["body0_cl"] + d["body1_cl"]) < 1e-10 * scale
        assert abs(d["cl_impulse"]) < 1e-10 * scale
        # teeth: the bodies attract each other at the start (faster flow in the gap)
        assert d["body0_cl"] < -0.05
        np.testing.assert_allclose(d["cd"], d["body0_cd"] + d["body1_cd"], rtol=1e-14)


def test_a_band_reaching_the_other_body_is_rejected():
    # at Re = 100, dt = 0.05 each band is 0.443 D deep: a gap of 0.4 D lets it reach the other
    # body, 0.45 D does not
    with pytest.raises(ConfigError) as e:
        _pair(half_spacing=0.7)
    assert e.value.parameter == "panels" and "reaches the other body" in str(e.value)
    _pair(half_spacing=0.725)
    with pytest.raises(ConfigError) as e:
        BodySet([Panels.circle(0.5, 32), Panels.circle(0.5, 32, center=(0.8, 0.0))])
    assert e.value.parameter == "panels"
    with pytest.raises(ConfigError) as e:
        _pair(perturbation="rotation", perturbation_amplitude=1.0)
    assert e.value.parameter == "perturbation"


def test_overlapping_bands_conserve_and_keep_the_mirror_symmetry():
    # a gap of 0.5 D: the two 0.443 D bands overlap in the gap (both have nodes there), each
    # band still ends outside the other body; Kelvin in total and per body to round-off, and
    # the mirror symmetry of the loads as for separate bands (measured 3e-15)
    m = _pair(half_spacing=0.75, diffusion_options={"drop_tol": 1e-6})
    grids = [m.diffusion.body_grid(P) for P in m.bodies]
    reach = [np.min(m.bodies[1 - b].nearest(grids[b].x)[1]) for b in (0, 1)]
    assert 0.0 < min(reach) < grids[0].depth
    t = 0.0
    for s in range(3):
        m.step(t, m.dt, s)
        t += m.dt
        d = m.diagnostics(t)
        assert abs(d["circulation"]) < 1e-13
        for b in ("body0", "body1"):
            assert abs(d[f"{b}_circulation"] + d[f"{b}_released"]) < 1e-13
        scale = abs(d["body0_cd"])
        assert abs(d["body0_cd"] - d["body1_cd"]) < 1e-10 * scale
        assert abs(d["body0_cl"] + d["body1_cl"]) < 1e-10 * scale
    # teeth: in the overlap both bands carry vorticity (band b's nodes within the other
    # body's band depth hold circulation)
    res = m.diffusion.diffuse(m.state["x"], m.state["gamma"], panels=m.panels)
    for b in (0, 1):
        on = res.owner == b
        over = m.bodies[1 - b].nearest(res.x[on])[1] < grids[1 - b].depth
        assert np.sum(np.abs(res.gamma[on][over])) > 1e-6


def test_diffusion_owner_is_the_nearest_body():
    # particles next to each body go onto that body's band (with its image), the others onto
    # the Cartesian grid; the circulation is conserved to round-off
    S = BodySet([Panels.circle(0.5, 64), Panels.circle(0.5, 64, center=(3.0, 0.0))])
    dg = LambOseenGrid(0.01, 0.05)
    # the last one is inside body 1, 0.1 from its wall: reflected into body 1's band
    x = np.array([[0.0, 0.55], [3.0, -0.55], [1.5, 0.0], [3.0, 0.4]])
    g = np.array([1.0, -0.5, 0.3, 0.2])
    sheet = np.concatenate([np.full(64, 0.1), np.full(64, -0.2)])
    res = dg.diffuse(x, g, panels=S, sheet=sheet)
    rep = res.report
    assert rep.n_body_fitted == 3 and rep.n_reflected == 1
    np.testing.assert_allclose(
        rep.released_bodies,
        [0.1 * S.bodies[0].perimeter, -0.2 * S.bodies[1].perimeter],
        rtol=1e-13,
    )
    assert abs(rep.circulation_error) < 1e-13
    for b in (0, 1):
        on = res.owner == b
        dist = S.bodies[b].nearest(res.x[on])[1]
        assert np.all(dist > 0.0) and np.max(dist) < dg.body_grid(S.bodies[b]).depth
        # band b holds what body b's particles and sheet gave it, nothing of the other body
        want = g[0] if b == 0 else math.fsum(g[[1, 3]])
        want += rep.released_bodies[b]
        assert abs(math.fsum(res.gamma[on]) - want) < 1e-6 * abs(want) + 1e-12


def test_restart_of_a_two_body_run_is_bit_identical():
    a = _pair()
    t = 0.0
    a.step(t, a.dt, 0)
    t += a.dt
    data = a.checkpoint_state()
    b = _pair()
    b.restore_state(data)
    a.step(t, a.dt, 1)
    b.step(t, b.dt, 1)
    assert np.array_equal(a.state["x"], b.state["x"])
    assert a.diagnostics(t) == b.diagnostics(t)


def test_random_walk_with_two_bodies_keeps_kelvin_per_body():
    # the random walk releases each body's sheet (reflecting walkers out of every body) and
    # the coupled BIE keeps each body's circulation at minus its release
    m = _pair(diffusion="random-walk", diffusion_options={"per_panel": 2})
    t = 0.0
    for s in range(2):
        m.step(t, m.dt, s)
        t += m.dt
        d = m.diagnostics(t)
        assert abs(d["circulation"]) < 1e-13
        for b in ("body0", "body1"):
            assert abs(d[f"{b}_circulation"] + d[f"{b}_released"]) < 1e-13
    # two releases of two walkers per panel of both bodies
    assert len(m.state["x"]) == 2 * 2 * m.panels.n
