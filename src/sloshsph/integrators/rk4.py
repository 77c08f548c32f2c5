"""Classical fourth-order Runge-Kutta (docs/method.md §9, M14)."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .registry import Rates, State, register_integrator


def _axpy(state: State, k: Sequence[np.ndarray], a: float) -> State:
    return tuple(s + a * d for s, d in zip(state, k))


@register_integrator("rk4", stages=4, courant_limit=2.8, default_courant=2.0,
                     description="classical 4th-order Runge-Kutta, 4 evaluations per step")
def rk4_step(rates: Rates, t: float, state: State, dt: float, k1: State) -> State:
    """One RK4 step of fixed dt; ``k1`` are the rates at (t, state)."""
    half = 0.5 * dt
    k2 = rates(t + half, _axpy(state, k1, half))
    k3 = rates(t + half, _axpy(state, k2, half))
    k4 = rates(t + dt, _axpy(state, k3, dt))
    sixth = dt / 6.0
    return tuple(s + sixth * (a + 2.0 * b + 2.0 * c + d)
                 for s, a, b, c, d in zip(state, k1, k2, k3, k4))
