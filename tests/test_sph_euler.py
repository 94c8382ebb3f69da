"""SPH models (2-22), (2-26), (3-5): invariants, the link to (2-9), densities, walls."""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest

import sphvortex as sv
from sphvortex.core.kernels import get_kernel
from sphvortex.meanfield.sph_euler import SPHEuler, dam_break_particles
from sphvortex.meanfield.vlasov import Potential, Vlasov

_G1 = get_kernel("gaussian", 1)
_SIGMA1 = _G1.sigma
_E9 = math.exp(-9.0)


@numba.njit(cache=True)
def gaussian_kernel_potential(r2, a, s):
    # phi = delta_eps, the 1D renormalized Gaussian of width s (a scales it)
    q = math.sqrt(r2) / s
    if q >= 3.0:
        return 0.0, 0.0
    e = math.exp(-q * q)
    return a * _SIGMA1 / s * (e - _E9), -2.0 * a * _SIGMA1 * e / s**3


def blob(alpha=0.0, form="2-26", wall=None, n_side=14, eps=0.12, seed=1):
    """A jittered 2D lattice with a shear and a drift: nothing is symmetric."""
    g = np.linspace(-0.5, 0.5, n_side)
    xx, yy = np.meshgrid(g, g)
    x = np.c_[xx.ravel(), yy.ravel()]
    x = x + 0.01 * sv.rng.sample_seed(seed, 0).standard_normal(x.shape)
    if wall is not None:
        x[:, 0] = np.maximum(x[:, 0], wall + 1e-3)
    v = 0.3 * np.c_[np.sin(np.pi * x[:, 1]), 0.5 + 0.0 * x[:, 0]]
    return SPHEuler(x, v, 1.0 / len(x), eps=eps, alpha=alpha, form=form, wall=wall)


def advance(model, dt, tf):
    """Largest relative energy error, momentum change."""
    e0 = model.energy()["energy"].copy()
    p0 = model.momentum().copy()
    de = 0.0
    for k in range(round(tf / dt)):
        model.step(k * dt, dt, k)
        de = max(de, float(np.max(np.abs(model.energy()["energy"] / e0 - 1.0))))
    return de, float(np.max(np.abs(model.momentum() - p0)))


@pytest.mark.parametrize(("alpha", "form"), [(0.0, "2-26"), (1.0, "3-5"), (0.5, "3-5")])
def test_hamiltonian_forms_conserve_energy_and_momentum(alpha, form):
    # (2-22) and (3-5) are Hamiltonian: Verlet's energy error is O(dt^2); the pair forces
    # are antisymmetric, so momentum is exact to round-off
    errs = []
    for dt in (0.02, 0.01):
        de, dp = advance(blob(alpha, form), dt, 0.4)
        errs.append(de)
        assert dp < 1e-14
    assert errs[0] < 1e-3
    assert 3.5 < errs[0] / errs[1] < 4.5


def test_paper_form_2_26_conserves_neither_energy_nor_momentum():
    # the force -rho_i^alpha d(rho_i)/dx_i has a curl: the energy (3-4) drifts by the same
    # amount whatever dt (a property of the model, not of the integrator), and the pair
    # forces are not antisymmetric, so momentum changes
    runs = [advance(blob(1.0, "2-26"), dt, 0.4) for dt in (0.02, 0.01)]
    (de1, dp1), (de2, dp2) = runs
    assert de2 > 1e-2
    assert abs(de1 / de2 - 1.0) < 0.05
    assert dp2 > 1e-4 and abs(dp1 / dp2 - 1.0) < 0.05


def test_alpha_zero_forms_coincide_bit_for_bit():
    a, b = blob(0.0, "2-26"), blob(0.0, "3-5")
    for k in range(5):
        a.step(0.01 * k, 0.01, k)
        b.step(0.01 * k, 0.01, k)
    assert np.array_equal(a.state["x"], b.state["x"])


def test_wall_keeps_energy_and_reflects():
    # images keep the system Hamiltonian and the specular reflection leaves H unchanged
    errs = []
    for dt in (0.02, 0.01):
        m = blob(0.0, wall=-0.45)
        m.state["v"][:, 0] -= 1.0  # drive the blob into the wall
        de, _ = advance(m, dt, 0.4)
        assert np.all(m.state["x"][:, 0] >= -0.45)
        errs.append(de)
    assert errs[0] < 1e-3
    assert 3.0 < errs[0] / errs[1] < 5.0


def test_sph_is_vlasov_with_the_kernel_as_potential():
    # (2-22) is (2-9) with phi = delta_eps: same accelerations, same energy
    x, v, m = dam_break_particles(200, sampling="random", rng=sv.rng.sample_seed(4, 0))
    v = 0.1 * np.sin(7 * x)
    sph = SPHEuler(x, v, m, eps=0.05)
    pot = Potential("delta_eps", gaussian_kernel_potential)
    vl = Vlasov(x, v, weights=m, potential=pot, amplitude=1.0, scale=0.05)
    _, acc = sph.sums(sph.state["x"])
    acc_v, _ = vl.forces(vl.state["x"])
    assert np.max(np.abs(acc - acc_v)) < 1e-10 * np.max(np.abs(acc))
    assert sph.energy()["energy"][0] == pytest.approx(float(vl.energy()[0]), rel=1e-12)


