"""Cost per step of the viscous vortex method (sphvortex.vortex.scheme) on the cylinder.

The model is the ``cylinder`` case (Re = 140, 300 panels, dt = 0.02 by default,
as ``sphvortex run cylinder --re 140``). For every vortex count N of
``--sizes`` it needs a state with about N vortices:

- it runs the case from t = 0 (or from the largest cached state below N)
  until the count reaches N, and caches that state in ``--cache`` (a pickle
  of ``checkpoint_state``), so later runs start at once;
- with ``--synthetic``, counts beyond ``--max-run`` are reached instead by
  appending a Karman street of Gaussian vortices on the diffusion lattice
  downstream of the largest run state (their circulation is added to the
  Kelvin bookkeeping, so the wall solution stays consistent). That is the
  wake the late stages of a run hold, at a fraction of the cost of running
  there.

It then times ``--steps`` steps (after one untimed warm-up step) and prints
wall and process CPU seconds per step (CPU over wall shows how much of the
``--threads`` threads the step used on a shared machine) with the split of
:attr:`VortexMethod.timings`:

- ``bie``: the boundary integral equation (3-15) (near-wall exact panel
  means, the LU solve; at the end of the step also the fast sum at the Gauss
  points, which within the RK4 stages comes with the velocity);
- ``velocity``: the fast Biot-Savart sum at vortices and Gauss points, plus
  the bound sheet's velocity at the vortices (panel treecode);
- ``diffusion``: the Stokes step (Lamb-Oseen grids);
- ``loads``: the two force routes;
- ``other``: the rest (RK4 bookkeeping, sheet release).

Usage::

    python benchmarks/bench_vm_cylinder.py [--sizes 10000,20000] [--steps 3]
        [--threads 2] [--synthetic --sizes 10000,50000,180000] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import pickle
import sys
import time
from pathlib import Path


def _threads_from_argv() -> str:
    if "--threads" in sys.argv:
        return sys.argv[sys.argv.index("--threads") + 1]
    return "2"


# numba reads this once, when it starts
os.environ.setdefault("NUMBA_NUM_THREADS", _threads_from_argv())

import numpy as np  # noqa: E402

from sphvortex.cases.cylinder import Cylinder  # noqa: E402
from sphvortex.config import resolve  # noqa: E402

COLUMNS = ("bie", "velocity", "diffusion", "loads")


def build(args):
    """The cylinder model of ``sphvortex run cylinder`` with the benchmark's options."""
    case = Cylinder()
    cfg = resolve(case, {}, {"re": args.re, "resolution": args.resolution, "dt": args.dt})
    return case.build(cfg), cfg["dt"]


def _key(args, n: int) -> Path:
    return Path(args.cache) / f"re{args.re:g}_p{args.resolution}_dt{args.dt:g}_n{n}.pkl"


def _cached(args) -> list[tuple[int, Path]]:
    pre = f"re{args.re:g}_p{args.resolution}_dt{args.dt:g}_n"
    out = []
    for p in Path(args.cache).glob(pre + "*.pkl"):
        try:
            out.append((int(p.stem[len(pre) :]), p))
        except ValueError:
            continue
    return sorted(out)


def state_with(args, n: int):
    """A model holding at least ``n`` vortices by running the case (cached), and its clock."""
    model, dt = build(args)
    t, step = 0.0, 0
    below = [(k, p) for k, p in _cached(args) if k <= n]
    if below:
        p = below[-1][1]
        with open(p, "rb") as f:
            d = pickle.load(f)
        model.restore_state(d["state"])
        t, step = d["t"], d["step"]
    t0 = time.perf_counter()
    while model.n_particles < n:
        model.step(t, dt, step)
        t += dt
        step += 1
        if step % 20 == 0:
            print(
                f"  warm-up: step {step}, t = {t:.2f}, N = {model.n_particles}, "
                f"{time.perf_counter() - t0:.0f} s",
                flush=True,
            )
    if not below or below[-1][0] != n:
        Path(args.cache).mkdir(parents=True, exist_ok=True)
        with open(_key(args, n), "wb") as f:
            pickle.dump({"t": t, "step": step, "state": model.checkpoint_state()}, f)
    return model, dt, t, step


def ranked_state(cache: str, n: int, max_run: int, comm):
    """The Re = 140 cylinder of the MPI benchmarks (300 panels, Δt = 0.05) at ``n`` vortices.

    Run up to ``max_run`` vortices (cached), the rest a synthetic wake, the
    model on ``comm``; every rank returns together. Returns ``model, dt, t, step``.
    """
    ns = argparse.Namespace(re=140.0, resolution=300, dt=0.05, cache=cache)
    model, dt, t, step = state_with(ns, min(n, max_run))
    add_wake(model, n)
    model.comm = comm
    comm.barrier()
    return model, dt, t, step


