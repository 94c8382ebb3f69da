"""Measured bands of the Taylor–Green errors: mean + 3σ over perturbed repeats.

Usage::

    python validation/tg_bands.py [--only SCHEME:NX ...] [--out CSV]

SPH has no error estimate for the Taylor–Green decay at a given resolution,
so the case's bands are measured: each (scheme, nx) is run R
times (at least 5, :data:`REPEATS`) with the lattice shifted by a random
fraction of a spacing (``--seed 1 .. R``: the same flow, sampled
differently), and the band of each error is the mean plus three standard
deviations of the repeats. A band holds at its measured ``nx`` only; at any
other ``nx`` the figures are unchecked. The CSV is written with its source
lines and each row's commit and date.
"""

from __future__ import annotations

import argparse
import math
import statistics
import tempfile
import time
from pathlib import Path

import sphvortex as sv
from sphvortex.io import runinfo

#: (scheme, nx) measured: the CI sizes (16, 24), the docs' 50 and the headline 100
SIZES = {
    "delta-plus": (16, 24, 50, 100),
    "delta": (16, 24, 50),
    "plain": (16, 24, 50),
}
#: repeats per nx: the errors' spread is heavy-tailed (delta-plus at nx = 16: mean + 3 sigma
#: is 1.8 % over 5 repeats, 3.9 % over 30), so the cheap sizes get many more than 5
REPEATS = {16: 30, 24: 30, 50: 10, 100: 5}


def errors(run) -> tuple[float, float, float]:
    """Decay, L1 and kinetic-energy errors at the run's last snapshot (the case's metrics)."""
    case = sv.cases["taylor-green"]()
    attrs, groups = run.read(run.snapshots()[-1])
    t = float(attrs["t"])
    decay, l1 = case.errors(groups["fluid"]["x"], groups["fluid"]["u"], t, 100.0)
    d = run.diagnostics()
    ke = d["kinetic_energy"][-1] / d["kinetic_energy"][0]
    return decay, l1, abs(ke / math.exp(-16.0 * math.pi**2 * t / 100.0) - 1.0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--only",
        nargs="*",
        default=None,
        metavar="SCHEME:NX",
        help="re-measure these only; the other rows of --out are kept",
    )
    ap.add_argument(
        "--out", default=str(Path(__file__).resolve().parent.parent / "src/sphvortex/data"
                             / "taylor_green_bands.csv"),
    )  # fmt: skip
    args = ap.parse_args(argv)
    full = runinfo.git_sha() or "unknown"
    sha = full[:12] + ("-dirty" if full.endswith("-dirty") else "")
    day = time.strftime("%Y-%m-%d")
    kept = {}
    if args.only is not None and Path(args.out).is_file():
        lines = [ln for ln in Path(args.out).read_text().splitlines() if not ln.startswith("#")]
        for ln in lines[1:]:
            f = ln.split(",")
            kept[(f[0], int(f[1]))] = f
    todo = [(sc, nx) for sc, sizes in SIZES.items() for nx in sizes]
    if args.only is not None:
        want = {(o.split(":")[0], int(o.split(":")[1])) for o in args.only}
        todo = [k for k in todo if k in want]
    rows = dict(kept)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        for scheme, nx in todo:
            samples = []
            for seed in range(1, REPEATS[nx] + 1):
                run = sv.run(
                    "taylor-green", Path(tmp) / f"{scheme}-{nx}-{seed}",
                    scheme=scheme, nx=nx, seed=seed, post=False,
                )  # fmt: skip
                samples.append(errors(run))
            cols = list(zip(*samples, strict=True))
            band = [statistics.fmean(c) + 3.0 * statistics.stdev(c) for c in cols]
            rows[(scheme, nx)] = [
                scheme, str(nx), str(REPEATS[nx]),
                *(f"{v:.6g}" for v in band), *(f"{max(c):.6g}" for c in cols), sha, day,
            ]  # fmt: skip
            print(
                f"{scheme:10s} nx={nx:4d} x{REPEATS[nx]}  decay {band[0]:.4g}  l1 {band[1]:.4g}"
                f"  ke {band[2]:.4g}  ({time.perf_counter() - t0:.0f} s)",
                flush=True,
            )
    lines = [
        "# Bands of the taylor-green case's errors at t = 1 (Re = 100, hex lattice, RK4, CFL 1.5,"
        " renormalized Gaussian, Mach 0.1, p0 = 0): mean + 3 standard deviations of",
        "# `repeats` perturbed runs (lattice shifted by a random fraction of a spacing,"
        " --seed 1..repeats) per scheme and nx;",
        "# measured by `python validation/tg_bands.py` (commit and date per row; first made "
        "2026-12-24); the *_max columns are the largest repeat.",
        "scheme,nx,repeats,decay_band,l1_band,ke_band,decay_max,l1_max,ke_max,commit,date",
    ]
    order = [k for k in ((sc, nx) for sc, sz in SIZES.items() for nx in sz) if k in rows]
    lines += [",".join(rows[k]) for k in order]
    Path(args.out).write_text("\n".join(lines) + "\n")
    print(f"wrote {args.out}")
    return 0 if all(math.isfinite(float(v)) for r in rows.values() for v in r[3:9]) else 1


if __name__ == "__main__":
    raise SystemExit(main())
