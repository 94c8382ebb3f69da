r"""Cases of the viscous vortex method (Section 3.2) in free space, with exact references.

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

The flows past cylinders are in :mod:`~sphvortex.cases.cylinder` and
:mod:`~sphvortex.cases.cylinder_pair`.
"""

from __future__ import annotations

import math

import numpy as np

from ..config import Param
from .base import Case, Figure, cases
from .vm_setup import (
    lamb_oseen_particles,
    require_dt,
    vm_model,
    vm_params,
)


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
        *vm_params(),
    )
    defaults = {"tf": 2.0, "dt": 0.1, "cfl": 1.0}
    smoke_args = ("--t0", "0.2")

    def validate(self, cfg):
        require_dt(cfg)

    def build(self, cfg):
        model = vm_model(cfg, nu=cfg["nu"], u_inf=(0.0, 0.0))
        x, g, a = lamb_oseen_particles(model, cfg["gamma"], (0.0, 0.0), cfg["t0"])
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
        *vm_params(drop_tol=1e-6),
    )
    defaults = {"tf": 1.0, "dt": 0.05, "cfl": 1.0, "output_dt": 0.1}
    smoke_args = ("--a0", "0.1", "--nu", "1e-3")

    def validate(self, cfg):
        require_dt(cfg)

    def build(self, cfg):
        model = vm_model(cfg, nu=cfg["nu"], u_inf=(0.0, 0.0))
        d, g = cfg["d"], cfg["gamma"]
        age = cfg["a0"] ** 2 / (4.0 * cfg["nu"])
        g2 = g if cfg["kind"] == "co" else -g
        x1, g1, a1 = lamb_oseen_particles(model, g, (0.5 * d, 0.0), age)
        x2, gb, a2 = lamb_oseen_particles(model, g2, (-0.5 * d, 0.0), age)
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
