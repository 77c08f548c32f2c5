"""Bore metrics from run-folder data: plain numpy functions, usable from a notebook.

Everything here works on arrays (times, elevations, particle positions), never on solver
state, so the same functions measure a simulation, an experiment's record or a synthetic
signal. ``run_metrics(handle)`` applies them all to one run folder and returns a
JSON-serialisable dict (the content of ``RUN/report/metrics.json``); ``member_metrics``
gives a sweep-table row from the same definitions.

Rooms: ``periods`` (windows, quiet phase, steady state), ``waves`` (THE mean maximum,
peaks, run-up), ``bores`` (front tracking, celerity), ``breaking`` (overturning),
``regimes`` (the sweep's regime rule), ``metrics`` (a run folder's metrics),
``convergence`` (observed order, Richardson extrapolation, GCI of a resolution ladder).

Units: SI throughout (t in s, x and eta in m, speeds in m/s); ratios are stated as such
(``..._over_T``, ``..._over_H``, ``c_over_sqrt_gH``).
"""

from __future__ import annotations

from .bores import BoreFront, BoreTracking, track_bore_fronts
from .breaking import Breaking, breaking_per_period, detect_breaking, overturning
from .convergence import GridConvergence, grid_convergence
from .metrics import (as_dict, member_metrics, probe_label, run_metrics, run_parameters,
                      scalar_metrics)
from .periods import period_maxima, period_ranges, period_windows, quiet_phase, steady_state_start
from .regimes import PROBE_X, REGIMES, classify_regime
from .waves import (MeanMaximum, PeakCount, RunUp, mean_period_maximum, peaks_per_period,
                    probe_mean_maximum, runup, window_mean)

__all__ = [
    "PROBE_X",
    "REGIMES",
    "BoreFront",
    "BoreTracking",
    "Breaking",
    "GridConvergence",
    "MeanMaximum",
    "PeakCount",
    "RunUp",
    "as_dict",
    "breaking_per_period",
    "classify_regime",
    "detect_breaking",
    "grid_convergence",
    "mean_period_maximum",
    "member_metrics",
    "overturning",
    "peaks_per_period",
    "period_maxima",
    "period_ranges",
    "period_windows",
    "probe_label",
    "probe_mean_maximum",
    "quiet_phase",
    "run_metrics",
    "run_parameters",
    "runup",
    "scalar_metrics",
    "steady_state_start",
    "track_bore_fronts",
    "window_mean",
]
