r"""SPH cases (Section 3.1): the periodic Taylor–Green vortex and wall-bounded flows.

``taylor-green``
    :math:`u = -U e^{bt}\cos(2\pi x)\sin(2\pi y)`,
    :math:`v = U e^{bt}\sin(2\pi x)\cos(2\pi y)`,
    :math:`p = -\tfrac{\rho_0 U^2}{4} e^{2bt}(\cos 4\pi x + \cos 4\pi y)`,
    :math:`b = -8\pi^2/\mathrm{Re}`, in the periodic unit box (:math:`L = 1`,
    :math:`U = 1`), an exact solution of the incompressible Navier–Stokes
    equations. The figures of merit are those of PySPH's example: the decay
    error :math:`|\max_i|u_i| - U e^{bt}| / (U e^{bt})` at the final time,
    and the L1 error of the speed, :math:`\langle||u_i| - |u_e(x_i)||\rangle
    / \langle|u_e(x_i)|\rangle`.
``hydrostatic``
    Still water of depth :math:`H` in a tank of fixed ghost particles
    (Section 3.1.1) under gravity, free surface at :math:`p_0 = 0`: the
    pressure against :math:`\rho_0 g (H - y)`, the spurious speeds against
    :math:`\sqrt{gH}` over many sound-crossing times :math:`H/c_0`, and the
    load (3-9) on the tank against the weight of the water.
``poiseuille``
    Flow driven by a body force :math:`F` between no-slip walls
    :math:`y = 0, H`, periodic in :math:`x`, from rest:
    :math:`u = \frac{F}{2\nu}y(H-y) - \sum_{n\,\mathrm{odd}}
    \frac{4FH^2}{\nu\pi^3n^3}\sin\frac{n\pi y}{H}e^{-n^2\pi^2\nu t/H^2}`.
``couette``
    The top wall slides at :math:`U` from :math:`t = 0`:
    :math:`u = U\frac{y}{H} + \sum_{n\ge1}\frac{2U(-1)^n}{n\pi}
    \sin\frac{n\pi y}{H}e^{-n^2\pi^2\nu t/H^2}`.
"""

from __future__ import annotations

import math

import numpy as np

from ..config import Param
from ..core.geometry import Rectangle
from ..core.kernels import kernels
from ..errors import ConfigError
from ..io.figures import finish, pyplot
from ..sph import Domain, Particles, box_lattice, schemes
from ..sph.ghosts import Wall
from ..sph.lattice import KINDS
from .base import MACH_MIN, Case, Figure, cases

__all__ = [
    "Cavity",
    "Couette",
    "DamBreak",
    "Hydrostatic",
    "Poiseuille",
    "TaylorGreen",
]


def _check_scheme(cfg: dict, default: str = "delta-plus") -> str:
    name = cfg.get("scheme") or default
    if name not in schemes:
        raise ConfigError(
            "scheme", f"got {name!r}; allowed for method 'sph': {', '.join(sorted(schemes))}"
        )
    return name


def _scheme_names() -> tuple[str, ...]:
    """Registered SPH variants, the Taylor-Green default first."""
    rest = sorted(n for n in schemes if n != TaylorGreen.default_scheme)
    return (TaylorGreen.default_scheme, *rest)


def _last_fluid(run):
    """``(t, fluid arrays)`` of the last snapshot."""
    attrs, groups = run.read(run.snapshots()[-1])
    return float(attrs["t"]), {k: np.asarray(v) for k, v in groups["fluid"].items()}


