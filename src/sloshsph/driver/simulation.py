"""The simulation: the time loop around a model, its outputs and its callbacks.

The model (``sloshsph.model.Model``, or ``sloshsph.depth.DepthAveragedModel`` for a
depth-averaged scheme) advances one step; the simulation decides up to
which time (the next output time, so every file has a regular time axis), samples each
output exactly at its own times and calls the callbacks after every step. The watchdog is
a default callback, first in line: a run going unstable stops before anything samples it.
"""

from __future__ import annotations

from ..model import Model
from .factory import make_model
from .watchdog import Diagnostics, Watchdog


class Simulation:
    """A model with outputs and callbacks.

    ``outputs`` are objects with ``schedule`` (a Schedule) and ``sample(sim)``;
    ``callbacks`` are called as ``cb(sim)`` after every step, after the watchdog (pass
    ``watchdog=False`` to go without it, e.g. to look at an unstable state on purpose).
    """

    def __init__(self, model: Model, outputs=(), callbacks=(), watchdog: bool = True):
        self.model = model
        self.watchdog = Watchdog() if watchdog else None
        self.outputs = list(outputs)
        self.callbacks = list(callbacks)

    @classmethod
    def from_config(cls, cfg, **kwargs) -> "Simulation":
        """The simulation of ``cfg`` with the model its scheme's family names
        (``make_model``)."""
        return cls(make_model(cfg), **kwargs)

    # the model's clock and state, read through the simulation by outputs and callbacks
    @property
    def cfg(self):
        return self.model.cfg

    @property
    def derived(self):
        return self.model.derived

    @property
    def state(self):
        return self.model.state

    @property
    def t(self) -> float:
        return self.model.t

    @property
    def steps(self) -> int:
        return self.model.steps

    @property
    def dt(self) -> float:
        return self.model.dt

    @property
    def previous(self):
        return self.model.previous

    @property
    def diagnostics(self) -> Diagnostics:
        return self.watchdog.diagnostics if self.watchdog is not None else Diagnostics()

    # -- the loop ------------------------------------------------------------------------
    def step(self, t_limit: float) -> None:
        """One model step not beyond ``t_limit``, watched, then every callback (outputs
        are sampled by ``run_until`` only)."""
        self._watched_step(t_limit)
        for cb in self.callbacks:
            cb(self)

    def _watched_step(self, t_limit: float) -> None:
        self.model.step(t_limit)
        if self.watchdog is not None:
            self.watchdog(self)

    def run_until(self, t_end: float, eps: float | None = None) -> None:
        """Step to ``t_end``, sampling each output exactly at its own times."""
        eps = 1e-9 * max(t_end, 1.0) if eps is None else eps
        self._sample_due(eps)
        while self.t < t_end - eps:
            self._watched_step(min([t_end] + [o.schedule.next for o in self.outputs]))
            self._sample_due(eps)
            for cb in self.callbacks:
                cb(self)

    def _sample_due(self, eps: float) -> None:
        for o in self.outputs:
            if o.schedule.due(self.t, eps):
                o.sample(self)
                o.schedule.k += 1

    # -- checkpoints ---------------------------------------------------------------------
    def snapshot(self) -> dict:
        """The model's snapshot and the diagnostics: an exact continuation's needs besides
        the configuration and the outputs' counters."""
        return dict(self.model.snapshot(), diag=self.diagnostics.record())

    def restore(self, snap: dict) -> None:
        self.model.restore(snap)
        if self.watchdog is not None:
            self.watchdog.diagnostics = Diagnostics(**snap["diag"])
