r"""SPH open-boundary case: uniform flow through a channel with inflow and outflow buffers.

``sph-channel-flow``
    Uniform flow :math:`u = (U, 0)` between free-slip walls :math:`y = 0, H`,
    in through an inflow buffer at :math:`x = 0` (velocity prescribed,
    density extrapolated) and out through an outflow buffer at
    :math:`x = L` (pressure prescribed), Federico et al. (2012), Eur. J.
    Mech. B/Fluids 34:35–46 (:mod:`sphvortex.sph.open_boundaries`). The
    exact solution is the uniform flow itself at :math:`p = p_0`; the
    figures of merit are the steady mass fluxes in and out (slopes of the
    cumulative masses that crossed :math:`x = 0` and :math:`x = L` over the
    second half of the run) against each other and against
    :math:`\rho_0 U H`, the velocity deviation from :math:`U` at the end,
    and the particle bookkeeping (created − removed − change of the
    particle count = 0 exactly).
"""

from __future__ import annotations

import math

import numpy as np

from ..config import Param
from ..core.geometry import Rectangle
from ..errors import ConfigError
from ..io.figures import finish, pyplot
from ..sph import Domain, Particles, box_lattice, schemes
from ..sph.ghosts import Wall
from ..sph.open_boundaries import InflowBuffer, OutflowBuffer
from .base import MACH_MIN, Case, Figure, cases

__all__ = ["AcousticPulse", "ChannelFlow"]


def _scheme_names() -> tuple[str, ...]:
    return ("delta", *sorted(n for n in schemes if n != "delta"))


def _lost(d) -> Figure:
    """Particle bookkeeping of the open boundaries: none lost, ever."""
    return Figure(
        "particles_lost",
        float(np.max(np.abs(d["n_lost"]))),
        0.0,
        0.0,
        source="initial + created - removed - present, every step",
    )


