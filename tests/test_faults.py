"""Fault tests: a run survives a kill at any instant, a full disk and corrupt files.

Each trial runs ``sphvortex`` in a subprocess, breaks it (SIGKILL at a stage of
a checkpoint write or at a random instant, a file-size limit, a full tmpfs),
then continues with ``--restart latest`` and requires the diagnostics and the
final snapshot to equal the uninterrupted run's bit for bit. The random-instant
trials and the MPI trials (``tests/test_mpi.py``) are ``slow``: ``python -m
pytest -m slow tests/test_faults.py tests/test_mpi.py -k kill`` runs them.
"""

from __future__ import annotations

import os
import random
import resource
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from sphvortex.io.atomic import FAULT_STAGES

#: a real case with a numba scheme, cheap: 40 steps, a checkpoint every 5
CASE = ["sph-euler-1d", "--checkpoint-every", "5"]


def sphvortex(*args, env=None, preexec_fn=None, timeout=300):
    full = {**os.environ, **(env or {})}
    return subprocess.run(
        [sys.executable, "-m", "sphvortex", *map(str, args)],
        capture_output=True,
        text=True,
        env=full,
        preexec_fn=preexec_fn,
        timeout=timeout,
    )


def final_state(run: Path) -> tuple[str, dict]:
    """``diagnostics.csv``'s text and the last snapshot's arrays."""
    snaps = sorted((run / "snapshots").glob("*.h5"))
    arrays = {}
    with h5py.File(snaps[-1], "r") as h5:
        h5.visititems(
            lambda k, v: arrays.setdefault(k, v[()]) if isinstance(v, h5py.Dataset) else None
        )
        arrays["attrs:t"] = h5.attrs["t"]
    arrays["n_snapshots"] = len(snaps)
    return (run / "diagnostics.csv").read_text(), arrays


def assert_same(a: tuple[str, dict], b: tuple[str, dict]) -> None:
    assert a[0] == b[0], "diagnostics differ from the uninterrupted run's"
    assert a[1].keys() == b[1].keys()
    for k in a[1]:
        assert np.array_equal(a[1][k], b[1][k]), k


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> tuple[str, dict]:
    run = tmp_path_factory.mktemp("faults") / "reference"
    r = sphvortex("run", *CASE, "-d", run, "-q")
    assert r.returncode == 0, r.stderr
    return final_state(run)


# two stages in the default suite (the file complete but not renamed, renamed but the
# folder not synced); all four in the slow one
@pytest.mark.parametrize(
    "stage",
    [
        pytest.param(s, marks=() if s in ("after_fsync", "after_rename") else pytest.mark.slow)
        for s in FAULT_STAGES
    ],
)
def test_kill_at_each_stage_of_a_checkpoint_write(stage, reference, tmp_path):
    run = tmp_path / "run"
    # the third checkpoint write (steps 0, 5, then 10) is killed at this stage
    r = sphvortex("run", *CASE, "-d", run, "-q", env={"SPHVORTEX_FAULT": f"{stage}:3"})
    assert r.returncode == -signal.SIGKILL, r.stderr
    assert '"state": "running"' in (run / "run.json").read_text()
    r = sphvortex("run", "sph-euler-1d", "--restart", "latest", "-d", run, "-q")
    assert r.returncode == 0, r.stderr
    assert_same(final_state(run), reference)
    # the killed write's temporary file is cleared by the restart
    assert not list(run.glob("**/.*.tmp*"))


