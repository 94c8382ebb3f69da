"""HDF5 snapshots and checkpoints.

Snapshot layout (``snapshots/CASE_NNNNNN.h5``, NNNNNN = output index)::

    /                      attrs: t, dt, step, case, version, method
    /<group>/<array>       e.g. /particles/x (N, d), /particles/gamma (N,)

Checkpoint layout (``checkpoints/ckpt_SSSSSSSSS.h5``, S = step)::

    /                      attrs: t, step, case, version, config (TOML text)
    /model/<array>         everything Model.checkpoint_state() returns
    /sim/<array>           run-control state (schedules, counters)

A run on several ranks whose state is split between them (SPH's slabs)
writes each rank's rows of the split arrays (marked :class:`RankRows` by the
model) to ``ranks/STEM.rRRRR.h5`` beside the file, and rank 0 writes the file
itself: the replicated arrays, and each split array as an HDF5 virtual
dataset over the ranks' files, concatenated in rank order. Any HDF5 reader
(h5py, ``sphvortex post``, ParaView's HDF5 plugins) then sees the whole
arrays; rows of a split group are in rank order, each carrying its ``id``
(particles) or ``index`` (ghost nodes).
"""

from __future__ import annotations

import io
import uuid
from pathlib import Path

import h5py
import numpy as np

from ..core.parallel import RankRows
from ..errors import ConfigError, first_line
from .atomic import write_bytes

__all__ = ["RankRows", "read_snapshot", "write_ranked", "write_snapshot"]


def _write_groups(h5, groups):
    for gname, arrays in groups.items():
        g = h5.require_group(gname)
        for name, arr in arrays.items():
            if isinstance(arr, dict):
                _write_groups(g, {name: arr})
            elif isinstance(arr, RankRows):
                g.create_dataset(name, data=arr.array)
            else:
                g.create_dataset(name, data=np.asarray(arr))


def _split(groups, prefix=""):
    """``(split, rest)``: the :class:`RankRows` arrays by HDF5 path; the rest as groups."""
    split, rest = {}, {}
    for name, arr in groups.items():
        if isinstance(arr, dict):
            sub_split, sub_rest = _split(arr, f"{prefix}{name}/")
            split.update(sub_split)
            if sub_rest or not sub_split:
                rest[name] = sub_rest
        elif isinstance(arr, RankRows):
            split[prefix + name] = arr.array
        else:
            rest[name] = arr
    return split, rest


def rank_file(path: str | Path, rank: int) -> Path:
    """Where rank ``rank`` writes its rows of the file ``path`` (``ranks/STEM.rRRRR.h5``)."""
    path = Path(path)
    return path.parent / "ranks" / f"{path.stem}.r{rank:04d}{path.suffix}"


def rank_files(path: str | Path) -> list[Path]:
    """The per-rank files of ``path`` on disk (any rank count)."""
    path = Path(path)
    found = (path.parent / "ranks").glob(f"{path.stem}.r[0-9]*{path.suffix}")
    # rank numbers have four digits or more: ``STEM.r`` then digits only
    return sorted(f for f in found if f.stem[len(path.stem) + 2 :].isdigit())


def write_ranked(path: str | Path, groups: dict, attrs: dict, comm) -> None:
    """Write ``groups`` from every rank of ``comm``: split arrays per rank, an index on rank 0.

    Each rank writes its :class:`RankRows` arrays to :func:`rank_file`; rank 0
    then writes ``path`` with the replicated arrays (rank 0's) and one
    virtual dataset per split array. Every rank must call it, with the same
    split names. Without split arrays (a replicated state, e.g. the vortex
    method's) rank 0 writes ``path`` alone, as :func:`write_snapshot`.
    """
    path = Path(path)
    split, rest = _split(groups)
    names = comm.allgather(sorted(split))
    if any(n != names[0] for n in names):
        raise RuntimeError(f"{path.name}: the ranks split different arrays: {names}")
    if not split:
        if comm.root:
            write_snapshot(path, groups, attrs)
            # left by a distributed run of this name (e.g. before a serial restart)
            for stale in rank_files(path):
                stale.unlink(missing_ok=True)
        return
    # ties the index to the rank files of the same write: a crash between the rank
    # files and the index must not pair an older index with newer rows
    token = comm.bcast(uuid.uuid4().hex if comm.root else None)
    mine = rank_file(path, comm.rank)
    mine.parent.mkdir(parents=True, exist_ok=True)

    def rows(h5):
        h5.attrs["rank"], h5.attrs["ranks"], h5.attrs["token"] = comm.rank, comm.size, token
        for name, arr in split.items():
            h5.create_dataset(name, data=arr)

    _write_h5(mine, rows)
    # gathered after every rank's file is complete: the index never points at a partial file
    shapes = comm.gather({k: (v.shape, v.dtype.str) for k, v in split.items()})
    if not comm.root:
        return

    def index(h5):
        for k, v in attrs.items():
            h5.attrs[k] = v
        h5.attrs["ranks"], h5.attrs["rank_token"] = comm.size, token
        _write_groups(h5, rest)
        for name in split:
            _virtual(h5, name, path, [s[name] for s in shapes])

    _write_h5(path, index)
    for stale in rank_files(path):
        # left by an earlier run of this name on more ranks
        if int(stale.stem.rsplit(".r", 1)[1]) >= comm.size:
            stale.unlink(missing_ok=True)


