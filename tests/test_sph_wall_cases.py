"""Wall-bounded SPH cases at CI size: each asserts its own figures of merit.

Measured at these sizes (1 thread): hydrostatic nx = 12, t = 3 (30 sound
crossings): pressure error 1.3% max, 0.9% mean of rho g H, spurious speed
0.8% of sqrt(g H), tank load 1.004 M g. Poiseuille nx = 12, Re = 10:
profile errors 0.9%, 1.1%, 1.3% at t = 0.2, 0.4, 1 and 4.4% at t = 6 (the
lattice bias of the viscous operator, see the case), wall friction 1.004 of
the body force. Couette nx = 12: 2.9%, 1.9%, 1.4%, then 0.27% at t = 6.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import sphvortex as sv
from sphvortex.cases.sph_cases import (
    Cavity,
    Couette,
    DamBreak,
    Hydrostatic,
    Poiseuille,
    _couette_series,
    _poiseuille_series,
)
from sphvortex.cases.sph_cases import _snapshots as case_snapshots
from sphvortex.errors import ConfigError


def _figures(case, tmp_path, **params):
    run = sv.run(case.name, tmp_path / case.name, post=False, **params)
    return {f.name: f for f in case.summary(run)}, run


def test_series_solutions_solve_the_diffusion_problem():
    y = np.linspace(0.0, 1.0, 201)
    nu, force = 0.1, 0.8
    # start from rest, steady limits, and u_t = nu u_yy + F at an interior time
    assert np.max(np.abs(_poiseuille_series(y, 0.0, force, nu, 1.0))) < 1e-6
    np.testing.assert_allclose(_poiseuille_series(y, 1e3, force, nu, 1.0), 4 * y * (1 - y))
    np.testing.assert_allclose(_couette_series(y, 1e3, 1.0, nu, 1.0), y, atol=1e-12)
    # at t = 1e-4 the layer sqrt(nu t) = 0.003 thick has not reached y = 0.9
    assert np.max(np.abs(_couette_series(y[y < 0.9], 1e-4, 1.0, nu, 1.0))) < 1e-3
    for series, f in ((_poiseuille_series, force), (_couette_series, 0.0)):
        args = (force, nu, 1.0) if f else (1.0, nu, 1.0)
        t, dt, dy = 0.7, 1e-5, y[1] - y[0]
        ut = (series(y, t + dt, *args) - series(y, t - dt, *args)) / (2 * dt)
        u = series(y, t, *args)
        uyy = (u[2:] - 2 * u[1:-1] + u[:-2]) / dy**2
        np.testing.assert_allclose(ut[1:-1], nu * uyy + f, atol=2e-3)


def test_hydrostatic_tank(tmp_path):
    case = Hydrostatic()
    figs, run = _figures(case, tmp_path, nx=12, tf=3.0)
    assert set(figs) == {
        "pressure_error_max",
        "pressure_error_mean",
        "spurious_speed",
        "tank_load_over_weight",
    }
    for f in figs.values():
        assert f.passed, f
    assert figs["pressure_error_max"].value < 0.03
    assert figs["spurious_speed"].value < 0.015
    assert figs["tank_load_over_weight"].value == pytest.approx(1.0, abs=0.01)
    d = run.diagnostics()
    for col in ("tank_fx", "tank_fy", "tank_fy_pressure", "tank_fy_viscous", "tank_moment"):
        assert col in d
    assert np.all(d["n_in_walls"] == 0)
    # 30 sound-crossing times of H / c0
    assert d["t"][-1] * 10.0 >= 30 - 1e-9


def test_poiseuille_profile_and_wall_friction(tmp_path):
    case = Poiseuille()
    figs, _ = _figures(case, tmp_path, nx=12, tf=6.0)
    assert {"profile_error_1", "profile_error_2", "profile_error_3"} <= set(figs)
    for f in figs.values():
        assert f.passed, f
    # transient within 2% of U, steady within 6% (viscous-operator lattice bias)
    assert max(figs[f"profile_error_{k}"].value for k in (1, 2, 3)) < 0.02
    assert figs["profile_error_final"].value < 0.06
    # at t = 6 the walls carry the body force: F_x = M F (minus the small acceleration)
    assert figs["wall_friction_ratio"].value == pytest.approx(1.0, abs=0.02)


def test_couette_profile_and_wall_shear(tmp_path):
    case = Couette()
    figs, run = _figures(case, tmp_path, nx=12, tf=6.0)
    for f in figs.values():
        assert f.passed, f
    assert figs["profile_error_final"].value < 0.01
    assert figs["wall_shear_ratio"].value == pytest.approx(1.0, abs=1.0 / 12)
    _, groups = run.read(run.snapshots()[-1])
    g = groups["ghosts"]
    top = g["x"][:, 1] > 1.0
    # the sliding lid: the viscous mirror about u = U at the wall
    np.testing.assert_allclose(0.5 * (g["u"][top, 0] + g["u_visc"][top, 0]), 1.0, atol=1e-12)


def test_dam_break_front(tmp_path):
    case = DamBreak()
    figs, run = _figures(case, tmp_path, nx=10, tf=1.5)
    assert len(figs) == 3
    for f in figs.values():
        assert f.passed, f
    T, Z = case.fronts(run)
    # the front starts at the column's foot and only advances
    assert Z[0] == pytest.approx(1.0, abs=1e-12)
    assert np.all(np.diff(Z) >= -1e-12) and Z[-1] > 2.0
    assert T[-1] == pytest.approx(1.5 * math.sqrt(2.0), rel=1e-9)


@pytest.mark.parametrize(
    ("case", "params", "parameter"),
    [
        ("poiseuille", {"nx": 5}, "nx"),
        ("couette", {"re": 0.0}, "re"),
        ("hydrostatic", {"mach": 0.9}, "mach"),
        ("dam-break", {"slip": "sticky"}, "slip"),
        ("poiseuille", {"scheme": "nope"}, "scheme"),
        ("cavity", {"lattice": "tri"}, "lattice"),
        ("moving-cylinder", {"nr": 2}, "nr"),
        ("moving-cylinder", {"slip": "sticky"}, "slip"),
    ],
)
def test_bad_case_parameters(case, params, parameter, tmp_path):
    with pytest.raises(ConfigError) as info:
        sv.run(case, tmp_path / "x", post=False, **params)
    assert info.value.parameter == parameter


def test_cavity_centrelines_against_ghia(tmp_path):
    # the validation size, nx = 20 to t = 15, gives 1.9 % (u) and 1.2 % (v) of U, inside
    # the case's 5 % band; the CI size (nx = 16, t = 6: the vortex not quite steady) gave
    # 5.24 % for u, so the bound here is 6 %
    case = Cavity()
    figs, run = _figures(case, tmp_path, nx=16, tf=6.0, output_dt=2.0)
    for name, f in figs.items():
        if name not in ("u_centreline_error", "v_centreline_error"):
            assert f.passed, f
    assert figs["u_centreline_error"].value < 0.06
    assert figs["v_centreline_error"].value < 0.06
    # at t = 2 the vortex is still spinning up: the same figure is larger (8.9 % measured)
    f = next(f for t, f in case_snapshots(run) if abs(t - 2.0) < 1e-9)
    (_, ug, us), _ = case.profiles(f, 16)
    assert np.max(np.abs(us - ug)) > 0.08


def test_added_mass_coefficient_of_a_confined_circle():
    from sphvortex.sph.loads import _coefficient, added_mass_coefficient

    # far walls: the unbounded value 1 plus a confinement correction of about
    # 2 R^2 / L^2 (its value in a circular tank of radius L)
    far = added_mass_coefficient(0.25, (0.0, 0.0), (-3.0, -3.0), (3.0, 3.0), panels=32)
    assert far == pytest.approx(1.0 + 2.0 / 144.0, abs=3e-3)
    # the tank of the moving-cylinder case: walls raise it by 20%
    tank = added_mass_coefficient(0.25, (0.0, 0.0), (-1.0, -0.75), (1.0, 0.75), panels=48)
    assert tank == pytest.approx(1.2028, abs=1e-3)
    # the unextrapolated panel solution is first order, 1.4% off at 64 panels
    raw = _coefficient(0.25, (0.0, 0.0), (-1.0, -0.75), (1.0, 0.75), 64)
    assert abs(raw - 1.2028) > 5e-3
    with pytest.raises(ConfigError) as info:
        added_mass_coefficient(1.0, (0.0, 0.0), (-1.0, -0.75), (1.0, 0.75))
    assert info.value.parameter == "radius"


def test_smooth_acceleration_law_integrates_consistently():
    from sphvortex.cases.sph_bodies import smooth_acceleration

    m = smooth_acceleration(1.5, 0.25)
    t = np.linspace(0.0, 0.6, 6001)
    a = np.array([m.acceleration(s)[0] for s in t])
    v = np.array([m.velocity(s)[0] for s in t])
    x = np.array([m.displacement(s)[0] for s in t])
    # V and X are the integrals of a (trapezoid error ~ dt^2 a'' ~ 1e-7 here)
    vi = np.concatenate([[0.0], np.cumsum(0.5 * (a[1:] + a[:-1]) * np.diff(t))])
    xi = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])
    np.testing.assert_allclose(v, vi, atol=1e-7)
    np.testing.assert_allclose(x, xi, atol=1e-7)
    assert a[0] == 0.0 and m.acceleration(0.3)[0] == 1.5


def test_moving_cylinder_force_is_the_confined_added_mass(tmp_path):
    # measured (docs/validation.md), body-fitted ghosts and packed fluid: impulse route
    # 0.942 / 0.992 / 0.990 of the potential value C_a = 1.2028 at R/dx = 4 / 8 / 16,
    # instantaneous force 0.925 / 0.990 / 1.017 (the start-up's sound waves ride on it);
    # lattice ghosts gave 0.966 / 1.005 / 0.999 and 0.947 / 1.001 / 1.022. R/dx = 8 here,
    # against the case's 3 % (the moving-body issue's bound)
    from sphvortex.cases.sph_bodies import MovingCylinder

    case = MovingCylinder()
    figs, _ = _figures(case, tmp_path, nr=8)
    assert figs["added_mass_ratio_impulse"].value == pytest.approx(1.0, abs=case.tol)
    assert figs["added_mass_ratio"].value == pytest.approx(1.0, abs=0.03)
    assert figs["added_mass_ratio_pressure"].value == pytest.approx(1.0, abs=0.03)
    # free-slip: the viscous part of (3-9) stays negligible
    assert abs(figs["added_mass_ratio"].value - figs["added_mass_ratio_pressure"].value) < 0.01
    assert all(f.passed for f in figs.values())


def test_cavity_picks_ghia_table_by_reynolds_number(tmp_path):
    # Re = 1000 compares with Ghia's Re = 1000 tables (validation: nx = 60, t = 40 gives
    # 3.3 % / 4.4 %, docs/validation.md); a Re without a table reports NaN, never Re = 100's
    case = Cavity()
    figs, run = _figures(case, tmp_path / "a", nx=12, re=1000.0, tf=0.05, output_dt=0.05)
    f = figs["u_centreline_error"]
    assert "Re = 1000" in f.source and math.isfinite(f.value)
    # the Re = 1000 table (its largest interior |u| is 0.65928 U, 0.84123 U at Re = 100)
    _, snap = case_snapshots(run)[-1]
    (_, ug, us), _ = case.profiles(snap, 12, 1000)
    assert np.max(np.abs(ug)) == pytest.approx(0.65928)
    assert f.value == pytest.approx(float(np.max(np.abs(us - ug))), rel=1e-12)
    other, _ = _figures(case, tmp_path / "b", nx=12, re=400.0, tf=0.05, output_dt=0.05)
    assert all(math.isnan(g.value) for g in other.values())


def test_moving_cylinder_restart_is_bit_identical(tmp_path):
    # a moving body's ghosts are a function of t alone: a restart mid-ramp reproduces the
    # uninterrupted run byte for byte (and continues to tf without repeating --max-steps)
    from sphvortex.cli import main

    base = ["run", "moving-cylinder", "-q", "--nr", "4", "--tf", "0.1", "--checkpoint-every", "10"]
    assert main([*base, "-d", str(tmp_path / "a")]) == 0
    assert main([*base, "-d", str(tmp_path / "b"), "--max-steps", "20"]) == 0
    assert (
        main(["run", "moving-cylinder", "-q", "-d", str(tmp_path / "b"), "--restart", "latest"])
        == 0
    )
    a = (tmp_path / "a" / "diagnostics.csv").read_bytes()
    b = (tmp_path / "b" / "diagnostics.csv").read_bytes()
    assert a == b and a.count(b"\n") > 30
