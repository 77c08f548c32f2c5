"""The steady-state stop (``run.stop_when_steady``): a callback that ends a run once the
per-period maxima at the chosen probes are steady, by the report's own rule.

Why a stop: a swayed tank started from rest carries a beating transient that dies out in
a few periods, after which every period repeats. The response curve (``sloshsph rao``)
only wants the mean maximum over the steady periods, so periods simulated after enough
of them are steady are spent for nothing; far from resonance the transient is short and
most of a fixed ``run.periods`` is such waste.

One definition of "steady": at the end of each forcing period k (the first probe sample
at or after t = k T) the callback applies ``analysis.periods`` to the record so far, per
chosen probe, exactly as ``metrics.json`` does (``waves.probe_mean_maximum``): windows
one period long from the probe's quiet phase (``quiet_window_start``), their maxima and
ranges, and ``steady_start_from_maxima`` with ``run.steady_rtol`` and
``run.steady_periods``. When every chosen probe is steady it raises
``SteadyStateReached``; the driver ends the run there as ``completed`` and writes
``stopped_steady`` into summary.json. The run's own report then reads the same record
(probes.nc ends at that very sample) and, with the default rtol and periods, finds the
same steady windows.

Exact resume: the callback's state is the probe record and which period ends it has
checked, both recomputed from probes.nc as cut back to the checkpoint
(``io.netcdf.read_probe_record``, float64 as written), so a resumed run checks the same
records at the same samples as an uninterrupted one and stops at the same step.
"""

from __future__ import annotations

import math

import numpy as np

from ..analysis.periods import (period_maxima, period_ranges, quiet_window_start,
                                steady_start_from_maxima)
from ..io.netcdf import read_probe_record

__all__ = ["SteadyStateReached", "SteadyStop", "steady_stop"]


class SteadyStateReached(Exception):
    """Raised by ``SteadyStop`` between two steps: the state is consistent and the run
    ends as completed. ``record`` is summary.json's ``stopped_steady``."""

    def __init__(self, record: dict):
        super().__init__(f"steady at t = {record['t']:.6g} s (forcing period {record['period']})")
        self.record = record


def probe_steadiness(t, eta, period, rtol, min_periods) -> tuple[int | None, int | None]:
    """(first steady window, last complete window) of one probe's record, both None-able,
    with the windows and the rule of ``waves.probe_mean_maximum`` (metrics.json)."""
    t0 = quiet_window_start(t, eta, period)
    maxima = period_maxima(t, eta, period, t0)
    ranges = period_ranges(t, eta, period, t0)
    start = steady_start_from_maxima(maxima, ranges, rtol, min_periods)
    complete = np.flatnonzero(np.isfinite(maxima))
    return start, (int(complete[-1]) if complete.size else None)


class SteadyStop:
    """Callback after every step: at each forcing period's end, stop if steady.

    ``probe_x`` are the recorded probe positions (probes.nc's order), ``chosen`` the
    positions that must be steady; ``t`` and ``eta`` (probe_x, time) seed the record (a
    resumed run's probes.nc), later samples arrive through ``record``."""

    def __init__(self, period: float, probe_x, chosen, rtol: float, periods: int,
                 duration: float = math.inf, t=None, eta=None):
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"the steady-state stop needs a forcing period, got {period!r}")
        probe_x = [float(x) for x in probe_x]
        self.index = [probe_x.index(float(x)) for x in chosen]
        self.probe_x = [probe_x[i] for i in self.index]
        self.period, self.rtol, self.periods = float(period), float(rtol), int(periods)
        self.duration = float(duration)
        self.eps = 1e-9 * max(self.period, 1.0)
        self.t: list[float] = [] if t is None else [float(v) for v in t]
        self.eta: list[np.ndarray] = ([] if eta is None else
                                      [np.array(col, dtype=np.float64) for col in np.asarray(eta).T])
        # the period ends already checked: those at or before the last sample
        self.next_end = self._ends_before(self.t[-1]) + 1 if self.t else 1
        self.checks = 0

    def _ends_before(self, t: float) -> int:
        """The number of forcing periods completed at time ``t`` (to within eps)."""
        return int(math.floor((t + self.eps) / self.period))

    def record(self, t: float, eta) -> None:
        """A probe sample as written (ProbeOutput's listener)."""
        self.t.append(float(t))
        self.eta.append(np.array(eta, dtype=np.float64))

    def __call__(self, sim) -> None:
        if not self.t or self.t[-1] < self.next_end * self.period - self.eps:
            return
        k = self._ends_before(self.t[-1])
        self.next_end = k + 1
        found = self.check()
        if found is not None:
            raise SteadyStateReached(dict(
                period=k, t=self.t[-1], periods_planned=self.duration / self.period,
                periods_saved=max(0.0, (self.duration - self.t[-1]) / self.period),
                steady_periods=self.periods, steady_rtol=self.rtol, probes=found))

    def check(self) -> list[dict] | None:
        """Per chosen probe: its steady windows, if every chosen probe is steady; else None."""
        self.checks += 1
        t = np.asarray(self.t)
        eta = np.stack(self.eta, axis=1)
        found = []
        for i, x in zip(self.index, self.probe_x):
            start, last = probe_steadiness(t, eta[i], self.period, self.rtol, self.periods)
            if start is None:
                return None
            found.append(dict(x_m=x, steady_start_period=start, steady_windows=last - start + 1))
        return found


def steady_stop(sim, outputs) -> SteadyStop | None:
    """The run's steady-state stop (None unless run.stop_when_steady), listening to its
    probe output and seeded from probes.nc when the run continues a checkpoint."""
    run = sim.cfg.run
    if not run.stop_when_steady:
        return None
    probes = next(o for o in outputs if o.name == "probes")
    t = eta = None
    n = probes.writer.n_records
    if n:
        t, eta = read_probe_record(probes.writer.path, n)
    stop = SteadyStop(sim.derived.period, probes.x, run.steady_probes or probes.x,
                      run.steady_rtol, run.steady_periods, sim.derived.duration, t, eta)
    probes.listeners.append(stop.record)
    return stop
