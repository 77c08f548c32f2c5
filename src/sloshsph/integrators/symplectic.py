"""A symplectic predictor-corrector with two evaluations per step (docs/method.md §9, M14b).

The position-Verlet form of the symplectic scheme of DualSPHysics (Domínguez et al.
2022) and of Leimkuhler & Reich's kick-drift-kick family: a half step predicts the
midpoint state with the rates at the step's start, the rates at the midpoint advance the
velocities over the whole step, and the positions take the mean of the old and new
velocities. Second order, time-reversible without the dissipative terms, and stable on
the imaginary axis up to |lambda dt| <= 2 with two evaluations per step, where RK4 needs
four for 2 sqrt 2: per evaluation it allows 1.4 times RK4's step.

The state layout is the model's: (x, y, u, v, ln J) with rates (u, v, du/dt, dv/dt,
d ln J/dt), i.e. entries 0-1 are positions whose rates are entries 2-3.
"""

from __future__ import annotations

from .registry import Rates, State, register_integrator


@register_integrator("symplectic", stages=2, courant_limit=2.0, default_courant=0.5,
                     description="symplectic position-Verlet predictor-corrector, 2 evaluations per step")
def symplectic_step(rates: Rates, t: float, state: State, dt: float, k1: State) -> State:
    """One step of fixed dt; ``k1`` are the rates at (t, state)."""
    x, y, u, v, lj = state
    half = 0.5 * dt
    mid = (x + half * k1[0], y + half * k1[1], u + half * k1[2], v + half * k1[3],
           lj + half * k1[4])
    k2 = rates(t + half, mid)
    u1 = u + dt * k2[2]
    v1 = v + dt * k2[3]
    return (mid[0] + half * u1, mid[1] + half * v1, u1, v1, lj + dt * k2[4])
