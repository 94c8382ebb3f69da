"""The N-particle Vlasov system (2-9): invariants, an exact solution, the weak moments (2-10)."""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest

import sphvortex as sv
from sphvortex.meanfield.vlasov import (
    Potential,
    Vlasov,
    curvature_bound,
    gaussian_initial,
    get_potential,
    pairing,
)


@numba.njit(cache=True)
def lorentzian(r2, a, s):
    q = 1.0 / (1.0 + r2 / (s * s))
    return a * q, -2.0 * a * q * q / (s * s)


LORENTZIAN = Potential("lorentzian", lorentzian, "A / (1 + |x|^2/s^2)")


def cloud(n=120, dim=2, seed=3, drift=0.4, **params):
    x, v = gaussian_initial(n, dim, 1.0, 0.5, [drift] + [0.0] * (dim - 1),
                            rng=sv.rng.sample_seed(seed, 0))  # fmt: skip
    return Vlasov(x, v, **params)


def advance(model, dt, steps):
    """Largest relative energy error and momentum change over ``steps`` steps."""
    e0 = model.energy().copy()
    p0 = model.momentum().copy()
    de = 0.0
    for k in range(steps):
        model.step(k * dt, dt, k)
        de = max(de, float(np.max(np.abs(model.energy() / e0 - 1.0))))
    return de, float(np.max(np.abs(model.momentum() - p0)))


@pytest.mark.parametrize(
    ("dim", "potential", "amplitude", "scale"),
    [(1, "gaussian", 1.0, 0.5), (2, "gaussian", 1.0, 0.5), (3, "plummer", -0.5, 0.5),
     (2, LORENTZIAN, 0.8, 0.7)],
)  # fmt: skip
def test_energy_error_is_second_order_and_momentum_exact(dim, potential, amplitude, scale):
    # velocity Verlet: the energy error is bounded and O(dt^2), halving dt quarters it
    errs = []
    for dt in (0.04, 0.02):
        m = cloud(dim=dim, potential=potential, amplitude=amplitude, scale=scale)
        de, dp = advance(m, dt, round(2.0 / dt))
        errs.append(de)
        assert dp < 1e-13
    assert errs[0] < 2e-3
    assert 3.2 < errs[0] / errs[1] < 4.8


def test_rk4_energy_error_is_fourth_order():
    errs = []
    for dt in (0.04, 0.02):
        m = cloud(integrator="rk4")
        errs.append(advance(m, dt, round(2.0 / dt))[0])
    assert 12.0 < errs[0] / errs[1] < 20.0


def test_harmonic_potential_matches_exact_solution():
    # phi = A|x|^2/(2 s^2): (1/N) sum_j grad phi(x_i - x_j) = k (x_i - xbar), so x_i - xbar
    # oscillates with omega^2 = k = A/s^2 and xbar moves uniformly; RK4 is fourth order
    a, s, tf = 2.0, 0.8, 3.0
    om = math.sqrt(a) / s
    errs = []
    for dt in (0.01, 0.005):
        m = cloud(n=60, dim=3, potential="harmonic", amplitude=a, scale=s, integrator="rk4")
        x0, v0 = m.state["x"].copy(), m.state["v"].copy()
        for k in range(round(tf / dt)):
            m.step(k * dt, dt, k)
        xb, vb = x0.mean(axis=0), v0.mean(axis=0)
        exact = (xb + vb * tf) + (x0 - xb) * math.cos(om * tf) + (v0 - vb) * math.sin(om * tf) / om
        errs.append(float(np.max(np.abs(m.state["x"] - exact))))
    assert errs[1] < 2e-9
    assert 12.0 < errs[0] / errs[1] < 20.0


def test_forces_are_minus_gradient_of_energy():
    # w_i dv_i/dt = -dH/dx_i; central differences of H agree to O(h^2)
    m = cloud(n=20, dim=2, potential=LORENTZIAN, amplitude=1.3, scale=0.6)
    x = m.state["x"]
    acc, _ = m.forces(x)
    h = 1e-5
    for i, c in ((0, 0), (7, 1), (19, 0)):
        hs = []
        for sgn in (1.0, -1.0):
            xp = x.copy()
            xp[i, c] += sgn * h
            m.state = {**m.state, "x": xp}
            hs.append(float(m.energy()[0]))
        m.state = {**m.state, "x": x}
        grad = (hs[0] - hs[1]) / (2 * h)
        assert abs(-grad / m.weights[i] - acc[i, c]) < 1e-7