def _virtual(h5, name, path, parts) -> None:
    """Dataset ``name`` of ``h5``: the ranks' rows of ``name`` one after the other."""
    (shape0, dtype), rows = parts[0], sum(s[0][0] for s in parts)
    shape = (rows, *shape0[1:])
    if rows == 0:
        h5.create_dataset(name, shape=shape, dtype=np.dtype(dtype))
        return
    layout = h5py.VirtualLayout(shape=shape, dtype=np.dtype(dtype))
    start = 0
    for rank, (shp, _) in enumerate(parts):
        if shp[0] == 0:
            continue
        # relative to the index's folder, so a run directory can be moved
        src = rank_file(path, rank).relative_to(path.parent)
        layout[start : start + shp[0]] = h5py.VirtualSource(str(src), name, shape=shp)
        start += shp[0]
    h5.create_virtual_dataset(name, layout)


def _check_sources(item, folder, seen: set) -> None:
    """Refuse a virtual dataset whose rank files are missing or from another write.

    HDF5 would read a missing source as fill values, and a source rewritten
    since the index (a crash between the two) as foreign rows.
    """
    token = item.file.attrs.get("rank_token")
    for name in {src.file_name for src in item.virtual_sources()} - seen:
        seen.add(name)
        f = folder / name
        if not f.is_file():
            raise FileNotFoundError(f"{item.file.filename}: rank file {name} is missing")
        if token is not None:
            with h5py.File(f, "r") as h5:
                if h5.attrs.get("token") != token:
                    raise OSError(
                        f"{item.file.filename}: rank file {name} belongs to another write "
                        "(interrupted between the rank files and the index)"
                    )


def _read_groups(node, folder=None, seen=None) -> dict:
    out = {}
    seen = set() if seen is None else seen
    for name, item in node.items():
        if isinstance(item, h5py.Group):
            out[name] = _read_groups(item, folder, seen)
            continue
        if item.is_virtual and folder is not None:
            _check_sources(item, folder, seen)
        out[name] = item[()]
    return out


def _write_h5(path: Path, fill) -> None:
    """An HDF5 file built in memory by ``fill(h5)``, then written atomically and durably.

    Built in memory, a full disk or a file-size limit surfaces as one
    ``OSError`` of the plain write, naming the file, and never as HDF5's
    errors from inside a half-written file.
    """
    buf = io.BytesIO()
    with h5py.File(buf, "w") as h5:
        fill(h5)
    write_bytes(path, buf.getvalue())


def write_snapshot(path: str | Path, groups: dict, attrs: dict) -> None:
    """Write one snapshot atomically."""

    def fill(h5):
        for k, v in attrs.items():
            h5.attrs[k] = v
        _write_groups(h5, groups)

    _write_h5(Path(path), fill)


def read_snapshot(path: str | Path) -> tuple[dict, dict]:
    """``(attrs, groups)`` of a snapshot or checkpoint file.

    Raises
    ------
    ConfigError
        Named after the file, when it is missing, truncated or not HDF5.
    """
    try:
        with h5py.File(path, "r") as h5:
            attrs = {k: (v.item() if isinstance(v, np.generic) else v) for k, v in h5.attrs.items()}
            return attrs, _read_groups(h5, Path(path).parent)
    except (OSError, KeyError, ValueError) as exc:
        raise ConfigError(
            str(path), f"unreadable file (truncated or not HDF5?): {first_line(exc)}"
        ) from None


def remove_ranked(path: str | Path) -> None:
    """Delete ``path`` and its per-rank files."""
    Path(path).unlink(missing_ok=True)
    for f in rank_files(path):
        f.unlink(missing_ok=True)


write_checkpoint = write_snapshot
read_checkpoint = read_snapshot
