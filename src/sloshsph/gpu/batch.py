"""Steps on the device for a batch of members: ``DeviceBatch`` does ``Model.step`` (docs/
method.md M14: RK4 with the dynamic step from the first stage; M11b's hold at every
stage; after the step M16's shift, the safety net with M11b's stop, M10b's relaxation)
for members of one tank geometry and particle count at once, each with its own motion,
state, clock and step size, the member an extra index of one set of launches
(gpu/scheme.py). ``CudaModel`` is a batch of one, or a member of a pool's batch
(gpu/pool.py: runs of the driver stepped together); ``CudaBatch`` runs several (an
ensemble's members) outside the driver. A member whose rates are not finite fails alone:
its step is ``NonFinite`` and its state stays where the step started.

The state lives in two buffers that take turns: the one a step starts from stays the
"before" state of a failure until the next step. Per step the host learns each member's
max|u|, max|a| and the safety net's counts; the state is copied back only when asked.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import cuda

from ..errors import SimulationError
from ..integrators import dynamic_time_step
from ..integrators.timestep import steps_to_land
from ..model import Model, StepReport
from ..model.corrections import SafetyNet, Shift, VolumeRelaxation, WallHold
from ..physics.shifting import shift_scale
from . import ghosts, measure, stepping
from .cells import launch
from .scheme import DeviceScheme

_FIELDS = ("x", "y", "u", "v", "logj")


@dataclass
class MemberStep:
    """One member's step: the report for the watchdog, its dt and the time it ends at."""

    report: StepReport
    dt: float
    t: float


@dataclass
class NonFinite:
    """A member's step that could not be taken: its rates at ``t`` are not finite (the
    accelerations ``du``, ``dv`` on the host, for naming the particle)."""

    t: float
    du: np.ndarray
    dv: np.ndarray


def _constants(model) -> tuple:
    """What members of one batch must share: particle count, tank, the scheme's numbers
    and the corrections' constants (the shift's, the contact's, M10b's time)."""
    d, t, by_type = model.derived, model.cfg.tank, {type(c): c for c in model.corrections}
    hold, relax = by_type.get(WallHold), by_type.get(VolumeRelaxation)
    return (model.state.n, t.length, t.height, d.dx, d.h, d.c0, d.nu, model._courant,
            model.cfg.fluid.density, by_type[Shift].coefficient, by_type[SafetyNet].contact,
            None if hold is None else hold.contact, None if relax is None else relax.tau,
            model.cfg.watchdog.dt_min_ratio, model.cfg.numerics.model_dump_json())


