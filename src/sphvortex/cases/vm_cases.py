r"""Cases of the viscous vortex method (Section 3.2) with exact or published references.

``lamb-oseen``
    A point vortex diffusing in free space is the Lamb–Oseen vortex
    :math:`\omega = \Gamma e^{-r^2/4\nu t}/(4\pi\nu t)`; the peak vorticity
    after many Stokes and advection steps is compared with
    :math:`\Gamma/(4\pi\nu t)`.
``vortex-pair``
    Two Lamb–Oseen vortices of circulation :math:`\Gamma` a distance :math:`d`
    apart: a co-rotating pair turns at :math:`\Omega = 2\Gamma/(2\pi d^2)`, a
    counter-rotating pair translates at :math:`\Gamma/(2\pi d)` (Lamb 1932, §155),
    up to :math:`O(e^{-d^2/a^2})` and :math:`O((a/d)^4)` core corrections.
``impulsive-cylinder``
    The impulsively started circular cylinder; at small
    :math:`T = Ut/R` the drag follows the boundary-layer solution
    :math:`C_d = 4\sqrt{2\pi/(Re\,T)}` (leading order; Bar-Lev & Yang 1975,
    Collins & Dennis 1973), friction and pressure each half.
``cylinder``
    Periodic shedding behind a circular cylinder at :math:`Re = 100\dots200`:
    Strouhal number against Williamson's fit, mean drag and lift amplitude
    against 2D simulations.
``cylinder-pair``
    Two equal cylinders side by side or in tandem (several bodies in one
    coupled BIE): Kelvin's theorem per body and the early mirror symmetry of
    the per-body loads.

The cylinder's physics (diameter :math:`D = 1`, speed :math:`U = 1` along
:math:`+x`, :math:`Re = UD/\nu`, time unit :math:`D/U`,
:math:`C_d = F_x/(\tfrac12\rho U^2 D)`) lives in :class:`CylinderFlow`; the
method-specific build is separate, so other solvers can be added to
``methods``.
"""

from __future__ import annotations

import math

import numpy as np

from ..config import Param
from ..core.vortex_cores import cores
from ..errors import ConfigError
from ..io.atomic import save_figure
from ..post.plots import field_colorbar, fixed_scale_if_roundoff
from ..sph.lattice import KINDS as LATTICES
from .base import MACH_MIN, Case, Figure, cases

_CORES = tuple(cores)

#: a shedding figure (St, mean Cd, Cl amplitude) is checked only over at least this
#: many saturated lift periods (see sphvortex.post.signals.saturated_periods)
MIN_SATURATED_PERIODS = 4
#: how close a period's length and amplitude must be to the last one's to be saturated
SATURATION_TOLERANCE = 0.1


def _diffusion_names() -> tuple[str, ...]:
    from ..vortex.diffusion import diffusion_schemes

    return tuple(diffusion_schemes)


def _vm_params(
    drop_tol: float = 1e-10,
    core_ratio: float = 1.0,
    wake_cut: float | None = None,
    band_spacing: float = 1.0,
) -> tuple[Param, ...]:
    """Options of the vortex method shared by all its cases."""
    return (
        Param("core", "gaussian-2", "regularized core of K_ε (3-19)", str, choices=_CORES),
        Param("core_ratio", core_ratio, "core radius ε / grid spacing h", float, 0.0, 10.0, True),
        Param("diffusion", "lamb-oseen-grid", "diffusion scheme", str, choices=_diffusion_names()),
        Param("diffusion_every", 1, "k in Δt_d = k Δt", int, low=1, high=1000),
        Param("drop_tol", drop_tol, "drop new vortices below this × max|Γ|", float, 0.0, 1e-2),
        Param(
            "grid_h",
            None,
            "lamb-oseen-grid: Cartesian spacing h (default √(2νΔt_d), at most 3√(νΔt_d))",
            float,
            0.0,
            low_open=True,
        ),
        Param(
            "band_spacing",
            band_spacing,
            "lamb-oseen-grid: normal and tangential spacing of the body-fitted grid / h",
            float,
            0.0,
            3.0,
            low_open=True,
        ),
        Param("max_particles", None, "upper bound of the vortex count", int, low=1),
        Param(
            "wake_cut",
            wake_cut,
            "remove vortices this far downstream of the body, circulation accounted [D]",
            float,
            0.0,
            low_open=True,
        ),
        Param(
            "far_wake",
            "merged",
            "the cut vortices: merged, carried by the stream and still inducing velocity; "
            "or dropped",
            str,
            choices=("merged", "dropped"),
        ),
        Param(
            "far_cell",
            None,
            "merge cell of the far wake [D] (default 0.5)",
            float,
            0.0,
            low_open=True,
        ),
        Param("fmm_tol", 1e-6, "relative tolerance of the fast sum", float, 1e-14, 1e-2),
        Param(
            "probes",
            None,
            "probes x1,y1,x2,y2,...: velocity and pressure in diagnostics.csv every step",
            list,
            min_items=2,
        ),
    )


def _vm_model(cfg: dict, cls=None, **kw):
    """The vortex method of a case's configuration; ``cls`` a subclass of
    :class:`~sphvortex.vortex.scheme.VortexMethod` to build instead (its own
    parameters in ``kw``)."""
    from ..vortex.scheme import VortexMethod

    opts = {}
    if cfg["diffusion"] == "lamb-oseen-grid":
        opts["drop_tol"] = cfg["drop_tol"]
        # the scheme's own bound, named by the option the user gave
        scale = math.sqrt(kw.get("nu", 0.0) * cfg["dt"] * cfg["diffusion_every"])
        hmax = 3.0 * scale
        h = cfg.get("grid_h")
        if h is not None:
            if h > hmax * (1 + 1e-12):
                raise ConfigError("grid_h", f"got {h}; allowed: (0, 3√(νΔt_d) = {hmax:.4g}]")
            opts["h"] = h
        ratio = cfg.get("band_spacing", 1.0)
        if ratio != 1.0 and scale > 0.0:
            d = ratio * (math.sqrt(2.0) * scale if h is None else h)
            if d > hmax * (1 + 1e-12):
                raise ConfigError(
                    "band_spacing",
                    f"got {ratio}: a spacing of {d:.4g}; allowed: at most 3√(νΔt_d) = {hmax:.4g}",
                )
            opts["dn"] = opts["ds"] = d
    elif cfg.get("grid_h") is not None:
        raise ConfigError("grid_h", f"applies to lamb-oseen-grid only, not {cfg['diffusion']}")
    return (cls or VortexMethod)(
        cfg["integrator"],
        dt=cfg["dt"],
        core=cfg["core"],
        core_ratio=cfg["core_ratio"],
        diffusion=cfg["diffusion"],
        diffusion_every=cfg["diffusion_every"],
        diffusion_options=opts,
        max_particles=cfg["max_particles"],
        wake_cut=cfg["wake_cut"],
        far_wake=cfg["far_wake"],
        far_cell=cfg["far_cell"],
        probes=_probes(cfg.get("probes")),
        fmm_tol=cfg["fmm_tol"],
        seed=cfg["seed"],
        **kw,
    )


def _probes(values):
    if values is None:
        return None
    if len(values) % 2:
        raise ConfigError("probes", f"got {len(values)} numbers; allowed: x, y pairs")
    return np.reshape(np.asarray(values, dtype=float), (-1, 2))


def _lamb_oseen_particles(model, gamma: float, centre, age: float):
    """Grid particles of a Lamb–Oseen vortex of age ``age`` on the model's lattice."""
    from ..vortex.diffusion import LambOseenGrid

    init = LambOseenGrid(model.nu, age, h=model.h, drop_tol=model.diffusion.drop_tol)
    res = init.diffuse(np.array([centre], dtype=float), np.array([gamma]))
    return res.x, res.gamma, res.area


