"""CudaModel: the default csph configuration stepped on a GPU (run.device = "cuda").

The same step as ``model.Model`` (docs/method.md M14), done on the device by a batch of
one (gpu/batch.py), or in a pool's batch with other runs (gpu/pool.py), its state kept
there across steps. Its device access goes through ``self._batch`` and its member index
``self._slot`` (which a pool keeps current). The host sees scalars per step
(max|u|, max|a|, the ghost count, the safety net's counts) and copies the state back
only when asked: ``state`` (particle snapshots, a checkpoint, a failure's message)
copies it on first use after a step. The measurements (M15 probes, M17 sensors; M18's
loads from M17 at the wall nodes) and the watchdog's checks are made on the device
(gpu/measure.py), through the batch: ``self._batch`` at member ``self._slot``.

It is a ``Model``: the configuration, the motion, the initial state, the corrections'
constants and every method that only reads the state are the CPU model's.
"""

from __future__ import annotations

import numpy as np
from numba import cuda

from ..errors import SimulationError
from ..model import Model
from .batch import DeviceBatch, NonFinite


class _Last:
    """What the watchdog reads of the last evaluation: its particle counts."""

    def __init__(self, n_fluid: int, n_total: int):
        self.n_fluid, self.n_total = n_fluid, n_total


class HostScheme:
    """``model.scheme`` of a CudaModel: the CPU scheme (``CSPH``: its constants), with
    the device's set A (copied when read: the watchdog takes its share from the device's
    checks instead) and counts, of the model's member of its batch."""

    def __init__(self, cpu, model):
        self._cpu, self._model = cpu, model

    def __getattr__(self, name):
        return getattr(self._cpu, name)

    @property
    def set_a(self) -> np.ndarray:
        return self._model._batch.set_a(self._model._slot)

    @property
    def last(self) -> _Last:
        n = self._model._host.n
        return _Last(n, n + self._model._batch.ghosts(self._model._slot))


class CudaModel(Model):
    """``Model`` with the state on the device and the step done there (the default
    numerics; the configuration refuses others, config/schema.py's CUDA_NUMERICS): a
    batch of one (gpu/batch.py), or a member of ``pool``'s batches (gpu/pool.py)."""

    def __init__(self, cfg, pool=None):
        self._host = None
        self._stale = False
        self._previous = None
        self._slot = 0  # this model's member of the batch (a pool keeps it current)
        super().__init__(cfg)
        self._pool = pool
        self._batch = DeviceBatch([self]) if pool is None else pool.join(self)
        self.scheme = HostScheme(self.scheme, self)

    # -- the state, on the device, copied to the host on demand -----------------------------
    @property
    def state(self):
        if self._stale:
            s = self._host
            s.x, s.y, s.u, s.v, s.logj = self._batch.arrays(self._slot)
            self._stale = False
        return self._host

    @state.setter
    def state(self, value) -> None:
        self._host = value

    @property
    def previous(self):
        """(t, steps, state arrays) at the start of the last step (host copies)."""
        if self._previous is None or self._previous[2] is not None:
            return self._previous
        t, steps, _ = self._previous
        return t, steps, self._batch.arrays(self._slot, buffer=1 - self._batch.cur)

    @previous.setter
    def previous(self, value) -> None:
        self._previous = value

    # -- one step --------------------------------------------------------------------------
    def step(self, t_limit: float) -> None:
        """One step of dynamic size (M14), not beyond ``t_limit``: ``Model.step`` on the
        device (in a pool: once every member of its batch asks). Raises SimulationError
        only when the rates are not finite, the state then where the step started."""
        t, steps = self.t, self.steps
        s = (self._batch.step([t_limit])[0] if self._pool is None else
             self._pool.step(self, t_limit))
        self._previous = (t, steps, None)  # the batch's other buffer
        self._stale = True
        if isinstance(s, NonFinite):
            self.raise_non_finite(s.du, s.dv)
            raise SimulationError(f"non-finite rates at t = {t:.6g} s (step {steps})",
                                  cause="non_finite", t=t, step=steps)
        self.t, self.dt, self.last_step = s.t, s.dt, s.report
        self.steps = steps + 1
        self._fresh_neighbourhood = False

    # -- the watchdog's checks and the measurements, on the device ----------------------------
    def particle_checks(self, band=None, outside_distance: float | None = None):
        """``Model.particle_checks`` reduced on the device (gpu/measure.py)."""
        w = self.cfg.watchdog
        return self._batch.checks(self._slot, w.density_band if band is None else band,
                                  w.outside_distance if outside_distance is None
                                  else outside_distance)

    def raise_non_finite(self, *extra) -> None:
        """``Model.raise_non_finite``, the state copied to the host only where the device's
        checks (or ``extra``, host arrays) found a non-finite value."""
        if extra or self.particle_checks().non_finite:
            super().raise_non_finite(*extra)

    def surface_heights(self, xs: np.ndarray) -> np.ndarray:
        """M15 on the device: free-surface height (m above the floor) at each x."""
        return self._batch.surface_heights(self._slot, np.asarray(xs, float),
                                           0.5 * self.derived.dx)

    def wall_pressure(self, xs: np.ndarray, ys: np.ndarray, radius: float) -> np.ndarray:
        """M17 on the device: gauge pressure (Pa) at wall points (xs, ys) averaged over
        ``radius`` (m), 0 where dry (``Model.wall_loads`` integrates it on the host)."""
        p, _ = self._batch.wall_pressure(self._slot, np.asarray(xs, float),
                                         np.asarray(ys, float), radius)
        return p

    @property
    def device_name(self) -> str:
        """The GPU's name (or the simulator's)."""
        from numba import config

        if config.ENABLE_CUDASIM:
            return "numba's CUDA simulator"
        name = cuda.get_current_device().name
        return name.decode() if isinstance(name, bytes) else str(name)

    def describe(self) -> list[str]:
        """``Model.describe`` and the device."""
        return super().describe() + [f"device: cuda ({self.device_name}), float64, neighbours "
                                     "by sorted cell keys at every evaluation (docs/method.md "
                                     "§C19)"]

    # -- checkpoints ------------------------------------------------------------------------
    def snapshot(self) -> dict:
        """``Model.snapshot`` without the neighbour positions: the device keeps no
        neighbour structure across steps (a CPU continuation builds its own). The device
        does not reorder its slots (docs/method.md §C21 is the CPU's)."""
        s = self.state
        arrays = dict(x=s.x, y=s.y, u=s.u, v=s.v, logj=s.logj, mass=s.mass, dv0=s.dv0,
                      ids=s.ids)  # the slots' particles (a CPU checkpoint may have moved them)
        return dict(arrays=arrays, t=self.t, steps=self.steps, dt=self.dt)

    def restore(self, snap: dict) -> None:
        """Continue from a snapshot of either device (neighbour positions, if any, are the
        CPU's and unused here)."""
        self.state  # the host copy current before it is overwritten
        super().restore(snap)
        self._batch.upload(self._slot, self._host)
        self._stale = False
