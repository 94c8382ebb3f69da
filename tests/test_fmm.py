"""Fast multipole Biot–Savart sum (3-19) against the direct sum and closed forms.

References:

- the direct :math:`O(N^2)` sum :func:`biot_savart_direct` (pair factor from
  :mod:`sphvortex.core.vortex_cores`), itself checked against the closed-form
  velocity of one Gaussian vortex;
- the FMM error bound of :mod:`sphvortex.vortex.fmm`,
  :math:`|\\delta u_i| \\le \\mathrm{tol}\\,\\frac{1}{2\\pi}\\sum_j|\\Gamma_j|/r_{ij}`,
  and the relative L2 error over >= 1000 random targets below ``tol``;
- the far field :math:`u \\approx \\Gamma_{tot}/(2\\pi r)\\,e_\\theta` and
  Stokes' theorem :math:`\\oint u\\cdot dl = \\sum_j \\Gamma_j`.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import pytest

from sphvortex.core.vortex_cores import core_factor, cores
from sphvortex.errors import ConfigError
from sphvortex.vortex import fmm, fmm_evaluate, fmm_tree
from sphvortex.vortex.direct import biot_savart_direct
from sphvortex.vortex.fmm import (
    BiotSavartFMM,
    biot_savart,
    expansion_order,
    near_field_radius,
)

TOLS = (1e-3, 1e-6, 1e-10)


# ---- particle sets ----------------------------------------------------------
def uniform(n, seed=1):
    """Unit square, circulations of both signs, sigma = 1.5 mean spacings."""
    rng = np.random.default_rng(seed)
    return rng.random((n, 2)), rng.standard_normal(n) / n, 1.5 / math.sqrt(n)


def clustered(n, seed=2):
    """Wake-like: two opposite-signed shear layers (Gaussian thickness 0.01) plus 6 clumps."""
    rng = np.random.default_rng(seed)
    n_layer = 3 * n // 8
    n_clump = n - 2 * n_layer

    def layer(y0):
        return np.column_stack(
            [rng.uniform(0.0, 4.0, n_layer), y0 + 0.01 * rng.standard_normal(n_layer)]
        )

    x_up, x_lo = layer(0.5), layer(-0.5)
    centres = np.column_stack([np.linspace(0.5, 3.5, 6), 0.3 * np.cos(np.arange(6) * 2.0)])
    which = rng.integers(0, 6, n_clump)
    x_cl = centres[which] + 0.03 * rng.standard_normal((n_clump, 2))
    gamma = np.concatenate(
        [np.full(n_layer, 1.0), np.full(n_layer, -1.0), np.where(which % 2, 1.0, -1.0)]
    )
    return np.concatenate([x_up, x_lo, x_cl]), gamma / n, 0.005


def bound_scale(xt, xs, gamma):
    r"""(1/2pi) sum_j |Gamma_j| / r_ij, the scale of the FMM error bound."""
    out = np.empty(len(xt))
    for a in range(0, len(xt), 200):
        d = np.hypot(*(xt[a : a + 200, None, :] - xs[None, :, :]).transpose(2, 0, 1))
        with np.errstate(divide="ignore"):
            w = np.where(d > 0.0, np.abs(gamma) / d, 0.0)
        out[a : a + 200] = w.sum(axis=1) / (2.0 * math.pi)
    return out


@pytest.fixture(scope="module", params=["uniform", "clustered"])
def case(request):
    """Sources, 1000 random sample indices, direct velocities there and the bound scale."""
    xs, g, sig = uniform(20_000) if request.param == "uniform" else clustered(30_000)
    idx = np.random.default_rng(3).choice(len(xs), 1000, replace=False)
    ref = biot_savart_direct(xs, g, sig, targets=xs[idx])
    return request.param, xs, g, sig, idx, ref, bound_scale(xs[idx], xs, g)


# ---- error control ------------------------------------------------------------
@pytest.mark.parametrize("tol", TOLS)
def test_fmm_matches_direct_sum(case, tol):
    """Relative L2 error over 1000 sources below tol, and every error inside the bound."""
    name, xs, g, sig, idx, ref, scale = case
    u = biot_savart(xs, g, sig, tol=tol, method="fmm")[idx]
    err = np.linalg.norm(u - ref, axis=1)
    l2 = np.linalg.norm(err) / np.linalg.norm(ref)
    assert l2 < tol, f"{name}: relative L2 error {l2:.2e} >= tol {tol:g}"
    # the a-priori bound of the module docstring, per target
    assert np.max(err / scale) <= tol, f"{name}: error/bound {np.max(err / scale):.2e}"


@pytest.mark.parametrize("n", [1, 2, 1001])
def test_tree_bounds_equal_numpy_min_max(n):
    x = np.random.default_rng(n).standard_normal((n, 2)) * [3.0, 1e-7] - [1.0, 2.0]
    lo, hi = fmm_tree._bounds(x)
    np.testing.assert_array_equal(lo, x.min(axis=0))
    np.testing.assert_array_equal(hi, x.max(axis=0))


def test_expansion_order_formula():
    """p = ceil(log(tol / (2 C_theta)) / log theta), C_theta = 2 (1 + theta)/(1 - theta)."""
    assert expansion_order(1e-6, 0.5) == 24  # log(1e-6/12)/log(0.5) = 23.5
    assert expansion_order(1e-10, 0.5) == 37  # 36.8
    assert expansion_order(1e-3, 0.7) == 29  # log(1e-3/22.67)/log(0.7) = 28.1
    for tol in (1e-3, 1e-6, 1e-10):
        p = expansion_order(tol, 0.6)
        c = 2.0 * 1.6 / 0.4
        assert c * 0.6**p <= 0.5 * tol < c * 0.6 ** (p - 1)


def test_near_field_radius_closed_forms():
    """rho_c: sqrt(ln(2/tol)) for gaussian-2, sqrt(2/tol - 1) for algebraic-2 (rel 1e-7).

    The bisection on 1 - q loses digits to cancellation as q -> 1: a relative
    1e-16 in q is 2e-6 of 1 - q = 5e-11 at tol = 1e-10, 4e-8 of rho_c.
    """
    for tol in TOLS:
        g2 = near_field_radius(cores["gaussian-2"], tol)
        assert g2 == pytest.approx(math.sqrt(math.log(2.0 / tol)), rel=1e-7)
        a2 = near_field_radius(cores["algebraic-2"], tol)
        assert a2 == pytest.approx(math.sqrt(2.0 / tol - 1.0), rel=1e-7)


@pytest.mark.parametrize("name", sorted(cores))
def test_near_field_radius_bounds_kernel_difference(name):
    """|1 - q(rho)| <= tol/2 for every rho >= rho_c (checked to 1e4 rho_c), = tol/2 at rho_c."""
    core = cores[name]
    tol = 1e-6
    rc = near_field_radius(core, tol)
    rho = rc * np.geomspace(1.0, 1e4, 2000)
    dev = np.abs(1.0 - core.q(rho, 1.0))
    assert np.max(dev) <= 0.5 * tol * (1.0 + 1e-9)
    assert dev[0] == pytest.approx(0.5 * tol, rel=1e-6)


@nb.njit(cache=True, error_model="numpy")
def _factors(kind, r2, sig, s_c, out, ref):
    for i in range(r2.size):
        out[i] = fmm_evaluate._near_factor(kind, r2[i], 1.0 / (sig * sig), sig, s_c)
        ref[i] = 2.0 * math.pi * core_factor(kind, r2[i], sig)


@pytest.mark.parametrize("name", sorted(cores))
def test_vectorized_core_factor_matches_cores(name):
    """The FMM's branch-free pair factor equals core_factor to 2e-15 (relative), r/sigma <= 6.6."""
    sig = 0.37
    r2 = sig**2 * np.concatenate([[1e-300, 1e-20, 1e-10], np.geomspace(1e-8, 44.0, 20001)])
    out = np.empty_like(r2)
    ref = np.empty_like(r2)
    _factors(cores[name].kind, r2, sig, 1e9, out, ref)
    assert np.max(np.abs(out / ref - 1.0)) < 2e-15