def _sph_scheme_names() -> tuple[str, ...]:
    # delta-plus first: its shifting keeps the particles off the strongly curved wall
    # at D/dx = 10, where plain delta lets them into the cylinder by t = 1.4
    from ..sph import schemes

    return ("delta-plus", *sorted(n for n in schemes if n != "delta-plus"))


def _require_dt(cfg):
    if cfg.get("dt") is None:
        raise ConfigError("dt", "the vortex method needs a fixed time step: give --dt")


# ---- lamb-oseen -------------------------------------------------------------------------
@cases.register()
class LambOseen(Case):
    r"""A diffusing point vortex (3-11) against the Lamb–Oseen solution.

    The vortex starts as a Lamb–Oseen vortex of age :math:`t_0` sampled on the
    Cartesian lattice, then runs through the full step (velocity, diffusion
    (3-17), RK4 advection); its peak vorticity at :math:`t` is compared with
    :math:`\Gamma/(4\pi\nu(t_0 + t))`. The defaults keep :math:`\Delta t\,
    \omega_{max}/2 = 0.02` so the advection (a rigid swirl that leaves the
    exact solution unchanged) is resolved:
    :math:`\Delta t\,\omega_{max}/2 = 0.04`.
    """

    name = "lamb-oseen"
    description = "Diffusing point vortex vs the exact Lamb–Oseen vorticity (3-17)."
    runtime = "~30 s"
    time_unit = "L²/Γ"
    methods = ("vm",)
    schemes = {"vm": ("viscous",)}
    params = (
        Param("gamma", 0.1, "circulation Γ", float, low=0.0, low_open=True),
        Param("nu", 0.01, "kinematic viscosity ν", float, low=0.0, low_open=True),
        Param("t0", 1.0, "initial age of the vortex", float, low=0.0, low_open=True),
        *_vm_params(),
    )
    defaults = {"tf": 2.0, "dt": 0.1, "cfl": 1.0}
    smoke_args = ("--t0", "0.2")

    def validate(self, cfg):
        _require_dt(cfg)

    def build(self, cfg):
        model = _vm_model(cfg, nu=cfg["nu"], u_inf=(0.0, 0.0))
        x, g, a = _lamb_oseen_particles(model, cfg["gamma"], (0.0, 0.0), cfg["t0"])
        model.set_particles(x, g, a)
        return model

    @staticmethod
    def peak(gamma, nu, t):
        r"""Exact peak vorticity :math:`\Gamma/(4\pi\nu t)`."""
        return gamma / (4.0 * math.pi * nu * t)

    def summary(self, run):
        cfg = run.config
        d = run.diagnostics()
        t = float(d["t"][-1])
        ref = self.peak(cfg["gamma"], cfg["nu"], cfg["t0"] + t)
        c = d["circulation"]
        return [
            Figure(
                "peak_vorticity",
                float(d["omega_max"][-1]),
                ref,
                1e-4,
                True,
                "Lamb–Oseen ω(0, t) = Γ/(4πν t)",
                "Γ/L²",
            ),
            Figure(
                "circulation_drift",
                float(np.max(np.abs(c - c[0])) / cfg["gamma"]),
                0.0,
                1e-12,
                source="Kelvin: circulation is conserved (normalised weights)",
            ),
        ]


# ---- vortex pair ------------------------------------------------------------------------
@cases.register()
class VortexPair(Case):
    r"""Two viscous vortices: co-rotating rate or counter-rotating translation speed.

    Each vortex is a Lamb–Oseen vortex of core :math:`a_0 = \sqrt{4\nu t_0}`
    at :math:`(\pm d/2, 0)`, with circulations :math:`\Gamma, \pm\Gamma`. The
    co-rotating pair's orientation comes from the central second moments of
    the whole field (:math:`\tan 2\theta = 2M_{xy}/(M_{xx} - M_{yy})`), the
    counter-rotating pair's position from the centroid of the positive
    vorticity; rates are least-squares slopes over the run.
    """

    name = "vortex-pair"
    description = "Co-/counter-rotating viscous vortex pair: rotation rate or translation speed."
    runtime = "~40 s"
    time_unit = "d²/Γ"
    methods = ("vm",)
    schemes = {"vm": ("viscous",)}
    params = (
        Param("kind", "co", "co- or counter-rotating", str, choices=("co", "counter")),
        Param("gamma", 1.0, "circulation Γ of each vortex", float, low=0.0, low_open=True),
        Param("d", 1.0, "separation d", float, low=0.0, low_open=True),
        Param("a0", 0.1, "initial core radius a0 = sqrt(4 ν t0) [d]", float, 0.0, 0.3, True),
        Param("nu", 1e-3, "kinematic viscosity ν", float, low=0.0, low_open=True),
        *_vm_params(drop_tol=1e-6),
    )
    defaults = {"tf": 1.0, "dt": 0.05, "cfl": 1.0, "output_dt": 0.1}
    smoke_args = ("--a0", "0.1", "--nu", "1e-3")

    def validate(self, cfg):
        _require_dt(cfg)

    def build(self, cfg):
        model = _vm_model(cfg, nu=cfg["nu"], u_inf=(0.0, 0.0))
        d, g = cfg["d"], cfg["gamma"]
        age = cfg["a0"] ** 2 / (4.0 * cfg["nu"])
        g2 = g if cfg["kind"] == "co" else -g
        x1, g1, a1 = _lamb_oseen_particles(model, g, (0.5 * d, 0.0), age)
        x2, gb, a2 = _lamb_oseen_particles(model, g2, (-0.5 * d, 0.0), age)
        model.set_particles(np.vstack([x1, x2]), np.concatenate([g1, gb]), np.concatenate([a1, a2]))
        return model

    @staticmethod
    def reference(kind: str, gamma: float, d: float) -> float:
        r""":math:`\Omega = 2\Gamma/(2\pi d^2)` (co) or :math:`V = \Gamma/(2\pi d)` (counter)."""
        if kind == "co":
            return 2.0 * gamma / (2.0 * math.pi * d * d)
        return gamma / (2.0 * math.pi * d)

    @staticmethod
    def pair_angle(x, g) -> float:
        """Angle of the line joining the vorticity centroids of the two vortices.

        The field is split by the line through the centre of vorticity normal
        to the principal axis of its second moments. The centroids, not the
        moment axis, are what the reference rate describes: the cores deform
        under each other's strain and tilt the moment axis by a few per cent
        of the rotation.
        """
        c = (g @ x) / g.sum()
        r = x - c
        m = (g[:, None] * r).T @ r
        _, v = np.linalg.eigh(m)
        side = r @ v[:, 1] > 0.0
        c1 = (g[side] @ x[side]) / g[side].sum()
        c2 = (g[~side] @ x[~side]) / g[~side].sum()
        dx = c1 - c2
        return math.atan2(dx[1], dx[0])

    def measured(self, run, kind: str) -> float:
        if kind == "co":
            t, th = [], []
            for path in run.snapshots():
                attrs, groups = run.read(path)
                p = groups["particles"]
                t.append(float(attrs["t"]))
                th.append(self.pair_angle(p["x"], p["gamma"]))
            # the joining line is defined modulo pi: unwrap twice the angle
            th = 0.5 * np.unwrap(2.0 * np.array(th))
            return float(np.polyfit(t, th, 1)[0]) if len(t) > 2 else math.nan
        d = run.diagnostics()
        # the pair moves along -y (each vortex is carried by the other's field)
        return float(-np.polyfit(d["t"], d["centroid_pos_y"], 1)[0])

    def summary(self, run):
        cfg = run.config
        ref = self.reference(cfg["kind"], cfg["gamma"], cfg["d"])
        name = "rotation_rate" if cfg["kind"] == "co" else "translation_speed"
        return [
            Figure(
                name,
                self.measured(run, cfg["kind"]),
                ref,
                5e-3,
                True,
                "point-vortex pair, Lamb (1932) §155",
                "Γ/d²" if cfg["kind"] == "co" else "Γ/d",
            )
        ]


