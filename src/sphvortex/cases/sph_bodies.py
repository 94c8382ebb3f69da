r"""SPH moving bodies (Section 3.1.1): a cylinder accelerated from rest in a closed tank.

``moving-cylinder``
    A circle of radius :math:`R` at the centre of a closed rectangular tank
    :math:`W \times H` of fluid at rest, walls and body by fixed ghost
    particles. From :math:`t = 0` the body is accelerated along :math:`x`
    with the smooth law

    .. math::
        a(t) = a_0 \sin^2\!\frac{\pi t}{2T} \quad (t < T), \qquad
        a(t) = a_0 \quad (t \ge T),

    so it starts from rest without an impulse. At early times (displacement
    small against the gaps, boundary layers thin) the flow is the potential
    flow of the body in the tank, and the force on the body is the
    added-mass force

    .. math:: F_x(t) = -C_a\,\rho_0\pi R^2\,a(t),

    with the confined coefficient :math:`C_a` of
    :func:`~sphvortex.sph.loads.added_mass_coefficient` (1.2028 for
    :math:`R = 0.25` in the :math:`2 \times 1.5` tank, against 1 in unbounded
    fluid). The figure is the least-squares :math:`C_a` fitted to the SPH
    force (3-9) over :math:`t \in [t_f/2, t_f]`, against that value.

The weakly compressible fluid needs a few acoustic crossings of the tank to
establish the incompressible response, so the ramp lasts several
:math:`W/c_0` (the default :math:`T = 0.25`, :math:`c_0 = 40`: five); what is
left of the start-up's sound waves averages out over the fit window. The
body and tank are free-slip by default, which keeps the flow irrotational
(the viscous term of a potential flow vanishes) so the comparison tests the
moving-ghost mirroring and the Neumann condition :math:`\partial p/\partial
n = \rho(g - \dot u_b)\cdot n` of (3-8) alone; with ``--slip no-slip`` the
boundary layer adds a friction and form drag of relative size
:math:`O(\sqrt{\nu t}/R)`, reported but not validated.
"""

from __future__ import annotations

import math

import numpy as np

from ..config import Param
from ..core.geometry import Circle, Rectangle
from ..sph import Domain, Particles, schemes
from ..sph.ghosts import Motion, Wall
from ..sph.lattice import KINDS, fill
from ..sph.loads import added_mass_coefficient
from ..sph.packing import pack_near
from .base import Case, Figure, cases
from .sph_cases import _check_scheme, _scheme_names, _wall_scheme_names
from .wall_quality import circle_layer_area, wall_figures

__all__ = ["MovingCylinder", "smooth_acceleration"]


def smooth_acceleration(a0: float, ramp: float) -> Motion:
    r"""Translation along :math:`x` from rest, :math:`a = a_0\sin^2(\pi t/2T)`, then :math:`a_0`.

    Velocity and displacement are the exact integrals:
    :math:`V = a_0(t/2 - \tfrac{T}{2\pi}\sin\tfrac{\pi t}{T})`,
    :math:`X = a_0(t^2/4 + \tfrac{T^2}{2\pi^2}(\cos\tfrac{\pi t}{T} - 1))`
    for :math:`t < T`, continued at constant acceleration.
    """
    a0, T = float(a0), float(ramp)
    w = math.pi / T
    vT = 0.5 * a0 * T
    xT = a0 * (0.25 * T * T - T * T / math.pi**2)

    def acceleration(t):
        return (a0 * math.sin(0.5 * w * t) ** 2 if t < T else a0, 0.0)

    def velocity(t):
        if t < T:
            return (a0 * (0.5 * t - math.sin(w * t) / (2.0 * w)), 0.0)
        return (vT + a0 * (t - T), 0.0)

    def displacement(t):
        if t < T:
            return (a0 * (0.25 * t * t + (math.cos(w * t) - 1.0) / (2.0 * w * w)), 0.0)
        s = t - T
        return (xT + vT * s + 0.5 * a0 * s * s, 0.0)

    return Motion(displacement=displacement, velocity=velocity, acceleration=acceleration)


