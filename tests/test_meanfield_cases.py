"""The exact dam break, and the mean-field cases end to end through ``sv.run``."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

import sphvortex as sv
from sphvortex.cases.meanfield_cases import (
    MeanFieldConvergence,
    convergence_members,
    fit_rate,
)
from sphvortex.meanfield.exact import dam_break, front_positions, ritter, valid_until

# ---------------------------------------------------------------- exact solution


@pytest.mark.parametrize(("g", "h0"), [(1.0, 1.0), (9.81, 0.3)])
def test_ritter_conserves_mass_and_fronts_move_at_the_characteristic_speeds(g, h0):
    c0 = math.sqrt(g * h0)
    for t in (0.1, 0.7):
        x = np.linspace(-2.0 * c0 * t - 1.0, 3.0 * c0 * t, 400_001)
        h, u = ritter(x, t, h0=h0, g=g)
        # what the fan gained, the reservoir lost: int h dx = h0 |x_0| over (x_0, inf)
        assert np.trapezoid(h, x) == pytest.approx(-h0 * x[0], abs=1e-9)
        dx = x[1] - x[0]
        wet = x[h > 0.0]
        assert abs(wet.max() - 2.0 * c0 * t) <= dx  # wet front at 2 sqrt(g h0) t
        moving = x[np.abs(u) > 0.0]
        assert abs(moving.min() + c0 * t) <= dx  # head at -sqrt(g h0) t
        assert np.max(np.abs(u[x < -c0 * t])) == 0.0 and np.max(h) == pytest.approx(h0)


def test_ritter_riemann_invariant_and_equations():
    # u + 2 sqrt(g h) = 2 sqrt(g h0) across the fan, and h_t + (h u)_x = 0,
    # u_t + u u_x + g h_x = 0 hold to the O(d^2) error of central differences
    g, h0, t = 2.0, 0.8, 0.5
    c0 = math.sqrt(g * h0)
    x = np.linspace(-0.9 * c0 * t, 1.9 * c0 * t, 201)
    h, u = ritter(x, t, h0=h0, g=g)
    assert np.max(np.abs(u + 2.0 * np.sqrt(g * h) - 2.0 * c0)) < 1e-14
    d = 1e-4
    (hp, up), (hm, um) = ritter(x, t + d, h0=h0, g=g), ritter(x, t - d, h0=h0, g=g)
    (hr, ur), (hl, ul) = ritter(x + d, t, h0=h0, g=g), ritter(x - d, t, h0=h0, g=g)
    mass = (hp - hm) / (2 * d) + (hr * ur - hl * ul) / (2 * d)
    mom = (up - um) / (2 * d) + u * (ur - ul) / (2 * d) + g * (hr - hl) / (2 * d)
    assert np.max(np.abs(mass)) < 1e-6 and np.max(np.abs(mom)) < 1e-6


@pytest.mark.parametrize("alpha", [0.0, 0.5, 1.0, 2.0])
def test_general_pressure_law_dam_break(alpha):
    # p = rho^(alpha+2)/(alpha+2): mass conserved, front at 2 c0 t/(alpha+1), invariant
    # u + 2c/(alpha+1) constant, c = rho^((alpha+1)/2)
    h0, t = 1.3, 0.4
    c0 = h0 ** (0.5 * (alpha + 1))
    head, front = front_positions(t, h0, alpha)
    assert head == pytest.approx(-c0 * t) and front == pytest.approx(2 * c0 * t / (alpha + 1))
    x = np.linspace(head - 1.0, front + 0.5, 400_001)
    rho, u = dam_break(x, t, h0=h0, alpha=alpha)
    assert np.trapezoid(rho, x) == pytest.approx(-h0 * x[0], abs=1e-9)
    fan = (x > head) & (x < front)
    c = rho[fan] ** (0.5 * (alpha + 1))
    assert np.max(np.abs(u[fan] + 2 * c / (alpha + 1) - 2 * c0 / (alpha + 1))) < 1e-12
    assert abs(x[rho > 0].max() - front) <= x[1] - x[0]


def test_exact_solution_input_checks_and_validity():
    assert valid_until(2.0, h0=4.0) == pytest.approx(1.0)
    assert valid_until(2.0, h0=4.0, wall=False) == pytest.approx(0.5)
    rho, u = dam_break(np.array([-0.1, 0.1]), 0.0)
    assert list(rho) == [1.0, 0.0] and list(u) == [0.0, 0.0]
    for kwargs, parameter in (({"h0": 0.0}, "h0"), ({"alpha": -1.0}, "alpha"), ({"t": -1.0}, "t")):
        args = {"t": 0.5, **kwargs}
        with pytest.raises(sv.ConfigError) as exc:
            dam_break(np.zeros(3), **args)
        assert exc.value.parameter == parameter
    with pytest.raises(sv.ConfigError) as exc:
        ritter(np.zeros(3), 0.5, g=0.0)
    assert exc.value.parameter == "g"


def test_fit_rate():
    n = np.array([10.0, 20.0, 40.0, 80.0])
    assert fit_rate(n, 3.0 * n**-0.5) == pytest.approx(-0.5, abs=1e-12)
    assert math.isnan(fit_rate(n, [1.0, 0.0, np.nan, -1.0]))


# ------------------------------------------------------- meanfield-convergence


def test_members_follow_the_stated_scaling():
    cfg = sv.resolve(MeanFieldConvergence())
    mem = convergence_members(cfg)
    rnd = [m for m in mem if m.kind == "random"]
    assert len(rnd) == 64 * 4 and sorted({m.n for m in rnd}) == [64, 128, 256, 512]
    eps = [m for m in mem if m.kind == "eps"]
    # N = 25 (0.2/eps)^2, so N eps = 5 (0.2/eps) grows as eps -> 0
    assert [(m.eps, m.n) for m in eps] == [(0.2, 25), (0.1, 100), (0.05, 400), (0.025, 1600)]
    assert [m.n for m in mem if m.kind == "reference"] == [2048]


def figures(run):
    summary = json.loads((run.path / "summary.json").read_text())
    return {f["name"]: f for f in summary["figures"]}


def test_n_study_rates(tmp_path):
    # full N-study (64 seeds x 4 levels) with two eps levels only, so the shared time step
    # is that of eps = 0.1; the random rate is Theorem 1's N^-1/2, the lattice rate N^-2
    run = sv.run("meanfield-convergence", tmp_path / "n", eps_levels=2)
    fig = figures(run)
    # errors against the code's own reference lattice: self-checks, inside their bands
    assert fig["rate_random"]["kind"] == "self-check" and fig["rate_random"]["passed"] is None
    assert fig["rate_random"]["within"], fig["rate_random"]
    assert abs(fig["rate_random"]["value"] - 0.5) <= 0.1
    assert fig["rate_lattice"]["within"] and abs(fig["rate_lattice"]["value"] - 2.0) <= 0.3
    assert fig["energy_drift"]["passed"] and fig["rate_eps"]["passed"], fig
    conv = json.loads((run.path / "convergence.json").read_text())
    assert conv["n_study"]["random"]["members_per_N"] == 64
    assert conv["n_study"]["random"]["N"] == [64, 128, 256, 512]
    assert (run.path / "plots" / "convergence.png").stat().st_size > 10_000


def test_eps_study_rate(tmp_path):
    # the default eps-study (4 levels, N ~ eps^-2) with a small N-study (too small for its
    # random rate): the depth converges to Ritter's at a rate in [0.7, 1.1]
    run = sv.run(
        "meanfield-convergence", tmp_path / "e", seeds=12, n_levels=3, lattice_levels=3,
        n_ref=512,
    )  # fmt: skip
    fig = figures(run)
    assert 0.7 <= fig["rate_eps"]["value"] <= 1.1 and fig["rate_eps"]["passed"]
    assert fig["energy_drift"]["passed"] and fig["rate_lattice"]["within"]
    conv = json.loads((run.path / "convergence.json").read_text())
    l1 = conv["eps_study"]["l1_depth"]
    assert conv["eps_study"]["N"] == [25, 100, 400, 1600]
    assert all(a > b for a, b in itertools.pairwise(l1))  # monotone in eps
    assert l1[-1] < 0.6 * 0.025  # about 0.5 eps at the finest level


def test_convergence_restart_is_bit_for_bit(tmp_path):
    small = {"seeds": 2, "n_levels": 2, "lattice_levels": 2, "n_ref": 256, "eps_levels": 2}
    full = sv.run("meanfield-convergence", tmp_path / "a", max_steps=4, post=False, **small)
    sv.run("meanfield-convergence", tmp_path / "b", max_steps=2, post=False, **small)
    cont = sv.run("meanfield-convergence", tmp_path / "b", restart="latest", max_steps=4,
                  post=False)  # fmt: skip
    xa = full.read(full.snapshots()[-1])[1]["particles"]["x"]
    xb = cont.read(cont.snapshots()[-1])[1]["particles"]["x"]
    assert np.array_equal(xa, xb)
    da, db = full.diagnostics(), cont.diagnostics()
    assert np.array_equal(da["energy"], db["energy"])


@pytest.mark.parametrize(
    ("params", "parameter"),
    [({"tf": 1.5}, "tf"), ({"n_ref": 1000}, "n_ref"), ({"observables": "cos_x,x2"}, "observables"),
     ({"n_min": 8}, "n_min"), ({"eps": 0.0}, "eps"), ({"kernel": "box"}, "kernel")],
)  # fmt: skip
def test_convergence_bad_input_names_the_parameter(params, parameter):
    with pytest.raises(sv.ConfigError) as exc:
        sv.resolve(MeanFieldConvergence(), cli_values=params)
    assert exc.value.parameter == parameter


# ------------------------------------------------------------ vlasov, sph-euler-1d


def test_vlasov_case_conserves_energy_and_momentum(tmp_path):
    run = sv.run("vlasov", tmp_path / "v", n=300, tf=2.0, dim=3)
    fig = figures(run)
    assert set(fig) == {"energy_drift", "momentum_drift"}
    assert all(f["passed"] for f in fig.values()), fig
    assert fig["energy_drift"]["value"] > 0.0  # Verlet is not exact: the figure can fail


@pytest.mark.parametrize(
    "params",
    [{}, {"alpha": 1.0, "form": "3-5"}, {"alpha": 1.0}, {"sampling": "random"}],
)
def test_sph_euler_1d_matches_the_exact_dam_break(tmp_path, params):
    run = sv.run("sph-euler-1d", tmp_path / "s", n=400, eps=0.05, **params)
    fig = figures(run)
    hamiltonian = params.get("alpha", 0.0) == 0.0 or params.get("form") == "3-5"
    assert set(fig) == ({"l1_depth", "energy_drift"} if hamiltonian else {"l1_depth"})
    assert all(f["passed"] for f in fig.values()), fig
    lattice = params.get("sampling", "lattice") == "lattice"
    assert fig["l1_depth"]["value"] < (0.8 if lattice else 3.0) * 0.05
    assert (run.path / "plots" / "dam_break.png").is_file()


@pytest.mark.parametrize(
    ("case", "params", "parameter"),
    [("sph-euler-1d", {"tf": 1.2}, "tf"), ("sph-euler-1d", {"n": 10, "eps": 0.05}, "eps"),
     ("sph-euler-1d", {"form": "3-6"}, "form"), ("vlasov", {"amplitude": 0.0}, "amplitude"),
     ("vlasov", {"dim": 4}, "dim"), ("vlasov", {"potential": "coulomb"}, "potential")],
)  # fmt: skip
def test_case_bad_input_names_the_parameter(case, params, parameter):
    with pytest.raises(sv.ConfigError) as exc:
        sv.resolve(sv.cases[case](), cli_values=params)
    assert exc.value.parameter == parameter
