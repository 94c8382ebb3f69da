"""What a case is: a physical problem, its parameters, references and figures of merit.

A case builds a :class:`~sphvortex.core.model.Model` for the requested method
and reads a finished run back to judge it. It never reaches into a scheme's
internals: the model's ``diagnostics()`` and ``snapshot()`` are the contract.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from ..config import Param
from ..registry import Registry

cases = Registry("case")


@dataclass
class Figure:
    """A figure of merit with its reference and tolerance.

    ``passed`` is ``|value - reference| <= tolerance`` (absolute), or relative
    to ``|reference|`` when ``relative`` is true. A band check uses
    ``reference`` as the centre and ``tolerance`` as the half-width.
    """

    name: str
    value: float
    reference: float
    tolerance: float
    relative: bool = False
    source: str = ""
    unit: str = ""

    @property
    def error(self) -> float:
        err = abs(self.value - self.reference)
        return err / abs(self.reference) if self.relative and self.reference != 0 else err

    @property
    def checked(self) -> bool:
        """Whether there is a reference to check against (NaN: none at these parameters)."""
        return math.isfinite(self.reference)

    @property
    def passed(self) -> bool:
        return bool(self.checked and math.isfinite(self.value) and self.error <= self.tolerance)

    def as_dict(self) -> dict:
        d = asdict(self)
        d["error"] = self.error
        d["checked"] = self.checked
        d["passed"] = self.passed
        return d


class Case:
    """Base class of a case.

    Class attributes
    ----------------
    name, description : str
        Registry name and the one-line description ``sphvortex list`` shows.
    runtime : str
        Expected wall time with the defaults on 2 cores, e.g. ``"~1 min"``.
    time_unit : str
        Unit of ``--tf``, ``--dt`` and ``--output-dt`` (e.g. ``"D/U"``).
    methods : tuple of str
        Solvers the case runs with; the first is the default of ``--method``.
    params : tuple of Param
        The case's own options.
    defaults : dict
        Run-control defaults (``tf``, ``cfl``, ``output_dt`` ...).
    """

    name = "case"
    description = ""
    runtime = ""
    time_unit = "dimensionless"
    methods: tuple[str, ...] = ("meanfield",)
    #: allowed ``--scheme`` values per method, the first being the default; a
    #: value may be a callable returning them (e.g. the names of a registry)
    schemes: dict = {}
    params: tuple[Param, ...] = ()
    defaults: dict = {}
    #: extra command-line options for the CI smoke test (a few steps at a tiny size)
    smoke_args: tuple[str, ...] = ()
    #: the smoke test's options for the other methods (default ``smoke_args``)
    smoke_args_by_method: dict = {}
    #: per method, defaults that replace ``defaults`` and the params' own when that
    #: method runs (unless the user set them), e.g. ``{"sph": {"dt": None}}``
    method_defaults: dict = {}
    #: per method, the case options only that method uses; setting one (to other
    #: than its default) for another method is a ConfigError
    method_params: dict = {}

    def scheme_choices(self, method: str) -> tuple[str, ...]:
        """The ``--scheme`` values this case accepts for ``method`` (first = default)."""
        allowed = self.schemes.get(method, ())
        return tuple(allowed() if callable(allowed) else allowed)

    def validate(self, cfg: dict) -> None:
        """Cross-parameter checks; raise :class:`ConfigError`."""

    def build(self, cfg: dict):
        """The model for the resolved configuration ``cfg``."""
        raise NotImplementedError

    def config_of(self, run) -> dict:
        """The resolved configuration of a run, every option present.

        ``config.toml`` cannot hold None (TOML has no null), so unset options
        are absent from it, as are options added after the run was made;
        both take their current default (None for an unset one), since
        :meth:`build` expects every key.
        """
        from ..config import run_params

        defaults = {p.name: p.default for p in (*run_params(self), *self.params)}
        return {**defaults, **run.config}

    def summary(self, run) -> list[Figure]:
        """Figures of merit of a run (``run`` is a :class:`sphvortex.io.rundir.RunDir`)."""
        return []

    def plot(self, run) -> list:
        """Write the case's plots into ``run.path / 'plots'``; return their paths."""
        return []