# ---- cylinder: physics ------------------------------------------------------------------
class CylinderFlow(Case):
    r"""A circular cylinder of diameter :math:`D = 1` in a stream :math:`U = 1` along :math:`+x`.

    :math:`Re = UD/\nu`; times in :math:`D/U`; :math:`C_d = F_x/(\tfrac12\rho U^2 D)`,
    :math:`C_l = F_y/(\tfrac12\rho U^2 D)` with :math:`\rho = 1`.
    """

    time_unit = "D/U"
    D = 1.0
    U = 1.0

    @classmethod
    def nu(cls, re: float) -> float:
        return cls.U * cls.D / re

    def validate(self, cfg):
        _require_dt(cfg)

    def build(self, cfg):
        if cfg["method"] == "vm":
            return self.build_vm(cfg)
        raise ConfigError("method", f"got {cfg['method']!r}; allowed: {', '.join(self.methods)}")

    def resolution(self, cfg) -> int:
        """Panels on the cylinder."""
        return cfg["resolution"]

    def build_vm(self, cfg, **kw):
        from ..vortex.panels import Panels

        panels = Panels.circle(0.5 * self.D, self.resolution(cfg))
        return _vm_model(
            cfg,
            nu=self.nu(cfg["re"]),
            u_inf=(self.U, 0.0),
            panels=panels,
            speed=self.U,
            length=self.D,
            **kw,
        )

    #: wake axis samples for the recirculation length [D from the centre]
    axis = np.linspace(0.51, 8.0, 750)
    #: window of the vorticity plot [D]
    plot_window = ((-1.0, 9.0), (-2.0, 2.0))

    def wake(self, run) -> list[dict]:
        """Separation angles and recirculation length at every snapshot; writes ``wake.csv``.

        Computed once per set of snapshots: the plots and the summary of one
        ``post`` both ask for it (a velocity evaluation per snapshot).
        """
        key = (str(run.path), tuple(str(p) for p in run.snapshots()))
        memo = getattr(self, "_wake_memo", None)
        if memo is None or memo[0] != key:
            self._wake_memo = (key, self._write_wake(run, self._wake_rows(run)))
        return self._wake_memo[1]

    def _wake_rows(self, run) -> list[dict]:
        """Instantaneous separation angles and recirculation length at every snapshot.

        From the wall vorticity (separation, :func:`~sphvortex.vortex.fields.separation_angles`)
        and the velocity (3-14) on the wake axis
        (:func:`~sphvortex.vortex.fields.recirculation_length`).
        """
        from ..vortex import fields

        model = self.build(self.config_of(run))
        pts = np.column_stack([self.axis, np.zeros_like(self.axis)])
        rows = []
        for path in run.snapshots():
            attrs, groups = run.read(path)
            part, wall = groups.get("particles", {}), groups.get("wall", {})
            if "g" not in wall:
                continue
            t = float(attrs["t"])
            # polar angles of the panel midpoints (the snapshot's theta counts from the front)
            polar = np.arctan2(wall["x"][:, 1], wall["x"][:, 0])
            up, lo = fields.separation_angles(polar, wall["omega"])
            u = fields.velocity(
                pts,
                part["x"],
                part["gamma"],
                model.sigma,
                model.core,
                model.panels,
                wall["g"],
                model.stream_at(t),
            )
            lr = fields.recirculation_length(self.axis, u[:, 0], 0.5 * self.D)
            rows.append({"t": t, "separation_upper": up, "separation_lower": lo, "lr": lr})
        return rows

    @staticmethod
    def _write_wake(run, rows: list[dict]) -> list[dict]:
        from ..io.atomic import write_text

        text = "t,separation_upper_deg,separation_lower_deg,recirculation_length\n" + "".join(
            f"{r['t']:.10g},{r['separation_upper']:.6g},{r['separation_lower']:.6g},{r['lr']:.6g}\n"
            for r in rows
        )
        write_text(run.path / "wake.csv", text)
        return rows

    def plot(self, run):
        """``wake.png`` (:meth:`plot_wake`) and ``forces.png`` (:meth:`plot_forces`)."""
        return self.plot_wake(run) + self.plot_forces(run)

    def force_references(self, cfg, t_end: float) -> list:
        """Reference curves for ``forces.png``: ``(label, t, cd or None, cl or None, style)``."""
        return []

    def plot_forces(self, run):
        """Cd(t) and Cl(t) by wall stress (pressure and friction parts) and by impulse."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        d = run.diagnostics()
        if len(d.get("t", ())) < 2:
            return []
        t = np.asarray(d["t"])[1:]
        fig, axes = plt.subplots(1, 2, figsize=(12, 4))
        for ax, c in zip(axes, ("cd", "cl"), strict=True):
            ax.plot(t, d[c][1:], "k-", lw=1.2, label=f"{c} (wall stress)")
            for part, style in (("pressure", "b-"), ("friction", "g-")):
                if f"{c}_{part}" in d:
                    ax.plot(t, d[f"{c}_{part}"][1:], style, lw=0.8, label=part)
            if f"{c}_impulse" in d:
                ax.plot(t, d[f"{c}_impulse"][1:], "r--", lw=0.8, label="impulse")
        for label, tr, cd, cl, style in self.force_references(run.config, float(t[-1])):
            for ax, y in zip(axes, (cd, cl), strict=True):
                if y is not None:
                    ax.plot(tr, y, style, label=label, ms=4)
        lo = np.percentile(d["cd"][1:], 1.0)
        axes[0].set_ylim(min(0.0, lo), max(2.5, 1.2 * np.percentile(d["cd"][1:], 90.0)))
        fixed_scale_if_roundoff(axes[1], d["cl"][1:])
        for ax, name, sym in zip(axes, ("drag", "lift"), ("C_d", "C_l"), strict=True):
            ax.set_xlabel("t [D/U]")
            ax.set_ylabel(f"${sym}$")
            ax.set_title(f"{name}, Re = {run.config['re']:g}")
            ax.legend(fontsize=7, loc="upper right")
        fig.tight_layout()
        out = run.plots / "forces.png"
        save_figure(fig, out)
        plt.close(fig)
        return [out]

    def plot_wake(self, run):
        """Vorticity field, Cp(θ) and wall vorticity at the last snapshot; wake.csv."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from ..vortex import fields

        snaps = run.snapshots()
        if not snaps:
            return []
        self.wake(run)
        attrs, groups = run.read(snaps[-1])
        part, wall = groups.get("particles", {}), groups.get("wall", {})
        if "g" not in wall:
            return []
        model = self.build(self.config_of(run))
        (x0, x1), (y0, y1) = self.plot_window
        h = max(model.h, (x1 - x0) / 500.0)
        gx, gy = np.arange(x0, x1 + 0.5 * h, h), np.arange(y0, y1 + 0.5 * h, h)
        X, Y = np.meshgrid(gx, gy)
        pts = np.column_stack([X.ravel(), Y.ravel()])
        om = fields.vorticity(pts, part["x"], part["gamma"], model.sigma, model.core)
        om = om.reshape(X.shape)
        fig, axes = plt.subplots(1, 3, figsize=(15, 3.6), gridspec_kw={"width_ratios": [2.6, 1, 1]})
        ax = axes[0]
        lim = max(np.percentile(np.abs(om), 99.5), 1e-12)
        mesh = ax.pcolormesh(gx, gy, om, cmap="RdBu_r", vmin=-lim, vmax=lim, shading="auto")
        ax.add_patch(plt.Circle((0.0, 0.0), 0.5 * self.D, color="0.4"))
        field_colorbar(fig, ax, mesh, "ω [U/D]")
        ax.set_title(f"vorticity, t = {attrs['t']:.4g} D/U, {len(part['gamma'])} vortices")
        th = np.degrees(wall["theta"])
        o = np.argsort(th)
        axes[1].plot(th[o], wall["cp"][o])
        axes[1].set_xlabel("θ from the front [deg]")
        axes[1].set_ylabel("$C_p$")
        axes[1].set_title("Cp(θ)")
        axes[2].plot(th[o], wall["omega"][o])
        axes[2].axhline(0.0, color="k", lw=0.5)
        axes[2].set_xlabel("θ from the front [deg]")
        axes[2].set_ylabel("$ω_w$ [U/D]")
        axes[2].set_title("wall vorticity")
        fig.tight_layout()
        out = run.plots / "wake.png"
        save_figure(fig, out)
        plt.close(fig)
        return [out]


