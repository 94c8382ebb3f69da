"""Strong scaling of distributed runs, 1 -> 2 MPI ranks on this machine.

Vortex method: the Re = 140 cylinder (300 panels, Δt = 0.05, the validated
setting) at a fixed vortex count N (``--n``, default 60000, about the count of
the developed wake), reached as in ``bench_vm_cylinder.py`` (the case run from
rest up to ``--max-run`` vortices, cached, then a synthetic Karman street).
Each configuration times ``--steps`` steps after a warm-up step, ``--reps``
times in fresh processes; the median wall time per step is reported:

- 1 rank x 1 thread (the reference), 1 rank x 2 threads, 2 ranks x 1 thread;
- parallel efficiency E = T(1 rank) / (2 T(2 ranks)) at one thread per rank;
- the bytes each rank receives per step (the gathers of the shared sums),
  from which docs/performance.md models larger rank counts.

Every configuration's state after the timed steps is compared with the serial
one: the distributed run is bitwise the serial run, so the check is equality.

SPH: Taylor-Green at ``--nx`` (default 200, 40k particles, delta-plus, RK4),
domain-decomposed in slabs; a timed step is ``model.step`` plus the
diagnostics row a run writes after every step. The state digest is taken from
the particles gathered on rank 0, by id.

Usage::

    python benchmarks/bench_mpi.py [--method vm|sph|both] [--n 60000] [--nx 200]
                                   [--steps 5] [--reps 3] [--json out.json]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).parent


def _mpiexec() -> str:
    b = Path(sys.executable).parent / "mpiexec"
    return str(b) if b.exists() else "mpiexec"


def sph_worker(args) -> int:
    import numpy as np

    import sphvortex as sv
    from sphvortex.config import resolve
    from sphvortex.core.parallel import world

    comm = world()
    case = sv.cases["taylor-green"]()
    model = case.build(resolve(case, {}, {"nx": args.nx}))
    model.comm = comm
    dt = model.stable_dt(0.0)
    t, step = 0.0, 1  # step 0 reorders; the timed steps do not

    def one():
        nonlocal t, step
        model.step(t, dt, step)
        t += dt
        step += 1
        model.diagnostics(t)

    one()  # warm-up: JIT caches, first neighbour lists
    comm.barrier()
    w0, c0 = time.perf_counter(), time.process_time()
    for _ in range(args.steps):
        one()
    comm.barrier()
    wall = (time.perf_counter() - w0) / args.steps
    row = {"n": model.n_particles, "steps": args.steps, "wall": wall,
           "cpu": (time.process_time() - c0) / args.steps,
           "decomposition": model.decomposition}  # fmt: skip
    rows = slice(None) if model._decomp is None else model._decomp.owned
    parts = comm.gather({k: model.state[k][rows] for k in ("id", "x", "u", "rho")})
    if comm.root:
        whole = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
        by_id = np.argsort(whole["id"])
        digest = hashlib.sha256()
        for k in ("x", "u", "rho"):
            digest.update(np.ascontiguousarray(whole[k][by_id]).tobytes())
        row["digest"] = digest.hexdigest()
        print("RESULT " + json.dumps(row), flush=True)
    return 0


def worker(args) -> int:
    if args.method == "sph":
        return sph_worker(args)
    # numba reads NUMBA_NUM_THREADS when it starts: the driver sets it per configuration
    sys.path.insert(0, str(HERE))
    import bench_vm_cylinder as bvm
    import numpy as np

    from sphvortex.core.parallel import world

    comm = world()
    model, dt, t, step = bvm.ranked_state(args.cache, args.n, args.max_run, comm)
    row = bvm.time_steps(model, dt, t, step, args.steps)
    row["bytes_per_step"] = getattr(comm, "bytes_received", 0) / (args.steps + 1)
    st = model.state
    digest = hashlib.sha256(np.ascontiguousarray(st["x"]).tobytes())
    digest.update(np.ascontiguousarray(st["gamma"]).tobytes())
    row["digest"] = digest.hexdigest()
    if comm.root:
        print("RESULT " + json.dumps(row), flush=True)
    return 0


def run_config(args, ranks: int, threads: int) -> dict:
    env = {**os.environ, "NUMBA_NUM_THREADS": str(threads), "OMP_NUM_THREADS": str(threads)}
    cmd = [sys.executable, __file__, "--worker", "--n", str(args.n), "--steps", str(args.steps),
           "--cache", args.cache, "--max-run", str(args.max_run), "--method", args.method,
           "--nx", str(args.nx)]  # fmt: skip
    if ranks > 1:
        cmd = [_mpiexec(), "-n", str(ranks), *cmd]
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, check=True).stdout
    line = [ln for ln in out.splitlines() if ln.startswith("RESULT ")][-1]
    return json.loads(line[len("RESULT ") :])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--method", choices=("vm", "sph", "both"), default="both")
    ap.add_argument("--n", type=int, default=60000, help="vortex count N")
    ap.add_argument("--nx", type=int, default=200, help="SPH Taylor-Green particles per side")
    ap.add_argument("--steps", type=int, default=5)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--max-run", type=int, default=30000, help="largest N reached by running")
    ap.add_argument("--cache", default=str(HERE / ".vm_states"))
    ap.add_argument("--json")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        return worker(args)
    methods = ("vm", "sph") if args.method == "both" else (args.method,)
    results, ok = {}, True
    for m in methods:
        res = scaling(argparse.Namespace(**{**vars(args), "method": m}))
        results[m] = res
        ok &= res["bitwise_equal"]
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1))
    return 0 if ok else 1


def scaling(args) -> dict:
    if args.method == "vm":
        # the cached state is made once, serially, before anything is timed
        run_config(argparse.Namespace(**{**vars(args), "steps": 1}), 1, 2)
    else:
        run_config(argparse.Namespace(**{**vars(args), "steps": 1}), 1, 1)  # JIT caches
    configs = [(1, 1), (1, 2), (2, 1)]
    rows = {c: [] for c in configs}
    load0 = os.getloadavg()
    for _ in range(args.reps):
        # interleaved, so that a change of machine load hits every configuration alike
        for c in configs:
            rows[c].append(run_config(args, *c))
    load1 = os.getloadavg()
    med = {c: statistics.median(r["wall"] for r in rows[c]) for c in configs}
    ref = rows[(1, 1)][0]["digest"]
    same = all(r["digest"] == ref for c in configs for r in rows[c])
    what = ("VM cylinder Re = 140, 300 panels, dt = 0.05" if args.method == "vm"
            else f"SPH Taylor-Green nx = {args.nx} (delta-plus, RK4)")  # fmt: skip
    print(f"{what}, N = {rows[(1, 1)][0]['n']}, "
          f"{args.steps} steps, median of {args.reps}; load average {load0[0]:.2f} -> "
          f"{load1[0]:.2f}")  # fmt: skip
    print(f"{'ranks x threads':>16} {'s/step':>8} {'speed-up':>9} {'MB in/step':>11}")
    for c in configs:
        mb = statistics.median(r.get("bytes_per_step", float("nan")) for r in rows[c]) / 1e6
        print(f"{c[0]:>7} x {c[1]:<6} {med[c]:8.3f} {med[(1, 1)] / med[c]:9.2f} {mb:11.2f}")
    eff = med[(1, 1)] / (2 * med[(2, 1)])
    # the machine's speed drifts during a run: the serial and 2-rank runs of one repeat
    # are neighbours in time, so their ratio cancels the drift that the medians keep
    paired = [a["wall"] / (2 * b["wall"]) for a, b in zip(rows[(1, 1)], rows[(2, 1)], strict=True)]
    print(f"parallel efficiency at 2 ranks: {eff:.1%} (medians); per repeat "
          f"{', '.join(f'{e:.0%}' for e in paired)}, median {statistics.median(paired):.1%}; "
          f"states bitwise equal: {same}")  # fmt: skip
    dec = rows[(2, 1)][0].get("decomposition")
    if dec:
        print(f"2 ranks: owned {dec['owned']}, halo rows {dec['halo']}, {dec['builds']} builds")
    return {
        "rows": {f"{a}x{b}": v for (a, b), v in rows.items()},
        "efficiency": eff,
        "efficiency_per_repeat": paired,
        "bitwise_equal": same,
        "load": [load0, load1],
        "time": time.ctime(),
    }


if __name__ == "__main__":
    sys.exit(main())
