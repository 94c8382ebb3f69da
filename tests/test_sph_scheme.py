"""The WCSPH scheme: conservation, exactness of variants, δ-SPH gradient, determinism, input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphvortex.core.kernels import kernels
from sphvortex.core.neighbours import NeighbourList
from sphvortex.errors import ConfigError, SimulationError
from sphvortex.sph import Domain, Particles, box_lattice, schemes
from sphvortex.sph import equations as eq

BOX = Domain([0.0, 0.0], [1.0, 1.0], periodic=True)


def _fluid(n=12, seed=0, perturb=0.15):
    """Perturbed periodic lattice with random velocities and pressures."""
    lat = box_lattice([0.0, 0.0], [1.0, 1.0], 1.0 / n)
    rng = np.random.default_rng(seed)
    x = lat.x + rng.uniform(-perturb, perturb, lat.x.shape) / n
    u = 0.2 * rng.standard_normal(lat.x.shape)
    p = 0.5 * rng.standard_normal(len(x))
    return Particles(x, lat.volume, u=u, p=p)


def _model(scheme="plain", integrator="rk4", fluid=None, **params):
    kw = {"nu": 0.01, "c0": 10.0}
    kw.update(params)
    return schemes[scheme](fluid or _fluid(), BOX, integrator, **kw)


def _run(model, steps, dt=None):
    t = 0.0
    for k in range(steps):
        h = dt or 1.0 * model.stable_dt(t)
        model.step(t, h, k)
        t += h
    return model


def _energy_rate(model):
    """dE/dt of E = sum m (|u|^2/2 + e(rho)) from the right-hand side."""
    s = model.state
    r = model.rhs(0.0, s)
    p = model.eos.pressure(s["rho"])
    return float(
        np.sum(s["m"] * np.sum(s["u"] * r["u"], axis=1))
        + np.sum(s["m"] * p / s["rho"] ** 2 * r["rho"])
    )


def test_initial_density_and_mass_from_the_equation_of_state():
    fluid = _fluid()
    model = _model(fluid=fluid, p0=2.0)
    rho = model.eos.density(fluid.p)
    np.testing.assert_array_equal(model.state["rho"], rho)
    np.testing.assert_array_equal(model.state["m"], fluid.V * rho)


@pytest.mark.parametrize("scheme", sorted(schemes))
def test_mass_and_momentum_are_conserved(scheme):
    model = _model(scheme)
    m0 = model.state["m"].copy()
    mom0 = m0 @ model.state["u"]
    _run(model, 6)
    order = np.argsort(model.state["id"])  # particles may be reordered by cell
    np.testing.assert_array_equal(model.state["m"][order], m0)  # masses never change
    m, u = model.state["m"], model.state["u"]
    scale = float(np.sum(m * np.hypot(*u.T)))
    # symmetric pressure and viscous pair forces: momentum to round-off
    assert np.max(np.abs(m @ u - mom0)) <= 1e-14 * scale


@pytest.mark.parametrize("name", sorted(kernels))
def test_every_kernel_conserves_momentum_and_energy(name):
    model = _model(kernel=name, nu=0.0)
    s = model.state
    a = model.rhs(0.0, s)["u"]
    scale = float(np.sum(s["m"] * np.hypot(*a.T)))
    assert np.max(np.abs(s["m"] @ a)) <= 1e-13 * scale
    # (3-4): the inviscid scheme conserves kinetic + internal energy
    ke_rate = float(np.sum(s["m"] * np.abs(np.sum(s["u"] * a, axis=1))))
    assert abs(_energy_rate(model)) <= 1e-12 * ke_rate


def test_viscosity_only_dissipates():
    model = _model(nu=0.01)
    inviscid = _model(nu=0.0)
    # the Monaghan-Gingold term removes energy: -sum m m fac (u_ij . x_ij)^2 / r^2 < 0
    assert _energy_rate(model) < 0.0
    assert abs(_energy_rate(inviscid)) < 1e-6 * abs(_energy_rate(model))


def test_energy_drift_converges_at_fourth_order_with_rk4():
    drifts = []
    for dt in (4e-3, 2e-3):
        model = _model(nu=0.0)
        e0 = model.diagnostics(0.0)["energy"]
        _run(model, round(0.04 / dt), dt)
        drifts.append(abs(model.diagnostics(0.04)["energy"] - e0))
    assert math.log2(drifts[0] / drifts[1]) > 3.5


def test_plain_is_delta_with_delta_zero():
    fluid = _fluid()
    ref = _model("plain", fluid=fluid)
    plain = ref.rhs(0.0, ref.state)
    zero = _model("delta", fluid=fluid, delta=0.0)
    r0 = zero.rhs(0.0, zero.state)
    for k in ("x", "u", "rho"):
        np.testing.assert_array_equal(r0[k], plain[k])
    d = _model("delta", fluid=fluid, delta=0.1)
    r1 = d.rhs(0.0, d.state)
    np.testing.assert_array_equal(r1["u"], plain["u"])  # the δ term acts on density only
    diff = r1["rho"] - plain["rho"]
    assert np.max(np.abs(diff)) > 1e-3 * np.max(np.abs(plain["rho"]))
    # psi_ij = psi_ji: the diffusion conserves sum V_i rho_i
    vol = d.state["m"] / d.state["rho"]
    assert abs(np.sum(vol * diff)) <= 1e-12 * np.sum(vol * np.abs(diff))


def _open_lattice_gradient(renorm_min):
    lat = box_lattice([0.0, 0.0], [1.0, 1.0], 1.0 / 14)
    x = lat.x + np.random.default_rng(3).uniform(-0.1, 0.1, lat.x.shape) / 14
    grad_exact = np.array([0.3, -0.2])
    rho = 1.0 + x @ grad_exact
    vol = np.full(len(x), lat.volume)
    from sphvortex.core.kernels import get_kernel

    k = get_kernel("gaussian", 2)
    h = 1.33 / 14
    nl = NeighbourList(x, k.radius(h))
    grad = np.zeros_like(x)
    ok = np.zeros(len(x), dtype=bool)
    facs = np.empty(nl.nnz)
    args = (0, k.sigma, h, k.radius(h) ** 2, x, rho, x, rho, vol, nl.offsets, nl.indices)
    eq.density_gradient(
        *args, np.zeros(2), renorm_min, grad, ok, facs, 1.0, 0.0, 1, np.empty((0, 2))
    )
    return x, grad, ok, grad_exact


def test_renormalized_density_gradient_is_exact_for_linear_fields():
    _x, grad, ok, exact = _open_lattice_gradient(0.2)
    # L_i makes the gradient first-order consistent, even with truncated support
    assert ok.mean() > 0.9
    np.testing.assert_allclose(grad[ok], np.broadcast_to(exact, grad[ok].shape), atol=1e-12)


def test_renormalization_falls_back_where_ill_conditioned():
    x, grad, ok, exact = _open_lattice_gradient(0.9)
    edge = np.min(np.column_stack([x, 1 - x]), axis=1) < 0.1
    assert not ok[edge].any() and ok[~edge].mean() > 0.5
    # there the plain SPH gradient is used: biased by the missing half support
    err = np.hypot(*(grad[edge] - exact).T)
    assert np.all(np.isfinite(grad)) and err.max() > 0.05 * np.hypot(*exact)


def test_results_do_not_depend_on_thread_count_or_skin(on_threads):
    runs = ((1, 0.25), (2, 0.25), (2, 0.0), (2, 0.4))
    out = [
        on_threads(n, lambda s=skin: _run(_model("delta-plus", skin=s), 3, dt=3e-3).state)
        for n, skin in runs
    ]
    for other in out[1:]:
        for key in ("x", "u", "rho"):
            np.testing.assert_array_equal(out[0][key], other[key], err_msg=key)


@pytest.mark.parametrize("scheme", sorted(schemes))
def test_pair_cache_off_gives_the_same_bits(scheme):
    cached = _run(_model(scheme, pair_cache_max=10**9), 3, dt=3e-3).state
    lean = _run(_model(scheme, pair_cache_max=0), 3, dt=3e-3).state
    for key in ("x", "u", "rho"):
        np.testing.assert_array_equal(cached[key], lean[key], err_msg=key)


@pytest.mark.parametrize("integrator", ["rk4", "verlet"])
def test_restart_continues_bit_for_bit(integrator):
    ref = _run(_model("delta-plus", integrator, reorder_every=3), 4, dt=3e-3)
    first = _run(_model("delta-plus", integrator, reorder_every=3), 2, dt=3e-3)
    saved = first.checkpoint_state()
    again = _model("delta-plus", integrator, fluid=_fluid(seed=5), reorder_every=3)
    again.restore_state(saved)
    for k in (2, 3):
        again.step(k * 3e-3, 3e-3, k)
    for key in ("x", "u", "rho", "id"):
        np.testing.assert_array_equal(again.state[key], ref.state[key], err_msg=key)
    assert again.ids.next_id == len(ref.state["id"])


def test_reorder_is_a_permutation_by_cell():
    model = _model()
    perm = np.random.default_rng(2).permutation(model.n_particles)
    model.state = {k: v[perm] for k, v in model.state.items()}
    before = {k: v[np.argsort(model.state["id"])] for k, v in model.state.items()}
    model.reorder()
    after = {k: v[np.argsort(model.state["id"])] for k, v in model.state.items()}
    for k in before:
        if k != "okey":  # the order key becomes the cell
            np.testing.assert_array_equal(before[k], after[k])
    n = int(1.0 / model.rc)  # cells per side of the unit box, at least rc wide
    cell = np.minimum((model.state["x"] * n).astype(int), n - 1)
    key = cell[:, 0] * n + cell[:, 1]
    assert n >= 2 and np.all(np.diff(key) >= 0)
    np.testing.assert_array_equal(model.state["okey"], key)
    # ties go by id, not by the previous order, so that any rank can sort its rows alike
    same_cell = np.diff(key) == 0
    assert same_cell.sum() > 100 and np.all(np.diff(model.state["id"])[same_cell] > 0)


def test_stable_dt_takes_the_smallest_constraint():
    model = _model(nu=0.5, c0=10.0)
    h = model.h
    a = model.rhs(0.0, model.state)["u"]
    amax = np.sqrt(np.max(np.sum(a * a, axis=1)))
    expect = min(h / 10.0, 0.125 * h * h / 0.5, 0.25 * math.sqrt(h / amax))
    assert model.stable_dt(0.0) == pytest.approx(expect, rel=1e-14)
    assert expect == pytest.approx(0.125 * h * h / 0.5)  # viscous-limited here


def test_density_check_stops_the_run():
    model = _model()
    assert model.check_finite() is None
    rho = model.state["rho"].copy()
    rho[7] = 1.5
    model.state["rho"] = rho
    with pytest.raises(SimulationError, match="particle id 7"):
        model.check_finite()
    rho[7] = np.nan
    assert model.check_finite() == "rho"


@pytest.mark.parametrize(
    ("scheme", "params", "parameter"),
    [
        ("plain", {"viscosity": 0.1}, "viscosity"),
        ("plain", {"delta": 0.1}, "delta"),
        ("delta", {"delta": -0.1}, "delta"),
        ("delta-plus", {"shift_n": 0}, "shift_n"),
        ("plain", {"kernel": "box"}, "kernel"),
        ("plain", {"c0": None}, "c0"),
        ("plain", {"gravity": [0.0, -9.8, 0.0]}, "gravity"),
        ("plain", {"nu": -1.0}, "nu"),
    ],
)
def test_bad_parameters_are_rejected_by_name(scheme, params, parameter):
    with pytest.raises(ConfigError) as info:
        _model(scheme, **params)
    assert info.value.parameter == parameter
    assert "allowed" in str(info.value) or parameter in ("c0", "gravity")


def test_schemes_list_their_terms():
    assert schemes["plain"].terms[:3] == (
        "continuity (3-3)",
        "pressure gradient (3-5)",
        "viscosity, Monaghan–Gingold pi_ij (3-6)",
    )
    assert set(schemes["delta"].terms) - set(schemes["plain"].terms) == {
        "density diffusion (delta-SPH)"
    }
    assert schemes["delta-plus"].terms[-1] == "particle shifting (delta+-SPH)"


def test_two_dimensional_loops_equal_the_generic_ones():
    model = _model("delta-plus")
    s = model.state
    model.rhs(0.0, s)  # builds the list
    x, u, rho, m = s["x"], s["u"], s["rho"], s["m"]
    offsets, indices = model._nl.get(x)
    n = len(x)
    pr = model.eos.pressure(rho) / rho**2
    common = (0, model.kernel.sigma, model.h, model.rc**2)
    outs = []
    for grad_loop, rate_loop in (
        (eq.density_gradient, eq.continuity_momentum),
        (eq.density_gradient_2d_specialised, eq.continuity_momentum_2d_specialised),
    ):
        g, ok, facs, sh = (
            np.zeros((n, 2)),
            np.zeros(n, bool),
            np.empty(len(indices)),
            np.empty((n, 2)),
        )
        grad_loop(*common, x, rho, x, rho, m / rho, offsets, indices, BOX.period, 0.2, g, ok, facs,
                  model._w_dx, 0.2, 4, sh)  # fmt: skip
        drho, du, dd = np.empty(n), np.empty((n, 2)), np.empty(n)
        rate_loop(*common, x, u, rho, pr, g, x, u, u, rho, m, pr, g, offsets, indices, facs,
                  BOX.period, 0.08, 0.01, np.array([0.0, -1.0]), drho, du, dd)  # fmt: skip
        outs.append((g, facs, sh, drho, du, dd))
    for a, b in zip(*outs, strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-14, atol=1e-14 * np.max(np.abs(a)))


def test_shepard_sum_and_neighbour_count_on_a_square_lattice():
    # method notes: eps/dx = 1.33 gives 45 neighbours inside 3 eps and a Shepard sum 1.000006
    from sphvortex.core.kernels import get_kernel

    lat = box_lattice([0.0, 0.0], [1.0, 1.0], 1.0 / 20)
    k = get_kernel("gaussian", 2)
    h = 1.33 / 20
    nl = NeighbourList(lat.x, k.radius(h), box=([0, 0], [1, 1]), periodic=True, include_self=False)
    assert np.all(nl.counts == 44)  # 45 with the particle itself
    out = np.empty(len(lat))
    vol = np.full(len(lat), lat.volume)
    nl = NeighbourList(lat.x, k.radius(h), box=([0, 0], [1, 1]), periodic=True)
    eq.shepard(0, k.sigma, h, k.radius(h) ** 2, lat.x, lat.x, vol, nl.offsets, nl.indices,
               BOX.period, out)  # fmt: skip
    np.testing.assert_allclose(out, 1.000006, atol=1e-6)


def test_diagnostics_do_not_depend_on_the_particle_order():
    # the sums are exactly rounded: what lets a decomposed run report the serial figures
    model = _model()
    model.step(0.0, 0.5 * model.stable_dt(0.0), 1)
    before = model.diagnostics(0.0)
    perm = np.random.default_rng(3).permutation(model.n_particles)
    model.state = {k: v[perm] for k, v in model.state.items()}
    model._cache = None
    after = model.diagnostics(0.0)
    for k in ("mass", "volume", "momentum_x", "momentum_y", "kinetic_energy", "energy"):
        assert after[k] == before[k], k
    assert before["kinetic_energy"] > 0.0 and before["mass"] > 0.0