@pytest.mark.parametrize("kernel", ["gaussian", "wendland-c2", "cubic-spline", "quintic-spline"])
def test_smoothed_density_integrates_to_the_mass(kernel):
    # int sum_j m_j delta_eps(x - x_j) dx = sum_j m_j, images included (they hold the mass
    # that the wall folds back)
    x, v, m = dam_break_particles(300, h0=2.0, length=1.5)
    model = SPHEuler(x, v, m, eps=0.04, kernel=kernel, wall=-1.5)
    grid = np.linspace(-1.5, 0.5, 40001)
    mass = np.trapezoid(model.density_at(grid), grid)
    assert mass == pytest.approx(3.0, rel=1e-6)
    # away from the ends a lattice with eps/dx = 8 reproduces the depth: exactly for the
    # B-splines (partition of unity at integer eps/dx), to the quadrature error of the
    # kernel's kink at its support otherwise (2e-6 Gaussian, 8e-6 Wendland)
    inner = model.density_at(np.linspace(-1.2, -0.3, 50))
    assert np.max(np.abs(inner - 2.0)) < 2e-5


def test_density_excludes_self_unless_asked():
    x, v, m = dam_break_particles(100)
    a = SPHEuler(x, v, m, eps=0.05)
    b = SPHEuler(x, v, m, eps=0.05, self_density=True, alpha=1.0)
    ra, _ = a.sums(a.state["x"])
    rb, _ = b.sums(b.state["x"])
    w0 = get_kernel("gaussian", 1).w(np.array([0.0]), 0.05)[0]
    assert np.max(np.abs(rb - ra - m * w0)) < 1e-12
    # the energy of (2-22) is H whatever the self term
    c = SPHEuler(x, v, m, eps=0.05, self_density=True)
    assert c.energy()["energy"][0] == pytest.approx(float(a.energy()["energy"][0]), rel=1e-14)


def test_groups_evolve_independently_bit_for_bit():
    x1, v1, m1 = dam_break_particles(60)
    x2, v2, m2 = dam_break_particles(90, sampling="random", rng=sv.rng.sample_seed(0, 1))
    a = SPHEuler(x1, v1, m1, eps=0.1, wall=-1.0)
    b = SPHEuler(x2, v2, m2, eps=0.05, wall=-1.0)
    both = SPHEuler(np.concatenate([x1, x2]), np.concatenate([v1, v2]), np.concatenate([m1, m2]),
                    offsets=[0, 60, 150], eps=[0.1, 0.05], wall=-1.0)  # fmt: skip
    for k in range(10):
        for m in (a, b, both):
            m.step(0.01 * k, 0.01, k)
    assert np.array_equal(both.state["x"][:60], a.state["x"])
    assert np.array_equal(both.state["x"][60:], b.state["x"])


@pytest.mark.parametrize(("alpha", "form"), [(0.0, "2-26"), (1.0, "3-5")])
def test_thread_count_does_not_change_the_result(alpha, form, on_threads):
    x, v, m = dam_break_particles(700, sampling="random", rng=sv.rng.sample_seed(2, 0))

    def run(parallel):
        model = SPHEuler(x, v, m, eps=0.05, alpha=alpha, form=form, wall=-1.0)
        model.parallel = parallel
        for k in range(5):
            model.step(0.01 * k, 0.01, k)
        return model.state["x"].copy()

    out = [on_threads(n, lambda p=p: run(p)) for n, p in ((1, True), (2, True), (2, False))]
    assert np.array_equal(out[0], out[1]) and np.array_equal(out[0], out[2])


@pytest.mark.parametrize(
    ("kwargs", "parameter"),
    [({"eps": 0.0}, "eps"), ({"eps": [0.1, 0.2]}, "eps"), ({"alpha": -0.5}, "alpha"),
     ({"form": "3-6"}, "form"), ({"kernel": "box"}, "kernel"), ({"wall": -0.5}, "wall"),
     ({"mass": -1.0}, "mass"), ({"offsets": [0, 3, 3, 10]}, "offsets"), ({"nu": 1.0}, "nu")],
)  # fmt: skip
def test_bad_input_names_the_parameter(kwargs, parameter):
    x, v, m = dam_break_particles(10)
    args = {"mass": m, **kwargs}
    with pytest.raises(sv.ConfigError) as exc:
        SPHEuler(x, v, **args)
    assert exc.value.parameter == parameter


def test_dam_break_particles_sample_the_reservoir():
    x, v, m = dam_break_particles(400, h0=1.5, length=2.0, x0=0.5)
    assert m.sum() == pytest.approx(3.0, rel=1e-14)
    assert x.min() == pytest.approx(-1.5 + 2.0 / 800) and x.max() == pytest.approx(0.5 - 1 / 400)
    assert np.all(v == 0.0)
    with pytest.raises(sv.ConfigError) as exc:
        dam_break_particles(10, sampling="sobol")
    assert exc.value.parameter == "sampling"
