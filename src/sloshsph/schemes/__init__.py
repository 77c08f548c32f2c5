"""Right-hand-side schemes, selected by ``numerics.scheme`` from a registry.

Importing the package registers every scheme; add one by writing a module with a
``@register_scheme`` builder and importing it here.
"""

from . import csph  # noqa: F401  (registers "csph")
from .registry import get_scheme, names, register_scheme

__all__ = ["get_scheme", "names", "register_scheme"]