def add_wake(model, n: int) -> None:
    """Append a Karman street of lattice vortices until the model holds ``n``."""
    st = model.state
    h = model.h
    need = n - len(st["x"])
    if need <= 0:
        return
    # alternating Gaussian vortices of radius a, 0.6 D apart, from 2 D behind the body
    a = 0.25
    ring = np.arange(-3.0 * a, 3.0 * a + 0.5 * h, h)
    gx, gy = np.meshgrid(ring, ring)
    r2 = gx.ravel() ** 2 + gy.ravel() ** 2
    keep = r2 <= (3.0 * a) ** 2
    off = np.column_stack([gx.ravel()[keep], gy.ravel()[keep]])
    w = np.exp(-r2[keep] / a**2)
    w *= 1.0 / w.sum()
    xs, gs = [], []
    k = 0
    while sum(len(v) for v in xs) < need:
        sign = 1.0 if k % 2 == 0 else -1.0
        c = np.array([2.0 + 0.6 * k, 0.3 * sign])
        xs.append(c + off)
        gs.append(-sign * 1.2 * w)
        k += 1
    x = np.concatenate(xs)[:need]
    g = np.concatenate(gs)[:need]
    ids = model.next_id + np.arange(need, dtype=np.int64)
    model.state = {
        "x": np.ascontiguousarray(np.concatenate([st["x"], x])),
        "gamma": np.concatenate([st["gamma"], g]),
        "id": np.concatenate([st["id"], ids]),
        "area": np.concatenate([st["area"], np.full(need, h * h)]),
    }
    model.next_id += need
    # the added circulation enters Kelvin's condition like an initial one
    model.sc["initial_circulation"] += math.fsum(g)


def time_steps(model, dt, t, step, steps: int) -> dict:
    """Wall and CPU seconds per step and the substep split over ``steps`` steps."""
    model.step(t, dt, step)  # warm-up: JIT caches, LU factorisation, diffusion lattices
    t += dt
    step += 1
    for k in model.timings:
        model.timings[k] = 0.0
    n0 = model.n_particles
    w0, c0 = time.perf_counter(), time.process_time()
    for _ in range(steps):
        model.step(t, dt, step)
        t += dt
        step += 1
    wall = (time.perf_counter() - w0) / steps
    cpu = (time.process_time() - c0) / steps
    row = {"n": n0, "n_end": model.n_particles, "steps": steps, "wall": wall, "cpu": cpu}
    for k in COLUMNS:
        row[k] = model.timings[k] / steps
    row["other"] = wall - sum(row[k] for k in COLUMNS)
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--sizes", default="10000,20000", help="vortex counts N (comma separated)")
    ap.add_argument("--steps", type=int, default=3, help="timed steps per N")
    ap.add_argument("--threads", type=int, default=2, help="numba threads")
    ap.add_argument("--re", type=float, default=140.0)
    ap.add_argument("--resolution", type=int, default=300, help="panels on the cylinder")
    ap.add_argument("--dt", type=float, default=0.02)
    ap.add_argument("--cache", default=str(Path(__file__).parent / ".vm_states"))
    ap.add_argument(
        "--synthetic", action="store_true", help="reach N above --max-run with a synthetic wake"
    )
    ap.add_argument("--max-run", type=int, default=30000, help="largest N reached by running")
    ap.add_argument("--json", help="write the rows here")
    args = ap.parse_args(argv)
    sizes = [int(float(s)) for s in args.sizes.split(",")]
    rows = []
    for n in sizes:
        if args.synthetic and n > args.max_run:
            model, dt, t, step = state_with(args, args.max_run)
            add_wake(model, n)
        else:
            model, dt, t, step = state_with(args, n)
        print(f"N = {model.n_particles} at t = {t:.2f} (step {step}): timing {args.steps} steps")
        rows.append(time_steps(model, dt, t, step, args.steps))
    print()
    print(
        f"VM cylinder, Re = {args.re:g}, {args.resolution} panels, dt = {args.dt:g}, "
        f"{args.threads} threads; seconds per step"
    )
    head = f"{'N':>8} {'wall':>7} {'cpu':>7} " + " ".join(f"{c:>9}" for c in (*COLUMNS, "other"))
    print(head)
    for r in rows:
        print(
            f"{r['n']:>8d} {r['wall']:7.3f} {r['cpu']:7.3f} "
            + " ".join(f"{r[c]:9.3f}" for c in (*COLUMNS, "other"))
        )
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
