"""Cost of one SPH particle-step: the cylinder in its channel against Taylor–Green.

The cylinder-study issue asks what the SPH cylinder's step costs per particle
against the periodic Taylor–Green box of the same scheme (``delta-plus``,
RK4): the cylinder adds the body-fitted ghosts, the wall pair list, the
inflow and outflow buffers and the loads (3-9) of every step. Both models
are built as their cases build them and stepped as a run steps them (stable
step times ``--cfl``, then the diagnostics row); the two are timed in turn,
``--repeats`` times, and the medians and the median of the paired ratios
are printed. Compilation is excluded (one untimed step each first).

Usage::

    python benchmarks/bench_sph_cylinder_cost.py [--resolution 10] [--width 12]
        [--nx 100] [--steps 30] [--repeats 5] [--threads 2]

The machine should be otherwise idle; the ratio, taken pair by pair, moves
less with the load than either time.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numba

import sphvortex as sv
from sphvortex.config import resolve


def _model(name: str, values: dict):
    case = sv.cases[name]()
    cfg = resolve(case, None, values)
    return case.build(cfg), float(cfg["cfl"])


def _steps(model, cfl: float, t: float, k0: int, n: int) -> float:
    for k in range(k0, k0 + n):
        dt = cfl * model.stable_dt(t)
        model.step(t, dt, k)
        t += dt
        model.diagnostics(t)
    return t


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--resolution", type=int, default=10, help="cylinder D/dx")
    ap.add_argument("--width", type=float, default=12.0, help="cylinder channel width [D]")
    ap.add_argument("--nx", type=int, default=100, help="Taylor-Green particles per side")
    ap.add_argument("--steps", type=int, default=30, help="steps per timed block")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args(argv)
    numba.set_num_threads(a.threads)
    runs = {
        "cylinder": _model(
            "cylinder",
            {"method": "sph", "re": 140.0, "resolution": a.resolution, "width": a.width},
        ),
        "taylor-green": _model("taylor-green", {"nx": a.nx, "scheme": "delta-plus"}),
    }
    clock = {name: [0.0, 0] for name in runs}
    for name, (model, cfl) in runs.items():
        clock[name] = [_steps(model, cfl, 0.0, 0, 1), 1]  # compiles
    cost = {name: [] for name in runs}
    for _ in range(a.repeats):
        for name, (model, cfl) in runs.items():
            n = model.n_particles
            t0 = time.perf_counter()
            clock[name][0] = _steps(model, cfl, clock[name][0], clock[name][1], a.steps)
            cost[name].append((time.perf_counter() - t0) / (a.steps * n) * 1e6)
            clock[name][1] += a.steps
    ratios = [c / t for c, t in zip(cost["cylinder"], cost["taylor-green"], strict=True)]
    print(f"threads {a.threads}, {a.steps} steps per block, {a.repeats} blocks each, in turn")
    for name, (model, _) in runs.items():
        c = cost[name]
        print(
            f"{name:13s} {model.n_particles:7d} particles: {statistics.median(c):6.2f} us per "
            f"particle-step (median; min {min(c):.2f}, max {max(c):.2f})"
        )
    print(f"cylinder / taylor-green per particle-step: {statistics.median(ratios):.2f} (median)")


if __name__ == "__main__":
    main()
