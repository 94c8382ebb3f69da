"""Registries of pluggable pieces (kernels, integrators, cases, schemes...).

Tests parametrize over the registries, so a newly registered piece is tested
automatically.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from typing import Any

from .errors import ConfigError


def did_you_mean(word, choices) -> str:
    """``" (did you mean 'x'?)"`` for the closest of ``choices``, or ``""``."""
    import difflib

    if not isinstance(word, str):
        return ""
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


class Registry(Mapping):
    """A name -> object mapping with a decorator to add entries.

    Parameters
    ----------
    kind : str
        What the entries are (used in error messages), e.g. ``"kernel"``.
    """

    def __init__(self, kind: str):
        self.kind = kind
        self._items: dict[str, Any] = {}

    def register(self, name: str | None = None) -> Callable[[Any], Any]:
        """Decorator registering ``obj`` under ``name`` (default ``obj.name``)."""

        def deco(obj):
            key = name or getattr(obj, "name", None) or obj.__name__
            if key in self._items:
                raise ValueError(f"{self.kind} '{key}' registered twice")
            self._items[key] = obj
            return obj

        return deco

    def get(self, name: str, parameter: str | None = None):  # type: ignore[override]
        """Entry ``name``; a :class:`ConfigError` listing the choices otherwise."""
        try:
            return self._items[name]
        except (KeyError, TypeError):
            allowed = ", ".join(sorted(self._items))
            hint = did_you_mean(name, self._items)
            raise ConfigError(
                parameter or self.kind, f"unknown {self.kind} {name!r}{hint}; allowed: {allowed}"
            ) from None

    def __getitem__(self, name: str):
        return self._items[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __repr__(self) -> str:
        return f"Registry({self.kind!r}, {sorted(self._items)})"
