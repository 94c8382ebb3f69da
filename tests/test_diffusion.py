"""The Stokes substep (3-17): Lamb–Oseen grid diffusion, sheet release, random walk.

Measured at the default settings (h = sqrt(2 nu dt), cut-off for a 1e-8 second-moment
deficit): peak vorticity of a diffusing point vortex within 3e-7 of the exact Lamb–Oseen
value after 50 steps; circulation conserved to ~1e-16 relative per step; Stokes' first
problem (one sheet release, then 20 image-diffusion steps) within 2e-7 of the closed form.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate
from scipy.special import erf

import sphvortex as sv
from sphvortex.vortex.diffusion import (
    LambOseenGrid,
    ParticleLimitError,
    RandomWalk,
    cutoff_radius,
    diffusion_schemes,
    second_moment_deficit,
)
from sphvortex.vortex.panels import Panels

NU, DT = 1e-3, 0.01


def _lamb_oseen(r2, gam, t):
    return gam / (4.0 * math.pi * NU * t) * np.exp(-r2 / (4.0 * NU * t))


def test_cutoff_radius_and_second_moment_deficit():
    ell = math.sqrt(4 * NU * DT)
    # 3 sqrt(4 nu dt) loses 9/(e^9 - 1) = 1.11e-3 of the second moment, 4.63 of them 1e-8
    assert second_moment_deficit(9.0) == pytest.approx(1.1108e-3, rel=1e-4)
    assert cutoff_radius(NU, DT, second_moment_deficit(9.0)) == pytest.approx(3 * ell, rel=1e-10)
    assert cutoff_radius(NU, DT, 1e-8) / ell == pytest.approx(4.63, abs=0.01)
    # the closed form against quadrature of the truncated, renormalised 2D Gaussian
    sc = 12.0
    m0 = integrate.quad(lambda s: math.exp(-s), 0, sc, epsabs=0, epsrel=1e-13)[0]
    m2 = integrate.quad(lambda s: s * math.exp(-s), 0, sc, epsabs=0, epsrel=1e-13)[0]
    assert 1 - m2 / m0 == pytest.approx(second_moment_deficit(sc), rel=1e-10)


def test_lamb_oseen_point_vortex_default_settings():
    s = LambOseenGrid(NU, DT)
    x0 = np.array([[0.3 * s.h, 0.2 * s.h]])  # off the lattice
    x, g = x0, np.array([1.0])
    dropped = 0.0
    for n in range(1, 51):
        r = s.diffuse(x, g, step=n)
        x, g = r.x, r.gamma
        dropped += r.report.circulation_dropped
        assert abs(r.report.circulation_error) < 1e-14
    t = 50 * DT
    exact = _lamb_oseen(np.sum((x - x0) ** 2, axis=1), 1.0, t)
    peak = _lamb_oseen(0.0, 1.0, t)
    i = np.argmax(r.vorticity)
    assert abs(r.vorticity[i] - exact[i]) / peak < 1e-6  # the case requirement is 1e-4
    assert np.max(np.abs(r.vorticity - exact)) / peak < 1e-6
    # dropped weak particles are accounted for, and the first moment stays put
    assert 0 < dropped < 1e-8 and abs(math.fsum(g) + dropped - 1.0) < 1e-13
    np.testing.assert_allclose(g @ x / g.sum(), x0[0], rtol=0, atol=1e-7 * s.h)  # lattice


def test_lattice_error_falls_exponentially_in_nu_dt_over_h2():
    # start from a sampled Lamb–Oseen vortex of age 10 dt; 8 steps at three spacings
    a, errs = [], []
    for c in (2.3, 2.0, 1.8):
        s = LambOseenGrid(NU, DT, h=c * math.sqrt(NU * DT), tol=1e-14, drop_tol=0.0)
        x0 = np.array([0.31 * s.h, 0.17 * s.h])
        t0 = 10 * DT
        idx = np.arange(-45, 46)
        X = np.stack(np.meshgrid(idx, idx, indexing="ij"), -1).reshape(-1, 2) * s.h
        om = _lamb_oseen(np.sum((X - x0) ** 2, axis=1), 1.0, t0)
        x, g = X, om * s.h**2
        for _ in range(8):
            r = s.diffuse(x, g)
            x, g = r.x, r.gamma
        t = t0 + 8 * DT
        exact = _lamb_oseen(np.sum((x - x0) ** 2, axis=1), math.fsum(om * s.h**2), t)
        errs.append(np.max(np.abs(r.vorticity - exact)) / _lamb_oseen(0.0, 1.0, t))
        a.append(NU * DT / s.h**2)
    slopes = np.diff(np.log(errs)) / np.diff(a)
    # exponential: log(error) linear in nu dt / h^2, close to the alias rate -4 pi^2
    assert np.all((-45 < slopes) & (slopes < -28)), slopes
    assert abs(slopes[0] / slopes[1] - 1) < 0.15, slopes
    assert errs[0] > 5e-3 and errs[-1] < 3e-4


@pytest.mark.parametrize("tol", [1e-3, 1e-5, 1e-6])
def test_second_moment_grows_by_4_nu_dt_within_cutoff_tolerance(tol):
    s = LambOseenGrid(NU, DT, tol=tol, drop_tol=0.0)
    rng = np.random.default_rng(0)
    x = rng.uniform(-3, 3, (200, 2)) * s.h
    g = rng.uniform(0.5, 1.5, 200)
    r = s.diffuse(x, g)
    growth = (r.gamma @ np.sum(r.x**2, axis=1) - g @ np.sum(x**2, axis=1)) / (4 * NU * DT * g.sum())
    # the cut-off lowers the growth by the predicted deficit (= tol), nothing else
    assert abs((growth - 1.0) + tol) < 0.1 * tol


def test_second_moment_at_default_cutoff():
    s = LambOseenGrid(NU, DT)
    x = np.random.default_rng(1).uniform(-3, 3, (200, 2)) * s.h
    g = np.ones(200)
    r = s.diffuse(x, g)
    growth = (r.gamma @ np.sum(r.x**2, axis=1) - g @ np.sum(x**2, axis=1)) / (4 * NU * DT * 200)
    assert abs(growth - 1.0) < 3e-8


def _flat_plate(s, n_top=101, n_side=20):
    # rectangle whose top face (y = y_top) has panels of length h centred on lattice columns,
    # so band and Cartesian nodes share columns and rows above it
    h = s.h
    y_top = 10.5 * h
    xl = -(n_top // 2 + 0.5) * h
    W, H = n_top * h, n_side * h
    V = np.array([[xl, y_top - H], [xl + W, y_top - H], [xl + W, y_top], [xl, y_top]])
    P = Panels.polygon(V, 2 * (n_top + n_side))
    top = np.abs(P.midpoint[:, 1] - y_top) < 1e-12
    assert top.sum() == n_top
    return P, top, y_top


def test_stokes_first_problem_with_image():
    # plate moving with U under fluid at rest: one sheet gamma = U at t = 0+, then pure
    # diffusion with reflection; omega = U/sqrt(pi nu t) exp(-y^2/(4 nu t)), int omega dy = U
    U = 1.0
    s = LambOseenGrid(NU, DT)
    P, top, y_top = _flat_plate(s)
    x, g = np.zeros((0, 2)), np.zeros(0)
    for n in range(1, 21):
        r = s.diffuse(x, g, panels=P, sheet=np.where(top, U, 0.0) if n == 1 else None, step=n)
        x, g = r.x, r.gamma
        assert abs(r.report.circulation_error) < 1e-13
    t = 20 * DT
    half = 3 * math.sqrt(4 * NU * t)  # middle stretch, far from the corners
    sel = np.abs(x[:, 0]) < half
    cols = np.unique(np.rint(x[sel, 0] / s.h)).size
    rows = np.rint((x[sel, 1] - y_top) / s.h - 0.5).astype(int)
    assert rows.min() >= 0
    omega = np.bincount(rows, weights=g[sel]) / (cols * s.h * s.h)
    y = (np.arange(len(omega)) + 0.5) * s.h
    exact = U / math.sqrt(math.pi * NU * t) * np.exp(-(y**2) / (4 * NU * t))
    assert np.max(np.abs(omega - exact)) / exact[0] < 1e-6
    assert math.fsum(g[sel]) / (cols * s.h) == pytest.approx(U, rel=1e-8)


def test_sheet_released_into_half_space_matches_closed_form():
    # refdata "Sheet released into half-space": gamma = 1, nu = 1e-3, dt = 0.01:
    # omega(0) = 178.412412, centroid y_c = 2 sqrt(nu dt / pi) = 3.568248e-3
    assert 1 / math.sqrt(math.pi * NU * DT) == pytest.approx(178.412412, rel=1e-8)
    yc = 2 * math.sqrt(NU * DT / math.pi)
    assert yc == pytest.approx(3.568248e-3, rel=1e-6)
    rel = []
    for k in (1, 2, 4):
        s = LambOseenGrid(NU, DT, dn=math.sqrt(2 * NU * DT) / k)
        P, top, y_top = _flat_plate(s)
        r = s.diffuse(np.zeros((0, 2)), np.zeros(0), panels=P, sheet=np.where(top, 1.0, 0.0))
        on = r.body_fitted & (np.abs(r.x[:, 0]) < 10 * s.h) & (r.x[:, 1] > y_top)
        yn = r.x[on, 1] - y_top
        # sampled rule: nodal vorticity is the closed form at the node, circulation exact
        exact = 178.412412 * np.exp(-(yn**2) / (4 * NU * DT))
        assert np.max(np.abs(r.vorticity[on] - exact)) < 1e-6 * 178.412412
        cols = np.unique(np.rint(r.x[on, 0] / s.h)).size
        # exact up to the weak nodes dropped (threshold 1e-10 of the largest)
        assert math.fsum(r.gamma[on]) == pytest.approx(cols * s.h, rel=1e-10)
        # the point-mass centroid carries the midpoint-rule bias dn^2 omega(0)/24 of int y omega
        col = r.gamma[on] / math.fsum(r.gamma[on])
        rel.append((col @ yn / yc - 1) * 48 * NU * DT / s.dn**2)
    assert rel[-1] == pytest.approx(1.0, abs=0.03)
    assert abs(rel[1] - 1) < abs(rel[0] - 1)


def test_erf_release_rule_gives_exact_cell_integrals():
    s = LambOseenGrid(NU, DT, sheet_rule="erf")
    P, top, _ = _flat_plate(s)
    grid = s.body_grid(P)
    w = grid.sheet_weights(NU, DT, "erf")
    k = np.flatnonzero(top)[50]
    wk = w[grid.panel == k]
    edges = np.arange(grid.layers + 1) * grid.dn / (2 * math.sqrt(NU * DT))
    cells = np.diff(erf(edges))
    np.testing.assert_allclose(wk, cells / cells.sum(), rtol=1e-14)


def _circle_cloud(s, P, n=600, seed=2):
    rng = np.random.default_rng(seed)
    k = rng.integers(0, P.n, n)
    d = rng.uniform(-0.3, 2.5, n) * s.own_distance  # inside, band, overlap and Cartesian zones
    x = (
        P.midpoint[k]
        + d[:, None] * P.normal[k]
        + rng.uniform(-0.5, 0.5, (n, 1)) * P.tangent[k] * 1e-3
    )
    return x, rng.normal(size=n)


def test_circulation_conserved_with_body_sheet_and_dropping():
    s = LambOseenGrid(NU, DT, drop_tol=1e-6)
    P = Panels.circle(0.5, 300)
    x, g = _circle_cloud(s, P)
    th = np.arctan2(P.midpoint[:, 1], P.midpoint[:, 0])
    sheet = -2 * np.sin(th) + 0.1
    for n in range(3):
        r = s.diffuse(x, g, panels=P, sheet=sheet, step=n)
        rep = r.report
        scale = np.abs(g).sum() + np.abs(sheet * P.length).sum()
        assert abs(rep.circulation_error) < 1e-13 * scale
        assert rep.n_dropped > 0 and np.all(np.abs(r.gamma) > rep.threshold)
        assert abs(math.fsum(r.gamma) - rep.circulation_out) == 0.0
        # each body-fitted particle names its node of the body grid, the others none
        bf = r.body_fitted
        assert np.array_equal(r.x[bf], s.body_grid(P).x[r.node[bf]])
        assert np.all(r.node[~bf] == -1) and len(np.unique(r.node[bf])) == np.count_nonzero(bf)
        x, g = r.x, r.gamma
    assert rep.n_body_fitted > 0 and rep.n_out > rep.n_body_fitted
    # no new particle inside the body
    assert P.nearest(x)[1].min() > 0


def test_no_double_counting_across_the_ownership_switch():
    s = LambOseenGrid(NU, DT)
    P = Panels.circle(0.5, 300)
    k = 17
    res = {}
    for side, f in (("band", 1 - 1e-9), ("cartesian", 1 + 1e-9)):
        xp = P.midpoint[k] + s.own_distance * f * P.normal[k] + 0.3 * s.h * P.tangent[k]
        r = s.diffuse(xp[None], [1.0], panels=P)
        assert r.report.n_body_fitted == (1 if side == "band" else 0)
        assert np.all(r.body_fitted) if side == "band" else not np.any(r.body_fitted)
        assert abs(math.fsum(r.gamma) - 1.0) < 1e-14  # given once, onto one grid
        res[side] = (r.gamma @ r.x - xp, r.gamma @ np.sum((r.x - xp) ** 2, axis=1) / (4 * NU * DT))
    for side, tol1, tol2 in (("band", 1e-5, 1e-5), ("cartesian", 1e-7, 3e-7)):
        m1, m2 = res[side]
        assert np.max(np.abs(m1)) < tol1 * s.h, (side, m1)
        assert abs(m2 - 1) < tol2, (side, m2)
    # many particles in both zones and inside the body: total exact, grids both used
    x, g = _circle_cloud(s, P, seed=7)
    r = s.diffuse(x, g, panels=P)
    assert abs(r.report.circulation_error) < 1e-13 * np.abs(g).sum()
    assert r.report.n_reflected > 0 and 0 < r.report.n_body_fitted < len(x)


def test_particle_inside_the_body_is_its_mirror_image():
    s = LambOseenGrid(NU, DT)
    P = Panels.circle(0.5, 300)
    k, d = 40, 0.4 * s.own_distance
    a = s.diffuse((P.midpoint[k] - d * P.normal[k])[None], [1.0], panels=P)
    b = s.diffuse((P.midpoint[k] + d * P.normal[k])[None], [1.0], panels=P)
    assert a.report.n_reflected == 1
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_allclose(a.gamma, b.gamma, rtol=1e-13, atol=1e-17)


def test_band_grid_tiles_the_band_exactly():
    s = LambOseenGrid(NU, DT)
    for P in (Panels.circle(0.5, 300), Panels.ellipse(0.6, 0.3, 200, angle=0.4)):
        grid = s.body_grid(P)
        D = grid.depth
        exact = P.perimeter * D + D**2 * np.sum(np.tan(0.5 * P.turning))
        assert grid.area.sum() == pytest.approx(exact, rel=1e-13)
        assert grid.depth >= s.own_distance + s.cutoff
    # a deep band folds over at the concave corners of a star: refused
    th = np.pi * np.arange(10) / 5
    r = np.where(np.arange(10) % 2 == 0, 0.05, 0.02)
    star = Panels.polygon(np.column_stack([r * np.cos(th), r * np.sin(th)]), 40)
    with pytest.raises(sv.ConfigError) as e:
        LambOseenGrid(NU, DT).diffuse(np.zeros((0, 2)), np.zeros(0), panels=star)
    assert e.value.parameter == "band_depth"


def test_max_particles_bound():
    s = LambOseenGrid(NU, DT, max_particles=50)
    with pytest.raises(ParticleLimitError) as e:
        s.diffuse([[0.0, 0.0]], [1.0])
    assert isinstance(e.value, sv.SimulationError) and "max_particles" in str(e.value)


def test_new_ids_are_fresh():
    s = LambOseenGrid(NU, DT)
    r = s.diffuse([[0.0, 0.0], [0.01, 0.0]], [1.0, 1.0], ids=[4, 9])
    assert r.ids[0] == 10 and r.next_id == 10 + len(r.x)
    np.testing.assert_array_equal(np.diff(r.ids), 1)


def test_random_walk_statistics_within_sqrt_n_band():
    n, steps = 40000, 5
    rw = RandomWalk(NU, DT, seed=11)
    x, g, ids = np.zeros((n, 2)), np.full(n, 1.0 / n), np.arange(n)
    for k in range(steps):
        r = rw.diffuse(x, g, ids=ids, step=k)
        x, g, ids = r.x, r.gamma, r.ids
    t = steps * DT
    r2 = np.sum(x**2, axis=1)
    # |x|^2 / (4 nu t) is Exp(1): mean 1, standard deviation 1
    assert abs(r2.mean() / (4 * NU * t) - 1) < 4 / math.sqrt(n)
    # mean vorticity in annuli against the Lamb–Oseen circulation fractions
    edges = np.array([0.0, 0.5, 1.0, 1.5, 2.5]) * math.sqrt(4 * NU * t)
    frac = np.histogram(np.sqrt(r2), bins=edges)[0] / n
    p = np.exp(-(edges[:-1] ** 2) / (4 * NU * t)) - np.exp(-(edges[1:] ** 2) / (4 * NU * t))
    assert np.all(np.abs(frac - p) < 4 * np.sqrt(p * (1 - p) / n)), (frac, p)


def test_random_walk_is_keyed_by_id_and_reflects_off_the_body():
    rw = RandomWalk(NU, DT, seed=3)
    P = Panels.circle(0.5, 200)
    rng = np.random.default_rng(0)
    k = rng.integers(0, P.n, 500)
    x = P.midpoint[k] + rng.uniform(0.0, 0.01, (500, 1)) * P.normal[k]
    ids = rng.permutation(10000)[:500]
    sheet = np.full(P.n, 0.5)
    a = rw.diffuse(x, np.ones(500), panels=P, sheet=sheet, ids=ids, step=4, next_id=20000)
    perm = rng.permutation(500)
    b = rw.diffuse(
        x[perm], np.ones(500), panels=P, sheet=sheet, ids=ids[perm], step=4, next_id=20000
    )
    np.testing.assert_array_equal(a.x[:500][perm], b.x[:500])  # same id, same step: same draw
    assert P.nearest(a.x)[1].min() >= 0.0 and a.report.n_reflected > 0
    assert a.report.circulation_error == 0.0 and a.next_id == 20000 + P.n
    # released sheet particles sit at the reflected-walk distance sqrt(4 nu dt / pi) on average
    dn = P.nearest(a.x[500:])[1]
    sd = math.sqrt(2 * NU * DT) * math.sqrt(1 - 2 / math.pi)
    assert abs(dn.mean() - math.sqrt(4 * NU * DT / math.pi)) < 4 * sd / math.sqrt(P.n) + 1e-4


def test_registry_and_bad_input():
    assert {"lamb-oseen-grid", "random-walk"} <= set(diffusion_schemes)
    assert diffusion_schemes.get("lamb-oseen-grid") is LambOseenGrid
    with pytest.raises(sv.ConfigError) as e:
        diffusion_schemes.get("pse", "diffusion")
    assert e.value.parameter == "diffusion" and "random-walk" in str(e.value)
    bad = [
        (dict(nu=0.0, dt=DT), "nu"),
        (dict(nu=NU, dt=DT, h=4 * math.sqrt(NU * DT)), "h"),
        (dict(nu=NU, dt=DT, tol=0.1), "tol"),
        (dict(nu=NU, dt=DT, own_distance=0.01), "own_distance"),
        (dict(nu=NU, dt=DT, max_particles=0), "max_particles"),
        (dict(nu=NU, dt=DT, sheet_rule="cic"), "sheet_rule"),
    ]
    for kw, name in bad:
        with pytest.raises(sv.ConfigError) as e:
            LambOseenGrid(**kw)
        assert e.value.parameter == name
    s = LambOseenGrid(NU, DT)
    with pytest.raises(sv.ConfigError) as e:
        s.diffuse([[0.0, 0.0]], [1.0], sheet=[1.0])
    assert e.value.parameter == "sheet"
    with pytest.raises(sv.ConfigError) as e:
        s.diffuse([[0.0, np.nan]], [1.0])
    assert e.value.parameter == "x"
    with pytest.raises(sv.ConfigError) as e:
        s.diffuse([[0.0, 0.0]], [1.0, 2.0])
    assert e.value.parameter == "gamma"
    with pytest.raises(sv.ConfigError) as e:
        RandomWalk(NU, DT, seed=-1)
    assert e.value.parameter == "seed"


def test_results_do_not_depend_on_thread_count(on_threads):
    P = Panels.circle(0.5, 300)
    lo = LambOseenGrid(NU, DT)
    x, g = _circle_cloud(lo, P, n=2000, seed=9)
    x = np.vstack([x, np.random.default_rng(1).normal(size=(2000, 2)) * 0.2 + [1.0, 0.0]])
    g = np.concatenate([g, np.ones(2000)])
    sheet = np.cos(np.arange(P.n))

    def run():
        a = LambOseenGrid(NU, DT).diffuse(x, g, panels=P, sheet=sheet)
        b = RandomWalk(NU, DT, seed=5).diffuse(x, g, panels=P, sheet=sheet, step=2)
        return a.x, a.gamma, b.x, b.gamma

    out = [on_threads(nt, run) for nt in (1, 2)]
    for u, v in zip(*out, strict=True):
        np.testing.assert_array_equal(u, v)
