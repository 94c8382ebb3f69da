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

import numpy as np

from ..config import Param
from ..core.geometry import Rectangle
from ..errors import ConfigError
from ..sph import Domain, Particles, box_lattice, schemes
from ..sph.ghosts import Wall
from ..sph.open_boundaries import InflowBuffer, OutflowBuffer
from .base import Case, Figure, cases

__all__ = ["ChannelFlow"]


def _scheme_names() -> tuple[str, ...]:
    return ("delta", *sorted(n for n in schemes if n != "delta"))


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
        Param("mach", 0.1, "U / c0", float, 0.0, 0.5, low_open=True),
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

    def build(self, cfg):
        self.validate(cfg)
        scheme = cfg.get("scheme") or self.default_scheme
        H, U = self.H, self.U
        dx = H / cfg["nx"]
        L = max(round(cfg["length"] / dx), 4) * dx
        lat = box_lattice([0.0, 0.0], [L, H], dx)
        T = float(cfg["ramp"])
        fluid = Particles(lat.x, lat.volume, u=(0.0 if T > 0.0 else U, 0.0))

        def inflow(t):
            if t >= T:
                return (U, 0.0)
            return (U * np.sin(0.5 * np.pi * t / T) ** 2, 0.0)

        pad = 6.0 * dx
        domain = Domain([-pad - H, -H], [L + pad + H, 2.0 * H])
        walls = [
            Wall(Rectangle([-pad - 2 * H, -H], [L + pad + 2 * H, 0.0]), slip="free-slip",
                 name="bottom", loads=False),
            Wall(Rectangle([-pad - 2 * H, H], [L + pad + 2 * H, 2.0 * H]), slip="free-slip",
                 name="top", loads=False),
        ]  # fmt: skip
        bounds = [
            InflowBuffer(0.0, (0.0, H), inflow if T > 0.0 else (U, 0.0), name="inflow"),
            OutflowBuffer(L, (0.0, H), name="outflow", velocity=cfg["outflow_velocity"]),
        ]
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
            Figure(
                "particles_lost",
                float(np.max(np.abs(d["n_lost"]))),
                0.0,
                0.0,
                source="initial + created - removed - present, every step",
            ),
        ]

    def plot(self, run):
        """``channel_flow.png``: cumulative masses, channel-mean velocity, particles by id."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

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
        ax.set_title("cumulative mass through the openings")
        ax.legend()
        ax = axes[1]
        ax.plot(t, d["momentum_x"] / d["mass"] / self.U)
        ax.set_xlabel("t [H/U]")
        ax.set_title("channel-mean u / U")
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
        ax.set_title(f"fluid (o), inflow (s), outflow (^) at t = {float(attrs['t']):.3g}")
        fig.tight_layout()
        path = run.plots / "channel_flow.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        return [path]
