"""A symplectic predictor-corrector with two evaluations per step (docs/method.md §9, M14b).

The position-Verlet form of the symplectic scheme of DualSPHysics (Domínguez et al.
2022) and of Leimkuhler & Reich's kick-drift-kick family: a half step predicts the
midpoint state with the rates at the step's start, the rates at the midpoint advance the
velocities over the whole step, and the positions take the mean of the old and new
velocities. Second order; for the position-velocity pair stable up to omega dt = 2.

Its limit in SPH is lower, and measured: the acoustic oscillation of the weakly
compressible fluid is between ln J and the velocity, and both take the midpoint rates
(the explicit midpoint rule, which has no stability interval on the imaginary axis:
|R(iy)|^2 = 1 + y^4/4). Only the delta-SPH diffusion and the viscosity damp it: on C47 it
ran at Courant 0.5 and went unstable at 0.8 (10 per depth) and 1.0 (6 per depth), hence
its limit and default 0.5 (docs/method.md §C7).

The state layout is the model's: (x, y, u, v, ln J) with rates (u, v, du/dt, dv/dt,
d ln J/dt), i.e. entries 0-1 are positions whose rates are entries 2-3.
"""

from __future__ import annotations

from .registry import Rates, State, register_integrator


@register_integrator("symplectic", stages=2, courant_limit=0.5, default_courant=0.5,
                     description="symplectic position-Verlet predictor-corrector, 2 evaluations per step (Courant <= 0.5, measured)")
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
