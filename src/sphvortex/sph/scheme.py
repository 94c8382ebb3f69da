r"""The weakly compressible SPH model of Section 3.1 and its registered variants.

``plain``
    (3-6) exactly: continuity (3-3), the symmetric pressure term (3-5), the
    Monaghan–Gingold viscous term with the :math:`2(n+2)` factor, positions
    moving with the particles, equation of state (3-1).
``delta``
    (3-6) plus the δ-SPH density diffusion (Antuono et al. 2010; Marrone et
    al. 2011) with the renormalized density gradient, :math:`\delta = 0.1`.
``delta-plus``
    ``delta`` plus the particle shifting of the δ+-SPH (Sun et al. 2017),
    which keeps the particles evenly spread in flows that stretch them
    (Taylor–Green), where the paper's scheme disorders.

Every variant takes the initial particles and a :class:`Domain`, and
rejects unknown parameters (:class:`~sphvortex.errors.ConfigError` naming
the parameter and its allowed range)::

    fluid = Particles(lattice.x, lattice.volume, u=u0, p=p_init)
    model = schemes["delta-plus"](fluid, Domain([0, 0], [1, 1], periodic=True),
                                  integrator="rk4", nu=0.01, u_ref=1.0)

Masses are fixed at :math:`m_i = V_i\rho_i(t_0)`, with :math:`\rho_i(t_0)`
from the inverse of (3-1) at the initial pressure ``fluid.p`` (the pressure
of (3-1), equal to :math:`p_0` at rest), so the total mass is conserved
exactly.

This module holds the registry, the parameters, the right-hand side of
(3-6) with its sources (fluid, buffers, ghosts) and the stepping; the model
draws on :mod:`~sphvortex.sph.domain` (:class:`Domain`, importable from
here), :mod:`~sphvortex.sph.pair_lists` (the neighbour lists kept from step
to step), :mod:`~sphvortex.sph.timestep` (:func:`stable_timestep`, also
importable from here), :mod:`~sphvortex.sph.observation` (diagnostics,
loads, output) and :class:`~sphvortex.sph.open_boundaries.OpenBoundaryTransfer`
(particles changing set at the open boundaries).
"""

from __future__ import annotations

import math

import numpy as np

from ..config import Param
from ..core.kernels import get_kernel, kernels
from ..core.model import Model
from ..core.parallel import SERIAL, RankRows
from ..errors import ConfigError, SimulationError
from ..registry import Registry
from . import equations as eq
from .decomposition import SlabDecomposition, serial_order
from .domain import Domain
from .eos import QuadraticEOS, sound_speed
from .ghosts import COND_MAX, GhostLayer, Wall
from .observation import Observation
from .open_boundaries import InflowBuffer, OpenBoundary, OpenBoundaryTransfer, OutflowBuffer
from .pair_lists import VerletList, WallPairList
from .particles import IdAllocator, Particles
from .timestep import stable_timestep

__all__ = ["WCSPH", "Delta", "DeltaPlus", "Domain", "Plain", "schemes", "stable_timestep"]

schemes = Registry("SPH scheme")

_NO_FACS = np.empty(0)


