"""The body force of the non-inertial tank frame (docs/method.md §8, M12a-M12c).

A tank point at tank coordinates x sits in the laboratory at X = X_P(t) + R(theta)(x - p):
p is the pivot (tank coordinates), X_P its laboratory position, R the counter-clockwise
rotation by theta. In tank axes a fluid particle then feels, per unit mass (M12b),

    f_x = b_x + alpha r_y + 2 Omega v + Omega^2 r_x
    f_y = b_y - alpha r_x - 2 Omega u + Omega^2 r_y,      r = x - p,

gravity and the pivot's acceleration rotated into tank axes, b = R^T (g - X_P'') (M12a),
then the Euler, Coriolis and centrifugal terms (Omega = theta', alpha = theta''). ``Frame``
holds (b_x, b_y, Omega, alpha, p_x, p_y) at one instant, the motion's part; the compiled
functions lift it to particles. Without rotation (Omega = alpha = 0: sway, a tank at rest)
f = b exactly, the uniform force of M12.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np
from numba import types
from numba.extending import overload


class Kinematics(NamedTuple):
    """A rigid tank motion at one instant, in the laboratory: the angle theta (rad,
    counter-clockwise), its first and second derivatives, and the pivot's velocity and
    acceleration (m/s, m/s^2)."""

    theta: float = 0.0
    omega: float = 0.0
    alpha: float = 0.0
    vx: float = 0.0
    vy: float = 0.0
    ax: float = 0.0
    ay: float = 0.0


class Frame(NamedTuple):
    """The tank frame at one instant, what M12b needs: the uniform part (bx, by) (m/s^2,
    tank axes), the angular velocity omega (rad/s), angular acceleration alpha (rad/s^2)
    and the pivot (px, py) (m, tank coordinates)."""

    bx: float
    by: float
    omega: float = 0.0
    alpha: float = 0.0
    px: float = 0.0
    py: float = 0.0

    @property
    def uniform(self) -> bool:
        """True where f is the same everywhere (no rotation): f = (bx, by)."""
        return self.omega == 0.0 and self.alpha == 0.0


def as_frame(body_force) -> Frame:
    """A Frame from a Frame or from a uniform body force (fx, fy) (sway's M12)."""
    if isinstance(body_force, Frame):
        return body_force
    fx, fy = body_force
    return Frame(float(fx), float(fy))


def frame_at(k: Kinematics, gravity: float, pivot: tuple[float, float]) -> Frame:
    """M12a: b = R^T(theta) (g - X_P'') with g = (0, -gravity), and the rotation rates."""
    c = math.cos(k.theta)
    s = math.sin(k.theta)
    gy = gravity + k.ay  # -(g - X_P'')_y
    return Frame(-c * k.ax - s * gy, s * k.ax - c * gy, k.omega, k.alpha,
                 float(pivot[0]), float(pivot[1]))


def rest_in_lab_velocity(k: Kinematics, pivot: tuple[float, float], x, y):
    """M12c: tank-frame velocity of fluid at rest in the laboratory, at positions (x, y):
    u = -R^T X_P' - Omega z x r (arrays or floats)."""
    c = math.cos(k.theta)
    s = math.sin(k.theta)
    rx = x - pivot[0]
    ry = y - pivot[1]
    return -(c * k.vx + s * k.vy) + k.omega * ry, -(-s * k.vx + c * k.vy) - k.omega * rx


@nb.njit(cache=True)
def frame_force(bx, by, omega, alpha, px, py, x, y, u, v):
    """M12b at one point (x, y) moving at (u, v) in tank axes: (fx, fy) per unit mass.

    Without rotation it returns (bx, by) itself, so sway keeps its uniform force exactly."""
    if omega == 0.0 and alpha == 0.0:
        return bx, by
    rx = x - px
    ry = y - py
    w2 = omega * omega
    return (bx + alpha * ry + 2.0 * omega * v + w2 * rx,
            by - alpha * rx - 2.0 * omega * u + w2 * ry)


@nb.njit(cache=True)
def fill_body_force(bx, by, omega, alpha, px, py, x, y, u, v, fx, fy):
    """M12b for every particle: fx[i], fy[i] from positions and velocities (tank frame)."""
    for i in range(x.size):
        fx[i], fy[i] = frame_force(bx, by, omega, alpha, px, py, x[i], y[i], u[i], v[i])


def force_at(f, i):
    """Particle i's component of a body force: ``f[i]`` for a per-particle array (M12b),
    ``f`` itself for a uniform one (M12). Compiled code sees one or the other, so the
    uniform case is the plain scalar it always was (the same round-off)."""
    return f[i] if isinstance(f, np.ndarray) else f


@overload(force_at, inline="always")
def _force_at_compiled(f, i):
    if isinstance(f, types.Array):
        return lambda f, i: f[i]
    return lambda f, i: f
