"""Distributed runs under ``mpiexec`` (marker ``parallel``): results equal to the serial run.

Each test starts ``mpiexec -n P`` as a subprocess (mpi4py and the ``mpich``
wheel come with the test extra) and compares what the ranks produced with a
serial run in this process, bit for bit.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import numpy as np
import pytest

from sphvortex.io.hdf5 import rank_files, read_snapshot
from sphvortex.io.rundir import RunDir

pytestmark = pytest.mark.parallel

pytest.importorskip("mpi4py", reason="the MPI tests need mpi4py (pip install mpi4py mpich)")

HERE = Path(__file__).parent / "mpi"
_BIN = Path(sys.executable).parent
MPIEXEC = str(_BIN / "mpiexec") if (_BIN / "mpiexec").exists() else shutil.which("mpiexec")
SPHVORTEX = [sys.executable, "-m", "sphvortex"]
SMALL_VM = ["cylinder", "--resolution", "48", "--re", "100", "--dt", "0.05", "--tf", "1"]


def _mpiexec(n: int, args: list[str], timeout: float = 300.0, env=None):
    assert MPIEXEC is not None, "mpi4py is installed but no mpiexec was found"
    e = {**os.environ, **(env or {})}
    # the ranks share this machine's cores: one thread each unless a test says otherwise
    e.setdefault("NUMBA_NUM_THREADS", "2")
    return subprocess.run(
        [MPIEXEC, "-n", str(n), *args], capture_output=True, text=True, timeout=timeout, env=e
    )


def _datasets(path: Path) -> tuple[dict, set]:
    """Every dataset of an HDF5 file by path, and the paths of the virtual ones."""
    out: dict = {}
    virtual: set = set()

    def walk(g, pre=""):
        for k, v in g.items():
            if isinstance(v, h5py.Dataset):
                out[pre + k] = v[()]
                if v.is_virtual:
                    virtual.add(pre + k)
            else:
                walk(v, pre + k + "/")

    with h5py.File(path, "r") as f:
        walk(f)
    return out, virtual


def _row_key(ds: dict, name: str) -> str:
    group = name.rpartition("/")[0]
    return next(f"{group}/{k}" for k in ("id", "index") if f"{group}/{k}" in ds)


def _same_files(a: Path, b: Path) -> bool:
    """Same datasets, bit for bit; rows split between ranks (virtual in ``a``) compared by id."""
    (da, virtual), (db, _) = _datasets(a), _datasets(b)
    if da.keys() != db.keys():
        return False
    for k in da:
        va, vb = da[k], db[k]
        if k in virtual:
            # each rank's rows follow one another: match them by particle id or node index
            key = _row_key(da, k)
            va, vb = va[np.argsort(da[key], kind="stable")], vb[np.argsort(db[key], kind="stable")]
        # NaN marks unset values (e.g. a buffer's state before its first step)
        if not np.array_equal(va, vb, equal_nan=np.asarray(va).dtype.kind == "f"):
            return False
    return True


def _same_runs(a: Path, b: Path) -> None:
    assert (a / "diagnostics.csv").read_bytes() == (b / "diagnostics.csv").read_bytes()
    for kind in ("snapshots", "checkpoints"):
        names = sorted(p.name for p in (b / kind).glob("*.h5"))
        assert names and names == sorted(p.name for p in (a / kind).glob("*.h5")), kind
        for name in names:
            assert _same_files(a / kind / name, b / kind / name), f"{kind}/{name}"


def _last(run: Path, kind: str) -> Path:
    return sorted((run / kind).glob("*.h5"))[-1]


@pytest.fixture(scope="module")
def serial_vm(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("serial") / "vm"
    subprocess.run(
        [*SPHVORTEX, "run", *SMALL_VM, "--threads", "1", "--no-progress", "-d", str(d)],
        check=True,
        capture_output=True,
    )
    return d


@pytest.mark.parametrize("ranks", [2, 3])
def test_fast_sum_on_ranks_is_the_serial_sum(tmp_path, ranks):
    # the same script without mpiexec is the serial reference
    serial, ranked = tmp_path / "serial.npz", tmp_path / "ranked.npz"
    subprocess.run([sys.executable, str(HERE / "fmm_ranks.py"), str(serial)], check=True)
    r = _mpiexec(ranks, [sys.executable, str(HERE / "fmm_ranks.py"), str(ranked)])
    assert r.returncode == 0, r.stderr
    a, b = np.load(serial), np.load(ranked)
    assert int(a["size"]) == 1 and int(b["size"]) == ranks
    for key in ("u_self", "u_targets", "u_direct"):
        assert np.array_equal(a[key], b[key]), key


@pytest.mark.parametrize("ranks", [2, 3])
@pytest.mark.parametrize("shared_max", [32 << 20, 0])
def test_gathered_rows_are_every_ranks_rows_in_order(ranks, shared_max):
    # shared_max 0: every gather through MPI_Allgatherv, none through the shared buffer
    r = _mpiexec(ranks, [sys.executable, str(HERE / "gather_rows.py"), str(shared_max)])
    assert r.returncode == 0, r.stderr
    halves = re.findall(r"shared buffer (\d+) bytes", r.stdout)
    assert len(halves) == ranks
    # grown by doubling from 1 MB halves to hold the 1.15 MB gather
    assert set(halves) == ({str(2 << 20)} if shared_max else {"0"})


@pytest.mark.parametrize("ranks", [2, 3])
def test_vortex_method_on_ranks_is_bitwise_serial(tmp_path, serial_vm, ranks):
    d = tmp_path / "vm"
    r = _mpiexec(ranks, [*SPHVORTEX, "run", *SMALL_VM, "--no-progress", "-d", str(d)])
    assert r.returncode == 0, r.stderr
    assert (d / "diagnostics.csv").read_bytes() == (serial_vm / "diagnostics.csv").read_bytes()
    for kind in ("snapshots", "checkpoints"):
        assert _same_files(_last(d, kind), _last(serial_vm, kind)), kind
    info = json.loads((d / "run.json").read_text())
    assert info["ranks"] == ranks and info["completed"]
    # --threads defaults to cores / ranks: NUMBA_NUM_THREADS = 2 here
    assert info["threads"] == max(1, 2 // ranks)
    # rank 0 alone writes the log: one "finished" line, not one per rank
    assert (d / "run.log").read_text().count("finished:") == 1


def test_restart_on_another_rank_count_continues_the_serial_run(tmp_path, serial_vm):
    d = tmp_path / "vm"
    r = _mpiexec(2, [*SPHVORTEX, "run", *SMALL_VM, "--max-steps", "9", "--no-progress",
                     "--checkpoint-every", "3", "-d", str(d)])  # fmt: skip
    assert r.returncode == 0, r.stderr
    r = _mpiexec(3, [*SPHVORTEX, "run", *SMALL_VM, "--restart", "latest", "--no-progress",
                     "-d", str(d)])  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert (d / "diagnostics.csv").read_bytes() == (serial_vm / "diagnostics.csv").read_bytes()
    assert _same_files(_last(d, "checkpoints"), _last(serial_vm, "checkpoints"))


# one case per kind of SPH boundary: periodic; ghost walls and a free surface;
# ghost walls, inflow and outflow buffers (particles created and removed)
SMALL_SPH = {
    "taylor-green": ["taylor-green", "--nx", "24", "--tf", "0.3"],
    "dam-break": ["dam-break", "--nx", "12", "--tf", "0.4"],
    "cylinder": ["cylinder", "--method", "sph", "--resolution", "8", "--tf", "1.0",
                 "--upstream", "2", "--downstream", "3", "--width", "4"],
}  # fmt: skip


@pytest.fixture(scope="module")
def serial_sph(tmp_path_factory) -> dict:
    base = tmp_path_factory.mktemp("serial_sph")
    out = {}
    for name, args in SMALL_SPH.items():
        out[name] = base / name
        subprocess.run(
            [*SPHVORTEX, "run", *args, "--threads", "1", "--no-progress", "-d", str(out[name])],
            check=True,
            capture_output=True,
        )
    return out


@pytest.mark.parametrize("case", list(SMALL_SPH))
# 3 ranks (uneven slabs) in the slow suite; the 3-rank VM and restart tests stay
@pytest.mark.parametrize("ranks", [2, pytest.param(3, marks=pytest.mark.slow)])
def test_sph_on_ranks_is_bitwise_serial(tmp_path, serial_sph, case, ranks):
    d = tmp_path / case
    r = _mpiexec(ranks, [*SPHVORTEX, "run", *SMALL_SPH[case], "--no-progress", "-d", str(d)])
    assert r.returncode == 0, r.stderr
    # every diagnostics row, snapshot and checkpoint, bit for bit
    _same_runs(d, serial_sph[case])
    info = json.loads((d / "run.json").read_text())
    dec = info["decomposition"]
    assert info["ranks"] == ranks and dec["ranks"] == ranks
    # the slabs hold every particle once, and the particles moved between them
    assert sum(dec["owned"]) == info["n_particles"]
    assert min(dec["owned"]) > 0 and dec["builds"] > 2


# the same rank count, and another (serial); a restart from 2 onto 3 ranks was
# tested in the same way and dropped to keep the suite within its time budget
# onto 1 rank (serial) in the slow suite: 17 s, to keep the default suite under 12 min
@pytest.mark.parametrize("ranks", [pytest.param(1, marks=pytest.mark.slow), 2])
def test_sph_restart_from_rank_files_continues_the_serial_run(tmp_path, serial_sph, ranks):
    d = tmp_path / "cyl"
    r = _mpiexec(2, [*SPHVORTEX, "run", *SMALL_SPH["cylinder"], "--max-steps", "40",
                     "--no-progress", "--checkpoint-every", "20", "-d", str(d)])  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert len(rank_files(_last(d, "checkpoints"))) == 2
    # mpiexec -n 1 is a serial run
    r = _mpiexec(ranks, [*SPHVORTEX, "run", *SMALL_SPH["cylinder"], "--restart", "latest",
                         "--no-progress", "-d", str(d)])  # fmt: skip
    assert r.returncode == 0, r.stderr
    ref = serial_sph["cylinder"]
    assert (d / "diagnostics.csv").read_bytes() == (ref / "diagnostics.csv").read_bytes()
    assert _same_files(_last(d, "checkpoints"), _last(ref, "checkpoints"))


def test_each_rank_writes_its_rows_and_the_index_reads_as_one_file(tmp_path, serial_sph):
    d = tmp_path / "cyl"
    r = _mpiexec(2, [*SPHVORTEX, "run", *SMALL_SPH["cylinder"], "--vtk", "--no-progress",
                     "-d", str(d)])  # fmt: skip
    assert r.returncode == 0, r.stderr
    run, ref = RunDir(d), RunDir(serial_sph["cylinder"])
    assert [p.name for p in run.snapshots()] == [p.name for p in ref.snapshots()]
    last = run.snapshots()[-1]
    parts = [read_snapshot(p)[1]["fluid"] for p in rank_files(last)]
    whole = run.read(last)[1]["fluid"]
    serial = ref.read(ref.snapshots()[-1])[1]["fluid"]
    # the index holds each rank's rows once, one after the other
    assert [len(p["id"]) for p in parts] == json.loads((d / "run.json").read_text())[
        "decomposition"]["owned"]  # fmt: skip
    assert np.array_equal(whole["id"], np.concatenate([p["id"] for p in parts]))
    assert np.array_equal(np.sort(whole["id"]), np.sort(serial["id"]))
    # ParaView: each rank's piece of the last time in the collection, every particle once
    pvd = ET.parse(d / "vtk" / "cylinder_fluid.pvd").getroot()
    t_last = max(float(e.get("timestep")) for e in pvd.iter("DataSet"))
    last_sets = [e for e in pvd.iter("DataSet") if float(e.get("timestep")) == t_last]
    assert sorted(e.get("part") for e in last_sets) == ["0", "1"]
    # the .vtu files end in raw binary data: read the header's point count as text
    headers = [(d / "vtk" / e.get("file")).read_text(errors="ignore") for e in last_sets]
    points = [int(re.search(r'NumberOfPoints="(\d+)"', h).group(1)) for h in headers]
    assert points == [len(p["id"]) for p in parts]
    # a rank file of another write (a crash between the rank files and the index)
    # is refused, and so is a lost one: never foreign rows or zeros in their place
    first = run.snapshots()[0]
    saved = rank_files(last)[0].read_bytes()
    rank_files(last)[0].write_bytes(rank_files(first)[0].read_bytes())
    # read as a one-line error naming the file (a ConfigError)
    with pytest.raises(ValueError, match="belongs to another write"):
        run.read(last)
    rank_files(last)[0].write_bytes(saved)
    rank_files(last)[1].unlink()
    with pytest.raises(ValueError, match=r"rank file ranks/cylinder_\d+\.r0001\.h5"):
        run.read(last)
    ck = _last(d, "checkpoints")
    rank_files(ck)[0].unlink()
    r = subprocess.run([*SPHVORTEX, "run", *SMALL_SPH["cylinder"], "--restart", str(ck),
                        "--tf", "2", "--no-progress", "-d", str(d)],
                       capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 2
    assert "restart" in r.stderr and "r0000.h5 is missing" in r.stderr


def test_a_failing_rank_ends_the_job_with_its_message(tmp_path):
    t0 = time.monotonic()
    r = _mpiexec(2, [sys.executable, str(HERE / "fail_one_rank.py")], timeout=120)
    assert time.monotonic() - t0 < 60
    assert r.returncode != 0
    assert "sphvortex: rank 1: error: RuntimeError: injected failure on rank 1" in r.stderr


def test_a_scheme_without_ranks_refuses_them(tmp_path):
    r = _mpiexec(2, [*SPHVORTEX, "run", "rankine-patch", "--tf", "0.01",
                     "--no-progress", "-d", str(tmp_path / "rp")])  # fmt: skip
    assert r.returncode == 2
    assert "mpiexec: scheme" in r.stderr and "runs on one rank only" in r.stderr


def test_serial_runs_do_not_import_mpi4py(tmp_path):
    code = (
        "import sys, sphvortex as sv; "
        f"sv.run('lamb-oseen', {str(tmp_path / 'lo')!r}, tf=0.2); "
        "assert 'mpi4py' not in sys.modules, 'serial run imported mpi4py'"
    )
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PMI", "OMPI", "PMIX"))}
    subprocess.run([sys.executable, "-c", code], check=True, env=env)


# ---- fault trials on 2 ranks: a kill -9 during a checkpoint write, then a restart ----

FAULT_SPH = ["taylor-green", "--nx", "24", "--tf", "0.3", "--checkpoint-every", "5"]


def _final_rows_and_state(run: Path):
    snap = _last(run, "snapshots")
    _, groups = read_snapshot(snap)
    order = np.argsort(groups["fluid"]["id"])
    return (run / "diagnostics.csv").read_text(), groups["fluid"]["x"][order], snap.name


@pytest.mark.slow
def test_kill_during_a_distributed_checkpoint_write_then_restart(tmp_path):
    """A rank killed at each stage of its checkpoint write: the restart ends bitwise as
    the uninterrupted 2-rank run (the previous checkpoint stays readable)."""
    from sphvortex.io.atomic import FAULT_STAGES

    ref = tmp_path / "ref"
    r = _mpiexec(2, [*SPHVORTEX, "run", *FAULT_SPH, "--no-progress", "-q", "-d", str(ref)])
    assert r.returncode == 0, r.stderr
    want = _final_rows_and_state(ref)
    survived = 0
    for stage in FAULT_STAGES:
        d = tmp_path / stage
        r = _mpiexec(
            2,
            [*SPHVORTEX, "run", *FAULT_SPH, "--no-progress", "-q", "-d", str(d)],
            env={"SPHVORTEX_FAULT": f"{stage}:4"},
        )
        assert r.returncode != 0, stage
        r = _mpiexec(
            2,
            [*SPHVORTEX, "run", "taylor-green", "--restart", "latest", "--no-progress", "-q",
             "-d", str(d)],
        )  # fmt: skip
        assert r.returncode == 0, (stage, r.stderr)
        got = _final_rows_and_state(d)
        assert got[0] == want[0] and np.array_equal(got[1], want[1]) and got[2] == want[2]
        survived += 1
    assert survived == len(FAULT_STAGES)