def _slope(t, y):
    """Least-squares slope of ``y(t)``: the cumulative mass is a staircase of layers."""
    t = np.asarray(t, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    tc = t - t.mean()
    return float(np.sum(tc * (y - y.mean())) / np.sum(tc * tc))


@cases.register()
class ChannelFlow(Case):
    r"""Uniform channel flow through inflow and outflow buffers (SPH open boundaries)."""

    name = "sph-channel-flow"
    description = (
        "Uniform flow U in a free-slip channel with an inflow buffer at x = 0 and an "
        "outflow buffer at x = L (SPH open boundaries, Federico et al. 2012): mass flux "
        "in vs out, velocity uniformity, particle bookkeeping."
    )
    runtime = "~35 s at nx=20, ~3 min at nx=40 (L=2, tf=10, one thread)"
    time_unit = "H/U"
    methods = ("sph",)
    default_scheme = "delta"
    schemes = {"sph": _scheme_names}
    params = (
        Param("nx", 20, "particles across the channel height H", int, low=6, high=1000),
        Param("length", 2.0, "channel length L / H", float, 0.5, 50.0),
        Param("re", 100.0, "Reynolds number U H / nu", float, 0.01, 1e6),
        Param("mach", 0.1, "U / c0", float, MACH_MIN, 0.5),
        Param(
            "outflow_velocity",
            "extrapolated",
            "outflow buffer velocity: frozen at the crossing or extrapolated from the fluid",
            str,
            choices=("frozen", "extrapolated"),
        ),
        Param(
            "ramp",
            2.0,
            "start from rest, inflow speed U sin^2(pi t / 2T) up to T = ramp (0: start uniform)",
            float,
            0.0,
            100.0,
        ),
        Param(
            "acoustics",
            "non-reflecting",
            "open boundaries: non-reflecting (Lastiwka et al. 2009) or reflecting",
            str,
            choices=("non-reflecting", "reflecting"),
        ),
    )
    defaults = {"tf": 10.0, "cfl": 1.0, "output_dt": 1.0}
    smoke_args = ("--nx", "8", "--length", "1.0")

    H = 1.0
    U = 1.0
    rho0 = 1.0
    #: tolerances: flux balance 1% (the issue's figure); the velocity bound is
    #: the measured largest deviation over the second half (1.0 % at nx = 10,
    #: L = 1; 1.7 % at nx = 20 and 1.2 % at nx = 40, L = 2; docs/validation.md)
    #: with a margin
    _tol = {"flux": 0.01, "u_dev": 0.03}

    def validate(self, cfg):
        name = cfg.get("scheme") or self.default_scheme
        if name not in schemes:
            raise ConfigError(
                "scheme", f"got {name!r}; allowed for method 'sph': {', '.join(sorted(schemes))}"
            )

    def initial(self, cfg, x):
        """Velocity ``(N, 2)`` and pressure perturbation ``(N,)`` at ``t = 0``."""
        u = np.zeros_like(x)
        u[:, 0] = 0.0 if cfg["ramp"] > 0.0 else self.U
        return u, np.zeros(len(x))

    @staticmethod
    def channel(L: float, H: float, dx: float):
        """Domain and free-slip walls of a channel [0, L] x [0, H] with room for the buffers."""
        pad = 6.0 * dx
        domain = Domain([-pad - H, -H], [L + pad + H, 2.0 * H])
        walls = [
            Wall(Rectangle([-pad - 2 * H, -H], [L + pad + 2 * H, 0.0]), slip="free-slip",
                 name="bottom", loads=False),
            Wall(Rectangle([-pad - 2 * H, H], [L + pad + 2 * H, 2.0 * H]), slip="free-slip",
                 name="top", loads=False),
        ]  # fmt: skip
        return domain, walls

    def build(self, cfg):
        self.validate(cfg)
        scheme = cfg.get("scheme") or self.default_scheme
        H, U = self.H, self.U
        dx = H / cfg["nx"]
        L = max(round(cfg["length"] / dx), 4) * dx
        lat = box_lattice([0.0, 0.0], [L, H], dx)
        T = float(cfg["ramp"])
        u0, p0 = self.initial(cfg, lat.x)
        fluid = Particles(lat.x, lat.volume, u=u0, p=p0)

        def inflow(t):
            if t >= T:
                return (U, 0.0)
            return (U * np.sin(0.5 * np.pi * t / T) ** 2, 0.0)

        def u_ref(t):
            return inflow(t)[0]

        domain, walls = self.channel(L, H, dx)
        nr = cfg["acoustics"] == "non-reflecting"
        if nr and cfg["outflow_velocity"] != "extrapolated":
            raise ConfigError(
                "outflow_velocity", "allowed with --acoustics non-reflecting: extrapolated"
            )
        bounds = [
            InflowBuffer(0.0, (0.0, H), inflow if T > 0.0 else (U, 0.0), name="inflow",
                         acoustics=cfg["acoustics"]),
            OutflowBuffer(L, (0.0, H), name="outflow", velocity=cfg["outflow_velocity"],
                          acoustics=cfg["acoustics"], reference_velocity=u_ref if nr else None),
        ]  # fmt: skip
        params = {"c0": U / cfg["mach"], "rho0": self.rho0, "nu": U * H / cfg["re"]}
        return schemes.get(scheme, "scheme")(
            fluid,
            domain,
            cfg["integrator"],
            walls=walls,
            ghost_lattice=("square", dx, (0.0, 0.0)),
            open_boundaries=bounds,
            **params,
        )

    def fluxes(self, d):
        """Steady mass fluxes in and out: slopes over the second half of the run."""
        t = np.asarray(d["t"])
        late = t >= 0.5 * t[-1]
        if np.count_nonzero(late) < 2:
            late = np.ones_like(t, dtype=bool)
        if np.count_nonzero(late) < 2 or np.ptp(t[late]) == 0.0:
            return float("nan"), float("nan")
        return _slope(t[late], d["mass_in"][late]), _slope(t[late], d["mass_out"][late])

    def summary(self, run):
        d = run.diagnostics()
        f_in, f_out = self.fluxes(d)
        ref = self.rho0 * self.U * self.H
        # the channel's acoustic modes ring on (no non-reflecting treatment):
        # the largest deviation over the second half, not one phase of them
        snaps = []
        for path in run.snapshots():
            attrs, groups = run.read(path)
            snaps.append((float(attrs["t"]), np.asarray(groups["fluid"]["u"])))
        t_end = snaps[-1][0]
        dev = max(
            float(np.max(np.hypot(u[:, 0] - self.U, u[:, 1]))) / self.U
            for t, u in snaps
            if t >= 0.5 * t_end
        )
        src = "slope of the cumulative mass over the second half of the run"
        return [
            Figure(
                "mass_flux_ratio",
                f_out / f_in if f_in else float("nan"),
                1.0,
                self._tol["flux"],
                source=f"out/in, {src}",
            ),
            Figure("mass_flux_in", f_in, ref, self._tol["flux"], relative=True, source=src),
            Figure("mass_flux_out", f_out, ref, self._tol["flux"], relative=True, source=src),
            Figure(
                "velocity_deviation",
                dev,
                0.0,
                self._tol["u_dev"],
                source=f"max |u - U| / U over the fluid, snapshots t >= {0.5 * t_end:.3g}",
            ),
            _lost(d),
        ]

    def plot(self, run):
        """``channel_flow.png``: cumulative masses, channel-mean velocity, particles by id."""
        plt = pyplot()

        d = run.diagnostics()
        if len(d.get("t", ())) < 2:
            return []
        t = d["t"]
        fig, axes = plt.subplots(1, 3, figsize=(14, 3.8))
        ax = axes[0]
        ax.plot(t, d["mass_in"], label="entered at x = 0")
        ax.plot(t, d["mass_out"], "--", label="left at x = L")
        ax.plot(t, d["outflow_mass_removed"], ":", label="removed (buffer end)")
        ax.set_xlabel("t [H/U]")
        ax.set_ylabel("mass [ρ₀ H²]")
        ax.set_title("cumulative mass through the openings")
        ax.legend()
        ax = axes[1]
        ax.plot(t, d["momentum_x"] / d["mass"] / self.U)
        ax.set_xlabel("t [H/U]")
        ax.set_ylabel("channel-mean u / U")
        ax.set_title("mean streamwise velocity")
        ax = axes[2]
        attrs, groups = run.read(run.snapshots()[-1])
        sets = [(n, mk) for n, mk in (("fluid", "o"), ("inflow", "s"), ("outflow", "^"))
                if n in groups and len(groups[n]["x"])]  # fmt: skip
        ids = np.concatenate([np.asarray(groups[n]["id"]) for n, _ in sets])
        scale = {"cmap": "viridis", "vmin": ids.min(), "vmax": ids.max(), "s": 3}
        for name, marker in sets:
            x = np.asarray(groups[name]["x"])
            sc = ax.scatter(
                x[:, 0], x[:, 1], c=np.asarray(groups[name]["id"]), marker=marker, **scale
            )
        fig.colorbar(sc, ax=ax, label="particle id (creation order)")
        ax.set_aspect("equal")
        ax.set_xlabel("x / H")
        ax.set_ylabel("y / H")
        ax.set_title(f"fluid (o), inflow (s), outflow (^), t = {float(attrs['t']):.3g} H/U")
        path = run.plots / "channel_flow.png"
        finish(fig, path)
        return [path]


@cases.register()
class AcousticPulse(ChannelFlow):
    r"""A plane pressure pulse leaving the channel: reflection coefficient of an open boundary.

    The uniform stream :math:`U` of ``sph-channel-flow`` (started uniform)
    carries at :math:`t = 0` a Gaussian pulse
    :math:`p' = a\,\rho_0 c_0 U e^{-((x - L/2)/w)^2}`, :math:`w = H/4`, with the
    velocity :math:`u' = \pm p'/(\rho_0 c_0)` of a simple wave, so that it runs
    only downstream (``--direction downstream``, at :math:`c_0 + U`, to the
    outflow) or only upstream (at :math:`c_0 - U`, to the inflow). The figure is
    the reflection coefficient: the largest :math:`|p - p_0|` in the fluid while
    a reflected pulse would be inside it (from eight widths past the boundary
    until it would have run back 0.8 L) over its largest value before the
    pulse arrives. Reflecting boundaries return most of it (fixed outlet
    pressure: about -0.9; the velocity inlet: about +0.7).
    """

    name = "sph-acoustic-pulse"
    description = (
        "Plane pressure pulse leaving the channel through the outflow or the inflow (SPH "
        "open boundaries): reflection coefficient, non-reflecting (Lastiwka et al. 2009) or not."
    )
    runtime = "~30 s at nx=20 (one thread)"
    params = (
        *(p for p in ChannelFlow.params if p.name not in ("length", "ramp")),
        Param("length", 4.0, "channel length L / H", float, 1.0, 50.0),
        Param("direction", "downstream", "where the pulse runs", str,
              choices=("downstream", "upstream")),
        Param("amplitude", 0.02, "pulse amplitude a of p' = a rho0 c0 U", float, 0.0, 0.2,
              low_open=True),
    )  # fmt: skip
    defaults = {"tf": 1.0, "cfl": 1.0, "output_dt": 0.25}
    smoke_args = ("--nx", "8")
    #: the issue's bound on the reflection coefficient
    tol = 0.05
    width = 0.25

    def initial(self, cfg, x):
        c0 = self.U / cfg["mach"]
        z = self.rho0 * c0
        L = x[:, 0].max() + 0.5 * self.H / cfg["nx"]
        p = cfg["amplitude"] * z * self.U * np.exp(-(((x[:, 0] - 0.5 * L) / self.width) ** 2))
        u = np.zeros_like(x)
        u[:, 0] = self.U + (1.0 if cfg["direction"] == "downstream" else -1.0) * p / z
        return u, p

    def validate(self, cfg):
        super().validate(cfg)
        _, t_gone, t_back = self.times(cfg)
        if t_back <= t_gone:
            raise ConfigError(
                "length",
                f"got {cfg['length']:g}; a reflection would leave before the pulse has gone: "
                "allowed: about 4 H or more (at Mach 0.1)",
            )

    def build(self, cfg):
        return super().build({**cfg, "ramp": 0.0})

    def times(self, cfg):
        """Arrival of the pulse's centre at the boundary; the window of a reflection."""
        c0 = self.U / cfg["mach"]
        down = cfg["direction"] == "downstream"
        speed, back = (c0 + self.U, c0 - self.U) if down else (c0 - self.U, c0 + self.U)
        dx = self.H / cfg["nx"]
        L = max(round(cfg["length"] / dx), 4) * dx
        t_hit = 0.5 * L / speed
        return t_hit, t_hit + 8.0 * self.width / speed, t_hit + 0.8 * L / back

    def summary(self, run):
        cfg = run.config
        d = run.diagnostics()
        t = np.asarray(d["t"])
        c0 = self.U / cfg["mach"]
        dp = np.maximum(np.asarray(d["p_max"]), -np.asarray(d["p_min"]))
        t_hit, t_gone, t_back = self.times(cfg)
        before, after = t < 0.7 * t_hit, (t > t_gone) & (t < t_back)
        r = math.nan
        if np.any(before) and np.any(after):
            r = float(dp[after].max() / dp[before].max())
        side = "outflow" if cfg["direction"] == "downstream" else "inflow"
        src = (
            f"max |p - p0| for {t_gone:.3g} < t < {t_back:.3g} over max before {0.7 * t_hit:.3g} "
            f"(pulse through the {side}, {cfg['acoustics']}; c0 = {c0:g})"
        )
        if not math.isfinite(r):
            fig = Figure.unchecked(
                "reflection_coefficient",
                r,
                f"the run ends before the reflected pulse is measured (t > {t_gone:.3g} needed)",
                source=src,
            )
        elif cfg["acoustics"] != "non-reflecting":
            fig = Figure.unchecked(
                "reflection_coefficient",
                r,
                "a reflecting boundary has no target (it is the comparison for "
                "--acoustics non-reflecting)",
                source=src,
            )
        else:
            fig = Figure("reflection_coefficient", r, 0.0, self.tol, source=src)
        return [fig, _lost(d)]

    def plot(self, run):
        """``pulse.png``: the largest pressure perturbation in the fluid over time."""
        plt = pyplot()

        d = run.diagnostics()
        if len(d.get("t", ())) < 2:
            return []
        fig, ax = plt.subplots(figsize=(7, 4))
        dp = np.maximum(np.asarray(d["p_max"]), -np.asarray(d["p_min"]))
        ax.semilogy(d["t"], np.maximum(dp, 1e-16))
        for tm in self.times(run.config):
            ax.axvline(tm, color="k", lw=0.5, ls=":")
        ax.set_xlabel("t [H/U]")
        ax.set_ylabel("max |p - p0| in the fluid")
        ax.set_title(f"pulse {run.config['direction']}, {run.config['acoustics']} boundaries")
        path = run.plots / "pulse.png"
        finish(fig, path)
        return [path]