@cases.register()
class TaylorGreen(Case):
    r"""Decaying Taylor–Green vortices, periodic unit box, Re = 100 by default."""

    name = "taylor-green"
    description = (
        "Decaying Taylor-Green vortices in a periodic unit box (SPH, Section 3.1); "
        "--scheme plain, delta or delta-plus (default)."
    )
    runtime = "~15 s at nx=50, ~1 min at nx=100 (2 idle cores)"
    time_unit = "L/U"
    methods = ("sph",)
    default_scheme = "delta-plus"
    #: ``--scheme`` choices per method, default first (see Case.scheme_choices)
    schemes = {"sph": _scheme_names}
    params = (
        Param("nx", 50, "particles per side (N about nx^2)", int, low=12, high=4000),
        Param("re", 100.0, "Reynolds number U L / nu", float, 1.0, 1e7),
        Param("lattice", "hex", "initial lattice", str, choices=KINDS),
        Param("p0", 0.0, "background pressure p0 of (3-1) [rho0 U^2]", float, low=0.0),
        Param("mach", 0.1, "Mach number U / c0", float, MACH_MIN, 0.5),
        Param("kernel", "gaussian", "smoothing kernel", str, choices=tuple(kernels)),
        Param(
            "h_over_dx", None, "smoothing length / spacing (default: the kernel's)", float, 0.5, 4.0
        ),
    )
    defaults = {"tf": 1.0, "cfl": 1.5, "output_dt": 0.1}
    smoke_args = ("--nx", "16")

    #: the settings the measured bands hold for (validation/tg_bands.py)
    BAND_SETTINGS = {
        "re": 100.0,
        "lattice": "hex",
        "p0": 0.0,
        "mach": 0.1,
        "kernel": "gaussian",
        "h_over_dx": None,
        "tf": 1.0,
        "cfl": 1.5,
        "integrator": "rk4",
        "dt": None,
    }

    U = 1.0
    L = 1.0
    rho0 = 1.0

    def validate(self, cfg):
        _check_scheme(cfg)

    @classmethod
    def bands(cls, cfg: dict) -> tuple[dict | None, str]:
        """The measured bands for a run's settings, or None and why there are none.

        Bands are mean + 3 sigma of 5 perturbed repeats per scheme and nx
        (``data/taylor_green_bands.csv``, made by ``validation/tg_bands.py``).
        They hold at the measured nx only: the errors are not monotone in nx
        (delta-plus: 1.1 % at 24, 1.5 % at 50), so no band is carried to
        another resolution.
        """
        from .. import data

        scheme = cfg.get("scheme") or cls.default_scheme
        for name, want in cls.BAND_SETTINGS.items():
            have = cfg.get(name, want)
            if have != want:
                return None, f"bands are measured at {name} = {want!r} only (this run: {have!r})"
        rows = [r for r in data.read_csv("taylor_green_bands.csv") if r["scheme"] == scheme]
        match = [r for r in rows if int(r["nx"]) == int(cfg["nx"])]
        if not match:
            measured = ", ".join(r["nx"] for r in rows) or "none"
            return (
                None,
                f"no band measured for {scheme} at nx = {int(cfg['nx'])} (measured: {measured})",
            )
        row = match[0]
        out = {k: float(row[k]) for k in ("decay_band", "l1_band", "ke_band")}
        out["nx"], out["repeats"] = int(row["nx"]), int(row["repeats"])
        return out, ""

    @classmethod
    def exact(cls, x, t, re):
        """Exact velocity ``(N, 2)`` and pressure ``(N,)`` (gauge: zero mean) at ``t``."""
        b = -8.0 * math.pi**2 / re
        k = 2.0 * math.pi / cls.L
        f = cls.U * math.exp(b * t)
        cx, sx = np.cos(k * x[:, 0]), np.sin(k * x[:, 0])
        cy, sy = np.cos(k * x[:, 1]), np.sin(k * x[:, 1])
        u = np.column_stack([-f * cx * sy, f * sx * cy])
        p = -0.25 * cls.rho0 * f * f * (np.cos(2 * k * x[:, 0]) + np.cos(2 * k * x[:, 1]))
        return u, p

    def build(self, cfg):
        scheme = _check_scheme(cfg)
        lat = box_lattice([0.0, 0.0], [self.L, self.L], self.L / cfg["nx"], cfg["lattice"])
        x = lat.x
        if cfg["seed"] != 0:
            # a perturbed repeat: the lattice shifted by a random fraction of a spacing
            # (periodic box, so the flow is the same and only its sampling changes)
            from ..core.rng import sample_seed

            shift = sample_seed(cfg["seed"], 1).uniform(0.0, self.L / cfg["nx"], 2)
            x = np.mod(x + shift, self.L)
        u, p = self.exact(x, 0.0, cfg["re"])
        p0 = cfg["p0"] * self.rho0 * self.U**2
        fluid = Particles(x, lat.volume, u=u, p=p + p0)
        params = {
            "nu": self.U * self.L / cfg["re"],
            "u_ref": self.U,
            "mach": cfg["mach"],
            "rho0": self.rho0,
            "p0": p0,
            "kernel": cfg["kernel"],
            "h_over_dx": cfg["h_over_dx"],
        }
        domain = Domain([0.0, 0.0], [self.L, self.L], periodic=True)
        return schemes.get(scheme, "scheme")(fluid, domain, cfg["integrator"], **params)

    def errors(self, x, u, t, re):
        """``(decay_error, l1_error)`` of velocities ``u`` at positions ``x``, time ``t``."""
        ue, _ = self.exact(x, t, re)
        speed = np.sqrt(np.sum(u * u, axis=1))
        speed_e = np.sqrt(np.sum(ue * ue, axis=1))
        umax_e = self.U * math.exp(-8.0 * math.pi**2 * t / re)
        decay = abs(speed.max() - umax_e) / umax_e
        l1 = float(np.mean(np.abs(speed - speed_e)) / np.mean(speed_e))
        return float(decay), l1

    def summary(self, run):
        cfg = run.config
        scheme = cfg.get("scheme") or self.default_scheme
        nx, re = int(cfg["nx"]), float(cfg["re"])
        t, f = _last_fluid(run)
        decay, l1 = self.errors(f["x"], f["u"], t, re)
        bands, why = self.bands(cfg)
        src = f"exact Taylor-Green decay exp(-8 pi^2 t / Re) at t = {t:.4g}; {scheme}, nx = {nx}"
        d = run.diagnostics()
        ke0 = d["kinetic_energy"][0]
        ke_ratio = d["kinetic_energy"][-1] / ke0
        ke_exact = math.exp(-16.0 * math.pi**2 * t / re)
        mass_drift = float(np.max(np.abs(d["mass"] - d["mass"][0])) / d["mass"][0])
        mom = float(np.max(np.hypot(d["momentum_x"], d["momentum_y"])))
        mom_scale = float(d["mass"][0]) * self.U
        if bands is None:
            errs = [
                Figure.unchecked("decay_error", decay, why, src),
                Figure.unchecked("l1_error", l1, why, src + " (L1 of |u|)"),
                Figure.unchecked("kinetic_energy_ratio", float(ke_ratio), why,
                                 "exact exp(-16 pi^2 t / Re)"),
            ]  # fmt: skip
        else:
            how = (
                f"; band: mean + 3 sigma of {bands['repeats']} perturbed repeats at nx = "
                f"{bands['nx']} (data/taylor_green_bands.csv)"
            )
            errs = [
                Figure("decay_error", decay, 0.0, bands["decay_band"], source=src + how),
                Figure("l1_error", l1, 0.0, bands["l1_band"], source=src + " (L1 of |u|)" + how),
                Figure("kinetic_energy_ratio", float(ke_ratio), ke_exact, bands["ke_band"], True,
                       "exact exp(-16 pi^2 t / Re)" + how),
            ]  # fmt: skip
        return [
            *errs,
            Figure("mass_drift", mass_drift, 0.0, 1e-14, source="mass is conserved exactly"),
            Figure(
                "momentum",
                mom / mom_scale,
                0.0,
                1e-10,
                source="total momentum, conserved by (3-5)/(3-6); relative to M U",
            ),
        ]

    def plot(self, run):
        plt = pyplot()

        d = run.diagnostics()
        if len(d.get("t", ())) < 2:
            return []
        re = float(run.config["re"])
        t = d["t"]
        b = -8.0 * math.pi**2 / re
        fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
        ax = axes[0]
        ax.semilogy(t, d["max_u"], label="SPH max |u|")
        ax.semilogy(t, self.U * np.exp(b * t), "k--", label="exact")
        ax.set_xlabel("t [L/U]")
        ax.set_ylabel("max |u| / U")
        ax.legend()
        ax.set_title("decay of max |u|")
        ax = axes[1]
        ax.plot(t, np.abs(d["max_u"] / (self.U * np.exp(b * t)) - 1.0))
        ax.set_yscale("log")
        ax.set_xlabel("t [L/U]")
        ax.set_ylabel(r"$|\max|u| \,/\, U e^{bt} - 1|$")
        ax.set_title("relative decay error, b = -8π²/Re")
        ax = axes[2]
        tl, f = _last_fluid(run)
        speed = np.sqrt(np.sum(f["u"] ** 2, axis=1))
        sc = ax.scatter(f["x"][:, 0], f["x"][:, 1], c=speed, s=2, cmap="viridis")
        fig.colorbar(sc, ax=ax, label="|u| / U")
        ax.set_aspect("equal")
        ax.set_xlabel("x / L")
        ax.set_ylabel("y / L")
        ax.set_title(f"particles at t = {tl:.3g} L/U")
        path = run.plots / "taylor_green.png"
        finish(fig, path)
        return [path]


