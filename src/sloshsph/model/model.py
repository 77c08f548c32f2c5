"""The model: particle state, scheme and integrator, advanced one time step at a time.

The model knows nothing of the loop, the outputs or the watchdog (those are the driver's,
``sloshsph.driver``). A step chooses its size from the first stage's rates (docs/method.md
§9, M14), never passes the time the caller names (so the driver lands on its output
times) and integrates; the corrections around the integration (the wall hold M11b, the
shift M16, the safety net of docs/method.md §7, the filter of §6 or the volume relaxation
M10b) are scheduled objects built once from the configuration (model/corrections.py).
What the step saw is kept in ``last_step`` for the watchdog.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from ..equations import BOTH
from ..errors import SimulationError
from ..integrators import dynamic_time_step, get_integrator
from ..integrators.timestep import LANDING_STRETCH, steps_to_land  # noqa: F401  (re-exported)
from ..physics.eos import pressure_from_density
from ..physics.neighbours import cell_permutation
from ..physics.wall_loads import wall_loads, wall_nodes
from ..schemes import get_scheme
from .checks import ParticleChecks, particle_checks
from .corrections import CONFIGURATION, STAGE, STEP, StepEnd, build_corrections
from .initial import initial_state, tank_motion

@dataclass
class StepReport:
    """What one step saw, for the watchdog: max|u| and max|a| at its start (m/s, m/s^2)
    and the squared accelerations |a|^2 themselves (a reference, no copy),
    the dynamic step M14 chose before landing on ``t_limit`` (s), the acoustic step
    courant h/c0 (s), how many particles the safety net mirrored back, how many the
    wall contact (M11b) stopped, which ones had
    crossed a wall, how many times the neighbour structure was rebuilt and whether an
    evaluation outran it (a forced rebuild: ``begin_step``'s bound did not hold)."""

    umax: float = 0.0
    amax: float = 0.0
    accel2: np.ndarray | None = None
    dt_dynamic: float = math.inf
    dt_acoustic: float = math.inf
    mirrored: int = 0
    stopped: int = 0
    crossed: np.ndarray | None = None
    forced_rebuild: bool = False
    rebuilds: int = 0


# steps between two reorderings of the particles by cell (docs/method.md §C21): a flow
# mixes them slowly against a step, and each costs a neighbour build
REORDER_EVERY = 100

# begin_step's bound of a step's largest displacement, in max|u| C h/(c0 + max|u|): the
# landing (M14 stretched by up to 2 %), the velocity's change within the step and the
# shift M16 (a small fraction of max|u| dt) fit in the 25 %
STEP_REACH = 1.25


class Model:
    """A configured tank: ``state`` (ParticleState), ``motion``, ``scheme``, ``integrator``
    and the clock ``t``, ``steps``, ``dt``.

    ``step(t_limit)`` advances one step; ``surface_heights``, ``wall_pressure``,
    ``wall_loads`` and ``pressure`` measure the current state, ``particle_checks`` gives
    the watchdog's numbers of it; ``snapshot``/``restore`` carry it across a checkpoint.
    """

    has_particles = True  # the watchdog's particle checks and particles.nc apply

    def __init__(self, cfg):
        self.cfg = cfg
        self.derived = d = cfg.derived()
        if cfg.run.threads > 0:
            numba.set_num_threads(min(cfg.run.threads, numba.config.NUMBA_NUM_THREADS))
        self.motion = tank_motion(cfg, d)
        self.state = initial_state(cfg, d, self.motion)
        self.scheme = get_scheme(cfg.numerics.scheme)(cfg, d, self.state)
        self.integrator = get_integrator(cfg.numerics.integrator)
        self.t = 0.0
        self.steps = 0
        self.dt = 0.0
        self.total_mass0 = float(self.state.mass.sum())
        self.last_step = StepReport()
        # the state at the start of the current step (references: a step makes new
        # arrays), i.e. the last one the watchdog passed; saved on a failure
        self.previous = (self.t, self.steps, self.state.arrays())
        self._fresh_neighbourhood = False
        self._wall_nodes = None
        self._courant = cfg.numerics.courant
        # M14c: (positions, rates, velocities they took) of the last step's end, the
        # next step's first evaluation; None when the next step evaluates its own
        self._carried = None
        # docs/method.md §C21: a scheme with a cell grid gets its particles reordered
        self._reorders = getattr(self.scheme, "grid", None) is not None
        # the corrections, built once (model/corrections.py), by cadence in build order
        self.corrections = build_corrections(cfg, d, self.state, self.scheme, self.motion)
        self._stage, self._step, self._configuration = (
            [c for c in self.corrections if c.cadence == k] for k in (STAGE, STEP, CONFIGURATION))

    # -- one step ------------------------------------------------------------------------
    def rates(self, t, st, parts: int = BOTH):
        """(dx/dt, dy/dt, du/dt, dv/dt, d lnJ/dt) of the state tuple ``st`` at time t,
        with the stage-wise corrections (M11b's hold); ``parts`` as the scheme's (zeros
        for the equations it leaves out)."""
        x, y, u, v, lj = st
        du, dv, dl = self.scheme.rates(x, y, u, v, lj, self.motion.frame(t), parts)
        for c in self._stage:
            u, v = c.apply(x, y, u, v, du, dv, lj)
        return u, v, du, dv, dl

    def step(self, t_limit: float) -> None:
        """One step of dynamic size (M14), not beyond ``t_limit``, with the scheduled
        corrections (model/corrections.py) after its first evaluation (``start``), on its
        result (STEP) and on the final configuration (CONFIGURATION). An integrator with
        a closing kick (M14c) evaluates the rates at the corrected end state, which are
        the next step's first, and then kicks.

        Raises SimulationError only when the rates are not finite (no step size can be
        chosen); every other limit is the watchdog's."""
        s = self.state
        d = self.derived
        courant = self._courant
        st = s.arrays()
        self.previous = (self.t, self.steps, st)
        umax = float(np.sqrt(np.max(s.u * s.u + s.v * s.v)))
        rebuilds, forced = self.scheme.rebuilds, self.scheme.forced_rebuilds
        k1 = self._carried if self._carried is not None and self._carried[0] is s.x else None
        k1 = self._first_rates(self.t, st, umax) if k1 is None else k1[1]
        self._carried = None
        a2 = k1[2] * k1[2] + k1[3] * k1[3]
        amax = float(np.sqrt(np.max(a2)))
        if not (math.isfinite(umax) and math.isfinite(amax)):
            self.raise_non_finite(k1[2], k1[3])
        dt_dynamic = dynamic_time_step(h=d.h, c0=d.c0, umax=umax, amax=amax, nu=d.nu,
                                       courant=courant)
        n_left = steps_to_land(t_limit - self.t, dt_dynamic)
        dt = (t_limit - self.t) / max(n_left, 1)
        x, y, u, v, lj = self.integrator.step(self.rates, self.t, st, dt, k1)
        end = StepEnd(x, y, u, v, lj, dt=dt, umax=umax,
                      t=t_limit if n_left <= 1 else self.t + dt, steps=self.steps + 1)
        for c in self._step:
            c.apply(end)
        for c in self._configuration:
            if c.due(end.steps):
                c.apply(end)
        if self.integrator.closing_kick:  # M14c: the velocities the end's rates take
            predicted = self.integrator.closing.predicted_velocities(
                (end.x, end.y, end.u, end.v, end.logj), dt, k1)
        if self._reorders and end.steps % REORDER_EVERY == 0:
            perm = self._reorder(end)
            if self.integrator.closing_kick:
                predicted = tuple(a[perm] for a in predicted)
        if self.integrator.closing_kick:
            self._close_with_kick(end, dt, *predicted)
        s.x, s.y, s.u, s.v, s.logj = end.x, end.y, end.u, end.v, end.logj
        self.t = end.t
        self.steps = end.steps
        self.dt = dt
        self.last_step = StepReport(umax=umax, amax=amax, accel2=a2, dt_dynamic=dt_dynamic,
                                    dt_acoustic=courant * d.h / d.c0, mirrored=end.mirrored,
                                    stopped=end.stopped, crossed=end.crossed,
                                    forced_rebuild=self.scheme.forced_rebuilds > forced,
                                    rebuilds=self.scheme.rebuilds - rebuilds)
        self._fresh_neighbourhood = end.neighbourhood_current

    def _first_rates(self, t, st, umax):
        """A step's first evaluation at the state ``st`` (time t), then the corrections'
        ``start``. The neighbour structure is rebuilt before it if the step could use up
        its skin: a step moves a particle by about max|u| dt, dt <= C h/(c0 + max|u|)
        (M14)."""
        d = self.derived
        self.scheme.begin_step(st[0], st[1],
                               STEP_REACH * umax * self._courant * d.h / (d.c0 + umax))
        k1 = self.rates(t, st)
        for c in self.corrections:
            c.start(self.scheme)
        return k1

    def _reorder(self, end: StepEnd) -> np.ndarray:
        """docs/method.md §C21: the slots of the end state sorted by cell, with everything
        kept per particle (masses and volumes shared with the scheme, ids, the
        corrections' arrays); the neighbour structure is built again at the next
        evaluation."""
        s = self.state
        perm = cell_permutation(end.x, end.y, self.scheme.grid)
        end.x, end.y, end.u, end.v, end.logj = (a[perm] for a in (end.x, end.y, end.u,
                                                                   end.v, end.logj))
        if end.crossed is not None:
            end.crossed = end.crossed[perm]
        np.copyto(s.mass, s.mass[perm])
        np.copyto(s.dv0, s.dv0[perm])
        s.ids = s.ids[perm]
        for c in self.corrections:
            c.reorder(perm)
        self.scheme.drop_structure()
        end.neighbourhood_current = False
        return perm

    def _close_with_kick(self, end: StepEnd, dt: float, up, vp) -> None:
        """M14c's end: the rates at the corrected end state, with the velocities (up, vp)
        predicted there, become the next step's first evaluation (carried, and in a
        checkpoint as the velocities they took); the closing half kick with them."""
        umax = float(np.sqrt(np.max(up * up + vp * vp)))
        k_end = self._first_rates(end.t, (end.x, end.y, up, vp, end.logj), umax)
        _, _, end.u, end.v, _ = self.integrator.closing.closing_kick(
            (end.x, end.y, end.u, end.v, end.logj), dt, k_end)
        self._carried = (end.x, k_end, up, vp)
        end.neighbourhood_current = False  # it holds the predicted velocities

    def raise_non_finite(self, *extra) -> None:
        """SimulationError naming the first particle with a non-finite value (in the state
        or in ``extra`` arrays); returns if everything is finite."""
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

    def particle_checks(self, band=None, outside_distance: float | None = None) -> ParticleChecks:
        """The watchdog's numbers of the current state (model/checks.py): the density band
        ``band`` (lo, hi) in rho0 and ``outside_distance`` (m), by default the
        configuration's ``[watchdog]`` ones."""
        w, t = self.cfg.watchdog, self.cfg.tank
        last = self.scheme.last
        return particle_checks(self.state, self.cfg.fluid.density,
                               w.density_band if band is None else band,
                               w.outside_distance if outside_distance is None else outside_distance,
                               t.length, t.height, self.scheme.set_a,
                               None if last is None else last.n_total - last.n_fluid)

    def locate(self, i: int) -> tuple[str, tuple[float, float]]:
        """Where particle i is, for a watchdog message: text and (x, y)."""
        s = self.state
        return (f"particle {i} at x = {s.x[i]:.4g}, y = {s.y[i]:.4g} m",
                (float(s.x[i]), float(s.y[i])))

    # -- the run folder ------------------------------------------------------------------
    def counts(self) -> dict:
        """What config.toml's [derived] and summary.json add about the discretisation."""
        return dict(n_fluid=int(self.state.n), particle_mass_total=self.total_mass0)

    def describe(self) -> list[str]:
        """The run log's lines about the model and its numerics."""
        d, n = self.derived, self.cfg.numerics
        return [f"{self.state.n} fluid particles, dx = {d.dx:.4g} m, h = {d.h:.4g} m, "
                f"c0 = {d.c0:.4g} m/s",
                f"numerics: scheme {n.scheme}, kernel {n.kernel} (h/dx = {n.smoothing_ratio:.3g}), "
                f"integrator {n.integrator}, {self.scheme.time_stepping} time stepping, "
                f"at Courant {n.courant:.3g} (acoustic step "
                f"{d.dt_acoustic:.4g} s), filter {n.filter}, shifting {n.shifting}, "
                + (f"volume relaxation over {n.volume_relaxation:g} h/c0 = "
                   f"{n.volume_relaxation * d.h / d.c0:.3g} s"
                   if n.relaxes_volumes else "no volume relaxation")
                + (f", wall contact within {n.wall_contact:g} dx"
                   + {"none": " at the step's end", "tension": ", at every stage in tension",
                      "all": ", at every stage"}[n.wall_contact_stages]
                   if n.wall_contact > 0.0 else ", no wall contact")]

    def failed_state_arrays(self) -> dict:
        """failed_state.npz's arrays: the state just before the failing step (x, y, u, v,
        logj, rho; the last one the watchdog passed), the state when it failed
        (failed_x, ...), mass and dv0."""
        _, _, before = self.previous
        s = self.state
        arrays: dict[str, np.ndarray] = {}
        for prefix, state in (("", before), ("failed_", s.arrays())):
            for name, values in zip(("x", "y", "u", "v", "logj"), state):
                arrays[prefix + name] = np.asarray(values, dtype=np.float64)
            with np.errstate(all="ignore"):
                arrays[prefix + "rho"] = s.mass / (s.dv0 * np.exp(arrays[prefix + "logj"]))
        arrays["mass"], arrays["dv0"], arrays["ids"] = s.mass, s.dv0, s.ids
        return arrays

    # -- measurements --------------------------------------------------------------------
    def _measure(self):
        """The scheme, its ghosts and neighbourhood up to date with the current state."""
        if not self._fresh_neighbourhood:
            s = self.state
            self.scheme.neighbourhood(s.x, s.y, s.u, s.v, s.logj, self.motion.frame(self.t))
            self._fresh_neighbourhood = True
        return self.scheme

    def surface_heights(self, xs: np.ndarray) -> np.ndarray:
        """M15 free-surface height (m above the floor) at each x, current state."""
        return self._measure().surface_heights(np.asarray(xs, float), 0.5 * self.derived.dx)

    def wall_pressure(self, xs: np.ndarray, ys: np.ndarray, radius: float) -> np.ndarray:
        """M17 gauge pressure (Pa) at wall points (xs, ys), averaged over ``radius`` (m);
        0 where dry. Current state."""
        p, _ = self._measure().wall_pressure(np.asarray(xs, float), np.asarray(ys, float), radius)
        return p

    def wall_loads(self, radius: float, point: tuple[float, float]) -> tuple[float, float, float]:
        """M18: force (N/m) and moment (N m/m, about ``point``, counter-clockwise positive)
        of the liquid on the tank, tank axes: the M17 pressure at nodes about dx apart on
        every wall, lid included, integrated along the walls. Current state."""
        nodes = self.wall_nodes
        return wall_loads(self.wall_pressure(nodes.x, nodes.y, radius), nodes, *point)

    @property
    def wall_nodes(self):
        """The quadrature nodes of ``wall_loads``: segments of about dx on every wall."""
        if self._wall_nodes is None:
            t = self.cfg.tank
            self._wall_nodes = wall_nodes(t.length, t.height, self.derived.dx)
        return self._wall_nodes

    def pressure(self) -> np.ndarray:
        """Particle pressures (Pa), M1."""
        return pressure_from_density(self.state.density, self.cfg.fluid.density, self.derived.c0)

    # -- checkpoints ---------------------------------------------------------------------
    def snapshot(self) -> dict:
        """What an exact continuation needs besides the configuration: the particle
        arrays, t, steps and dt, and the positions the kept neighbour structure was
        built from (``neighbour_x``, ``neighbour_y``): the pair order, hence the
        round-off, depends on them."""
        s = self.state
        arrays = dict(x=s.x, y=s.y, u=s.u, v=s.v, logj=s.logj, mass=s.mass, dv0=s.dv0,
                      ids=s.ids)
        built = self.scheme.build_positions()
        if built is not None:
            arrays["neighbour_x"], arrays["neighbour_y"] = built
        if self._carried is not None and self._carried[0] is s.x:
            arrays["carried_u"], arrays["carried_v"] = self._carried[2:]
        return dict(arrays=arrays, t=self.t, steps=self.steps, dt=self.dt)

    def restore(self, snap: dict) -> None:
        """Continue from ``snapshot()``'s values; the neighbour structure is built again
        from the positions it was built from (a checkpoint without them: from the state,
        the same physics to round-off)."""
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
        # the slots' particles (a checkpoint from before the reordering: the initial's);
        # what the corrections keep per particle follows from the present slots' order
        ids = np.array(a["ids"], dtype=np.int64) if "ids" in a else np.arange(s.n)
        perm = np.argsort(s.ids)[ids]
        s.ids = ids
        for c in self.corrections:
            c.reorder(perm)
        self.t, self.steps, self.dt = float(snap["t"]), int(snap["steps"]), float(snap["dt"])
        self.previous = (self.t, self.steps, s.arrays())
        if "neighbour_x" in a:
            self.scheme.rebuild_at(a["neighbour_x"], a["neighbour_y"])
        else:
            self.scheme.drop_structure()
        self._carried = None
        if "carried_u" in a and self.integrator.closing_kick:
            # the first evaluation the interrupted run carried into its next step, again
            up, vp = (np.array(a[k], dtype=np.float64) for k in ("carried_u", "carried_v"))
            umax = float(np.sqrt(np.max(up * up + vp * vp)))
            k = self._first_rates(self.t, (s.x, s.y, up, vp, s.logj), umax)
            self._carried = (s.x, k, up, vp)
        self._fresh_neighbourhood = False
