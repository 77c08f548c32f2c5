"""A registry of interchangeable pieces, reached by name from the configuration.

Schemes (``numerics.scheme``) and integrators (``numerics.integrator``) each keep one;
a piece registers itself with a decorator where it is defined, and an unknown name is an
error that lists the registered ones.
"""

from __future__ import annotations

from typing import Any, Callable


class Registry:
    """Named entries of one kind (``kind`` names it in error messages)."""

    def __init__(self, kind: str):
        self.kind = kind
        self._entries: dict[str, Any] = {}

    def add(self, name: str, entry: Any) -> None:
        if name in self._entries:
            raise ValueError(f"{self.kind} {name!r} is registered twice")
        self._entries[name] = entry

    def decorator(self, name: str, wrap: Callable[[Any], Any] = lambda f: f):
        """A decorator registering ``wrap(f)`` under ``name`` and returning ``f``."""

        def add(f):
            self.add(name, wrap(f))
            return f

        return add

    def names(self) -> tuple[str, ...]:
        """The registered names, in registration order."""
        return tuple(self._entries)

    def get(self, name: str) -> Any:
        """The entry registered as ``name``; KeyError listing the registered ones."""
        try:
            return self._entries[name]
        except KeyError:
            raise KeyError(f"unknown {self.kind} {name!r}; registered: "
                           f"{', '.join(self.names())}") from None