class DeviceBatch:
    """The device state and step of ``members`` (``model.Model`` objects: their
    configuration, motion, initial state and corrections; the first one's CPU scheme
    gives the constants). Members must share ``_constants``."""

    def __init__(self, members: list):
        first = members[0]
        shared = _constants(first)
        for m, other in enumerate(members[1:], 1):
            if _constants(other) != shared:
                raise ValueError(f"member {m} differs from member 0 in its tank, particle "
                                 "count or numerics: a batch runs one geometry")
        self.members = members
        self.m = len(members)
        self.per = per = first.state.n
        self.n = n = per * self.m
        states = [mb.state for mb in members]
        self.device = DeviceScheme(first.scheme, np.concatenate([s.mass for s in states]),
                                   np.concatenate([s.dv0 for s in states]), self.m)
        by_type = {type(c): c for c in first.corrections}
        hold = by_type.get(WallHold)
        self.hold_contact = -math.inf if hold is None else hold.contact
        holds = [({type(c): c for c in mb.corrections}[WallHold].logj_hold if hold else
                  np.full(per, math.inf)) for mb in members]
        self.logj_hold = cuda.to_device(np.concatenate(holds))
        self.shift_coefficient = by_type[Shift].coefficient
        self.contact = by_type[SafetyNet].contact
        relax = by_type.get(VolumeRelaxation)
        self.tau = None if relax is None else relax.tau

        def five():
            return tuple(cuda.device_array(n) for _ in _FIELDS)

        self.buffers = [tuple(cuda.to_device(np.concatenate([getattr(s, f) for s in states]))
                              for f in _FIELDS), five()]
        self.cur = 0
        self.stage = five()
        self.k = [five() for _ in range(4)]
        self.sq = cuda.device_array(n)
        self._max_chunking = stepping.chunking(per)
        self._max_part = cuda.device_array(self.m * self._max_chunking[1])
        self._max_out = cuda.device_array(self.m)
        self.crossed = cuda.device_array(n, dtype=np.bool_)
        self.counts = cuda.device_array((self.m, 3), dtype=np.int64)
        # the current buffer's version (one more at each step and upload): the
        # measurements' neighbourhood is built once per version, the checks kept per version
        self.version = 0
        # each member's time of the current buffer: a pool's members take their clocks
        # from the step one by one, while the first to measure builds everyone's ghosts
        self.clock = [mb.t for mb in members]
        self._measured = -1
        self._reduction = measure.ParticleReduction(per, self.m)
        self._checked: tuple | None = None

    # -- the state -------------------------------------------------------------------------
    def _span(self, m: int) -> slice:
        return slice(m * self.per, (m + 1) * self.per)

    def arrays(self, m: int, buffer: int | None = None) -> tuple[np.ndarray, ...]:
        """Member m's (x, y, u, v, ln J) on the host, of the current buffer (or the other
        one, the last step's start)."""
        b = self.buffers[self.cur if buffer is None else buffer]
        return tuple(a[self._span(m)].copy_to_host() for a in b)

    def upload(self, m: int, state) -> None:
        """Member m's state (a ParticleState) onto the device, masses and volumes too, and
        M11b's hold threshold as member m's WallHold now keeps it (a restore may have
        permuted the slots: docs/method.md §C21)."""
        span = self._span(m)
        for dst, src in zip(self.buffers[self.cur], state.arrays()):
            dst[span].copy_to_device(np.ascontiguousarray(src, dtype=np.float64))
        self.device.mass[span].copy_to_device(np.ascontiguousarray(state.mass, dtype=np.float64))
        self.device.dv0[span].copy_to_device(np.ascontiguousarray(state.dv0, dtype=np.float64))
        hold = {type(c): c for c in self.members[m].corrections}.get(WallHold)
        if hold is not None:
            self.logj_hold[span].copy_to_device(
                np.ascontiguousarray(hold.logj_hold, dtype=np.float64))
        self.clock[m] = self.members[m].t
        self.version += 1

    # -- measurements of the current buffer (gpu/measure.py) ------------------------------
    def _neighbourhood(self) -> DeviceScheme:
        """The device scheme with the ghosts and cells of the current buffer, each member
        at its own clock's frame (``clock[m]``), built at most once per version."""
        if self._measured != self.version:
            frames = np.array([tuple(mb.motion.frame(t)) for mb, t in zip(self.members,
                                                                          self.clock)])
            self.device.neighbourhood(*self.buffers[self.cur], frames)
            self._measured = self.version
        return self.device

    def surface_heights(self, m: int, xs, step: float) -> np.ndarray:
        """M15: member m's free-surface height (m) at each x of ``xs``, the Shepard sum
        sampled every ``step`` (m)."""
        return measure.surface_heights(self._neighbourhood(), m, xs, step)

    def wall_pressure(self, m: int, xs, ys, radius: float):
        """M17: member m's gauge pressure (Pa, 0 where dry) at the wall points (xs, ys)
        averaged over ``radius`` (m), and the Shepard sums there."""
        return measure.wall_pressure(self._neighbourhood(), m, xs, ys, radius)

    def checks(self, m: int, band, outside_distance: float):
        """The watchdog's ParticleChecks of member m (model/checks.py): set A of the last
        evaluation, the ghost count of the last neighbourhood; kept until the next step."""
        key = (self.version, tuple(band), float(outside_distance))
        if self._checked is None or self._checked[0] != key:  # every member's at once
            self._checked = key, self._reduction(self.buffers[self.cur], self.device, band,
                                                 outside_distance)
        return self._checked[1][m]

    # -- one step ----------------------------------------------------------------------------
    def _rates(self, ts, st, k, first: bool = False) -> None:
        """k = (dx/dt, dy/dt, du/dt, dv/dt, d lnJ/dt) of the device state ``st``, member m
        at time ts[m], with M11b's hold at the stage (the CPU's WallHold)."""
        frames = np.array([tuple(mb.motion.frame(t)) for mb, t in zip(self.members, ts)])
        self.device.evaluate(*st, frames, first, k[2], k[3], k[4])
        c = self.members[0].cfg.tank
        ghosts.hold_at_walls[launch(self.n)](self.n, st[0], st[1], st[2], st[3], k[2], k[3],
                                             st[4], self.logj_hold, c.length, c.height,
                                             self.hold_contact, k[0], k[1])

    def _largest_norms(self, a, b) -> list[float]:
        """Each member's max sqrt(a^2 + b^2) (NaN if any is NaN): three launches and one
        copy for all members."""
        stepping.squares[launch(self.n)](self.n, a, b, self.sq)
        chunk, cpm = self._max_chunking
        stepping.member_max_chunks[launch(self._max_part.size)](self.per, chunk, cpm, self.sq,
                                                                 self._max_part)
        stepping.member_max_combine[launch(self.m)](self._max_part, cpm, self._max_out)
        return [math.sqrt(v) for v in self._max_out.copy_to_host()]

    def set_a(self, m: int) -> np.ndarray:
        """Member m's set A (M16) of the last evaluation, on the host."""
        return self.device.set_a[self._span(m)].copy_to_host()

    def ghosts(self, m: int) -> int:
        """How many ghosts member m had at the last evaluation."""
        offset = self.device.image_offset
        lo, hi = m * self.per, (m + 1) * self.per
        return int(offset[hi:hi + 1].copy_to_host()[0] - offset[lo:lo + 1].copy_to_host()[0])

    def _hold(self, failed, k) -> None:
        """Zero rates of the failed members: their stages stay at their start, whose
        positions are finite (a cell index of a NaN is not)."""
        for m in failed:
            for q in range(5):
                k[q][self._span(m)].copy_to_device(np.zeros(self.per))

    def step(self, t_limits) -> list:
        """One step of each member's own size (M14), member m not beyond t_limits[m]:
        member m's MemberStep, or NonFinite where its rates are not finite (that member
        alone: its step has size 0 and its state stays the step's start)."""
        n, per = self.n, self.per
        mb0 = self.members[0]
        d, courant = mb0.derived, mb0._courant
        ts = [mb.t for mb in self.members]
        st, out = self.buffers[self.cur], self.buffers[1 - self.cur]
        umax = self._largest_norms(st[2], st[3])
        k1, k2, k3, k4 = self.k
        self._rates(ts, st, k1, first=True)
        amax = self._largest_norms(k1[2], k1[3])
        dts, ends, dyn, failed = [], [], [], {}
        for m in range(self.m):
            if not (math.isfinite(umax[m]) and math.isfinite(amax[m])):
                span = self._span(m)
                failed[m] = NonFinite(ts[m], k1[2][span].copy_to_host(),
                                      k1[3][span].copy_to_host())
                umax[m] = 0.0
                dyn.append(math.inf)
                dts.append(0.0)
                ends.append(ts[m])
                continue
            dt_dynamic = dynamic_time_step(h=d.h, c0=d.c0, umax=umax[m], amax=amax[m],
                                           nu=d.nu, courant=courant)
            n_left = steps_to_land(t_limits[m] - ts[m], dt_dynamic)
            dt = (t_limits[m] - ts[m]) / max(n_left, 1)
            dyn.append(dt_dynamic)
            dts.append(dt)
            ends.append(t_limits[m] if n_left <= 1 else ts[m] + dt)
        dt_arr = np.array(dts)
        stage = self.stage
        self._hold(failed, k1)
        for k_in, k_out, a in ((k1, k2, 0.5 * dt_arr), (k2, k3, 0.5 * dt_arr), (k3, k4, dt_arr)):
            stepping.axpy[launch(n)](n, per, st, k_in, cuda.to_device(a), stage)
            self._rates([t + ak for t, ak in zip(ts, a)], stage, k_out)
            self._hold(failed, k_out)
        sixth = cuda.to_device(dt_arr / 6.0)
        stepping.rk4_combine[launch(n)](n, per, st, k1, k2, k3, k4, sixth, out)
        # the step's end, as the CPU's STEP corrections: the shift, then the safety net
        scale = cuda.to_device(np.array([shift_scale(self.shift_coefficient, d.h, u, dt)
                                         for u, dt in zip(umax, dts)]))
        stepping.shift[launch(n)](n, per, out[0], out[1], self.device.direction, scale,
                                  cuda.to_device(np.array(umax) * dt_arr))
        self.counts.copy_to_device(np.zeros((self.m, 3), dtype=np.int64))
        c = mb0.cfg.tank
        ghosts.safety_net[launch(n)](n, per, out[0], out[1], out[2], out[3], c.length, c.height,
                                     self.contact, self.crossed, self.counts)
        counts = self.counts.copy_to_host()
        if self.tau is not None:  # M10b, every step
            factor = cuda.to_device(1.0 - np.exp(-dt_arr / self.tau))
            stepping.relax_volumes[launch(n)](n, per, out[4], self.device.mismatch, factor)
        for m in failed:  # not advanced: its end is its start
            span = self._span(m)
            for q in range(5):
                out[q][span].copy_to_device(st[q][span])
        self.cur = 1 - self.cur
        self.clock = list(ends)
        self.version += 1
        dt_acoustic = courant * d.h / d.c0
        ratio = mb0.cfg.watchdog.dt_min_ratio
        steps = []
        for m in range(self.m):
            if m in failed:
                steps.append(failed[m])
                continue
            span = self._span(m)
            # |a|^2 per particle only where the watchdog will name the worst particle
            accel2 = self.sq[span].copy_to_host() if dyn[m] < ratio * dt_acoustic else None
            report = StepReport(umax=umax[m], amax=amax[m], dt_dynamic=dyn[m],
                                dt_acoustic=dt_acoustic, accel2=accel2,
                                mirrored=int(counts[m, 1]), stopped=int(counts[m, 2]),
                                crossed=(self.crossed[span].copy_to_host() if counts[m, 0]
                                         else None))
            steps.append(MemberStep(report, dts[m], ends[m]))
        return steps


class CudaBatch:
    """Members of one tank geometry and particle count (configurations ``cfgs``, e.g. an
    ensemble's, differing in motion or initial state) stepped together on the device;
    ``models[m]`` holds member m's clock, and ``state(m)`` its state on the host."""

    def __init__(self, cfgs):
        self.models = [Model(cfg) for cfg in cfgs]
        self.batch = DeviceBatch(self.models)

    def step(self, t_limit: float) -> None:
        """One step of each member (its own dt, M14), none beyond ``t_limit``;
        SimulationError naming the members whose rates were not finite (after the others
        advanced)."""
        bad = []
        for m, (model, s) in enumerate(zip(self.models,
                                           self.batch.step([t_limit] * len(self.models)))):
            if isinstance(s, NonFinite):
                bad.append(m)
                continue
            model.t, model.dt, model.last_step = s.t, s.dt, s.report
            model.steps += 1
        if bad:
            raise SimulationError(f"non-finite rates in member(s) {bad}", cause="non_finite")

    def state(self, m: int):
        """Member m's ParticleState, copied from the device."""
        s = self.models[m].state
        s.x, s.y, s.u, s.v, s.logj = self.batch.arrays(m)
        return s
