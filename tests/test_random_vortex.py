"""Chorin's random vortex method: statistics of the walk, Lamb–Oseen, reproducibility.

Statistical checks use fixed seeds and bands of a few standard errors
(:math:`N^{-1/2}`); with the seeds fixed they are deterministic, and a
broken walk (wrong variance, missing factor 2, correlated draws) moves the
statistics by many standard errors.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphvortex import ConfigError
from sphvortex.meanfield.point_vortex import PointVortex
from sphvortex.meanfield.random_vortex import RandomVortex, reflect_into_disk


def _run(model, dt, nsteps, first=0):
    for k in range(first, first + nsteps):
        model.step(k * dt, dt, k)
    return model


def test_walk_has_variance_2_nu_t_per_component():
    n, nu, dt, nsteps = 4000, 0.3, 0.05, 4
    m = RandomVortex(nu=nu, eps=0.1, seed=11)
    m.set_particles(np.random.default_rng(0).uniform(-1.0, 1.0, (n, 2)), 0.0)
    dx = sum(m.increments(dt, k) for k in range(nsteps))
    var = 2.0 * nu * dt * nsteps
    # standard errors: mean sqrt(var/n), variance var*sqrt(2/n)
    assert np.all(np.abs(dx.mean(axis=0)) < 4.0 * math.sqrt(var / n))
    assert np.all(np.abs(dx.var(axis=0) / var - 1.0) < 4.0 * math.sqrt(2.0 / n))
    # the two components, and two steps, are uncorrelated
    assert abs(np.corrcoef(dx[:, 0], dx[:, 1])[0, 1]) < 4.0 / math.sqrt(n)
    a, b = m.increments(dt, 0), m.increments(dt, 1)
    assert abs(np.corrcoef(a[:, 0], b[:, 0])[0, 1]) < 4.0 / math.sqrt(n)


def test_step_is_convection_plus_increments():
    # zero circulation: no convection, the step adds exactly the increments
    n = 50
    x0 = np.random.default_rng(0).uniform(-1.0, 1.0, (n, 2))
    m = RandomVortex(nu=0.3, eps=0.1, seed=11)
    m.set_particles(x0, 0.0)
    inc = m.increments(0.05, 3)
    _run(m, 0.05, 1, first=3)
    assert np.array_equal(m.state["x"], x0 + inc)
    # nu = 0 is the deterministic point-vortex model
    m = RandomVortex(nu=0.0, eps=0.1, seed=11)
    m.set_particles(x0, 1.0 / n)
    pv = PointVortex(eps=0.1)
    pv.set_particles(x0, 1.0 / n)
    _run(m, 0.05, 2)
    _run(pv, 0.05, 2)
    assert np.array_equal(m.state["x"], pv.state["x"])


def test_lamb_oseen_profile_and_angular_impulse():
    r"""N vortices from the origin: the radii follow :math:`1 - e^{-r^2/4\nu t}` within 4 SE."""
    n, nu, tf = 500, 0.01, 1.0
    m = RandomVortex(nu=nu, eps=0.02, seed=5)
    m.set_particles(np.zeros((n, 2)), 1.0 / n)
    t, k = 0.0, 0
    while t < tf - 1e-12:
        dt = min(m.stable_dt(t), tf - t)
        m.step(t, dt, k)
        t, k = t + dt, k + 1
    assert 10 < k < 60
    r2 = np.sum(m.state["x"] ** 2, axis=1)
    d2 = 4.0 * nu * tf
    nb = 8
    edges = np.sqrt(-d2 * np.log1p(-np.arange(nb) / nb))
    counts = np.bincount(np.searchsorted(edges, np.sqrt(r2), side="right") - 1, minlength=nb)
    p = 1.0 / nb
    z = (counts / n - p) / math.sqrt(p * (1.0 - p) / n)
    assert np.max(np.abs(z)) < 4.0
    # mean vorticity of the central disk vs Lamb–Oseen's mean there, Gamma p / (pi r_1^2)
    area = math.pi * edges[1] ** 2
    omega_c = counts[0] / n / area
    assert abs(omega_c - p / area) < 4.0 * math.sqrt(p * (1 - p) / n) / area
    # E sum G_i |x_i|^2 = 4 nu t Gamma, standard error 4 nu t Gamma / sqrt(N)
    ai = float(np.sum(r2)) / n
    assert abs(ai - d2) < 4.0 * d2 / math.sqrt(n)
    assert m.diagnostics(t)["circulation"] == pytest.approx(1.0, rel=1e-14)


def test_walk_is_a_function_of_seed_step_and_id():
    # permuting the particles (with their ids) permutes the increments bitwise
    n = 200
    rng = np.random.default_rng(1)
    x = rng.uniform(-1.0, 1.0, (n, 2))
    ids = rng.permutation(10 * n)[:n]
    a = RandomVortex(nu=0.1, seed=3)
    a.set_particles(x, 0.0, ids)
    perm = rng.permutation(n)
    b = RandomVortex(nu=0.1, seed=3)
    b.set_particles(x[perm], 0.0, ids[perm])
    assert np.array_equal(a.increments(0.1, 7)[perm], b.increments(0.1, 7))
    # other steps and seeds draw other numbers
    assert not np.any(a.increments(0.1, 7) == a.increments(0.1, 8))
    c = RandomVortex(nu=0.1, seed=4)
    c.set_particles(x, 0.0, ids)
    assert not np.any(a.increments(0.1, 7) == c.increments(0.1, 7))


def test_particle_order_changes_only_rounding():
    n = 120
    rng = np.random.default_rng(2)
    x = rng.normal(0.0, 0.2, (n, 2))
    g = rng.uniform(0.5, 1.5, n) / n
    perm = rng.permutation(n)
    runs = []
    for order in (np.arange(n), perm):
        m = RandomVortex(nu=0.01, eps=0.05, seed=9)
        m.set_particles(x[order], g[order], np.arange(n)[order])
        _run(m, 0.05, 5)
        runs.append(m.state["x"][np.argsort(m.state["id"])])
    assert np.max(np.abs(runs[0] - runs[1])) < 1e-12


def test_thread_count_independence(on_threads):
    n = 600  # above SERIAL_PAIRS: the prange kernels run
    x = np.random.default_rng(4).normal(0.0, 0.3, (n, 2))

    def run():
        m = RandomVortex(nu=0.02, eps=0.05, seed=2)
        m.set_particles(x, 1.0 / n)
        return _run(m, 0.05, 2).state["x"]

    out = [on_threads(nt, run) for nt in (1, 2)]
    assert np.array_equal(out[0], out[1])


def test_restart_from_checkpoint_state_is_bitwise():
    n = 150
    x = np.random.default_rng(6).normal(0.0, 0.3, (n, 2))
    full = RandomVortex(nu=0.02, eps=0.05, seed=8)
    full.set_particles(x, 1.0 / n)
    _run(full, 0.05, 3)
    saved = full.checkpoint_state()
    _run(full, 0.05, 3, first=3)
    again = RandomVortex(nu=0.02, eps=0.05, seed=8)
    again.restore_state(saved)
    _run(again, 0.05, 3, first=3)
    assert np.array_equal(full.state["x"], again.state["x"])
    assert not np.array_equal(full.state["x"], saved["x"])


def test_reflection_into_disk():
    x = np.array([[0.5, 0.0], [0.0, 1.25], [-3.0, 4.0], [0.6, 0.8]])
    y = reflect_into_disk(x, 1.0)
    # r -> 2R - r, direction kept; r = 5 folds to 5 - 4 = 1 (mod 2R), kept on the wall
    np.testing.assert_allclose(np.hypot(y[:, 0], y[:, 1]), [0.5, 0.75, 1.0, 1.0], rtol=1e-15)
    np.testing.assert_allclose(y[1], [0.0, 0.75], rtol=1e-15)
    assert np.array_equal(y[0], x[0]) and np.array_equal(y[3], x[3])


def test_walk_in_disk_is_reflected_at_the_wall():
    n = 400
    r = np.random.default_rng(3).uniform(0.95, 0.99, n)
    x0 = np.column_stack((r, np.zeros(n)))
    # no circulation: the step is the walk plus the reflection, exactly
    m = RandomVortex(nu=0.05, seed=1, domain="disk", radius=1.0)
    m.set_particles(x0, 0.0)
    free = x0 + m.increments(0.05, 0)
    assert np.sum(np.hypot(free[:, 0], free[:, 1]) > 1.0) > n // 4
    _run(m, 0.05, 1)
    assert np.array_equal(m.state["x"], reflect_into_disk(free, 1.0))
    # with circulation the walkers stay inside and the circulation is kept
    m = RandomVortex(nu=0.05, eps=0.05, seed=1, domain="disk", radius=1.0)
    m.set_particles(x0 * 0.9, 1.0 / n)
    _run(m, 0.05, 5)
    assert np.max(np.sum(m.state["x"] ** 2, axis=1)) < 1.0
    assert m.diagnostics(0.0)["circulation"] == pytest.approx(1.0, rel=1e-14)


@pytest.mark.parametrize(
    ("params", "parameter"),
    [
        ({"nu": -1.0}, "nu"),
        ({"nu": math.inf}, "nu"),
        ({"seed": -1}, "seed"),
        ({"seed": 1.5}, "seed"),
    ],
)
def test_bad_parameters_are_config_errors(params, parameter):
    with pytest.raises(ConfigError) as exc:
        RandomVortex(**params)
    assert exc.value.parameter == parameter and "allowed" in str(exc.value)
