"""The scheme registry: right-hand-side schemes register under a name that
``numerics.scheme`` selects (README, Configuration).

A registered entry is a builder ``build(cfg, derived, state) -> scheme`` that reads what it
needs from the validated configuration once. The scheme object it returns is what
``sloshsph.model.Model`` drives: ``rates(x, y, u, v, logj, body_force)`` (body_force a physics.frame.Frame or a uniform (fx, fy)),
``begin_step()``, ``displacement_since_build(x, y)``, ``skin``, ``neighbourhood(...)``,
``surface_heights(xs, step)``, ``filtered_logj(...)``, ``set_a`` and ``last``.
"""

from __future__ import annotations

from typing import Any, Callable

from ..registry import Registry

Builder = Callable[[Any, Any, Any], Any]

_SCHEMES = Registry("scheme")

#: decorator: register a scheme builder under ``name``
register_scheme = _SCHEMES.decorator
names = _SCHEMES.names
get_scheme = _SCHEMES.get