# ---------------------------------------------------------------------------
# Wall-bounded cases (fixed ghost particles, Section 3.1.1)
# ---------------------------------------------------------------------------
def _wall_scheme_names() -> tuple[str, ...]:
    """Registered SPH variants, ``delta`` (the wall cases' default) first."""
    return ("delta", *sorted(n for n in schemes if n != "delta"))


def _snapshots(run):
    """``[(t, fluid arrays), ...]`` of every snapshot."""
    out = []
    for path in run.snapshots():
        attrs, groups = run.read(path)
        out.append((float(attrs["t"]), {k: np.asarray(v) for k, v in groups["fluid"].items()}))
    return out


def _nearest(snaps, t):
    return min(snaps, key=lambda s: abs(s[0] - t))


@cases.register()
class Hydrostatic(Case):
    r"""Still water in a tank under gravity, walls by fixed ghost particles."""

    name = "hydrostatic"
    description = (
        "Still water in a tank under gravity, ghost-particle walls (SPH, Section 3.1.1): "
        "pressure vs rho g depth, spurious speeds, load on the tank vs the weight."
    )
    runtime = "~15 s at nx=12, ~30 s at nx=20 (one thread of the loaded test machine)"
    time_unit = "sqrt(H/g)"
    methods = ("sph",)
    default_scheme = "delta"
    schemes = {"sph": _wall_scheme_names}
    params = (
        Param("nx", 20, "particles over the depth H", int, low=8, high=2000),
        Param("width", 1.0, "tank width / H", float, 0.25, 20.0),
        Param("re", 200.0, "sqrt(g H) H / nu", float, 1.0, 1e7),
        Param("mach", 0.1, "sqrt(g H) / c0", float, MACH_MIN, 0.5),
    )
    defaults = {"tf": 5.0, "cfl": 1.5, "output_dt": 0.5}
    smoke_args = ("--nx", "10")

    H = 1.0
    g = 1.0
    rho0 = 1.0
    #: tolerances, from measurements with a margin (docs/validation.md,
    #: tests/test_sph_wall_cases.py): largest pressure error below the top
    #: kernel layer (1.3% at nx = 12, 1.5% at nx = 20, at the corners), its
    #: mean (0.9% at nx = 12, 0.24% at 20: ``p_mean`` / nx), spurious speed
    #: over the second half of the run, load on the tank
    _tol = {"p_err": 0.03, "p_mean": 0.15, "u_max": 0.015, "load": 0.01}

    def validate(self, cfg):
        _check_scheme(cfg, self.default_scheme)

    def build(self, cfg):
        scheme = _check_scheme(cfg, self.default_scheme)
        H, g = self.H, self.g
        dx = H / cfg["nx"]
        width = round(cfg["width"] / dx) * dx
        lat = box_lattice([0.0, 0.0], [width, H], dx)
        fluid = Particles(lat.x, lat.volume, p=self.rho0 * g * (H - lat.x[:, 1]))
        tank = Wall(Rectangle([0.0, 0.0], [width, 1.5 * H]), solid="outside", name="tank")
        c0 = math.sqrt(g * H) / cfg["mach"]
        params = {
            "c0": c0,
            "rho0": self.rho0,
            "nu": math.sqrt(g * H) * H / cfg["re"],
            "gravity": [0.0, -g],
        }
        domain = Domain([-H, -H], [width + H, 3.0 * H])
        return schemes.get(scheme, "scheme")(
            fluid, domain, cfg["integrator"], walls=[tank], **params
        )

    def errors(self, f, nx):
        r"""``(max, mean)`` of :math:`|p - \rho_0 g (H - y)|/(\rho_0 g H)` below the top layer.

        The top kernel support (:math:`3 \times 1.33\,\Delta x`) is left out:
        there the free surface has settled by the compression of the column
        and the δ term's truncated support rounds the pressure.
        """
        H, g = self.H, self.g
        y = f["x"][:, 1]
        deep = y < H - 4.0 * H / nx
        err = np.abs(f["p"] - self.rho0 * g * (H - y))[deep] / (self.rho0 * g * H)
        return float(err.max()), float(err.mean())

    def summary(self, run):
        snaps = _snapshots(run)
        t, f = snaps[-1]
        p_max, p_mean = self.errors(f, int(run.config["nx"]))
        d = run.diagnostics()
        ug = math.sqrt(self.g * self.H)
        c0 = ug / float(run.config["mach"])
        late = d["t"] >= 0.5 * d["t"][-1]
        u_late = float(np.max(d["max_u"][late])) / ug
        weight = float(np.sum(f["m"])) * self.g
        load = float(-d["tank_fy"][-1]) / weight
        crossings = t * c0 / self.H
        src = f"rho0 g (H - y) at t = {t:.3g} ({crossings:.0f} sound-crossing times H/c0)"
        return [
            Figure("pressure_error_max", p_max, 0.0, self._tol["p_err"], source=src),
            Figure(
                "pressure_error_mean",
                p_mean,
                0.0,
                self._tol["p_mean"] / int(run.config["nx"]),
                source=src,
            ),
            Figure(
                "spurious_speed",
                u_late,
                0.0,
                self._tol["u_max"],
                source="max |u| / sqrt(g H) over the second half of the run",
            ),
            Figure(
                "tank_load_over_weight",
                load,
                1.0,
                self._tol["load"],
                source="-F_y on the tank by (3-9) / (M g)",
            ),
        ]


