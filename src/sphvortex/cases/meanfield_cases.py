r"""Mean-field cases of Section 2: Theorem 1, the SPH models and their Euler limit.

``meanfield-convergence``
    Theorem 1 and the limit :math:`\varepsilon \to 0` on the dry-bed dam
    break of the SPH model (2-22) (the Vlasov system (2-9) with
    :math:`\varphi = \delta_\varepsilon`), as one ensemble model.
``vlasov``
    A cloud of particles with a smooth pair potential, (2-9): energy and
    momentum conservation.
``sph-euler-1d``
    The SPH models (2-22) / (2-26) / (3-5) on the 1D dry-bed dam break
    against the exact rarefaction (Ritter 1892 for :math:`\alpha = 0`).

Units: the reservoir has length :math:`L = 1` and depth :math:`h_0 = 1`,
gravity :math:`g = 1` (:math:`p = \rho^2/2` is shallow water with
:math:`g = 1`, Section 2.3), so times are in :math:`L/\sqrt{g h_0}`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config import Param
from ..core import rng as _rng
from ..core.kernels import kernels
from ..errors import ConfigError
from ..io.atomic import write_json
from ..io.figures import finish, pyplot
from ..meanfield.exact import dam_break, front_positions, ritter, valid_until
from ..meanfield.sph_euler import FORMS, SPHEuler, dam_break_particles
from ..meanfield.vlasov import (
    BOUNDED_TEST_FUNCTIONS,
    Vlasov,
    gaussian_initial,
    pairing,
    potentials,
)
from .base import Case, Figure, cases

#: Reservoir length, depth and dam position of the dam-break cases; the back
#: wall sits at ``X0 - LENGTH``.
LENGTH = 1.0
H0 = 1.0
X0 = 0.0

#: Default test functions of the N-study: all depend on x at first order. The
#: functions even in v (``cos_v``, ``gauss_v``) are left out: the reservoir is
#: at rest, so their first variation vanishes there and their error is the
#: O(1/N) velocity variance, which converges at rate 1, not 1/2.
CONVERGENCE_OBSERVABLES = ("cos_x", "sin_x", "cos_2x", "sin_2x", "gauss_x", "cos_xv", "sin_xv")


def fit_rate(h, err) -> float:
    r"""Least-squares slope :math:`p` of :math:`\log e = p \log h + c`.

    ``nan`` when fewer than two errors are positive and finite, so a figure
    built on it fails instead of passing by accident.
    """
    h = np.asarray(h, dtype=float)
    err = np.asarray(err, dtype=float)
    ok = np.isfinite(err) & (err > 0) & np.isfinite(h) & (h > 0)
    if ok.sum() < 2:
        return math.nan
    return float(np.polyfit(np.log(h[ok]), np.log(err[ok]), 1)[0])


def _max_dt(diag: dict) -> float:
    """Largest time step of a run (``nan`` before the first step)."""
    dt = diag.get("dt", np.array([]))[1:]
    return float(np.max(dt)) if dt.size else math.nan


def _last_snapshot(run) -> tuple[dict, dict]:
    snaps = run.snapshots()
    if not snaps:
        raise ConfigError("DIR", f"{run.path} has no snapshot to summarize")
    return run.read(snaps[-1])


def _l1_depth(x, mass, eps, kernel, t, h0=H0, alpha=0.0, form="2-26"):
    r"""L1 error :math:`\int|\rho_\varepsilon - \rho|\,dx` of one dam-break member, and profiles.

    :math:`\rho_\varepsilon = \delta_\varepsilon * \mu_N` (images included) on
    a uniform grid of spacing :math:`\varepsilon/20` from the wall to beyond
    the farther of the exact front and the last particle; trapezoidal rule.
    """
    model = SPHEuler(x, np.zeros_like(x), mass, kernel=kernel, eps=eps, alpha=alpha,
                     form=form, wall=X0 - LENGTH)  # fmt: skip
    _, front = front_positions(t, h0=h0, alpha=alpha, x0=X0)
    hi = max(front, float(np.max(x))) + model.kernel.support * eps
    grid = np.linspace(X0 - LENGTH, hi, math.ceil((hi - X0 + LENGTH) / (eps / 20.0)) + 1)
    rho_exact, _ = dam_break(grid, t, h0=h0, alpha=alpha, x0=X0)
    rho = model.density_at(grid)
    return float(np.trapezoid(np.abs(rho - rho_exact), grid)), (grid, rho, rho_exact)


def _log_ticks(ax, values) -> None:
    """Label a log x axis at the sampled values only (the minor labels collide)."""
    from matplotlib.ticker import NullFormatter

    vals = sorted(set(values))
    if vals:
        ax.set_xticks(vals)
        ax.set_xticklabels([f"{v:g}" for v in vals], fontsize=8)
        ax.xaxis.set_minor_formatter(NullFormatter())


# ------------------------------------------------------- meanfield-convergence


@dataclass(frozen=True)
class Member:
    """One independent dam-break system of the convergence ensemble.

    ``kind`` is ``random`` (iid sample, seed ``seed``), ``lattice``
    (midpoint quantiles), ``reference`` (the large lattice the N-study is
    measured against) or ``eps`` (the ε-study, lattice).
    """

    kind: str
    n: int
    eps: float
    seed: int = 0


KINDS = ("random", "lattice", "reference", "eps")


def convergence_members(cfg: dict) -> list[Member]:
    r"""The members of the study for configuration ``cfg``.

    N-study at fixed :math:`\varepsilon`: ``seeds`` random members for each
    :math:`N = n_{\min} 2^k`, one lattice member for each
    :math:`N = \text{lattice\_min}\,2^k`, and the reference lattice
    ``n_ref``. ε-study: :math:`\varepsilon_k = \varepsilon_{\max} 2^{-k}`
    with :math:`N_k = n_\varepsilon (\varepsilon_{\max}/\varepsilon_k)^\beta`,
    :math:`\beta` = ``eps_scaling`` > 1, so that :math:`N\varepsilon \to \infty`.
    """
    eps = cfg["eps"]
    out = [
        Member("random", cfg["n_min"] * 2**k, eps, s)
        for k in range(cfg["n_levels"])
        for s in range(cfg["seeds"])
    ]
    out += [Member("lattice", cfg["lattice_min"] * 2**k, eps) for k in range(cfg["lattice_levels"])]
    out.append(Member("reference", cfg["n_ref"], eps))
    for k in range(cfg["eps_levels"]):
        e = cfg["eps_max"] / 2**k
        n = round(cfg["n_eps"] * (cfg["eps_max"] / e) ** cfg["eps_scaling"])
        out.append(Member("eps", n, e))
    return out


class DamBreakEnsemble(SPHEuler):
    r"""All members of the convergence study as groups of one (2-22) model.

    Each member is an independent dam break (water of depth :math:`h_0` on
    :math:`(x_0 - L, x_0)`, reflecting wall at :math:`x_0 - L`, masses
    :math:`h_0 L/N`) with its own :math:`\varepsilon`; all advance with one
    time step, the smallest stable one. Diagnostics are aggregated so the
    table stays narrow: the summed energy (an invariant), the largest
    relative energy drift of any member, :math:`\langle\mu_N, g\rangle` of the
    reference member and the front of the finest ε member.

    Parameters
    ----------
    members : list of Member
        See :func:`convergence_members`.
    seed : int
        Run seed; random member ``(N, s)`` samples from stream ``N * 10000 + s``.
    observables : sequence of str
        Test functions reported for the reference member.
    """

    name = "dam-break-ensemble"

    def __init__(self, members, seed=0, observables=CONVERGENCE_OBSERVABLES,
                 integrator="verlet", kernel="quintic-spline"):  # fmt: skip
        xs, ms, offsets = [], [], [0]
        for mb in members:
            rng = _rng.sample_seed(seed, mb.n * 10_000 + mb.seed) if mb.kind == "random" else None
            sampling = "random" if mb.kind == "random" else "lattice"
            x, _, m = dam_break_particles(mb.n, H0, LENGTH, X0, sampling=sampling, rng=rng)
            xs.append(x)
            ms.append(m)
            offsets.append(offsets[-1] + mb.n)
        x = np.concatenate(xs)
        super().__init__(
            x, np.zeros_like(x), np.concatenate(ms), offsets=offsets, integrator=integrator,
            kernel=kernel, eps=[mb.eps for mb in members], wall=X0 - LENGTH,
        )  # fmt: skip
        self.members = list(members)
        self.observables = tuple(observables)
        kinds = [mb.kind for mb in members]
        self._ref = kinds.index("reference") if "reference" in kinds else 0
        eps_members = [k for k, kd in enumerate(kinds) if kd == "eps"]
        self._finest = eps_members[-1] if eps_members else len(members) - 1
        # the build is deterministic, so a restart rebuilds the same E(0)
        self.energy0 = self.energy()["energy"]

    def diagnostics(self, t):
        """``energy`` (sum over members), ``energy_drift_max``, ``g_<name>_ref``, ``x_front``."""
        e = self.energy()["energy"]
        out = {
            "energy": float(e.sum()),
            "energy_drift_max": float(np.max(np.abs(e / self.energy0 - 1.0))),
        }
        s = self.group_slice(self._ref)
        g = pairing(self.state["x"][s], self.state["v"][s], self.mass[s],
                    np.array([0, s.stop - s.start]), self.observables)  # fmt: skip
        out.update({f"g_{k}_ref": float(v[0]) for k, v in g.items()})
        out["x_front"] = float(np.max(self.state["x"][self.group_slice(self._finest), 0]))
        return out

    def snapshot(self):
        snap = super().snapshot()
        snap["members"] = {
            "kind": np.array([KINDS.index(mb.kind) for mb in self.members], dtype=np.int64),
            "n": np.array([mb.n for mb in self.members], dtype=np.int64),
            "eps": np.array([mb.eps for mb in self.members]),
            "seed": np.array([mb.seed for mb in self.members], dtype=np.int64),
        }
        return snap


def analyse_convergence(run) -> dict:
    r"""The convergence tables and rates of a ``meanfield-convergence`` run.

    From the last snapshot (time :math:`t`):

    * N-study: for every test function :math:`g` the error
      :math:`|\langle\mu_N(t), g\rangle - \langle\mu_{\rm ref}(t), g\rangle|`
      of each member, averaged over the seeds and the test functions
      (random), or over the test functions (lattice); the rates are the
      fitted :math:`-d\log e/d\log N`.
    * ε-study: the L1 error of the depth, :math:`\int|\delta_\varepsilon *
      \mu_N - h_{\rm Ritter}|\,dx`, and its fitted :math:`d\log e/d\log\varepsilon`.

    Writes ``convergence.json`` into the run directory and returns its content.
    """
    cfg = run.config
    attrs, groups = _last_snapshot(run)
    t = float(attrs["t"])
    p, mem = groups["particles"], groups["members"]
    sizes = mem["n"].astype(np.int64)
    offsets = np.concatenate([[0], np.cumsum(sizes)])
    kinds = [KINDS[k] for k in mem["kind"]]
    names = list(cfg.get("observables", CONVERGENCE_OBSERVABLES))
    g = pairing(p["x"], p["v"], p["mass"], offsets, names)
    ref = kinds.index("reference")
    err = np.array([np.abs(g[n] - g[n][ref]) for n in names])  # (n_g, n_members)

    def table(kind):
        idx = [k for k, kd in enumerate(kinds) if kd == kind]
        ns = sorted({int(sizes[k]) for k in idx})
        rows = {n: [k for k in idx if sizes[k] == n] for n in ns}
        e = [float(np.mean(err[:, rows[n]])) for n in ns]
        per_g = {nm: [float(np.mean(err[i, rows[n]])) for n in ns] for i, nm in enumerate(names)}
        members = len(rows[ns[0]]) if ns else 0
        return {"N": ns, "members_per_N": members, "error": e, "error_per_g": per_g}

    random, lattice = table("random"), table("lattice")
    random["rate"] = -fit_rate(random["N"], random["error"])
    lattice["rate"] = -fit_rate(lattice["N"], lattice["error"])
    eps_idx = [k for k, kd in enumerate(kinds) if kd == "eps"]
    l1, profiles = [], []
    for k in eps_idx:
        s = slice(offsets[k], offsets[k + 1])
        e, prof = _l1_depth(p["x"][s], p["mass"][s], float(mem["eps"][k]), cfg["kernel"], t)
        l1.append(e)
        profiles.append(prof)
    eps_list = [float(mem["eps"][k]) for k in eps_idx]
    eps_study = {
        "eps": eps_list,
        "N": [int(sizes[k]) for k in eps_idx],
        "scaling": f"N = {cfg['n_eps']} (eps_max/eps)^{cfg['eps_scaling']:g}, "
        f"eps_max = {cfg['eps_max']:g}",
        "l1_depth": l1,
        "rate": fit_rate(eps_list, l1),
    }
    out = {
        "t": t,
        "kernel": cfg["kernel"],
        "n_study": {
            "eps": float(cfg["eps"]),
            "test_functions": names,
            "reference_N": int(sizes[ref]),
            "random": random,
            "lattice": lattice,
        },
        "eps_study": eps_study,
    }
    write_json(run.path / "convergence.json", out)
    out["_profiles"] = profiles
    return out


@cases.register()
class MeanFieldConvergence(Case):
    r"""Theorem 1 and the Euler limit of the SPH model (2-22), on the dry-bed dam break.

    **N-study** (fixed :math:`\varepsilon`): the SPH model (2-22) is the
    Vlasov system (2-9) with :math:`\varphi = \delta_\varepsilon`, so by
    Theorem 1 :math:`\langle\mu_N(t), g\rangle \to \langle f(t), g\rangle`
    with :math:`f` the solution of (2-16) for the datum (2-17). The limit is
    estimated by a large lattice member (``n_ref``). iid samples of
    :math:`\rho_0` converge at the Monte Carlo rate :math:`N^{-1/2}` (the
    fluctuations :math:`\sqrt N(\mu_N - f)` have a Gaussian limit, Braun &
    Hepp 1977); the errors are averaged over ``seeds`` samples and over the
    test functions. With the defaults (N = 64 ... 512, 64 seeds) the fitted
    rate over seeds 0-6 is 0.49 ± 0.04 (0.44 to 0.54); N = 32 is still
    pre-asymptotic (local rate 0.75 from 32 to 64). Lattice data (midpoint quantiles) make
    :math:`\langle\mu_N, g\rangle` the midpoint rule of the smooth Lagrangian
    map (2-20) and converge as :math:`N^{-2}`, provided the force kernel is
    smooth: the renormalized Gaussian's :math:`\nabla\delta_\varepsilon` jumps
    by :math:`6e^{-9}` at its cut-off, which caps the lattice rate at about
    1.5 with an erratic constant, hence the default ``quintic-spline`` (C4).

    **ε-study**: :math:`\varepsilon_k = \varepsilon_{\max}2^{-k}` with
    :math:`N_k \propto \varepsilon_k^{-\beta}` (default :math:`\beta = 2`,
    so :math:`N\varepsilon \propto \varepsilon^{-1} \to \infty`), lattice
    data; the L1 error of the depth against Ritter's solution of (2-14)
    (shallow water, :math:`g = 1`). The regularized problem (2-27) smooths the
    initial step over :math:`\varepsilon`, which delays the fan by
    :math:`O(\varepsilon)`, so at best first order is expected for this
    Lipschitz profile; the measured rate is 0.96 (local rates 0.87, 0.97,
    1.04 from ε = 0.2 to 0.025, and 0.97 to 0.0125), the error about
    :math:`0.5\,\varepsilon`; hence the band [0.7, 1.1] for ``rate_eps``
    (0.9 ± 0.2): convergence clearly present, and not faster than the first
    order the regularized initial step allows (plus round-off of the fit).
    """

    name = "meanfield-convergence"
    description = (
        "Theorem 1 numerically: <mu_N, g> vs N (random and lattice data) and SPH (2-22) -> "
        "Ritter dam break as eps -> 0."
    )
    runtime = "1-2 min"
    time_unit = "L/sqrt(g h0)"
    methods = ("meanfield",)
    schemes = {"meanfield": ("vlasov+sph-euler",)}
    params = (
        Param("kernel", "quintic-spline", "kernel delta_eps", str, choices=tuple(kernels)),
        Param("eps", 0.1, "N-study smoothing length [L]", float, 0.0, 0.5, low_open=True),
        Param("n_min", 64, "N-study: smallest N of the random members", int, 4, 100_000),
        Param("n_levels", 4, "N-study: random levels N = n_min 2^k", int, 2, 10),
        Param("seeds", 64, "N-study: random members per N", int, 1, 1000),
        Param("lattice_min", 32, "N-study: smallest lattice N", int, 4, 100_000),
        Param("lattice_levels", 5, "N-study: lattice levels", int, 2, 10),
        Param("n_ref", 2048, "N-study: reference lattice N", int, 16, 1_000_000),
        Param("eps_max", 0.2, "eps-study: largest eps [L]", float, 0.0, 0.5, low_open=True),
        Param("eps_levels", 4, "eps-study: levels eps = eps_max 2^-k", int, 2, 8),
        Param("n_eps", 25, "eps-study: N at eps_max", int, 2, 1_000_000),
        Param("eps_scaling", 2.0, "eps-study: N ~ eps^-beta", float, 1.0, 4.0, low_open=True),
        Param(
            "observables",
            list(CONVERGENCE_OBSERVABLES),
            "N-study test functions g",
            list,
            item=str,
        ),
    )
    defaults = {"tf": 0.5, "cfl": 0.5, "integrator": "verlet"}
    smoke_args = ("--seeds", "2", "--n-levels", "2", "--lattice-levels", "2", "--n-ref", "256")

    #: Most particles the ensemble may hold (memory and the 2-minute budget).
    max_particles = 2_000_000

    def validate(self, cfg):
        for g in cfg["observables"]:
            if g not in BOUNDED_TEST_FUNCTIONS:
                raise ConfigError(
                    "observables", f"got {g!r}; allowed: {', '.join(BOUNDED_TEST_FUNCTIONS)}"
                )
        t_max = valid_until(LENGTH, H0, wall=True)
        if cfg["tf"] > t_max:
            raise ConfigError(
                "tf", f"got {cfg['tf']}; allowed: 0 < x <= {t_max:g} (head reaches the wall)"
            )
        lat_max = cfg["lattice_min"] * 2 ** (cfg["lattice_levels"] - 1)
        if cfg["n_ref"] < 4 * lat_max:
            raise ConfigError(
                "n_ref",
                f"got {cfg['n_ref']}; allowed: >= {4 * lat_max} (4 x the largest lattice N, "
                "so the reference error stays below 1/16 of the lattice errors)",
            )
        members = convergence_members(cfg)
        total = sum(mb.n for mb in members)
        if total > self.max_particles:
            raise ConfigError(
                "seeds", f"the ensemble would hold {total} particles; allowed: <= "
                f"{self.max_particles} (fewer seeds or levels)",
            )  # fmt: skip
        for mb in members:
            if mb.n * mb.eps < LENGTH:
                name = "n_eps" if mb.kind == "eps" else "n_min"
                raise ConfigError(
                    name, f"member N={mb.n} at eps={mb.eps:g} has N eps < L; allowed: N eps >= L "
                    "(at least one particle per smoothing length)",
                )  # fmt: skip

    def build(self, cfg):
        return DamBreakEnsemble(
            convergence_members(cfg), seed=cfg["seed"], observables=cfg["observables"],
            integrator=cfg["integrator"], kernel=cfg["kernel"],
        )  # fmt: skip

    def summary(self, run):
        res = analyse_convergence(run)
        rnd, lat = res["n_study"]["random"], res["n_study"]["lattice"]
        eps = res["eps_study"]
        d = run.diagnostics()
        drift = float(np.max(d["energy_drift_max"])) if "energy_drift_max" in d else math.nan
        dt_eps = _max_dt(d) / res["n_study"]["eps"]
        return [
            # the N-study's errors are measured against the code's own large lattice
            # (n_ref), not an exact solution: a self-check of the rates Theorem 1 predicts
            Figure.self_check(
                "rate_random", rnd["rate"], 0.5, 0.1,
                source="Theorem 1 with iid initial samples: O(N^-1/2) fluctuations "
                "(Braun & Hepp 1977); errors against the code's N = "
                f"{res['n_study']['reference_N']} lattice, averaged over "
                "seeds and test functions",
            ),
            Figure.self_check(
                "rate_lattice", lat["rate"], 2.0, 0.3,
                source="midpoint quadrature of the smooth Lagrangian map (2-20): O(N^-2); "
                "errors against the code's own reference lattice",
            ),
            Figure(
                "rate_eps", eps["rate"], 0.9, 0.2,
                source="(2-27) -> (2-14), Ritter (1892): at most first order for the Lipschitz "
                f"profile, band [0.7, 1.1]; {eps['scaling']}",
            ),
            Figure(
                "energy_drift", drift, 0.0, 0.15 * dt_eps**2,
                source="H of (2-22) is invariant; the largest relative error of any member is "
                "Verlet's O(dt^2), from the N-study's smallest random members: measured "
                "0.02-0.04 (dt/eps)^2, tolerance 0.15 (dt/eps)^2",
            ),
        ]  # fmt: skip

    def plot(self, run):
        plt = pyplot()

        res = analyse_convergence(run)
        rnd, lat = res["n_study"]["random"], res["n_study"]["lattice"]
        eps = res["eps_study"]
        fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
        ax = axes[0]
        for tab, mk, label, slope in ((rnd, "o", "random", 0.5), (lat, "s", "lattice", 2.0)):
            n, e = np.asarray(tab["N"], float), np.asarray(tab["error"])
            if n.size and np.all(e > 0):
                ax.loglog(n, e, mk + "-", label=f"{label}: rate {tab['rate']:.2f}")
                ax.loglog(n, e[0] * (n / n[0]) ** -slope, "k:", lw=0.8)
        _log_ticks(ax, rnd["N"] + lat["N"])
        ax.set_xlabel("N")
        ax.set_ylabel(r"$|\langle\mu_N - \mu_{ref}, g\rangle|$")
        ax.set_title(f"N-study, eps = {res['n_study']['eps']:g}, t = {res['t']:.3g}")
        ax.legend(fontsize=8)
        ax = axes[1]
        e_, l1 = np.asarray(eps["eps"]), np.asarray(eps["l1_depth"])
        if e_.size and np.all(l1 > 0):
            ax.loglog(e_, l1, "o-", label=f"L1 depth error: rate {eps['rate']:.2f}")
            ax.loglog(e_, l1[0] * e_ / e_[0], "k:", lw=0.8, label="eps^1")
        _log_ticks(ax, eps["eps"])
        ax.set_xlabel("eps")
        ax.set_ylabel(r"$\|\rho_\varepsilon - h_{Ritter}\|_1$")
        ax.set_title(eps["scaling"], fontsize=9)
        ax.legend(fontsize=8)
        ax = axes[2]
        for (grid, rho, _), e in zip(res["_profiles"], eps["eps"], strict=True):
            ax.plot(grid, rho, lw=1, label=f"SPH eps = {e:g}")
        if res["_profiles"]:
            grid = res["_profiles"][-1][0]
            ax.plot(grid, ritter(grid, res["t"], H0, X0)[0], "k--", lw=1.2, label="Ritter")
        ax.set_xlabel("x")
        ax.set_ylabel("depth")
        ax.legend(fontsize=7)
        path = run.plots / "convergence.png"
        finish(fig, path)
        return [path]


# -------------------------------------------------------------------- vlasov


@cases.register()
class VlasovCloud(Case):
    r"""A Gaussian cloud under a smooth pair potential, the N-particle system (2-9).

    :math:`f_0 = \mathcal N(0, \sigma_x^2 I) \otimes \mathcal N(u e_1, \sigma_v^2 I)`
    sampled iid (``random``) or by a low-discrepancy sequence (``quasi``).
    (2-9) is Hamiltonian: the energy
    :math:`E = \langle\mu_N, |v|^2/2\rangle + \frac{1}{2N^2}\sum_{i\ne j}\varphi(x_i - x_j)`
    and the momentum :math:`P = \langle\mu_N, v\rangle` are invariants. With
    velocity Verlet the energy error is bounded, :math:`O(\Delta t^2)`:
    :math:`0.6`–:math:`1.3\cdot10^{-5}` relative at the defaults (cfl 0.2) in
    1, 2 and 3 dimensions, hence the tolerance :math:`10^{-4}` (the error grows
    as cfl²); the momentum is conserved to round-off.
    """

    name = "vlasov"
    description = "Vlasov N-particle system (2-9): a Gaussian cloud in a smooth pair potential."
    runtime = "~10 s"
    time_unit = "sigma_x/sqrt(|A|)"
    methods = ("meanfield",)
    schemes = {"meanfield": ("vlasov",)}
    params = (
        Param("n", 1000, "number of particles", int, 2, 20_000),
        Param("dim", 2, "space dimension", int, 1, 3),
        Param("potential", "gaussian", "pair potential phi", str, choices=tuple(potentials)),
        Param("amplitude", 1.0, "amplitude A of phi [v^2]", float, -100.0, 100.0),
        Param("scale", 0.5, "length s of phi [sigma_x]", float, 0.0, 10.0, low_open=True),
        Param("sigma_v", 0.5, "velocity spread [sqrt(|A|)]", float, 0.0, 10.0, low_open=True),
        Param("drift", 0.5, "mean velocity along x_1 [sqrt(|A|)]", float, -10.0, 10.0),
        Param("sampling", "random", "initial sampling", str, choices=("random", "quasi")),
    )
    defaults = {"tf": 5.0, "cfl": 0.2, "integrator": "verlet"}
    smoke_args = ("--n", "50")

    def validate(self, cfg):
        if cfg["amplitude"] == 0.0:
            raise ConfigError("amplitude", "got 0; allowed: -100 <= x <= 100, x != 0")

    def build(self, cfg):
        x, v = gaussian_initial(
            cfg["n"], cfg["dim"], 1.0, cfg["sigma_v"], [cfg["drift"]] + [0.0] * (cfg["dim"] - 1),
            sampling=cfg["sampling"], rng=_rng.sample_seed(cfg["seed"], 0),
        )  # fmt: skip
        return Vlasov(
            x, v, integrator=cfg["integrator"], potential=cfg["potential"],
            amplitude=cfg["amplitude"], scale=cfg["scale"],
            observables=("cos_x", "gauss_xv", "x2", "v2"),
        )  # fmt: skip

    def summary(self, run):
        d = run.diagnostics()
        e = d["energy"]
        drift = float(np.max(np.abs(e - e[0])) / max(abs(e[0]), 1e-300))
        mom = [k for k in d if k.startswith("momentum_")]
        pdrift = float(max(np.max(np.abs(d[k] - d[k][0])) for k in mom))
        return [
            Figure("energy_drift", drift, 0.0, 1e-4,
                   source="energy of (2-9) is invariant; Verlet error O(dt^2)"),
            Figure("momentum_drift", pdrift, 0.0, 1e-12,
                   source="momentum of (2-9) is invariant (grad phi odd); round-off"),
        ]  # fmt: skip


# -------------------------------------------------------------- sph-euler-1d


@cases.register()
class SPHEuler1D(Case):
    r"""The 1D dry-bed dam break with the SPH models of Section 2.3.

    Water of depth 1 at rest on :math:`(-1, 0)` against a reflecting wall at
    :math:`x = -1` (mirror particles), dry bed beyond; compared with the exact
    rarefaction of (2-1) with :math:`p = \rho^{\alpha+2}/(\alpha+2)`
    (:func:`~sphvortex.meanfield.exact.dam_break`; Ritter's solution for
    :math:`\alpha = 0`), valid until the head reaches the wall at
    :math:`t = 1`. The figure is the L1 error of the smoothed density
    :math:`\delta_\varepsilon * \mu_N` at ``tf``: first order in
    :math:`\varepsilon` (``meanfield-convergence``), measured
    :math:`0.51\,\varepsilon` for α = 0 and :math:`0.69\,\varepsilon` for
    α = 1 (both forms) with lattice data at :math:`N\varepsilon = 40`, so the
    tolerance is :math:`\varepsilon`; random samples add
    :math:`O((N\varepsilon)^{-1/2})` noise (0.08 at the defaults), allowed for
    by :math:`+ (N\varepsilon)^{-1/2}`. The energy (3-4) is an invariant for
    α = 0 and for ``form = 3-5``; Verlet's error is :math:`O(\Delta t^2)`,
    measured :math:`6\cdot10^{-4}(\Delta t/\varepsilon)^2` (lattice) and
    :math:`4\cdot10^{-3}(\Delta t/\varepsilon)^2` (random), tolerance
    :math:`10^{-2}(\Delta t/\varepsilon)^2`.
    """

    name = "sph-euler-1d"
    description = "SPH (2-22)/(2-26) dry-bed dam break in 1D against the exact Ritter solution."
    runtime = "~5 s"
    time_unit = "L/sqrt(g h0)"
    methods = ("meanfield",)
    schemes = {"meanfield": ("sph-euler",)}
    params = (
        Param("n", 1600, "number of particles", int, 10, 1_000_000),
        Param("eps", 0.025, "smoothing length [L]", float, 0.0, 0.5, low_open=True),
        Param("kernel", "gaussian", "kernel delta_eps", str, choices=tuple(kernels)),
        Param("alpha", 0.0, "pressure law p = rho^(alpha+2)/(alpha+2)", float, 0.0, 4.0),
        Param("form", "2-26", "right-hand side for alpha != 0", str, choices=FORMS),
        Param("sampling", "lattice", "initial sampling", str, choices=("lattice", "random")),
    )
    defaults = {"tf": 0.5, "cfl": 0.5, "integrator": "verlet"}
    smoke_args = ("--n", "100", "--eps", "0.05")

    def validate(self, cfg):
        t_max = valid_until(LENGTH, H0, cfg["alpha"], wall=True)
        if cfg["tf"] > t_max:
            raise ConfigError(
                "tf", f"got {cfg['tf']}; allowed: 0 < x <= {t_max:g} (head reaches the wall)"
            )
        if cfg["n"] * cfg["eps"] < LENGTH:
            raise ConfigError(
                "eps", f"got {cfg['eps']} with n={cfg['n']}; allowed: eps >= {LENGTH / cfg['n']:g} "
                "(at least one particle per smoothing length)",
            )  # fmt: skip

    def build(self, cfg):
        x, v, m = dam_break_particles(
            cfg["n"], H0, LENGTH, X0, sampling=cfg["sampling"],
            rng=_rng.sample_seed(cfg["seed"], 0),
        )  # fmt: skip
        return SPHEuler(
            x, v, m, integrator=cfg["integrator"], kernel=cfg["kernel"], eps=cfg["eps"],
            alpha=cfg["alpha"], form=cfg["form"], wall=X0 - LENGTH,
        )  # fmt: skip

    def _l1(self, run):
        cfg = run.config
        attrs, groups = _last_snapshot(run)
        p = groups["particles"]
        return (
            attrs["t"],
            *_l1_depth(p["x"], p["mass"], cfg["eps"], cfg["kernel"], float(attrs["t"]),
                       alpha=cfg["alpha"], form=cfg["form"]),
        )  # fmt: skip

    def summary(self, run):
        cfg = run.config
        _, l1, _ = self._l1(run)
        tol = cfg["eps"]
        if cfg["sampling"] == "random":
            tol += 1.0 / math.sqrt(cfg["n"] * cfg["eps"] / LENGTH)
        figs = [
            Figure("l1_depth", l1, 0.0, tol, unit="h0 L",
                   source="exact dam break of (2-1) (Ritter 1892 for alpha = 0); first order, "
                   "measured 0.5-0.7 eps; tolerance eps (+ (N eps)^-1/2 for random data)"),
        ]  # fmt: skip
        if cfg["alpha"] == 0.0 or cfg["form"] == "3-5":
            d = run.diagnostics()
            e = d["energy"]
            tol_e = 1e-2 * (_max_dt(d) / cfg["eps"]) ** 2
            figs.append(
                Figure("energy_drift", float(np.max(np.abs(e / e[0] - 1.0))), 0.0, tol_e,
                       source="energy (3-4) of (2-22) / (3-5) is invariant; Verlet's error "
                       "O(dt^2), tolerance 0.01 (dt/eps)^2")
            )  # fmt: skip
        return figs

    def plot(self, run):
        plt = pyplot()

        t, l1, (grid, rho, exact) = self._l1(run)
        fig, ax = plt.subplots(figsize=(6, 3.6))
        ax.plot(grid, rho, lw=1.2, label=r"SPH $\delta_\varepsilon * \mu_N$")
        ax.plot(grid, exact, "k--", lw=1, label="exact")
        ax.set_xlabel("x [L]")
        ax.set_ylabel("depth [h0]")
        ax.set_title(f"dam break, t = {t:.3g}, L1 error {l1:.3g}")
        ax.legend()
        path = run.plots / "dam_break.png"
        finish(fig, path)
        return [path]


__all__ = [
    "CONVERGENCE_OBSERVABLES",
    "DamBreakEnsemble",
    "MeanFieldConvergence",
    "Member",
    "SPHEuler1D",
    "VlasovCloud",
    "analyse_convergence",
    "convergence_members",
    "fit_rate",
]
