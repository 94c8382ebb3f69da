r"""SPH initial particles: packing around a circular cylinder (Section 3.1).

``sph-packing``
    A cylinder of diameter :math:`D = 1` at the centre of a square fluid
    region of half-width ``box`` :math:`D`, filled with a lattice of spacing
    :math:`\Delta x = D/n_D` (:func:`~sphvortex.sph.lattice.fill`), then packed
    by the algorithm of Colagrossi, Bouscasse, Antuono & Marrone (2012)
    (:mod:`sphvortex.sph.packing`), as Section 3.1 prescribes for its initial
    particles. One step is one packing iteration; times are in
    :math:`\Delta x/c_b` (fictitious time, :math:`c_b = \sqrt{2p_b/\rho_0}`).
    Once the residual criterion holds, the particles stay put for the rest
    of the run.

Figure of merit: the relative spread (standard deviation over mean, and
largest deviation) of the kernel-summation volumes
:math:`V_i = 1/\sum_j W_{ij}` of the fluid particles within ``band`` kernel
supports of the cylinder; target :math:`\le 1\%` after packing, reported next
to the unpacked lattice's figure (the first snapshot).
"""

from __future__ import annotations

import math

import numpy as np

from ..config import Param
from ..core.geometry import Circle, Rectangle
from ..core.kernels import get_kernel, kernels
from ..core.model import Model
from ..errors import ConfigError
from ..io.figures import finish, pyplot
from ..sph.lattice import KINDS, fill
from ..sph.packing import Packer, kernel_volumes, volume_spread
from .base import Case, Figure, cases

__all__ = ["PackingModel", "SPHPacking"]

#: Target of the packed figure (Colagrossi et al. 2012 / the issue): 1%.
TARGET = 0.01


class PackingModel(Model):
    r"""The packing iteration of :class:`~sphvortex.sph.packing.Packer` as a model.

    State: fluid positions ``x``, fictitious velocities ``u`` (units
    :math:`c_b`), ids. Time is in :math:`\Delta x / c_b`; a step of ``dt``
    is one damped packing iteration with time step :math:`\Delta t\,\Delta x`.
    Once converged, steps leave the state unchanged.
    """

    name = "packing"

    def __init__(self, packer: Packer, band: float):
        super().__init__("euler")
        self.packer = packer
        self.band = band
        self.ids = np.arange(packer.x.shape[0], dtype=np.int64)
        self._spread = None
        self._sync()

    def _sync(self):
        pk = self.packer
        self.state = {"x": pk.x, "u": pk.u, "id": self.ids}
        self._spread = None

    def stable_dt(self, t):
        # h / c_b in units of dx / c_b
        return self.packer.h / self.packer.dx

    def step(self, t, dt, step):
        pk = self.packer
        if pk.converged:
            return
        pk.step(dt * pk.dx)
        self._sync()

    def spread(self):
        if self._spread is None:
            self._spread = self.packer.spread(None, self.band)
        return self._spread

    def diagnostics(self, t):
        pk = self.packer
        s = self.spread()
        return {
            "iterations": pk.iterations,
            "residual": pk.residual,
            "converged": int(pk.converged),
            "kinetic_energy": pk.kinetic_energy(),
            "volume_std": s.std,
            "volume_max": s.max,
            "volume_mean": s.mean,
            "n_measured": s.n,
            "min_clearance": pk.min_clearance_now(),
            "n_clamped": pk.n_clamped,
        }

    def snapshot(self):
        pk = self.packer
        moving = np.zeros(pk.x.shape[0], dtype=np.int64)
        moving[pk.moving] = 1
        return {
            "fluid": {"x": pk.x, "u": pk.u, "id": self.ids, "moving": moving},
            "body": {"x": pk.body},
        }

    def checkpoint_state(self):
        pk = self.packer
        out = {
            "x": pk.x.copy(),
            "u": pk.u.copy(),
            "id": self.ids.copy(),
            "counters": np.array([pk.iterations, pk.n_clamped], dtype=np.int64),
        }
        if pk.built_sources is not None:
            # the neighbour rows are rebuilt from these, so a restart sums in
            # the same order and continues bit for bit
            out["built_sources"] = pk.built_sources.copy()
        return out

    def restore_state(self, data):
        pk = self.packer
        pk.restore(
            np.asarray(data["x"]),
            np.asarray(data["u"]),
            *(int(v) for v in np.asarray(data["counters"])),
            built_sources=None
            if "built_sources" not in data
            else np.asarray(data["built_sources"]),
        )
        self.ids = np.array(data["id"], dtype=np.int64)
        self._sync()


