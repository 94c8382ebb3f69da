"""Exceptions that the command line turns into one-line messages."""

import math


class SphVortexError(Exception):
    """Base class of the package's own errors."""


class ConfigError(SphVortexError, ValueError):
    """Bad user input: names the parameter and what is allowed.

    The command line prints ``error: <message>`` and exits with status 2.
    """

    def __init__(self, parameter: str, message: str):
        self.parameter = parameter
        super().__init__(f"{parameter}: {message}")


class SimulationError(SphVortexError, RuntimeError):
    """A run that cannot go on (NaN, non-finite time step, particle loss)."""


def check_real(name: str, value, low: float = 0.0, high: float = math.inf, closed=False) -> float:
    """``value`` as a finite float inside (low, high), or [low, high] with ``closed``.

    Raises
    ------
    ConfigError
        Naming ``name`` and the allowed interval.
    """
    interval = f"[{low:g}, {high:g}]" if closed else f"({low:g}, {high:g})"
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ConfigError(name, f"got {value!r}; allowed: a number in {interval}") from None
    inside = (low <= x <= high) if closed else (low < x < high)
    if not (math.isfinite(x) and inside):
        raise ConfigError(name, f"got {value!r}; allowed: a number in {interval}")
    return x


def check_positive(name: str, value) -> float:
    """``value`` as a finite float > 0.

    Raises
    ------
    ConfigError
        Naming ``name``: "allowed: a finite number > 0".
    """
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ConfigError(name, f"got {value!r}; allowed: a finite number > 0") from None
    if not (math.isfinite(x) and x > 0.0):
        raise ConfigError(name, f"got {value!r}; allowed: a finite number > 0")
    return x


def check_int(name: str, value, low: int, high: int) -> int:
    """``value`` as an integer in [low, high] (a float only if it is a whole number).

    Raises
    ------
    ConfigError
        Naming ``name`` and the allowed interval.
    """
    try:
        k = int(value)
    except (TypeError, ValueError):
        raise ConfigError(name, f"got {value!r}; allowed: an integer in [{low}, {high}]") from None
    if k != value or not low <= k <= high:
        raise ConfigError(name, f"got {value!r}; allowed: an integer in [{low}, {high}]")
    return k


def first_line(exc: BaseException) -> str:
    """The first line of an exception's message (its type name when it has none)."""
    text = str(exc)
    return text.splitlines()[0] if text else type(exc).__name__
