"""Python entry point mirroring ``sphvortex run``."""

from __future__ import annotations

import logging
from pathlib import Path


def run(
    case: str,
    directory: str | Path | None = None,
    restart: str | Path | None = None,
    config: str | Path | None = None,
    progress: bool = False,
    post: bool = True,
    overwrite: bool = False,
    **params,
):
    """Run a registered case from Python; returns the :class:`~sphvortex.io.rundir.RunDir`.

    Parameters
    ----------
    case : str
        Registered case name (see ``sphvortex list``).
    directory : path, optional
        Run directory (default ``CASE_output``).
    restart : path or "latest", optional
        Continue from a checkpoint: the run directory is then the
        checkpoint's, and the physics its saved configuration's (a changed
        physical parameter is refused, see
        :data:`sphvortex.prepare.RESTART_MAY_CHANGE`).
    config : path, optional
        A TOML file of parameters (below ``params``, above the defaults).
    post : bool
        Write ``summary.json`` and the plots at the end.
    overwrite : bool
        Replace a run in ``directory`` (refused otherwise, as on the command
        line, so that no run is lost by accident).
    **params
        Case and run-control parameters, as on the command line (``tf=2.0``).

    Under ``mpiexec -n P`` every rank calls it alike; rank 0 writes the run
    directory (see :mod:`sphvortex.core.parallel`).
    """
    from .core.parallel import ranks_on_this_node, world
    from .io.rundir import RunDir
    from .prepare import prepare_run
    from .simulation import Simulation, announce_compiling, environment_threads, summarize

    prep = prepare_run(
        case, params, directory=directory, restart=restart, config=config, overwrite=overwrite
    )
    c, cfg, outdir = prep.case, prep.cfg, prep.outdir
    # under mpiexec every rank calls sv.run with the same arguments
    comm = world()
    environment_threads(cfg["threads"], ranks_on_this_node() if comm.size > 1 else 1)
    logging.getLogger("sphvortex").addHandler(logging.NullHandler())
    compiling = announce_compiling(cfg["method"], comm.root)
    model = c.build(cfg)
    model.comm = comm
    sim = Simulation(c, model, cfg, outdir, argv=["sv.run", case], compiling_since=compiling)
    if comm.size == 1:
        sim.run(restart=prep.checkpoint, progress=progress, changed=prep.changed)
    else:
        try:
            sim.run(restart=prep.checkpoint, progress=progress and comm.root, changed=prep.changed)
            comm.barrier()
        except BaseException as exc:  # one rank's failure must not leave the others waiting
            from .simulation import failure_message

            code, message = failure_message(exc)
            comm.abort(message.replace("sphvortex: ", f"sphvortex: rank {comm.rank}: ", 1), code)
    if post and comm.root:
        from .post.plots import diagnostics_plot

        run_dir = RunDir(outdir)
        diagnostics_plot(run_dir, c.time_unit)
        c.plot(run_dir)
        summarize(c, outdir)
    return RunDir(outdir)
