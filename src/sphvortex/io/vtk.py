"""VTK output for ParaView: one ``.vtu`` point file per snapshot and group,
collected in a ``.pvd`` file per group whose timesteps are the snapshot times."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pyevtk.hl import gridToVTK, pointsToVTK
from pyevtk.vtk import VtkGroup

from ..core.parallel import RankRows
from .atomic import atomic_path


def _point_arrays(arrays: dict, n: int) -> dict:
    """Arrays of one group as VTK point data: scalars as is, vectors as 3-component arrays.

    A 2D vector gets a zero z component, so ParaView's glyphs and stream
    tracers take it directly.
    """
    data = {}
    for name, arr in arrays.items():
        a = np.asarray(arr)
        if isinstance(arr, dict) or a.ndim == 0 or a.shape[0] != n or a.dtype.kind not in "fiub":
            continue
        if a.ndim == 1:
            data[name] = np.ascontiguousarray(a, dtype=np.float64)
        elif a.ndim == 2 and a.shape[1] <= 3:
            data[name] = tuple(
                np.ascontiguousarray(a[:, c], dtype=np.float64) if c < a.shape[1] else np.zeros(n)
                for c in range(3)
            )
    return data


def write_vtu(stem: Path, x: np.ndarray, arrays: dict) -> Path:
    """Write points ``x`` (N, d<=3) with point data; returns the ``.vtu`` path."""
    x = np.atleast_2d(np.asarray(x, dtype=np.float64))
    n = x.shape[0]
    coords = [np.ascontiguousarray(x[:, c]) if c < x.shape[1] else np.zeros(n) for c in range(3)]
    data = _point_arrays(arrays, n)
    return _atomic_evtk(
        Path(f"{stem}.vtu"), lambda tmp: pointsToVTK(tmp, *coords, data=data or None)
    )


def _atomic_evtk(path: Path, write) -> Path:
    """Run pyevtk's ``write(stem)`` (which appends the suffix itself) atomically onto ``path``."""
    import os

    with atomic_path(path) as tmp:
        os.replace(write(str(tmp)), tmp)
    return path


def write_collection(vtk_dir: Path, entries: list[tuple], name: str) -> Path:
    """A ``.pvd`` collection of ``(time, vtu path[, part])`` entries, written in ``vtk_dir``.

    Entries of one time with different ``part`` numbers are the pieces of
    one dataset (a distributed run's ranks); ParaView reads them as blocks.
    """

    def write(stem):
        group = VtkGroup(stem)
        for t, path, *part in entries:
            group.addFile(
                filepath=str(Path(path).resolve()),
                sim_time=float(t),
                part=str(part[0] if part else 0),
            )
        group.save()
        return stem + ".pvd"

    return _atomic_evtk(vtk_dir / f"{name}.pvd", write)


def snapshot_to_vtk(vtk_dir: Path, stem: str, groups: dict, rank: int | None = None) -> dict:
    """Write every group of a snapshot that has positions ``x`` as a ``.vtu``.

    A group without points (e.g. the vortices at the impulsive start) is
    skipped: VTK's unstructured format cannot hold an empty piece, and the
    collection simply starts at the first time with particles.

    On a rank of a distributed run (``rank`` given), a group split between
    the ranks (:class:`~sphvortex.core.parallel.RankRows`) is written as this
    rank's piece ``ranks/STEM_GROUP.rRRRR.vtu``; the replicated groups are
    written by rank 0 alone. Returns ``{group: path}`` of what was written.
    """
    vtk_dir.mkdir(parents=True, exist_ok=True)
    out = {}
    for gname, arrays in groups.items():
        if not isinstance(arrays, dict) or "x" not in arrays:
            continue
        split = isinstance(arrays["x"], RankRows)
        if split:
            arrays = {k: v.array if isinstance(v, RankRows) else v for k, v in arrays.items()}
            where = vtk_dir / "ranks" / f"{stem}_{gname}.r{rank or 0:04d}"
        elif rank:
            continue
        else:
            where = vtk_dir / f"{stem}_{gname}"
        if len(arrays["x"]):
            where.parent.mkdir(parents=True, exist_ok=True)
            out[gname] = write_vtu(where, arrays["x"], arrays)
    return out


