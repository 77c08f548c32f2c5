"""The depth-averaged state and its initial value (docs/method.md §D, D10).

``DepthState`` holds cell averages over N cells of width dx: depth ``h`` (m) and discharge
``q`` = h u (m^2/s), tank axes, and the breaking flags of D7.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .fluxes import cell_centres


@dataclass
class DepthState:
    """Cell averages: ``h`` (N,) depth (m), ``q`` (N,) discharge h u (m^2/s), ``breaking``
    (N,) bool flags (D7); ``x`` (N,) cell centres (m), ``dx`` (m), ``rho`` (kg/m^3)."""

    h: np.ndarray
    q: np.ndarray
    breaking: np.ndarray
    x: np.ndarray
    dx: float
    rho: float

    @property
    def n(self) -> int:
        """Number of cells."""
        return self.h.size

    @property
    def mass(self) -> np.ndarray:
        """kg/m, the liquid in each cell, rho h dx."""
        return self.rho * self.dx * self.h

    @property
    def u(self) -> np.ndarray:
        """m/s, depth-averaged velocity q/h (0 where dry)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.h > 0.0, self.q / np.where(self.h > 0.0, self.h, 1.0), 0.0)

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        return self.h, self.q


def initial_depth(cfg, derived, x_faces: np.ndarray, tilt: float) -> np.ndarray:
    """Cell averages of the initial depth between the faces ``x_faces`` (D10): the fill
    H + a cos(pi x/L), exactly averaged, level in the laboratory if the tank starts tilted
    by ``tilt`` (h = H - (x - L/2) tan(tilt), as model/initial.py), or the blocks' heights
    averaged over each cell."""
    L = cfg.tank.length
    x0, x1 = x_faces[:-1], x_faces[1:]
    dx = x1 - x0
    if cfg.tank.blocks:
        h = np.zeros(x0.size)
        for b in cfg.tank.blocks:
            (bx0, bx1), (by0, by1) = b.x, b.y
            overlap = np.clip(np.minimum(x1, bx1) - np.maximum(x0, bx0), 0.0, None)
            h += (by1 - by0) * overlap / dx
        return h
    H = cfg.tank.fill_depth
    a = cfg.initial.standing_wave_amplitude
    k = math.pi / L
    h = H + a * (np.sin(k * x1) - np.sin(k * x0)) / (k * dx)
    if tilt != 0.0:
        h = h - (0.5 * (x0 + x1) - 0.5 * L) * math.tan(tilt)
    return h


def initial_depth_state(cfg, derived, motion, cells: int) -> DepthState:
    """D10: depth from ``initial_depth``; velocity from ``motion.start`` at mid-depth
    (rest_in_lab: the tank-frame velocity of liquid at rest in the laboratory, M12c;
    rest_in_tank: zero), q = h u."""
    L = cfg.tank.length
    faces = np.linspace(0.0, L, cells + 1)
    x = cell_centres(L, cells)
    h = initial_depth(cfg, derived, faces, motion.angle(0.0))
    q = np.zeros(cells)
    if cfg.motion.kind != "none":
        u, _ = motion.initial_velocity(cfg.motion.start, x, 0.5 * h)
        q = h * np.asarray(u, dtype=float)
    return DepthState(h=h, q=q, breaking=np.zeros(cells, dtype=np.bool_), x=x, dx=L / cells,
                      rho=cfg.fluid.density)
