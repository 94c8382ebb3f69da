r"""Vortex patches and point vortices with exact solutions (Section 2.4 of the paper).

Four method-agnostic problems of the 2D Euler and Navier–Stokes equations in
vorticity form, (2-28) and (2-36), each with a closed-form answer:

``kirchhoff-ellipse``
    An elliptic patch of uniform vorticity :math:`\omega_0` and semi-axes
    :math:`a \ge b` rotates rigidly with
    :math:`\Omega = \omega_0 ab/(a+b)^2` (Kirchhoff 1876; Lamb 1932, §159),
    and is stable for :math:`a/b \le 3` (Love 1893).
``rankine-patch``
    A circular patch of radius :math:`R` is a steady solution; inside it the
    fluid turns rigidly at :math:`\omega_0/2`.
``disk-vortex``
    A point vortex of circulation :math:`\Gamma` at radius :math:`r_0` in the
    disk of radius :math:`R` (kernel :math:`K_\Omega` of (2-35)) is carried
    by its image :math:`-\Gamma` at :math:`R^2/r_0` around the centre with
    speed :math:`\frac{\Gamma}{2\pi}\frac{r_0}{R^2 - r_0^2}`, i.e. angular
    velocity :math:`\Omega = \Gamma/(2\pi(R^2 - r_0^2))`.
``lamb-oseen-random``
    A point vortex diffusing under (2-36) is the Lamb–Oseen vortex
    :math:`\omega = \Gamma e^{-r^2/(4\nu t)}/(4\pi\nu t)`; Chorin's random
    walk reproduces it in the mean, within :math:`O(N^{-1/2})`.

The cases judge a run only through the model's diagnostics (``moment_*``,
``impulse_*``, ``angular_impulse``, ``hamiltonian``) and snapshots (``x``,
``gamma``, ``id`` of group ``particles``), so any vortex scheme providing
them can be added to ``methods``.
"""

from __future__ import annotations

import math

import numpy as np

from ..config import Param
from ..core.vortex_cores import cores
from ..errors import ConfigError
from ..io.figures import finish, pyplot
from .base import Case, Figure, cases

_CORES = tuple(cores)
# core radius in units of the mean particle spacing when --eps is not given:
# blobs must overlap (eps > h) for the smoothed vorticity to be smooth
_OVERLAP = 1.5


def _core_param(default: str = "gaussian-2") -> Param:
    return Param("core", default, "regularized core of K_ε (2-32)", str, choices=_CORES)


def _unit_disk(n: int):
    """Ring discretization of the unit disk with about ``n`` particles, and its spacing ``h``."""
    from ..meanfield.point_vortex import ring_patch

    h = math.sqrt(math.pi / n)
    x, area = ring_patch(1.0, h)
    return x, area, h


def _rate_fit(t, angle, rate_ref: float, period: float = 2.0 * math.pi) -> float:
    r"""Least-squares rate of an angle sampled at times ``t``, unwrapped about ``rate_ref``.

    The residual :math:`\theta - \Omega_{ref} t` is wrapped to one ``period``
    and unwrapped in time, so sparse rows (large ``--diag-every``) are safe
    as long as the accumulated error stays below half a period.
    """
    t = np.asarray(t, dtype=float)
    if len(t) < 2 or np.ptp(t) <= 0.0:
        return math.nan
    scale = 2.0 * math.pi / period
    res = np.unwrap(np.angle(np.exp(1j * scale * (np.asarray(angle) - rate_ref * t)))) / scale
    return rate_ref + float(np.polyfit(t, res, 1)[0])


