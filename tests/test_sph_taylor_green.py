"""Taylor–Green vortex (Re = 100): decay against exp(-8 pi^2 t / Re) at CI size, case plumbing.

Measured at the CI size (hex lattice, nx = 32, t = 0.2, RK4 at CFL 1.5): decay
error 0.63% and L1 error 2.4% with ``delta-plus``. Without the viscous term
max |u| would be 17% too high at t = 0.2, with half of it 8%: the bands below
(1.5% and 4%) separate a correct scheme from a wrong viscous factor.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import sphvortex as sv
from sphvortex.cases.sph_cases import TaylorGreen
from sphvortex.cli import main
from sphvortex.config import resolve


def _run_model(nx=32, tf=0.2, **cli):
    case = TaylorGreen()
    cfg = resolve(case, {}, {"nx": nx, **cli})
    model = case.build(cfg)
    t, k = 0.0, 0
    while t < tf * (1 - 1e-12):
        dt = min(cfg["cfl"] * model.stable_dt(t), tf - t)
        model.step(t, dt, k)
        t, k = t + dt, k + 1
    return case, model, t


def test_delta_plus_decay_at_ci_size():
    case, model, t = _run_model()
    decay, l1 = case.errors(model.state["x"], model.state["u"], t, 100.0)
    assert decay < 0.015
    assert l1 < 0.04
    d = model.diagnostics(t)
    ke_exact = math.exp(-16 * math.pi**2 * t / 100) * 0.25  # KE(0) = rho U^2 L^2 / 4
    assert d["kinetic_energy"] == pytest.approx(ke_exact, rel=0.02)
    # Mach 0.1: the density spread (the pressure field, +-0.5% at t = 0) stays
    # about 1%; its mean rises by about 1% at this size as the lattice
    # reorganises (t = 0.1-0.3), which only raises the pressure level
    assert d["rho_max"] - d["rho_min"] < 0.012
    rho = model.state["rho"]
    assert 0.0 < rho.mean() - 1.0 < 0.015


def test_exact_solution_and_errors_of_the_exact_field():
    case = TaylorGreen()
    x = np.random.default_rng(0).random((500, 2))
    u, p = case.exact(x, 0.3, 100.0)
    f = math.exp(-8 * math.pi**2 * 0.3 / 100)
    np.testing.assert_allclose(
        u[:, 0], -f * np.cos(2 * np.pi * x[:, 0]) * np.sin(2 * np.pi * x[:, 1])
    )
    assert abs(p.mean()) < 0.02 * f * f
    x_max = np.array([[0.25, 0.0], [0.5, 0.3]])  # |u| = U e^{bt} at (1/4, 0)
    decay, l1 = case.errors(x_max, case.exact(x_max, 0.3, 100.0)[0], 0.3, 100.0)
    assert decay == pytest.approx(0.0, abs=1e-15) and l1 == 0.0
    decay, _ = case.errors(x_max, 1.01 * case.exact(x_max, 0.3, 100.0)[0], 0.3, 100.0)
    assert decay == pytest.approx(0.01, rel=1e-12)


def test_case_run_writes_figures(tmp_path):
    out = tmp_path / "tg"
    argv = ["run", "taylor-green", "-q", "-d", str(out), "--nx", "24", "--tf", "0.1"]
    assert main(argv) == 0
    summary = json.loads((out / "summary.json").read_text())
    figs = {f["name"]: f for f in summary["figures"]}
    assert set(figs) == {
        "decay_error",
        "l1_error",
        "kinetic_energy_ratio",
        "mass_drift",
        "momentum",
    }
    assert figs["mass_drift"]["value"] == 0.0 and figs["momentum"]["value"] < 1e-12
    # the figure is the case's own metric of the last snapshot
    run = sv.RunDir(out)
    attrs, groups = run.read(run.snapshots()[-1])
    decay, _ = TaylorGreen().errors(groups["fluid"]["x"], groups["fluid"]["u"], attrs["t"], 100.0)
    assert figs["decay_error"]["value"] == pytest.approx(decay, rel=1e-12)
    assert figs["decay_error"]["value"] < 0.02
    d = run.diagnostics()
    for col in ("kinetic_energy", "momentum_x", "momentum_y", "mass", "max_u", "rho_min"):
        assert col in d
    assert (out / "plots" / "taylor_green.png").is_file()


def test_bad_scheme_is_a_config_error(tmp_path):
    argv = ["run", "taylor-green", "-q", "-d", str(tmp_path / "x"), "--scheme", "wcsph-ish"]
    assert main(argv) == 2
    with pytest.raises(sv.ConfigError) as info:
        resolve(TaylorGreen(), {}, {"scheme": "nope"})
    assert info.value.parameter == "scheme"


@pytest.mark.slow
@pytest.mark.parametrize("scheme", ["delta-plus", "delta", "plain"])
@pytest.mark.parametrize("nx", [25, 50, 100])
def test_decay_error_at_t1_within_the_claimed_band(scheme, nx):
    case, model, t = _run_model(nx=nx, tf=1.0, scheme=scheme)
    decay, _ = case.errors(model.state["x"], model.state["u"], t, 100.0)
    assert decay <= case.band(scheme, nx)


def test_measured_band_at_ci_size_checks_the_decay(tmp_path):
    # nx = 16 to t = 1 has a measured band (mean + 3 sigma of the lattice-shifted repeats
    # --seed 1..5, data/taylor_green_bands.csv); a fresh shift (--seed 6) is another draw
    # of the same spread and must fall inside it
    out = tmp_path / "tg"
    assert main(["run", "taylor-green", "-q", "-d", str(out), "--nx", "16", "--seed", "6"]) == 0
    figs = {f["name"]: f for f in json.loads((out / "summary.json").read_text())["figures"]}
    decay = figs["decay_error"]
    assert decay["kind"] == "checked" and decay["passed"], decay
    assert "mean + 3 sigma of 30 perturbed repeats at nx = 16" in decay["source"]
    bands, _ = TaylorGreen.bands({"nx": 16, "scheme": "delta-plus"})
    assert decay["tolerance"] == bands["decay_band"] < 0.05
    # the band can fail: the unshifted hex lattice (--seed 0) puts particles on the
    # stagnation points, and at nx = 16 its decay error is 36 %, far outside it
    out0 = tmp_path / "tg0"
    assert main(["run", "taylor-green", "-q", "-d", str(out0), "--nx", "16"]) == 0
    fig0 = {f["name"]: f for f in json.loads((out0 / "summary.json").read_text())["figures"]}
    assert fig0["decay_error"]["passed"] is False and fig0["decay_error"]["value"] > 0.2
    # off the measured settings there is no band: unchecked, with the reason
    assert TaylorGreen.bands({"nx": 17, "scheme": "delta-plus"})[0] is None
    none, why = TaylorGreen.bands({"nx": 16, "scheme": "delta-plus", "re": 200.0})
    assert none is None and "re = 100.0" in why
