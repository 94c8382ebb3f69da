r"""Particle packing around bodies (Colagrossi, Bouscasse, Antuono & Marrone 2012).

Section 3.1 starts every SPH run from particles that "all have
approximately the same volume :math:`V_0`", placed "using the algorithm
described in [Colagrossi et al. 2012]" (*Particle packing algorithm for SPH
schemes*, Comput. Phys. Commun. 183, 1641–1653). A lattice cut around a
curved body (:func:`~sphvortex.sph.lattice.fill`) does not: next to the
surface the staircase leaves gaps and crowds, and the kernel-summation
volume :math:`V_i = 1/\sum_j W_{ij}` of those particles is off by 10–30%.

The packing moves the particles by a fictitious, damped dynamics driven by
the SPH gradient of a uniform background pressure :math:`p_b`:

.. math::
    \dot u_i = -\frac{2 p_b}{\rho_0}\sum_j \nabla_i W_{ij}\, V_0 - \beta u_i,
    \qquad \dot x_i = u_i .

For a uniform pressure the exact gradient vanishes, so
:math:`\sum_j \nabla_i W_{ij} V_0` is the consistency error of the particle
set: it is :math:`V_0\nabla_i(\sum_j W_{ij})`, the gradient of the number
density, and the force pushes particles from crowded to sparse places until
every particle sees the same :math:`\sum_j W_{ij}`, i.e. the same volume.
The damping :math:`\beta` removes the kinetic energy so that the system
settles. Units: :math:`c_b = \sqrt{2p_b/\rho_0} = 1` and times in
:math:`\Delta x / c_b`.

Boundaries:

- **Bodies** act through a frozen layer of *body particles*, one kernel
  support thick, laid on the level sets :math:`d(x) = -(k + \tfrac12)\Delta x`
  of each body's signed distance (equispaced at :math:`\Delta x` along each,
  :func:`body_layer`); this is the solid that the fluid particles pack
  against, the same role as the solid's particles in Colagrossi et al. A
  particle that would still come closer than ``min_clearance`` to a surface
  is put back on that distance along the normal (a safeguard, inactive in a
  converged packing), so no particle ever ends inside a body.
- **The outer boundary is held**: particles within one kernel support of
  the region's contour keep their lattice positions; only the particles
  farther in move, and their kernel supports lie inside the region, so
  nothing outside it is needed.

The iteration stops when the residual
:math:`r = h V_0 \big\langle |\sum_j \nabla_i W_{ij}|^2 \big\rangle^{1/2}`
over the moving particles (dimensionless: the relative change of
:math:`\sum_j W_{ij} V_0` over one smoothing length) drops below ``tol``, or
after ``max_iter`` iterations (reported as not converged).

Every pair loop runs ``prange`` over the moving particles and sums each
row of a :class:`~sphvortex.core.neighbours.NeighbourList` in its fixed
order, so the result does not depend on the thread count.

Quality figure (:func:`~sphvortex.sph.volumes.volume_spread`, also
importable from here): the relative spread (standard deviation over mean,
and largest relative deviation from the mean) of
:math:`V_i = 1/\sum_j W_{ij}` over the fluid particles within ``band``
kernel supports of a body (and at least one support inside the region, so
that their supports are complete), the sums running over the fluid and the
body layer.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numba as nb
import numpy as np

from ..core.geometry import Body
from ..core.kernels import shape_by_code
from ..core.neighbours import NeighbourList
from ..errors import ConfigError, check_positive
from .body_layers import fitted_layer
from .lattice import Lattice
from .volumes import VolumeSpread, compiled_kernel, kernel_volumes, volume_spread

__all__ = [
    "Packer",
    "PackingReport",
    "VolumeSpread",
    "body_layer",
    "kernel_volumes",
    "pack",
    "pack_near",
    "volume_spread",
]


# ---------------------------------------------------------------------------
# numba pair loops (2D; prange over targets, fixed source order per row)
# ---------------------------------------------------------------------------
@nb.njit(cache=True, parallel=True)
def _gradient_sum(kcode, c, h, rc2, xt, xs, ws, offsets, indices, out):
    r"""``out[i]`` = :math:`\sum_j w_j \nabla_i W_{ij}` (``c`` = :math:`\sigma h^{-3}`).

    ``ws`` are the sources' volumes over :math:`V_0` (1 for the fluid).
    """
    inv_h = 1.0 / h
    for i in nb.prange(xt.shape[0]):
        gx = 0.0
        gy = 0.0
        xi = xt[i, 0]
        yi = xt[i, 1]
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            dx = xi - xs[j, 0]
            dy = yi - xs[j, 1]
            r2 = dx * dx + dy * dy
            # the self pair and coincident particles have no gradient
            if r2 >= rc2 or r2 == 0.0:
                continue
            if kcode == 0:
                # renormalized Gaussian: (dW/dr)/r = -2 sigma h^-4 exp(-r^2/h^2),
                # no square root (c / h = sigma h^-4)
                g = -2.0 * c * inv_h * math.exp(-r2 * inv_h * inv_h)
            else:
                r = math.sqrt(r2)
                _, df = shape_by_code(kcode, r * inv_h)
                g = c * df / r
            gx += g * dx * ws[j]
            gy += g * dy * ws[j]
        out[i, 0] = gx
        out[i, 1] = gy


@nb.njit(cache=True)
def _damped_step(x, u, g, scale, dt, beta):
    # Semi-implicit damping (u and the damping term at the new level): stable
    # for any beta * dt, so beta only sets how fast the energy goes.
    den = 1.0 / (1.0 + beta * dt)
    for i in range(x.shape[0]):
        for a in range(2):
            u[i, a] = (u[i, a] - dt * scale * g[i, a]) * den
            x[i, a] += dt * u[i, a]


# ---------------------------------------------------------------------------
# body layers (the quality figure, volume_spread, is in sph.volumes)
# ---------------------------------------------------------------------------
def body_layer(body: Body, dx: float, thickness: float) -> np.ndarray:
    r"""Frozen body particles: rings on the level sets :math:`d = -(k+\tfrac12)\Delta x`.

    The positions of :func:`~sphvortex.sph.body_layers.fitted_layer`, the
    rings that are also the body's ghosts, so the fluid packs against the
    solid the run will see (their volumes are in that function's result).

    Parameters
    ----------
    body : Body
    dx : float
        Spacing :math:`\Delta x > 0`.
    thickness : float
        Depth of the layer (one kernel support for the packing).

    Returns
    -------
    ndarray, shape (M, 2)
    """
    return fitted_layer(body, check_positive("dx", dx), check_positive("thickness", thickness)).x


# ---------------------------------------------------------------------------
# the packing
# ---------------------------------------------------------------------------
@dataclass
class PackingReport:
    """What :func:`pack` did.

    Attributes
    ----------
    iterations : int
        Packing iterations done.
    converged : bool
        Whether the residual reached ``tol`` within ``max_iter``.
    residual, residual0 : float
        Final and initial residual (see the module docstring).
    lattice, packed : VolumeSpread
        Quality figure of the initial and the final positions.
    n_fluid, n_moving, n_body : int
        Fluid particles, those that moved, and body-layer particles.
    max_displacement : float
        Largest distance a particle moved, in :math:`\\Delta x`.
    min_clearance : float
        Smallest signed distance of a fluid particle to a body, in
        :math:`\\Delta x` (``inf`` without bodies).
    n_clamped : int
        Particle moves cut short by the ``min_clearance`` safeguard.
    wall_s : float
        Wall time of the packing.
    """

    iterations: int
    converged: bool
    residual: float
    residual0: float
    lattice: VolumeSpread
    packed: VolumeSpread
    n_fluid: int
    n_moving: int
    n_body: int
    max_displacement: float
    min_clearance: float
    n_clamped: int
    wall_s: float

    def as_dict(self) -> dict:
        return asdict(self)


class Packer:
    r"""The packing iteration, one :meth:`step` at a time (see the module docstring).

    Parameters
    ----------
    x : array_like, shape (N, 2)
        Initial fluid particles (normally a lattice fill with the bodies cut
        out).
    region : Body
        Fluid region (inside = fluid); particles within one kernel support
        of its contour are held.
    bodies : sequence of Body
        Solids; each is represented by a frozen :func:`body_layer`.
    dx : float
        Spacing :math:`\Delta x`, :math:`V_0 = \Delta x^2`.
    kernel : str
        Registered kernel (default the paper's renormalized Gaussian).
    h_over_dx : float, optional
        :math:`\varepsilon/\Delta x` (default the kernel's, 1.33).
    cfl : float
        Time step :math:`\Delta t =` ``cfl`` :math:`\cdot h / c_b`.
    damping : float
        :math:`\beta` in units of :math:`c_b/\Delta x`.
    tol : float
        Residual at which the packing has converged.
    min_clearance : float
        Smallest allowed distance of a fluid particle to a body surface, in
        :math:`\Delta x` (a safeguard: default 0.25, while a packed first
        row sits at about 0.4).
    """

    def __init__(
        self,
        x,
        region: Body,
        bodies=(),
        dx: float | None = None,
        *,
        kernel: str = "gaussian",
        h_over_dx: float | None = None,
        cfl: float = 0.3,
        damping: float = 0.5,
        tol: float = 2e-4,
        min_clearance: float = 0.25,
    ):
        if not isinstance(region, Body):
            raise ConfigError("region", f"expected a geometry Body, got {type(region).__name__}")
        bodies = list(bodies or ())
        for b in bodies:
            if not isinstance(b, Body):
                raise ConfigError("bodies", f"expected geometry Bodies, got {type(b).__name__}")
        x = np.array(x, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] != 2 or x.shape[0] == 0:
            raise ConfigError("x", f"need (N, 2) positions with N >= 1, got shape {x.shape}")
        if not np.all(np.isfinite(x)):
            raise ConfigError("x", "non-finite positions")
        self.dx = dx = check_positive("dx", dx)
        self.kernel = compiled_kernel(kernel)
        hdx = self.kernel.h_over_dx if h_over_dx is None else check_positive("h_over_dx", h_over_dx)
        self.h = hdx * dx
        self.rc = self.kernel.radius(self.h)
        self.dt = check_positive("cfl", cfl) * self.h
        if cfl > 1.0:
            raise ConfigError("cfl", f"got {cfl}; allowed: 0 < cfl <= 1")
        self.beta = float(damping) / dx
        if not (math.isfinite(self.beta) and self.beta >= 0.0):
            raise ConfigError("damping", f"got {damping!r}; allowed: a finite number >= 0")
        self.tol = check_positive("tol", tol)
        mc = float(min_clearance)
        if not (0.0 <= mc < 1.0):
            raise ConfigError("min_clearance", f"got {min_clearance!r}; allowed: 0 <= x < 1")
        self.min_clearance = mc * dx
        self.region = region
        self.bodies = bodies
        self.V0 = dx * dx

        inside = region.signed_distance(x) < 0.0
        for b in bodies:
            inside &= b.signed_distance(x) > 0.0
        if not inside.all():
            raise ConfigError(
                "x", f"{np.count_nonzero(~inside)} particles are outside the region or in a body"
            )
        self.x0 = x.copy()
        self.x = x
        self.u = np.zeros_like(x)
        # Held: within one support of the outer contour; the moving particles'
        # supports then lie inside the region, where the sums are complete.
        held = region.signed_distance(x) > -self.rc
        self.moving = np.flatnonzero(~held)
        layers = [fitted_layer(b, dx, self.rc) for b in bodies]
        self.body = np.concatenate([la.x for la in layers]) if layers else np.empty((0, 2))
        #: Body particles' volumes over :math:`V_0` (the ghosts' volumes).
        self.body_weight = (
            np.concatenate([la.volume for la in layers]) / self.V0 if layers else np.empty(0)
        )
        self._weights = np.concatenate([np.ones(len(x)), self.body_weight])
        self.iterations = 0
        self.n_clamped = 0
        self._nl = None
        self._x_built = None
        #: Source positions of the last neighbour build (for restarts).
        self.built_sources = None
        self._skin = 0.3 * self.rc
        self._g = np.zeros((self.moving.size, 2))
        self.residual0 = self._residual()
        self.residual = self.residual0

    # ---- internals -----------------------------------------------------
    def _sources(self):
        return np.concatenate([self.x, self.body])

    def _neighbours(self):
        xm = self.x[self.moving]
        if self._nl is not None:
            d = xm - self._x_built
            if float(np.max(np.einsum("ij,ij->i", d, d), initial=0.0)) <= (0.5 * self._skin) ** 2:
                return self._nl
        self._build(xm, self._sources())
        return self._nl

    def _build(self, xm, src):
        if self._nl is None:
            self._nl = NeighbourList(xm, self.rc + self._skin, sources=src, geometry=False)
        else:
            self._nl.update(xm, sources=src)
        self._x_built = xm.copy()
        self.built_sources = src

    def _residual(self) -> float:
        if self.moving.size == 0:
            return 0.0
        nl = self._neighbours()
        xm = np.ascontiguousarray(self.x[self.moving])
        k = self.kernel
        _gradient_sum(
            k.code, k.sigma / self.h**3, self.h, self.rc**2, xm, self._sources(), self._weights,
            nl.offsets, nl.indices, self._g,
        )  # fmt: skip
        # moving particles can sit anywhere in the neighbour rows: sources
        # are [fluid, body layer], so the row order is fixed by the positions only
        return float(self.h * self.V0 * math.sqrt(np.mean(np.sum(self._g * self._g, axis=1))))

    def _clamp(self, xm, um):
        # Safeguard: no particle closer than min_clearance to a surface; the
        # normal velocity into the body is removed with the move.
        for b in self.bodies:
            d, _, n = b.query(xm)
            bad = d < self.min_clearance
            if bad.any():
                self.n_clamped += int(np.count_nonzero(bad))
                xm[bad] += (self.min_clearance - d[bad])[:, None] * n[bad]
                un = np.sum(um[bad] * n[bad], axis=1)
                um[bad] -= np.minimum(un, 0.0)[:, None] * n[bad]

    # ---- API -----------------------------------------------------------
    def restore(self, x, u, iterations, n_clamped, built_sources=None):
        """Continue from saved positions, velocities and counters.

        With the ``built_sources`` of the saved state the neighbour rows are
        rebuilt as they were, so the packing continues bit for bit.
        """
        x = np.array(x, dtype=np.float64)
        if x.shape != self.x.shape:
            raise ConfigError("restart", f"expected {self.x.shape} positions, got {x.shape}")
        self.x, self.u = x, np.array(u, dtype=np.float64)
        self.iterations, self.n_clamped = int(iterations), int(n_clamped)
        self._nl = None
        if built_sources is not None:
            src = np.ascontiguousarray(built_sources, dtype=np.float64)
            self._build(np.ascontiguousarray(src[: x.shape[0]][self.moving]), src)
        self.residual = self._residual()

    @property
    def converged(self) -> bool:
        return self.residual <= self.tol

    def step(self, dt: float | None = None) -> float:
        r"""One damped step of the fictitious dynamics; returns the new residual.

        Uses the gradient sum of the current positions (computed with the
        previous residual), so one step costs one pair loop.
        """
        dt = self.dt if dt is None else float(dt)
        xm = np.ascontiguousarray(self.x[self.moving])
        um = np.ascontiguousarray(self.u[self.moving])
        # c_b = sqrt(2 p_b / rho0) = 1: the force per unit mass is -V0 * grad-sum
        _damped_step(xm, um, self._g, self.V0, dt, self.beta)
        self._clamp(xm, um)
        self.x[self.moving] = xm
        self.u[self.moving] = um
        self.iterations += 1
        self.residual = self._residual()
        return self.residual

    def kinetic_energy(self) -> float:
        """Kinetic energy :math:`\\tfrac12\\sum_i |u_i|^2 V_0 / \\Delta x^2` of the moving ones."""
        um = self.u[self.moving]
        return float(0.5 * self.V0 * np.sum(um * um) / self.dx**2)

    def spread(self, x=None, band: float = 2.0) -> VolumeSpread:
        """Quality figure of positions ``x`` (default: the current ones)."""
        x = self.x if x is None else x
        return volume_spread(
            x, self.body, self.bodies, self.dx, self.kernel, self.h / self.dx, band, self.region,
            self.body_weight * self.V0,
        )  # fmt: skip

    def min_clearance_now(self) -> float:
        """Smallest signed distance of a fluid particle to a body, in :math:`\\Delta x`."""
        if not self.bodies:
            return math.inf
        return float(min(b.signed_distance(self.x).min() for b in self.bodies) / self.dx)


def pack(
    lattice_or_positions,
    region: Body,
    bodies=(),
    dx: float | None = None,
    *,
    max_iter: int = 5000,
    band: float = 2.0,
    **options,
) -> tuple[np.ndarray, PackingReport]:
    r"""Pack particles so that all have about the same volume :math:`V_0` near the bodies.

    Integrates the damped fictitious dynamics

    .. math::
        \dot u_i = -\frac{2 p_b}{\rho_0}\sum_j \nabla_i W_{ij}\, V_0 - \beta u_i,
        \qquad \dot x_i = u_i

    of Colagrossi, Bouscasse, Antuono & Marrone (2012), *Particle packing
    algorithm for SPH schemes*, Comput. Phys. Commun. 183, 1641–1653 (the
    initialisation of Section 3.1), until the residual
    :math:`h V_0\langle|\sum_j\nabla_i W_{ij}|^2\rangle^{1/2} \le` ``tol``.
    Bodies act through frozen body layers, the outer boundary is held (see
    the module docstring).

    Parameters
    ----------
    lattice_or_positions : Lattice or array_like, shape (N, 2)
        Starting positions, e.g. ``fill(region, dx, bodies)``.
    region : Body
        Fluid region (inside = fluid).
    bodies : sequence of Body
        Solids cut out of the region.
    dx : float, optional
        Spacing (default: the lattice's; required for bare positions).
    max_iter : int
        Iteration budget (>= 1).
    band : float
        Width of the band measured by the quality figure, in kernel supports.
    **options
        The iteration's keyword parameters, passed to :class:`Packer` and
        documented there: ``kernel``, ``h_over_dx`` (default the
        renormalized Gaussian with 1.33, as in the paper), ``cfl``,
        ``damping``, ``tol``, ``min_clearance``.

    Returns
    -------
    x : ndarray, shape (N, 2)
        Packed positions, in the input order.
    report : PackingReport
        Iterations, residuals, the quality figure of the lattice and of the
        packing, clearance and timings.

    Examples
    --------
    >>> from sphvortex.core.geometry import Circle, Rectangle
    >>> from sphvortex.sph.lattice import fill
    >>> box, cyl = Rectangle([-1.5, -1.5], [1.5, 1.5]), Circle([0, 0], 0.5)
    >>> x, rep = pack(fill(box, 0.05, [cyl]), box, [cyl])   # doctest: +SKIP
    >>> rep.packed.std < 0.01                                # doctest: +SKIP
    True
    """
    if isinstance(lattice_or_positions, Lattice):
        x0 = lattice_or_positions.x
        dx = lattice_or_positions.spacing if dx is None else dx
    else:
        x0 = lattice_or_positions
        if dx is None:
            raise ConfigError("dx", "give the spacing dx for bare positions; allowed: a number > 0")
    max_iter = int(max_iter)
    if max_iter < 1:
        raise ConfigError("max_iter", f"got {max_iter}; allowed: an integer >= 1")
    t0 = time.perf_counter()
    pk = Packer(x0, region, bodies, dx, **options)
    lattice_spread = pk.spread(pk.x0, band)
    while not pk.converged and pk.iterations < max_iter:
        pk.step()
    wall = time.perf_counter() - t0
    disp = np.sqrt(np.max(np.sum((pk.x - pk.x0) ** 2, axis=1), initial=0.0)) / pk.dx
    report = PackingReport(
        iterations=pk.iterations,
        converged=pk.converged,
        residual=pk.residual,
        residual0=pk.residual0,
        lattice=lattice_spread,
        packed=pk.spread(None, band),
        n_fluid=int(pk.x.shape[0]),
        n_moving=int(pk.moving.size),
        n_body=int(pk.body.shape[0]),
        max_displacement=float(disp),
        min_clearance=pk.min_clearance_now(),
        n_clamped=pk.n_clamped,
        wall_s=wall,
    )
    return pk.x.copy(), report


def pack_near(
    x, bodies, dx: float, width: float, region: Body | None = None, **options
) -> tuple[np.ndarray, PackingReport]:
    r"""Pack the particles of ``x`` within ``width`` of a body; the others stay.

    The zone is the union of the bodies dilated by ``width`` (shapely), a
    :class:`~sphvortex.core.geometry.Polygon` region of :func:`pack`: the
    particles within one kernel support inside its contour are held, so the
    packed particles meet the untouched ones (a lattice) without a seam.
    Cheaper than packing a whole channel, where the lattice far from the
    bodies is already uniform.

    Parameters
    ----------
    x : array_like, shape (N, 2)
        Fluid positions (e.g. a lattice fill with the bodies cut out).
    bodies : sequence of Body
        Solids; their zones must not overlap.
    dx : float
        Spacing.
    width : float
        Zone width around the bodies, more than two kernel supports.
    region : Body, optional
        The fluid region (a tank): the zones are clipped to it, and the
        particles within a kernel support of its contour are held.
    **options
        Passed to :func:`pack` (``tol``, ``max_iter``, ...).

    Returns
    -------
    x : ndarray, shape (N', 2)
        Positions: those outside the zones first, in their order, then each
        zone's, packed. N' differs from N by the few particles that make the
        zone's count match its area (:func:`_match_count`).
    report : PackingReport
        Of the last body's zone (one body: its report).
    """
    import shapely

    from ..core.geometry import Polygon as GPolygon

    x = np.array(x, dtype=np.float64)
    dx = check_positive("dx", dx)
    width = check_positive("width", width)
    bodies = list(bodies)
    if not bodies:
        raise ConfigError("bodies", "no bodies to pack around")
    k = compiled_kernel(options.get("kernel", "gaussian"))
    hdx = options.get("h_over_dx") or k.h_over_dx
    rc = k.radius(hdx * dx)
    if width <= 2.0 * rc:
        raise ConfigError("width", f"got {width:g}; allowed: > 2 kernel supports ({2 * rc:g})")
    polys = [
        shapely.Polygon(b.vertices if isinstance(b, GPolygon) else b.discretize(dx / 8).vertices)
        for b in bodies
    ]
    zones = shapely.unary_union([p.buffer(width, quad_segs=32) for p in polys])
    if region is not None:
        v = region.vertices if isinstance(region, GPolygon) else region.discretize(dx / 8).vertices
        zones = zones.intersection(shapely.Polygon(v))
    zones = list(getattr(zones, "geoms", [zones]))
    if len(zones) != len(bodies):
        raise ConfigError("width", f"got {width:g}: the packing zones around the bodies overlap")
    report = None
    solid = shapely.unary_union(polys)
    for z in zones:
        zone = GPolygon(np.asarray(z.exterior.coords)[:-1], name="packing zone")
        sel = zone.signed_distance(x) < 0.0
        # a point of a body's contour is in its own zone only
        own = [b for b in bodies if zone.contains(b.discretize(dx).vertices[:1])[0]]
        inner = zone.signed_distance(x[sel]) < -rc
        area = z.buffer(-rc, quad_segs=32).difference(solid).area
        xz = _match_count(x[sel], inner, round(area / (dx * dx)), own, dx)
        xz, report = pack(xz, zone, own, dx, **options)
        x = np.concatenate([x[~sel], xz])
    return x, report


def _match_count(x, moving, target: int, bodies, dx: float) -> np.ndarray:
    r"""``x`` with as many moving particles as the moving area holds at :math:`V_0 = \Delta x^2`.

    A lattice cut around a curved body keeps a few particles more or fewer
    than its area holds (the lattice-point count of a disc is off by
    :math:`O(R^{2/3})`); packed, they would fill the zone denser or sparser
    than the lattice outside it (1.4 % at R/dx = 8 in the moving-cylinder
    tank), a seam of density. The surplus nearest the walls is dropped;
    a deficit is filled, one at a time, at the cell-corner points of the
    lattice farthest from every particle.
    """
    from scipy.spatial import cKDTree

    extra = int(np.count_nonzero(moving)) - int(target)
    if extra == 0:
        return x
    idx = np.flatnonzero(moving)
    near = np.min([b.signed_distance(x[idx]) for b in bodies], axis=0) if bodies else None
    if extra > 0:
        order = idx[np.argsort(near, kind="stable")] if near is not None else idx
        return np.delete(x, order[:extra], axis=0)
    cand = (x[idx] + 0.5 * dx)[near > 0.5 * dx] if near is not None else x[idx] + 0.5 * dx
    if bodies:
        # the corner of a point 0.5 dx off a wall may still lie inside the body (a hex
        # lattice's rows reach it); a candidate chosen before never did, so dropping
        # those leaves every earlier choice as it was
        cand = cand[np.min([b.signed_distance(cand) for b in bodies], axis=0) > 0.0]
    out = x
    for _ in range(-extra):
        d, _ = cKDTree(out).query(cand)
        out = np.concatenate([out, cand[np.argmax(d)][None, :]])
    return out
