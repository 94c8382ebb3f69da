"""The regularized point-vortex model (2-32) in the plane and in the disk (2-35).

Exact solutions (co-rotating pair, vortex and its image), the Hamiltonian
structure (velocity = symplectic gradient of H, finite differences), the
invariants and their RK4 convergence, impermeability of the wall, and
thread-count independence.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphvortex import ConfigError, SimulationError
from sphvortex.core.vortex_cores import cores
from sphvortex.meanfield import point_vortex as pv
from sphvortex.meanfield.point_vortex import PointVortex, ring_patch

CORES = sorted(cores)


def _cloud(n=40, seed=3, radius=0.6, signed=True):
    rng = np.random.default_rng(seed)
    r = radius * np.sqrt(rng.uniform(0.0, 1.0, n))
    th = rng.uniform(0.0, 2.0 * np.pi, n)
    x = np.column_stack((r * np.cos(th), r * np.sin(th)))
    g = rng.normal(0.5 if signed else 1.0, 1.0 if signed else 0.1, n) / n
    return x, g


def _integrate(model, tf, nsteps):
    dt = tf / nsteps
    rows = [model.diagnostics(0.0)]
    for k in range(nsteps):
        model.step(k * dt, dt, k)
        rows.append(model.diagnostics((k + 1) * dt))
    return {key: np.array([r[key] for r in rows]) for key in rows[0]}


def _drift(d, key):
    return float(np.max(np.abs(d[key] - d[key][0])))


# ---- exact solutions ------------------------------------------------------------
@pytest.mark.parametrize("eps", [0.0, 0.3])
def test_corotating_pair_rotates_at_exact_rate(eps):
    # G1 = G2 = 1 at d = 1: Omega = (G1 + G2) q(d/eps) / (2 pi d^2) (0.318310 for eps = 0)
    m = PointVortex(core="gaussian-2", eps=eps)
    m.set_particles([[-0.5, 0.0], [0.5, 0.0]], [1.0, 1.0])
    q = 1.0 if eps == 0 else float(cores["gaussian-2"].q(np.array([1.0]), eps)[0])
    omega = 2.0 * q / (2.0 * math.pi)
    if eps == 0:
        assert omega == pytest.approx(0.318310, abs=5e-7)
    tf = 2.0 * math.pi / omega / 4.0
    _integrate(m, tf, 200)
    exact = 0.5 * np.array([[-math.cos(omega * tf), -math.sin(omega * tf)]])
    exact = np.vstack((exact, -exact))
    assert np.max(np.abs(m.state["x"] - exact)) < 1e-9


@pytest.mark.parametrize("eps", [0.0, 0.1])
def test_vortex_in_disk_orbits_at_image_rate(eps):
    r0, radius = 0.6, 1.3
    m = PointVortex(core="gaussian-4", eps=eps, domain="disk", radius=radius)
    m.set_particles([[r0, 0.0]], 2.0)
    d = radius**2 - r0**2
    q = 1.0 if eps == 0 else float(cores["gaussian-4"].q(np.array([d / radius]), eps)[0])
    omega = 2.0 * q / (2.0 * math.pi * d)
    # the speed is that induced by the image -G at R^2/r0: G / (2 pi (R^2/r0 - r0))
    u = m.velocity()
    assert u[0, 1] == pytest.approx(q * 2.0 / (2.0 * math.pi * (radius**2 / r0 - r0)), rel=1e-14)
    tf = 1.0 / omega
    _integrate(m, tf, 100)
    assert np.allclose(m.state["x"][0], [r0 * math.cos(1.0), r0 * math.sin(1.0)], atol=1e-10)


# ---- Hamiltonian structure -------------------------------------------------------
@pytest.mark.parametrize("domain", ["plane", "disk"])
@pytest.mark.parametrize("name", CORES)
def test_velocity_is_symplectic_gradient_of_hamiltonian(name, domain):
    r"""Gamma_i u_i = (dH/dy_i, -dH/dx_i); in the disk this needs the Robin terms of H."""
    x, g = _cloud(12)
    m = PointVortex(core=name, eps=0.15, domain=domain, radius=0.9)
    m.set_particles(x, g)
    u = m.velocity()
    h = 1e-6
    for i in (0, 5, 11):
        grad = np.empty(2)
        for a in range(2):
            xp, xm = x.copy(), x.copy()
            xp[i, a] += h
            xm[i, a] -= h
            m.set_particles(xp, g)
            hp = m.hamiltonian()
            m.set_particles(xm, g)
            grad[a] = (hp - m.hamiltonian()) / (2.0 * h)
        expected = g[i] * np.array([-u[i, 1], u[i, 0]])
        np.testing.assert_allclose(grad, expected, rtol=1e-6, atol=1e-9)


def test_disk_wall_is_impermeable():
    # (2-35): u . n = 0 on |x| = R for every core, singular or regularized
    x, g = _cloud(30, radius=0.8)
    th = np.linspace(0.0, 2.0 * np.pi, 97)
    wall = np.column_stack((np.cos(th), np.sin(th)))
    for name in CORES:
        for eps in (0.0, 0.2):
            m = PointVortex(core=name, eps=eps, domain="disk", radius=1.0)
            m.set_particles(x, g)
            u = m.velocity_at(wall)
            assert np.max(np.abs(np.sum(u * wall, axis=1))) < 1e-13
            assert np.max(np.abs(u)) > 1e-2  # the tangential part is not zero


def test_robin_energy_of_single_vortex():
    # H = -1/2 G^2 G_eps(rho_00), rho_00 = (R^2 - r0^2)/R; singular: G^2 log(rho)/(4 pi)
    m = PointVortex(eps=0.0, domain="disk", radius=2.0)
    m.set_particles([[0.0, 1.2]], 3.0)
    rho = (4.0 - 1.44) / 2.0
    assert m.hamiltonian() == pytest.approx(9.0 * math.log(rho) / (4.0 * math.pi), rel=1e-14)


# ---- invariants ---------------------------------------------------------------------
@pytest.mark.parametrize("name", CORES)
def test_plane_invariants(name):
    x, g = _cloud(40)
    tf = 2.0
    drifts = []
    # dt = 0.25 and 0.125, a third and a sixth of the stable step: asymptotic, above round-off
    for nsteps in (8, 16):
        m = PointVortex(core=name, eps=0.1)
        m.set_particles(x, g)
        d = _integrate(m, tf, nsteps)
        assert set(m.invariants) == {
            "circulation",
            "impulse_x",
            "impulse_y",
            "angular_impulse",
            "hamiltonian",
        }
        assert _drift(d, "circulation") == 0.0
        # linear in x: conserved by RK4 to round-off (antisymmetric pair sums)
        assert _drift(d, "impulse_x") < 1e-14 and _drift(d, "impulse_y") < 1e-14
        drifts.append((_drift(d, "angular_impulse"), _drift(d, "hamiltonian")))
        assert np.ptp(d["moment_xx"]) > 1e-3  # the cloud does move
    (i1, h1), (i2, h2) = drifts
    assert i2 < 1e-6 and h2 < 1e-6
    # quadratic/nonlinear invariants: RK4 error O(dt^4) at least, ratio 16 when dt halves
    assert math.log2(i1 / i2) > 3.5 and math.log2(h1 / h2) > 3.5


def test_disk_invariants_and_robin_term():
    x, g = _cloud(30, radius=0.7, signed=False)
    tf = 3.0
    drifts = []
    for nsteps in (10, 20):
        m = PointVortex(core="gaussian-2", eps=0.05, domain="disk", radius=1.0)
        m.set_particles(x, g)
        d = _integrate(m, tf, nsteps)
        assert set(m.invariants) == {"circulation", "angular_impulse", "hamiltonian"}
        assert _drift(d, "circulation") == 0.0
        drifts.append((_drift(d, "angular_impulse"), _drift(d, "hamiltonian")))
    (i1, h1), (i2, h2) = drifts
    assert i2 < 1e-6 and h2 < 1e-6
    assert math.log2(i1 / i2) > 3.5 and math.log2(h1 / h2) > 3.5


def test_robin_term_is_needed_for_energy_conservation():
    # a dipole driven towards the wall: H_Omega is conserved, H without its
    # i = j (Robin, self-image) terms is not
    g = np.array([1.0, -1.0])
    m = PointVortex(core="gaussian-2", eps=0.02, domain="disk", radius=1.0)
    m.set_particles([[0.1, 0.1], [0.1, -0.1]], g)

    def robin(xx):
        rho = 1.0 - np.sum(xx * xx, axis=1)  # (R^2 - |x|^2)/R with R = 1
        return -0.5 * np.sum(g * g * cores["gaussian-2"].green(rho, 0.02))

    h0, r0 = m.hamiltonian(), robin(m.state["x"])
    d = _integrate(m, 1.0, 100)
    assert m.state["x"][0, 0] > 0.7  # it reached the wall
    assert _drift(d, "hamiltonian") < 1e-8
    change_without_robin = abs((m.hamiltonian() - robin(m.state["x"])) - (h0 - r0))
    assert change_without_robin > 0.1


def test_linear_impulse_not_conserved_in_disk():
    # an off-centre vortex orbits: P = G x turns with it; after a quarter orbit |dP| = sqrt(2) G r0
    r0 = 0.5
    m = PointVortex(domain="disk", radius=1.0)
    m.set_particles([[r0, 0.0]], 1.0)
    omega = 1.0 / (2.0 * math.pi * (1.0 - r0**2))
    d = _integrate(m, 0.5 * math.pi / omega, 50)
    dp = math.hypot(d["impulse_x"][-1] - d["impulse_x"][0], d["impulse_y"][-1] - d["impulse_y"][0])
    assert dp == pytest.approx(math.sqrt(2.0) * r0, rel=1e-6)
    assert "impulse_x" not in m.invariants
    assert _drift(d, "angular_impulse") < 1e-9


# ---- threads, set-up, errors ---------------------------------------------------------
@pytest.mark.parametrize("what", ["steps", "energy_and_dt"])
@pytest.mark.parametrize("domain", ["plane", "disk"])
def test_results_do_not_depend_on_thread_count(domain, what, on_threads):
    # 600^2 pairs: above SERIAL_PAIRS, so the prange kernels run
    x, g = _cloud(600, radius=0.8)
    assert len(x) ** 2 > pv.SERIAL_PAIRS

    def run():
        m = PointVortex(core="gaussian-2", eps=0.05, domain=domain)
        m.set_particles(x, g)
        if what == "steps":
            for k in range(2):
                m.step(0.01 * k, 0.01, k)
            return m.state["x"]
        return np.array([m.hamiltonian(), m.stable_dt(0.0)])

    assert np.array_equal(on_threads(1, run), on_threads(2, run))


@pytest.mark.parametrize("name", CORES)
def test_serial_and_parallel_kernels_agree_bitwise(name):
    # small problems take the serial loop: it must give the parallel loop's bits
    x, g = _cloud(200, radius=0.8)
    kind = cores[name].kind
    for radius in (0.0, 1.0):
        out = []
        for parallel in (False, True):
            u, e, r = np.empty_like(x), np.empty(len(x)), np.empty(len(x))
            pv._induced(kind, x, x, g, 0.05, radius, True, u, parallel=parallel)
            pv._pair_energy(kind, x, g, 0.05, radius, e, parallel=parallel)
            pv._rates(kind, x, g, 0.05, radius, r, parallel=parallel)
            out.append((u, e, r))
        for a, b in zip(*out, strict=True):
            assert np.array_equal(a, b)


def test_ring_patch_areas_and_moments():
    x, area = ring_patch(2.0, 0.1, center=(1.0, -1.0))
    assert area.sum() == pytest.approx(4.0 * math.pi, rel=1e-14)
    c = x - [1.0, -1.0]
    assert np.allclose(np.sum(area[:, None] * c, axis=0), 0.0, atol=1e-12)
    # second moment pi R^4 / 2 exact but for the central cell, relative (h/R)^4
    m2 = np.sum(area * np.sum(c * c, axis=1))
    assert abs(m2 / (math.pi * 2.0**4 / 2.0) - 1.0) < (0.1 / 2.0) ** 4


def test_stable_dt_with_coincident_singular_vortices():
    # a random walk starts from N coincident vortices: they exert no force on each other
    m = PointVortex(eps=0.0)
    m.set_particles(np.zeros((5, 2)), 0.2)
    assert np.array_equal(m.velocity(), np.zeros((5, 2)))
    assert m.stable_dt(0.0) == math.inf
    m.set_particles([[0.0, 0.0], [0.0, 0.0], [0.1, 0.0]], 1.0)
    # the pair orbit at distance 0.1 sets the rate: (1 + 1) / (2 pi 0.01)
    assert m.stable_dt(0.0) == pytest.approx(2.0 * math.pi * 0.01 / 2.0, rel=1e-14)


def test_vortex_leaving_the_disk_is_an_error():
    m = PointVortex(domain="disk", radius=1.0)
    m.set_particles([[0.999, 0.0]], 1.0)
    with pytest.raises(SimulationError, match="left the disk"):
        m.step(0.0, 50.0, 0)


@pytest.mark.parametrize(
    ("params", "parameter"),
    [
        ({"core": "lorentzian"}, "core"),
        ({"domain": "sphere"}, "domain"),
        ({"eps": -0.1}, "eps"),
        ({"eps": math.nan}, "eps"),
        ({"domain": "disk", "radius": 0.0}, "radius"),
        ({"viscosity": 1.0}, "viscosity"),
    ],
)
def test_bad_parameters_are_config_errors(params, parameter):
    with pytest.raises(ConfigError) as exc:
        PointVortex(**params)
    assert exc.value.parameter == parameter and "allowed" in str(exc.value)


def test_bad_particles_are_config_errors():
    m = PointVortex(domain="disk", radius=1.0)
    for args, parameter in (
        (([[1.0, 0.0]], 1.0), "x"),
        (([[0.1, 0.2, 0.3]], 1.0), "x"),
        (([[0.1, 0.0], [0.2, 0.0]], [1.0, 2.0, 3.0]), "gamma"),
        (([[0.1, 0.0], [0.2, 0.0]], 1.0, [3, 3]), "ids"),
        (([[0.1, 0.0]], 1.0, [-1]), "ids"),
    ):
        with pytest.raises(ConfigError) as exc:
            m.set_particles(*args)
        assert exc.value.parameter == parameter
    with pytest.raises(ConfigError, match="integrator"):
        PointVortex("verlet")