def test_curvature_bound_of_registered_potentials():
    # the largest Hessian eigenvalue is |A|/s^2 (gaussian, harmonic) and |A|/s^3 (plummer)
    for name, a, s, exact in (("gaussian", 2.0, 0.5, 8.0), ("harmonic", -1.5, 2.0, 0.375),
                              ("plummer", -1.0, 0.5, 8.0)):  # fmt: skip
        assert curvature_bound(get_potential(name), a, s) == pytest.approx(exact, rel=1e-3)


def test_pairing_at_t0_converges_to_the_gaussian_moment():
    # <f0, exp(-|x|^2/2)> = (1 + sigma_x^2)^(-d/2) for f0 = N(0, sigma_x^2 I); quasi-random
    # samples converge faster than the random ones' N^-1/2
    exact = 2.0**-1.0
    errs = {}
    for sampling in ("random", "quasi"):
        errs[sampling] = []
        for n in (1000, 16000):
            x, v = gaussian_initial(n, 2, sampling=sampling, rng=sv.rng.sample_seed(0, 0))
            w = np.full(n, 1.0 / n)
            g = pairing(x, v, w, np.array([0, n]), ["gauss_x", "one"])
            assert g["one"][0] == pytest.approx(1.0, abs=1e-13)
            errs[sampling].append(abs(g["gauss_x"][0] - exact))
    assert errs["random"][1] < 5.0 / math.sqrt(16000)
    assert errs["quasi"][1] < 2e-4
    assert errs["quasi"][0] / errs["quasi"][1] > 8.0  # faster than 16^0.5 = 4


def test_groups_evolve_independently_bit_for_bit():
    a = cloud(n=40, seed=1)
    b = cloud(n=70, seed=2)
    both = Vlasov(np.concatenate([a.state["x"], b.state["x"]]),
                  np.concatenate([a.state["v"], b.state["v"]]), offsets=[0, 40, 110])  # fmt: skip
    for k in range(20):
        for m in (a, b, both):
            m.step(k * 0.05, 0.05, k)
    assert np.array_equal(both.state["x"][:40], a.state["x"])
    assert np.array_equal(both.state["x"][40:], b.state["x"])
    d = both.diagnostics(1.0)
    assert d["energy_1"] == pytest.approx(float(b.energy()[0]), rel=1e-14)


def test_thread_count_does_not_change_the_result(on_threads):
    def run(parallel):
        m = cloud(n=600, dim=3)
        m.parallel = parallel
        for k in range(4):
            m.step(k * 0.02, 0.02, k)
        return m.state["x"].copy()

    out = [on_threads(n, lambda p=p: run(p)) for n, p in ((1, True), (2, True), (2, False))]
    assert np.array_equal(out[0], out[1]) and np.array_equal(out[0], out[2])


@pytest.mark.parametrize(
    ("kwargs", "parameter"),
    [({"scale": 0.0}, "scale"), ({"potential": "coulomb"}, "potential"),
     ({"observables": ("nope",)}, "observables"), ({"offsets": [0, 5]}, "offsets"),
     ({"cutoff": -1.0}, "cutoff"), ({"weights": np.ones(3)}, "weights"),
     ({"amplitude": math.inf}, "amplitude"), ({"kappa": 1}, "kappa")],
)  # fmt: skip
def test_bad_input_names_the_parameter(kwargs, parameter):
    x, v = gaussian_initial(10, 2, rng=sv.rng.sample_seed(0, 0))
    with pytest.raises(sv.ConfigError) as exc:
        Vlasov(x, v, **kwargs)
    assert exc.value.parameter == parameter


def test_bad_dimension_is_rejected():
    with pytest.raises(sv.ConfigError) as exc:
        Vlasov(np.zeros((4, 4)), np.zeros((4, 4)))
    assert exc.value.parameter == "dim"
