"""Output schedules: regularly spaced times at which an output samples the run."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass
class Schedule:
    """Regularly spaced output times k*interval (interval 0 = never); ``k`` counts the
    samples taken, so a resumed output continues its own time axis."""

    interval: float
    k: int = 0

    @property
    def next(self) -> float:
        return math.inf if self.interval <= 0 else self.k * self.interval

    def due(self, t: float, eps: float) -> bool:
        return self.interval > 0 and t >= self.next - eps