class WCSPH(Observation, OpenBoundaryTransfer, Model):
    r"""Weakly compressible SPH, (3-6) with equation of state (3-1).

    Parameters
    ----------
    fluid : Particles
        Initial fluid particles: positions, volumes :math:`V_i`, velocities
        and the pressure ``p`` of (3-1) (:math:`p_0` at rest).
    domain : Domain
        Periodic axes wrap; open axes are unbounded (solid walls bound the
        fluid there).
    integrator : str
        ``"rk4"`` (default) or ``"verlet"`` (symplectic kick–drift–kick).
    walls : sequence of :class:`~sphvortex.sph.ghosts.Wall`, optional
        Solid walls and bodies by fixed ghost particles (Section 3.1.1,
        :mod:`sphvortex.sph.ghosts`), a layer one kernel support thick on
        the fluid's lattice (square, spacing :attr:`dx`, aligned with the
        fluid's lowest corner, unless ``ghost_lattice`` says otherwise). The
        ghosts are sources of every sum of the scheme, refreshed at each
        right-hand-side evaluation; the loads
        (3-9) on each wall go to :meth:`diagnostics`.
    ghost_lattice : (str, pair, pair), optional
        ``(kind, (a_x, a_y), origin)`` of the ghosts' lattice
        (:class:`~sphvortex.sph.ghosts.GhostLayer`), for a fluid on a
        ``hex`` lattice (:func:`~sphvortex.sph.lattice.box_lattice` from
        ``origin``); default square, spacing :attr:`dx`.
    open_boundaries : sequence of :class:`~sphvortex.sph.open_boundaries.OpenBoundary`, optional
        Inflow and outflow buffers (Federico et al. 2012,
        :mod:`sphvortex.sph.open_boundaries`): sources of every sum like the
        ghosts, moving kinematically inside a step; particles change set
        between steps, so the fluid's count changes. Their arrays are
        snapshot groups of their own and part of the checkpoint.
    body_force : callable, optional
        ``f(t)`` returning a time-dependent body force per unit mass (one
        value per axis), added to ``gravity``. A flow computed in the frame
        of a body accelerated at :math:`-a(t)` (a cylinder started from rest
        in fluid at rest, seen from the cylinder) takes :math:`f = a(t)`,
        the fictitious force of that frame: the far field then accelerates
        with the inflow without a pressure gradient along the domain.
    **params
        See :attr:`parameters`; anything else raises :class:`ConfigError`.

    Notes
    -----
    State arrays: ``x``, ``u``, ``rho`` (evolved), ``m``, ``id``, and
    ``okey``, the order key: the arrays are always sorted by ``(okey, id)``
    (``okey`` is the particle's cell at the last :meth:`reorder`, its initial
    position before the first, and :data:`~sphvortex.sph.decomposition.NEW_KEY`
    for particles created since), which is what lets a distributed run keep
    the serial summation order (:mod:`sphvortex.sph.decomposition`).

    Under ``mpiexec -n P`` (:attr:`comm` with ``P > 1``) the particles are
    decomposed into slabs; :attr:`state` then holds this rank's particles
    and its halo, and every result is bitwise the one-rank result, with
    walls, moving bodies and open boundaries alike.
    """

    name = "wcsph"
    terms: tuple[str, ...] = (
        "continuity (3-3)",
        "pressure gradient (3-5)",
        "viscosity, Monaghan–Gingold pi_ij (3-6)",
        "body force",
    )
    evolved = ("x", "u", "rho")
    drift = {"x": "u"}
    _params: tuple[Param, ...] = (
        Param("kernel", "gaussian", "smoothing kernel", str, choices=tuple(kernels)),
        Param(
            "h_over_dx",
            None,
            "smoothing length / spacing (default: kernel's)",
            float,
            0.0,
            10.0,
            low_open=True,
        ),
        Param("rho0", 1.0, "density at rest", float, 0.0, low_open=True),
        Param("c0", None, "sound speed (default u_ref / mach)", float, 0.0, low_open=True),
        Param("u_ref", None, "reference flow speed for c0", float, 0.0, low_open=True),
        Param("mach", 0.1, "Mach number for c0 = u_ref / mach", float, 0.0, 1.0, low_open=True),
        Param("p0", 0.0, "pressure at rest (background pressure) of (3-1)", float),
        Param("nu", 0.0, "kinematic viscosity", float, 0.0),
        Param("gravity", None, "body force per unit mass, one value per axis", list),
        Param(
            "reorder_every",
            50,
            "sort the particles by cell every N steps (0: never)",
            int,
            0,
        ),
        Param(
            "skin",
            0.25,
            "Verlet skin of the neighbour list, fraction of the support",
            float,
            0.0,
            2.0,
        ),
        Param(
            "rho_tol",
            0.2,
            "largest |rho/rho0 - 1| before the run stops",
            float,
            0.0,
            1.0,
            low_open=True,
        ),
        Param("dt_visc", 0.125, "viscous time step coefficient", float, 0.0, low_open=True),
        Param("dt_force", 0.25, "force time step coefficient", float, 0.0, low_open=True),
        Param(
            "pair_cache_max",
            200_000,
            "keep the kernel factor of every candidate pair for the second pass up to this "
            "many fluid particles (8 B per pair, ~750 B per particle; results are identical)",
            int,
            0,
        ),
    )
    parameters = {p.name: p.default for p in _params}

    def __init__(
        self,
        fluid: Particles,
        domain: Domain,
        integrator: str = "rk4",
        walls=(),
        ghost_lattice=None,
        open_boundaries=(),
        body_force=None,
        **params,
    ):
        super().__init__(integrator, **params)
        specs = {p.name: p for p in self._params}
        self.params = {k: specs[k].coerce(v) for k, v in self.params.items()}
        P = self.params
        if not isinstance(fluid, Particles):
            raise ConfigError("fluid", f"expected Particles, got {type(fluid).__name__}")
        if not isinstance(domain, Domain):
            raise ConfigError("domain", f"expected a Domain, got {type(domain).__name__}")
        if fluid.dim != domain.dim:
            raise ConfigError("domain", f"dimension {domain.dim} != particles' {fluid.dim}")
        if len(fluid) == 0:
            raise ConfigError("fluid", "no fluid particles")
        self.domain = domain
        self.dim = dim = fluid.dim
        self.kernel = get_kernel(P["kernel"], dim)
        self._kcode = eq.kernel_code(self.kernel)
        self._loops = eq.loops(dim)
        #: Particle spacing :math:`\Delta x = V_0^{1/n}`, from the median volume.
        self.dx = float(np.median(fluid.V)) ** (1.0 / dim)
        hdx = P["h_over_dx"] if P["h_over_dx"] is not None else self.kernel.h_over_dx
        self.h = hdx * self.dx
        self.rc = self.kernel.radius(self.h)
        for a in range(dim):
            if domain.periodic[a] and 2.0 * self.rc * (1.0 + P["skin"]) > domain.period[a]:
                raise ConfigError(
                    "domain",
                    f"periodic length {domain.period[a]:g} is shorter than two kernel "
                    f"supports (with skin) {2 * self.rc * (1 + P['skin']):g}: use more particles",
                )
        if P["c0"] is None:
            if P["u_ref"] is None:
                raise ConfigError("c0", "give c0, or u_ref (then c0 = u_ref / mach)")
            c0 = sound_speed(P["u_ref"], P["mach"])
        else:
            c0 = P["c0"]
        self.eos = QuadraticEOS(P["rho0"], c0, P["p0"])
        g = np.zeros(dim)
        if P["gravity"] is not None:
            if len(P["gravity"]) != dim:
                raise ConfigError("gravity", f"need {dim} components, got {len(P['gravity'])}")
            g[:] = P["gravity"]
        self.gravity = g
        if body_force is not None and not callable(body_force):
            raise ConfigError("body_force", f"expected a callable f(t), got {body_force!r}")
        self._body_force = body_force
        # (nu/rho0) * 2(n+2) of (3-6)
        self._visc = 2.0 * (dim + 2) * P["nu"] / P["rho0"]
        self._delta = 0.0
        rho = fluid.rho if fluid.rho is not None else self.eos.density(fluid.p)
        m = fluid.m if fluid.m is not None else fluid.V * rho
        self.ids = IdAllocator(int(fluid.id.max()) + 1)
        self.state = {
            "x": domain.wrap(fluid.x),
            "u": np.array(fluid.u),
            "rho": np.array(rho),
            "m": np.array(m),
            "id": np.array(fluid.id),
            "okey": np.arange(len(fluid), dtype=np.int64),
        }
        self._comm = SERIAL
        self._decomp: SlabDecomposition | None = None
        self._nl = VerletList(self.rc, P["skin"] * self.rc, domain)
        walls = list(walls or ())
        self.ghosts: GhostLayer | None = None
        self._t = 0.0
        if walls:
            if dim != 2:
                raise ConfigError("walls", f"walls are two-dimensional, the fluid has dim {dim}")
            for w in walls:
                if not isinstance(w, Wall):
                    raise ConfigError("walls", f"expected Wall objects, got {type(w).__name__}")
            if ghost_lattice is None:
                # ghosts on the fluid's own lattice: a square fill from a box corner
                origin = self.state["x"].min(axis=0) - 0.5 * self.dx
                ghost_lattice = ("square", self.dx, origin)
            try:
                kind, cell, origin = ghost_lattice
            except (TypeError, ValueError):
                raise ConfigError(
                    "ghost_lattice", f"expected (kind, spacing, origin), got {ghost_lattice!r}"
                ) from None
            self.ghosts = GhostLayer(walls, cell, self.rc, domain, origin=origin, kind=kind)
            self._wl = WallPairList(self.rc, P["skin"] * self.rc, domain)
            n_in, _ = self.ghosts.penetration(self.state["x"], 0.0)
            if n_in:
                raise ConfigError("walls", f"{n_in} fluid particles start inside a solid wall")
        self._open: list[OpenBoundary] = list(open_boundaries or ())
        for b in self._open:
            if not isinstance(b, (InflowBuffer, OutflowBuffer)):
                raise ConfigError(
                    "open_boundaries",
                    f"expected InflowBuffer or OutflowBuffer objects, got {type(b).__name__}",
                )
        names = [b.name for b in self._open]
        if len(set(names)) != len(names) or {"fluid", "ghosts"} & set(names):
            raise ConfigError(
                "open_boundaries", f"names must be distinct and not fluid/ghosts, got {names}"
            )
        for b in self._open:
            b.bind(self)
        if self._open and self.ghosts is None:
            self._wl = WallPairList(self.rc, P["skin"] * self.rc, domain)
        self._n_total0 = self._n_total()
        self._cache = None
        self._grad = np.zeros((len(fluid), dim))
        self._ok = np.ones(len(fluid), dtype=np.bool_)
        self._facs = np.empty(0)
        # W(dx) for the shifting's anti-clustering term; evaluated by the pair
        # loops' own code (Kernel.w goes through a numba call that takes the
        # shape function as an argument, see core.kernels.SHAPES)
        self._w_dx = float(eq.kernel_value(self._kcode, self.kernel.sigma, self.h, dim, self.dx))

    # ---- ranks ---------------------------------------------------------
    @property
    def distributed(self) -> bool:
        """Whether this set-up runs on several ranks (every SPH set-up does)."""
        return True

    @property
    def comm(self):
        """The ranks sharing the particles; setting several ranks decomposes the state."""
        return self._comm

    @comm.setter
    def comm(self, comm) -> None:
        self._comm = comm
        self._decomp = None
        if comm.size > 1 and self.distributed:
            if not self.params["skin"] > 0.0:
                raise ConfigError(
                    "skin", "got 0; allowed on several ranks: > 0 (the halos' margin, e.g. 0.25)"
                )
            skin = self.params["skin"] * self.rc
            # a ghost's values come from the fluid around its node, up to 2 r_c past
            # the ghost, which is up to r_c from a fluid particle: 4 r_c in all
            reach = (4.0 if self.ghosts is not None else 1.0) * self.rc
            self._decomp = SlabDecomposition(comm, self.domain, reach + 2.0 * skin, skin)
            self._distribute(self.state)

    def _distribute(self, whole: dict) -> None:
        """Keep this rank's slab and halo of ``whole`` (the same state on every rank)."""
        self.state = self._decomp.split(whole)
        self._after_new_rows()

    def _after_new_rows(self, patch_pairs: bool = False) -> None:
        # the pair lists and per-particle buffers key on shapes: start afresh
        # (the wall pair list may instead patch itself, matching rows by id)
        n = self.state["x"].shape[0]
        self._cache = None
        wl = getattr(self, "_wl", None)
        for lst in (self._nl, wl):
            if lst is not None:
                lst.keep = None if self._decomp is None else self._decomp.owned
                if not (patch_pairs and lst is wl):
                    lst.invalidate()
        self._grad = np.zeros((n, self.dim))
        self._ok = np.ones(n, dtype=np.bool_)

    def _max_over_particles(self, values: np.ndarray) -> float:
        if self._decomp is None:
            return float(values.max())
        return self._decomp.owned_max(values)

    @property
    def decomposition(self) -> dict | None:
        """Slabs of a run on several ranks (:meth:`SlabDecomposition.info`), else ``None``."""
        return None if self._decomp is None else self._decomp.info()

    @property
    def n_particles(self) -> int:
        if self._decomp is not None:
            return self._decomp.n_global
        return int(self.state["x"].shape[0])

    def _pair_factors(self, nnz: int, n: int) -> np.ndarray:
        """Buffer for the gradient pass's per-pair kernel factors, or empty (recompute them).

        Caching saves the second pass its kernel evaluations but costs about
        as much memory as the neighbour list itself, so above
        ``pair_cache_max`` particles the momentum pass recomputes them (same
        expression, same bits).
        """
        if n > self.params["pair_cache_max"]:
            self._facs = np.empty(0)
            return _NO_FACS
        if self._facs.shape[0] < nnz:
            self._facs = np.empty(nnz + nnz // 8)
        return self._facs[:nnz]

    # ---- physics -------------------------------------------------------
    def gravity_at(self, t) -> np.ndarray:
        """Body force per unit mass at ``t``: ``gravity`` plus ``body_force(t)``."""
        if self._body_force is None:
            return self.gravity
        f = np.asarray(self._body_force(t), dtype=np.float64)
        if f.shape != (self.dim,) or not np.all(np.isfinite(f)):
            raise ConfigError("body_force", f"f({t:g}) = {f!r}; need {self.dim} finite values")
        return self.gravity + f

    def _pressure_terms(self, rho):
        p = self.eos.pressure(rho)
        return p, p / (rho * rho)

    def _shift_target(self, n: int, dim: int) -> np.ndarray:
        """Where the gradient pass accumulates the shifting sum (empty: not wanted)."""
        return np.empty((0, dim))

    def _pair_keys(self, n, n_real, n_sources):
        """Identities of the wall pair list's targets and sources (:meth:`WallPairList.get`)."""
        ids = self.state["id"]
        if ids.shape[0] != n:
            return None, None
        keep = self._wl.keep
        skey = np.empty(n_sources, dtype=np.int64)
        skey[:n] = ids
        skey[n:n_real] = -1  # buffer particles: new at every change of sets
        skey[n_real:] = -2 - np.arange(n_sources - n_real)  # ghost nodes, fixed in number
        return (ids if keep is None else ids[keep]), skey

    def _wall_sources(self, t, x, u, rho, m):
        """Fluid, buffer and ghost source arrays at ``t`` and the fluid-target list against them.

        Sources are ordered fluid, open-boundary buffers, ghosts; the ghosts
        interpolate from fluid and buffers alike (a wall node next to an
        opening sees the buffer), and ``n_real`` counts the non-ghosts.
        """
        xr, ur, rhor, mr, prr = x, u, rho, m, self._pressure_terms(rho)[1]
        if self._open:
            b = [o.sources(t, self._t) for o in self._open]
            xr = np.concatenate([x, *(s["x"] for s in b)])
            ur = np.concatenate([u, *(np.broadcast_to(s["u"], s["x"].shape) for s in b)])
            rhor = np.concatenate([rho, *(s["rho"] for s in b)])
            mr = np.concatenate([m, *(s["m"] for s in b)])
            prr = self._pressure_terms(rhor)[1]
        n_real = xr.shape[0]
        if self.ghosts is not None:
            g = self.ghosts.refresh(
                t, xr, ur, rhor, mr, self.eos, self.gravity_at(t), self._kcode, self.kernel.sigma,
                self.h, self.rc, self.params["skin"] * self.rc,
            )  # fmt: skip
        else:
            z = np.zeros(0)
            zv = np.zeros((0, self.dim))
            g = {"x": zv, "u": zv, "u_visc": zv, "rho": z, "p": z, "m": z, "grad_rho": zv}
        xs = np.concatenate([xr, g["x"]])
        offsets, indices = self._wl.get(x, xs, *self._pair_keys(x.shape[0], n_real, xs.shape[0]))
        return {
            "ghost": g,
            "x": xs,
            "u": np.concatenate([ur, g["u"]]),
            "u_visc": np.concatenate([ur, g["u_visc"]]),
            "rho": np.concatenate([rhor, g["rho"]]),
            "m": np.concatenate([mr, g["m"]]),
            "pr": np.concatenate([prr, g["p"] / g["rho"] ** 2]),
            # buffers are uniform across the section: no density gradient of their own
            "grad_extra": np.concatenate(
                [np.zeros((n_real - x.shape[0], self.dim)), g["grad_rho"]]
            ),
            "n_real": n_real,
            "offsets": offsets,
            "indices": indices,
        }

    def rhs(self, t, state):
        x, u, rho, m = state["x"], state["u"], state["rho"], state["m"]
        c = self._cache
        # RK4's and Verlet's first stage is the state stable_dt just saw.
        if c is not None and c[0] is x and c[1] is u and c[2] is rho and c[3] == t:
            return c[4]
        if self.ghosts is not None or self._open:
            return self._rhs_walls(t, state)
        if self._decomp is not None:
            # stage states hold the integrator's values in the halo rows: take the owners'
            self._decomp.sync((x, u, rho))
        offsets, indices = self._nl.get(x)
        _, pr = self._pressure_terms(rho)
        n, dim = x.shape
        kc, sigma, h, rc2 = self._kcode, self.kernel.sigma, self.h, self.rc**2
        per = self.domain.period
        facs = _NO_FACS
        if self._delta != 0.0:
            if self._grad.shape != x.shape:
                self._grad = np.zeros_like(x)
                self._ok = np.ones(n, dtype=np.bool_)
            facs = self._pair_factors(indices.shape[0], n)
            # the step's own state: per-step sums ride along in the same pass
            shift = self._shift_target(n, dim) if state is self.state else np.empty((0, dim))
            self._loops[0](
                kc, sigma, h, rc2, x, rho, x, rho, m / rho, offsets, indices, per,
                self.params.get("renorm_min", 0.0), self._grad, self._ok, facs,
                self._w_dx, self.params.get("shift_r", 0.0), self.params.get("shift_n", 1), shift,
            )  # fmt: skip
            if self._decomp is not None:
                # the momentum pass reads the sources' gradients too
                self._decomp.sync((self._grad,))
        drho = np.empty(n)
        du = np.empty_like(x)
        ddelta = np.empty(n) if self._delta != 0.0 else _NO_FACS
        self._loops[1](
            kc, sigma, h, rc2, x, u, rho, pr, self._grad, x, u, u, rho, m, pr, self._grad,
            offsets, indices, facs, per, self._visc, self._delta, self.gravity_at(t), drho, du,
            ddelta,
        )  # fmt: skip
        out = {"x": u, "u": du, "rho": drho}
        self._cache = (x, u, rho, t, out, ddelta, None)
        return out

    def _rhs_walls(self, t, state):
        """:meth:`rhs` with the ghosts of the walls among the sources."""
        x, u, rho, m = state["x"], state["u"], state["rho"], state["m"]
        if self._decomp is not None:
            self._decomp.sync((x, u, rho))
        src = self._wall_sources(t, x, u, rho, m)
        offsets, indices = src["offsets"], src["indices"]
        n, dim = x.shape
        pr = src["pr"][:n]
        kc, sigma, h, rc2 = self._kcode, self.kernel.sigma, self.h, self.rc**2
        per = self.domain.period
        facs = _NO_FACS
        if self._grad.shape != x.shape:
            self._grad = np.zeros_like(x)
            self._ok = np.ones(n, dtype=np.bool_)
        if self._delta != 0.0:
            facs = self._pair_factors(indices.shape[0], n)
            shift = self._shift_target(n, dim) if state is self.state else np.empty((0, dim))
            self._loops[0](
                kc, sigma, h, rc2, x, rho, src["x"], src["rho"], src["m"] / src["rho"], offsets,
                indices, per, self.params.get("renorm_min", 0.0), self._grad, self._ok, facs,
                self._w_dx, self.params.get("shift_r", 0.0), self.params.get("shift_n", 1), shift,
            )  # fmt: skip
            if self._decomp is not None:
                self._decomp.sync((self._grad,))
        grads = np.concatenate([self._grad, src["grad_extra"]])
        drho = np.empty(n)
        du = np.empty_like(x)
        ddelta = np.empty(n) if self._delta != 0.0 else _NO_FACS
        self._loops[1](
            kc, sigma, h, rc2, x, u, rho, pr, self._grad, src["x"], src["u"], src["u_visc"],
            src["rho"], src["m"], src["pr"], grads, offsets, indices, facs, per, self._visc,
            self._delta, self.gravity_at(t), drho, du, ddelta,
        )  # fmt: skip
        out = {"x": u, "u": du, "rho": drho}
        src["facs"] = facs
        self._cache = (x, u, rho, t, out, ddelta, src)
        return out

    def _divergence(self, x, u, rho, m, t=0.0) -> np.ndarray:
        r"""Continuity rate (3-3) alone, :math:`-\sum_j (u_j - u_i)\cdot\nabla_i W_{ij} m_j`."""
        n, dim = x.shape
        if self._decomp is not None:
            self._decomp.sync((x, u, rho))
        if self.ghosts is not None or self._open:
            src = self._wall_sources(t, x, u, rho, m)
            xs, us, rhos, ms = src["x"], src["u"], src["rho"], src["m"]
            offsets, indices = src["offsets"], src["indices"]
        else:
            offsets, indices = self._nl.get(x)
            xs, us, rhos, ms = x, u, rho, m
        zero = np.zeros(xs.shape[0])
        drho = np.empty(n)
        du = np.empty_like(x)
        self._loops[1](
            self._kcode, self.kernel.sigma, self.h, self.rc**2, x, u, rho, zero, self._grad,
            xs, us, us, rhos, ms, zero, self._grad, offsets, indices, _NO_FACS,
            self.domain.period, 0.0, 0.0, np.zeros(dim), drho, du, _NO_FACS,
        )  # fmt: skip
        return drho

    def _symplectic_step(self, t, dt):
        r"""Kick–drift–kick with the density drifting like the positions.

        .. math::
            u^{n+1/2} = u^n + \tfrac{\Delta t}{2} a(x^n, u^n, \rho^n),\qquad
            x^{n+1} = x^n + \Delta t\, u^{n+1/2},

            \rho^{n+1} = \rho^n + \Delta t\Big[\tfrac12\big(C(x^n, u^{n+1/2})
                + C(x^{n+1}, u^{n+1/2})\big) + D(x^n, \rho^n)\Big],\qquad
            u^{n+1} = u^{n+1/2} + \tfrac{\Delta t}{2} a(x^{n+1}, u^{n+1/2}, \rho^{n+1}),

        with :math:`C` the continuity rate (3-3) and :math:`D` the δ-SPH term.
        The acoustic pair :math:`(\rho, u)` is then staggered as in leapfrog
        (stable up to :math:`\omega\Delta t = 2`); kicking :math:`\rho` and
        :math:`u` together, as the generic ``verlet`` integrator does for
        non-position variables, amplifies sound waves by
        :math:`|1 + i\omega\Delta t/2|^2` per step.
        """
        s = self.state
        x0, u0, rho0, m = s["x"], s["u"], s["rho"], s["m"]
        self.rhs(t, s)
        a0 = self._cache[4]["u"]
        d0 = self._cache[5]
        uh = u0 + 0.5 * dt * a0
        x1 = x0 + dt * uh
        c = self._divergence(x0, uh, rho0, m, t) + self._divergence(x1, uh, rho0, m, t + dt)
        rho1 = rho0 + dt * (0.5 * c + (d0 if d0.shape[0] else 0.0))
        half = {**s, "x": x1, "u": uh, "rho": rho1}
        a1 = self.rhs(t + dt, half)["u"]
        self.state = {**half, "u": uh + 0.5 * dt * a1}

    def stable_dt(self, t):
        a = self.rhs(t, self.state)["u"]
        amax = math.sqrt(self._max_over_particles(np.sum(a * a, axis=1)))
        P = self.params
        return stable_timestep(self.h, self.eos.c0, P["nu"], amax, P["dt_visc"], P["dt_force"])

    def reorder(self) -> None:
        """Sort the particles by neighbour-search cell (row-major, last axis fastest).

        Neighbours then sit close in memory, and each cell-list row comes out
        nearly sorted, so ordering it by ``j`` is cheap. Ids move with the
        particles.
        """
        x = self.state["x"]
        d = self.domain
        # cells of the kernel support (not of the skinned search radius), so that
        # the order, hence the rounding, does not depend on the skin
        width = self.rc
        key = np.zeros(x.shape[0], dtype=np.int64)
        dc = self._decomp
        for a in range(self.dim):
            if d.periodic[a]:
                lo, hi = d.lower[a], d.upper[a]
            elif dc is None:
                lo, hi = x[:, a].min(), x[:, a].max()
            else:
                lo = -dc.owned_max(-x[:, a])
                hi = dc.owned_max(x[:, a])
            n = max(1, int((hi - lo) / width))
            c = np.clip(((x[:, a] - lo) * (n / max(hi - lo, 1e-300))).astype(np.int64), 0, n - 1)
            key = key * n + c
        # ties by id, not by the previous order: a rank can sort its rows alike
        state = {**self.state, "okey": key}
        if dc is None:
            order = serial_order(key, state["id"])
            self.state = {k: v[order] for k, v in state.items()}
        else:
            self.state = dc.rebuild(state, rebalance=True)
            self._after_new_rows()
        self._cache = None

    def _advance(self, t, dt, step):
        if self.integrator.name == "verlet":
            self._symplectic_step(t, dt)
        else:
            super().step(t, dt, step)

    def step(self, t, dt, step):
        every = self.params["reorder_every"]
        if every and step % every == 0:
            self.reorder()
        x_start = self.state["x"]
        self._advance(t, dt, step)
        self.state["x"] = self.domain.wrap(self.state["x"])
        dc = self._decomp
        if dc is not None:
            s = self.state
            if dc.needs_rebuild(s["x"], x_start):
                self.state = dc.rebuild(s)
                self._after_new_rows()
            else:
                dc.sync((s["x"], s["u"], s["rho"]))
        if self._open:
            self._transfer(t, t + dt)
        self._t = t + dt
        self._cache = None

    def checkpoint_state(self):
        if self._decomp is not None:
            own = self._decomp.owned
            out = {k: RankRows(np.array(v[own], copy=True)) for k, v in self.state.items()}
        else:
            out = super().checkpoint_state()
        out["next_id"] = np.array([self.ids.next_id], dtype=np.int64)
        out["model_time"] = np.array([self._t])
        for b in self._open:
            out.update(b.checkpoint())
        if self._open:
            out["open_n_total0"] = np.array([self._n_total0], dtype=np.int64)
        return out

    def restore_state(self, data):
        data = dict(data)
        nxt = data.pop("next_id", None)
        mt = data.pop("model_time", None)
        if mt is not None:
            self._t = float(np.asarray(mt).ravel()[0])
        for b in self._open:
            b.restore(data)
        n0 = data.pop("open_n_total0", None)
        if n0 is not None:
            self._n_total0 = int(np.asarray(n0).ravel()[0])
        super().restore_state(data)
        if "okey" not in self.state:
            # a checkpoint of an older version: its array order is the order key
            self.state["okey"] = np.arange(self.state["x"].shape[0], dtype=np.int64)
        # the ranks' rows of a distributed run's checkpoint follow one another
        order = serial_order(self.state["okey"], self.state["id"])
        self.state = {k: v[order] for k, v in self.state.items()}
        if self._decomp is not None:
            self._distribute(self.state)
        if self._open:
            self._wl.nl = None
            if self.ghosts is not None:
                self.ghosts._nl = None
        if nxt is not None:
            self.ids = IdAllocator(int(np.asarray(nxt).ravel()[0]))
        self._cache = None

    def check_finite(self):
        if self._decomp is None:
            return self._check_state()
        # every rank must stop at the same step with the same message
        try:
            found = (self._check_state(self._decomp.owned), None)
        except SimulationError as exc:
            found = (None, str(exc))
        results = self.comm.allgather(found)
        # as on one rank, a non-finite array is reported before a physical check
        bad = next((b for b, _ in results if b is not None), None)
        if bad is not None:
            return bad
        for _, err in results:
            if err is not None:
                raise SimulationError(err)
        return None

    def _check_state(self, rows=None):
        """:meth:`check_finite` over the particles ``rows`` selects (all by default)."""
        if rows is not None:
            for k, v in self.state.items():
                if v.dtype.kind == "f" and not np.all(np.isfinite(v[rows])):
                    return k
            if not np.any(rows):
                return None
            rho = self.state["rho"][rows]
            ids = self.state["id"][rows]
            x = self.state["x"][rows]
        else:
            bad = super().check_finite()
            if bad is not None:
                return bad
            rho, ids, x = self.state["rho"], self.state["id"], self.state["x"]
        dev = np.abs(rho / self.eos.rho0 - 1.0)
        k = int(np.argmax(dev))
        if not dev[k] <= self.params["rho_tol"]:
            raise SimulationError(
                f"density left the weakly compressible range: rho/rho0 = "
                f"{rho[k] / self.eos.rho0:.4g} at particle id {int(ids[k])} "
                f"(allowed 1 ± {self.params['rho_tol']:g}, rho_tol); "
                f"raise c0 or reduce the time step"
            )
        if self.ghosts is not None:
            n_in, deepest = self.ghosts.penetration(x, self._t)
            if deepest > 0.5 * self.ghosts.thickness:
                raise SimulationError(
                    f"{n_in} fluid particles entered a solid wall, the deepest "
                    f"{deepest:.3g} inside (half the ghost layer is "
                    f"{0.5 * self.ghosts.thickness:.3g}): the wall leaks; "
                    "reduce the time step or raise c0"
                )
        return None


@schemes.register()
class Plain(WCSPH):
    """(3-6) exactly, with equation of state (3-1)."""

    name = "plain"


@schemes.register()
class Delta(WCSPH):
    r"""(3-6) plus the δ-SPH density diffusion.

    .. math::
        D_i = \delta\,\varepsilon\,c_0 \sum_j \psi_{ji}\cdot\nabla_i W_{ij} V_j,\quad
        \psi_{ji} = 2(\rho_j - \rho_i)\frac{x_{ji}}{|x_{ji}|^2}
            - \big(\langle\nabla\rho\rangle^L_i + \langle\nabla\rho\rangle^L_j\big)

    added to :math:`\dot\rho_i` (Antuono et al. 2010; Marrone et al. 2011),
    with the renormalized gradient of
    :func:`~sphvortex.sph.equations.density_gradient`. Where the
    renormalization matrix has an eigenvalue below ``renorm_min`` (it is the
    identity in the bulk) the plain gradient is used. ``delta = 0`` gives
    (3-6) exactly.
    """

    name = "delta"
    terms = (*WCSPH.terms, "density diffusion (delta-SPH)")
    _params = (
        *WCSPH._params,
        Param("delta", 0.1, "delta-SPH coefficient", float, 0.0, 1.0),
        Param("renorm_min", 0.2, "smallest eigenvalue of L^-1 still inverted", float, 0.0, 1.0),
    )
    parameters = {p.name: p.default for p in _params}

    def __init__(self, fluid, domain, integrator="rk4", **params):
        super().__init__(fluid, domain, integrator, **params)
        self._delta = self.params["delta"] * self.h * self.eos.c0

    def diagnostics(self, t):
        out = super().diagnostics(t)
        self.rhs(t, self.state)
        if self._decomp is None:
            out["n_unrenormalized"] = int(np.count_nonzero(~self._ok))
        else:
            out["n_unrenormalized"] = self._decomp.owned_count(~self._ok)
        return out


@schemes.register()
class DeltaPlus(Delta):
    r"""δ-SPH plus the particle shifting of the δ+-SPH (Sun et al. 2017).

    After every step the particles are moved by

    .. math::
        \delta r_i = -\mathrm{CFL}\,\mathrm{Ma}\,(2h)^2 \sum_j
        \Big[1 + R\Big(\frac{W_{ij}}{W(\Delta x)}\Big)^n\Big]\nabla_i W_{ij} V_j,

    with :math:`R = 0.2`, :math:`n = 4`. Sun et al. use a kernel of support
    :math:`2h`, :math:`\Delta t = \mathrm{CFL}\,h/c_0` and
    :math:`\mathrm{Ma} = U_{\max}/c_0`; written for a kernel of support
    radius :math:`r_c` this is
    :math:`\delta r_i = -2\,U_{\max}\,\Delta t\, r_c \sum_j[\dots]`, with
    :math:`U_{\max}` the largest particle speed. The sum is evaluated at the
    start of the step, in the same pass as the density gradient, and the
    shift applied at its end; field values are not corrected (as in Sun et
    al.). Each shift is capped at ``shift_max`` :math:`\cdot h`, a safeguard
    of this implementation: in Taylor–Green the default 0.05 binds only
    while the lattice reorganises (t = 0.1-0.4); a cap of 0.2, which never
    binds there, moves the decay error at nx = 100 from 0.39% to 0.43%.
    """

    name = "delta-plus"
    terms = (*Delta.terms, "particle shifting (delta+-SPH)")
    _params = (
        *Delta._params,
        Param("shift_r", 0.2, "R of the shifting's anti-clustering term", float, 0.0),
        Param("shift_n", 4, "exponent n of the anti-clustering term", int, 1, 16),
        Param(
            "shift_max", 0.05, "largest shift per step, in units of h", float, 0.0, low_open=True
        ),
        Param(
            "shift_correction",
            False,
            "carry u and rho along with the shift to first order, "
            "f += grad f . dr (MLS gradients, ghosts' no-slip velocity)",
            bool,
        ),
    )
    parameters = {p.name: p.default for p in _params}

    def __init__(self, fluid, domain, integrator="rk4", **params):
        super().__init__(fluid, domain, integrator, **params)
        self.last_shift = 0.0
        self._shift_sum = np.zeros((0, self.dim))
        self._shift_of = None

    def _shift_target(self, n, dim):
        self._shift_sum = np.empty((n, dim))
        self._shift_of = self.state["x"]
        return self._shift_sum

    def shift(self, state, dt) -> np.ndarray:
        r"""The shift :math:`\delta r_i` of every particle of ``state`` for a step ``dt``."""
        x, u, rho, m = state["x"], state["u"], state["rho"], state["m"]
        if self._shift_of is x and self._shift_sum.shape == x.shape:
            s = self._shift_sum
        else:
            if self.ghosts is not None or self._open:
                src = self._wall_sources(self._t, x, u, rho, m)
                xs, vs = src["x"], src["m"] / src["rho"]
                offsets, indices = src["offsets"], src["indices"]
            else:
                offsets, indices = self._nl.get(x)
                xs, vs = x, m / rho
            s = np.empty_like(x)
            eq.shift_sum(
                self._kcode, self.kernel.sigma, self.h, self.rc**2, self._w_dx,
                self.params["shift_r"], self.params["shift_n"], x, xs, vs, offsets,
                indices, self.domain.period, s,
            )  # fmt: skip
        umax = math.sqrt(self._max_over_particles(np.sum(u * u, axis=1)))
        dr = (-2.0 * umax * dt * self.rc) * s
        mag = np.sqrt(np.sum(dr * dr, axis=1))
        cap = self.params["shift_max"] * self.h
        over = mag > cap
        dr[over] *= (cap / mag[over])[:, None]
        return dr

    def _advance(self, t, dt, step):
        start = self.state
        self.rhs(t, start)  # the shifting sum comes with the first stage
        dr = self.shift(start, dt)
        self.last_shift = math.sqrt(self._max_over_particles(np.sum(dr * dr, axis=1)))
        super()._advance(t, dt, step)
        if self.params["shift_correction"]:
            self._carry_with_shift(t + dt, dr)
        self.state["x"] = self.state["x"] + dr

    def _carry_with_shift(self, t, dr) -> None:
        r"""Fields at the shifted positions to first order, :math:`f_i + \nabla f_i\cdot\delta r_i`.

        Without it a shift moves a particle's velocity and density to a
        place where the flow has others, a numerical transport of momentum
        across the streamlines of order :math:`|\delta r|\,|\nabla u|` per
        step, largest in a boundary layer. The gradients are the
        first-order MLS ones (:func:`~sphvortex.sph.equations.mls_interpolate_2d`)
        of the end-of-step state, over the fluid, the buffers and the ghosts
        (with their no-slip velocity, so the wall's shear is in the gradient);
        the correction of Xu et al. (2009), a first-order form of the
        consistent shifting of Sun et al. (2019).
        """
        s = self.state
        x, u, rho, m = s["x"], s["u"], s["rho"], s["m"]
        if self.dim != 2:
            raise ConfigError("shift_correction", "is two-dimensional only")
        if self._decomp is not None:
            self._decomp.sync((x, u, rho))
        if self.ghosts is not None or self._open:
            src = self._wall_sources(t, x, u, rho, m)
            xs, us, rhos, vs = src["x"], src["u_visc"], src["rho"], src["m"] / src["rho"]
            offsets, indices = src["offsets"], src["indices"]
        else:
            offsets, indices = self._nl.get(x)
            xs, us, rhos, vs = x, u, rho, m / rho
        fields = np.ascontiguousarray(np.column_stack([rhos, us[:, 0], us[:, 1]]))
        n = x.shape[0]
        val = np.empty((n, 3))
        grad = np.empty((n, 3, 2))
        info = np.empty((n, 2))
        eq.mls_interpolate_2d(
            self._kcode, self.kernel.sigma, self.h, self.rc**2, x, xs, vs, fields, offsets,
            indices, self.domain.period, COND_MAX, val, grad, info,
        )  # fmt: skip
        step = np.einsum("nfd,nd->nf", grad, dr)
        s["rho"] = rho + step[:, 0]
        s["u"] = u + step[:, 1:]
        self._cache = None

    def diagnostics(self, t):
        out = super().diagnostics(t)
        out["max_shift_over_h"] = self.last_shift / self.h
        return out
