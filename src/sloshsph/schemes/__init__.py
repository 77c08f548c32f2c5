"""Right-hand-side schemes, selected by ``numerics.scheme`` from a registry.

Importing the package registers every scheme; add one by writing a module with a
``@register_scheme`` builder and importing it here.
"""

from . import csph  # noqa: F401  (registers "csph")
from . import depth_averaged  # noqa: F401  (registers "swe" and "sgn")
from .registry import PARTICLES, family, get_scheme, names, names_of, register_scheme

__all__ = ["PARTICLES", "family", "get_scheme", "names", "names_of", "register_scheme"]
