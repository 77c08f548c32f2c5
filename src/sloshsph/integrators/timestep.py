"""The dynamic time step (docs/method.md §9, M14)."""

from __future__ import annotations

import math


def dynamic_time_step(*, h: float, c0: float, umax: float, amax: float, nu: float,
                      courant: float) -> float:
    """M14: dt = min(C h/(c0 + max|u|), 0.25 sqrt(h/max|a|), 0.125 h^2/nu)."""
    dt = courant * h / (c0 + umax)
    if amax > 0.0:
        dt = min(dt, 0.25 * math.sqrt(h / amax))
    if nu > 0.0:
        dt = min(dt, 0.125 * h * h / nu)
    return dt