class _Channel(Case):
    r"""Flow between walls :math:`y = 0` and :math:`y = H`, periodic in :math:`x`.

    Scales: :math:`H = 1`, reference speed :math:`U = 1` (the centreline
    speed at steady state), :math:`\nu = UH/\mathrm{Re}`; the profile is
    checked at :math:`t = 0.02, 0.05, 0.1\,\mathrm{Re}` (fractions of the
    diffusion time :math:`H^2/\nu`) and at the final time.
    """

    time_unit = "H/U"
    methods = ("sph",)
    default_scheme = "delta"
    schemes = {"sph": _wall_scheme_names}
    params = (
        Param("nx", 20, "particles across the channel", int, low=10, high=1000),
        Param("re", 10.0, "Reynolds number U H / nu", float, 0.01, 1000.0),
        Param("mach", 0.1, "U / c0", float, MACH_MIN, 0.5),
        Param("lattice", "hex", "initial lattice (ghosts continue it)", str, choices=KINDS),
    )
    smoke_args = ("--nx", "12")
    check_fractions = (0.02, 0.05, 0.1)
    H = 1.0
    U = 1.0
    rho0 = 1.0
    #: bounds of max_i |u_i - u_exact(y_i)| / U at the check times and at the end
    tol = 0.02
    tol_final = 0.02

    def validate(self, cfg):
        _check_scheme(cfg, self.default_scheme)

    def nu(self, cfg):
        return self.U * self.H / cfg["re"]

    def length(self, cfg):
        """Period along x: a short one, the flow being one-dimensional.

        12 columns exceed the two kernel supports (with skin) that the
        minimum image needs.
        """
        return max(12, cfg["nx"] // 2) * self.H / cfg["nx"]

    def exact(self, y, t, cfg):
        raise NotImplementedError

    def walls(self, cfg):
        H = self.H
        return [
            Wall(Rectangle([-1.0, -H], [2.0, 0.0]), name="bottom"),
            Wall(Rectangle([-1.0, H], [2.0, 2.0 * H]), name="top"),
        ]

    def extra(self, cfg):
        return {}

    def build(self, cfg):
        scheme = _check_scheme(cfg, self.default_scheme)
        H = self.H
        dx = H / cfg["nx"]
        length = self.length(cfg)
        lat = box_lattice([0.0, 0.0], [length, H], dx, cfg["lattice"])
        fluid = Particles(lat.x, lat.volume)
        nrow = np.unique(lat.x[:, 1]).size
        cell = (length * nrow / len(lat), H / nrow)
        params = {
            "c0": self.U / cfg["mach"],
            "rho0": self.rho0,
            "nu": self.nu(cfg),
            **self.extra(cfg),
        }
        domain = Domain([0.0, -H], [length, 2.0 * H], periodic=(True, False))
        return schemes.get(scheme, "scheme")(
            fluid,
            domain,
            cfg["integrator"],
            walls=self.walls(cfg),
            ghost_lattice=(cfg["lattice"], cell, (0.0, 0.0)),
            **params,
        )

    def profile_error(self, f, t, cfg):
        """``max_i |u_x,i - u(y_i, t)| / U`` and ``max_i |u_y,i| / U``."""
        ue = self.exact(f["x"][:, 1], t, cfg)
        return (
            float(np.max(np.abs(f["u"][:, 0] - ue)) / self.U),
            float(np.max(np.abs(f["u"][:, 1])) / self.U),
        )

    def summary(self, run):
        cfg = run.config
        snaps = _snapshots(run)
        figs = []
        re = float(cfg["re"])
        for k, frac in enumerate(self.check_fractions):
            t_want = frac * re
            if t_want > snaps[-1][0] * (1 + 1e-9):
                continue
            t, f = _nearest(snaps, t_want)
            err, _ = self.profile_error(f, t, cfg)
            figs.append(
                Figure(
                    f"profile_error_{k + 1}",
                    err,
                    0.0,
                    self.tol,
                    source=f"analytic series at t = {t:.4g} (= {t / re:.3g} H^2/nu)",
                )
            )
        t, f = snaps[-1]
        err, v = self.profile_error(f, t, cfg)
        figs.append(
            Figure(
                "profile_error_final", err, 0.0, self.tol_final, source=f"analytic at t = {t:.4g}"
            )
        )
        figs.append(Figure("cross_velocity", v, 0.0, self.tol, source="max |v| / U, exact 0"))
        figs.extend(self.load_figures(run, f, t))
        return figs

    def load_figures(self, run, f, t):
        return []


def _poiseuille_series(y, t, force, nu, H, terms=400):
    y = np.asarray(y, dtype=np.float64)
    u = force / (2.0 * nu) * y * (H - y)
    for n in range(1, 2 * terms, 2):
        u -= (
            4.0 * force * H * H / (nu * math.pi**3 * n**3)
            * np.sin(n * math.pi * y / H)
            * math.exp(-(n * math.pi) ** 2 * nu * t / (H * H))
        )  # fmt: skip
    return u


def _couette_series(y, t, U, nu, H, terms=400):
    y = np.asarray(y, dtype=np.float64)
    u = U * y / H
    if t <= 0.0:
        return np.where(y >= H, U, 0.0) + 0.0 * u
    for n in range(1, terms + 1):
        u += (
            2.0 * U * (-1) ** n / (n * math.pi)
            * np.sin(n * math.pi * y / H)
            * math.exp(-(n * math.pi) ** 2 * nu * t / (H * H))
        )  # fmt: skip
    return u


@cases.register()
class Poiseuille(_Channel):
    r"""Body-force driven channel flow from rest (transient series and steady parabola)."""

    name = "poiseuille"
    description = (
        "Plane Poiseuille flow from rest driven by a body force between no-slip ghost-particle "
        "walls, periodic in x (SPH): profile vs the transient series and the parabola."
    )
    runtime = "~40 s at nx=20, Re=10 (one thread of the loaded test machine)"
    defaults = {"tf": 6.0, "cfl": 1.5, "output_dt": 0.2}
    # Measured (hex lattice, Re = 10): transient errors 0.9-1.3% at nx = 12,
    # 0.3-1.1% at nx = 20; steady (t = 6) 4.4% at nx = 12, 3.4% at nx = 20,
    # from the bulk: the Monaghan-Gingold operator of (3-6) on a lattice whose
    # rows slide past each other underestimates the shear viscosity by 1-8%
    # at eps/dx = 1.33 (1.3% on the hex lattice, 6-8% on square and sheared
    # ones), a lattice bias that does not vanish with dx at fixed eps/dx.
    tol = 0.02
    tol_final = 0.06

    def force(self, cfg):
        """Body force giving centreline speed :math:`U` at steady state: :math:`8\\nu U/H^2`."""
        return 8.0 * self.nu(cfg) * self.U / self.H**2

    def extra(self, cfg):
        return {"gravity": [self.force(cfg), 0.0]}

    def exact(self, y, t, cfg):
        return _poiseuille_series(y, t, self.force(cfg), self.nu(cfg), self.H)

    def load_figures(self, run, f, t):
        # at steady state the walls carry the whole body force: F_x = M F
        d = run.diagnostics()
        cfg = run.config
        total = float(np.sum(f["m"])) * self.force(cfg)
        fx = float(d["bottom_fx"][-1] + d["top_fx"][-1])
        # the share still accelerating the fluid: M dU_mean/dt = M F sum 8/(pi n)^2 e^(..)
        k = self.nu(cfg) * t / self.H**2
        accel = sum(
            8.0 / (math.pi * n) ** 2 * math.exp(-((n * math.pi) ** 2) * k) for n in range(1, 801, 2)
        )
        return [
            Figure(
                "wall_friction_ratio",
                fx / (total * (1.0 - accel)),
                1.0,
                self.tol,
                source=f"F_x on both walls by (3-9) / (M F - M dU_mean/dt) at t = {t:.4g}",
            )
        ]


@cases.register()
class Couette(_Channel):
    r"""Couette flow started by the top wall sliding at :math:`U` (transient series and line)."""

    name = "couette"
    description = (
        "Couette flow from rest, top ghost-particle wall sliding at U, periodic in x (SPH): "
        "profile vs the transient series and the linear steady profile."
    )
    runtime = "~40 s at nx=20, Re=10 (one thread of the loaded test machine)"
    defaults = {"tf": 6.0, "cfl": 1.5, "output_dt": 0.2}
    # Measured (hex lattice, Re = 10): 2.9% at t = 0.2 (the impulsive start's
    # layer is a few particles thick), 1.4% at t = 1 with nx = 12, 1.8% and
    # 1.0% with nx = 20; steady 0.27% and 0.35% (a linear profile, which the
    # viscous operator's lattice bias does not see).
    tol = 0.04
    tol_final = 0.01

    def walls(self, cfg):
        H = self.H
        return [
            Wall(Rectangle([-1.0, -H], [2.0, 0.0]), name="bottom"),
            Wall(
                Rectangle([-1.0, H], [2.0, 2.0 * H]),
                surface_velocity=(self.U, 0.0),
                name="top",
            ),
        ]

    def exact(self, y, t, cfg):
        return _couette_series(y, t, self.U, self.nu(cfg), self.H)

    def load_figures(self, run, f, t):
        # wall shear stress tau = rho nu du/dy on each wall, times the period
        d = run.diagnostics()
        cfg = run.config
        length = self.length(cfg)
        nu = self.nu(cfg)
        eps = 1e-6 * self.H
        y = np.array([0.0, eps, self.H - eps, self.H])
        u = self.exact(y, t, cfg)
        tau_b = self.rho0 * nu * (u[1] - u[0]) / eps
        tau_t = self.rho0 * nu * (u[3] - u[2]) / eps
        ratio = 0.5 * (float(d["bottom_fx"][-1]) / (tau_b * length))
        ratio += 0.5 * (-float(d["top_fx"][-1]) / (tau_t * length))
        return [
            Figure(
                "wall_shear_ratio",
                ratio,
                1.0,
                1.0 / int(cfg["nx"]),
                source=f"F_x on each wall by (3-9) / (rho nu du/dy L), mean of both, at t = {t:.4g}"
                " (first order in dx: the first fluid rows feel a weaker viscous term)",
            ),
        ]


@cases.register()
class DamBreak(Case):
    r"""Collapse of a water column :math:`a \times 2a` in a tank :math:`4a` long.

    The column stands at the left wall of a closed tank (ghost-particle
    walls, free-slip by default: the experiments' bottom friction is not the
    point at this scale), hydrostatic pressure, :math:`p_0 = 0` at the free
    surface, and collapses at :math:`t = 0` (no gate). The surge front
    :math:`z` (the largest particle abscissa plus half a spacing) is compared,
    as :math:`Z = z/a` against :math:`T = t\sqrt{2g/a}`, with Martin & Moyce
    (1952, :math:`n^2 = 2`, :math:`a` = 2.25 in and 1.125 in) and Koshizuka
    & Oka (1996). Viscosity is the δ-SPH practice's artificial one,
    :math:`\nu = \alpha h c_0 / (2(n+2))` (method notes). Inviscid
    simulations without a gate run ahead of the experiments (whose gate
    opening delays the start and whose bottom friction slows the front), by
    about 10% at :math:`T \approx 2`; the tolerance says so.
    """

    name = "dam-break"
    description = (
        "2D dam break (column a x 2a, tank 4a) with ghost-particle walls and a free surface "
        "(SPH): surge front vs Martin & Moyce (1952) and Koshizuka & Oka (1996)."
    )
    runtime = "~40 s at nx=20 (one thread of the loaded test machine)"
    time_unit = "sqrt(a/g)"
    methods = ("sph",)
    default_scheme = "delta"
    schemes = {"sph": _wall_scheme_names}
    params = (
        Param("nx", 20, "particles across the column width a", int, low=8, high=1000),
        Param("alpha", 0.02, "artificial viscosity alpha (nu = alpha h c0 / 8)", float, 0.0, 1.0),
        Param("mach", 0.1, "sqrt(2 g 2a) / c0", float, MACH_MIN, 0.5),
        Param("slip", "free-slip", "wall condition", str, choices=("free-slip", "no-slip")),
    )
    defaults = {"tf": 2.0, "cfl": 1.5, "output_dt": 0.05}
    smoke_args = ("--nx", "8")
    a = 1.0
    g = 1.0
    rho0 = 1.0
    #: mean relative deviation |Z - Z_exp| / Z_exp over the data with T <= T_end. The band
    #: is widened to absorb a known error: the experiments' gate opens in a finite time,
    #: so their fronts lag an instantaneous, inviscid release (measured 10-12 % at
    #: nx = 20, docs/validation.md); 15 % holds that lag, not the scheme's accuracy.
    tol = 0.15
    refs = (
        ("martin_moyce_a2.25in", "dambreak_martin_moyce_a2.25in.csv"),
        ("martin_moyce_a1.125in", "dambreak_martin_moyce_a1.125in.csv"),
        ("koshizuka_oka", "dambreak_koshizuka_oka_exp.csv"),
    )

    def validate(self, cfg):
        _check_scheme(cfg, self.default_scheme)

    def build(self, cfg):
        scheme = _check_scheme(cfg, self.default_scheme)
        a, g = self.a, self.g
        dx = a / cfg["nx"]
        lat = box_lattice([0.0, 0.0], [a, 2.0 * a], dx)
        fluid = Particles(lat.x, lat.volume, p=self.rho0 * g * (2.0 * a - lat.x[:, 1]))
        tank = Wall(
            Rectangle([0.0, 0.0], [4.0 * a, 3.0 * a]),
            solid="outside",
            slip=cfg["slip"],
            name="tank",
        )
        c0 = math.sqrt(2.0 * g * 2.0 * a) / cfg["mach"]
        model_cls = schemes.get(scheme, "scheme")
        h = model_cls.parameters.get("h_over_dx") or 1.33
        nu = cfg["alpha"] * h * dx * c0 / 8.0
        params = {"c0": c0, "rho0": self.rho0, "nu": nu, "gravity": [0.0, -g]}
        domain = Domain([-a, -a], [5.0 * a, 4.0 * a])
        return model_cls(fluid, domain, cfg["integrator"], walls=[tank], **params)

    def fronts(self, run):
        """``(T, Z)`` of every snapshot."""
        dx = self.a / int(run.config["nx"])
        T, Z = [], []
        for t, f in _snapshots(run):
            T.append(t * math.sqrt(2.0 * self.g / self.a))
            Z.append((float(f["x"][:, 0].max()) + 0.5 * dx) / self.a)
        return np.array(T), np.array(Z)

    def summary(self, run):
        from .. import data

        T, Z = self.fronts(run)
        figs = []
        for name, fname in self.refs:
            ref = data.columns(fname)
            sel = (ref["T"] > 0.0) & (ref["T"] <= T[-1]) & (ref["Z"] < 3.9)
            if not sel.any():
                continue
            z = np.interp(ref["T"][sel], T, Z)
            dev = float(np.mean(np.abs(z - ref["Z"][sel]) / ref["Z"][sel]))
            figs.append(
                Figure(
                    f"front_deviation_{name}",
                    dev,
                    0.0,
                    self.tol,
                    source=f"{data.source(fname)[1]}; mean |Z - Z_exp|/Z_exp over "
                    f"{int(sel.sum())} points with T <= {T[-1]:.3g}; band widened to 15 % to "
                    "absorb a known error (the experiments' gate delays their front; the "
                    "simulation's release is instantaneous)",
                )
            )
        return figs


def _lid(u_lid, top):
    """Surface velocity of a cavity's walls: ``u_lid`` along the top side only."""

    def velocity(xw, t):
        out = np.zeros_like(xw)
        out[xw[:, 1] >= top - 1e-12, 0] = u_lid
        return out

    return velocity


def _line_values(f, points, nx):
    """First-order MLS interpolation of the fluid velocity at ``points``."""
    from ..core.kernels import get_kernel
    from ..core.neighbours import NeighbourList
    from ..sph import equations as eq
    from ..sph.ghosts import COND_MAX

    k = get_kernel("gaussian", 2)
    h = k.h_over_dx / nx
    rc = k.radius(h)
    x = np.ascontiguousarray(f["x"])
    nl = NeighbourList(points, rc, sources=x, geometry=False)
    val = np.empty((len(points), 2))
    grad = np.empty((len(points), 2, 2))
    info = np.empty((len(points), 2))
    fields = np.ascontiguousarray(f["u"])
    eq.mls_interpolate_2d(
        0, k.sigma, h, rc * rc, np.ascontiguousarray(points), x, f["m"] / f["rho"], fields,
        nl.offsets, nl.indices, np.zeros(2), COND_MAX, val, grad, info,
    )  # fmt: skip
    return val


@cases.register()
class Cavity(Case):
    r"""Lid-driven square cavity, :math:`Re = UL/\nu` = 100 or 1000, against Ghia et al. (1982).

    Unit cavity, lid :math:`u = U` along :math:`y = L` (a sliding ghost-particle
    wall), no-slip elsewhere, from rest. The figures are the largest
    deviations of :math:`u(0.5, y)` and :math:`v(x, 0.5)` (first-order MLS
    interpolation of the particles) from Ghia's Tables I and II, in units
    of :math:`U`, at the final time (the flow is steady by
    :math:`t \approx 15\,L/U` at Re = 100 and about :math:`50\,L/U` at
    Re = 1000; their interior points only, the wall values being imposed).
    Ghia's tables exist for Re = 100 and 1000 here; at any other Re the
    figures are reported as not applicable (NaN).
    """

    name = "cavity"
    description = (
        "Lid-driven cavity at Re = 100 or 1000 with ghost-particle walls and a sliding lid (SPH): "
        "centreline profiles vs Ghia, Ghia & Shin (1982)."
    )
    runtime = "Re 100: ~1 min at nx=20, ~15 min at nx=30; Re 1000: ~15 min CPU at nx=60, tf=40"
    time_unit = "L/U"
    methods = ("sph",)
    default_scheme = "delta-plus"
    schemes = {"sph": lambda: ("delta-plus", *sorted(n for n in schemes if n != "delta-plus"))}
    params = (
        Param("nx", 30, "particles per side", int, low=12, high=2000),
        Param(
            "re", 100.0, "Reynolds number U L / nu (Ghia's tables: 100, 1000)", float, 1.0, 1000.0
        ),
        Param("mach", 0.1, "U / c0", float, MACH_MIN, 0.5),
        Param("lattice", "hex", "initial lattice (ghosts continue it)", str, choices=KINDS),
    )
    defaults = {"tf": 15.0, "cfl": 1.5, "output_dt": 1.0}
    smoke_args = ("--nx", "12")
    U = 1.0
    L = 1.0
    rho0 = 1.0
    #: largest deviation from Ghia's interior points, in U (see docs/validation.md)
    tol = 0.05

    def validate(self, cfg):
        _check_scheme(cfg, self.default_scheme)

    def build(self, cfg):
        scheme = _check_scheme(cfg, self.default_scheme)
        L = self.L
        dx = L / cfg["nx"]
        lat = box_lattice([0.0, 0.0], [L, L], dx, cfg["lattice"])
        fluid = Particles(lat.x, lat.volume)
        nrow = np.unique(lat.x[:, 1]).size
        cell = (L * nrow / len(lat), L / nrow)
        box = Wall(
            Rectangle([0.0, 0.0], [L, L]),
            solid="outside",
            surface_velocity=_lid(self.U, L),
            name="cavity",
        )
        params = {"c0": self.U / cfg["mach"], "rho0": self.rho0, "nu": self.U * L / cfg["re"]}
        domain = Domain([-L, -L], [2.0 * L, 2.0 * L])
        return schemes.get(scheme, "scheme")(
            fluid,
            domain,
            cfg["integrator"],
            walls=[box],
            ghost_lattice=(cfg["lattice"], cell, (0.0, 0.0)),
            **params,
        )

    #: Reynolds numbers with a shipped Ghia table
    tables = (100, 1000)

    def profiles(self, f, nx, re=100):
        """Ghia's points and the SPH ``u(0.5, y)``, ``v(x, 0.5)`` there (interior points)."""
        from .. import data

        gu = data.columns(f"ghia_re{re}_u.csv")
        gv = data.columns(f"ghia_re{re}_v.csv")
        iu = (gu["y"] > 0.0) & (gu["y"] < 1.0)
        iv = (gv["x"] > 0.0) & (gv["x"] < 1.0)
        pu = np.column_stack([np.full(iu.sum(), 0.5), gu["y"][iu]])
        pv = np.column_stack([gv["x"][iv], np.full(iv.sum(), 0.5)])
        u = _line_values(f, pu, nx)[:, 0]
        v = _line_values(f, pv, nx)[:, 1]
        return (gu["y"][iu], gu["u"][iu], u), (gv["x"][iv], gv["v"][iv], v)

    def summary(self, run):
        cfg = run.config
        t, f = _snapshots(run)[-1]
        re = float(cfg["re"])
        table = int(re) if re in self.tables else 100
        (_, ug, us), (_, vg, vs) = self.profiles(f, int(cfg["nx"]), table)
        src = f"Ghia, Ghia & Shin (1982) Re = {table}, Table %s, at t = {t:.3g}"
        figs = [
            Figure("u_centreline_error", float(np.max(np.abs(us - ug))), 0.0, self.tol,
                   source=src % "I (u on x = 0.5)"),
            Figure("v_centreline_error", float(np.max(np.abs(vs - vg))), 0.0, self.tol,
                   source=src % "II (v on y = 0.5)"),
        ]  # fmt: skip
        if re not in self.tables:
            tables = " and ".join(f"{k:g}" for k in sorted(self.tables))
            figs = [
                Figure.unchecked(
                    f.name,
                    float("nan"),
                    f"no reference at Re = {cfg['re']:g} (Ghia et al. tabulate Re = {tables})",
                )
                for f in figs
            ]
        return figs

    def plot(self, run):
        """Centreline profiles against Ghia's points, and the speed of the particles."""
        plt = pyplot()

        snaps = _snapshots(run)
        if not snaps:
            return []
        cfg = run.config
        re = float(cfg["re"])
        table = int(re) if re in self.tables else 100
        t, f = snaps[-1]
        nx = int(cfg["nx"])
        line = np.linspace(0.0, self.L, 101)[1:-1]
        mid = np.full_like(line, 0.5 * self.L)
        us = _line_values(f, np.column_stack([mid, line]), nx)[:, 0]
        vs = _line_values(f, np.column_stack([line, mid]), nx)[:, 1]
        (yg, ug, _), (xg, vg, _) = self.profiles(f, nx, table)
        fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
        axes[0].plot(us, line, "b-", label=f"SPH, nx = {nx}")
        axes[0].plot(ug, yg, "ko", mfc="none", label=f"Ghia et al. 1982, Re = {table}")
        axes[0].set_xlabel("u(0.5, y) / U")
        axes[0].set_ylabel("y / L")
        axes[1].plot(line, vs, "b-", label=f"SPH, nx = {nx}")
        axes[1].plot(xg, vg, "ko", mfc="none", label=f"Ghia et al. 1982, Re = {table}")
        axes[1].set_xlabel("x / L")
        axes[1].set_ylabel("v(x, 0.5) / U")
        for ax in axes[:2]:
            ax.legend(fontsize=8)
            ax.set_title(f"Re = {re:g}, t = {t:.3g} L/U")
        speed = np.sqrt(np.sum(f["u"] ** 2, axis=1))
        sc = axes[2].scatter(f["x"][:, 0], f["x"][:, 1], c=speed, s=3, cmap="viridis")
        fig.colorbar(sc, ax=axes[2], label="|u| / U")
        axes[2].set_aspect("equal")
        axes[2].set_xlabel("x / L")
        axes[2].set_ylabel("y / L")
        axes[2].set_title(f"particle speed, t = {t:.3g} L/U")
        path = run.plots / "cavity.png"
        finish(fig, path)
        return [path]
