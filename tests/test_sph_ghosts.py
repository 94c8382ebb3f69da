"""Fixed ghost particles (Section 3.1.1): layer, MLS nodes, mirroring (3-7)/(3-8), loads (3-9)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphvortex.core.geometry import Circle, Rectangle
from sphvortex.core.kernels import get_kernel
from sphvortex.core.neighbours import NeighbourList
from sphvortex.errors import ConfigError, SimulationError
from sphvortex.sph import Domain, Particles, box_lattice, schemes
from sphvortex.sph import equations as eq
from sphvortex.sph.ghosts import COND_MAX, Motion, Wall

NX = 16
G = 1.0


def _tank(nx=NX, scheme="delta", nu=0.01, walls=None, u=None, **kw):
    """Still water of depth 1 in a tank 1 wide, hydrostatic pressure, gravity 1."""
    lat = box_lattice([0.0, 0.0], [1.0, 1.0], 1.0 / nx)
    p = G * (1.0 - lat.x[:, 1])
    fluid = Particles(lat.x, lat.volume, p=p, u=u)
    walls = walls or [Wall(Rectangle([0.0, 0.0], [1.0, 1.3]), solid="outside", name="tank")]
    params = {"c0": 10.0, "nu": nu, "gravity": [0.0, -G], **kw}
    return schemes[scheme](fluid, Domain([-1.0, -1.0], [2.0, 3.0]), "rk4", walls=walls, **params)


def _channel(nx=NX, top=None, slip="no-slip", u=None, p=None, scheme="delta", **kw):
    """Periodic-in-x channel 0 < y < 1 between two slab walls."""
    lat = box_lattice([0.0, 0.0], [1.0, 1.0], 1.0 / nx)
    fluid = Particles(lat.x, lat.volume, u=u(lat.x) if u else None, p=p)
    walls = [
        Wall(Rectangle([-1.0, -1.0], [2.0, 0.0]), slip=slip, name="bottom"),
        Wall(Rectangle([-1.0, 1.0], [2.0, 2.0]), slip=slip, surface_velocity=top, name="top"),
    ]
    params = {"c0": 10.0, "nu": 0.1, **kw}
    dom = Domain([0.0, -1.0], [1.0, 2.0], periodic=(True, False))
    return schemes[scheme](fluid, dom, "rk4", walls=walls, **params)


def _ghost_values(model, t=0.0):
    model.rhs(t, model.state)
    return model._cache[6]["ghost"]


def test_layer_is_one_support_thick_and_completes_the_kernel_sum():
    model = _tank()
    g = model.ghosts
    assert g.depth.min() > 0.0 and g.depth.max() <= model.rc + 1e-12
    assert g.depth.max() > model.rc - model.dx
    # node mirrored across the wall: x* = x_g + 2 d n, on the fluid side
    np.testing.assert_allclose(g.node, g.x + 2.0 * g.depth[:, None] * g.normal, atol=1e-14)
    np.testing.assert_allclose(np.sum((g.node - g.xw) * g.normal, axis=1), g.depth, atol=1e-12)
    d_node, _, _ = g.walls[0].fluid_distance(g.node)
    assert d_node.min() > 0.0
    # fluid + ghosts: every wetted particle sees a full support, corners included
    x = model.state["x"]
    xs = np.concatenate([x, g.x])
    vs = np.full(len(xs), model.dx**2)
    k = model.kernel
    nl = NeighbourList(x, model.rc, sources=xs)
    out = np.empty(len(x))
    eq.shepard(0, k.sigma, model.h, model.rc**2, x, xs, vs, nl.offsets, nl.indices,
               np.zeros(2), out)  # fmt: skip
    below_surface = x[:, 1] < 1.0 - model.rc
    np.testing.assert_allclose(out[below_surface], 1.000006, atol=2e-6)


def test_mls_reproduces_linear_fields_and_falls_back_to_shepard():
    rng = np.random.default_rng(1)
    lat = box_lattice([0.0, 0.0], [1.0, 1.0], 1.0 / 20)
    xs = lat.x + rng.uniform(-0.2, 0.2, lat.x.shape) / 20
    f = np.column_stack([2.0 + 0.3 * xs[:, 0] - 0.7 * xs[:, 1], -1.0 + xs[:, 1]])
    # nodes inside, on the edge, just outside and far outside the particle cloud
    xn = np.array([[0.5, 0.5], [0.5, 0.0], [0.5, -0.05], [0.3, -0.15], [5.0, 5.0]])
    k = get_kernel("gaussian", 2)
    h = 1.33 / 20
    nl = NeighbourList(xn, k.radius(h), sources=xs)
    val = np.empty((len(xn), 2))
    grad = np.empty((len(xn), 2, 2))
    info = np.empty((len(xn), 2))
    vs = np.full(len(xs), lat.volume)
    eq.mls_interpolate_2d(0, k.sigma, h, k.radius(h) ** 2, xn, xs, vs, f, nl.offsets, nl.indices,
                          np.zeros(2), COND_MAX, val, grad, info)  # fmt: skip
    mls = info[:, 1] > 0
    assert mls[:3].all() and not mls[3:].any()
    exact = np.column_stack([2.0 + 0.3 * xn[:, 0] - 0.7 * xn[:, 1], -1.0 + xn[:, 1]])
    np.testing.assert_allclose(val[:3], exact[:3], atol=1e-12)
    np.testing.assert_allclose(grad[:3, 0], np.tile([0.3, -0.7], (3, 1)), atol=1e-10)
    np.testing.assert_allclose(grad[:3, 1], np.tile([0.0, 1.0], (3, 1)), atol=1e-10)
    # Shepard at the thin edge (a weighted mean of the nearby values), nothing far away
    assert info[3, 0] > 0 and np.all(grad[3] == 0.0)
    assert abs(val[3, 0] - exact[3, 0]) < 0.2
    assert info[4, 0] == 0.0 and np.all(val[4] == 0.0)


def test_hydrostatic_ghost_pressure_follows_rho_g_depth():
    model = _tank()
    g = _ghost_values(model)
    gl = model.ghosts
    bottom = (gl.normal[:, 1] > 0.99) & (gl.x[:, 0] > 0.2) & (gl.x[:, 0] < 0.8)
    assert bottom.sum() > 20
    # p_g = p* + 2 rho* g d continues p = rho0 g (1 - y) below the bottom; the
    # fluid's own density differs from rho0 by p / c0^2 = 1%, hence the bound
    pe = G * (1.0 - gl.x[bottom, 1])
    assert np.max(np.abs(g["p"][bottom] - pe)) < 0.01 * 2.0 * gl.depth[bottom].max() * G + 1e-12
    np.testing.assert_allclose(g["rho"], model.eos.density(g["p"]), rtol=1e-15)
    np.testing.assert_allclose(g["m"], g["rho"] * model.dx**2, rtol=1e-15)
    # side walls: no gravity along their normal, p_g = p*
    side = (np.abs(gl.normal[:, 0]) > 0.99) & (gl.x[:, 1] > 0.2) & (gl.x[:, 1] < 0.7)
    np.testing.assert_allclose(g["p"][side], G * (1.0 - gl.node[side, 1]), atol=1e-10)


def test_velocity_mirrors_for_divergence_and_viscosity():
    gam, v0, lid = 0.5, 0.2, 1.5
    model = _channel(u=lambda x: np.column_stack([gam * x[:, 1], np.full(len(x), v0)]),
                     top=(lid, 0.0))  # fmt: skip
    g = _ghost_values(model)
    gl = model.ghosts
    ys = gl.node[:, 1]
    bot = gl.wall == 0
    top = ~bot
    # divergence mirror: tangential kept, normal reflected (wall at rest normally)
    np.testing.assert_allclose(g["u"][:, 0], gam * ys, atol=1e-10)
    np.testing.assert_allclose(g["u"][:, 1], -v0, atol=1e-10)
    # viscous mirror (no-slip): tangential reversed about the wall velocity, normal kept
    np.testing.assert_allclose(g["u_visc"][bot, 0], -gam * ys[bot], atol=1e-10)
    np.testing.assert_allclose(g["u_visc"][top, 0], 2 * lid - gam * ys[top], atol=1e-10)
    np.testing.assert_allclose(g["u_visc"][:, 1], v0, atol=1e-10)
    # the linear extrapolation puts u = u_wall at the wall (midway ghost-node)
    mid = 0.5 * (g["u_visc"][:, 0] + g["u"][:, 0])
    np.testing.assert_allclose(mid[bot], 0.0, atol=1e-10)
    np.testing.assert_allclose(mid[top], lid, atol=1e-10)


def test_free_slip_keeps_the_tangential_velocity_in_both_terms():
    model = _channel(u=lambda x: np.column_stack([x[:, 1], 0 * x[:, 1]]), slip="free-slip")
    g = _ghost_values(model)
    np.testing.assert_array_equal(g["u_visc"], g["u"])
    np.testing.assert_allclose(g["u"][:, 0], model.ghosts.node[:, 0] * 0 + model.ghosts.node[:, 1],
                               atol=1e-10)  # fmt: skip


def test_viscous_normal_reflected_option():
    lat = box_lattice([0.0, 0.0], [1.0, 1.0], 1.0 / NX)
    fluid = Particles(lat.x, lat.volume, u=np.tile([0.0, 0.3], (len(lat.x), 1)))
    walls = [Wall(Rectangle([-1, -1], [2, 0]), viscous_normal="reflected", name="b"),
             Wall(Rectangle([-1, 1], [2, 2]), name="t")]  # fmt: skip
    dom = Domain([0.0, -1.0], [1.0, 2.0], periodic=(True, False))
    model = schemes["plain"](fluid, dom, walls=walls, c0=10.0, nu=0.1)
    g = _ghost_values(model)
    b = model.ghosts.wall == 0
    np.testing.assert_allclose(g["u_visc"][b, 1], -0.3, atol=1e-10)
    np.testing.assert_allclose(g["u_visc"][~b, 1], 0.3, atol=1e-10)


def test_moving_body_carries_its_ghosts_and_its_acceleration_enters_the_pressure():
    a = 0.4
    cyl = Wall(Circle([0.5, 0.5], 0.15), motion=Motion.constant_acceleration((a, 0.0), (0.5, 0.5)),
               name="cyl")  # fmt: skip
    tank = Wall(Rectangle([0.0, 0.0], [1.0, 1.0]), solid="outside", name="tank")
    from sphvortex.sph import fill

    lat = fill(Rectangle([0.0, 0.0], [1.0, 1.0]), 1.0 / 24, bodies=[cyl.body])
    fluid = Particles(lat.x, lat.volume)
    model = schemes["delta"](fluid, Domain([-1, -1], [2, 2]), walls=[tank, cyl], c0=10.0, nu=0.01)
    gl = model.ghosts
    x0 = gl.positions(0.0).copy()
    t = 0.5
    g = _ghost_values(model, t)
    c = gl.wall == 1
    np.testing.assert_allclose(g["x"][c] - x0[c], np.tile([0.5 * a * t * t, 0.0], (c.sum(), 1)),
                               atol=1e-14)  # fmt: skip
    np.testing.assert_allclose(gl.ub[c], np.tile([a * t, 0.0], (c.sum(), 1)))
    # fluid at rest, p = 0: dp/dn = -rho a.n, p_g = p* + 2 d rho a.n (front pushes, back pulls)
    expect = 2.0 * gl.depth[c] * model.eos.rho0 * a * gl.normal[c, 0]
    np.testing.assert_allclose(g["p"][c], expect, rtol=0.02, atol=1e-3 * a * gl.depth.max())
    # divergence mirror of a fluid at rest: u_g.n = 2 u_b.n
    un = np.sum(g["u"][c] * gl.normal[c], axis=1)
    np.testing.assert_allclose(un, 2 * a * t * gl.normal[c, 0], atol=1e-12)


def test_static_loads_equal_the_weight_of_the_water():
    model = _tank()
    d = model.diagnostics(0.0)
    weight = float(np.sum(model.state["m"])) * G
    assert d["tank_fy"] == pytest.approx(-weight, rel=0.01)
    assert abs(d["tank_fx"]) < 1e-12 * weight
    assert d["tank_fy_pressure"] == pytest.approx(d["tank_fy"], rel=1e-12)
    assert d["tank_fy_viscous"] == 0.0  # fluid at rest
    assert d["n_in_walls"] == 0 and d["n_ghosts"] == len(model.ghosts)


@pytest.mark.parametrize("scheme", sorted(schemes))
def test_every_scheme_keeps_still_water_still(scheme):
    model = _tank(nx=12, scheme=scheme)
    t = 0.0
    for k in range(40):
        dt = 1.5 * model.stable_dt(t)
        model.step(t, dt, k)
        t += dt
        assert model.check_finite() is None
    d = model.diagnostics(t)
    # a few sound-crossing times of H/c0 = 0.1
    assert t > 0.3
    assert d["max_u"] < 0.03 * math.sqrt(G)
    p = model.eos.pressure(model.state["rho"])
    err = np.abs(p - G * (1 - model.state["x"][:, 1]))
    deep = model.state["x"][:, 1] < 1.0 - model.rc
    assert np.max(err[deep]) < 0.03 * G
    # delta-plus has no free-surface treatment: its shifting lifts the top
    # rows (8% of rho g H here), the other variants keep them
    if scheme != "delta-plus":
        assert np.max(err) < 0.03 * G


def test_wall_results_do_not_depend_on_thread_count(on_threads):
    def run():
        model = _channel(top=(1.0, 0.0), gravity=[0.1, 0.0])
        for k in range(3):
            model.step(k * 2e-3, 2e-3, k)
        return model.state, model.diagnostics(6e-3)

    out = [on_threads(n, run) for n in (1, 2)]
    for key in ("x", "u", "rho"):
        np.testing.assert_array_equal(out[0][0][key], out[1][0][key], err_msg=key)
    assert out[0][1]["top_fx"] == out[1][1]["top_fx"]


@pytest.mark.parametrize("scheme", sorted(schemes))
def test_pair_cache_off_gives_the_same_bits_with_walls(scheme):
    # above pair_cache_max the momentum and load passes recompute the kernel
    # factors (the 1 KB/particle memory target): same expression, same bits
    out = []
    for cache_max in (10**9, 0):
        model = _channel(top=(1.0, 0.0), gravity=[0.1, 0.0], scheme=scheme,
                         pair_cache_max=cache_max)  # fmt: skip
        for k in range(3):
            model.step(k * 2e-3, 2e-3, k)
        out.append((model.state, model.diagnostics(6e-3)))
    for key in ("x", "u", "rho"):
        np.testing.assert_array_equal(out[0][0][key], out[1][0][key], err_msg=key)
    for key in ("top_fx", "top_fy", "bottom_fx", "top_fx_viscous"):
        assert out[0][1][key] == out[1][1][key], key


def test_symplectic_integrator_with_walls():
    lat = box_lattice([0.0, 0.0], [1.0, 1.0], 1.0 / 12)
    fluid = Particles(lat.x, lat.volume, p=G * (1.0 - lat.x[:, 1]))
    tank = Wall(Rectangle([0.0, 0.0], [1.0, 1.3]), solid="outside", name="")
    model = schemes["delta"](fluid, Domain([-1, -1], [2, 3]), "verlet", walls=[tank], c0=10.0,
                             nu=0.01, gravity=[0.0, -G])  # fmt: skip
    t = 0.0
    for k in range(30):
        dt = model.stable_dt(t)
        model.step(t, dt, k)
        t += dt
    d = model.diagnostics(t)
    assert d["max_u"] < 0.03 and "fy" in d


def test_leaking_wall_stops_the_run():
    model = _tank(nx=12)
    x = model.state["x"].copy()
    x[5, 1] = -0.5
    model.state["x"] = x
    with pytest.raises(SimulationError, match="entered a solid wall"):
        model.check_finite()


def test_bad_walls_are_config_errors():
    with pytest.raises(ConfigError) as info:
        Wall(Circle([0, 0], 1.0), solid="both")
    assert info.value.parameter == "solid"
    with pytest.raises(ConfigError) as info:
        Wall(Circle([0, 0], 1.0), slip="partial")
    assert info.value.parameter == "slip"
    with pytest.raises(ConfigError) as info:
        Wall(Circle([0, 0], 1.0), surface_velocity=(1.0, 2.0, 3.0))
    assert info.value.parameter == "surface_velocity"
    with pytest.raises(ConfigError) as info:
        _tank(walls=[Wall(Circle([0.5, 0.5], 0.3), name="a")])  # fluid inside the solid
    assert info.value.parameter == "walls"
    two = [Wall(Rectangle([0, 0], [1, 1.3]), solid="outside", name="x")] * 2
    with pytest.raises(ConfigError, match="distinct"):
        _tank(walls=two)


def test_shift_correction_carries_a_linear_shear_exactly_up_to_the_walls():
    # u = (g y, 0) between a wall at rest (y = 0) and one sliding at g (y = 1): the ghosts'
    # no-slip velocities continue the line, so the MLS gradient is exact everywhere and a
    # particle shifted by dr gets u = g (y + dr_y) to round-off, first rows included
    g = 0.7
    model = _channel(u=lambda x: np.column_stack([g * x[:, 1], 0.0 * x[:, 1]]), top=(g, 0.0),
                     scheme="delta-plus", shift_correction=True)  # fmt: skip
    x = model.state["x"].copy()
    dr = np.random.default_rng(5).uniform(-0.05, 0.05, x.shape) * model.dx
    model._carry_with_shift(0.0, dr)
    np.testing.assert_allclose(model.state["u"][:, 0], g * (x[:, 1] + dr[:, 1]), atol=1e-12)
    np.testing.assert_allclose(model.state["u"][:, 1], 0.0, atol=1e-12)
    np.testing.assert_allclose(model.state["rho"], model.eos.rho0, atol=1e-12)
    # off by default, and refused by a scheme without shifting
    assert schemes["delta-plus"].parameters["shift_correction"] is False
    with pytest.raises(ConfigError):
        _channel(scheme="delta", shift_correction=True)
