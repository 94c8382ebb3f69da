"""The ``sphvortex`` command line.

``sphvortex list | run CASE | post DIR | plot DIR | report RUN | compare DIR... |
convert DIR --to vtk``.
Bad input exits with status 2 and one line naming the parameter; a run that
blows up exits with status 1 and keeps its last good checkpoint; an
interrupted run exits with 130 (SIGINT) or 143 (SIGTERM) after writing a
checkpoint.
"""

from __future__ import annotations

import argparse
import logging
import math
import os
import sys
from pathlib import Path

from ._version import __version__
from .config import Param, run_params
from .errors import ConfigError, SimulationError

_LEVELS = {
    "debug": logging.DEBUG,
    "info": logging.INFO,
    "warning": logging.WARNING,
    "error": logging.ERROR,
}


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (status 2) instead of a usage dump."""

    def error(self, message):
        # an unknown option: name the closest known one
        if message.startswith("unrecognized arguments:"):
            from .registry import did_you_mean

            first = message.split(":", 1)[1].split()[0]
            opts = [o for o in self._option_string_actions if o.startswith("--")]
            message += did_you_mean(first.split("=")[0], opts)
        raise ConfigError(self.prog, message)


def _all_cases():
    from . import cases as _  # noqa: F401  (registers the built-in cases)
    from .cases import cases

    return cases


def _case_parser(case) -> argparse.ArgumentParser:
    p = _Parser(
        prog=f"sphvortex run {case.name}",
        description=f"{case.description} Times (--tf, --dt, --output-dt) are in "
        f"{case.time_unit}. Expected runtime with defaults: {case.runtime}.",
        argument_default=argparse.SUPPRESS,
    )
    ctl = p.add_argument_group("run control")
    ctl.add_argument("-d", "--directory", help="output directory (default CASE_output)")
    ctl.add_argument("--config", help="TOML file of parameters (below flags, above defaults)")
    ctl.add_argument(
        "--restart",
        metavar="PATH|latest",
        help="continue from a checkpoint file, a run directory, or 'latest'",
    )
    ctl.add_argument(
        "--overwrite",
        action="store_true",
        help="replace the run in the output directory (completed or not)",
    )
    ctl.add_argument("-q", "--quiet", action="store_true", help="warnings only on the terminal")
    ctl.add_argument(
        "-v", "--verbose", metavar="LEVEL", help="terminal log level: " + ", ".join(_LEVELS)
    )
    ctl.add_argument("--no-progress", action="store_true", help="no progress bar on a terminal")
    _add_params(ctl, run_params(case))
    _add_params(p.add_argument_group(f"{case.name} options"), case.params)
    return p


def _add_params(group, params: list[Param] | tuple[Param, ...]):
    for prm in params:
        # a default of None means "set by the method or the case": its help says how
        default = "" if prm.default is None else f"default {prm.default}; "
        helptext = f"{prm.help} ({default}{prm.describe_range()})"
        if prm.type is bool:
            group.add_argument(
                prm.flag, dest=prm.name, action=argparse.BooleanOptionalAction, help=helptext
            )
        else:
            group.add_argument(prm.flag, dest=prm.name, metavar=prm.name.upper(), help=helptext)


def cmd_list(args) -> int:
    cases = _all_cases()
    width = max((len(n) for n in cases), default=4)
    wm = max((len(",".join(c.methods)) for c in cases.values()), default=7)
    print(f"{'case':<{width}}  {'methods':<{wm}}  description (expected runtime)")
    for name, cls in sorted(cases.items()):
        methods = ",".join(cls.methods)
        print(f"{name:<{width}}  {methods:<{wm}}  {cls.description} ({cls.runtime})")
    return 0


def cmd_run(argv: list[str]) -> int:
    from .core.parallel import ranks_on_this_node, world
    from .prepare import prepare_run
    from .simulation import (
        Simulation,
        announce_compiling,
        attach_run_log,
        environment_threads,
        setup_logging,
    )

    cases = _all_cases()
    if not argv or argv[0].startswith("-"):
        raise ConfigError("CASE", "missing; allowed: " + ", ".join(sorted(cases)))
    case = cases.get(argv[0], "CASE")()
    ns = vars(_case_parser(case).parse_args(argv[1:]))
    control = {
        k: ns.pop(k)
        for k in ("directory", "config", "restart", "overwrite", "quiet", "verbose", "no_progress")
        if k in ns
    }
    level = logging.WARNING if control.get("quiet") else logging.INFO
    if "verbose" in control:
        lv = str(control["verbose"]).lower()
        if lv not in _LEVELS:
            raise ConfigError("verbose", f"got {lv!r}; allowed: {', '.join(_LEVELS)}")
        level = _LEVELS[lv]
    prep = prepare_run(
        case.name,
        ns,
        directory=control.get("directory"),
        restart=control.get("restart"),
        config=control.get("config"),
        overwrite=control.get("overwrite", False),
    )
    case, cfg, outdir = prep.case, prep.cfg, prep.outdir
    comm = world()
    tty = sys.stderr.isatty() and not control.get("no_progress") and comm.root
    environment_threads(cfg["threads"], ranks_on_this_node() if comm.size > 1 else 1)
    # rank 0 keeps run.log and the progress; the other ranks report warnings only.
    # The model is built before the run directory exists, so that a parameter only
    # the build can check leaves no directory behind; run.log gets its lines later.
    setup_logging(None, level if comm.root else logging.WARNING, tty, buffer=comm.root)
    log = logging.getLogger("sphvortex")
    # said before the build, which may already compile
    compiling = announce_compiling(cfg["method"], comm.root)
    model = case.build(cfg)
    model.comm = comm
    if comm.root:
        try:
            outdir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ConfigError("directory", f"cannot create {outdir}: {exc.strerror}") from None
        attach_run_log(outdir)
    log.info(
        "sphvortex %s: case %s, method %s -> %s",
        __version__,
        case.name,
        cfg["method"],
        outdir,
        extra={"file_only": True},
    )
    sim = Simulation(
        case, model, cfg, outdir, argv=["sphvortex", "run", *argv], compiling_since=compiling
    )
    sim.run(
        restart=prep.checkpoint,
        progress=tty and not control.get("quiet"),
        changed=prep.changed,
    )
    if not comm.root:
        return 0
    return _post(case, outdir, quiet=bool(control.get("quiet")))


def _post(case, outdir: Path, plots_only: bool = False, quiet: bool = False) -> int:
    """Plots and summary.json of a run, and their lines on the terminal.

    ``quiet``: only a failed figure and a failing verdict are printed.
    """
    from .cases.base import Figure
    from .io.rundir import RunDir
    from .post.plots import diagnostics_plot
    from .simulation import summarize

    run = RunDir(outdir)
    paths = [*diagnostics_plot(run, case.time_unit), *case.plot(run)]
    if not plots_only:
        summary = summarize(case, outdir)
        for d in summary["figures"]:
            f = Figure.from_dict(d)
            if not quiet or f.passed is False:
                print(f"  {f.line()}")
        if not quiet or summary["passed"] is False:
            print(f"  verdict: {summary['verdict']}")
        if not quiet:
            print(f"summary: {outdir / 'summary.json'}")
    if not quiet:
        for p in paths:
            if p is not None:
                print(f"plot: {p}")
    return 0


def _run_case(outdir: str):
    from .io.rundir import RunDir

    run = RunDir(outdir)
    return run, _all_cases().get(run.case_name, "case")()


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    from .core.parallel import launched_by_mpi

    if launched_by_mpi():
        return _main_ranks(argv)
    return _main_serial(argv)


def _main_serial(argv: list[str]) -> int:
    from .simulation import Interrupted

    try:
        return _main(argv)
    except BrokenPipeError:
        # output piped into e.g. `head`: the reader left, which is not an error
        # (stdout is pointed at devnull so the interpreter's final flush stays quiet)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except (
        ConfigError,
        SimulationError,
        Interrupted,
        KeyboardInterrupt,
        OSError,
        ArithmeticError,
    ) as exc:
        code, message = _failure(exc)
        print(message, file=sys.stderr)
        return code


def _main_ranks(argv: list[str]) -> int:
    """:func:`main` on one of several MPI ranks: no rank may leave the others waiting.

    Any failure ends the whole job (``MPI_Abort``) with the serial exit status.
    Input errors and blow-ups are usually raised by every rank alike (all
    ranks parse the same arguments and hold the same state): rank 0 reports
    at once and aborts, and the other ranks, which wait a moment before
    reporting, are ended silently. A failure on one rank other than 0 (its
    file system, its memory) is reported by that rank, prefixed ``rank R:``.
    """
    import time

    from .core.parallel import world

    try:
        comm = world()
    except ConfigError as exc:
        print(f"sphvortex: error: {exc}", file=sys.stderr)
        return 2
    if comm.size == 1:
        return _main_serial(argv)
    try:
        return _main(argv)
    except SystemExit:
        # argparse's --help and usage errors: the same on every rank
        raise
    except BaseException as exc:  # any failure must end the job, not hang it
        code, message = _failure(exc)
        if not comm.root:
            time.sleep(2.0)
            message = message.replace("sphvortex: ", f"sphvortex: rank {comm.rank}: ", 1)
        comm.abort(message, code)
        return code


def _failure(exc: BaseException) -> tuple[int, str]:
    from .simulation import failure_message

    return failure_message(exc)


def _main(argv: list[str]) -> int:
    top = _Parser(
        prog="sphvortex",
        description="SPH and vortex methods for fluids (Colagrossi, Graziani & Pulvirenti 2014).",
    )
    top.add_argument("--version", action="version", version=f"sphvortex {__version__}")
    sub = top.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.add_parser("list", help="list the cases with description and expected runtime")
    sub.add_parser(
        "run",
        help="run a case: sphvortex run CASE [options]; sphvortex run CASE --help lists them",
        add_help=False,
    )
    for name, hlp in (
        ("post", "recompute summary.json and plots of a run directory"),
        ("plot", "redraw the plots of a run directory"),
    ):
        sp = sub.add_parser(name, help=hlp)
        sp.add_argument("dir", metavar="DIR")
    sp = sub.add_parser(
        "report",
        help="write one self-contained report.html of a run directory: verdict, figures "
        "with their kinds, plots, configuration, versions and the commands that reproduce it",
    )
    sp.add_argument("run", metavar="RUN", help="a run directory holding summary.json")
    sp.add_argument(
        "-o", "--output", metavar="FILE", help="the HTML file (default RUN/report.html)"
    )
    sp.add_argument("--overwrite", action="store_true", help="replace an existing FILE")
    sp = sub.add_parser(
        "compare",
        help="compare cylinder runs of different methods: loads, vorticity, wake, streakline, "
        "table (PNGs, report.md and report.html)",
    )
    sp.add_argument(
        "dirs", metavar="DIR", nargs="*", help="run directories of case cylinder (or give --re)"
    )
    sp.add_argument(
        "--re", type=float, help="run the study at this Re first (into OUTPUT/vm, OUTPUT/sph)"
    )
    sp.add_argument(
        "--study", default="quick", help="with --re: quick (minutes, the default) or paper"
    )
    sp.add_argument("-o", "--output", default="comparison", help="output directory")
    sp = sub.add_parser("convert", help="convert a run's snapshots")
    sp.add_argument("dir", metavar="DIR")
    sp.add_argument("--to", required=True, choices=["vtk"], help="output format")
    sp.add_argument(
        "--grid",
        metavar="X0,X1,Y0,Y1,NX,NY",
        help="also the flow fields (velocity, vorticity) on this rectilinear grid"
        " (write --grid=-1,... when X0 is negative)",
    )
    if argv and argv[0] == "run":
        return cmd_run(argv[1:])
    if not argv:
        top.print_help()
        return 2
    args = top.parse_args(argv)
    if args.command == "list":
        return cmd_list(args)
    if args.command in ("post", "plot"):
        run, case = _run_case(args.dir)
        return _post(case, run.path, plots_only=args.command == "plot")
    if args.command == "report":
        from .post.report import write_run_report

        print(f"report: {write_run_report(args.run, args.output, overwrite=args.overwrite)}")
        return 0
    if args.command == "compare":
        from .post.compare import compare, study_runs

        dirs = list(args.dirs)
        if args.re is not None:
            if dirs:
                raise ConfigError("re", "give either run directories or --re, not both")
            if not (math.isfinite(args.re) and args.re > 0):
                raise ConfigError("re", f"got {args.re}; allowed: a number > 0")
            for d, run_argv in study_runs(args.re, args.study, args.output):
                if run_argv:
                    print(f"compare: sphvortex run {' '.join(run_argv)}")
                    rc = cmd_run(run_argv)
                    if rc != 0:
                        return rc
                else:
                    print(f"compare: reusing the completed run {d}")
                dirs.append(str(d))
        elif not dirs:
            raise ConfigError("DIR", "give run directories of case cylinder, or --re RE")
        for p in compare(dirs, args.output):
            print(f"compare: {p}")
        return 0
    if args.command == "convert":
        from .io.vtk import convert_fields, convert_run, parse_grid

        run, case = _run_case(args.dir)
        grid = None if args.grid is None else parse_grid(args.grid)
        paths = convert_run(run)
        if grid is not None:
            paths += convert_fields(run, case.build(case.config_of(run)), grid)
        for p in paths:
            print(f"vtk: {p}")
        return 0
    top.print_help()
    return 2


if __name__ == "__main__":
    sys.exit(main())