def _geometry(box: float):
    return Rectangle([-box, -box], [box, box]), Circle([0.0, 0.0], 0.5)


@cases.register()
class SPHPacking(Case):
    r"""Particle packing around a cylinder; volume spread of the lattice and of the packing."""

    name = "sph-packing"
    description = (
        "Particle packing (Colagrossi et al. 2012) around a cylinder (SPH initial "
        "particles, Section 3.1): spread of the particle volumes, lattice vs packed."
    )
    runtime = "~5 s at nd=20 (2 idle cores)"
    time_unit = "dx/c_b"
    methods = ("sph",)
    params = (
        Param("nd", 20, "particles per cylinder diameter, D / dx", int, low=6, high=2000),
        Param("box", 1.5, "half-width of the square fluid region [D]", float, 0.75, 100.0),
        Param("lattice", "square", "initial lattice", str, choices=KINDS),
        Param("kernel", "gaussian", "smoothing kernel", str, choices=tuple(kernels)),
        Param(
            "h_over_dx", None, "smoothing length / spacing (default: the kernel's)", float, 0.5, 4.0
        ),
        Param("damping", 0.5, "damping beta of the packing dynamics [c_b / dx]", float, 0.0, 100.0),
        Param("tol", 2e-4, "residual at which the packing stops", float, 0.0, 1.0, True),
        Param(
            "band", 2.0, "measured band around the body [kernel supports]", float, 0.0, 10.0, True
        ),
        Param(
            "min_clearance",
            0.25,
            "safeguard: least distance to the body surface [dx]",
            float,
            0.0,
            1.0,
            high_open=True,
        ),
    )
    # 500 iterations at cfl 0.3; a cylinder at nd = 20 packs in about 70
    defaults = {"tf": 200.0, "cfl": 0.3, "diag_every": 10, "log_every": 100}
    smoke_args = ("--nd", "12", "--diag-every", "1")

    def _support(self, cfg) -> float:
        k = get_kernel(cfg["kernel"], 2)
        hdx = cfg["h_over_dx"] if cfg["h_over_dx"] is not None else k.h_over_dx
        return k.radius(hdx / cfg["nd"])

    def validate(self, cfg):
        rc = self._support(cfg)
        need = 0.5 + 2.0 * rc
        if cfg["box"] <= need:
            raise ConfigError(
                "box",
                f"got {cfg['box']:g}; allowed: > {need:.4g} (the cylinder radius plus two kernel "
                f"supports, {rc:.3g} D each, at nd = {cfg['nd']})",
            )

    def build(self, cfg):
        region, cyl = _geometry(cfg["box"])
        dx = 1.0 / cfg["nd"]
        lat = fill(region, dx, [cyl], kind=cfg["lattice"])
        packer = Packer(
            lat.x, region, [cyl], lat.spacing, kernel=cfg["kernel"], h_over_dx=cfg["h_over_dx"],
            cfl=cfg["cfl"], damping=cfg["damping"], tol=cfg["tol"],
            min_clearance=cfg["min_clearance"],
        )  # fmt: skip
        return PackingModel(packer, cfg["band"])

    def _spread(self, run, index, cfg):
        _, groups = run.read(run.snapshots()[index])
        region, cyl = _geometry(cfg["box"])
        dx = _spacing(cfg)
        return volume_spread(
            np.asarray(groups["fluid"]["x"]), np.asarray(groups["body"]["x"]), [cyl],
            dx, cfg["kernel"], _hdx(cfg), cfg["band"], region,
        )  # fmt: skip

    def summary(self, run):
        cfg = run.config
        lat = self._spread(run, 0, cfg)
        packed = self._spread(run, -1, cfg)
        d = run.diagnostics()
        converged = float(d["converged"][-1])
        iters = int(d["iterations"][-1])
        clearance = float(d["min_clearance"][-1])
        src = (
            f"V_i = 1/sum_j W_ij of the {packed.n} fluid particles within {cfg['band']:g} "
            f"kernel supports of the cylinder, nd = {cfg['nd']}, {cfg['lattice']} lattice"
        )
        return [
            Figure("packed_volume_std", packed.std, 0.0, TARGET, source="target 1%; " + src),
            Figure(
                "packed_volume_max",
                packed.max,
                0.0,
                2.0 * TARGET,
                source="largest |V_i - mean| / mean; bound 2%; " + src,
            ),
            Figure.unchecked(
                "lattice_volume_std",
                lat.std,
                "the unpacked lattice fill, reported for comparison with the packed one",
            ),
            Figure.unchecked(
                "lattice_volume_max",
                lat.max,
                "the unpacked lattice fill, reported for comparison with the packed one",
            ),
            Figure.self_check(
                "packed_over_lattice_std",
                packed.std / lat.std if lat.std > 0 else math.nan,
                0.0,
                0.5,
                source="against the code's own lattice fill: packing at least halves its spread",
            ),
            Figure.self_check(
                "converged",
                converged,
                1.0,
                0.0,
                source=f"the packer's own flag: residual <= tol = {cfg['tol']:g} after {iters} "
                "iterations",
            ),
            Figure(
                "min_clearance",
                clearance,
                0.5,
                0.5,
                source="least distance of a fluid particle to the surface: in (0, 1] dx",
                unit="dx",
            ),
        ]

    def plot(self, run):
        plt = pyplot()

        cfg = run.config
        snaps = run.snapshots()
        k = get_kernel(cfg["kernel"], 2)
        dx = _spacing(cfg)
        h = _hdx(cfg) * dx

        fig, axes = plt.subplots(1, 2, figsize=(11, 5), sharey=True)
        lim = 0.5 + 2.5 * k.radius(h)
        for ax, idx, title in ((axes[0], 0, "lattice fill"), (axes[1], -1, "packed")):
            _, g = run.read(snaps[idx])
            x = np.asarray(g["fluid"]["x"])
            xb = np.asarray(g["body"]["x"])
            show = np.max(np.abs(x), axis=1) < lim
            v = kernel_volumes(x[show], np.concatenate([x, xb]), k, h) / dx**2
            sc = ax.scatter(x[show, 0], x[show, 1], c=v, s=6, cmap="coolwarm", vmin=0.9, vmax=1.1)
            ax.scatter(xb[:, 0], xb[:, 1], s=3, c="k")
            ax.set_aspect("equal")
            ax.set_xlim(-lim, lim)
            ax.set_ylim(-lim, lim)
            ax.set_xlabel("x [D]")
            ax.set_title(f"{title}: $V_i/Δx^2$ (rings black)")
        axes[0].set_ylabel("y [D]")
        fig.colorbar(sc, ax=axes, shrink=0.8, label="$V_i / Δx^2$")
        path = run.plots / "packing.png"
        finish(fig, path, layout=False)
        return [path]


def _hdx(cfg):
    # a run's config.toml omits unset (None) values
    if cfg.get("h_over_dx") is not None:
        return cfg["h_over_dx"]
    return get_kernel(cfg["kernel"], 2).h_over_dx


def _spacing(cfg) -> float:
    """Spacing of the case's lattice fill (fitted to the box, as the packing used)."""
    region, cyl = _geometry(cfg["box"])
    return fill(region, 1.0 / cfg["nd"], [cyl], kind=cfg["lattice"]).spacing