@cases.register()
class MovingCylinder(Case):
    r"""Cylinder accelerated from rest in a closed tank: force against the confined added mass."""

    name = "moving-cylinder"
    description = (
        "Cylinder accelerated from rest in a closed tank, ghost-particle walls (SPH, Section "
        "3.1.1): force (3-9) vs the added-mass force of the confined potential flow."
    )
    runtime = "~15 s at nr=8, ~3 min at nr=16 (one thread)"
    time_unit = "sqrt(W/(2 a0)) (tank half-width W/2 = 1, a0 = 1)"
    methods = ("sph",)
    default_scheme = "delta"
    schemes = {"sph": _wall_scheme_names}
    params = (
        Param("nr", 8, "particles across the radius R (R / dx)", int, low=4, high=400),
        Param("ramp", 0.25, "duration T of the acceleration ramp", float, 0.0, 10.0, low_open=True),
        Param("c0", 40.0, "speed of sound (units sqrt(a0 W/2))", float, 1.0, 1e4),
        Param("re", 1000.0, "a0 tf D / nu (free-slip walls do not feel it)", float, 1.0, 1e7),
        Param(
            "slip", "free-slip", "wall and body condition", str, choices=("free-slip", "no-slip")
        ),
        Param("p0", 0.0, "background pressure of (3-1) (units rho0 a0 W/2)", float, 0.0, 1e6),
        Param("lattice", "square", "initial lattice", str, choices=KINDS),
    )
    defaults = {"tf": 0.5, "cfl": 1.5, "output_dt": 0.05}
    smoke_args = ("--nr", "4", "--tf", "0.1")
    R = 0.25
    #: width of the packed zone around the body
    PACK_WIDTH = 0.3
    a0 = 1.0
    rho0 = 1.0
    tank = ((-1.0, -0.75), (1.0, 0.75))
    #: |C_a(SPH) / C_a - 1| bound (the issue's 3%)
    tol = 0.03

    def validate(self, cfg):
        _check_scheme(cfg, self.default_scheme)

    def build(self, cfg):
        scheme = _check_scheme(cfg, self.default_scheme)
        R = self.R
        dx = R / cfg["nr"]
        lo, hi = self.tank
        box = Rectangle(list(lo), list(hi))
        cyl = Circle([0.0, 0.0], R)
        lat = fill(box, dx, bodies=(cyl,), kind=cfg["lattice"])
        # packed against the body's ghost rings (Colagrossi et al. 2012) within
        # PACK_WIDTH of the wall (2.5 kernel supports at least), clipped to the tank
        x = pack_near(lat.x, [cyl], dx, max(self.PACK_WIDTH, 10.0 * dx), region=box)[0]
        fluid = Particles(x, lat.volume)
        walls = [
            Wall(box, solid="outside", slip=cfg["slip"], name="tank", loads=False),
            Wall(
                cyl,
                slip=cfg["slip"],
                motion=smooth_acceleration(self.a0, cfg["ramp"]),
                name="cylinder",
            ),
        ]
        nu = self.a0 * float(cfg["tf"]) * 2.0 * R / cfg["re"]
        domain = Domain([lo[0] - 0.5, lo[1] - 0.5], [hi[0] + 0.5, hi[1] + 0.5])
        return schemes.get(scheme, "scheme")(
            fluid,
            domain,
            cfg["integrator"],
            walls=walls,
            ghost_lattice=(cfg["lattice"], dx, lo),
            c0=float(cfg["c0"]),
            rho0=self.rho0,
            nu=nu,
            p0=float(cfg["p0"]),
        )

    def coefficient(self) -> float:
        """:math:`C_a` of the circle centred in the tank (potential flow, extrapolated panels)."""
        lo, hi = self.tank
        return added_mass_coefficient(self.R, (0.0, 0.0), lo, hi, panels=64)

    def fit(self, run):
        r"""Least-squares :math:`C_a` over the second half of the run, two ways.

        ``force``: :math:`-F_x(t) = C_a\rho_0\pi R^2 a(t)`, instantaneous; the
        sound waves of the start-up ride on it (a few percent at fine
        resolution, where little damps them). ``impulse``: its time
        integral, :math:`-\int_0^t F_x\,dt' = C_a\rho_0\pi R^2 V(t)` (the
        fluid's momentum is :math:`m_a V`), trapezoidal in the
        diagnostics, which averages those waves out.
        """
        d = run.diagnostics()
        cfg = run.config
        t = np.asarray(d["t"], dtype=np.float64)
        motion = smooth_acceleration(self.a0, cfg["ramp"])
        a = np.array([motion.acceleration(tk)[0] for tk in t])
        v = np.array([motion.velocity(tk)[0] for tk in t])
        m = self.rho0 * math.pi * self.R**2
        sel = t >= 0.5 * t[-1]
        out = {}
        for key in ("cylinder_fx", "cylinder_fx_pressure"):
            f = -np.asarray(d[key], dtype=np.float64)
            imp = np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(t))])
            out[key] = float(np.dot(f[sel], a[sel]) / (m * np.dot(a[sel], a[sel])))
            out[key + "_impulse"] = float(np.dot(imp[sel], v[sel]) / (m * np.dot(v[sel], v[sel])))
        return out, int(sel.sum()), float(t[sel][0]), float(t[-1])

    def summary(self, run):
        ca = self.coefficient()
        fitted, n, t0, t1 = self.fit(run)
        src = (
            f"potential flow C_a = {ca:.5f} (sphvortex.sph.loads.added_mass_coefficient); "
            f"least squares over {n} steps, t in [{t0:.3g}, {t1:.3g}]"
        )
        figs = [
            Figure(
                "added_mass_ratio_impulse",
                fitted["cylinder_fx_impulse"] / ca,
                1.0,
                self.tol,
                source=src + " of the impulse -int F_x dt against C_a rho pi R^2 V(t)",
            ),
            Figure("added_mass_ratio", fitted["cylinder_fx"] / ca, 1.0, self.tol, source=src),
            Figure(
                "added_mass_ratio_pressure",
                fitted["cylinder_fx_pressure"] / ca,
                1.0,
                self.tol,
                source=src + " (pressure part of (3-9) only)",
            ),
        ]
        if run.config["slip"] != "free-slip":
            # potential flow is the reference of a slip wall only
            figs = [
                Figure.unchecked(
                    f.name,
                    f.value,
                    "no reference with a no-slip wall: the boundary layer's drag adds to the "
                    "added mass (potential flow is the reference of --slip free-slip)",
                    source=f.source,
                )
                for f in figs
            ]
        R = self.R
        return figs + wall_figures(
            run, Circle([0.0, 0.0], R), 1, R / run.config["nr"],
            layer_area=circle_layer_area(R), prefix="cylinder_",
        )  # fmt: skip


