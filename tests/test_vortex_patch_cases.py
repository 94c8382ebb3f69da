"""The vortex-patch cases end to end: ``sv.run`` at small sizes, judged by their figures.

Each run goes through the whole machinery (configuration, model, run loop,
diagnostics, snapshots, summary), and the case's own figures of merit
(exact rates, shapes, invariants, the Lamb–Oseen band) must pass.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import sphvortex as sv
from sphvortex.cases.vortex_patches import DiskVortex, KirchhoffEllipse
from sphvortex.core.vortex_cores import cores
from sphvortex.simulation import summarize

NAMES = ("kirchhoff-ellipse", "rankine-patch", "disk-vortex", "lamb-oseen-random")


def _run(name, path, **params):
    """``sv.run`` without the machinery's plots (slow), then the case's summary.json."""
    run = sv.run(name, path, post=False, **params)
    summarize(sv.cases[name](), path)
    return run


def _figures(run_dir) -> dict:
    summary = json.loads((run_dir.path / "summary.json").read_text())
    assert summary["case"] == run_dir.case_name
    return {f["name"]: f for f in summary["figures"]}


def _assert_all_pass(figs: dict) -> None:
    failed = {k: (f["value"], f["reference"], f["tolerance"]) for k, f in figs.items()}
    failed = {k: v for k, v in failed.items() if not figs[k]["passed"]}
    assert not failed, failed


def test_cases_are_registered_with_ranges():
    for name in NAMES:
        case = sv.cases[name]
        assert case.description and case.runtime and case.time_unit
        assert case.methods[0] == "meanfield"
        params = {p.name: p for p in case.params}
        assert params["core"].choices == tuple(cores)
        assert "n" in params or name == "disk-vortex"


def test_kirchhoff_ellipse_rotates_at_kirchhoff_rate_over_one_period(tmp_path):
    # default tf is one period 2 pi (a+b)^2/(ab) of the default ellipse a = 1, b = 0.5
    run = _run("kirchhoff-ellipse", tmp_path / "k", n=300)
    d = run.diagnostics()
    omega = KirchhoffEllipse.rate(1.0, 0.5)
    assert omega == pytest.approx(0.222222, abs=5e-7)
    assert d["t"][-1] == pytest.approx(2.0 * math.pi / omega, rel=1e-12)
    figs = _figures(run)
    _assert_all_pass(figs)
    assert figs["rotation_rate"]["error"] < 0.01
    assert figs["aspect_ratio"]["error"] < 0.01


def test_kirchhoff_ellipse_with_the_inviscid_vortex_method(tmp_path):
    # the same patch through the vortex method (nu = 0: fast sum (3-19) + RK4, no Stokes step)
    run = _run("kirchhoff-ellipse", tmp_path / "kvm", n=300, method="vm")
    figs = _figures(run)
    _assert_all_pass(figs)
    assert figs["rotation_rate"]["error"] < 0.01
    assert figs["aspect_ratio"]["error"] < 0.02
    assert "hamiltonian_drift" not in figs


def test_inviscid_vortex_method_rejects_a_body_and_needs_h():
    from sphvortex.vortex.panels import Panels
    from sphvortex.vortex.scheme import VortexMethod

    with pytest.raises(sv.ConfigError) as exc:
        VortexMethod(nu=0.0, dt=0.1, h=0.1, panels=Panels.circle(0.5, 16))
    assert exc.value.parameter == "nu"
    with pytest.raises(sv.ConfigError) as exc:
        VortexMethod(nu=0.0, dt=0.1)
    assert exc.value.parameter == "h"


def test_kirchhoff_rate_for_another_ellipse_and_core(tmp_path):
    # a/b = 3, Love's stability limit, for half a period with the fourth-order core
    omega = KirchhoffEllipse.rate(0.9, 0.3)
    run = _run(
        "kirchhoff-ellipse",
        tmp_path / "k3",
        n=150,
        a=0.9,
        b=0.3,
        core="gaussian-4",
        tf=math.pi / omega,
    )
    figs = _figures(run)
    _assert_all_pass(figs)
    assert figs["rotation_rate"]["reference"] == pytest.approx(0.9 * 0.3 / 1.44, rel=1e-14)


def test_rankine_patch_is_steady(tmp_path):
    # 15 rings: the lattice error of the interior rate is about 1.4/15^2 = 0.6 %;
    # half a turn of the interior (the default run makes a whole one)
    run = _run("rankine-patch", tmp_path / "r", n=700, tf=2.0 * math.pi)
    figs = _figures(run)
    _assert_all_pass(figs)
    assert figs["interior_rotation_rate"]["reference"] == 0.5
    assert figs["radius_change_l2"]["value"] < 0.005
    (plot,) = sv.cases["rankine-patch"]().plot(run)
    assert plot.name == "particles.png" and plot.stat().st_size > 1000


@pytest.mark.parametrize(("r0", "eps"), [(0.5, 0.0), (0.8, 0.05)])
def test_disk_vortex_orbits_at_image_rate(tmp_path, r0, eps):
    tf = 2.0 * math.pi / DiskVortex.rate(r0, eps)
    run = _run("disk-vortex", tmp_path / "d", r0=r0, eps=eps, tf=tf)
    figs = _figures(run)
    _assert_all_pass(figs)
    d = 1.0 - r0**2
    q = 1.0 if eps == 0 else float(cores["gaussian-2"].q(np.array([d]), eps)[0])
    assert figs["orbit_rate"]["reference"] == pytest.approx(q / (2.0 * math.pi * d), rel=1e-14)
    # one full orbit: the impulse went round a circle of diameter 2 G r0
    assert figs["impulse_excursion"]["value"] == pytest.approx(2.0, abs=1e-3)


def test_disk_vortex_figures_catch_a_bad_integrator(tmp_path):
    # forward Euler spirals outwards: the invariant figures must fail
    run = _run("disk-vortex", tmp_path / "e", integrator="euler", tf=10.0)
    figs = _figures(run)
    assert not figs["angular_impulse_drift"]["passed"]
    assert not figs["hamiltonian_drift"]["passed"]


def test_lamb_oseen_random_is_within_the_band(tmp_path):
    run = _run("lamb-oseen-random", tmp_path / "l", n=400, tf=0.5, seed=1)
    figs = _figures(run)
    _assert_all_pass(figs)
    assert figs["angular_impulse_growth"]["reference"] == pytest.approx(4 * 0.01 * 0.5, rel=1e-14)
    # the band is 4 standard errors of N = 400 walkers
    assert figs["angular_impulse_growth"]["tolerance"] == pytest.approx(4 * 0.02 / 20, rel=1e-12)
    (plot,) = sv.cases["lamb-oseen-random"]().plot(run)
    assert plot.name == "vorticity_profile.png" and plot.stat().st_size > 1000


def test_random_walk_band_rejects_a_wrong_viscosity(tmp_path, monkeypatch):
    # 4 standard errors of N walkers are 4/sqrt(N) of 4 nu t Gamma (r^2 of a 2D walk is
    # 2 nu t chi^2_2: its standard deviation equals its mean). At N = 1600 the band is 10 %,
    # so a walker diffusing with 1.2 nu (+20 %, 8 standard errors) must fail it.
    kw = {"n": 1600, "tf": 0.1, "seed": 2, "diag_every": 100}
    good = _figures(_run("lamb-oseen-random", tmp_path / "good", **kw))
    assert good["angular_impulse_growth"]["passed"], good["angular_impulse_growth"]
    case = type(sv.cases["lamb-oseen-random"]())
    build = case.build

    def too_diffusive(self, cfg):
        model = build(self, cfg)
        model.nu *= 1.2
        return model

    monkeypatch.setattr(case, "build", too_diffusive)
    bad = _figures(_run("lamb-oseen-random", tmp_path / "bad", **kw))
    f = bad["angular_impulse_growth"]
    assert f["passed"] is False and f["value"] > f["reference"] + f["tolerance"], f


def test_lamb_oseen_restart_is_bitwise(tmp_path):
    full, half = tmp_path / "full", tmp_path / "half"
    kw = {"n": 120, "tf": 0.3, "seed": 4, "post": False}
    a = sv.run("lamb-oseen-random", full, **kw)
    steps = a.info["steps"]
    sv.run("lamb-oseen-random", half, max_steps=steps // 2, **kw)
    b = sv.run("lamb-oseen-random", half, restart="latest", max_steps=steps, post=False)
    assert b.info["steps"] == steps and b.info["restarts"][0]["from_step"] == steps // 2
    xa = a.read(a.snapshots()[-1])[1]["particles"]["x"]
    xb = b.read(b.snapshots()[-1])[1]["particles"]["x"]
    assert np.array_equal(xa, xb)
    da, db = a.diagnostics(), b.diagnostics()
    assert all(np.array_equal(da[k], db[k]) for k in da)


@pytest.mark.parametrize(
    ("name", "params", "parameter"),
    [
        ("kirchhoff-ellipse", {"b": 1.5}, "b"),
        ("kirchhoff-ellipse", {"b": 0.2}, "b"),
        ("kirchhoff-ellipse", {"core": "lorentzian"}, "core"),
        ("rankine-patch", {"n": 0}, "n"),
        ("rankine-patch", {"scheme": "sph"}, "scheme"),
        ("disk-vortex", {"r0": 1.0}, "r0"),
        ("disk-vortex", {"eps": -0.1}, "eps"),
        ("lamb-oseen-random", {"eps": 0.0}, "eps"),
        ("lamb-oseen-random", {"nu": 0.0}, "nu"),
        ("lamb-oseen-random", {"scheme": "point-vortex"}, "scheme"),
    ],
)
def test_bad_case_parameters_are_config_errors(tmp_path, name, params, parameter):
    with pytest.raises(sv.ConfigError) as exc:
        sv.run(name, tmp_path / "bad", **params)
    assert exc.value.parameter == parameter and "allowed" in str(exc.value)
