"""Atomic, durable file writes: a temporary file in the same folder, fsync'd, then renamed.

A crash, a kill or a full disk at any moment leaves either the previous file
or the new one, never a mix: the data reach the disk (``fsync``) before the
rename, and the folder's entry is synced after it.
"""

from __future__ import annotations

import json
import math
import os
from contextlib import contextmanager
from pathlib import Path

#: fault injection for the crash tests (``tests/test_faults.py``): with
#: ``SPHVORTEX_FAULT=STAGE[:K]`` the process kills itself (SIGKILL) at STAGE of
#: the K-th atomic write (default 1) of a file whose name starts with
#: ``SPHVORTEX_FAULT_FILES`` (default ``ckpt_``). STAGE is one of
#: :data:`FAULT_STAGES`. Unset, it costs one dictionary lookup per write.
FAULT_STAGES = ("before_fsync", "after_fsync", "after_rename", "after_dirsync")
_fault_count = 0


def _fault(stage: str, path: Path) -> None:
    spec = os.environ.get("SPHVORTEX_FAULT")
    if not spec:
        return
    want, _, nth = spec.partition(":")
    if want != stage or not path.name.startswith(os.environ.get("SPHVORTEX_FAULT_FILES", "ckpt_")):
        return
    global _fault_count
    _fault_count += 1
    if _fault_count == int(nth or 1):
        import signal

        os.kill(os.getpid(), signal.SIGKILL)


def fsync_path(path: str | Path) -> None:
    """Flush a file's (or a folder's) data and metadata to the disk."""
    flags = os.O_RDONLY | (os.O_DIRECTORY if Path(path).is_dir() else 0)
    fd = os.open(path, flags)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextmanager
def atomic_path(path: str | Path):
    """Yield a temporary path next to ``path``; on success sync it and rename it onto ``path``.

    The caller writes and closes the temporary file. A crash or an error
    mid-write leaves the previous file intact (the temporary one is removed
    on an error; after a kill it is left as ``.NAME.tmpPID`` and never read).
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        yield tmp
        _fault("before_fsync", path)
        fsync_path(tmp)
        _fault("after_fsync", path)
        os.replace(tmp, path)
        _fault("after_rename", path)
        fsync_path(path.parent)
        _fault("after_dirsync", path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_text(path: str | Path, text: str) -> None:
    write_bytes(path, text.encode())


def write_bytes(path: str | Path, data: bytes) -> None:
    try:
        with atomic_path(path) as tmp:
            tmp.write_bytes(data)
    except OSError as exc:
        # name the file the user knows, not the temporary one
        raise OSError(exc.errno, exc.strerror, str(path)) from None


def write_json(path: str | Path, data) -> None:
    """Strict JSON (no NaN or Infinity tokens: non-finite numbers become null)."""
    text = json.dumps(strict_json(data), indent=2, sort_keys=False, allow_nan=False)
    write_text(path, text + "\n")


def strict_json(obj):
    """``obj`` with numpy scalars and arrays as Python values and non-finite floats as None."""
    import numpy as np

    if isinstance(obj, dict):
        return {str(k): strict_json(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [strict_json(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return strict_json(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, Path):
        return str(obj)
    if obj is None or isinstance(obj, str | int | float | bool):
        return obj
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


#: callables ``hook(fig, path)`` run on every figure before it is saved (the test
#: suite registers :func:`sphvortex.post.figcheck.problems` here)
figure_hooks: list = []


def save_figure(fig, path: str | Path, dpi: int = 110) -> Path:
    """``fig.savefig`` atomically (format from ``path``'s suffix); returns ``path``."""
    path = Path(path)
    for hook in figure_hooks:
        hook(fig, path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format=path.suffix.lstrip(".") or "png")
    return path