def convert_run(run) -> list[Path]:
    """Write VTK for every snapshot of a run (``sphvortex convert DIR --to vtk``)."""
    vtk_dir = run.path / "vtk"
    entries: dict[str, list] = {}
    for snap in run.snapshots():
        attrs, groups = run.read(snap)
        for gname, path in snapshot_to_vtk(vtk_dir, snap.stem, groups).items():
            entries.setdefault(gname, []).append((attrs["t"], path))
    return [write_collection(vtk_dir, e, f"{run.case_name}_{g}") for g, e in entries.items()]


def parse_grid(text: str) -> tuple[np.ndarray, np.ndarray]:
    """``"X0,X1,Y0,Y1,NX,NY"`` as the node coordinates of a 2D rectilinear grid."""
    from ..errors import ConfigError

    msg = "allowed: X0,X1,Y0,Y1,NX,NY with X0 < X1, Y0 < Y1 and 2 <= NX, NY <= 4000"
    try:
        parts = [float(v) for v in text.split(",")]
    except ValueError:
        raise ConfigError("grid", f"got {text!r}; {msg}") from None
    if len(parts) != 6 or not np.all(np.isfinite(parts)):
        raise ConfigError("grid", f"got {text!r}; {msg}")
    x0, x1, y0, y1, nx, ny = parts
    if not (x0 < x1 and y0 < y1 and nx == int(nx) and ny == int(ny)):
        raise ConfigError("grid", f"got {text!r}; {msg}")
    if not (2 <= nx <= 4000 and 2 <= ny <= 4000):
        raise ConfigError("grid", f"got {text!r}; {msg}")
    return np.linspace(x0, x1, int(nx)), np.linspace(y0, y1, int(ny))


def convert_fields(run, model, grid: tuple[np.ndarray, np.ndarray]) -> list[Path]:
    """The model's flow fields on a rectilinear grid at every snapshot, as ``.vtr`` + ``.pvd``.

    ``sphvortex convert DIR --to vtk --grid X0,X1,Y0,Y1,NX,NY``; also written to
    ``fields/*.h5`` (arrays ``x``, ``y`` and each field, shape (ny, nx[, 2])) for
    scripts.
    """
    from .hdf5 import write_snapshot

    gx, gy = grid
    X, Y = np.meshgrid(gx, gy)
    pts = np.column_stack([X.ravel(), Y.ravel()])
    vtk_dir, h5_dir = run.path / "vtk", run.path / "fields"
    vtk_dir.mkdir(parents=True, exist_ok=True)
    h5_dir.mkdir(parents=True, exist_ok=True)
    entries = []
    for snap in run.snapshots():
        attrs, groups = run.read(snap)
        t = float(attrs["t"])
        f = model.fields(groups, t, pts)
        shaped, data = {}, {}

        def vtk_order(v):
            # VTK orders points x fastest: arrays of shape (nx, ny, 1) in Fortran order
            return np.asfortranarray(v.T[:, :, None])

        for name, a in f.items():
            a = np.asarray(a, dtype=np.float64)
            if a.ndim == 1:
                shaped[name] = a.reshape(X.shape)
                data[name] = vtk_order(shaped[name])
            else:
                shaped[name] = a.reshape(*X.shape, a.shape[1])
                # a 3-component vector (z = 0 in 2D) for ParaView's glyphs and tracers
                data[name] = tuple(
                    vtk_order(shaped[name][..., k]) if k < a.shape[1] else vtk_order(0 * X)
                    for k in range(3)
                )
        write_snapshot(
            h5_dir / f"{snap.stem}.h5", {"fields": {"x": gx, "y": gy, **shaped}}, {"t": t}
        )
        path = _atomic_evtk(
            vtk_dir / f"{snap.stem}_grid.vtr",
            lambda tmp, data=data: gridToVTK(tmp, gx, gy, np.zeros(1), pointData=data),
        )
        entries.append((t, path))
    return [write_collection(vtk_dir, entries, f"{run.case_name}_grid")] if entries else []
