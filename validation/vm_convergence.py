"""Convergence of the impulsively started cylinder's drag over three resolutions.

Usage::

    python validation/vm_convergence.py [--re 1000] [--tf 1.0] [--root validation_runs]

The vortex method's diffusion grid is tied to the step (:math:`h \\propto
\\sqrt{\\nu\\Delta t}`), so a refinement halves the panel length and quarters
the step together, keeping :math:`h/\\Delta s` fixed: (100 panels, Δt = 0.04),
(200, 0.01), (400, 0.0025). At each comparison time the drag is formed from
the friction (a row's wall vorticity, at its time) and the pressure (a flux
over the step, centred half a step earlier, interpolated to the same time), and
the observed order in the panel length is
:math:`p = \\log_2(|C_1 - C_2| / |C_2 - C_3|)`. Prints a markdown table for
docs/validation.md. Each run's directory is kept: rerunning posts finished
runs without recomputing them.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

LEVELS = ((100, 0.04), (200, 0.01), (400, 0.0025))
TIMES = (0.2, 0.4, 0.6, 0.8, 1.0)
#: Times in the asymptotic range at these levels (at t = 1 the pressure part is
#: not monotone over them), where the order is checked.
CHECKED_TIMES = (0.2, 0.4, 0.6, 0.8)
#: The panel BIE is second order in the panel length and the diffusion first
#: order in dt, tied to ds^2: the drag converges at second order in ds. The
#: check allows a pre-asymptotic 0.5 below it and fails a first-order result.
MIN_ORDER = 1.5


def _read(path: Path) -> dict[str, np.ndarray]:
    d = np.genfromtxt(path / "diagnostics.csv", delimiter=",", names=True)
    return {k: d[k] for k in d.dtype.names}


def _drag_at(d: dict, t: float) -> tuple[float, float, float]:
    """Total, pressure and friction drag at ``t`` (pressure re-centred to row times)."""
    m = d["step"] > 0
    tr, dt = d["t"][m], d["dt"][m]
    f = float(np.interp(t, tr, d["cd_friction"][m]))
    p = float(np.interp(t, tr - 0.5 * dt, d["cd_pressure"][m]))
    return p + f, p, f


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--re", type=float, default=1000.0)
    ap.add_argument("--tf", type=float, default=1.0)
    ap.add_argument("--root", default="validation_runs")
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args(argv)
    root = Path(args.root)
    runs = []
    for n, dt in LEVELS:
        out = root / f"vm_convergence_re{args.re:g}_n{n}"
        cmd = [
            sys.executable, "-m", "sphvortex", "run", "impulsive-cylinder",
            "--re", f"{args.re:g}", "--resolution", str(n), "--dt", f"{dt:g}",
            "--tf", f"{args.tf:g}", "--threads", str(args.threads), "-d", str(out),
            "--no-progress", "-q",
        ]  # fmt: skip
        info = out / "run.json"
        state = json.loads(info.read_text()) if info.is_file() else {}
        if not state.get("completed"):
            if state:  # an unfinished run (e.g. cut off by the end of a session): resume it
                cmd = [*cmd[:5], "--restart", "latest", "-d", str(out), "--no-progress", "-q"]
            t0 = time.perf_counter()
            r = subprocess.run(cmd, check=False, stdout=subprocess.DEVNULL)
            print(f"# {' '.join(cmd[2:])}: {time.perf_counter() - t0:.0f} s", file=sys.stderr)
            if r.returncode != 0:
                print(f"vm_convergence: the run {out} failed", file=sys.stderr)
                return 1
        info = json.loads((out / "run.json").read_text())
        runs.append((n, dt, _read(out), info))
    print(f"Impulsive cylinder, Re = {args.re:g}: drag at three resolutions\n")
    head = "| t [D/U] | " + " | ".join(f"Cd (N={n}, Δt={dt:g})" for n, dt, *_ in runs)
    print(head + " | observed order p | Cd pressure p | Cd friction p |")
    print("|---" * (len(runs) + 4) + "|")
    failures = []
    for t in TIMES:
        if t > args.tf + 1e-12:
            continue
        vals = [_drag_at(d, t) for _, _, d, _ in runs]
        orders = []
        for k in range(3):
            c1, c2, c3 = (v[k] for v in vals)
            r = abs(c1 - c2) / abs(c2 - c3) if c2 != c3 else math.inf
            orders.append(math.log2(r) if r > 0 else math.nan)
        monotone = (vals[0][0] - vals[1][0]) * (vals[1][0] - vals[2][0]) > 0
        if t in CHECKED_TIMES and not (monotone and orders[0] >= MIN_ORDER):
            failures.append(f"t = {t:g}: order {orders[0]:.2f} (monotone: {monotone})")
        print(
            f"| {t:g} | "
            + " | ".join(f"{v[0]:.4f}" for v in vals)
            + " | "
            + " | ".join(f"{p:.2f}" for p in orders)
            + " |"
        )
    print()
    for n, dt, d, info in runs:
        print(
            f"- N = {n}, Δt = {dt:g}: {info.get('steps')} steps, {int(d['n_vortices'][-1])}"
            f" vortices at the end, wall {info.get('wall_time_s', float('nan')):.0f} s"
        )
    if failures:
        print(f"\nFAIL: drag order below {MIN_ORDER} or not monotone: " + "; ".join(failures))
        return 1
    print(f"\nPASS: the drag converges monotonically at order >= {MIN_ORDER} for t <= 0.8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
