"""The scheme registry: right-hand-side schemes register under a name that
``numerics.scheme`` selects (README, Configuration).

A registered entry is a builder ``build(cfg, derived, state) -> scheme`` that reads what it
needs from the validated configuration once. The scheme object it returns is what
``sloshsph.model.Model`` drives: ``rates(x, y, u, v, logj, body_force)``,
``begin_step()``, ``displacement_since_build(x, y)``, ``skin``, ``neighbourhood(...)``,
``surface_heights(xs, step)``, ``filtered_logj(...)``, ``set_a`` and ``last``.
"""

from __future__ import annotations

from typing import Any, Callable

Builder = Callable[[Any, Any, Any], Any]

_SCHEMES: dict[str, Builder] = {}


def register_scheme(name: str):
    """Decorator: register a scheme builder under ``name``."""

    def add(build: Builder) -> Builder:
        if name in _SCHEMES:
            raise ValueError(f"scheme {name!r} is registered twice")
        _SCHEMES[name] = build
        return build

    return add


def names() -> tuple[str, ...]:
    """The registered schemes' names, in registration order."""
    return tuple(_SCHEMES)


def get_scheme(name: str) -> Builder:
    """The builder registered as ``name``; KeyError listing the registered ones."""
    try:
        return _SCHEMES[name]
    except KeyError:
        raise KeyError(f"unknown scheme {name!r}; registered: {', '.join(names())}") from None