# ---- targets, reuse, threads ----------------------------------------------------
def test_targets_differ_from_sources():
    """Grid nodes, panel midpoints on a circle and far points; per-particle cores; L2 < tol."""
    xs, g, sig = clustered(20_000, seed=5)
    sigma = sig * np.random.default_rng(6).uniform(0.5, 1.5, len(xs))
    gx, gy = np.meshgrid(np.linspace(-0.5, 4.5, 30), np.linspace(-1.0, 1.0, 20))
    th = np.linspace(0.0, 2.0 * np.pi, 400, endpoint=False) + np.pi / 400
    panels = np.column_stack([1.5 + 0.2 * np.cos(th), 0.2 * np.sin(th)])
    far = np.random.default_rng(7).uniform(-20.0, 20.0, (200, 2))
    xt = np.concatenate([np.column_stack([gx.ravel(), gy.ravel()]), panels, far, xs[:400]])
    ref = biot_savart_direct(xs, g, sigma, targets=xt)
    for tol in (1e-6, 1e-10):
        u = biot_savart(xs, g, sigma, targets=xt, tol=tol, method="fmm")
        l2 = np.linalg.norm(u - ref) / np.linalg.norm(ref)
        assert l2 < tol


def test_reuse_equals_one_shot():
    """One BiotSavartFMM evaluated at two target sets gives the one-shot bits."""
    xs, g, sig = uniform(8000, seed=8)
    t1 = np.random.default_rng(9).random((3000, 2))
    t2 = np.random.default_rng(10).random((500, 2)) * 3.0 - 1.0
    f = BiotSavartFMM(xs, g, sig, tol=1e-8)
    assert np.array_equal(f(t1), biot_savart(xs, g, sig, targets=t1, tol=1e-8, method="fmm"))
    assert np.array_equal(f(t2), biot_savart(xs, g, sig, targets=t2, tol=1e-8, method="fmm"))
    assert np.array_equal(f(), biot_savart(xs, g, sig, tol=1e-8, method="fmm"))


