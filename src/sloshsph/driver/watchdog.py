"""The watchdog: a default callback of every simulation (as a NaN checker is in
Oceananigans) that stops a run going unstable with a message saying what, when and
where, and keeps the running extremes reported in summary.json.

Its limits are the ``[watchdog]`` keys (README, Configuration): non-finite values, a
collapsing time step, particles beyond the wall safety net, too many wall crossings in
one step, a density outside a band, a speed near c0. A model without particles
(``has_particles`` False: the depth-averaged ones, docs/method.md §D) gets the first two:
its step against the still-water step, its cells named.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ..errors import SimulationError


@dataclass
class Diagnostics:
    """Running extremes reported in summary.json (and carried by checkpoints)."""

    max_u_over_c0: float = 0.0
    rho_min: float = math.inf
    rho_max: float = -math.inf
    reflected: int = 0
    wall_stops: int = 0
    set_a_fraction: float = 0.0
    min_dt: float = math.inf
    max_dt: float = 0.0
    n_ghost: int = 0
    forced_rebuilds: int = 0
    rebuilds: int = 0

    def as_dict(self) -> dict:
        return dict(max_u_over_c0=self.max_u_over_c0, density_min=self.rho_min,
                    density_max=self.rho_max, particles_reflected=self.reflected,
                    wall_contact_stops=self.wall_stops,
                    set_a_fraction=self.set_a_fraction, dt_min=self.min_dt, dt_max=self.max_dt,
                    ghosts_last=self.n_ghost, neighbour_rebuilds=self.rebuilds,
                    neighbour_rebuilds_forced=self.forced_rebuilds)

    def record(self) -> dict:
        """The fields by name, for a checkpoint (``Diagnostics(**record)`` rebuilds it)."""
        return asdict(self)


class Watchdog:
    """Callback after every step: checks the model's state against the ``[watchdog]``
    limits (raising SimulationError) and updates ``diagnostics``, from the few numbers of
    ``model.particle_checks()`` (a model on a GPU reduces them there)."""

    def __init__(self, diagnostics: Diagnostics | None = None):
        self.diagnostics = Diagnostics() if diagnostics is None else diagnostics

    def __call__(self, sim) -> None:
        model = sim.model
        report = model.last_step
        model.raise_non_finite()
        self._time_step(model, report)
        if model.has_particles:  # a depth-averaged model has none of these
            self._particles(model, report)
        d = self.diagnostics
        d.min_dt = min(d.min_dt, model.dt)
        d.max_dt = max(d.max_dt, model.dt)

    def _particles(self, model, report) -> None:
        """The particle checks (crossings, density band, speed near c0) and extremes, from
        the model's ``particle_checks`` (model/checks.py): the state itself is read only
        to name a failing particle."""
        checks = model.particle_checks()
        self._limits(model, report, checks)
        d = self.diagnostics
        d.reflected += report.mirrored
        d.wall_stops += report.stopped
        d.forced_rebuilds += int(report.forced_rebuild)
        d.rebuilds += report.rebuilds
        d.rho_min = min(d.rho_min, checks.rho_min)
        d.rho_max = max(d.rho_max, checks.rho_max)
        d.max_u_over_c0 = max(d.max_u_over_c0, report.umax / model.derived.c0)
        d.set_a_fraction = checks.set_a_fraction
        if checks.n_ghost is not None:
            d.n_ghost = checks.n_ghost

    @staticmethod
    def _fail(model, cause: str, i: int, text: str) -> None:
        where, position = model.locate(i)
        raise SimulationError(
            f"{text} at t = {model.t:.6g} s (step {model.steps}): {where}", cause=cause,
            t=model.t, step=model.steps, particle=i, position=position)

    def _time_step(self, model, report) -> None:
        """The step M14 chose fell below ``watchdog.dt_min_ratio`` of the acoustic one:
        accelerations have blown up somewhere."""
        ratio = model.cfg.watchdog.dt_min_ratio
        if report.dt_dynamic < ratio * report.dt_acoustic:
            self._fail(model, "time_step", int(np.argmax(np.abs(report.accel2))),
                       f"time step collapsed to {report.dt_dynamic:.3g} s (below "
                       f"watchdog.dt_min_ratio = {ratio:g} of the acoustic step "
                       f"{report.dt_acoustic:.3g} s; max|a| = {report.amax:.3g} m/s^2, "
                       f"max|u| = {report.umax:.3g} m/s at the step's start)")

    def _limits(self, model, report, checks) -> None:
        w = model.cfg.watchdog
        crossed = report.crossed
        if crossed is not None and crossed.any():
            # beyond the safety net: still outside after the mirror (crossed by more than
            # the tank), by more than watchdog.outside_distance (only a particle that
            # crossed can be outside: checks.outside counts them)
            if checks.outside:
                self._fail(model, "outside", checks.farthest,
                           f"{checks.outside} particle(s) outside the tank after the wall "
                           f"safety net, up to {checks.outside_max:.3g} m "
                           f"(watchdog.outside_distance = {w.outside_distance:g} m)")
            n = crossed.size
            if report.mirrored > w.reflected_fraction * n:
                self._fail(model, "reflected", int(np.flatnonzero(crossed)[0]),
                           f"{report.mirrored} of {n} particles crossed a wall in one step, "
                           f"more than watchdog.reflected_fraction = {w.reflected_fraction:g} "
                           f"of them; first")
        rho0 = model.cfg.fluid.density
        lo, hi = w.density_band
        if checks.density_outside:
            i = checks.density_worst
            rho = float(model.state.density[i])
            self._fail(model, "density", i,
                       f"density {rho:.6g} kg/m^3 = {rho / rho0:.4g} rho0 outside the watchdog "
                       f"band watchdog.density_band = [{lo:g}, {hi:g}] rho0 "
                       f"({checks.density_outside} particle(s))")
        speed = math.sqrt(checks.speed2_max)
        c0 = model.derived.c0
        if speed > w.max_speed_over_c0 * c0:
            self._fail(model, "speed", checks.fastest,
                       f"max|u|/c0 = {speed / c0:.3g} above watchdog."
                       f"max_speed_over_c0 = {w.max_speed_over_c0:g} (|u| = "
                       f"{speed:.3g} m/s, c0 = {c0:.3g} m/s)")
