"""SPH open boundaries: inflow and outflow buffers (Federico et al. 2012)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import sphvortex as sv
from sphvortex.cli import main
from sphvortex.core.geometry import Rectangle
from sphvortex.errors import ConfigError
from sphvortex.io.hdf5 import read_snapshot, write_snapshot
from sphvortex.sph import Domain, Particles, box_lattice, schemes
from sphvortex.sph.ghosts import Wall
from sphvortex.sph.open_boundaries import InflowBuffer, OutflowBuffer

CFG = {
    "nx": 8,
    "acoustics": "non-reflecting",
    "length": 1.0,
    "re": 100.0,
    "mach": 0.1,
    "ramp": 0.0,
    "outflow_velocity": "extrapolated",
    "integrator": "rk4",
    "scheme": "delta",
}


def _case_model(**over):
    return sv.cases["sph-channel-flow"]().build({**CFG, **over})


def _run(model, steps, t=0.0, k0=0, dt=None):
    dt = dt or model.stable_dt(0.0)
    for k in range(k0, k0 + steps):
        model.step(t, dt, k)
        t += dt
    return t


def _all(model):
    """Fluid and buffer arrays joined."""
    groups = [model.state, *(b.p for b in model._open)]
    return {k: np.concatenate([g[k] for g in groups]) for k in ("x", "m", "id")}


def _is_serial_order(state) -> bool:
    okey, ids = state["okey"], state["id"]
    return bool(np.all((np.diff(okey) > 0) | ((np.diff(okey) == 0) & (np.diff(ids) > 0))))


def test_fluid_stays_in_the_order_key_through_transfers():
    # the invariant the domain decomposition keeps the serial sums with
    from sphvortex.sph.decomposition import NEW_KEY

    model = _case_model()
    t = 0.0
    dt = model.stable_dt(0.0)
    joined = 0
    for k in range(1, 121):  # step 0 would reorder at once
        model.step(t, dt, k)
        t += dt
        assert _is_serial_order(model.state), f"step {k}"
        joined = max(joined, int(np.count_nonzero(model.state["okey"] == NEW_KEY)))
        if k == 60:
            model.reorder()
            assert not np.any(model.state["okey"] == NEW_KEY) and _is_serial_order(model.state)
    assert joined > 20  # particles did enter from the inflow between reorders


def _csr(rows):
    offsets = np.concatenate([[0], np.cumsum([len(r) for r in rows])])
    return offsets, np.concatenate([np.asarray(r, dtype=np.int64) for r in rows])


def _pairs_within(x, xs, rc, offsets, indices):
    """Per target, the set of sources of a CSR list closer than ``rc``."""
    out = []
    for i in range(len(x)):
        j = indices[offsets[i] : offsets[i + 1]]
        r2 = np.sum((xs[j] - x[i]) ** 2, axis=1)
        out.append(frozenset(j[r2 < rc * rc].tolist()))
    return out


def test_patched_wall_pair_list_holds_every_pair_of_a_full_search():
    # open boundaries change the sets at nearly every step: the wall pair list
    # is patched near the change instead of searched again (WallPairList)
    from scipy.spatial import cKDTree

    model = _case_model()
    wl = model._wl
    t, dt = 0.0, model.stable_dt(0.0)
    for k in range(1, 81):
        model.step(t, dt, k)
        t += dt
        model.rhs(t, model.state)
        src = model._cache[6]
        x, xs = model.state["x"], src["x"]
        got = _pairs_within(x, xs, model.rc, src["offsets"], src["indices"])
        # candidates a little wider, then the list's own test r^2 < rc^2
        cand = cKDTree(xs).query_ball_point(x, model.rc * (1.0 + 1e-9))
        want = _pairs_within(x, xs, model.rc, *_csr(cand))
        assert got == want, f"step {k}"
        rows = src["indices"]
        for i in range(len(x)):
            row = rows[src["offsets"][i] : src["offsets"][i + 1]]
            assert np.all(np.diff(row) > 0), "rows are sorted by source index"
    # the sets changed and the list was patched (11 times here; 21 full searches,
    # when particles moved skin/2) at steps the comparison above covered
    assert wl.patches >= 5, (wl.patches, wl.builds)


@pytest.mark.parametrize("length", [4.0, 2.6])
def test_wall_pair_list_patches_on_a_periodic_domain(length):
    # random moves and changes of sets, every row against a minimum-image search; at
    # length 2.6 the wider patch search would be ambiguous (2 (rc + 2 skin) = 3 > 2.6):
    # the list must rebuild instead of failing
    from sphvortex.sph.pair_lists import WallPairList

    rng = np.random.default_rng(3)
    rc, skin = 1.0 if length < 3 else 0.5, 0.25
    dom = Domain(lower=(0.0, 0.0), upper=(length, 3.0), periodic=(True, False))
    wl = WallPairList(rc, skin * rc, dom)
    x = rng.uniform((0.0, 0.0), (length, 3.0), (300, 2))
    ids = np.arange(300)
    next_id = 300
    for step in range(40):
        x = dom.wrap(x + rng.normal(0.0, 0.02 * rc, x.shape))
        if step % 3 == 0:
            # three particles leave, two are created
            keep = np.ones(len(x), dtype=bool)
            keep[rng.choice(len(x), 3, replace=False)] = False
            x, ids = x[keep], ids[keep]
            x = np.vstack([x, rng.uniform((0.0, 0.0), (length, 3.0), (2, 2))])
            ids = np.concatenate([ids, [next_id, next_id + 1]])
            next_id += 2
        buf = rng.uniform((0.0, 2.5), (length, 3.0), (10, 2))
        xs = np.vstack([x, buf])
        skey = np.concatenate([ids, np.full(len(buf), -1)])
        off, idx = wl.get(x, xs, ids, skey)
        for i in range(len(x)):
            row = idx[off[i] : off[i + 1]]
            assert np.all(np.diff(row) > 0)
            d = xs[row] - x[i]
            d[:, 0] -= length * np.round(d[:, 0] / length)
            got = set(row[np.sum(d * d, axis=1) < rc * rc].tolist())
            d = xs - x[i]
            d[:, 0] -= length * np.round(d[:, 0] / length)
            want = set(np.flatnonzero(np.sum(d * d, axis=1) < rc * rc).tolist())
            assert got == want, (step, i)
    if length < 3:
        assert wl.patches == 0
    else:
        assert wl.patches >= 10


def test_patching_the_wall_pair_list_changes_no_bit():
    rows = []
    for patching in (True, False):
        model = _case_model()
        model._wl.patching = patching
        t, dt = 0.0, model.stable_dt(0.0)
        for k in range(1, 61):
            model.step(t, dt, k)
            t += dt
        rows.append((model.diagnostics(t), {k: v.copy() for k, v in model.state.items()}))
    (d1, s1), (d2, s2) = rows
    assert d1 == d2
    assert all(np.array_equal(s1[k], s2[k]) for k in s1)


def _two_stream_channel(slow_fluid: bool, **outflow):
    """A unit channel fed by two inflows, U below mid-height and 0.55 U above.

    ``slow_fluid`` starts the fluid with the same two speeds (else all at U);
    ``outflow`` are the :class:`OutflowBuffer`'s options.
    """
    H, U, dx, L = 1.0, 1.0, 1.0 / 8, 1.0
    lat = box_lattice([0.0, 0.0], [L, H], dx)
    u0 = np.zeros_like(lat.x)
    u0[:, 0] = np.where(slow_fluid & (lat.x[:, 1] > 0.5 * H), 0.55 * U, U)
    fluid = Particles(lat.x, lat.volume, u=u0, p=np.zeros(len(lat.x)))
    domain, walls = sv.cases["sph-channel-flow"].channel(L, H, dx)
    bounds = [
        InflowBuffer(0.0, (0.0, 0.5 * H), (U, 0.0), name="fast"),
        InflowBuffer(0.0, (0.5 * H, H), (0.55 * U, 0.0), name="slow"),
        OutflowBuffer(L, (0.0, H), name="outflow", **outflow),
    ]
    return schemes["delta"](
        fluid, domain, "rk4", walls=walls,
        ghost_lattice=("square", dx, (0.0, 0.0)), open_boundaries=bounds,
        c0=10.0, rho0=1.0, nu=0.01,
    )  # fmt: skip


def test_two_inflows_keep_the_order_key():
    # layers of two inflows at different speeds cross on different steps, so their
    # creation ids interleave: the created particles must still come last by id
    model = _two_stream_channel(slow_fluid=False, velocity="extrapolated")
    t, dt = 0.0, model.stable_dt(0.0)
    for k in range(1, 80):
        model.step(t, dt, k)
        t += dt
        assert _is_serial_order(model.state), f"step {k}"
    d = model.diagnostics(t)
    assert d["fast_n_in"] > d["slow_n_in"] > 0


def test_mass_bookkeeping_and_creation_ids():
    model = _case_model()
    a0 = _all(model)
    m0, mf0 = float(np.sum(a0["m"])), float(np.sum(model.state["m"]))
    next0 = model.ids.next_id
    _run(model, 120)
    model.reorder()
    d = model.diagnostics(0.0)
    assert d["n_created"] > 100 and d["n_removed"] > 50
    created = d["inflow_mass_created"]
    removed = d["outflow_mass_removed"]
    a = _all(model)
    # total mass changes by created - removed, fluid mass by entered - left, to round-off
    assert abs(float(np.sum(a["m"])) - m0 - (created - removed)) <= 1e-12 * m0
    dm_fluid = float(np.sum(model.state["m"])) - mf0
    assert abs(dm_fluid - (d["inflow_mass_in"] - d["outflow_mass_out"])) <= 1e-12 * m0
    assert d["n_lost"] == 0 and d["n_outside"] == 0
    assert len(a["id"]) == len(a0["id"]) + d["n_created"] - d["n_removed"]
    ids = a["id"]
    assert np.unique(ids).size == ids.size
    assert ids.max() == model.ids.next_id - 1 and model.ids.next_id == next0 + d["n_created"]
    # creation order: a later layer (larger ids) lies upstream of an earlier one,
    # in the fluid (reordered) and in the buffer alike
    rows = len(model._open[0].rows)
    late = ids >= len(a0["id"]) - rows * model._open[0].layers
    layer = (ids[late] - ids[late].min()) // rows
    xs = a["x"][late, 0]
    mean_x = np.array([xs[layer == k].mean() for k in np.unique(layer)])
    assert mean_x.size > 15
    assert np.all(np.diff(mean_x) < -0.9 * model.dx)
    # layers enter at U: the newest layer is within one spacing of the buffer's back
    assert xs[layer == layer.max()].min() < -model._open[0].depth + model.dx + 1e-12


def test_steady_channel_flux_balance_and_uniform_velocity(tmp_path):
    out = tmp_path / "run"
    argv = ["run", "sph-channel-flow", "-q", "-d", str(out), "--nx", "10", "--length", "1"]
    argv += ["--ramp", "1", "--tf", "4"]
    assert main(argv) == 0
    figs = {f["name"]: f for f in json.loads((out / "summary.json").read_text())["figures"]}
    ratio = figs["mass_flux_ratio"]["value"]
    assert abs(ratio - 1.0) < 0.01, ratio
    assert abs(figs["mass_flux_in"]["value"] - 1.0) < 0.01
    assert figs["velocity_deviation"]["value"] < 0.03
    assert figs["particles_lost"]["value"] == 0.0
    d = sv.RunDir(out).diagnostics()
    assert d["n_removed"][-1] > 0
    # the buffers are snapshot groups of their own
    _, groups = sv.RunDir(out).read(sv.RunDir(out).snapshots()[-1])
    assert {"fluid", "ghosts", "inflow", "outflow"} <= set(groups)
    assert len(groups["inflow"]["x"]) == 40 and len(groups["outflow"]["x"]) > 0


def test_restart_with_creation_and_removal_is_bit_identical(tmp_path):
    ref = _case_model(ramp=0.3)
    dt = ref.stable_dt(0.0)
    _run(ref, 120, dt=dt)
    first = _case_model(ramp=0.3)
    t = _run(first, 60, dt=dt)
    d = first.diagnostics(t)
    assert d["n_created"] > 0 and d["n_removed"] > 0
    path = tmp_path / "ckpt.h5"
    write_snapshot(path, {"model": first.checkpoint_state()}, {"t": t})
    _, groups = read_snapshot(path)
    again = _case_model(ramp=0.3)
    again.restore_state(groups["model"])
    _run(again, 60, t=t, k0=60, dt=dt)
    assert again.diagnostics(t)["n_removed"] > d["n_removed"]
    for key in ("x", "u", "rho", "m", "id"):
        np.testing.assert_array_equal(again.state[key], ref.state[key], err_msg=key)
        for b, c in zip(again._open, ref._open, strict=True):
            np.testing.assert_array_equal(b.p[key], c.p[key], err_msg=f"{b.name} {key}")
    assert again.ids.next_id == ref.ids.next_id
    assert again.diagnostics(0.0) == ref.diagnostics(0.0)


def _parts(H=1.0, L=1.0, dx=0.125):
    lat = box_lattice([0.0, 0.0], [L, H], dx)
    fluid = Particles(lat.x, lat.volume, u=(1.0, 0.0))
    walls = [
        Wall(Rectangle([-3, -H], [L + 3, 0.0]), slip="free-slip", name="bottom"),
        Wall(Rectangle([-3, H], [L + 3, 2 * H]), slip="free-slip", name="top"),
    ]
    return fluid, walls, Domain([-2.0, -H], [L + 2.0, 2 * H])


def _build(bounds, domain=None):
    fluid, walls, dom = _parts()
    return schemes["delta"](
        fluid,
        domain or dom,
        walls=walls,
        ghost_lattice=("square", 0.125, (0.0, 0.0)),
        open_boundaries=bounds,
        c0=10.0,
    )


@pytest.mark.parametrize(
    "make, parameter, allowed",
    [
        (lambda: [InflowBuffer(0.0, (0, 1), (-1.0, 0.0))], "velocity", "allowed: +u_x > 0"),
        (lambda: [InflowBuffer(0.0, (0, 1), (0.0, 1.0))], "velocity", "allowed: +u_x > 0"),
        (lambda: [InflowBuffer(0.0, (-0.5, 1), (1.0, 0.0))], "span", "between the walls"),
        (lambda: [OutflowBuffer(1.0, (0, 1.5))], "span", "between the walls"),
        (lambda: [InflowBuffer(0.5, (0, 1), (1.0, 0.0))], "open_boundaries", "inner side"),
        (lambda: [InflowBuffer(0.0, (0, 1), (1.0, 0.0), depth=0.1)], "depth", ">= the kernel"),
        (lambda: [OutflowBuffer(1.0, (0, 1), side="up")], "side", "lower, upper"),
        (lambda: [OutflowBuffer(1.0, (0, 1), velocity="zero")], "velocity", "frozen, extrapol"),
        (lambda: [InflowBuffer(0.0, (1, 0), (1.0, 0.0))], "span", "lo < hi"),
        (lambda: ["inflow"], "open_boundaries", "InflowBuffer or OutflowBuffer"),
        (lambda: [OutflowBuffer(1.0, (0, 1), acoustics="absorbing")], "acoustics", "non-refl"),
        (
            lambda: [OutflowBuffer(1.0, (0, 1), acoustics="non-reflecting")],
            "reference_velocity",
            "needs U_ref",
        ),
        (
            lambda: [
                OutflowBuffer(
                    1.0,
                    (0, 1),
                    acoustics="non-reflecting",
                    velocity="frozen",
                    reference_velocity=1.0,
                )
            ],
            "velocity",
            "extrapolated",
        ),
    ],
)
def test_bad_open_boundaries_are_rejected(make, parameter, allowed):
    with pytest.raises(ConfigError) as exc:
        _build(make())
    assert exc.value.parameter == parameter
    assert allowed in str(exc.value)


def test_buffer_outside_the_domain_and_outward_ramp_are_rejected():
    with pytest.raises(ConfigError) as exc:
        _build([OutflowBuffer(1.0, (0, 1))], domain=Domain([-2.0, -1.0], [1.2, 2.0]))
    assert exc.value.parameter == "domain" and "[1, 1.5]" in str(exc.value)
    # a velocity law that turns outward is stopped when it does
    model = _build([InflowBuffer(0.0, (0, 1), lambda t: (1.0 - 100.0 * t, 0.0))])
    with pytest.raises(ConfigError) as exc:
        _run(model, 2, dt=0.01)
    assert exc.value.parameter == "velocity" and "+u_x >= 0" in str(exc.value)


def test_cli_restart_and_vtk_with_changing_particle_counts(tmp_path):
    """Checkpoint files, restart and VTK through the run machinery, counts changing."""
    base = ["run", "sph-channel-flow", "-q", "--nx", "8", "--length", "1", "--ramp", "0.3"]
    base += ["--tf", "1.2", "--output-dt", "0.4"]
    ref, part = tmp_path / "ref", tmp_path / "part"
    assert main([*base, "-d", str(ref), "--vtk"]) == 0
    assert main([*base, "-d", str(part), "--max-steps", "40"]) == 0
    assert main([*base, "-d", str(part), "--restart", "latest", "--max-steps", "10000"]) == 0
    a, b = sv.RunDir(ref), sv.RunDir(part)
    (ta, ga), (tb, gb) = a.read(a.snapshots()[-1]), b.read(b.snapshots()[-1])
    assert float(ta["t"]) == float(tb["t"]) == 1.2
    for g in ("fluid", "inflow", "outflow"):
        for k in ga[g]:
            np.testing.assert_array_equal(np.asarray(gb[g][k]), np.asarray(ga[g][k]), f"{g} {k}")
    d = a.diagnostics()
    assert d["n_removed"][-1] > 0 and d["n_created"][-1] > 0
    vtu = sorted((ref / "vtk").glob("*_outflow.vtu"))
    assert vtu and vtu[-1].stat().st_size > 1000


def test_open_boundaries_without_walls_periodic_across():
    """The buffers alone (no ghosts), periodic across the opening: uniform flow from rest."""
    H, L = 1.2, 1.0
    lat = box_lattice([0.0, 0.0], [L, H], 0.1)
    domain = Domain([-1.0, 0.0], [2.0, H], periodic=(False, True))

    def ramp(t):
        return (np.sin(0.5 * np.pi * min(t, 1.0)) ** 2, 0.0)

    bounds = [InflowBuffer(0.0, (0.0, H), ramp), OutflowBuffer(L, (0.0, H))]
    model = schemes["delta"](
        Particles(lat.x, lat.volume), domain, open_boundaries=bounds, c0=10.0, nu=0.01
    )
    dt = model.stable_dt(0.0)
    _run(model, 300, dt=dt)
    d = model.diagnostics(300 * dt)
    assert d["n_lost"] == 0 and d["n_removed"] > 300
    assert abs(d["mass_out"] / d["mass_in"] - 1.0) < 0.01
    # measured 6e-4 at t = 4
    assert np.max(np.abs(model.state["u"] - [1.0, 0.0])) < 0.01


# the upstream pulse (through the inflow) is the slow suite's; both are validation records
@pytest.mark.parametrize(
    "direction", ["downstream", pytest.param("upstream", marks=pytest.mark.slow)]
)
def test_pulse_leaves_through_the_non_reflecting_boundaries(tmp_path, direction):
    # measured at nx = 20, L = 4: 0.018 through the outflow, 0.020 through the inflow;
    # reflecting boundaries return 0.56 and 0.63 in the same window
    out = tmp_path / direction
    argv = ["run", "sph-acoustic-pulse", "-q", "-d", str(out), "--direction", direction]
    assert main([*argv, "--threads", "1"]) == 0
    figs = {f["name"]: f for f in json.loads((out / "summary.json").read_text())["figures"]}
    assert figs["reflection_coefficient"]["value"] < 0.05
    assert figs["particles_lost"]["value"] == 0.0


@pytest.mark.slow
def test_reflecting_outflow_returns_the_pulse(tmp_path):
    out = tmp_path / "r"
    argv = ["run", "sph-acoustic-pulse", "-q", "-d", str(out), "--acoustics", "reflecting"]
    assert main([*argv, "--threads", "1"]) == 0
    figs = {f["name"]: f for f in json.loads((out / "summary.json").read_text())["figures"]}
    assert figs["reflection_coefficient"]["value"] > 0.3


def test_non_reflecting_channel_has_no_acoustic_mode(tmp_path):
    # the reflecting buffers leave the channel's quarter-wave mode ringing at 1-2 % of U
    # (test above); the non-reflecting ones let it out: 6e-6 at nx = 20, L = 2
    runs = {}
    for ac in ("non-reflecting", "reflecting"):
        out = tmp_path / ac
        argv = ["run", "sph-channel-flow", "-q", "-d", str(out), "--nx", "10", "--length", "1"]
        argv += ["--ramp", "1", "--tf", "4", "--acoustics", ac, "--threads", "1"]
        assert main(argv) == 0
        figs = json.loads((out / "summary.json").read_text())["figures"]
        runs[ac] = {f["name"]: f["value"] for f in figs}
    assert runs["non-reflecting"]["velocity_deviation"] < 1e-3
    assert runs["reflecting"]["velocity_deviation"] > 5e-3
    assert abs(runs["non-reflecting"]["mass_flux_ratio"] - 1.0) < 0.01


def _hex_channel(L=1.0, H=1.0, dx=0.1):
    """A free-slip channel on the hex lattice, fed by a hex inflow at x = 0."""
    lat = box_lattice([0.0, 0.0], [L, H], dx, kind="hex")
    fluid = Particles(lat.x, lat.volume, u=(1.0, 0.0))
    walls = [
        Wall(Rectangle([-3, -H], [L + 3, 0.0]), slip="free-slip", name="bottom"),
        Wall(Rectangle([-3, H], [L + 3, 2 * H]), slip="free-slip", name="top"),
    ]
    cell = sv.sph.lattice.hex_cell((0.0, 0.0), (L, H), dx)
    inflow = InflowBuffer(0.0, (0.0, H), (1.0, 0.0), name="inflow", lattice="hex")
    outflow = OutflowBuffer(L, (0.0, H), name="outflow", lattice="hex")
    model = schemes["delta"](
        fluid, Domain([-2.0, -H], [L + 2.0, 2 * H]), walls=walls,
        ghost_lattice=("hex", cell, (0.0, 0.0)), open_boundaries=[inflow, outflow], c0=10.0,
    )  # fmt: skip
    return model, lat, cell


def _hex_defects(x, a):
    """Points whose nearest neighbour is not at the hex spacing ``a`` (to 1e-9 a)."""
    from scipy.spatial import cKDTree

    d, _ = cKDTree(x).query(x, k=2)
    return int(np.count_nonzero(np.abs(d[:, 1] - a) > 1e-9 * a))


def test_a_hex_inflow_continues_the_fluids_lattice():
    model, lat, (ax, ay) = _hex_channel()
    inflow = model._open[0]
    # the buffer's layers are every other row, a/2 apart, the fluid's rows
    assert inflow.step == pytest.approx(0.5 * ax, rel=1e-12)
    assert np.allclose(np.unique(lat.x[:, 1]), inflow.rows)
    joined = np.concatenate([model.state["x"], inflow.p["x"]])
    band = joined[(joined[:, 0] > -inflow.depth + ax) & (joined[:, 0] < 0.5)]
    assert _hex_defects(band, ax) == 0
    # new layers keep it a lattice: each crossing of a/2 adds one of the other parity
    _run(model, 60, dt=0.25 * ax / 1.0 / 10.0)
    b = inflow.p["x"]
    rows = np.rint(b[:, 1] / ay - 0.5).astype(int) % 2
    cols = np.unique(np.round(b[:, 0], 9))
    parity = []
    for xs in cols:
        p = np.unique(rows[np.isclose(b[:, 0], xs)])
        assert p.size == 1
        parity.append(int(p[0]))
    assert np.all(np.diff(parity) != 0)  # the layers alternate
    assert np.allclose(np.diff(cols), 0.5 * ax, rtol=1e-6)
    assert inflow.counts["n_created"] > 0


def test_a_hex_inflow_creates_the_mass_flux_it_prescribes():
    model, _, _ = _hex_channel()
    t = _run(model, 200)
    d = model.diagnostics(t)
    # rho0 U H t, to the one layer (of half the rows) being created at any time
    layer_mass = 0.5 * len(model._open[0].rows) * model._open[0].m_new
    assert abs(d["inflow_mass_in"] - 1.0 * 1.0 * t) < layer_mass + 1e-12
    assert d["n_lost"] == 0


def test_a_hex_buffer_across_y_is_refused():
    with pytest.raises(ConfigError, match="lattice"):
        InflowBuffer(0.0, (0.0, 1.0), (0.0, 1.0), axis=1, lattice="hex")


@pytest.mark.parametrize("acoustics", ["reflecting", "non-reflecting"])
@pytest.mark.parametrize("velocity", ["extrapolated", "profile"])
def test_a_profile_outflow_keeps_the_shear_the_section_mean_erases(velocity, acoustics):
    """A two-speed stream through the outflow: ``profile`` keeps both speeds in the buffer.

    The section mean gives every buffer particle one velocity; a wake (slow
    core, fast sides) is then sped up at the plane, which lowers the
    pressure upstream. ``profile`` takes the mean at each particle's height.
    """
    H = 1.0
    model = _two_stream_channel(
        slow_fluid=True, velocity=velocity, acoustics=acoustics,
        reference_velocity=0.775 if acoustics == "non-reflecting" else None,
    )  # fmt: skip
    t, dt = 0.0, model.stable_dt(0.0)
    for k in range(1, 30):
        model.step(t, dt, k)
        t += dt
    out = next(b for b in model._open if b.name == "outflow")
    assert len(out) > 0
    y, u = out.p["x"][:, 1], out.p["u"][:, 0]
    jump = float(np.mean(u[y < 0.3 * H]) - np.mean(u[y > 0.7 * H]))
    if velocity == "profile":
        # most of the 0.45 U between the streams survives the plane
        assert jump > 0.3, jump
    else:
        assert np.ptp(u) == 0.0
    assert np.all(np.isfinite(out.p["rho"])) and np.all(out.p["rho"] > 0.0)