def kill_at_random_instant(run: Path, rng: random.Random, case=CASE, launcher=()) -> str:
    """Start the run, SIGKILL it at a random instant after its first checkpoint.

    Returns ``"killed"``, or ``"finished"`` when the run ended first.
    """
    cmd = [*launcher, sys.executable, "-m", "sphvortex", "run", *case, "-d", str(run), "-q"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.monotonic()
    while not list(run.glob("checkpoints/ckpt_*.h5")) and proc.poll() is None:
        time.sleep(0.01)
        assert time.monotonic() - t0 < 120
    time.sleep(rng.uniform(0.0, 1.5))
    if proc.poll() is not None:
        return "finished"
    os.killpg(proc.pid, signal.SIGKILL) if launcher else proc.kill()
    proc.wait()
    return "killed"


@pytest.mark.slow
def test_kill_at_random_instants(reference, tmp_path):
    rng = random.Random(20261224)
    outcomes = []
    for k in range(30):
        run = tmp_path / f"run{k}"
        outcomes.append(kill_at_random_instant(run, rng))
        if outcomes[-1] == "killed":
            r = sphvortex("run", "sph-euler-1d", "--restart", "latest", "-d", run, "-q")
            assert r.returncode == 0, (k, r.stderr)
        assert_same(final_state(run), reference)
    killed = outcomes.count("killed")
    # every trial that reaches this line survived: resumed and ended bitwise
    print(f"\nrandom-instant kills: {len(outcomes)} trials, {killed} killed mid-run, "
          f"{len(outcomes)} ended bitwise as the uninterrupted run, 0 lost")  # fmt: skip
    assert killed >= 20, outcomes


def _limit_file_size(limit: int):
    def apply():
        # Python ignores SIGXFSZ, so an oversized write fails with EFBIG instead
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return apply


def test_file_size_limit_is_a_one_line_error_and_the_run_restarts(reference, tmp_path):
    run = tmp_path / "run"
    r = sphvortex("run", *CASE, "-d", run, "-q")
    assert r.returncode == 0
    # make the run longer than its checkpoints can be written: a restart to a later tf
    # under a file-size limit smaller than a checkpoint
    ckpt = sorted((run / "checkpoints").glob("ckpt_*.h5"))[-1]
    before = ckpt.read_bytes()
    r = sphvortex(
        "run",
        "sph-euler-1d",
        "--restart",
        "latest",
        "-d",
        run,
        "--tf",
        "1.0",
        "-q",
        preexec_fn=_limit_file_size(len(before) // 2),
    )
    assert r.returncode != 0
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "sphvortex: error" in lines[0] and "Traceback" not in r.stderr, (
        r.stderr
    )
    assert "File too large" in lines[0] or "EFBIG" in lines[0], lines[0]
    # the previous checkpoint is intact and the run continues once the limit is gone
    assert ckpt.read_bytes() == before
    assert '"state": "failed"' in (run / "run.json").read_text()
    r = sphvortex("run", "sph-euler-1d", "--restart", "latest", "-d", run, "--tf", "1.0", "-q")
    assert r.returncode == 0, r.stderr


def _can_mount() -> bool:
    return os.geteuid() == 0 and shutil.which("mount") is not None


@pytest.mark.skipif(not _can_mount(), reason="needs root to mount a small tmpfs")
def test_full_disk_is_a_one_line_error_and_the_run_restarts(reference, tmp_path):
    mnt = tmp_path / "small"
    mnt.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=250k", "tmpfs", str(mnt)])
    if r.returncode != 0:
        pytest.skip("cannot mount a tmpfs here")
    try:
        run = mnt / "run"
        r = sphvortex("run", *CASE, "-d", run, "-q", "--tf", "1")
        assert r.returncode != 0
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and "No space left" in lines[0], r.stderr
        cks = sorted((run / "checkpoints").glob("ckpt_*.h5"))
        assert cks, "no checkpoint survived"
        with h5py.File(cks[-1], "r") as h5:
            assert "model" in h5
        # space returns (the run moves to a roomy disk) and the restart works
        roomy = tmp_path / "run"
        shutil.copytree(run, roomy)
    finally:
        subprocess.run(["umount", str(mnt)])
    r = sphvortex("run", "sph-euler-1d", "--restart", "latest", "-d", roomy, "-q")
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize(
    "what",
    [
        "checkpoint-truncated",
        pytest.param("checkpoint-garbage", marks=pytest.mark.slow),
        "config",
        pytest.param("snapshot", marks=pytest.mark.slow),
    ],
)
def test_corrupt_file_is_a_one_line_error_naming_it(what, tmp_path):
    run = tmp_path / "run"
    assert sphvortex("run", *CASE, "-d", run, "-q", "--max-steps", "12").returncode == 0
    ckpt = sorted((run / "checkpoints").glob("ckpt_*.h5"))[-1]
    if what == "checkpoint-truncated":
        data = ckpt.read_bytes()
        ckpt.write_bytes(data[: len(data) // 3])
        target, args = ckpt, ("run", "sph-euler-1d", "--restart", "latest", "-d", run)
    elif what == "checkpoint-garbage":
        ckpt.write_bytes(b"\0garbage" * 100)
        target, args = ckpt, ("run", "sph-euler-1d", "--restart", "latest", "-d", run)
    elif what == "config":
        target = tmp_path / "bad.toml"
        target.write_text("tf = [1, \n")
        args = ("run", "sph-euler-1d", "--config", target, "-d", tmp_path / "other")
    else:
        target = sorted((run / "snapshots").glob("*.h5"))[-1]
        data = target.read_bytes()
        target.write_bytes(data[: len(data) // 2])
        args = ("post", run)
    r = sphvortex(*args)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2, r.stderr
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    assert target.name in lines[0], lines[0]
