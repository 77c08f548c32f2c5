"""The spread of an ensemble: statistics over members, the per-period maxima and their
phases of one record, and wall-pressure impacts (sloshsph ensemble; docs/guide.md,
"Ensembles").

Statistics over the members (axis 0), ignoring NaN (a failed member, a dry probe):

* ``mean``; ``std`` the sample standard deviation, ddof = 1 (unbiased variance: the
  members are a sample of the distribution of runs); ``sem`` = std / sqrt(n), the standard
  error of the mean, n the finite members; ``q05``, ``q50``, ``q95`` numpy's quantiles
  (method "linear", numpy's default); ``min``, ``max`` and ``range`` = max - min.

An impact on a pressure sensor is a local maximum of p above a threshold, at least a
quarter period after the previous one; the default threshold is the sensor's
hydrostatic pressure rho g (H - y)+ plus rho g H (a dynamic excess of one fill depth of
water), ``impact_threshold`` (Pa, gauge) replaces it. Its rise time is the time from the
last sample before the peak at or below base + 10 % of (peak - base), base the
hydrostatic pressure, to the peak.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from .periods import period_maxima, period_windows

__all__ = ["STATISTICS", "RISE_FRACTION", "default_impact_threshold", "impacts",
           "maxima_and_phases", "spread"]

STATISTICS = ("mean", "std", "sem", "q05", "q50", "q95", "min", "max", "range", "n")
RISE_FRACTION = 0.1
"""The rise time starts where p last was at base + this fraction of (peak - base)."""


def spread(values, axis: int = 0) -> dict[str, np.ndarray]:
    """The statistics of STATISTICS over ``axis`` (members), NaN ignored; where fewer
    than two values are finite, std and sem are NaN (and everything where none is)."""
    v = np.moveaxis(np.asarray(values, dtype=float), axis, 0)
    n = np.isfinite(v).sum(axis=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN slices, n < 2: NaN
        mean = np.nanmean(v, axis=0)
        std = np.where(n > 1, np.nanstd(v, axis=0, ddof=1), np.nan)
        if v.size:
            q05, q50, q95 = np.nanquantile(v, [0.05, 0.5, 0.95], axis=0)
        else:  # numpy drops the quantiles' axis of an empty array (no complete period)
            q05 = q50 = q95 = np.full(v.shape[1:], np.nan)
        lo, hi = np.nanmin(v, axis=0), np.nanmax(v, axis=0)
    return {"mean": mean, "std": std, "sem": std / np.sqrt(np.maximum(n, 1)), "q05": q05,
            "q50": q50, "q95": q95, "min": lo, "max": hi, "range": hi - lo, "n": n}


def maxima_and_phases(t, signal, period, t0=0.0, periods: int | None = None):
    """(maxima, phases): the maximum of ``signal`` in each forcing period (analysis.periods'
    windows from ``t0``) and its phase, (t_max - t0)/T - k in [0, 1) within period k;
    NaN where a period is incomplete or dry. ``periods`` pads or cuts to that length."""
    t = np.asarray(t, dtype=float)
    signal = np.asarray(signal, dtype=float)
    maxima = period_maxima(t, signal, period, t0)
    phases = np.full(maxima.shape, np.nan)
    for k, idx in enumerate(period_windows(t, period, t0)):
        if idx is None or not np.any(np.isfinite(signal[idx])):
            continue
        i = idx[np.nanargmax(signal[idx])]
        phases[k] = (t[i] - t0) / period - k
    if periods is not None:
        maxima, phases = (_fit(a, periods) for a in (maxima, phases))
    return maxima, phases


def _fit(a: np.ndarray, n: int) -> np.ndarray:
    out = np.full(n, np.nan)
    out[:min(n, a.size)] = a[:n]
    return out


def default_impact_threshold(density: float, gravity: float, fill_depth: float,
                             y: float) -> float:
    """Pa: the sensor's hydrostatic pressure rho g (H - y)+ plus rho g H."""
    return density * gravity * (max(fill_depth - y, 0.0) + fill_depth)


def impacts(t, p, threshold: float, period: float, base: float = 0.0) -> dict[str, np.ndarray]:
    """Every impact of the pressure record ``p`` (Pa) at times ``t`` (s): {"time", "peak",
    "rise"} arrays (s, Pa, s), in time order. ``base`` (Pa) the hydrostatic pressure the
    rise time counts from (module docstring)."""
    from scipy.signal import find_peaks

    t = np.asarray(t, dtype=float)
    p = np.asarray(p, dtype=float)
    clean = np.where(np.isfinite(p), p, -np.inf)
    step = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    distance = max(1, int(math.floor(0.25 * period / step))) if step > 0 else 1
    index, _ = find_peaks(clean, height=threshold, distance=distance)
    rise = np.empty(index.size)
    for j, i in enumerate(index):
        level = base + RISE_FRACTION * (p[i] - base)
        below = np.flatnonzero(clean[:i] <= level)
        rise[j] = t[i] - t[below[-1]] if below.size else t[i] - t[0]
    return {"time": t[index], "peak": p[index], "rise": rise}