_RES = Param("resolution", 300, "panels on the cylinder", int, low=8, high=20_000)


@cases.register()
class ImpulsiveCylinder(CylinderFlow):
    r"""Impulsively started cylinder: early drag against the small-time solution.

    Leading order in :math:`T = Ut/R` (Bar-Lev & Yang 1975; Collins & Dennis
    1973): :math:`C_d = 4\sqrt{2\pi/(Re\,T)}`, half friction, half pressure.
    The pressure and impulse columns of the row at :math:`t` are centred at
    :math:`t - \Delta t/2` (fluxes over the step), the friction at
    :math:`t`; each is checked against its half (friction, pressure) or the
    whole (impulse, total) of the reference at its own time, over
    :math:`T \in [0.05, 0.2]`, i.e. :math:`t \in [0.025, 0.1]\,D/U`. The
    impulse-route drag (vorticity moments) is compared with the wall-stress
    route over the same window.

    At Re = 550 and 3000 the whole history is also compared with the
    high-resolution vortex-method results of Koumoutsakos & Leonard (1995,
    J. Fluid Mech. 296, 1–38; digitised by the Barba group,
    ``kl1995_cylinder_re*_cd.csv``): the mean and largest relative deviation
    of :math:`C_d` at their points with :math:`T \ge` ``kl_from`` (= 0.2,
    past the singular start, where a digitised curve is least precise) up to
    the end of the run.
    """

    name = "impulsive-cylinder"
    description = "Impulsively started cylinder: Cd(t) vs the small-time solution 4√(2π/(Re T))."
    runtime = "~1.5 min (25 s with --resolution 200 --dt 0.02)"
    methods = ("vm",)
    schemes = {"vm": ("viscous",)}
    params = (
        Param("re", 1000.0, "Reynolds number UD/ν", float, 1.0, 1e7),
        _RES,
        *_vm_params(drop_tol=1e-6),
    )
    defaults = {"tf": 0.1, "dt": 0.01, "cfl": 1.0}
    smoke_args = ("--resolution", "64", "--re", "100", "--dt", "0.02")
    #: early-time window in T = Ut/R and tolerances: at Re = 1000 the measured excess over
    #: the leading order grows like 2.2 T^2 in the pressure part (the O(T^2) terms the
    #: leading order omits), 0.4 T^2 in the friction: 8 % and 1.5 % at T = 0.19
    window = (0.05, 0.2)
    tolerance = 0.10
    impulse_tolerance = 0.05
    #: Reynolds numbers with Koumoutsakos & Leonard's drag history, the first T compared
    #: and the bound of the mean relative deviation from it
    kl_tables = (550, 3000)
    kl_from = 0.2
    kl_tolerance = 0.05

    def force_references(self, cfg, t_end: float) -> list:
        from .. import data

        re = float(cfg["re"])
        tt = np.linspace(0.01, min(t_end, 0.5), 100)
        out = [("4√(2π/(Re T)) (small time)", tt, self.small_time_cd(re, 2.0 * tt), None, "c:")]
        if re in self.kl_tables:
            ref = data.columns(f"kl1995_cylinder_re{int(re)}_cd.csv")
            keep = 0.5 * ref["T"] <= t_end
            out.append(
                ("Koumoutsakos & Leonard 1995", 0.5 * ref["T"][keep], ref["cd"][keep], None, "mo")
            )
        return out

    def kl_deviation(self, d: dict, re: float):
        """``(mean, max, n, T_end)`` of ``|Cd - Cd_KL| / Cd_KL``, or None without a table."""
        from .. import data

        if re not in self.kl_tables:
            return None
        ref = data.columns(f"kl1995_cylinder_re{int(re)}_cd.csv")
        T_run = 2.0 * np.asarray(d["t"]) * self.U / self.D
        T_end = float(T_run[-1])
        sel = (ref["T"] >= self.kl_from) & (ref["T"] <= T_end)
        if not sel.any():
            return None
        cd = np.interp(ref["T"][sel], T_run, np.asarray(d["cd"]))
        dev = np.abs(cd / ref["cd"][sel] - 1.0)
        return float(dev.mean()), float(dev.max()), int(sel.sum()), T_end

    @staticmethod
    def small_time_cd(re: float, T):
        r"""Leading-order :math:`C_d = 4\sqrt{2\pi/(Re\,T)}`."""
        return 4.0 * np.sqrt(2.0 * np.pi / (re * np.asarray(T, dtype=float)))

    def early(self, d: dict, cfg: dict):
        """Window mask and the reference of each column at its own time.

        The friction of a row is that of the wall vorticity at ``t``; the pressure
        and the impulse are fluxes over the step, centred at ``t - dt/2``.
        """
        tm = d["t"] - 0.5 * d["dt"]
        T, Tm = 2.0 * d["t"] * self.U / self.D, 2.0 * tm * self.U / self.D
        lo, hi = self.window
        m = (Tm >= lo - 1e-12) & (Tm <= hi + 1e-12) & (d["step"] > 0)
        half_f = 0.5 * self.small_time_cd(cfg["re"], np.where(m, T, 1.0))
        half_p = 0.5 * self.small_time_cd(cfg["re"], np.where(m, Tm, 1.0))
        return m, {
            "cd": half_f + half_p,
            "cd_friction": half_f,
            "cd_pressure": half_p,
            "cd_impulse": 2.0 * half_p,
        }

    def summary(self, run):
        cfg = run.config
        d = run.diagnostics()
        m, ref = self.early(d, cfg)
        src = "leading order 4√(2π/(Re T)), half friction (Bar-Lev & Yang 1975)"
        figs = []
        lo, hi = self.window
        for col in ("cd", "cd_pressure", "cd_friction", "cd_impulse"):
            name = f"{col}_early_max_rel_error"
            if not np.any(m):
                figs.append(
                    Figure.unchecked(
                        name, math.nan, f"the run has no step in the window {lo:g} <= T <= {hi:g}"
                    )
                )
                continue
            err = np.abs(d[col][m] / ref[col][m] - 1.0)
            figs.append(Figure(name, float(err.max()), 0.0, self.tolerance, source=src))
        # compare at one time, t - dt/2: the friction of a row is at t, so average it with
        # the previous row's
        f_mid = 0.5 * (d["cd_friction"] + np.concatenate([[np.nan], d["cd_friction"][:-1]]))
        wall = d["cd_pressure"] + f_mid
        dif = np.abs(d["cd_impulse"][m] / wall[m] - 1.0) if np.any(m) else np.array([np.nan])
        c = d["circulation"]
        figs += [
            Figure.self_check(
                "cd_impulse_vs_wall_stress",
                float(dif.max()),
                0.0,
                self.impulse_tolerance,
                source="the code's two load routes: wall stress (3-20)-(3-22) against -ρ dI/dt",
            ),
            Figure(
                "circulation_drift",
                float(np.max(np.abs(c))),
                0.0,
                1e-10,
                source="Kelvin: fluid + body + dropped circulation stays 0",
            ),
        ]
        kl = self.kl_deviation(d, float(cfg["re"]))
        if kl is not None:
            mean, worst, n, T_end = kl
            src = (
                f"Koumoutsakos & Leonard (1995) Re = {cfg['re']:g}, {n} points with "
                f"{self.kl_from:g} <= T = Ut/R <= {T_end:.3g}"
            )
            figs += [
                Figure("cd_kl1995_mean_rel_deviation", mean, 0.0, self.kl_tolerance, source=src),
                Figure(
                    "cd_kl1995_max_rel_deviation",
                    worst,
                    0.0,
                    2.0 * self.kl_tolerance,
                    source=src,
                ),
            ]
        return figs


