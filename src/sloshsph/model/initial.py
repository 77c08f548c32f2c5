"""Case set-up: the initial particle state and the tank motion from a configuration
(docs/method.md §8 and §10)."""

from __future__ import annotations

import numpy as np

from .particles import ParticleState, column_lattice, hydrostatic_state
from ..physics.motion import AtRest, Sway, initial_fluid_velocity


def tank_motion(cfg, derived):
    """The motion object of docs/method.md §8 (uniform body force M12)."""
    g = cfg.fluid.gravity
    if cfg.motion.kind == "none":
        return AtRest(gravity=g)
    return Sway(amplitude=cfg.motion.amplitude, omega=derived.omega, phase=cfg.motion.phase,
                ramp_time=cfg.motion.ramp_periods * derived.period, gravity=g)


def initial_state(cfg, derived, motion) -> ParticleState:
    """Lattice below the fill depth (optionally with a first-mode standing wave
    H + a cos(pi x/L)), or one lattice per rectangular block; hydrostatic pressure."""
    L = cfg.tank.length
    dx = derived.dx
    parts = []
    if cfg.tank.blocks:
        for b in cfg.tank.blocks:
            (x0, x1), (y0, y1) = b.x, b.y
            parts.append(column_lattice(x0, x1, lambda x, y1=y1: np.full_like(x, y1), dx, y0=y0))
    else:
        H = cfg.tank.fill_depth
        a = cfg.initial.standing_wave_amplitude
        parts.append(column_lattice(0.0, L, lambda x: H + a * np.cos(np.pi * x / L), dx))
    xs, ys, dvol, top = (np.concatenate(c) for c in zip(*parts))
    u0 = initial_fluid_velocity(motion, cfg.motion.start) if cfg.motion.kind != "none" else 0.0
    return hydrostatic_state(xs, ys, dvol, top, rho0=cfg.fluid.density, gravity=cfg.fluid.gravity,
                             c0=derived.c0, u0=u0)
