"""One time step of the depth-averaged schemes (docs/method.md §D, D8), compiled.

Heun's method, the two-stage strong-stability-preserving Runge-Kutta scheme (Shu & Osher
1988; Gottlieb, Shu & Tadmor 2001): U1 = U + dt R(U, t), U' = (U + U1 + dt R(U1, t + dt))/2,
each stage a convex combination of forward-Euler steps, so the positivity of one HLL
step carries over. The first stage's residual is evaluated before the step size is known
(its largest wave speed sets dt, D8), the second by ``finish_step``, which also
evaluates the next step's first stage at the new time (its frame is the same), so that a
step is one compiled call. The breaking flags (D7, ``off``) are updated at the start of
each first stage and hold for the step.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .breaking import GAMMA_OFF, GAMMA_ON, update_breaking
from .dispersion import add_dispersion
from .fluxes import cell_gravity, swe_residual

#: Courant number of D8, max|s| dt/dx: positivity of the MUSCL-HLL step needs 1/2
#: (Audusse, Bouchut, Bristeau, Klein & Perthame 2004, with the reconstruction's halving)
COURANT = 0.45


@nb.njit(cache=True, error_model="numpy")
def residual(h, q, dx, bx, by, omega, alpha, px, py, h_dry, dispersive, off, g, dh, dq):
    """R(U) of D1 (and D5 where ``dispersive``) into ``dh``, ``dq``; returns the largest
    wave speed."""
    smax = swe_residual(h, q, dx, bx, by, omega, alpha, px, py, h_dry, dh, dq)
    if dispersive:
        cell_gravity(h.size, dx, by, alpha, px, g)
        add_dispersion(h, q, g, dx, bx, omega, alpha, px, py, off, h_dry, dq)
    return smax


@nb.njit(cache=True, error_model="numpy")
def first_stage(h, q, dx, bx, by, omega, alpha, px, py, h_dry, dispersive, off, g, breaking,
                reach, h_min, dh, dq):
    """A step's first stage at its start: the breaking flags (D7, "sgn" only) from the
    state, then R(U) into ``dh``, ``dq``; returns the largest wave speed (D8)."""
    if dispersive:
        cell_gravity(h.size, dx, by, alpha, px, g)
        update_breaking(h, q, g, dx, reach, GAMMA_ON, GAMMA_OFF, breaking, off, h_min)
    return residual(h, q, dx, bx, by, omega, alpha, px, py, h_dry, dispersive, off, g, dh, dq)


@nb.njit(cache=True, error_model="numpy")
def finish_step(h, q, dh1, dq1, dt, dx, bx, by, omega, alpha, px, py, h_dry, dispersive,
                off, g, breaking, reach, h_min, dh_next, dq_next):
    """The second Heun stage at t + dt (its frame's numbers given), then the next step's
    ``first_stage`` at t + dt into ``dh_next``, ``dq_next``. Returns the new (h, q), new
    arrays, whether every value of both is finite, and the next step's wave speed."""
    n = h.size
    h1 = h + dt * dh1
    q1 = q + dt * dq1
    dh2 = np.empty(n)
    dq2 = np.empty(n)
    residual(h1, q1, dx, bx, by, omega, alpha, px, py, h_dry, dispersive, off, g, dh2, dq2)
    h_new = np.empty(n)
    q_new = np.empty(n)
    total = 0.0
    for i in range(n):
        h_new[i] = 0.5 * (h[i] + h1[i] + dt * dh2[i])
        q_new[i] = 0.5 * (q[i] + q1[i] + dt * dq2[i])
        total += abs(h_new[i]) + abs(q_new[i])  # inf or nan if any value is
    finite = np.isfinite(total)
    smax = np.nan
    if finite:
        smax = first_stage(h_new, q_new, dx, bx, by, omega, alpha, px, py, h_dry, dispersive,
                           off, g, breaking, reach, h_min, dh_next, dq_next)
    return h_new, q_new, finite, smax
