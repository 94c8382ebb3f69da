"""Run validation cases at their recorded sizes and print the markdown for docs/validation.md.

Usage::

    python validation/validate.py meanfield             # every run of one group
    python validation/validate.py meanfield --dry-run   # print the commands only
    python validation/validate.py vm                    # the vortex method (about 2 h)
    python validation/validate.py sph                   # SPH (about 1 h)
    python validation/validate.py cylinder              # Section 4 (hours: chain it)
    python validation/validate.py sph-bodies            # curved walls (about 1 h)

Each entry below is one ``sphvortex run`` command line; the script runs it,
then prints the command, the wall time and the case's figures of merit
(summary.json) as a markdown table, ready to paste into docs/validation.md.
The figures are recomputed from the run directory, so a run interrupted by
the end of a session can be continued with ``--restart latest`` and posted.
"""

from __future__ import annotations

import argparse
import json
import shlex
import subprocess
import sys
import time
from pathlib import Path

RUNS = {
    "meanfield": [
        "meanfield-convergence --n-levels 6 --seeds 96 --lattice-levels 6 --n-ref 4096"
        " --eps-levels 5",
        "vlasov",
        "sph-euler-1d",
        "kirchhoff-ellipse",
        "rankine-patch",
        "disk-vortex",
        "lamb-oseen-random",
    ],
    # the vortex method; the cylinders take about 30 min of CPU each on one core
    "vm": [
        "lamb-oseen",
        "vortex-pair --kind co",
        "vortex-pair --kind counter",
        "impulsive-cylinder",
        "impulsive-cylinder --re 550 --resolution 200 --dt 0.01 --tf 3.5 --threads 1",
        "impulsive-cylinder --re 3000 --resolution 400 --dt 0.01 --tf 3 --threads 1",
        "kirchhoff-ellipse --method vm",
        "cylinder --re 100 --threads 1",
        "cylinder --re 140 --threads 1",
        "cylinder --re 200 --threads 1",
    ],
    # SPH at the sizes quoted in docs/validation.md (about 1 h in all on 2 cores)
    "sph": [
        "taylor-green --nx 100 --scheme delta-plus",
        "taylor-green --nx 100 --scheme delta",
        "taylor-green --nx 100 --scheme plain",
        "hydrostatic --nx 20",
        "poiseuille --nx 20 --tf 6",
        "couette --nx 20 --tf 6",
        "dam-break --nx 20",
        "cavity --nx 30",
        "cavity --re 1000 --nx 60 --tf 40 --output-dt 5",
        "moving-cylinder --nr 16",
        "spin-up --resolution 40",
        "sph-channel-flow --nx 40",
        "sph-channel-flow --nx 20 --acoustics reflecting",
        "sph-acoustic-pulse --direction downstream",
        "sph-acoustic-pulse --direction upstream",
        "sph-acoustic-pulse --direction downstream --acoustics reflecting",
        "sph-acoustic-pulse --direction upstream --acoustics reflecting",
        "sph-packing",
    ],
    # SPH past curved bodies (body-fitted ghosts, packed fluid): the symmetric phase of the
    # Re = 140 cylinder, t in [6, 15], against the vortex method's (mpiexec -n 2 for the
    # VM run halves its 3 min); then validation/sph_body_experiments.py on the run
    # directories prints the table of docs/validation.md
    "sph-bodies": [
        "cylinder --method vm --re 140 --resolution 300 --dt 0.05 --start smooth "
        "--start-time 2 --kick 0 --tf 15",
        "cylinder --method sph --re 140 --resolution 10 --tf 15",
        "cylinder --method sph --re 140 --resolution 15 --tf 15",
        "cylinder --method sph --re 140 --resolution 20 --tf 15",
        "cylinder --method sph --re 140 --resolution 15 --tf 15 --ghosts lattice --fluid lattice",
        "cylinder --method sph --re 140 --resolution 15 --tf 15 --scheme delta",
        "spin-up --resolution 10",
        "spin-up --resolution 20",
        "spin-up --resolution 40",
        "spin-up --resolution 20 --ghosts lattice",
        "moving-cylinder --nr 4",
        "moving-cylinder --nr 8",
        "moving-cylinder --nr 16",
    ],
    # the cylinder study of Section 4 at Re = 140 (the VM about 40 min of one core; SPH
    # D/dx = 10, 15, 20 about 0.5, 1 and 3 h: chain the long ones with --restart latest,
    # on MPI ranks if available: mpiexec -n 2 continues a serial run bit for bit)
    "cylinder": [
        "cylinder --method vm --re 140 --resolution 300 --dt 0.05 --threads 1",
        "cylinder --method vm --re 100 --wake-cut 10 --tf 40 --threads 1",
        "cylinder --method vm --re 100 --wake-cut 10 --far-wake dropped --tf 40 --threads 1",
        "cylinder --method sph --re 140 --resolution 10 --threads 1",
        "cylinder --method sph --re 140 --resolution 15 --threads 1",
        "cylinder --method sph --re 140 --resolution 20 --threads 2",
    ],
}


def _markdown(command: str, outdir: Path, wall: float) -> str:
    summary = json.loads((outdir / "summary.json").read_text())
    info = json.loads((outdir / "run.json").read_text())
    lines = [
        f"`sphvortex run {command}`: {info.get('steps')} steps, "
        f"{info.get('n_particles')} particles, wall {wall:.0f} s on {info.get('threads')} threads",
        "",
        "| figure | value | reference | tolerance | passed | source |",
        "|---|---|---|---|---|---|",
    ]
    for f in summary["figures"]:
        tol = f"{f['tolerance']:g}{' rel' if f.get('relative') else ''}"
        ref = "" if f["reference"] is None else f"{f['reference']:.6g}"
        lines.append(
            f"| {f['name']} | {f['value']:.6g} | {ref} | {tol} | "
            f"{'yes' if f['passed'] else 'NO'} | {f.get('source', '')} |"
        )
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("group", choices=sorted(RUNS))
    ap.add_argument("--root", default="validation_runs", help="parent of the run directories")
    ap.add_argument("--dry-run", action="store_true")
    args = ap.parse_args(argv)
    root = Path(args.root)
    for k, command in enumerate(RUNS[args.group]):
        outdir = root / f"{args.group}_{k:02d}_{command.split()[0]}"
        full = ["sphvortex", "run", *shlex.split(command), "-d", str(outdir), "--no-progress"]
        # the interpreter running this script, so its environment's package is used
        argv = [sys.executable, "-m", *full]
        if args.dry_run:
            print(shlex.join(full))
            continue
        if not (outdir / "summary.json").is_file():
            t0 = time.perf_counter()
            subprocess.run([*argv, "--overwrite", "-q"], check=False, stdout=subprocess.DEVNULL)
            wall = time.perf_counter() - t0
        else:
            wall = json.loads((outdir / "run.json").read_text()).get("wall_time_s", 0.0)
        if (outdir / "summary.json").is_file():
            print(_markdown(command, outdir, wall))
        else:
            print(f"`{command}`: no summary.json (run failed; see {outdir}/run.log)\n")
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
