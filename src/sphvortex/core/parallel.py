"""Ranks of a distributed run: MPI through mpi4py under ``mpiexec``, a serial stand-in otherwise.

A run started by ``mpiexec -n P sphvortex run ...`` gets one :class:`MPIComm`
per process from :func:`world`; a plain ``sphvortex run`` gets
:data:`SERIAL` and never imports mpi4py, so serial runs do not need it.
The launcher is recognised by the rank count it publishes (MPICH/Hydra:
``PMI_SIZE``; Open MPI: ``OMPI_COMM_WORLD_SIZE``; Slurm's srun:
``SLURM_STEP_NUM_TASKS``); a count of 1 is a serial run.

The models distribute *work*, not results: each rank computes a contiguous
share of the rows of a target-independent sum (velocities at vortices, kernel
sums at grid nodes) and :meth:`Comm.allgather_rows` assembles the full array
on every rank. Each row is computed by the same code in the same order
whichever rank owns it, so the assembled array is bitwise the serial one.

Shares come from :func:`partition`, a deterministic split of a weight array
into contiguous pieces, computed identically on every rank from replicated
data (no communication).

Within a rank the pair loops run on threads (numba's ``prange``);
:func:`prange_loop` compiles one such loop both threaded and serial, for
problems too small to wake the thread pool (:data:`SERIAL_PAIRS`).
"""

from __future__ import annotations

import os
import sys
import types

import numpy as np

from ..errors import ConfigError


class RankRows:
    """This rank's rows of an array split between ranks (first axis), for output.

    Models return their decomposed arrays wrapped in it
    (:func:`sphvortex.io.hdf5.write_ranked` writes each rank's rows to its
    own file and an index of them).

    Parameters
    ----------
    array : array_like
        The rows this rank owns; other ranks hold the rest.
    """

    __slots__ = ("array",)

    def __init__(self, array):
        self.array = np.asarray(array)


class SerialComm:
    """One rank: every collective is the identity."""

    size = 1
    rank = 0
    root = True

    def allgather_rows(self, block: np.ndarray, counts) -> np.ndarray:
        """The rows of all ranks in rank order (here: ``block`` itself)."""
        return block

    def allreduce_max(self, value: float) -> float:
        return value

    def allreduce_min(self, value: float) -> float:
        return value

    def allreduce_sum(self, value):
        return value

    def allgather(self, obj) -> list:
        """Every rank's ``obj`` in rank order (here: ``[obj]``)."""
        return [obj]

    def gather(self, obj) -> list | None:
        """Every rank's ``obj`` in rank order on rank 0, ``None`` elsewhere."""
        return [obj]

    def alltoall(self, objs: list) -> list:
        """``objs[q]`` goes to rank ``q``; returns what each rank sent here, in rank order."""
        return list(objs)

    def alltoall_rows(self, blocks: list, recv_rows) -> list:
        """:meth:`alltoall` of float64 ``(rows, width)`` blocks of one width, without pickling.

        ``recv_rows[q]`` is the number of rows rank ``q`` sends here.
        """
        return list(blocks)

    def bcast(self, obj):
        return obj

    def barrier(self) -> None:
        return None

    def abort(self, message: str, code: int = 1) -> None:
        """Print ``message`` and stop with status ``code``."""
        sys.stderr.write(message + "\n")
        raise SystemExit(code)

    def __repr__(self) -> str:
        return "SerialComm()"


#: largest gather (bytes of the assembled array) that goes through the node's shared
#: buffer; the buffer holds two of them. Larger ones use MPI_Allgatherv.
SHARED_GATHER_MAX_BYTES = 32 << 20


