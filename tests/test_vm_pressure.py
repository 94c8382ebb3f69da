"""Pressure of a vortex-method state at field points (sphvortex.vortex.pressure)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from sphvortex import ConfigError
from sphvortex.vortex import pressure as pr
from sphvortex.vortex.panels import BodySet, Panels

NONE = (np.zeros((0, 2)), np.zeros(0))


def _ring(r, n=40, c=0.0):
    z = c + r * np.exp(1j * np.linspace(0.05, 2 * math.pi, n, endpoint=False))
    return z, np.column_stack([z.real, z.imag])


def test_double_layer_reproduces_an_exterior_harmonic_function():
    # F = Re(1/(z - z0) + 0.3i/(z - z0)^2), z0 inside: bounded, zero at infinity, no flux.
    # Given F + 3 on the wall (an unknown constant, as the wall pressure), the solver must
    # return F off the wall and the constant -3; the collocated double layer converges at
    # second order (measured 3.2e-4 at 128 panels, 7.9e-5 at 256, on r = 2R)
    z0 = 0.1 + 0.05j

    def F(z):
        return (1.0 / (z - z0) + 0.3j / (z - z0) ** 2).real

    errs = []
    for n in (128, 256):
        P = Panels.circle(0.5, n)
        S = pr.DirichletExterior(P)
        zm = P.midpoint[:, 0] + 1j * P.midpoint[:, 1]
        mu, c = S.solve(F(zm) + 3.0)
        assert c[0] == pytest.approx(-3.0, abs=1e-10)
        z, pts = _ring(1.0)
        errs.append(np.max(np.abs(S.evaluate(mu, pts) - F(z))))
    assert errs[0] < 6e-4 and errs[1] < 1.5e-4
    assert errs[0] / errs[1] > 3.5


def test_double_layer_with_two_bodies_fixes_one_constant_per_body():
    # two circles, a dipole inside each: the data carry a different constant on each body
    A = Panels.circle(0.5, 192, center=(0.0, 0.0))
    B = Panels.circle(0.3, 128, center=(1.2, 0.4))
    S = pr.DirichletExterior(BodySet([A, B]))
    z1, z2 = 0.05j, 1.2 + 0.45j

    def F(z):
        return (0.2 / (z - z1)).real + (0.1j / (z - z2)).real

    m = S.panels.midpoint
    zm = m[:, 0] + 1j * m[:, 1]
    f = F(zm) + np.where(S.panels.body == 0, 1.5, -0.7)
    mu, c = S.solve(f)
    assert c == pytest.approx([-1.5, 0.7], abs=2e-4)
    # a ring round both bodies, and the gap between them
    z = np.concatenate([_ring(1.5, c=0.5 + 0.2j)[0], [0.75 + 0.2j, 0.8 + 0.1j]])
    pts = np.column_stack([z.real, z.imag])
    assert np.max(np.abs(S.evaluate(mu, pts) - F(z))) < 5e-4


def test_potential_flow_past_a_circle_is_bernoulli():
    # no vortices, u_inf = (1, 0), steady slip wall: Cp = 1 - |u|^2/U^2 with the exact
    # |u|^2 = |1 - R^2/z^2|^2, i.e. 1 - 4 sin^2(theta) on the wall. The error is that of the
    # panel velocity, second order: measured 3.8e-4 (128 panels) and 9.4e-5 (256) on
    # r = 2R, 1.6e-3 and 4.0e-4 for the wall values at the midpoints
    errs = []
    for n in (128, 256):
        P = Panels.circle(0.5, n)
        w = P.solve((1.0, 0.0))
        z, pts = _ring(1.0)
        p, pw = pr.pressure(pts, *NONE, 0.01, panels=P, g=w.g, stream=(1.0, 0.0), p_inf=0.25)
        exact = 1.0 - np.abs(1.0 - 0.25 / z**2) ** 2
        th = np.arctan2(P.midpoint[:, 1], P.midpoint[:, 0])
        e_ring = np.max(np.abs((p - 0.25) / 0.5 - exact))
        e_wall = np.max(np.abs((pw - 0.25) / 0.5 - (1.0 - 4.0 * np.sin(th) ** 2)))
        errs.append((e_ring, e_wall))
    assert errs[0][0] < 6e-4 and errs[1][0] < 1.5e-4
    assert errs[0][1] < 2.5e-3 and errs[1][1] < 6e-4
    assert errs[0][0] / errs[1][0] > 3.5
    # inside the body: no pressure
    p, _ = pr.pressure([[0.1, 0.0]], *NONE, 0.01, panels=P, g=w.g, stream=(1.0, 0.0))
    assert math.isnan(p[0])


def test_accelerating_potential_flow_frame_term():
    # a circle accelerating through fluid at rest, seen in its frame: stream U_r = (U, 0),
    # dU_r/dt = (a, 0). The wall data are the exact wall pressure of the body at rest in the
    # accelerating stream, p_1 = -rho (2 a R cos(th) + |u|^2/2) + const (unsteady Bernoulli,
    # phi_1 = U (r + R^2/r) cos th); the field must return the pressure of the fluid at rest
    # at infinity, p - p_inf = -rho a R^2 cos(th)/r + rho (U^2 - |u|^2)/2: the frame term
    # a.(x - x_c) and a non-zero double layer (the dipole) both enter. The panel mean of
    # |u|^2 on the polygon differs from the circle's at first order in the panel length:
    # measured 2.5e-4 (128 panels) and 1.2e-4 (256) on r = 2R
    U, a, R = 1.0, 0.7, 0.5
    P = Panels.circle(R, 256)
    w = P.solve((U, 0.0))
    th = np.arctan2(P.midpoint[:, 1], P.midpoint[:, 0])
    p1 = -(2.0 * a * R * np.cos(th) + 2.0 * (U * np.sin(th)) ** 2) + 4.0
    z, pts = _ring(2 * R)
    p, _ = pr.pressure(
        pts, *NONE, 0.01, panels=P, g=w.g, stream=(U, 0.0), stream_rate=(a, 0.0), wall_pressure=p1
    )
    exact = -a * R**2 * (z.real / np.abs(z)) / np.abs(z) + 0.5 * (
        U**2 - np.abs(U * (1.0 - R**2 / z**2)) ** 2
    )
    assert np.max(np.abs(p - exact)) < 3e-4
    # without the frame term the far field would keep the driving gradient -rho a x
    p0, _ = pr.pressure(pts, *NONE, 0.01, panels=P, g=w.g, stream=(U, 0.0), wall_pressure=p1)
    assert np.max(np.abs(p0 - exact)) > 0.1


def _lamb_oseen_exact(r, gam, four_nu_t):
    def f(q):
        return (gam / (2 * math.pi)) ** 2 * (1.0 - math.exp(-q * q / four_nu_t)) ** 2 / q**3

    return -np.array([quad(f, ri, np.inf, limit=200)[0] for ri in r])


def test_lamb_oseen_vortex_pressure():
    # p - p_inf = -rho int_r^inf v^2/r' dr' for v = Gamma/(2 pi r) (1 - exp(-r^2/4 nu t)),
    # from lattice particles seen through Gaussian blobs eps = h. The blobs smooth the
    # vortex (4 nu t -> 4 nu t + eps^2) and u x omega across a blob: the error is second
    # order in eps, 1.96 eps^2/(4 nu t) of the peak |p| (measured 2.0 % at h = 0.02 and
    # 0.50 % at h = 0.01, 4 nu t = 0.04)
    four_nu_t, gam = 0.04, 1.0
    r = np.linspace(0.0, 0.8, 17)[1:]
    pts = np.column_stack([0.8 * r, 0.6 * r])
    exact = _lamb_oseen_exact(r, gam, four_nu_t)
    errs = []
    for h in (0.02, 0.01):
        ax = np.arange(-1.0, 1.0 + h / 2, h)
        X, Y = np.meshgrid(ax, ax)
        x = np.column_stack([X.ravel(), Y.ravel()])
        g = gam * h * h * np.exp(-np.sum(x**2, axis=1) / four_nu_t) / (math.pi * four_nu_t)
        keep = g > 1e-14 * g.max()
        p, none = pr.pressure(pts, x[keep], g[keep], h, "gaussian-2", tol=1e-10, rho=2.0)
        assert none is None
        err = np.max(np.abs(p / 2.0 - exact)) / np.max(np.abs(exact))
        assert err < 2.5 * h * h / four_nu_t
        errs.append(err)
    assert errs[0] / errs[1] > 3.5


def _cylinder(steps, probes=None):
    from sphvortex.vortex.scheme import VortexMethod

    P = Panels.circle(0.5, 128)
    m = VortexMethod(nu=0.01, dt=0.05, panels=P, probes=probes)
    t = 0.0
    for s in range(steps):
        m.step(t, 0.05, s)
        t += 0.05
    return m, P, t


def test_field_pressure_approaches_the_wall_pressure_of_the_loads_route():
    # impulsive start at Re = 100, 6 steps: the field pressure along the normals through the
    # midpoints tends to the wall-stress route's p_w (3-21), (3-22), compared up to the
    # constant the wall route leaves open (both at the front panel). The wall data make the
    # limit exact; what is tested is that every part of the field (blob velocity, B_omega,
    # the double layer, the slip) is continuous up to the wall: the gap is the normal
    # gradient times d, measured max |dCp| = 0.093 at d = 0.01 and 0.019 at d = 0.002
    m, P, t = _cylinder(6)
    x, g = m.state["x"], m.state["gamma"]
    k = int(np.argmax(-P.midpoint[:, 0]))
    gaps = []
    for d in (0.01, 0.002):
        p = m.field_pressure(
            t, P.midpoint + d * P.normal, x, g, m.wall.g, m._p, tol=1e-10, method="direct"
        )
        gaps.append(np.max(np.abs((p - p[k]) - (m._p - m._p[k]))) / 0.5)
    assert gaps[1] < 0.03
    assert gaps[0] / gaps[1] > 3.5
    # the field fixes the constant the wall route leaves open (from B_inf, through the whole
    # field): the front Cp is above the inviscid 1, as viscous stagnation flow must be; a
    # sanity bound, no exact value (measured 1.32 here, 1.11 at t = 8 in a longer run)
    _, pw = pr.pressure(
        P.midpoint, x, g, m.sigma, m.core, P, m.wall.g, m.stream_at(t), wall_pressure=m._p
    )
    assert 1.0 < pw[k] / 0.5 < 1.5


def test_probe_pressure_equals_the_grid_evaluation(tmp_path):
    import csv

    import h5py

    import sphvortex as sv
    from sphvortex.cli import main

    run = sv.run(
        "cylinder",
        tmp_path / "c",
        resolution=64,
        re=100.0,
        dt=0.05,
        max_steps=3,
        probes=[1.0, 0.25, 0.75, -0.5],
        post=False,
    )
    with open(run.path / "diagnostics.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert "probe1_p" in rows[0]
    assert main(["convert", str(run.path), "--to", "vtk", "--grid=0.75,1.0,-0.5,0.25,2,4"]) == 0
    checked = 0
    for snap in run.snapshots():
        with h5py.File(run.path / "fields" / f"{snap.stem}.h5") as h5:
            t = float(h5.attrs["t"])
            p, cp = h5["fields/p"][:], h5["fields/cp"][:]
        row = min(rows, key=lambda r: abs(float(r["t"]) - t))
        assert float(row["t"]) == pytest.approx(t, abs=1e-12)
        # grid (y, x): probe0 at (x=1.0, y=0.25) is p[3, 1], probe1 at (0.75, -0.5) is p[0, 0]
        for k, v in ((0, p[3, 1]), (1, p[0, 0])):
            assert float(row[f"probe{k}_p"]) == pytest.approx(v, rel=1e-5, abs=1e-6)
        assert np.allclose(cp, 2.0 * p)
        checked += 1
    assert checked >= 2


def test_bad_wall_pressure():
    P = Panels.circle(0.5, 32)
    w = P.solve((1.0, 0.0))
    with pytest.raises(ConfigError) as exc:
        pr.pressure([[1.0, 0.0]], *NONE, 0.01, panels=P, g=w.g, wall_pressure=np.zeros(5))
    assert exc.value.parameter == "wall_pressure"
    with pytest.raises(ConfigError):
        pr.pressure([[1.0, 0.0]], *NONE, 0.01, panels=P)


def test_probe_pressure_switch():
    from sphvortex.vortex.scheme import VortexMethod

    P = Panels.circle(0.5, 32)
    kw = {"nu": 0.01, "dt": 0.05, "panels": P, "probes": [[1.0, 0.0]]}
    with pytest.raises(ConfigError) as exc:
        VortexMethod(probe_pressure="yes", **kw)
    assert exc.value.parameter == "probe_pressure"
    assert "probe0_p" not in VortexMethod(probe_pressure=False, **kw).diagnostics(0.0)
    # before any step: a steady slip wall, i.e. Bernoulli on the potential flow at (1, 0),
    # where |u| = U (1 - R^2/r^2) = 0.75 (32 panels: measured 1.8e-3 off, 1.1e-4 at 128)
    row = VortexMethod(**kw).diagnostics(0.0)
    assert row["probe0_p"] == pytest.approx(0.5 * (1.0 - 0.75**2), abs=5e-3)


def test_probe_and_grid_agree_during_a_rotation_pulse():
    # the body's interior vorticity 2 Omega enters velocity and pressure of both; the grid
    # evaluates the snapshot with fast sums (fmm_tol 1e-6), the probes with direct ones
    from sphvortex.vortex.scheme import VortexMethod

    m = VortexMethod(
        nu=0.01,
        dt=0.05,
        panels=Panels.circle(0.5, 64),
        probes=[[1.0, 0.25]],
        perturbation="rotation",
        perturbation_amplitude=0.5,
    )
    t = 0.0
    for s in range(4):
        m.step(t, 0.05, s)
        t += 0.05
    assert m.omega_at(t) > 0.2
    row = m.diagnostics(t)
    f = m.fields(m.snapshot(), t, np.array([[1.0, 0.25]]))
    assert f["u"][0] == pytest.approx([row["probe0_u"], row["probe0_v"]], abs=1e-6)
    assert f["p"][0] == pytest.approx(row["probe0_p"], abs=1e-6)