def test_thread_count_independence(on_threads):
    """1 and 2 threads give identical bits (sources as targets, and separate targets)."""
    xs, g, sig = clustered(20_000, seed=11)
    xt = np.random.default_rng(12).uniform(-1.0, 5.0, (5000, 2))

    def run():
        return (
            biot_savart(xs, g, sig, tol=1e-6, method="fmm"),
            biot_savart(xs, g, sig, targets=xt, tol=1e-6, method="fmm"),
            biot_savart_direct(xs, g, sig, targets=xt[:500]),
        )

    one, two = (on_threads(n, run) for n in (1, 2))
    for a, b in zip(one, two, strict=True):
        assert np.array_equal(a, b)


# ---- physics checks ---------------------------------------------------------------
def test_direct_sum_single_gaussian_vortex():
    """u = Gamma (1 - e^{-r^2/sigma^2}) / (2 pi r) e_theta for one gaussian-2 vortex (rel 1e-14)."""
    r = np.array([1e-6, 0.1, 0.5, 1.0, 2.0, 7.0])
    xt = np.column_stack([r * np.cos(0.3), r * np.sin(0.3)])
    u = biot_savart_direct([[0.0, 0.0]], 2.5, 0.4, targets=xt)
    speed = 2.5 * -np.expm1(-(r**2) / 0.16) / (2.0 * np.pi * r)
    np.testing.assert_allclose(u[:, 0], -speed * np.sin(0.3), rtol=1e-14)
    np.testing.assert_allclose(u[:, 1], speed * np.cos(0.3), rtol=1e-14)


def test_far_field_is_a_point_vortex():
    """At R = 1000 from the centre of vorticity, u = Gamma_tot/(2 pi R) e_theta to (a/R)^2."""
    rng = np.random.default_rng(13)
    xs = rng.uniform(-1.0, 1.0, (20_000, 2))
    g = rng.random(len(xs)) / len(xs)
    c = (g[:, None] * xs).sum(axis=0) / g.sum()
    th = np.linspace(0.0, 2.0 * np.pi, 64, endpoint=False)
    big_r = 1000.0
    xt = c + big_r * np.column_stack([np.cos(th), np.sin(th)])
    u = biot_savart(xs, g, 0.02, targets=xt, tol=1e-10, method="fmm")
    u_ff = g.sum() / (2.0 * np.pi * big_r) * np.column_stack([-np.sin(th), np.cos(th)])
    # the dipole vanishes about c; the quadrupole is at most sum|G||x - c|^2 / R^2
    quad = (g * np.sum((xs - c) ** 2, axis=1)).sum() / g.sum() / big_r**2
    rel = np.linalg.norm(u - u_ff, axis=1) / np.linalg.norm(u_ff, axis=1)
    assert np.max(rel) < 1.01 * quad
    assert quad < 3e-6


