"""Fast paths of the vortex method: the panel treecode and the one-tree stage velocity."""

from __future__ import annotations

import numpy as np
import pytest

from sphvortex.vortex.fmm import biot_savart
from sphvortex.vortex.panels import Panels
from sphvortex.vortex.scheme import VortexMethod


def _reference(P, x, weights):
    # (1/2pi) sum_k |w_k| int_k ds / |x - y| by 16 Gauss points (the error norm of the tree)
    xq, w = P.quadrature(16)
    d = np.hypot(*(xq[None] - x[:, None, None]).transpose(3, 0, 1, 2))
    return np.sum(np.abs(weights)[None, :, None] * w[None] / d, axis=(1, 2)) / (2 * np.pi)


@pytest.mark.parametrize(
    "P",
    [Panels.circle(0.5, 300), Panels.ellipse(1.0, 0.3, 257, angle=0.3)],
    ids=["circle", "ellipse"],
)
@pytest.mark.parametrize("tol", [1e-3, 1e-6, 1e-10])
def test_sheet_treecode_within_tolerance(P, tol):
    rng = np.random.default_rng(1)
    g = rng.normal(size=P.n)
    x = np.vstack([rng.normal(size=(1500, 2)) * 0.8 + P.center, P.midpoint + 1e-3 * P.normal])
    err = np.hypot(*(P.sheet_velocity(g, x, tol) - P.sheet_velocity(g, x)).T)
    # measured: at most 0.1 tol
    assert np.max(err / _reference(P, x, g)) <= tol
    # on the panels themselves (principal value) the near field is exact
    on = P.midpoint
    np.testing.assert_allclose(
        P.sheet_velocity(g, on, tol), P.sheet_velocity(g, on), rtol=0, atol=10 * tol
    )


def test_patch_treecode_within_tolerance():
    P = Panels.ellipse(1.0, 0.4, 200)
    x = np.random.default_rng(2).normal(size=(2000, 2))
    for tol in (1e-4, 1e-8):
        err = np.max(np.abs(P.rotation_velocity(0.7, x, tol) - P.rotation_velocity(0.7, x)))
        assert err <= tol * 0.7 * P.perimeter / np.pi


def test_treecode_does_not_depend_on_thread_count(on_threads):
    P = Panels.ellipse(1.0, 0.4, 90)
    x = np.random.default_rng(0).normal(size=(3000, 2)) * 2.0
    g = np.sin(np.arange(90.0))

    def run():
        return P.sheet_velocity(g, x, 1e-6), P.rotation_velocity(1.0, x, 1e-6)

    out = [on_threads(n, run) for n in (1, 2)]
    for a, b in zip(*out, strict=True):
        np.testing.assert_array_equal(a, b)


def test_wall_slip_matches_the_definition():
    # the one-tree wall slip (Gauss points as zero-circulation sources, exact panel means
    # within dc) against the direct definition: vortices near the body by the exact panel
    # means on every panel, the others by K_eps at the Gauss points
    P = Panels.circle(0.5, 120)
    m = VortexMethod(nu=1e-3, dt=0.02, u_inf=(1.0, 0.0), panels=P)
    rng = np.random.default_rng(4)
    r = 0.5 + np.abs(rng.normal(scale=0.3, size=3000)) + 0.2 * m.h
    th = rng.uniform(0, 2 * np.pi, 3000)
    x = np.column_stack([r * np.cos(th), r * np.sin(th)])
    g = rng.normal(scale=1e-3, size=3000)
    got = m.wall_slip_velocity(x, g)
    near = np.hypot(*x.T) <= P.radius + 6 * m.sigma + P.length.max()
    ra = P.start[:, None] - x[near][None]
    rb = P.end[:, None] - x[near][None]
    cross = ra[..., 0] * rb[..., 1] - ra[..., 1] * rb[..., 0]
    ang = np.arctan2(cross, np.sum(ra * rb, axis=2))
    ref = ang @ g[near] / (2 * np.pi) / P.length
    xq, w = P.quadrature(m.q)
    uq = biot_savart(x[~near], g[~near], m.sigma, targets=xq.reshape(-1, 2), method="direct")
    ref += np.sum(w * np.einsum("kqd,kd->kq", uq.reshape(P.n, m.q, 2), P.tangent), 1) / P.length
    scale = np.sum(np.abs(g)) / (2 * np.pi * 0.2 * m.h)
    assert np.max(np.abs(got - ref)) <= 1e-6 * scale
    # and the fast stage velocity at the vortices agrees with the exact sums
    u, wall = m.velocity(0.0, x, g)
    ue = m.u_inf + biot_savart(x, g, m.sigma, method="direct") + P.induced_velocity(x, wall)
    assert np.max(np.abs(u - ue)) <= 1e-6 * (1.0 + np.max(np.abs(ue)))
