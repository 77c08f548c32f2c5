"""The simulation driver: owns the time loop, the dynamic step and the output callbacks.

The scheme (``schemes.csph``) evaluates rates; the integrator advances one step; this
module decides the step size (M14), applies the spatial filter (METHOD.md section 6),
samples probes (M15) and writes the run folder. Output times are hit exactly: the step is
shortened to land on the next output time, so every file has a regular time axis.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numba
import numpy as np

from .initial import initial_state, tank_motion
from .integrators import INTEGRATORS, dynamic_time_step
from .physics.ghosts import reflect_into_tank
from .physics.kernels import get_kernel
from .schemes.csph import CSPH


class SimulationError(RuntimeError):
    """A run that went unstable; the message says what, when and where.

    The watchdog (``Simulation._check``) also sets ``cause`` (a short name: non_finite,
    outside, reflected, density, speed, time_step), ``t``, ``step``, ``particle`` (index)
    and ``position`` (x, y), which the runner saves to summary.json.
    """

    def __init__(self, message: str, *, cause: str | None = None, t: float | None = None,
                 step: int | None = None, particle: int | None = None,
                 position: tuple[float, float] | None = None):
        super().__init__(message)
        self.cause, self.t, self.step = cause, t, step
        self.particle, self.position = particle, position

    def __reduce__(self):  # keep the details across processes (sweeps on a cluster)
        return (_rebuild_simulation_error, (str(self), self.details()))

    def details(self) -> dict:
        return dict(cause=self.cause, t=self.t, step=self.step, particle=self.particle,
                    x=None if self.position is None else self.position[0],
                    y=None if self.position is None else self.position[1])


def _rebuild_simulation_error(message: str, details: dict) -> SimulationError:
    x, y = details.pop("x"), details.pop("y")
    return SimulationError(message, position=None if x is None else (x, y), **details)


@dataclass
class Diagnostics:
    """Running extremes reported in summary.json."""

    max_u_over_c0: float = 0.0
    rho_min: float = math.inf
    rho_max: float = -math.inf
    reflected: int = 0
    set_a_fraction: float = 0.0
    min_dt: float = math.inf
    max_dt: float = 0.0
    n_ghost: int = 0
    forced_rebuilds: int = 0

    def as_dict(self) -> dict:
        return dict(max_u_over_c0=self.max_u_over_c0, density_min=self.rho_min,
                    density_max=self.rho_max, particles_reflected=self.reflected,
                    set_a_fraction=self.set_a_fraction, dt_min=self.min_dt, dt_max=self.max_dt,
                    ghosts_last=self.n_ghost, neighbour_rebuilds_forced=self.forced_rebuilds)


@dataclass
class Schedule:
    """Regularly spaced output times k*interval (interval 0 = never)."""

    interval: float
    k: int = 0

    @property
    def next(self) -> float:
        return math.inf if self.interval <= 0 else self.k * self.interval

    def due(self, t: float, eps: float) -> bool:
        return self.interval > 0 and t >= self.next - eps


class Simulation:
    """A configured simulation: state, scheme, motion and the loop.

    ``callbacks`` are called as cb(sim) after every step; ``outputs`` (see ``run``) are
    objects with ``sample(sim)`` called at their own schedule.
    """

    def __init__(self, cfg):
        self.cfg = cfg
        self.derived = cfg.derived()
        d = self.derived
        if cfg.run.threads > 0:
            numba.set_num_threads(min(cfg.run.threads, numba.config.NUMBA_NUM_THREADS))
        self.motion = tank_motion(cfg, d)
        self.state = initial_state(cfg, d, self.motion)
        self.kernel = get_kernel(cfg.numerics.kernel)
        self.scheme = CSPH(kernel=self.kernel, h=d.h, length=cfg.tank.length,
                           height=cfg.tank.height, rho0=cfg.fluid.density, c0=d.c0,
                           viscosity_alpha=cfg.numerics.viscosity_alpha,
                           kappa_max=cfg.numerics.mls_condition_max,
                           filter_condition_max=cfg.numerics.filter_condition_max,
                           delta=cfg.numerics.delta if cfg.numerics.filter == "delta" else 0.0,
                           mls_momentum=cfg.numerics.pressure_gradient == "mls",
                           mass=self.state.mass,
                           dv0=self.state.dv0)
        self.integrate = INTEGRATORS["rk4"]
        self.t = 0.0
        self.steps = 0
        self.dt = 0.0
        self.diag = Diagnostics()
        self.total_mass0 = float(self.state.mass.sum())
        self._fresh_neighbourhood = False
        # the state at the start of the current step (references: a step makes new arrays),
        # i.e. the last one the watchdog passed; saved to failed_state.npz on a failure
        self.previous = (self.t, self.steps, self.state.arrays())
        self._moved = 0
        self._crossed = None

    # -- rates -------------------------------------------------------------------------
    def _rates(self, t, st):
        x, y, u, v, lj = st
        du, dv, dl = self.scheme.rates(x, y, u, v, lj, self.motion.body_force(t))
        return u, v, du, dv, dl

    def step(self, t_limit: float) -> None:
        """One RK4 step of dynamic size (M14), not beyond ``t_limit``; then the filter."""
        s = self.state
        d = self.derived
        st = s.arrays()
        self.previous = (self.t, self.steps, st)
        self.scheme.begin_step()  # neighbour structure built once, reused by the step
        k1 = self._rates(self.t, st)
        umax = float(np.sqrt(np.max(s.u * s.u + s.v * s.v)))
        amax = float(np.sqrt(np.max(k1[2] * k1[2] + k1[3] * k1[3])))
        if not (math.isfinite(umax) and math.isfinite(amax)):
            self._report_non_finite(k1[2], k1[3])
        dt = dynamic_time_step(h=d.h, c0=d.c0, umax=umax, amax=amax, nu=d.nu,
                               courant=self.cfg.numerics.courant)
        dt_acoustic = self.cfg.numerics.courant * d.h / d.c0
        ratio = self.cfg.watchdog.dt_min_ratio
        if dt < ratio * dt_acoustic:
            i = int(np.argmax(k1[2] * k1[2] + k1[3] * k1[3]))
            raise SimulationError(
                f"time step collapsed to {dt:.3g} s (below watchdog.dt_min_ratio = {ratio:g} of "
                f"the acoustic step {dt_acoustic:.3g} s) at t = {self.t:.6g} s (step "
                f"{self.steps}): max|a| = {amax:.3g} m/s^2 at particle {i} near "
                f"x = {s.x[i]:.4g}, y = {s.y[i]:.4g} m; max|u| = {umax:.3g} m/s",
                cause="time_step", t=self.t, step=self.steps, particle=i,
                position=(float(s.x[i]), float(s.y[i])))
        # land exactly on the next output time with equal steps, never a sliver
        n_left = math.ceil((t_limit - self.t) / dt - 1e-3)
        dt = (t_limit - self.t) / max(n_left, 1)
        x, y, u, v, lj = self.integrate(self._rates, self.t, st, dt, k1)
        length, height = self.cfg.tank.length, self.cfg.tank.height
        self._crossed = (x < 0.0) | (x > length) | (y < 0.0) | (y > height)
        self._moved = reflect_into_tank(x, y, u, v, length, height)
        self.diag.reflected += self._moved
        s.x, s.y, s.u, s.v, s.logj = x, y, u, v, lj
        if 2.0 * self.scheme.displacement_since_build(x, y) > self.scheme.skin:
            # not expected below max|u|/c0 ~ 0.3; rebuild for the filter and probes
            self.diag.forced_rebuilds += 1
            self.scheme.begin_step()
        self.t = t_limit if n_left <= 1 else self.t + dt
        self.steps += 1
        self.dt = dt
        self._fresh_neighbourhood = False
        n = self.cfg.numerics
        if n.filter == "mls" and self.steps % n.filter_interval == 0:
            s.logj = self.scheme.filtered_logj(x, y, u, v, lj, self.motion.body_force(self.t))
            self._fresh_neighbourhood = True
        self._check(umax)

    def _report_non_finite(self, *extra) -> None:
        """Raise SimulationError naming the first particle with a non-finite value."""
        s = self.state
        bad = np.zeros(s.n, dtype=bool)
        for a in (s.x, s.y, s.u, s.v, s.logj) + extra:
            bad |= ~np.isfinite(a)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise SimulationError(
                f"non-finite state at t = {self.t:.6g} s (step {self.steps}), "
                f"{int(bad.sum())} particles, first {i} near x = {s.x[i]:.4g}, y = {s.y[i]:.4g}",
                cause="non_finite", t=self.t, step=self.steps, particle=i,
                position=(float(s.x[i]), float(s.y[i])))

    def _fail(self, cause: str, i: int, text: str) -> None:
        s = self.state
        raise SimulationError(
            f"{text} at t = {self.t:.6g} s (step {self.steps}): particle {i} at "
            f"x = {s.x[i]:.4g}, y = {s.y[i]:.4g} m", cause=cause, t=self.t, step=self.steps,
            particle=i, position=(float(s.x[i]), float(s.y[i])))

    def _watch(self, rho: np.ndarray) -> None:
        """The watchdog's limits (``[watchdog]``) on the state after a step."""
        s = self.state
        w = self.cfg.watchdog
        length, height = self.cfg.tank.length, self.cfg.tank.height
        n = s.n
        if self._crossed is not None and self._crossed.any():
            # beyond the safety net: still outside after the mirror (crossed by more than
            # the tank), by more than watchdog.outside_distance
            idx = np.flatnonzero(self._crossed)
            xs, ys = s.x[idx], s.y[idx]
            dist = np.hypot(np.maximum(np.maximum(-xs, xs - length), 0.0),
                            np.maximum(np.maximum(-ys, ys - height), 0.0))
            far = dist > w.outside_distance
            if far.any():
                j = int(np.argmax(dist))
                self._fail("outside", int(idx[j]),
                           f"{int(far.sum())} particle(s) outside the tank after the wall safety "
                           f"net, up to {dist[j]:.3g} m (watchdog.outside_distance = "
                           f"{w.outside_distance:g} m)")
            if self._moved > w.reflected_fraction * n:
                self._fail("reflected", int(idx[0]),
                           f"{self._moved} of {n} particles crossed a wall in one step, more than "
                           f"watchdog.reflected_fraction = {w.reflected_fraction:g} of them; first")
        rho0 = self.cfg.fluid.density
        lo, hi = w.density_band
        ratio = rho / rho0
        bad = (ratio < lo) | (ratio > hi)
        if bad.any():
            i = int(np.argmax(np.where(bad, np.abs(ratio - 1.0), -1.0)))
            self._fail("density", i,
                       f"density {rho[i]:.6g} kg/m^3 = {ratio[i]:.4g} rho0 outside the watchdog "
                       f"band watchdog.density_band = [{lo:g}, {hi:g}] rho0 ({int(bad.sum())} "
                       f"particle(s))")
        speed2 = s.u * s.u + s.v * s.v
        i = int(np.argmax(speed2))
        c0 = self.derived.c0
        if math.sqrt(speed2[i]) > w.max_speed_over_c0 * c0:
            self._fail("speed", i,
                       f"max|u|/c0 = {math.sqrt(speed2[i]) / c0:.3g} above watchdog."
                       f"max_speed_over_c0 = {w.max_speed_over_c0:g} (|u| = "
                       f"{math.sqrt(speed2[i]):.3g} m/s, c0 = {c0:.3g} m/s)")

    def _check(self, umax: float) -> None:
        """Watchdog after a step: non-finite values and the ``[watchdog]`` limits stop the
        run (so does a collapsing step, in ``step``); running extremes go to the
        diagnostics."""
        s = self.state
        d = self.diag
        self._report_non_finite()
        rho = s.density
        self._watch(rho)
        d.rho_min = min(d.rho_min, float(rho.min()))
        d.rho_max = max(d.rho_max, float(rho.max()))
        d.max_u_over_c0 = max(d.max_u_over_c0, umax / self.derived.c0)
        d.min_dt = min(d.min_dt, self.dt)
        d.max_dt = max(d.max_dt, self.dt)
        d.set_a_fraction = float(self.scheme.set_a.mean())
        if self.scheme.last is not None:
            d.n_ghost = self.scheme.last.n_total - self.scheme.last.n_fluid

    # -- measurements ------------------------------------------------------------------
    def surface_heights(self, xs: np.ndarray) -> np.ndarray:
        """M15 free-surface height (m above the floor) at each x, current state."""
        if not self._fresh_neighbourhood:
            s = self.state
            self.scheme.neighbourhood(s.x, s.y, s.u, s.v, s.logj, self.motion.body_force(self.t))
            self._fresh_neighbourhood = True
        return self.scheme.surface_heights(np.asarray(xs, float), 0.5 * self.derived.dx)

    def pressure(self) -> np.ndarray:
        c0 = self.derived.c0
        return c0 * c0 * (self.state.density - self.cfg.fluid.density)

    # -- checkpoints ---------------------------------------------------------------------
    def snapshot(self) -> dict:
        """What an exact continuation needs besides the configuration and the outputs'
        counters: the particle arrays, t, steps, dt and the diagnostics."""
        s = self.state
        return dict(arrays=dict(x=s.x, y=s.y, u=s.u, v=s.v, logj=s.logj, mass=s.mass, dv0=s.dv0),
                    t=self.t, steps=self.steps, dt=self.dt, diag=asdict(self.diag))

    def restore(self, snap: dict) -> None:
        """Continue from ``snapshot()``'s values. The scheme rebuilds its neighbour structure
        at the start of every step (``begin_step``), so nothing else carries over."""
        a = snap["arrays"]
        s = self.state
        if a["x"].shape != s.x.shape:
            raise ValueError(f"checkpoint has {a['x'].size} particles, this configuration "
                             f"{s.n}")
        # mass and dv0 are shared with the scheme: copy into them, never rebind
        np.copyto(s.mass, a["mass"])
        np.copyto(s.dv0, a["dv0"])
        s.x, s.y, s.u, s.v, s.logj = (np.array(a[k], dtype=np.float64)
                                      for k in ("x", "y", "u", "v", "logj"))
        self.t, self.steps, self.dt = float(snap["t"]), int(snap["steps"]), float(snap["dt"])
        self.diag = Diagnostics(**snap["diag"])
        self.previous = (self.t, self.steps, s.arrays())
        self._fresh_neighbourhood = False

    # -- loop --------------------------------------------------------------------------
    def advance(self, t_end: float, outputs=(), callbacks=(), eps: float | None = None) -> None:
        """Step to ``t_end``, sampling each output exactly at its own times."""
        eps = 1e-9 * max(t_end, 1.0) if eps is None else eps
        for o in outputs:
            if o.schedule.due(self.t, eps):
                o.sample(self)
                o.schedule.k += 1
        while self.t < t_end - eps:
            t_next = min([t_end] + [o.schedule.next for o in outputs])
            self.step(t_next)
            for o in outputs:
                if o.schedule.due(self.t, eps):
                    o.sample(self)
                    o.schedule.k += 1
            for cb in callbacks:
                cb(self)


def run(cfg, out=None, overwrite: bool = False, quiet: bool = False):
    """Run a configuration to its end and write the run folder; returns a RunHandle."""
    from .runner import execute  # the run-folder plumbing lives beside the driver

    return execute(cfg, out=out, overwrite=overwrite, quiet=quiet)


def resume(path, overrides=None, quiet: bool = False):
    """Continue the run in folder ``path`` from its checkpoint to its end; returns a
    RunHandle. ``overrides`` may change only what does not alter the computed result
    (``run.threads``, ``[checkpoint]``, ``[watchdog]``); see README, Reliability."""
    from .runner import resume_run

    return resume_run(path, overrides=overrides, quiet=quiet)