@cases.register()
class SpinUp(Case):
    r"""A cylinder spun up inside a fixed concentric one: the wall friction (3-9) on a curved wall.

    ``spin-up``
        Fluid at rest between the radii :math:`R_1 = 0.5` (:math:`D = 1`) and
        :math:`R_2 = 1.5`; from :math:`t = 0` the inner cylinder turns at
        :math:`\Omega(t) = \Omega\sin^2(\pi t/2T)` (:math:`T = 0.1`), then
        :math:`\Omega = 2` (wall speed :math:`U = 1`). Both walls are no-slip
        by body-fitted ghosts (the inner one moving with the rotation), the
        fluid is packed against them. The flow stays azimuthal and the
        moment on the inner cylinder has the reference
        :func:`~sphvortex.sph.loads.spin_up_moment` (the radial diffusion
        equation, Crank–Nicolson to 2e-5). With :math:`\nu = 1/140`
        (``--re`` :math:`UD/\nu`) the Stokes layer :math:`\sqrt{\nu t}`
        grows over :math:`t \in [0.5, 2]` from 0.6 to 1.2 :math:`\Delta x`
        at :math:`D/\Delta x = 10` (1.2 to 2.4 at the default 20), the
        boundary layer of the Re = 140 cylinder: the figure is the mean of the SPH moment (3-9) (the
        fluid's momentum exchange with the ghosts) over the reference there,
        within the 5 % the SPH-bodies issue asks of the cylinder's friction.
    """

    name = "spin-up"
    description = (
        "Cylinder spun up inside a fixed concentric one, body-fitted ghosts (SPH): the wall "
        "friction moment (3-9) against the radial diffusion equation's."
    )
    runtime = "~10 s at D/dx = 10, ~20 s at 20, ~1 min at 40 (one thread)"
    time_unit = "D/U (U = Omega R1 the wall speed)"
    methods = ("sph",)
    # delta-plus first, as for the cylinder: without shifting the moment carries the
    # start-up's pressure noise (+-30 % at D/dx = 10)
    schemes = {"sph": _scheme_names}
    params = (
        Param("resolution", 20, "D/dx of the inner cylinder", int, low=8, high=400),
        Param("re", 140.0, "U D / nu", float, 1.0, 1e6),
        Param("c0", 10.0, "speed of sound [U]", float, 1.0, 1e4),
        Param("ghosts", "fitted", "ghost layout of both walls", str,
              choices=("fitted", "lattice")),
    )  # fmt: skip
    defaults = {"tf": 2.0, "dt": None, "cfl": 1.0, "output_dt": 0.5}
    smoke_args = ("--resolution", "8", "--tf", "0.05")
    R1, R2, OMEGA, RAMP = 0.5, 1.5, 2.0, 0.1
    #: background pressure p0 = rho U^2 of (3-1), as the cylinder's: the fluid starts at it
    P0 = 1.0
    #: the SPH-bodies issue's bound on the friction part
    tol = 0.05
    window = (0.5, 2.0)

    def validate(self, cfg):
        _check_scheme(cfg)

    def omega(self, t):
        """:math:`\\Omega(t)`."""
        T = self.RAMP
        return self.OMEGA * math.sin(0.5 * math.pi * t / T) ** 2 if t < T else self.OMEGA

    def motion(self) -> Motion:
        W, T = self.OMEGA, self.RAMP

        def angle(t):
            if t < T:
                return W * (0.5 * t - T * math.sin(math.pi * t / T) / (2.0 * math.pi))
            return W * (0.5 * T + (t - T))

        def alpha(t):
            return W * 0.5 * math.pi / T * math.sin(math.pi * t / T) if t < T else 0.0

        return Motion(angle=angle, omega=self.omega, alpha=alpha, centre=(0.0, 0.0))

    def build(self, cfg):
        scheme = _check_scheme(cfg)
        dx = 2.0 * self.R1 / cfg["resolution"]
        inner, outer = Circle([0.0, 0.0], self.R1), Circle([0.0, 0.0], self.R2)
        lat = fill(outer, dx, bodies=(inner,))
        x = lat.x
        if cfg["ghosts"] == "fitted":
            # the whole gap is the zone; its rim of one support at the outer wall is held
            x = pack_near(x, [inner], dx, self.R2 - self.R1, region=outer)[0]
        walls = [
            Wall(outer, solid="outside", name="outer", ghosts=cfg["ghosts"], loads=False),
            Wall(inner, motion=self.motion(), name="inner", ghosts=cfg["ghosts"]),
        ]
        return schemes.get(scheme, "scheme")(
            Particles(x, dx * dx, p=self.P0), Domain([-2.5, -2.5], [2.5, 2.5]), cfg["integrator"],
            walls=walls, ghost_lattice=("square", dx, (-self.R2, -self.R2)),
            c0=float(cfg["c0"]), nu=2.0 * self.R1 * self.OMEGA * self.R1 / cfg["re"], p0=self.P0,
        )  # fmt: skip

    def summary(self, run):
        from ..sph.loads import spin_up_moment

        cfg = run.config
        d = run.diagnostics()
        t = np.asarray(d["t"], dtype=np.float64)
        nu = 2.0 * self.R1 * self.OMEGA * self.R1 / cfg["re"]
        sel = (t >= self.window[0]) & (t <= self.window[1]) & (t > 0.0)
        src = (
            f"radial diffusion equation (sphvortex.sph.loads.spin_up_moment); mean of the "
            f"ratio over t in [{self.window[0]:g}, {self.window[1]:g}]"
        )
        if not sel.any():
            return [Figure.unchecked("moment_ratio", math.nan,
                                     "the run ends before the window", source=src)]  # fmt: skip
        ref = spin_up_moment(t[sel], self.R1, self.R2, nu, self.omega)
        ratio = float(np.mean(np.asarray(d["inner_moment"])[sel] / ref))
        R = self.R1
        walls = wall_figures(
            run, Circle([0.0, 0.0], R), 1, 2.0 * R / cfg["resolution"],
            layer_area=circle_layer_area(R), prefix="inner_",
        )  # fmt: skip
        return [Figure("moment_ratio", ratio, 1.0, self.tol, source=src), *walls]