def test_circulation_theorem():
    """Trapezoidal loop integral of u on |x| = 3 equals sum Gamma to 1e-9 (relative)."""
    xs, g, sig = clustered(20_000, seed=14)
    xs = (xs - [2.0, 0.0]) / 2.5  # inside the unit disk
    g = np.abs(g)
    th = np.linspace(0.0, 2.0 * np.pi, 4000, endpoint=False)
    xt = 3.0 * np.column_stack([np.cos(th), np.sin(th)])
    u = biot_savart(xs, g, sig, targets=xt, tol=1e-12, method="fmm")
    circ = np.sum(-u[:, 0] * np.sin(th) + u[:, 1] * np.cos(th)) * 3.0 * (2.0 * np.pi / len(th))
    assert circ == pytest.approx(g.sum(), rel=1e-9)


@pytest.mark.parametrize("name", sorted(cores))
def test_every_core(name):
    """FMM (forced) vs direct for each core at tol 1e-6: relative L2 error < 1e-6."""
    xs, g, sig = uniform(4000, seed=15)
    idx = np.arange(0, 4000, 4)
    ref = biot_savart_direct(xs, g, sig, targets=xs[idx], core=name)
    u = biot_savart(xs, g, sig, core=name, tol=1e-6, method="fmm")[idx]
    assert np.linalg.norm(u - ref) / np.linalg.norm(ref) < 1e-6


def test_auto_falls_back_to_direct_for_wide_cores():
    """algebraic-2 at tol 1e-6 needs r_c = 1414 sigma: "auto" returns the direct sum's bits."""
    xs, g, sig = uniform(6000, seed=16)
    f = BiotSavartFMM(xs, g, sig, core="algebraic-2", tol=1e-6)
    assert f.rc == pytest.approx(sig * math.sqrt(2e6 - 1.0), rel=1e-9)
    f.plan()
    assert f.stats["p2p_pairs"] > 0.5 * f.stats["direct_pairs"]
    auto = biot_savart(xs, g, sig, core="algebraic-2", tol=1e-6)
    assert np.array_equal(auto, biot_savart_direct(xs, g, sig, core="algebraic-2"))


def test_point_vortices_and_degenerate_sets():
    """sigma = 0 (singular kernel), coincident points, empty sets: exact reference values."""
    xs, g, _ = uniform(5000, seed=17)
    ref = biot_savart_direct(xs, g, 0.0, targets=xs[:1000])
    u = biot_savart(xs, g, 0.0, tol=1e-8, method="fmm")[:1000]
    assert np.linalg.norm(u - ref) / np.linalg.norm(ref) < 1e-8
    same = np.ones((300, 2))
    assert np.array_equal(biot_savart(same, 1.0, 0.1, method="fmm"), np.zeros((300, 2)))
    assert biot_savart(np.zeros((0, 2)), [], 0.1, targets=xs[:5], method="fmm").shape == (5, 2)
    assert biot_savart(xs, g, 0.1, targets=np.zeros((0, 2)), method="fmm").shape == (0, 2)


# ---- bad input ---------------------------------------------------------------------
GOOD = {"xs": np.zeros((3, 2)) + np.arange(3)[:, None], "gamma": 1.0, "sigma": 0.1}


