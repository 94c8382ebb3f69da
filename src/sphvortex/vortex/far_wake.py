r"""The far wake of :class:`~sphvortex.vortex.scheme.VortexMethod` (``wake_cut``, ``far_wake``).

:class:`FarWake` removes the vortices beyond ``wake_cut`` downstream at each
Stokes step, keeps Kelvin's and the impulse route's bookkeeping of their
circulation, and (``far_wake = "merged"``) merges them per sign and cell into
far-wake elements whose velocity it evaluates. It is a base of
:class:`~sphvortex.vortex.scheme.VortexMethod` and reads and updates that
model's ``far`` elements and its scalars ``sc``.
"""

from __future__ import annotations

import numpy as np

from ..core.exact_sum import fsum
from .direct_sums import _biot_savart

__all__ = ["FarWake"]


class FarWake:
    """Cut and merged far wake of :class:`~sphvortex.vortex.scheme.VortexMethod` (a base of it)."""

    def far_positions(self) -> np.ndarray:
        """Positions of the merged far-wake elements (those of the RK4 stage being evaluated)."""
        return self.far["x"] if self._xf_stage is None else self._xf_stage

    def far_velocity(self, t: float, targets) -> np.ndarray:
        r"""Velocity the merged far wake induces at ``targets`` at time ``t``.

        Biot–Savart with the Gaussian core of radius ``far_cell``/2: the
        elements are clouds a cell wide, and the targets next to the cut do
        not see point vortices.
        """
        targets = np.asarray(targets, dtype=np.float64)
        if len(self.far["gamma"]) == 0 or len(targets) == 0:
            return np.zeros((len(targets), 2))
        return _biot_savart()(
            self.far_positions(), self.far["gamma"], 0.5 * self.far_cell, targets=targets,
            core="gaussian-2", tol=self.fmm_tol, method=self.method, comm=self.comm,
        )  # fmt: skip

    def _cut_wake(self, x, g, area, ids, t):
        r"""Remove the vortices beyond ``wake_cut`` downstream; account their circulation.

        For the impulse route the removed vortices are carried on with the free
        stream, :math:`x_k(t) = x_k(t_k) + u_\infty (t - t_k)`: their impulse
        :math:`\sum_k\Gamma_k (y_k(t), -x_k(t))` is the stored
        :math:`A + \Gamma_c (u_{\infty,y} t, -u_{\infty,x} t)`, so removing them
        is no jump in :math:`I`, and their drift adds
        :math:`-\rho\,\Gamma_c\,(u_{\infty,y}, -u_{\infty,x})` to the force. (Far-wake
        vortices travel a little slower than the stream: a small error, visible
        as the difference between the two load routes.) With several bodies the
        distance is measured from the centre of the body farthest downstream.
        """
        e = self.u_inf / np.hypot(*self.u_inf)
        if self.multi:
            # measured from the body farthest downstream
            c = max((B.center for B in self.bodies), key=lambda v: float(v @ e))
        else:
            c = self.panels.center
        far = (x - c) @ e > self.wake_cut
        if not np.any(far):
            return x, g, area, ids
        gf, xf = g[far], x[far]
        ux, uy = self.u_inf
        if self.far_wake == "merged":
            self._merge_far(xf, gf, t)
        self.sc["dropped"] += fsum(gf)
        self.sc["cut_gamma"] += fsum(gf)
        self.sc["cut_ix"] += fsum(gf * (xf[:, 1] - uy * t))
        self.sc["cut_iy"] -= fsum(gf * (xf[:, 0] - ux * t))
        keep = ~far
        return (
            np.ascontiguousarray(x[keep]),
            np.ascontiguousarray(g[keep]),
            np.ascontiguousarray(area[keep]),
            np.ascontiguousarray(ids[keep]),
        )

    def _merge_far(self, xf, gf, t):
        """Merge the cut vortices per sign and cell into far-wake elements (see ``far_wake``)."""
        cell = np.floor(xf / self.far_cell).astype(np.int64)
        sign = (gf > 0).astype(np.int64)
        keys = np.column_stack([cell, sign])
        uniq, inv = np.unique(keys, axis=0, return_inverse=True)
        inv = inv.reshape(-1)
        gam = np.bincount(inv, weights=gf, minlength=len(uniq))
        ok = gam != 0.0
        cx = np.bincount(inv, weights=gf * xf[:, 0], minlength=len(uniq))
        cy = np.bincount(inv, weights=gf * xf[:, 1], minlength=len(uniq))
        with np.errstate(invalid="ignore", divide="ignore"):
            pos = np.column_stack([cx / gam, cy / gam])[ok]
        f = self.far
        self.far = {
            "x": np.concatenate([f["x"], pos]),
            "gamma": np.concatenate([f["gamma"], gam[ok]]),
        }
