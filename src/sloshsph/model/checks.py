"""What the watchdog checks of the particles after a step, as a few numbers: the
``ParticleChecks`` of a state, so that a model whose state lives elsewhere (the GPU's,
gpu/measure.py) sends these instead of its state. ``particle_checks`` is the CPU's, in
numpy, as the watchdog computed them from the state itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ParticleChecks:
    """One state's extremes and its worst particles (indices are slots, -1 for none).

    ``rho_min``, ``rho_max``: the density's extremes (kg/m^3); ``density_outside``: how
    many have rho/rho0 outside the watchdog's band, ``density_worst`` the one of those
    farthest from 1 (the first of equals); ``speed2_max`` the largest u^2 + v^2 (m^2/s^2),
    ``fastest`` its first particle; ``non_finite``: how many have a non-finite x, y, u,
    v or ln J, ``first_non_finite`` the first; ``outside``: how many lie farther than
    the watchdog's ``outside_distance`` outside the tank, ``outside_max`` (m) the
    farthest one's distance and ``farthest`` its first particle; ``set_a_fraction``:
    M5's set A's share at the last evaluation; ``n_ghost``: the last neighbourhood's
    ghost count (None before any)."""

    rho_min: float
    rho_max: float
    density_outside: int
    density_worst: int
    speed2_max: float
    fastest: int
    non_finite: int
    first_non_finite: int
    outside: int
    outside_max: float
    farthest: int
    set_a_fraction: float
    n_ghost: int | None


def particle_checks(state, rho0: float, band, outside_distance: float, length: float,
                    height: float, set_a: np.ndarray, n_ghost: int | None) -> ParticleChecks:
    """The checks of a ParticleState in a tank [0, length] x [0, height]: the density
    band ``band`` = (lo, hi) in rho0 (kg/m^3), ``outside_distance`` (m), M5's ``set_a``
    flags of the last evaluation."""
    s = state
    rho = s.density
    ratio = rho / rho0
    lo, hi = band
    bad = (ratio < lo) | (ratio > hi)
    n_bad = int(bad.sum())
    worst = int(np.argmax(np.where(bad, np.abs(ratio - 1.0), -1.0))) if n_bad else -1
    speed2 = s.u * s.u + s.v * s.v
    fastest = int(np.argmax(speed2))
    bad_values = np.zeros(s.n, dtype=bool)
    for a in s.arrays():
        bad_values |= ~np.isfinite(a)
    n_non_finite = int(bad_values.sum())
    dist = np.hypot(np.maximum(np.maximum(-s.x, s.x - length), 0.0),
                    np.maximum(np.maximum(-s.y, s.y - height), 0.0))
    farthest = int(np.argmax(dist))
    return ParticleChecks(
        rho_min=float(rho.min()), rho_max=float(rho.max()), density_outside=n_bad,
        density_worst=worst, speed2_max=float(speed2[fastest]), fastest=fastest,
        non_finite=n_non_finite,
        first_non_finite=int(np.flatnonzero(bad_values)[0]) if n_non_finite else -1,
        outside=int(np.sum(dist > outside_distance)), outside_max=float(dist[farthest]),
        farthest=farthest, set_a_fraction=float(set_a.mean()), n_ghost=n_ghost)