@cases.register()
class Cylinder(CylinderFlow):
    r"""Periodic vortex shedding; St, mean Cd and Cl amplitude over the last 10 periods.

    References: Williamson's St(Re) fit (``strouhal_fits.csv``, 49 < Re < 178);
    2D simulations: mean :math:`C_d \approx 1.33` at Re = 140 (between 1.35
    at Re = 100 and 1.31 at Re = 200, Liu, Zheng & Sung 1998), lift
    amplitude interpolated linearly in Re between 0.339 (Re = 100) and 0.69
    (Re = 200) of the same authors. Shedding is triggered by a short pulse of
    the cylinder over ``--kick-duration`` from ``--kick-start``: a rotation
    (``--kick`` in U/R, the default) or, as in the paper, a motion across the
    stream (``--kick-mode translation``, ``--kick`` in U). SPH takes no pulse by
    default (the paper's SPH sheds without one); ``--sph-kick`` (in U/R) spins its
    cylinder wall over the same window, the same pulse as the vortex method's
    rotation. summary.json's ``settings`` names the pulse of the run. The start is
    impulsive, or smooth over ``--start-time`` (``--start smooth``); forces are
    those on the body in the inertial frame (added mass included).
    """

    name = "cylinder"
    description = (
        "Vortex shedding behind a cylinder, --method vm or sph: St, mean Cd, Cl amplitude "
        "vs references."
    )
    runtime = (
        "vm: ~30 min CPU on one core at Re = 100-140 (2000 steps, 50-60k vortices); "
        "sph: ~15 s per D/U on 2 threads at D/dx = 10 (31k particles)"
    )
    methods = ("vm", "sph")
    schemes = {"vm": ("viscous",), "sph": _sph_scheme_names}
    #: SPH steps by its CFL condition and cannot start impulsively
    method_defaults = {"sph": {"dt": None, "cfl": 1.5, "start": "smooth", "start_time": 2.0}}
    params = (
        Param("re", 140.0, "Reynolds number UD/ν", float, 1.0, 1e7),
        Param(
            "resolution",
            None,
            "vm: panels on the cylinder (default 128); sph: D/Δx (default 10)",
            int,
            low=4,
            high=20_000,
        ),
        Param(
            "paper",
            False,
            "the paper's resolution: vm 300 panels at Re <= 500, 600 above; sph D/Δx 140, 200",
            bool,
        ),
        Param(
            "start",
            "impulsive",
            "start: impulsive, or smooth (accelerated from rest)",
            str,
            choices=("impulsive", "smooth"),
        ),
        Param(
            "start_time",
            1.0,
            "acceleration time of the smooth start [D/U]",
            float,
            0.0,
            low_open=True,
        ),
        Param(
            "kick_mode",
            "rotation",
            "symmetry-breaking pulse: rotation, or translation across the stream (the paper's)",
            str,
            choices=("rotation", "translation"),
        ),
        Param("kick", 0.5, "peak of the pulse: rotation rate [U/R] or cross speed [U]", float),
        Param("kick_start", 3.0, "start of the pulse [D/U]", float, low=0.0),
        Param("kick_duration", 1.0, "duration of the pulse [D/U]", float, 0.0, low_open=True),
        Param("sph_kick", 0.0, "sph: peak rotation rate of a spin pulse of the cylinder over "
              "--kick-start, --kick-duration [U/R] (0: none; the paper's SPH sheds without "
              "one)", float, -10.0, 10.0),
        Param("periods", 10, "shedding periods analysed", int, low=2, high=1000),
        # a body-fitted grid of h/2 near the wall: +0.5 % mean Cd at Re = 140 for +5 % cost
        # (docs/validation.md)
        *_vm_params(drop_tol=1e-8, wake_cut=10.0, band_spacing=0.5),
        # the uniform inflow imposes U where the body still slows the stream (by 4-5 % at
        # 4 D): the drag over t in [6, 15] is 7.7 % (D/dx = 10) and 6 % (D/dx = 15) above
        # its value at 16 D, and 16 D is within about 1 % of the limit; the walls at
        # W = 12 D still block: W = 24 D lowers it by 2.5 % more (docs/validation.md)
        Param("upstream", 16.0, "sph: inflow section this far upstream of the centre [D]",
              float, 1.0, 1000.0),
        Param("downstream", 10.0, "sph: outflow section this far downstream [D]", float,
              2.0, 1000.0),
        Param("width", 12.0, "sph: distance between the free-slip side walls [D]", float,
              2.0, 1000.0),
        Param("mach", 0.1, "sph: U / c0", float, MACH_MIN, 0.5),
        Param("p0", 1.0, "sph: background pressure of (3-1) [ρU²]", float, 0.0, 1e4),
        Param("acoustics", "non-reflecting", "sph: open boundaries non-reflecting (Lastiwka "
              "et al. 2009) or reflecting", str, choices=("non-reflecting", "reflecting")),
        Param("ghosts", "fitted", "sph: the cylinder's ghosts on rings parallel to the wall "
              "(fitted) or on the lattice's cells inside it (lattice: a staircase)", str,
              choices=("fitted", "lattice")),
        Param("fluid", "packed", "sph: fluid within 1 D of the body packed against its ghosts "
              "(Colagrossi et al. 2012) or left on the lattice", str,
              choices=("packed", "lattice")),
        Param("shift_correction", False, "sph, delta-plus: carry u and rho along with the "
              "particle shift to first order (MLS gradients)", bool),
        Param("lattice", "square", "sph: the fluid's initial lattice and the inflow's "
              "layers", str, choices=LATTICES),
        Param("h_over_dx", None, "sph: smoothing length ε/Δx (default: the kernel's, 1.33 "
              "for the Gaussian)", float, 0.5, 4.0),
        Param("delta", None, "sph, delta and delta-plus: δ-SPH diffusion coefficient "
              "(default 0.1)", float, 0.0, 1.0),
        Param("shift_max", None, "sph, delta-plus: largest particle shift per step [ε] "
              "(default 0.05)", float, 0.0, 1.0, low_open=True),
        Param("streak_fraction", 0.16, "sph: share of the oldest particles drawn as the "
              "streakline (the paper: 0.7 of 4.4 million)", float, 0.0, 1.0, low_open=True),
    )  # fmt: skip
    method_params = {
        "vm": ("kick_mode", "kick", "core", "core_ratio",
               "diffusion", "diffusion_every", "drop_tol", "grid_h", "band_spacing",
               "max_particles", "wake_cut", "far_wake", "far_cell", "fmm_tol", "probes"),
        "sph": ("upstream", "downstream", "width", "mach", "p0", "acoustics", "ghosts",
                "fluid", "lattice", "shift_correction", "h_over_dx", "delta", "shift_max",
                "streak_fraction", "sph_kick"),
    }  # fmt: skip
    # the validated setting of docs/validation.md: 10 periods of developed shedding by
    # t = 100, the wake kept over 10 D behind the body
    defaults = {"tf": 100.0, "dt": 0.05, "cfl": 1.0, "output_dt": 10.0, "checkpoint_dt": 5.0}
    smoke_args = ("--resolution", "48", "--re", "100", "--dt", "0.05")
    smoke_args_by_method = {
        "sph": ("--resolution", "8", "--upstream", "2", "--downstream", "3", "--width", "4")
    }

    def resolution(self, cfg) -> int:
        """Panels (vm) or D/Δx (sph): ``--resolution``, the ``--paper`` preset, or the default."""
        if cfg["paper"]:
            high = cfg["re"] > 500.0
            return {"vm": 600 if high else 300, "sph": 200 if high else 140}[cfg["method"]]
        if cfg["resolution"] is not None:
            return cfg["resolution"]
        return {"vm": 128, "sph": 10}[cfg["method"]]

    def validate(self, cfg):
        if cfg["paper"] and cfg["resolution"] is not None:
            raise ConfigError("paper", "give either --paper or --resolution, not both")
        if cfg["method"] == "vm":
            _require_dt(cfg)
            if self.resolution(cfg) < 8:
                raise ConfigError("resolution", f"got {cfg['resolution']}; allowed: >= 8 panels")
        elif cfg["start"] != "smooth":
            raise ConfigError(
                "start", "got 'impulsive'; allowed with --method sph: smooth (the sound waves "
                "of an impulsive start are of order rho0 c0 U)"
            )  # fmt: skip
        elif self.resolution(cfg) < 8:
            raise ConfigError(
                "resolution", f"got {self.resolution(cfg)}; allowed with --method sph: D/dx >= 8 "
                "(the body's ghosts need it 7 dx thick)"
            )  # fmt: skip

    def sph_layout(self, cfg):
        """The SPH channel of ``cfg`` (:class:`~sphvortex.cases.sph_cylinder.SPHCylinderLayout`)."""
        from .sph_cylinder import SPHCylinderLayout

        return SPHCylinderLayout(
            self.D, self.U, self.resolution(cfg), cfg["upstream"], cfg["downstream"], cfg["width"]
        )

    def settings(self, cfg: dict) -> dict:
        """The symmetry-breaking pulse of the run (none, the VM's or SPH's)."""
        if cfg["method"] == "sph":
            amp, unit, mode = cfg["sph_kick"], "U/R", "rotation"
        else:
            amp = cfg["kick"]
            mode = cfg["kick_mode"]
            unit = "U/R" if mode == "rotation" else "U"
        if amp == 0.0:
            return {"symmetry_breaking": "none"}
        return {
            "symmetry_breaking": (
                f"{mode} pulse, peak {amp:g} {unit}, sin over "
                f"[{cfg['kick_start']:g}, {cfg['kick_start'] + cfg['kick_duration']:g}] D/U"
            )
        }

    def build(self, cfg):
        if cfg["method"] == "sph":
            from .sph_cylinder import build_model

            return build_model(self, cfg)
        rate = self.U / (0.5 * self.D) if cfg["kick_mode"] == "rotation" else self.U
        return self.build_vm(
            cfg,
            start=cfg["start"],
            start_time=cfg["start_time"],
            perturbation=cfg["kick_mode"] if cfg["kick"] != 0.0 else "none",
            perturbation_amplitude=cfg["kick"] * rate,
            perturbation_start=cfg["kick_start"],
            perturbation_duration=cfg["kick_duration"],
        )

    @staticmethod
    def references(re: float) -> dict[str, float]:
        """St, mean Cd and Cl amplitude at ``re`` where the package data cover it, else NaN.

        St: Williamson's fit (``strouhal_fits.csv``, tabulated for 50 <= Re <= 200);
        mean Cd and Cl amplitude: 2D simulations (Liu et al. 1998) interpolated
        between Re = 100 and 200. Outside those ranges there is no reference
        (NaN), rather than the nearest tabulated one: at Re = 1000 the package
        holds no 2D values, and experiments there are three-dimensional.
        """
        from .. import data

        c = data.columns("strouhal_fits.csv")
        lo, hi = float(np.min(c["Re"])), float(np.max(c["Re"]))
        st = float(np.interp(re, c["Re"], c["St_Williamson"])) if lo <= re <= hi else math.nan
        if 100.0 <= re <= 200.0:
            w = (re - 100.0) / 100.0
            cd, cl = 1.35 + w * (1.31 - 1.35), 0.339 + w * (0.69 - 0.339)
        else:
            cd = cl = math.nan
        return {"st": st, "cd_mean": cd, "cl_amplitude": cl}

    def force_references(self, cfg, t_end: float) -> list:
        ref = self.references(float(cfg["re"]))
        tt = np.array([0.0, t_end])
        a = ref["cl_amplitude"]
        out = []
        # only where the package has 2D data at this Re
        if math.isfinite(ref["cd_mean"]):
            out.append(("mean Cd, 2D simulations", tt, np.full(2, ref["cd_mean"]), None, "m:"))
        if math.isfinite(a):
            out.append(("± Cl amplitude, 2D simulations", tt, None, np.full(2, a), "m:"))
            out.append(("_nolegend_", tt, None, np.full(2, -a), "m:"))
        return out

    # ---- SPH post-processing ----------------------------------------------------------
    def sph_snapshot(self, run, path):
        """``(t, fluid arrays, layout)`` of an SPH snapshot, with Cp from the inflow pressure
        (:func:`~sphvortex.cases.sph_cylinder.snapshot_fields`)."""
        from .sph_cylinder import snapshot_fields

        return snapshot_fields(self, run, path)

    @staticmethod
    def sph_vorticity_grid(cfg, fluid, lay, window):
        """:func:`~sphvortex.cases.sph_cylinder.vorticity_grid`."""
        from .sph_cylinder import vorticity_grid

        return vorticity_grid(cfg, fluid, lay, window)

    @staticmethod
    def streak_particles(cfg, fluid) -> np.ndarray:
        """:func:`~sphvortex.cases.sph_cylinder.streak_particles`."""
        from .sph_cylinder import streak_particles

        return streak_particles(cfg, fluid)

    def _wake_rows(self, run) -> list[dict]:
        """As :meth:`CylinderFlow._wake_rows`; SPH's from the particles
        (:func:`~sphvortex.cases.sph_cylinder.wake_rows`)."""
        if self.config_of(run)["method"] != "sph":
            return super()._wake_rows(run)
        from .sph_cylinder import wake_rows

        return wake_rows(self, run)

    def plot(self, run):
        """vm: as :meth:`CylinderFlow.plot`; sph: ``wake.png``
        (:func:`~sphvortex.cases.sph_cylinder.plot_wake`) and forces."""
        if self.config_of(run)["method"] != "sph":
            return super().plot(run)
        from .sph_cylinder import plot_wake

        return plot_wake(self, run) + self.plot_forces(run)

    #: Reynolds numbers with published steady values (``cylinder_2d_re40_steady.csv``)
    steady_tables = (40.0,)
    #: the window of the steady figures: the last this many D/U of the run
    steady_window = 10.0
    #: a run is steady when Cd moves by less than this fraction over the window
    steady_drift = 0.005

    def steady_references(self, re: float) -> dict | None:
        """Published steady values at ``re`` as ``{figure: (reference, tolerance, source)}``.

        The reference is the middle of the sources' range and the tolerance its
        half-width (the spread between the sources is the reference's
        uncertainty); None where the package holds no steady table.
        """
        from .. import data

        if float(re) not in self.steady_tables:
            return None
        rows = data.read_csv("cylinder_2d_re40_steady.csv")

        def band(key):
            vals = [float(r[key]) for r in rows if r[key]]
            names = ", ".join(r["source"] for r in rows if r[key])
            lo, hi = min(vals), max(vals)
            return 0.5 * (lo + hi), 0.5 * (hi - lo), names

        return {
            "cd_steady": band("Cd"),
            "recirculation_length": band("L_over_D"),
            "separation_from_rear": band("theta_s_from_rear_deg"),
            "cd_pressure_steady": band("Cd_pressure"),
            "cd_friction_steady": band("Cd_friction"),
        }

    def steady_figures(self, run, refs: dict) -> list[Figure]:
        """Steady-flow figures: mean Cd (and parts) over the last :attr:`steady_window`,
        recirculation length and separation angle at the last snapshot (``wake.csv``).

        Checked against the published range where it is a range of several
        sources; a value from one source (the pressure and friction parts) is
        shown unchecked beside it. All are unchecked while Cd still drifts by
        more than :attr:`steady_drift` over the window.
        """
        d = run.diagnostics()
        t = np.asarray(d["t"], dtype=float)
        sel = t >= t.max() - self.steady_window
        why = None
        if t.max() < 2.0 * self.steady_window or np.count_nonzero(sel) < 10:
            why = f"the run is too short for a steady window of {self.steady_window:g} D/U"
        cd = np.asarray(d["cd"], dtype=float)[sel]
        fifth = max(len(cd) // 5, 1)
        drift = float(np.mean(cd[-fifth:]) - np.mean(cd[:fifth])) if len(cd) else math.nan
        mean = {
            k: float(np.mean(np.asarray(d[k], dtype=float)[sel]))
            for k in ("cd", "cd_pressure", "cd_friction")
            if k in d
        }
        if why is None and not abs(drift) <= self.steady_drift * abs(mean["cd"]):
            why = (
                f"not steady: Cd moves by {drift:+.4f} over the last {self.steady_window:g} D/U "
                f"(more than {100 * self.steady_drift:g} %): run longer"
            )
        rows = self.wake(run)
        last = rows[-1] if rows else {}
        lr = float(last.get("lr", math.nan))
        up, lo = (
            float(last.get("separation_upper", math.nan)),
            float(last.get("separation_lower", math.nan)),
        )
        sep = 180.0 - 0.5 * (abs(up) + abs(lo))
        win = f"mean over the last {self.steady_window:g} D/U"
        out = [
            Figure.self_check(
                "cd_steady_drift", drift, 0.0, self.steady_drift * abs(mean["cd"]),
                source=f"change of Cd over the last {self.steady_window:g} D/U "
                "(last fifth minus first fifth): the run is steady",
            ),
        ]  # fmt: skip
        for name, value, unit, how in (
            ("cd_steady", mean["cd"], "", win),
            ("recirculation_length", lr, "D", "rear of the body to the end of reverse flow"),
            ("separation_from_rear", sep, "deg", "mean of both sides, from the rear"),
        ):
            r, tol, src = refs[name]
            out.append(Figure(name, value, r, tol, False, f"{src} (their range); {how}", unit))
        for name, key in (
            ("cd_pressure_steady", "cd_pressure"),
            ("cd_friction_steady", "cd_friction"),
        ):
            r, _, src = refs[name]
            out.append(
                Figure.unchecked(
                    name, mean.get(key, math.nan),
                    f"one source ({src}: {r:g}) without a stated uncertainty; shown beside it",
                    win,
                )
            )  # fmt: skip
        if why is not None:
            out = [
                f
                if f.name == "cd_steady_drift"
                else Figure.unchecked(f.name, f.value, why, f.source, f.unit)
                for f in out
            ]
        return out

    def summary(self, run):
        from ..post.signals import saturated_periods, shedding

        cfg = run.config
        d = run.diagnostics()
        steady = self.steady_references(cfg["re"])
        if steady is not None:
            # below the onset of shedding (Re ~ 47): steady figures, no Strouhal number
            out = self.steady_figures(run, steady)
            if cfg.get("method") == "sph":
                out.extend(self._sph_wall_figures(run))
            return out
        ref = self.references(cfg["re"])
        # SPH: the drag without the background pressure's discrete share (loads)
        gauge = "cd_background" in d
        periods = int(cfg["periods"])
        # a Strouhal number is one of periodic shedding only over saturated periods
        need = max(periods, MIN_SATURATED_PERIODS)
        why = None
        try:
            s = shedding(d["t"], d["cl"], d["cd"], periods=periods)
            st, cd, cl = s.frequency * self.D / self.U, s.cd_mean, s.cl_amplitude
            if gauge:
                cd_gauge = shedding(
                    d["t"], d["cl"], d["cd"] - d["cd_background"], periods=periods
                ).cd_mean
            n_sat = saturated_periods(d["t"], d["cl"], SATURATION_TOLERANCE)
            if n_sat < need:
                why = (
                    f"the lift holds {n_sat} saturated periods (length and amplitude within "
                    f"{100 * SATURATION_TOLERANCE:g} % of the last one's), {need} needed: "
                    "the wake is not yet periodic, run longer"
                )
            if n_sat < MIN_SATURATED_PERIODS:
                # no periodic shedding at all (the start-up's acoustic ripple of a symmetric
                # wake has "periods" too): no value rather than the ripple's frequency
                st = cd = cl = cd_gauge = math.nan
        except ConfigError as exc:
            st = cd = cl = cd_gauge = math.nan
            why = str(exc).split(": ", 1)[-1]
        out = [
            Figure("strouhal", st, ref["st"], 0.05, True, "Williamson (1988) fit", "fD/U"),
            Figure("cd_mean", cd, ref["cd_mean"], 0.08, True, "2D simulations (Liu et al. 1998)"),
            Figure(
                "cl_amplitude", cl, ref["cl_amplitude"], 0.3, True, "2D simulations, interpolated"
            ),
        ]
        if gauge:
            out.append(
                Figure("cd_mean_gauge", cd_gauge, ref["cd_mean"], 0.08, True,
                       "2D simulations (Liu et al. 1998); mean of cd - cd_background")
            )  # fmt: skip
        if why is not None:
            out = [Figure.unchecked(f.name, f.value, why, f.source, f.unit) for f in out]
        if cfg.get("method") == "sph":
            out.extend(self._sph_wall_figures(run))
        return out

    def _sph_wall_figures(self, run) -> list[Figure]:
        """:func:`~sphvortex.cases.sph_cylinder.wall_quality_figures`."""
        from .sph_cylinder import wall_quality_figures

        return wall_quality_figures(self, run)


# ---- two cylinders ----------------------------------------------------------------------
@cases.register()
class CylinderPair(Case):
    r"""Two equal circular cylinders, side by side or in tandem, impulsively started.

    Diameter :math:`D = 1`, stream :math:`U = 1` along :math:`+x`,
    :math:`Re = UD/\nu`, times in :math:`D/U`. Side by side (``--arrangement
    side-by-side``) the centres are at :math:`(0, \pm(D + g)/2)`, mirror images
    about the stream axis; in tandem at :math:`(0, 0)` and :math:`(D + g, 0)`;
    :math:`g` is the surface gap (``--gap``). The vortex method solves both
    bodies together (one coupled BIE, a Kelvin condition per body, a
    body-fitted band per body; see :mod:`sphvortex.vortex.scheme`). The gap must
    exceed the depth of the body-fitted bands, about :math:`18.5\sqrt{\nu\Delta t}`
    (0.44 D at Re = 100 and :math:`\Delta t = 0.05`); a smaller gap needs a
    smaller ``--dt``. ``--kick`` moves both bodies across the stream for
    ``--kick-duration`` from ``--kick-start`` (the paper's symmetry breaking),
    none by default. Side by side at :math:`g = 1.5\,D` the mirror-symmetric
    (anti-phase) shedding develops without a kick (docs/validation.md).

    Diagnostics: per body ``body0_cd``, ``body0_cl`` ... (wall-stress route; body
    0 is the upper or the upstream cylinder), their sums in ``cd``, ``cl``, and
    the impulse route for both together in ``cd_impulse``, ``cl_impulse``.

    Figures of merit: Kelvin's theorem for the plane and per body (round-off),
    and, before any kick and while the flow is still symmetric
    (:math:`t \le 2\,D/U`), the mirror symmetry of the loads: side by side
    :math:`C_{d,0} = C_{d,1}`, :math:`C_{l,0} = -C_{l,1}`; in tandem
    :math:`C_{l,0} = C_{l,1} = 0`.
    """

    name = "cylinder-pair"
    description = "Two cylinders side by side or in tandem: per-body loads, Kelvin per body."
    runtime = "~6 min CPU on 1 core at the defaults (400 steps, 78k vortices at the end)"
    time_unit = "D/U"
    methods = ("vm",)
    schemes = {"vm": ("viscous",)}
    D = 1.0
    U = 1.0
    params = (
        Param("re", 100.0, "Reynolds number UD/ν", float, 1.0, 1e7),
        Param("resolution", 64, "panels on each cylinder", int, low=8, high=20_000),
        Param(
            "arrangement",
            "side-by-side",
            "side-by-side (across the stream) or tandem (along it)",
            str,
            choices=("side-by-side", "tandem"),
        ),
        Param("gap", 1.5, "surface gap between the cylinders [D]", float, 0.0, low_open=True),
        Param("kick", 0.0, "cross-stream speed of the symmetry-breaking pulse [U]", float),
        Param("kick_start", 3.0, "start of the pulse [D/U]", float, low=0.0),
        Param("kick_duration", 1.0, "duration of the pulse [D/U]", float, 0.0, low_open=True),
        *_vm_params(drop_tol=1e-8, wake_cut=10.0),
    )
    defaults = {"tf": 20.0, "dt": 0.05, "cfl": 1.0, "output_dt": 5.0, "checkpoint_dt": 5.0}
    smoke_args = ("--resolution", "32", "--re", "100", "--dt", "0.05")
    #: window of the symmetry check [D/U] and its tolerance relative to max |Cd|
    symmetric_until = 2.0
    symmetry_tolerance = 1e-6

    def validate(self, cfg):
        _require_dt(cfg)

    def centres(self, cfg) -> list[tuple[float, float]]:
        """Centres of body 0 and body 1."""
        s = self.D + cfg["gap"]
        if cfg["arrangement"] == "side-by-side":
            return [(0.0, 0.5 * s), (0.0, -0.5 * s)]
        return [(0.0, 0.0), (s, 0.0)]

    def build(self, cfg):
        from ..vortex.panels import Panels

        if cfg["method"] != "vm":
            raise ConfigError("method", f"got {cfg['method']!r}; allowed: vm")
        bodies = [
            Panels.circle(0.5 * self.D, cfg["resolution"], center=c) for c in self.centres(cfg)
        ]
        try:
            return _vm_model(
                cfg,
                nu=self.U * self.D / cfg["re"],
                u_inf=(self.U, 0.0),
                panels=bodies,
                speed=self.U,
                length=self.D,
                perturbation="translation" if cfg["kick"] != 0.0 else "none",
                perturbation_amplitude=cfg["kick"] * self.U,
                perturbation_start=cfg["kick_start"],
                perturbation_duration=cfg["kick_duration"],
            )
        except ConfigError as exc:
            if exc.parameter != "panels":
                raise
            # a band of the Stokes step reaches the other body: the user's knob is the gap
            # (or dt)
            msg = str(exc).split(": ", 1)[-1]
            raise ConfigError("gap", f"{msg} (raise --gap or lower --dt)") from None

    def summary(self, run):
        cfg = run.config
        d = run.diagnostics()
        c = d["circulation"]
        kel = max(
            float(np.max(np.abs(d[f"body{b}_circulation"] + d[f"body{b}_released"])))
            for b in (0, 1)
        )
        figs = [
            Figure(
                "circulation_drift",
                float(np.max(np.abs(c))),
                0.0,
                1e-10,
                source="Kelvin: fluid + bodies + dropped circulation stays 0",
            ),
            Figure(
                "kelvin_per_body",
                kel,
                0.0,
                1e-10,
                source="each body's bound circulation is minus what it released",
            ),
        ]
        until = self.symmetric_until
        if cfg["kick"] != 0.0:
            until = min(until, cfg["kick_start"])
        m = (d["step"] > 0) & (d["t"] <= until + 1e-12)
        if np.any(m):
            scale = float(np.max(np.abs(d["body0_cd"][m])))
            if cfg["arrangement"] == "side-by-side":
                err = max(
                    float(np.max(np.abs(d["body0_cd"][m] - d["body1_cd"][m]))),
                    float(np.max(np.abs(d["body0_cl"][m] + d["body1_cl"][m]))),
                )
                what = "mirror symmetry about the stream axis: Cd0 = Cd1, Cl0 = -Cl1"
            else:
                err = max(float(np.max(np.abs(d[f"body{b}_cl"][m]))) for b in (0, 1))
                what = "symmetry about the stream axis: Cl0 = Cl1 = 0"
            figs.append(
                Figure(
                    "early_load_asymmetry",
                    err / scale if scale > 0 else math.nan,
                    0.0,
                    self.symmetry_tolerance,
                    source=what + f" (t <= {until:g} D/U, relative to max Cd)",
                )
            )
        return figs

    def plot(self, run):
        """Vorticity at the last snapshot with both cylinders; Cd and Cl of each body."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from ..vortex import fields

        snaps = run.snapshots()
        if not snaps:
            return []
        cfg = self.config_of(run)
        attrs, groups = run.read(snaps[-1])
        part = groups.get("particles", {})
        model = self.build(cfg)
        cs = np.array(self.centres(cfg))
        x0, x1 = cs[:, 0].min() - 1.0, cs[:, 0].max() + 8.0
        y0, y1 = cs[:, 1].min() - 2.0, cs[:, 1].max() + 2.0
        h = max(model.h, (x1 - x0) / 500.0)
        gx, gy = np.arange(x0, x1 + 0.5 * h, h), np.arange(y0, y1 + 0.5 * h, h)
        X, Y = np.meshgrid(gx, gy)
        pts = np.column_stack([X.ravel(), Y.ravel()])
        om = fields.vorticity(
            pts, part.get("x", np.zeros((0, 2))), part.get("gamma", np.zeros(0)), model.sigma
        ).reshape(X.shape)
        d = run.diagnostics()
        fig, axes = plt.subplots(1, 2, figsize=(14, 4), gridspec_kw={"width_ratios": [2.2, 1]})
        ax = axes[0]
        lim = max(np.percentile(np.abs(om), 99.5), 1e-12)
        mesh = ax.pcolormesh(gx, gy, om, cmap="RdBu_r", vmin=-lim, vmax=lim, shading="auto")
        for c in cs:
            ax.add_patch(plt.Circle(tuple(c), 0.5 * self.D, color="0.4"))
        field_colorbar(fig, ax, mesh, "ω [U/D]")
        ax.set_title(f"vorticity, t = {attrs['t']:.4g} D/U")
        for b in (0, 1):
            axes[1].plot(d["t"][1:], d[f"body{b}_cd"][1:], label=f"Cd body {b}")
            axes[1].plot(d["t"][1:], d[f"body{b}_cl"][1:], "--", label=f"Cl body {b}")
        axes[1].set_xlabel("t [D/U]")
        axes[1].set_ylabel("$C_d$, $C_l$")
        axes[1].set_title("loads on each body")
        axes[1].legend(fontsize=8)
        fig.tight_layout()
        out = run.plots / "pair.png"
        save_figure(fig, out)
        plt.close(fig)
        return [out]
