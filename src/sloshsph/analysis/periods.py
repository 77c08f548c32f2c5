"""Forcing periods of a record: their sample windows, the quiet phase, per-period reducers
and the steady state.

Periods of the forcing are numbered from the start of the record: period k covers
t0 + k T <= t < t0 + (k + 1) T (t0 = 0 for a run: the tank starts its sway at t = 0). A
period counts only if the samples cover it completely (to within one sample step);
results for the others are NaN, so that index k always means the same period.
``run_metrics`` shifts t0 per probe to the probe's quiet phase (``quiet_phase``), so that
no wall impact is cut in two by a period boundary.

Units: SI throughout (t in s, eta in m).
"""

from __future__ import annotations

import math

import numpy as np

from ..constants import STEADY_MIN_PERIODS, STEADY_RTOL

__all__ = [
    "period_maxima",
    "period_ranges",
    "period_windows",
    "quiet_phase",
    "quiet_window_start",
    "sample_step",
    "steady_start_from_maxima",
    "steady_state_start",
]


def sample_step(t: np.ndarray) -> float:
    """Median spacing of the sample times ``t`` (s); 0 for fewer than two samples."""
    if t.size < 2:
        return 0.0
    return float(np.median(np.diff(t)))


def period_windows(t, period, t0=0.0) -> list[np.ndarray | None]:
    """Sample indices of each forcing period in ``t`` (s); None for incomplete periods.

    Entry k holds the indices with t0 + k T <= t < t0 + (k + 1) T. The list runs over the
    periods that end inside the record (to within one sample step, since the record's
    last sample may fall a rounding error short of the period end); a period whose start
    is not covered (a record starting late) is None.
    """
    t = np.asarray(t, dtype=float)
    period = float(period)
    if not (math.isfinite(period) and period > 0):
        raise ValueError(f"period must be a positive number of seconds, got {period!r}")
    if t.size < 2:
        return []
    step = sample_step(t)
    n = int(math.floor((t[-1] - t0 + step) / period + 1e-9))
    phase = (t - t0) / period
    windows: list[np.ndarray | None] = []
    for k in range(max(n, 0)):
        if t[0] - t0 > k * period + step:
            windows.append(None)
            continue
        idx = np.flatnonzero((phase >= k) & (phase < k + 1))
        windows.append(idx if idx.size else None)
    return windows


def quiet_phase(t, eta, period, bins=40) -> float:
    """Phase (fraction of the period in [0, 1)) at which ``eta`` is lowest on average.

    Why: per-period statistics need period boundaries where nothing happens. With the
    boundaries at multiples of T (the forcing's phase 0), the run-up at the left wall of a
    swayed tank falls right on them and one event is split over two periods; the right
    wall's falls half a period later. The quiet phase is the centre of the phase bin
    (``bins`` per period) with the lowest mean of ``eta`` over the record: the trough
    between two impacts. Pass ``t0 = (phase - 1) T`` to the per-period functions to put
    the boundaries there (period 0 is then the incomplete start-up stretch, NaN).
    """
    t = np.asarray(t, dtype=float)
    eta = np.asarray(eta, dtype=float)
    ok = np.isfinite(eta)
    if not np.any(ok):
        return 0.0
    phase = np.mod(t[ok] / float(period), 1.0)
    which = np.minimum((phase * bins).astype(np.int64), bins - 1)
    sums = np.bincount(which, weights=eta[ok], minlength=bins)
    counts = np.bincount(which, minlength=bins)
    mean = np.where(counts > 0, sums / np.maximum(counts, 1), np.inf)
    return float((np.argmin(mean) + 0.5) / bins)


def quiet_window_start(t, eta, period) -> float:
    """t0 (s) = (quiet_phase - 1) T: the start of a probe's windows, one period before its
    first quiet phase (window 0 is then the incomplete start-up). The one choice of the
    windows shared by metrics.json, the sweep table and the steady-state stop."""
    return (quiet_phase(t, eta, period) - 1.0) * float(period)


def _per_period(t, eta, period, t0, reducer) -> np.ndarray:
    eta = np.asarray(eta, dtype=float)
    out = []
    for idx in period_windows(t, period, t0):
        values = None if idx is None else eta[idx]
        if values is None or not np.any(np.isfinite(values)):
            out.append(np.nan)
        else:
            out.append(reducer(values))
    return np.array(out, dtype=float)


def period_maxima(t, eta, period, t0=0.0) -> np.ndarray:
    """Maximum of ``eta`` in each forcing period (same unit as eta, m for a probe).

    Why: the paper's response measure (its figure 1, centre) is the average maximum wave
    height per period at the 5 cm probe. Entry k is the maximum over period k; NaN where
    the period is not fully covered or holds no finite sample (a dry probe records NaN,
    ignored here).
    """
    return _per_period(t, eta, period, t0, np.nanmax)


def period_ranges(t, eta, period, t0=0.0) -> np.ndarray:
    """Crest-to-trough range max - min of ``eta`` in each forcing period (m)."""
    return _per_period(t, eta, period, t0, lambda v: float(np.nanmax(v) - np.nanmin(v)))


def steady_state_start(t, eta, period, rtol=STEADY_RTOL, min_periods=STEADY_MIN_PERIODS,
                       t0=0.0) -> int | None:
    """First period of the steady state of ``eta``, or None if it is not reached.

    Rule: the per-period maxima have reached a steady state from period s on when all of
    them, from s to the last complete period, lie within a band of width
    ``rtol`` x (the median per-period range max - min over those periods), and there are
    at least ``min_periods`` of them. s is found by walking back from the last complete
    period, one period at a time, until adding the next earlier one breaks the band (so
    it is the earliest s for which every later start also satisfies the rule). Periods
    are those of ``period_windows`` (``t0`` shifts their boundaries).

    Why this rule: a swayed tank started from rest carries a beating transient (free
    sloshing plus forced response) that dies out over several periods; once it has, the
    maxima repeat. Measuring the band against the signal's own crest-to-trough range makes
    the test scale-free (it works for a 5 mm linear response and a 10 cm run-up alike)
    and, unlike a tolerance relative to the maximum itself, stays meaningful when the
    maxima are near the still level. ``rtol = 0.1`` accepts period-to-period scatter of a
    tenth of the wave height, the size of the particle-scale noise of a coarse SPH free
    surface (one particle spacing at 6-10 particles per wave height). The band is grown
    from the end of the record, so the end of a transient counts as steady only once its
    maxima are inside the band (a slow growth within rtol is accepted, by design).
    """
    maxima = period_maxima(t, eta, period, t0)
    ranges = period_ranges(t, eta, period, t0)
    return steady_start_from_maxima(maxima, ranges, rtol, min_periods)


def steady_start_from_maxima(maxima, ranges, rtol, min_periods) -> int | None:
    """``steady_state_start``'s rule on given per-period maxima and ranges: walk back from
    the last complete period while the tail stays in the band."""
    m = np.asarray(maxima, dtype=float)
    r = np.asarray(ranges, dtype=float)
    finite = np.flatnonzero(np.isfinite(m) & np.isfinite(r))
    if finite.size == 0:
        return None
    end = int(finite[-1])
    best = None
    for s in range(end, -1, -1):
        if not (math.isfinite(m[s]) and math.isfinite(r[s])):
            break
        tail = m[s:end + 1]
        if np.max(tail) - np.min(tail) > rtol * float(np.median(r[s:end + 1])):
            break
        best = s
    if best is None or end - best + 1 < min_periods:
        return None
    return best