class _SharedRows:
    """A buffer every rank of one node maps, for :meth:`MPIComm.allgather_rows`.

    Each rank copies its block into its place and, after a barrier, every
    rank copies the whole array out: two copies where MPI's shared-memory
    Allgatherv makes three (through its cells), about twice as fast at the
    vortex method's 0.5-2 MB gathers on this machine. The buffer has two
    halves used in turn: a rank can write the next gather's rows only after
    the barrier of the one in between, which every rank reaches after
    copying out of this half.
    """

    def __init__(self, comm, half: int):
        from mpi4py import MPI

        self.comm = comm
        self.half = -(-half // 64) * 64
        self.win = MPI.Win.Allocate_shared(2 * self.half if comm.Get_rank() == 0 else 0, 1,
                                           comm=comm)  # fmt: skip
        buf, _ = self.win.Shared_query(0)
        self.bytes = np.frombuffer(buf, dtype=np.uint8)
        # a passive epoch open for the buffer's life; Sync orders the loads and stores
        self.win.Lock_all(MPI.MODE_NOCHECK)
        self.turn = 0

    def gather(self, block: np.ndarray, counts: np.ndarray, shape: tuple) -> np.ndarray:
        nbytes = int(np.prod(shape, dtype=np.int64)) * block.itemsize
        base = self.half * (self.turn % 2)
        self.turn += 1
        every = self.bytes[base : base + nbytes].view(block.dtype).reshape(shape)
        start = int(counts[: self.comm.Get_rank()].sum())
        every[start : start + block.shape[0]] = block
        self.win.Sync()
        self.comm.Barrier()
        self.win.Sync()
        return every.copy()

    def free(self) -> None:
        self.comm.Barrier()
        self.win.Unlock_all()
        self.win.Free()


class MPIComm:
    """Ranks of an MPI communicator (mpi4py)."""

    def __init__(self, comm):
        self.comm = comm
        self.size = comm.Get_size()
        self.rank = comm.Get_rank()
        self.root = self.rank == 0
        #: bytes this rank received from the others in :meth:`allgather_rows`
        self.bytes_received = 0
        # the node's shared gather buffer: None until the first gather, False when the
        # ranks are not all on one node. It is not freed at exit: MPI_Finalize releases
        # it, and a collective free at exit could wait for a rank that is gone
        self._shared = None

    def _shared_rows(self, nbytes: int):
        """The shared buffer, grown to gathers of ``nbytes``, or None (use Allgatherv).

        Every rank calls this with the same ``nbytes`` (the counts are known to
        all), so all take the same branch and the collective calls match.
        """
        if self._shared is False or not 0 < nbytes <= SHARED_GATHER_MAX_BYTES:
            return None
        if self._shared is None:
            from mpi4py import MPI

            node = self.comm.Split_type(MPI.COMM_TYPE_SHARED)
            if node.Get_size() != self.size:
                node.Free()
                self._shared = False
                return None
            self._node = node
        elif self._shared.half >= nbytes:
            return self._shared
        else:
            self._shared.free()
        # grown by doubling, so that a run settles on a buffer after a few gathers
        half = max(nbytes, 2 * self._shared.half if self._shared else 1 << 20)
        self._shared = _SharedRows(self._node, min(half, SHARED_GATHER_MAX_BYTES))
        return self._shared

    def allgather_rows(self, block: np.ndarray, counts) -> np.ndarray:
        """Concatenate every rank's ``block`` (``counts[r]`` rows on rank ``r``) on all ranks.

        The blocks must share dtype and trailing shape; the result has
        ``sum(counts)`` rows, rank 0's first.
        """
        from mpi4py import MPI

        block = np.ascontiguousarray(block)
        counts = np.asarray(counts, dtype=np.int64)
        if block.shape[0] != counts[self.rank]:
            raise RuntimeError(
                f"rank {self.rank}: block of {block.shape[0]} rows, partition says "
                f"{counts[self.rank]}"
            )
        row = int(np.prod(block.shape[1:], dtype=np.int64))
        shape = (int(counts.sum()), *block.shape[1:])
        shared = self._shared_rows(shape[0] * row * block.itemsize)
        if shared is not None:
            out = shared.gather(block, counts, shape)
        else:
            out = np.empty(shape, dtype=block.dtype)
            sizes = counts * row
            displs = np.concatenate([[0], np.cumsum(sizes)[:-1]])
            mpitype = MPI._typedict[block.dtype.char]
            self.comm.Allgatherv([block, mpitype], [out, sizes, displs, mpitype])
        self.bytes_received += (out.size - block.size) * out.itemsize
        return out

    def allreduce_max(self, value: float) -> float:
        from mpi4py import MPI

        return self.comm.allreduce(value, op=MPI.MAX)

    def allreduce_min(self, value: float) -> float:
        from mpi4py import MPI

        return self.comm.allreduce(value, op=MPI.MIN)

    def allreduce_sum(self, value):
        """Sum over the ranks; for integer counts (float sums would depend on the rank count)."""
        from mpi4py import MPI

        return self.comm.allreduce(value, op=MPI.SUM)

    def allgather(self, obj) -> list:
        return self.comm.allgather(obj)

    def gather(self, obj) -> list | None:
        return self.comm.gather(obj, root=0)

    def alltoall(self, objs: list) -> list:
        return self.comm.alltoall(objs)

    def alltoall_rows(self, blocks: list, recv_rows) -> list:
        from mpi4py import MPI

        width = blocks[0].shape[1]
        send = np.ascontiguousarray(np.concatenate(blocks), dtype=np.float64)
        scount = np.array([b.shape[0] * width for b in blocks], dtype=np.int64)
        rcount = np.asarray(recv_rows, dtype=np.int64) * width
        sdispl = np.concatenate([[0], np.cumsum(scount)[:-1]])
        rdispl = np.concatenate([[0], np.cumsum(rcount)[:-1]])
        recv = np.empty(int(rcount.sum()))
        self.comm.Alltoallv(
            [send, (scount, sdispl), MPI.DOUBLE], [recv, (rcount, rdispl), MPI.DOUBLE]
        )
        self.bytes_received += recv.nbytes
        return [recv[a : a + c].reshape(-1, width) for a, c in zip(rdispl, rcount, strict=True)]

    def bcast(self, obj):
        return self.comm.bcast(obj, root=0)

    def barrier(self) -> None:
        self.comm.Barrier()

    def abort(self, message: str, code: int = 1) -> None:
        """Print ``message`` and take the whole job down with status ``code``.

        A rank that failed must not leave the others waiting in a collective.
        """
        sys.stderr.write(message + "\n")
        sys.stderr.flush()
        self.comm.Abort(code)

    def __repr__(self) -> str:
        return f"MPIComm(rank={self.rank}, size={self.size})"


SERIAL = SerialComm()
_world = None


# rank counts of the job as MPICH/Hydra, Open MPI and Slurm's srun publish them
_SIZE_VARS = ("PMI_SIZE", "OMPI_COMM_WORLD_SIZE", "SLURM_STEP_NUM_TASKS")
# ranks on this node
_LOCAL_VARS = ("MPI_LOCALNRANKS", "OMPI_COMM_WORLD_LOCAL_SIZE", "SLURM_STEP_TASKS_PER_NODE")


def _env_int(env, names) -> int | None:
    for var in names:
        v = env.get(var)
        if v is not None:
            try:
                # Slurm writes e.g. "4(x2)" for tasks per node
                return int(str(v).split("(")[0].split(",")[0])
            except ValueError:
                continue
    return None


def launched_by_mpi(environ=None) -> bool:
    """Whether an MPI launcher started this process as one of several ranks."""
    env = os.environ if environ is None else environ
    size = _env_int(env, _SIZE_VARS)
    return size is not None and size > 1


def ranks_on_this_node(environ=None) -> int:
    """Ranks sharing this machine (the launcher's count; all ranks if it gives none)."""
    env = os.environ if environ is None else environ
    local = _env_int(env, _LOCAL_VARS)
    if local is not None and local >= 1:
        return local
    return world().size


def world():
    """The communicator of this run: :data:`SERIAL`, or MPI's world under ``mpiexec -n P``.

    Raises
    ------
    ConfigError
        Started by ``mpiexec`` with several ranks but mpi4py is not installed.
    """
    global _world
    if _world is not None:
        return _world
    if not launched_by_mpi():
        _world = SERIAL
        return _world
    try:
        from mpi4py import MPI
    except ImportError:
        raise ConfigError(
            "mpiexec",
            "several ranks need mpi4py: pip install mpi4py mpich (or run without mpiexec)",
        ) from None
    comm = MPI.COMM_WORLD
    _world = MPIComm(comm) if comm.Get_size() > 1 else SERIAL
    return _world


def partition(weights, size: int) -> np.ndarray:
    r"""Boundaries ``b`` (``size + 1`` ints) of a contiguous split of ``weights``.

    Piece ``r`` is ``b[r]:b[r+1]``; piece ``r`` starts at the first index where
    the cumulative weight reaches :math:`r/P` of the total, so the pieces carry
    about equal weight. Deterministic: every rank computes the same split.
    """
    w = np.asarray(weights, dtype=np.float64)
    n = len(w)
    if size < 1:
        raise ValueError("size must be >= 1")
    if size == 1 or n == 0:
        return np.array([0] + [n] * size, dtype=np.int64)
    c = np.cumsum(w)
    total = c[-1]
    if not total > 0:
        cuts = np.linspace(0, n, size + 1).round().astype(np.int64)
        return cuts
    goals = total * np.arange(1, size) / size
    inner = np.searchsorted(c, goals, side="left") + 1
    b = np.concatenate([[0], np.minimum(inner, n), [n]]).astype(np.int64)
    return np.maximum.accumulate(b)


def rows_of(comm, n: int, weights=None) -> tuple[int, int, np.ndarray]:
    """This rank's share ``lo:hi`` of ``n`` rows and every rank's row count."""
    b = partition(np.ones(n) if weights is None else weights, comm.size)
    return int(b[comm.rank]), int(b[comm.rank + 1]), np.diff(b)


def map_rows(comm, fn, x: np.ndarray, weights=None) -> np.ndarray:
    """``fn(x)`` for a row-independent ``fn``, each rank computing a share of the rows.

    ``fn`` maps an ``(m, ...)`` array to an ``(m, ...)`` result row by row
    (the result of a row does not depend on the other rows), so the gathered
    result is bitwise ``fn(x)``. ``comm`` None is one rank.
    """
    if comm is None or comm.size == 1:
        return fn(x)
    lo, hi, counts = rows_of(comm, len(x), weights)
    return comm.allgather_rows(fn(x[lo:hi]), counts)


def map_range(comm, fn, n: int, weights=None) -> np.ndarray:
    """:func:`map_rows` over the row indices ``0 .. n-1``: ``fn(lo, hi)`` returns rows lo:hi.

    For sums whose rows are ranges of a shared array (tree nodes, panels, grid
    nodes); ``comm`` None is one rank.
    """
    if comm is None or comm.size == 1:
        return fn(0, n)
    lo, hi, counts = rows_of(comm, n, weights)
    return comm.allgather_rows(fn(lo, hi), counts)


# ---------------------------------------------------------------- threads

#: Up to this many candidate pairs (the sum of the squared group sizes of a
#: direct sum, N = 512 for one group) the mean-field pair loops run serially:
#: waking the thread pool costs tens of microseconds on an idle machine but
#: milliseconds on a loaded one, as much as the 2-10 ms these pairs take on
#: one core.
SERIAL_PAIRS = 262144


class PrangeLoop:
    """One numba loop over ``prange``, compiled threaded and serial.

    Calling it with ``parallel`` true runs :attr:`parallel` (``parallel=True``,
    inside ``numba.parallel_chunksize(chunksize)`` if one is given), else
    :attr:`serial` (``parallel=False``, where ``prange`` is ``range``). Both
    compile the same Python source with the same options otherwise, and
    without fastmath LLVM keeps the order of every floating-point operation,
    so they give the same bits; each iteration must write its own elements
    only (no reductions across iterations).

    Parameters
    ----------
    fn : function
        The loop, a plain Python function using ``numba.prange``.
    chunksize : int, optional
        Iterations per chunk of the dynamically scheduled threaded loop.

    Attributes
    ----------
    parallel, serial : numba dispatcher
        The two compilations, both ``cache=True``.
    """

    def __init__(self, fn, chunksize: int | None = None):
        import numba as nb

        self.__wrapped__ = fn
        self.__doc__ = fn.__doc__
        self.chunksize = chunksize
        self.parallel = nb.njit(cache=True, parallel=True)(fn)
        # numba's cache keys an entry on the function's file, qualified name and
        # bytecode, not on the compile options: the serial twin needs a name of
        # its own, or the two would load each other's machine code
        self.serial = nb.njit(cache=True)(_renamed(fn, "_serial"))

    def __call__(self, parallel: bool, *args):
        if not parallel:
            return self.serial(*args)
        if self.chunksize is None:
            return self.parallel(*args)
        import numba as nb

        with nb.parallel_chunksize(self.chunksize):
            return self.parallel(*args)

    def __repr__(self) -> str:
        return f"PrangeLoop({self.__wrapped__.__qualname__})"


def prange_loop(fn=None, *, chunksize: int | None = None):
    """Decorator: ``fn`` as a :class:`PrangeLoop`, called ``loop(parallel, *args)``."""
    if fn is None:
        return lambda f: PrangeLoop(f, chunksize)
    return PrangeLoop(fn, chunksize)


def _renamed(fn, suffix: str):
    """A copy of the function ``fn`` whose name and qualified name end in ``suffix``."""
    copy = types.FunctionType(
        fn.__code__, fn.__globals__, fn.__name__ + suffix, fn.__defaults__, fn.__closure__
    )
    copy.__qualname__ = fn.__qualname__ + suffix
    copy.__kwdefaults__ = fn.__kwdefaults__
    copy.__doc__ = fn.__doc__
    copy.__module__ = fn.__module__
    return copy
