"""The dynamic time step (docs/method.md §9, M14)."""

from __future__ import annotations

import math

# M14's limits are written for the reference Courant number 0.5 (Monaghan's 0.25 of the
# force limit and 0.125 of the viscous one); another Courant number scales all three
# alike, so that raising C lengthens the step whichever limit binds.
REFERENCE_COURANT = 0.5


def dynamic_time_step(*, h: float, c0: float, umax: float, amax: float, nu: float,
                      courant: float) -> float:
    """M14: dt = (C/0.5) min(0.5 h/(c0 + max|u|), 0.25 sqrt(h/max|a|), 0.125 h^2/nu)."""
    scale = courant / REFERENCE_COURANT
    dt = courant * h / (c0 + umax)
    if amax > 0.0:
        dt = min(dt, scale * 0.25 * math.sqrt(h / amax))
    if nu > 0.0:
        dt = min(dt, scale * 0.125 * h * h / nu)
    return dt
