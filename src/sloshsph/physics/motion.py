"""Tank motion as a non-inertial body force in tank-fixed axes (docs/method.md §8, M12).

Sway x_T(t) = r(t) A sin(omega t + phase), with an optional smooth ramp
r(t) = (1 - cos(pi t/t_r))/2 for t < t_r, else 1. In the tank frame the walls are at rest
and each particle feels f = g - a_T = (-xdd_T, -g). Evaluated once per RK stage (it is
uniform in space, so plain Python suffices).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..constants import GRAVITY


@dataclass(frozen=True)
class Sway:
    """Harmonic sway of amplitude ``amplitude`` (m) and angular frequency ``omega`` (rad/s)."""

    amplitude: float
    omega: float
    phase: float = 0.0
    ramp_time: float = 0.0
    gravity: float = GRAVITY

    def _ramp(self, t: float) -> tuple[float, float, float]:
        """r, dr/dt, d2r/dt2 of the ramp."""
        tr = self.ramp_time
        if tr <= 0.0 or t >= tr:
            return 1.0, 0.0, 0.0
        if t <= 0.0:
            return 0.0, 0.0, 0.0
        a = math.pi / tr
        return 0.5 * (1.0 - math.cos(a * t)), 0.5 * a * math.sin(a * t), 0.5 * a * a * math.cos(a * t)

    def displacement(self, t: float) -> float:
        r, _, _ = self._ramp(t)
        return r * self.amplitude * math.sin(self.omega * t + self.phase)

    def velocity(self, t: float) -> float:
        r, dr, _ = self._ramp(t)
        s = math.sin(self.omega * t + self.phase)
        c = math.cos(self.omega * t + self.phase)
        return self.amplitude * (dr * s + r * self.omega * c)

    def acceleration(self, t: float) -> float:
        r, dr, ddr = self._ramp(t)
        w = self.omega
        s = math.sin(w * t + self.phase)
        c = math.cos(w * t + self.phase)
        return self.amplitude * (ddr * s + 2.0 * dr * w * c - r * w * w * s)

    def body_force(self, t: float) -> tuple[float, float]:
        """M12: f = g - a_T in tank axes; equals (A w^2 sin(wt + phase), -g) without ramp."""
        return -self.acceleration(t), -self.gravity


@dataclass(frozen=True)
class AtRest:
    """A tank that does not move: gravity only."""

    gravity: float = GRAVITY

    def displacement(self, t: float) -> float:
        return 0.0

    def velocity(self, t: float) -> float:
        return 0.0

    def acceleration(self, t: float) -> float:
        return 0.0

    def body_force(self, t: float) -> tuple[float, float]:
        return 0.0, -self.gravity


def initial_fluid_velocity(motion, start: str) -> float:
    """Tank-frame x-velocity of the fluid at t = 0 (docs/method.md §8).

    ``rest_in_lab``: the fluid is at rest in the laboratory while the tank already moves
    at x_T'(0) (impulsive start, as a mechanical system started at x = 0 would do), so
    u = -x_T'(0) = -A omega cos(phase). ``rest_in_tank``: u = 0, the impulse is hidden.
    """
    if start == "rest_in_lab":
        return -motion.velocity(0.0)
    if start == "rest_in_tank":
        return 0.0
    raise ValueError(f"unknown start convention {start!r}")
