"""SPH fields on a grid (``sphvortex convert --grid``): Shepard interpolation of a snapshot.

Taylor–Green at t = 0 (nx = 32, square lattice): velocity within 4 % of the
exact field (the kernel's smoothing, 1 - exp(-k^2 h^2/2) = 3.4 %, as for the
vorticity); points inside the cylinder of an SPH channel are NaN.
"""

from __future__ import annotations

import math

import numpy as np

import sphvortex as sv
from sphvortex.cases.sph_cases import TaylorGreen
from sphvortex.cli import main
from sphvortex.config import resolve


def test_taylor_green_velocity_and_vorticity_on_a_grid():
    case = TaylorGreen()
    model = case.build(resolve(case, {}, {"nx": 32, "lattice": "square"}))
    g = np.linspace(0.05, 0.95, 7)
    X, Y = np.meshgrid(g, g)
    pts = np.column_stack([X.ravel(), Y.ravel()])
    f = model.fields(model.snapshot(), 0.0, pts)
    u_exact, _ = case.exact(pts, 0.0, 100.0)
    err = np.max(np.abs(f["u"] - u_exact)) / case.U
    assert err < 0.04, err
    k = 2.0 * math.pi / case.L
    om = 2.0 * k * case.U * np.cos(k * pts[:, 0]) * np.cos(k * pts[:, 1])
    assert np.max(np.abs(f["vorticity"] - om)) / (2 * k * case.U) < 0.07
    assert np.all(np.isfinite(f["p"])) and np.all(f["rho"] > 0)


def test_convert_grid_of_an_sph_cylinder_run(tmp_path):
    out = tmp_path / "c"
    argv = ["run", "cylinder", "--method", "sph", "-q", "-d", str(out), "--max-steps", "2",
            "--resolution", "8", "--upstream", "2", "--downstream", "3", "--width", "4",
            "--threads", "1"]  # fmt: skip
    assert main(argv) == 0
    assert main(["convert", str(out), "--to", "vtk", "--grid=-1.5,2.5,-1.5,1.5,41,31"]) == 0
    h5 = sorted((out / "fields").glob("*.h5"))
    assert h5
    _, groups = sv.RunDir(out).read(h5[-1])
    data = next(iter(groups.values()))
    u = np.asarray(data["u"])
    x, y = np.asarray(data["x"]), np.asarray(data["y"])
    X, Y = np.meshgrid(x, y)
    inside = np.hypot(X, Y) < 0.4
    assert np.all(np.isnan(u[inside])) and np.isfinite(u[~inside & (np.abs(X) > 1.0)]).all()
