"""Where a vortex-method step's time goes on each rank: exclusive wall time per function.

The cylinder state of ``bench_mpi.py`` (Re = 140, 300 panels, Δt = 0.05, a fixed
vortex count reached as in ``bench_vm_cylinder.py``) is stepped ``--steps``
times after a warm-up step. The functions listed in ``TIMED`` are wrapped with
timers that exclude the time of nested timed calls, so the columns add up to
the step. Run it once serially and once under ``mpiexec -n 2``: a split piece
should take half its serial time on each rank; what takes as long as serially
is replicated, and ``MPIComm.allgather_rows`` is the gathers (transfer plus
waiting for the slower rank).

Usage::

    python benchmarks/profile_vm_ranks.py [--n 60000] [--steps 10] [--json out.json]
    mpiexec -n 2 python benchmarks/profile_vm_ranks.py ...

Prints ms per step and calls per step, one column per rank.
"""

from __future__ import annotations

import argparse
import collections
import functools
import json
import sys
import time
from pathlib import Path

HERE = Path(__file__).parent

# (module path, attribute path) of the timed functions
TIMED = [
    ("sphvortex.vortex.fmm", "_Tree.__init__"),
    ("sphvortex.vortex.fmm", "_interaction_lists"),
    ("sphvortex.vortex.fmm", "biot_savart"),
    ("sphvortex.vortex.fmm", "BiotSavartFMM.__init__"),
    ("sphvortex.vortex.fmm", "BiotSavartFMM.plan"),
    ("sphvortex.vortex.fmm", "BiotSavartFMM._share"),
    ("sphvortex.vortex.fmm", "BiotSavartFMM.evaluate"),
    ("sphvortex.vortex.panels", "Panels.induced_velocity"),
    ("sphvortex.vortex.panels", "Panels.target_cost"),
    ("sphvortex.vortex.panels", "Panels.solve"),
    ("sphvortex.vortex.panels", "Panels.nearest"),
    ("sphvortex.vortex.diffusion", "LambOseenGrid.diffuse"),
    ("sphvortex.vortex.diffusion", "LambOseenGrid.classify"),
    ("sphvortex.vortex.diffusion", "LambOseenGrid._cartesian"),
    ("sphvortex.vortex.diffusion", "LambOseenGrid._band"),
    ("sphvortex.vortex.scheme", "VortexMethod.step"),
    ("sphvortex.vortex.scheme", "VortexMethod._rk4"),
    ("sphvortex.vortex.scheme", "VortexMethod.velocity"),
    ("sphvortex.vortex.scheme", "VortexMethod._solve"),
    ("sphvortex.vortex.scheme", "VortexMethod.wall_slip_velocity"),
    ("sphvortex.vortex.scheme", "VortexMethod._update_loads"),
    ("sphvortex.vortex.scheme", "VortexMethod._impulse"),
    ("sphvortex.vortex.scheme", "VortexMethod._wall_vorticity"),
    ("sphvortex.core.parallel", "MPIComm.allgather_rows"),
]


class ExclusiveTimers:
    """Wall time of wrapped functions, each without the time of the timed calls inside it."""

    def __init__(self):
        self.seconds = collections.defaultdict(float)
        self.calls = collections.Counter()
        self.on = False
        self._inner = []

    def wrap(self, owner, name: str, label: str) -> None:
        f = getattr(owner, name)

        @functools.wraps(f)
        def timed(*a, **k):
            if not self.on:
                return f(*a, **k)
            t0 = time.perf_counter()
            self._inner.append(0.0)
            try:
                return f(*a, **k)
            finally:
                dt = time.perf_counter() - t0
                self.seconds[label] += dt - self._inner.pop()
                self.calls[label] += 1
                if self._inner:
                    self._inner[-1] += dt

        setattr(owner, name, timed)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--n", type=int, default=60000, help="vortex count N")
    ap.add_argument("--max-run", type=int, default=30000, help="largest N reached by running")
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--cache", default=str(HERE / ".vm_states"))
    ap.add_argument("--json", help="write the table here (rank 0)")
    args = ap.parse_args(argv)

    import importlib

    sys.path.insert(0, str(HERE))
    import bench_vm_cylinder as bvm

    from sphvortex.core.parallel import world

    timers = ExclusiveTimers()
    for module, path in TIMED:
        owner = importlib.import_module(module)
        *outer, name = path.split(".")
        for part in outer:
            owner = getattr(owner, part)
        timers.wrap(owner, name, path)
    comm = world()
    model, dt, t, step = bvm.ranked_state(args.cache, args.n, args.max_run, comm)
    model.step(t, dt, step)  # warm-up: JIT caches, LU factorisation, lattices
    t, step = t + dt, step + 1
    timers.on = True
    w0 = time.perf_counter()
    for _ in range(args.steps):
        model.step(t, dt, step)
        t, step = t + dt, step + 1
    wall = (time.perf_counter() - w0) / args.steps
    per_step = 1.0 / args.steps
    mine = {k: [1e3 * v * per_step, timers.calls[k] * per_step] for k, v in timers.seconds.items()}
    ranks = comm.allgather(mine) if comm.size > 1 else [mine]
    walls = comm.allgather(wall) if comm.size > 1 else [wall]
    if not comm.root:
        return 0
    print(f"{model.n_particles} vortices at the end, {comm.size} rank(s), "
          f"{1e3 * max(walls):.1f} ms per step")  # fmt: skip
    print(" ".join(f"{'rank ' + str(r):>8}" for r in range(comm.size)), " calls  function")
    for k in sorted(ranks[0], key=lambda k: -ranks[0][k][0]):
        cols = " ".join(f"{r.get(k, [0.0])[0]:8.1f}" for r in ranks)
        print(f"{cols} {ranks[0][k][1]:6.1f}  {k}")
    if args.json:
        Path(args.json).write_text(json.dumps({"wall_ms": 1e3 * max(walls), "ranks": ranks}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
