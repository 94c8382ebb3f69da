r"""What a :class:`~sphvortex.vortex.scheme.VortexMethod` run reports: diagnostics, output.

:class:`Observation` is the part of the model that reads the state without
changing it: the vortex count, the circulation of the fluid, the bodies and
the dropped vorticity (Kelvin's bookkeeping), the loads of both routes as the
step left them, the moments, the probes' velocity (3-14) and pressure
(:mod:`sphvortex.vortex.pressure`), the wall arrays, the fields at given
points and the snapshot groups. It is a base of
:class:`~sphvortex.vortex.scheme.VortexMethod` and reads that model's state,
wall solution and loads. ``_LOAD_COLUMNS`` and ``_BODY_COLUMNS`` name the
load columns of the diagnostics.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.exact_sum import fsum
from . import loads
from .direct_sums import _biot_savart

__all__ = ["Observation"]

_LOAD_COLUMNS = (
    "cd",
    "cl",
    "cd_pressure",
    "cd_friction",
    "cl_pressure",
    "cl_friction",
    "cd_impulse",
    "cl_impulse",
)
# per body (prefixed by the body's name) with several bodies: the wall-stress route only
_BODY_COLUMNS = ("cd", "cl", "cd_pressure", "cd_friction", "cl_pressure", "cl_friction")


class Observation:
    """Diagnostics and output of :class:`~sphvortex.vortex.scheme.VortexMethod` (a base of it)."""

    @property
    def n_particles(self) -> int:
        return len(self.state["x"])

    def check_finite(self) -> str | None:
        """``x`` or ``gamma`` if it holds a NaN or inf (random-walk cell areas are NaN)."""
        for k in ("x", "gamma"):
            if not np.all(np.isfinite(self.state[k])):
                return k
        return None

    def body_circulation(self) -> float:
        r"""Circulation of the body, :math:`\sum_k g_k\Delta s_k + 2A\Omega` (0 without body)."""
        if self.panels is None or self.wall is None:
            return 0.0
        P = self.panels
        return fsum(self.wall.g * P.length) + 2.0 * P.area * self.wall.omega

    def body_circulations(self) -> np.ndarray:
        r"""Circulation :math:`\sum_{k\in b} g_k\Delta s_k + 2A_b\Omega` of every body.

        Kelvin's condition per body makes it minus :attr:`kelvin` (what each body
        has released) to round-off.
        """
        if self.panels is None or self.wall is None:
            return np.zeros(len(self.bodies))
        if not self.multi:
            return np.array([self.body_circulation()])
        return self.panels.circulations(self.wall.g)

    def diagnostics(self, t: float) -> dict[str, float]:
        """Vortex count, total circulation, loads by both routes, moments."""
        x, g = self.state["x"], self.state["gamma"]
        fluid = fsum(g)
        pos = g > 0
        gp = fsum(g[pos])
        with np.errstate(invalid="ignore", divide="ignore"):
            om = g / self.state["area"]
        row = {
            "n_vortices": len(g),
            # fluid + body + dropped: Kelvin's theorem keeps it at its initial value
            "circulation": fluid + self.sc["dropped"] + self.body_circulation(),
            "circulation_fluid": fluid,
            "circulation_dropped": self.sc["dropped"],
            "n_far_wake": len(self.far["gamma"]),
            **self._loads,
            "omega_max": float(np.max(np.abs(om))) if len(g) else 0.0,
            "angular_impulse": fsum(g * (x[:, 0] ** 2 + x[:, 1] ** 2)),
            "moment_x": fsum(g * x[:, 0]),
            "moment_y": fsum(g * x[:, 1]),
            "moment_xx": fsum(g * x[:, 0] ** 2),
            "moment_xy": fsum(g * x[:, 0] * x[:, 1]),
            "moment_yy": fsum(g * x[:, 1] ** 2),
            "centroid_pos_x": fsum(g[pos] * x[pos, 0]) / gp if gp > 0 else math.nan,
            "centroid_pos_y": fsum(g[pos] * x[pos, 1]) / gp if gp > 0 else math.nan,
        }
        if self.multi:
            for name, cb, rb in zip(
                self.panels.names, self.body_circulations(), self.kelvin, strict=True
            ):
                row[f"{name}_circulation"] = float(cb)
                row[f"{name}_released"] = float(rb)
        if self.probes is not None:
            u = self.probe_velocity(t)
            p = self.probe_pressure(t, u) if self.probe_pressure_on else None
            for k in range(len(u)):
                row[f"probe{k}_u"], row[f"probe{k}_v"] = float(u[k, 0]), float(u[k, 1])
                if p is not None:
                    row[f"probe{k}_p"] = float(p[k])
        return row

    @property
    def _pressure_solver(self):
        # the double-layer matrix depends on the shapes only: factorised once
        s = getattr(self, "_dirichlet", None)
        if s is None and self.panels is not None:
            from .pressure import DirichletExterior

            s = self._dirichlet = DirichletExterior(self.panels)
        return s

    def field_pressure(self, t, points, x, g, wall_g=None, wall_p=None, **kw) -> np.ndarray:
        r"""Pressure :math:`p - p_\infty` at ``points`` (:func:`.pressure.pressure`).

        The wall data are the wall-stress route's :math:`p_w` (3-21), (3-22) of
        the state (``wall_p``, per panel, any constant per body; None or NaN: a
        steady slip wall, as at an impulsive start before the first step); the
        frame term :math:`\dot U_r(t)` and the body rotation :math:`\Omega(t)`
        are taken at ``t``. Keywords go to
        :func:`~sphvortex.vortex.pressure.pressure` (``u_vortices``,
        ``u_points``, ``tol``, ``method``). NaN inside the bodies.
        """
        from . import pressure

        with_body = self.panels is not None and wall_g is not None
        p, _ = pressure.pressure(
            points,
            x,
            g,
            self.sigma,
            self.core,
            self.panels if with_body else None,
            wall_g,
            self.stream_at(t),
            stream_rate=self.stream_dot_at(t),
            wall_pressure=wall_p,
            omega=self.omega_at(t),
            rho=self.rho,
            solver=self._pressure_solver if with_body else None,
            **kw,
        )
        return p

    def probe_pressure(self, t: float, u_probes=None) -> np.ndarray:
        r"""Pressure :math:`p - p_\infty` at the probes for the current state.

        The velocity of every vortex (3-14) is one more fast sum over the
        particles (the Bernoulli source :math:`B_\omega` needs it); the sums at
        the probes are direct, the Bernoulli source at the panels' midpoints and
        the wall velocity use the fast sums (``fmm_tol``).
        """
        x, g = self.state["x"], self.state["gamma"]
        uj = np.zeros((0, 2))
        if len(x):
            uj = self.stream_at(t) + self._vortex_velocity(x, g, t=t)
            if self.panels is not None and self.wall is not None:
                uj = uj + self.panels.induced_velocity(x, self.wall, self._sheet_tol)
        if u_probes is None:
            u_probes = self.probe_velocity(t)
        wall = self.wall if self.panels is not None else None
        return self.field_pressure(
            t,
            self.probes,
            x,
            g,
            None if wall is None else wall.g,
            getattr(self, "_p", None),
            u_vortices=uj,
            u_points=u_probes,
            tol=self.fmm_tol,
        )

    def probe_velocity(self, t: float) -> np.ndarray:
        """Velocity (3-14) at the probes for the current state (direct sums: few targets)."""
        x, g = self.state["x"], self.state["gamma"]
        u = np.tile(self.stream_at(t), (len(self.probes), 1))
        if len(x):
            u += _biot_savart()(
                x, g, self.sigma, targets=self.probes, core=self.core, method="direct"
            )
        u += self.far_velocity(t, self.probes)
        if self.panels is not None and self.wall is not None:
            u += self.panels.induced_velocity(self.probes, self.wall)
        return u

    def wall_data(self) -> dict[str, np.ndarray] | None:
        """Wall arrays: midpoints, angle, bound sheet, last released sheet, Cp, vorticity.

        With several bodies the arrays run over all panels, body after body, with
        ``body`` the body index of each panel; the angle and :math:`C_p` are
        those of each body on its own (about its centre, the front of each body
        at :math:`C_p = 1`).
        """
        if self.panels is None:
            return None
        if self.multi:
            return self._wall_data_bodies()
        P = self.panels
        p = getattr(self, "_p", None)
        if p is None or not math.isfinite(self.speed):
            theta = np.mod(np.arctan2(*(P.midpoint - P.center).T[::-1]), 2 * math.pi)
            cp = np.full(P.n, math.nan)
        else:
            theta, cp = loads.pressure_coefficient(P, p, self.rho, self.speed, self.u_inf)
        return {
            "x": P.midpoint.copy(),
            "theta": theta,
            "g": self.wall.g.copy(),
            "gamma": np.array(self.sheet),
            "cp": cp,
            "omega": np.array(self.omega_wall),
        }

    def _wall_data_bodies(self) -> dict[str, np.ndarray]:
        p = getattr(self, "_p", None)
        theta, cp = [], []
        for P, sl in zip(self.bodies, self._slices, strict=True):
            if p is None or not math.isfinite(self.speed):
                theta.append(np.mod(np.arctan2(*(P.midpoint - P.center).T[::-1]), 2 * math.pi))
                cp.append(np.full(P.n, math.nan))
            else:
                th, c = loads.pressure_coefficient(P, p[sl], self.rho, self.speed, self.u_inf)
                theta.append(th)
                cp.append(c)
        return {
            "x": self.panels.midpoint.copy(),
            "theta": np.concatenate(theta),
            "g": self.wall.g.copy(),
            "gamma": np.array(self.sheet),
            "cp": np.concatenate(cp),
            "omega": np.array(self.omega_wall),
            "body": self.panels.body.copy(),
        }

    def fields(self, groups: dict, t: float, points: np.ndarray) -> dict[str, np.ndarray]:
        r"""Velocity (3-14), vorticity, pressure and :math:`C_p` at ``points``.

        From a snapshot's particles and bound sheet (:mod:`sphvortex.vortex.fields`);
        inside a body the velocity is the rigid motion (zero at rest; during a
        rotation pulse the interior vorticity :math:`2\Omega` is included) and the
        vorticity that of the vortices only. ``p`` is :math:`p - p_\infty` from
        the Bernoulli function (:mod:`sphvortex.vortex.pressure`), with the
        snapshot's wall :math:`C_p` (the wall-stress route) as wall data, NaN
        inside the bodies; ``cp`` is :math:`(p - p_\infty)/(\tfrac12\rho U^2)`.
        """
        from . import fields

        part = groups.get("particles", {})
        x = part.get("x", np.zeros((0, 2)))
        g = part.get("gamma", np.zeros(0))
        wall = groups.get("wall", {})
        u = fields.velocity(
            points,
            x,
            g,
            self.sigma,
            self.core,
            self.panels if "g" in wall else None,
            wall.get("g"),
            self.stream_at(t),
            tol=self.fmm_tol,
        )
        om = self.omega_at(t)
        if om and "g" in wall and not self.multi:
            # a rotating body's interior vorticity 2 Omega, as in the probes' velocity
            u = u + self.panels.rotation_velocity(om, points, self.fmm_tol)
        out = {"u": u, "omega": fields.vorticity(points, x, g, self.sigma, self.core)}
        wall_p = None
        if "cp" in wall and math.isfinite(self.speed):
            # the stored Cp is the wall route's pressure up to a constant, which the field fixes
            wall_p = 0.5 * self.rho * self.speed**2 * np.asarray(wall["cp"], dtype=np.float64)
        out["p"] = self.field_pressure(
            t, points, x, g, wall.get("g"), wall_p, u_points=u, tol=self.fmm_tol
        )
        if math.isfinite(self.speed):
            out["cp"] = out["p"] / (0.5 * self.rho * self.speed**2)
        return out

    def snapshot(self) -> dict[str, dict[str, np.ndarray]]:
        st = self.state
        with np.errstate(invalid="ignore", divide="ignore"):
            om = st["gamma"] / st["area"]
        out = {"particles": {"x": st["x"], "gamma": st["gamma"], "id": st["id"], "omega": om}}
        w = self.wall_data()
        if w is not None:
            out["wall"] = w
        if len(self.far["gamma"]):
            out["far_wake"] = {"x": self.far["x"], "gamma": self.far["gamma"]}
        return out
