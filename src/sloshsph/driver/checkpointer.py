"""The checkpointer: a callback that writes checkpoint.npz on schedule and ends the loop
after a stop request (README, Reliability)."""

from __future__ import annotations

import math
import time
from pathlib import Path

from ..io.checkpoint import write_checkpoint
from .signals import Stopped, StopRequest


class Checkpointer:
    """Callback after every step: stops on a stop request, writes checkpoint.npz every
    ``checkpoint.interval`` simulated and ``checkpoint.wall_interval`` wall seconds."""

    def __init__(self, folder: Path, sim, outputs, stop: StopRequest,
                 wall_time, on_save=None):
        c = sim.cfg.checkpoint
        self.folder, self.outputs, self.stop = folder, outputs, stop
        self.wall_time, self.on_save = wall_time, on_save
        self.interval, self.wall_interval = c.interval, c.wall_interval
        self.next_t = self._after(sim.t)
        self.last_wall = time.monotonic()
        self.saved_t: float | None = None
        self.saved_steps: int | None = None
        self.count = 0
        self.seconds = 0.0  # wall time spent writing checkpoints (and the flushes they need)

    def _after(self, t: float) -> float:
        if self.interval <= 0:
            return math.inf
        return (math.floor(t / self.interval * (1 + 1e-12)) + 1) * self.interval

    def __call__(self, sim) -> None:
        if self.stop.signal is not None:
            raise Stopped(self.stop.signal)
        if sim.t >= self.next_t * (1 - 1e-12) or (
                self.wall_interval > 0 and time.monotonic() - self.last_wall >= self.wall_interval):
            self.save(sim)

    def counters(self) -> dict[str, int]:
        return {o.name: o.schedule.k for o in self.outputs}

    def save(self, sim, flush: bool = True) -> None:
        start = time.perf_counter()
        if flush:  # the files must hold every record the counters count
            for o in self.outputs:
                o.flush()
        write_checkpoint(self.folder, sim, self.counters(), self.wall_time())
        self.last_wall = time.monotonic()
        self.next_t = self._after(sim.t)
        self.saved_t, self.saved_steps = sim.t, sim.steps
        self.count += 1
        self.seconds += time.perf_counter() - start
        if self.on_save is not None:
            self.on_save(sim)