def _central_moments(d: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Second moments about the centre of vorticity, per diagnostics row."""
    g = d["circulation"]
    cx, cy = d["moment_x"] / g, d["moment_y"] / g
    mxx = d["moment_xx"] - g * cx * cx
    mxy = d["moment_xy"] - g * cx * cy
    myy = d["moment_yy"] - g * cy * cy
    return mxx, mxy, myy


def _invariant_figures(d: dict, which: tuple[str, ...], tol: dict[str, float]) -> list[Figure]:
    r"""Drift figures :math:`\max_t |I(t) - I(0)|` of conserved diagnostics, made unitless.

    The angular impulse is scaled by its initial value, the Hamiltonian by the
    energy unit :math:`\Gamma^2/(4\pi)` (:math:`H` itself depends on the
    length unit through the logarithm of (2-30)).
    """
    out = []
    gamma = abs(float(d["circulation"][0]))
    for key in which:
        v = d[key]
        if key == "hamiltonian":
            scale, src = gamma**2 / (4.0 * math.pi), "Hamiltonian of (2-32) is conserved"
        else:
            scale, src = abs(float(v[0])), f"{key} of (2-32) is conserved"
        drift = float(np.max(np.abs(v - v[0]))) / scale if scale > 0 else math.nan
        out.append(Figure(f"{key}_drift", drift, 0.0, tol[key], source=src))
    return out


def _first_last(run):
    """``(t0, particles0), (t1, particles1)`` of the first and last snapshot, sorted by id."""
    snaps = run.snapshots()
    out = []
    for path in (snaps[0], snaps[-1]):
        attrs, groups = run.read(path)
        p = groups["particles"]
        order = np.argsort(p["id"], kind="stable")
        out.append((float(attrs["t"]), {k: np.asarray(v)[order] for k, v in p.items()}))
    return out


def run_time_unit(run) -> str:
    """The time unit of the run's case."""
    from .base import cases

    return cases[run.case_name].time_unit


def _scatter_plot(run, title: str, aspect_box: float, length: str = "L") -> list:
    """``plots/particles.png``: the first (grey) and last (blue) particle positions."""
    plt = pyplot()

    (t0, p0), (t1, p1) = _first_last(run)
    fig, ax = plt.subplots(figsize=(5, 5))
    ax.scatter(p0["x"][:, 0], p0["x"][:, 1], s=2, c="0.7", label=f"t = {t0:.3g}")
    ax.scatter(p1["x"][:, 0], p1["x"][:, 1], s=2, c="C0", label=f"t = {t1:.3g}")
    ax.set_xlim(-aspect_box, aspect_box)
    ax.set_ylim(-aspect_box, aspect_box)
    ax.set_aspect("equal")
    ax.set_xlabel(f"x [{length}]")
    ax.set_ylabel(f"y [{length}]")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(f"{title}: first and last positions (t in {run_time_unit(run)})", fontsize=9)
    path = run.plots / "particles.png"
    finish(fig, path, layout=False)
    return [path]


# ---- Kirchhoff ellipse -----------------------------------------------------------
_KA, _KB = 1.0, 0.5


@cases.register()
class KirchhoffEllipse(Case):
    r"""Kirchhoff's elliptic vortex patch (2-28): rigid rotation at :math:`\omega_0 ab/(a+b)^2`.

    The patch :math:`x^2/a^2 + y^2/b^2 < 1` of vorticity :math:`\omega_0 = 1`
    is the unit disk's ring discretization mapped by
    :math:`(x, y) \to (ax, by)`, which keeps every particle's share
    :math:`\Gamma_i` of the circulation :math:`\pi ab\,\omega_0` and the
    second moments exact. The orientation :math:`\theta` of the patch is read
    from the central second moments :math:`M` of the diagnostics,

    .. math::
        \tan 2\theta = \frac{2M_{xy}}{M_{xx} - M_{yy}},\qquad
        \frac{a}{b} = \sqrt{\lambda_{max}(M)/\lambda_{min}(M)},

    and its rate is the least-squares slope of :math:`\theta(t)`, compared
    with :math:`\Omega = \omega_0 ab/(a+b)^2`; the default ``tf`` is one
    period :math:`2\pi/\Omega` of the default ellipse.
    """

    name = "kirchhoff-ellipse"
    description = "Elliptic vortex patch rotating rigidly at ω0ab/(a+b)² (Kirchhoff 1876)."
    runtime = "~20 s (45 s on a loaded machine); --method vm ~1 min"
    time_unit = "1/ω0"
    methods = ("meanfield", "vm")
    schemes = {"meanfield": ("point-vortex",), "vm": ("inviscid",)}
    #: the vortex method's step (when --dt is not given) is the period / this; the
    #: case's CFL number 0.25 then makes 400 steps per period
    vm_steps_per_period = 100
    params = (
        Param("a", _KA, "semi-axis along x [L]", float, low=0.0, low_open=True),
        Param("b", _KB, "semi-axis along y [L], a/3 <= b <= a", float, low=0.0, low_open=True),
        Param("n", 1000, "number of particles (approximate)", int, low=7, high=200_000),
        Param(
            "eps",
            None,
            f"core radius ε [L]; default {_OVERLAP} h with h = sqrt(πab/n)",
            float,
            low=0.0,
        ),
        _core_param(),
    )
    defaults = {"tf": 2.0 * math.pi * (_KA + _KB) ** 2 / (_KA * _KB), "cfl": 0.25}
    smoke_args = ("--n", "60")

    #: drift tolerances of the invariants over the default run: RK4 at CFL 0.25
    #: loses about 1e-4 of the angular impulse per period (measured 9e-5)
    invariant_tolerance = {"angular_impulse": 1e-3, "hamiltonian": 1e-3}

    def validate(self, cfg):
        a, b = cfg["a"], cfg["b"]
        if not (a / 3.0 <= b <= a):
            raise ConfigError(
                "b", f"got {b}; allowed: a/3 <= b <= a (a = {a}; Love 1893 stability, a >= b)"
            )

    def build(self, cfg):
        a, b = cfg["a"], cfg["b"]
        x, area, h = _unit_disk(cfg["n"])
        h_ab = h * math.sqrt(a * b)
        eps = cfg["eps"] if cfg["eps"] is not None else _OVERLAP * h_ab
        if cfg["method"] == "vm":
            # the inviscid vortex method (nu = 0): the same blobs, advected by RK4 with the
            # fast sum (3-19) instead of the direct sum of (2-32)
            from ..vortex.scheme import VortexMethod

            if not 0.0 < eps <= 10.0 * h_ab:
                raise ConfigError(
                    "eps", f"got {eps}; allowed with --method vm: 0 < eps <= {10 * h_ab:g}"
                )
            dt = cfg["dt"]
            if dt is None:
                dt = 2.0 * math.pi / self.rate(a, b) / self.vm_steps_per_period
            model = VortexMethod(
                cfg["integrator"],
                nu=0.0,
                dt=dt,
                u_inf=(0.0, 0.0),
                h=h_ab,
                core=cfg["core"],
                core_ratio=eps / h_ab,
                fmm_tol=1e-10,
            )
        else:
            from ..meanfield.point_vortex import PointVortex

            model = PointVortex(cfg["integrator"], core=cfg["core"], eps=eps)
        model.set_particles(x * np.array([a, b]), area * (a * b))
        return model

    @staticmethod
    def rate(a: float, b: float, omega0: float = 1.0) -> float:
        r"""Kirchhoff's rotation rate :math:`\Omega = \omega_0 ab/(a+b)^2`."""
        return omega0 * a * b / (a + b) ** 2

    def summary(self, run):
        cfg = run.config
        a, b = cfg["a"], cfg["b"]
        d = run.diagnostics()
        mxx, mxy, myy = _central_moments(d)
        theta = 0.5 * np.arctan2(2.0 * mxy, mxx - myy)
        ref = self.rate(a, b)
        rate = _rate_fit(d["t"], theta, ref, period=math.pi)
        lam = np.linalg.eigvalsh(np.array([[mxx[-1], mxy[-1]], [mxy[-1], myy[-1]]]))
        ratio = math.sqrt(lam[1] / lam[0]) if lam[0] > 0 else math.nan
        src = "Kirchhoff (1876); Lamb (1932) §159"
        return [
            Figure("rotation_rate", rate, ref, 0.01, True, src, "ω0"),
            Figure("aspect_ratio", ratio, a / b, 0.01, True, src + ": shape preserved"),
            # the vortex method does not evaluate the Hamiltonian (2-30)
            *_invariant_figures(
                d,
                tuple(k for k in ("angular_impulse", "hamiltonian") if k in d),
                self.invariant_tolerance,
            ),
        ]

    def plot(self, run):
        cfg = run.config
        return _scatter_plot(run, "Kirchhoff ellipse", 1.2 * max(cfg["a"], cfg["b"]))


# ---- Rankine patch -----------------------------------------------------------------
@cases.register()
class RankinePatch(Case):
    r"""Circular vortex patch (Rankine vortex): a steady solution of (2-28).

    The unit disk of vorticity :math:`\omega_0 = 1` (ring discretization)
    must keep every particle on its circle while the inside turns rigidly
    at :math:`\omega_0/2`. Figures, from the first and last snapshot matched
    by particle id:

    * ``interior_rotation_rate``:
      :math:`\sum_i\Gamma_i r_i^2\,\Delta\theta_i/(\Delta t\sum_i\Gamma_i r_i^2)`
      over the particles with :math:`0 < r_i < R/2`, far from the smoothed
      edge, against :math:`\omega_0/2`;
    * ``radius_change_l2``:
      :math:`\big(\sum_i\Gamma_i(r_i(t) - r_i(0))^2/\sum_i\Gamma_i\big)^{1/2}/R`,
      against 0;
    * the drift of the angular impulse and of the Hamiltonian.

    The interior rate error is the ring lattice's, :math:`O((h/R)^2)` (about
    :math:`(h/R)^2` for ``gaussian-2``: 0.3 % at the default ``n``).
    """

    name = "rankine-patch"
    description = "Circular vortex patch: steady, interior turning rigidly at ω0/2."
    runtime = "~10 s (25 s on a loaded machine)"
    time_unit = "1/ω0"
    methods = ("meanfield",)
    schemes = {"meanfield": ("point-vortex",)}
    params = (
        Param("n", 1200, "number of particles (approximate)", int, low=7, high=200_000),
        Param(
            "eps",
            None,
            f"core radius ε [R]; default {_OVERLAP} h with h = sqrt(π/n)",
            float,
            low=0.0,
        ),
        _core_param(),
    )
    # one turn of the interior
    defaults = {"tf": 4.0 * math.pi, "cfl": 0.25}
    smoke_args = ("--n", "60")

    invariant_tolerance = {"angular_impulse": 1e-3, "hamiltonian": 1e-3}

    def build(self, cfg):
        from ..meanfield.point_vortex import PointVortex

        x, area, h = _unit_disk(cfg["n"])
        eps = cfg["eps"] if cfg["eps"] is not None else _OVERLAP * h
        model = PointVortex(cfg["integrator"], core=cfg["core"], eps=eps)
        model.set_particles(x, area)
        return model

    def summary(self, run):
        (t0, p0), (t1, p1) = _first_last(run)
        figs = []
        ref = 0.5
        dt = t1 - t0
        g = p0["gamma"]
        z0 = p0["x"][:, 0] + 1j * p0["x"][:, 1]
        z1 = p1["x"][:, 0] + 1j * p1["x"][:, 1]
        r0, r1 = np.abs(z0), np.abs(z1)
        inner = (r0 > 0.0) & (r0 < 0.5)
        if dt > 0 and np.any(inner):
            # turned angle = the exact one plus the wrapped deviation from it
            dth = ref * dt + np.angle(z1 * np.conj(z0) * np.exp(-1j * ref * dt))
            w = g * r0 * r0
            rate = float(np.sum((w * dth)[inner]) / np.sum(w[inner]) / dt)
        else:
            rate = math.nan
        figs.append(
            Figure(
                "interior_rotation_rate",
                rate,
                ref,
                0.01,
                True,
                "Rankine vortex: u_θ = ω0 r/2 inside the patch",
                "ω0",
            )
        )
        l2 = float(np.sqrt(np.sum(g * (r1 - r0) ** 2) / np.sum(g)))
        figs.append(Figure("radius_change_l2", l2, 0.0, 0.005, source="steady patch", unit="R"))
        figs += _invariant_figures(
            run.diagnostics(), ("angular_impulse", "hamiltonian"), self.invariant_tolerance
        )
        return figs

    def plot(self, run):
        return _scatter_plot(run, "Rankine patch", 1.2, length="R")


# ---- vortex in a disk ----------------------------------------------------------------
@cases.register()
class DiskVortex(Case):
    r"""A point vortex in the unit disk (2-35): orbit at the image-vortex rate.

    With :math:`\Gamma = R = 1`, the vortex at radius :math:`r_0` sees only
    its image, and the regularized self-image velocity of
    :mod:`sphvortex.meanfield.point_vortex` gives the angular velocity

    .. math::
        \Omega = \frac{\Gamma\,q(\rho_0/\varepsilon)}{2\pi(R^2 - r_0^2)},\qquad
        \rho_0 = \frac{R^2 - r_0^2}{R},

    which for :math:`\varepsilon = 0` (the default) is the classical image
    rate :math:`\Gamma/(2\pi(R^2 - r_0^2))` (speed
    :math:`\frac{\Gamma}{2\pi}\frac{r_0}{R^2 - r_0^2}`). The orbit angle is
    that of the linear impulse :math:`\Gamma x`, which therefore is *not*
    conserved: ``impulse_excursion``
    :math:`\max_t|P(t) - P(0)|/(\Gamma r_0)` is compared with the exact
    :math:`\max_t 2|\sin(\Omega t/2)|`. The default ``tf`` is one orbit.
    """

    name = "disk-vortex"
    description = "Point vortex in a disk orbiting at the image-vortex rate Γ/(2π(R²−r0²))."
    runtime = "~5 s"
    time_unit = "R²/Γ"
    methods = ("meanfield",)
    schemes = {"meanfield": ("point-vortex",)}
    params = (
        Param("r0", 0.5, "initial distance from the centre [R]", float, 0.0, 1.0, True, True),
        Param("eps", 0.0, "core radius ε [R]; 0: singular point vortex (2-31)", float, low=0.0),
        _core_param(),
    )
    defaults = {"tf": 4.0 * math.pi**2 * (1.0 - 0.25), "cfl": 0.5}
    smoke_args = ()

    #: RK4 at CFL 0.5 turns the vortex by 0.19 rad a step and shrinks its orbit
    #: by about (0.19)^6/144 of r0^2 a step: 2e-5 over one orbit
    invariant_tolerance = {"angular_impulse": 1e-4, "hamiltonian": 1e-4}

    def build(self, cfg):
        from ..meanfield.point_vortex import PointVortex

        model = PointVortex(
            cfg["integrator"], core=cfg["core"], eps=cfg["eps"], domain="disk", radius=1.0
        )
        model.set_particles(np.array([[cfg["r0"], 0.0]]), 1.0)
        return model

    @staticmethod
    def rate(r0: float, eps: float = 0.0, core: str = "gaussian-2") -> float:
        r"""Orbit angular velocity :math:`\Gamma q(\rho_0/\varepsilon)/(2\pi(R^2 - r_0^2))`.

        With :math:`\Gamma = R = 1`; ``eps = 0`` gives :math:`q = 1`.
        """
        d = 1.0 - r0 * r0
        q = 1.0 if eps == 0.0 else float(cores[core].q(np.array([d]), eps)[0])
        return q / (2.0 * math.pi * d)

    def summary(self, run):
        cfg = run.config
        d = run.diagnostics()
        ref = self.rate(cfg["r0"], cfg["eps"], cfg["core"])
        px, py = d["impulse_x"], d["impulse_y"]
        rate = _rate_fit(d["t"], np.arctan2(py, px), ref)
        gamma, r0 = float(d["circulation"][0]), cfg["r0"]
        exc = float(np.max(np.hypot(px - px[0], py - py[0]))) / (abs(gamma) * r0)
        exc_ref = float(np.max(2.0 * np.abs(np.sin(0.5 * ref * d["t"]))))
        src = "image vortex of (2-35): Ω = Γ/(2π(R²−r0²))"
        return [
            Figure("orbit_rate", rate, ref, 0.01, True, src, "Γ/R²"),
            Figure("impulse_excursion", exc, exc_ref, 1e-3, source=src + ", not an invariant"),
            *_invariant_figures(d, ("angular_impulse", "hamiltonian"), self.invariant_tolerance),
        ]


# ---- Lamb–Oseen by random walk ------------------------------------------------------------
@cases.register()
class LambOseenRandom(Case):
    r"""Chorin's random vortex method from a point vortex: the Lamb–Oseen vortex (2-36).

    :math:`N` particles of circulation :math:`\Gamma/N` (:math:`\Gamma = 1`)
    start at the origin and move by (2-32) plus independent Brownian motions
    of variance :math:`2\nu t` per component. The exact solution is

    .. math::
        \omega(r, t) = \frac{\Gamma}{4\pi\nu t}e^{-r^2/(4\nu t)},\qquad
        \frac{\Gamma(r)}{\Gamma} = 1 - e^{-r^2/(4\nu t)},

    whose velocity is azimuthal, so the walkers' radii follow the law of the
    walk alone. From the last snapshot, the circulation fractions
    :math:`m_k` in ``bins`` annuli of equal exact share :math:`p = 1/B`
    (edges :math:`r_k = \sqrt{-4\nu t\ln(1 - k/B)}`) give the standardized
    errors :math:`z_k = (m_k - p)/\sigma`,
    :math:`\sigma = \sqrt{p(1-p)\sum_i\Gamma_i^2}/\Gamma`, the
    :math:`N^{-1/2}` band. Figures: :math:`\max_k|z_k| \le 4`; the mean
    vorticity :math:`\Gamma m_0/(\pi r_1^2)` of the central disk against
    its exact value within 4 standard errors; and the growth of the
    angular impulse against :math:`4\nu t\Gamma` within 4 standard errors
    :math:`4\nu t\sqrt{\sum_i\Gamma_i^2}`.
    """

    name = "lamb-oseen-random"
    description = "Random vortex method from a point vortex vs the Lamb–Oseen profile."
    runtime = "~15 s (30 s on a loaded machine)"
    time_unit = "L²/Γ"
    methods = ("meanfield",)
    schemes = {"meanfield": ("random-vortex",)}
    params = (
        Param("n", 1000, "number of particles", int, low=10, high=200_000),
        Param("nu", 0.01, "kinematic viscosity ν [Γ], 1/Re", float, 0.0, 10.0, True),
        Param("eps", 0.02, "blob core radius ε [L]", float, 0.0, low_open=True),
        _core_param(),
        Param("bins", 10, "equal-probability annuli of the profile check", int, low=2, high=100),
    )
    # the convection step only reorders the walkers azimuthally: CFL 1 is accurate enough
    defaults = {"tf": 1.0, "cfl": 1.0}
    smoke_args = ("--n", "50")

    #: half-width of the acceptance band, in standard errors
    z_tolerance = 4.0

    def build(self, cfg):
        from ..meanfield.random_vortex import RandomVortex

        model = RandomVortex(
            cfg["integrator"], core=cfg["core"], eps=cfg["eps"], nu=cfg["nu"], seed=cfg["seed"]
        )
        n = cfg["n"]
        model.set_particles(np.zeros((n, 2)), 1.0 / n)
        return model

    def _profile(self, run):
        """``(t, r, gamma, I0)`` of the last snapshot and the initial angular impulse."""
        (_, p0), (t, p1) = _first_last(run)
        i0 = float(np.sum(p0["gamma"] * np.sum(p0["x"] ** 2, axis=1)))
        return t, np.hypot(p1["x"][:, 0], p1["x"][:, 1]), p1["gamma"], i0

    def summary(self, run):
        cfg = run.config
        nu, nbins, zt = cfg["nu"], cfg["bins"], self.z_tolerance
        t, r, g, i0 = self._profile(run)
        gam = float(np.sum(g))
        g2 = float(np.sum(g * g))
        src = "Lamb–Oseen ω = Γ exp(−r²/4νt)/(4πνt)"
        if t <= 0.0:
            why = "the run has no snapshot after t = 0 (the profile is a point at t = 0)"
            return [
                Figure.unchecked(name, math.nan, why, src)
                for name in (
                    "vorticity_profile_max_z",
                    "central_vorticity",
                    "angular_impulse_growth",
                )
            ]
        d2 = 4.0 * nu * t
        p = 1.0 / nbins
        edges = np.sqrt(-d2 * np.log1p(-np.arange(nbins) / nbins))
        k = np.searchsorted(edges, r, side="right") - 1
        m = np.bincount(k, weights=g, minlength=nbins) / gam
        sigma = math.sqrt(p * (1.0 - p) * g2) / abs(gam)
        zmax = float(np.max(np.abs(m - p)) / sigma)
        area1 = math.pi * edges[1] ** 2
        omega_c = gam * m[0] / area1
        omega_ref = gam * p / area1
        ai = float(np.sum(g * r * r)) - i0
        return [
            Figure("vorticity_profile_max_z", zmax, 0.0, zt, source=src + f", {nbins} annuli"),
            Figure(
                "central_vorticity",
                omega_c,
                omega_ref,
                zt * abs(gam) * sigma / area1,
                source=src + ": mean over r < r_1",
                unit="Γ/L²",
            ),
            Figure(
                "angular_impulse_growth",
                ai,
                d2 * gam,
                zt * d2 * math.sqrt(g2),
                source="E Σ Γ_i |x_i|² grows by 4νtΓ",
                unit="ΓL²",
            ),
        ]

    def plot(self, run):
        plt = pyplot()

        t, r, g, _ = self._profile(run)
        if t <= 0.0:
            return []
        nu = run.config["nu"]
        d2 = 4.0 * nu * t
        edges = np.linspace(0.0, 3.0 * math.sqrt(d2), 16)
        w = np.histogram(r, bins=edges, weights=g)[0] / (np.pi * np.diff(edges**2))
        rc = np.linspace(0.0, edges[-1], 200)
        fig, ax = plt.subplots(figsize=(5, 3.5))
        ax.step(edges[:-1], w, where="post", label=f"random vortex, N={len(r)}")
        ax.plot(rc, np.sum(g) * np.exp(-(rc**2) / d2) / (np.pi * d2), "k--", label="Lamb–Oseen")
        ax.set_xlabel("r")
        ax.set_ylabel("ω")
        ax.set_title(f"t = {t:.3g}, ν = {nu:g}", fontsize=9)
        ax.legend(fontsize=8)
        path = run.plots / "vorticity_profile.png"
        finish(fig, path)
        return [path]