@pytest.mark.parametrize(
    ("changes", "parameter"),
    [
        ({"xs": np.zeros((3, 3))}, "xs"),
        ({"xs": [[0.0, np.nan]] * 3}, "xs"),
        ({"gamma": [1.0, 2.0]}, "gamma"),
        ({"gamma": [1.0, np.inf, 0.0]}, "gamma"),
        ({"sigma": -0.1}, "sigma"),
        ({"sigma": "wide"}, "sigma"),
        ({"targets": np.zeros(4)}, "targets"),
        ({"core": "gauss"}, "core"),
        ({"tol": 0.0}, "tol"),
        ({"tol": 0.5}, "tol"),
        ({"method": "fast"}, "method"),
        ({"leaf_size": 0}, "leaf_size"),
        ({"leaf_size": 2.5}, "leaf_size"),
        ({"theta": 0.95}, "theta"),
        ({"theta": 0.9, "tol": 1e-14}, "theta"),  # would need 347 > 64 terms
    ],
)
@pytest.mark.parametrize("method", ["auto", "fmm", "direct"])
def test_bad_input_names_parameter(changes, parameter, method):
    """ConfigError names the parameter and states what is allowed."""
    kwargs = {**GOOD, "method": method, **changes}
    with pytest.raises(ConfigError) as info:
        biot_savart(**kwargs)
    assert info.value.parameter == parameter
    assert "allowed" in str(info.value)


def test_l2p_from_the_expansions_order_gives_the_bits_of_all_p_terms(monkeypatch):
    # The local expansion's terms above the highest M2L order reaching a node are exactly
    # zero, so Horner may start there: compare with the sum over all p terms, bit for bit
    real = fmm._evaluate
    orders = []

    def both_ways(*args):
        args = list(args)
        k = next(i for i, a in enumerate(args) if getattr(a, "dtype", None) == np.complex128)
        order, p, u = args[k + 1], args[k + 2], args[-1]
        real(*args)
        short = u.copy()
        args[k + 1] = np.full_like(order, p)
        real(*args)
        orders.append((int(order.min()), int(order.max()), p))
        assert np.array_equal(short.view(np.int64), u.view(np.int64))

    monkeypatch.setattr(fmm, "_evaluate", both_ways)
    rng = np.random.default_rng(3)
    x = rng.random((4000, 2))
    g = rng.standard_normal(4000)
    u = fmm.biot_savart(x, g, 0.01, method="fmm")
    # a far wake: a few distant sources seen by many targets, low orders almost everywhere
    far = 40.0 + rng.random((20, 2))
    gf = rng.standard_normal(20)
    uf = fmm.biot_savart(far, gf, 0.25, targets=x, method="fmm")
    assert len(orders) == 2 and all(hi <= p for _, hi, p in orders)
    assert orders[1][1] < orders[1][2]  # the shortcut applied: no node needed all p terms
    # and the sums are right: within the fast sum's tolerance (1e-6) of the direct ones
    refs = (biot_savart_direct(x, g, 0.01), biot_savart_direct(far, gf, 0.25, x))
    for got, ref in zip((u, uf), refs, strict=True):
        assert np.max(np.abs(got - ref)) < 1e-6 * np.max(np.abs(ref))


def test_a_tree_is_reused_across_two_sums_and_never_for_changed_points(monkeypatch):
    # a vortex-method stage: the vortices' sum, then the far wake's sum at the same points;
    # the second sum's target tree is the first's source tree (built once, not twice)
    built = []
    real = fmm_tree._Tree.__init__

    def counting(self, x, leaf_size):
        built.append(len(x))
        real(self, x, leaf_size)

    monkeypatch.setattr(fmm_tree._Tree, "__init__", counting)
    monkeypatch.setattr(fmm_tree, "_recent_trees", [])
    rng = np.random.default_rng(8)
    x, g = rng.random((6000, 2)), rng.standard_normal(6000)
    far, gf = 30.0 + rng.random((200, 2)), rng.standard_normal(200)
    fmm.biot_savart(x, g, 0.01, method="fmm")
    fmm.biot_savart(far, gf, 0.25, targets=x, method="fmm")
    assert built == [6000, 200]
    # the same array changed in place is other points: a new tree, and the right sum
    x[:, 0] *= 2.0
    u = fmm.biot_savart(far, gf, 0.25, targets=x, method="fmm")
    assert built == [6000, 200, 6000]
    ref = biot_savart_direct(far, gf, 0.25, x)
    assert np.max(np.abs(u - ref)) < 1e-6 * np.max(np.abs(ref))
