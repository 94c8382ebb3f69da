"""Run under mpiexec: allgather_rows of several dtypes and shapes, through the node's shared
buffer and through MPI_Allgatherv (argv[1] = the largest shared gather, in bytes).

Every rank checks that it assembled the serial array bit for bit and that the result is
its own (writing into it does not change the next gather); exits non-zero otherwise.
"""

import sys

import numpy as np

import sphvortex.core.parallel as par

par.SHARED_GATHER_MAX_BYTES = int(sys.argv[1])
comm = par.world()
rng = np.random.default_rng(5)
cases = [
    (0, (), np.float64),
    (7, (2,), np.float64),
    (50000, (2,), np.float64),  # 0.8 MB: the buffer grows from 1 MB halves
    (3000, (24,), np.complex128),  # multipole rows, 1.15 MB: it grows again
    (100, (), np.int64),
    (40, (3,), np.bool_),
    (10, (), np.float64),
]
kept = []
for _rep in range(2):  # twice: both halves of the buffer, and every result kept intact
    for n, shape, dtype in cases:
        full = (rng.standard_normal((n, *shape)) * 10).astype(dtype)
        b = par.partition(np.ones(n), comm.size)
        out = comm.allgather_rows(full[b[comm.rank] : b[comm.rank + 1]], np.diff(b))
        assert out.dtype == full.dtype and out.shape == full.shape, (n, shape, dtype)
        assert np.array_equal(out, full), (n, shape, dtype)
        kept.append((out, full.copy()))
for out, ref in kept:
    assert np.array_equal(out, ref)
shared = comm._shared
print(f"rank {comm.rank}: ok, shared buffer {shared.half if shared else 0} bytes per half")
