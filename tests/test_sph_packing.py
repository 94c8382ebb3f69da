"""Particle packing (Colagrossi et al. 2012) around bodies: volume spread, clearance, errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

import sphvortex as sv
from sphvortex.cases.sph_packing import PackingModel
from sphvortex.core.geometry import Circle, Polygon, Rectangle
from sphvortex.errors import ConfigError
from sphvortex.sph.lattice import fill
from sphvortex.sph.packing import Packer, body_layer, pack, volume_spread

BOX = Rectangle([-1.5, -1.5], [1.5, 1.5])
CYL = Circle([0.0, 0.0], 0.5)


@pytest.fixture(scope="module", params=["square", "hex"])
def packed_cylinder(request):
    lat = fill(BOX, 0.05, [CYL], kind=request.param)
    x, rep = pack(lat, BOX, [CYL])
    return lat, x, rep


def test_spread_around_a_cylinder_within_one_percent(packed_cylinder):
    _, _, rep = packed_cylinder
    assert rep.converged and rep.iterations < 500
    # measured: square 0.044% / 0.16%, hex 0.11% / 0.33% (std / max)
    assert rep.packed.std <= 0.01
    assert rep.packed.max <= 0.02
    assert rep.packed.n > 500
    assert abs(rep.packed.mean - 1.0) < 0.01


def test_packing_improves_on_the_lattice(packed_cylinder):
    _, _, rep = packed_cylinder
    # measured: lattice 1.3-1.8% std and 10-11% max deviation
    assert rep.lattice.std > 5.0 * rep.packed.std
    assert rep.lattice.max > 10.0 * rep.packed.max


def test_no_particle_ends_inside_the_body(packed_cylinder):
    lat, x, rep = packed_cylinder
    assert x.shape == lat.x.shape
    assert np.all(CYL.signed_distance(x) > 0.0)
    assert rep.min_clearance > 0.25
    assert np.all(BOX.contains(x))


def test_outer_band_is_held(packed_cylinder):
    lat, x, rep = packed_cylinder
    held = BOX.signed_distance(lat.x) > -3.0 * 1.33 * lat.spacing
    np.testing.assert_array_equal(x[held], lat.x[held])
    assert rep.n_moving == np.count_nonzero(~held)


def test_body_layer_rings_follow_the_circle():
    dx = 0.05
    xb = body_layer(CYL, dx, 4 * dx)
    r = np.hypot(xb[:, 0], xb[:, 1])
    depths = np.round((0.5 - r) / dx - 0.5)
    assert set(depths.tolist()) == {0.0, 1.0, 2.0, 3.0}
    # on chords of a contour discretised at dx/8: within the sagitta, ~1e-5
    np.testing.assert_allclose(0.5 - r, (depths + 0.5) * dx, atol=2e-5)
    ring = xb[depths == 0]
    ang = np.sort(np.arctan2(ring[:, 1], ring[:, 0]))
    gaps = np.diff(np.r_[ang, ang[0] + 2 * np.pi]) * (0.5 - 0.5 * dx)
    np.testing.assert_allclose(gaps, dx, rtol=0.05)


def test_polygon_body_packs_outside_it():
    tri = Polygon([[-0.5, -0.4], [0.6, -0.3], [0.0, 0.5]])
    lat = fill(BOX, 0.05, [tri])
    x, rep = pack(lat, BOX, [tri])
    assert rep.converged
    assert np.all(tri.signed_distance(x) > 0.0)
    assert rep.packed.std < rep.lattice.std / 5.0


def test_result_does_not_depend_on_the_thread_count(on_threads):
    lat = fill(BOX, 0.1, [CYL])
    (x1, r1), (x2, r2) = (on_threads(n, lambda: pack(lat, BOX, [CYL], max_iter=40)) for n in (1, 2))
    np.testing.assert_array_equal(x1, x2)
    assert r1.residual == r2.residual and r1.iterations == r2.iterations


def test_restored_packing_continues_bit_for_bit():
    lat = fill(BOX, 0.1, [CYL])

    def model():
        return PackingModel(Packer(lat.x, BOX, [CYL], lat.spacing, tol=1e-9), band=2.0)

    a = model()
    for k in range(10):
        a.step(0.0, 0.4, k)
    saved = a.checkpoint_state()
    for k in range(10, 20):
        a.step(0.0, 0.4, k)
    b = model()
    b.restore_state(saved)
    for k in range(10, 20):
        b.step(0.0, 0.4, k)
    np.testing.assert_array_equal(a.state["x"], b.state["x"])
    assert a.packer.residual == b.packer.residual


def test_spread_of_a_bare_lattice_without_bodies_is_nan():
    s = volume_spread(fill(BOX, 0.1).x, np.empty((0, 2)), [], 0.1)
    assert s.n == 0 and np.isnan(s.std)


@pytest.mark.parametrize(
    ("kwargs", "param"),
    [
        ({"dx": -1.0}, "dx"),
        ({"dx": 0.05, "cfl": 2.0}, "cfl"),
        ({"dx": 0.05, "damping": -1.0}, "damping"),
        ({"dx": 0.05, "tol": 0.0}, "tol"),
        ({"dx": 0.05, "min_clearance": 1.5}, "min_clearance"),
        ({"dx": 0.05, "max_iter": 0}, "max_iter"),
        ({"dx": 0.05, "kernel": "no-such"}, "kernel"),
        ({}, "dx"),
    ],
)
def test_bad_input_names_the_parameter(kwargs, param):
    x = fill(BOX, 0.05, [CYL]).x
    with pytest.raises(ConfigError, match=f"^{param}:"):
        pack(x, BOX, [CYL], **kwargs)


def test_particles_inside_the_body_are_refused():
    x = fill(BOX, 0.05).x  # the cylinder not cut out
    with pytest.raises(ConfigError, match=r"^x:.*in a body"):
        pack(x, BOX, [CYL], dx=0.05)


def test_case_run_passes_its_figures(tmp_path):
    run = sv.run("sph-packing", tmp_path / "r", nd=16)
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert summary["passed"], summary["figures"]
    figs = {f["name"]: f["value"] for f in summary["figures"]}
    assert figs["packed_volume_std"] <= 0.01
    assert figs["lattice_volume_std"] > 5 * figs["packed_volume_std"]
    assert run.info["completed"]


def test_case_rejects_a_box_too_small_for_the_body(tmp_path):
    with pytest.raises(ConfigError, match=r"^box:"):
        sv.run("sph-packing", tmp_path / "r", nd=10, box=0.8)
