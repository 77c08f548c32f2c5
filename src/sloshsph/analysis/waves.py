"""Wave heights at a probe: THE mean maximum, peaks per period, wall run-up.

Plain numpy functions on a probe record (t in s, eta in m above the still level), so the
same definitions measure a simulation, an experiment's record or a synthetic signal.
Periods are those of ``periods.period_windows`` (``t0`` shifts their boundaries).
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field

import numpy as np
from scipy.signal import find_peaks

from ..constants import STEADY_MIN_PERIODS, STEADY_RTOL
from .periods import (period_maxima, period_ranges, period_windows, quiet_window_start,
                      steady_start_from_maxima)

__all__ = [
    "MeanMaximum",
    "PeakCount",
    "RunUp",
    "mean_period_maximum",
    "peaks_per_period",
    "probe_mean_maximum",
    "runup",
    "window_mean",
]


@dataclass
class MeanMaximum:
    """Result of ``mean_period_maximum`` (values in the unit of eta, m for a probe)."""

    mean: float               #: mean of the per-period maxima over ``periods``
    std: float                #: their standard deviation (0 for a single period)
    periods: list[int]        #: the periods averaged (indices from the start of the record)
    steady: bool              #: True if every period in ``periods`` is in the steady state
    steady_start: int | None  #: first steady period (steady_state_start), None if not reached
    maxima: list[float] = field(default_factory=list)  #: all per-period maxima (NaN: incomplete)


def mean_period_maximum(t, eta, period, last=None, rtol=STEADY_RTOL,
                        min_periods=STEADY_MIN_PERIODS, t0=0.0) -> MeanMaximum:
    """Mean of the per-period maxima, over the steady periods or the last ``last`` periods.

    Why: the paper's response curve is the mean maximum elevation once the response has
    settled, so the steady state has to be detected, not assumed. Which periods are used:

    - ``last=None``: every steady period (``steady_state_start``) if the steady state is
      reached; otherwise the last ``min_periods`` complete periods (or all there are), and
      ``steady`` is False so the caller knows the mean still contains transient.
    - ``last=N``: the last N complete periods; ``steady`` says whether all of them are in
      the detected steady state.
    """
    maxima = period_maxima(t, eta, period, t0)
    ranges = period_ranges(t, eta, period, t0)
    start = steady_start_from_maxima(maxima, ranges, rtol, min_periods)
    complete = [k for k in range(len(maxima)) if math.isfinite(maxima[k])]
    if last is not None:
        last = int(last)
        if last < 1:
            raise ValueError(f"last must be >= 1, got {last}")
        used = complete[-last:]
    elif start is not None:
        used = [k for k in complete if k >= start]
    else:
        used = complete[-min_periods:]
    values = maxima[used] if used else np.array([])
    steady = bool(used) and start is not None and all(k >= start for k in used)
    return MeanMaximum(
        mean=float(np.mean(values)) if values.size else math.nan,
        std=float(np.std(values)) if values.size else math.nan,
        periods=[int(k) for k in used],
        steady=steady,
        steady_start=start,
        maxima=[float(v) for v in maxima],
    )


def probe_mean_maximum(t, eta, period, rtol=STEADY_RTOL,
                       min_periods=STEADY_MIN_PERIODS) -> tuple[float, MeanMaximum]:
    """THE mean maximum wave height of one probe record: ``(t0, MeanMaximum)``.

    One definition for every consumer: ``metrics.json`` (``run_metrics``, a probe's
    ``mean_max_m``) and the sweep table (``member_metrics``, ``eta_max_mean_x<probe>``,
    hence the response curve of ``sloshsph rao``) both call this, so they agree exactly for
    the same run. The rule:

    1. Windows one period T long start at the probe's quiet phase, t0 = (quiet_phase - 1) T
       (no impact is cut in two; window 0 is the incomplete start-up, NaN).
    2. ``mean_period_maximum`` with ``last=None``: the mean of the maxima of the steady
       windows (``steady_state_start``: band of ``rtol`` x the median range over at least
       ``min_periods`` windows). Without a steady state the mean is over the last
       ``min_periods`` complete windows (all of them if fewer) and ``steady`` is False:
       a run that has not settled still gets a number, flagged as transient.
    3. NaN only without a complete window (a record that does not reach one period past
       its first quiet phase, e.g. a one-period run) or without a finite sample.

    ``t0`` (s) is returned so that other per-window statistics (``window_mean``) use the
    same windows.
    """
    t0 = quiet_window_start(t, eta, period)
    return t0, mean_period_maximum(t, eta, period, rtol=rtol, min_periods=min_periods, t0=t0)


def window_mean(t, eta, period, periods, t0=0.0) -> float:
    """Mean of the finite samples of ``eta`` in the windows ``periods`` (indices of
    ``period_windows(t, period, t0)``); NaN if there are none. With the windows of
    ``probe_mean_maximum`` this is the mean level over the periods its mean maximum uses."""
    eta = np.asarray(eta, dtype=float)
    windows = period_windows(t, period, t0)
    chosen = [windows[k] for k in periods if k < len(windows) and windows[k] is not None]
    samples = eta[np.concatenate(chosen)] if chosen else np.array([])
    samples = samples[np.isfinite(samples)]
    return float(samples.mean()) if samples.size else math.nan


# ------------------------------------------------------------------------------- peaks


@dataclass
class PeakCount:
    """Result of ``peaks_per_period``."""

    counts: list[float]      #: distinct peaks in each period (NaN: incomplete period)
    peak_times: list[float]  #: times (s) of all peaks counted
    periods: list[int]       #: periods that ``mean`` and ``mode`` summarise
    mean: float              #: mean count over ``periods``
    mode: int | None         #: most frequent count over ``periods`` (on a tie, the latest)
    steady: bool             #: True if ``periods`` are the detected steady periods


def peaks_per_period(t, eta, period, prominence=0.15, min_prominence=0.0, last=None,
                     rtol=STEADY_RTOL, min_periods=STEADY_MIN_PERIODS, t0=0.0) -> PeakCount:
    """Number of distinct peaks of ``eta`` per forcing period.

    Why: near resonance the wall probes see the bore followed by a train of secondary
    waves (the undular bore of Chester & Bones 1968; the paper counts four peaks of eta_1
    per period for C48 and three for C47). How: ``scipy.signal.find_peaks`` over the whole
    record (so a peak on a period boundary is counted once), keeping peaks whose
    topographic prominence (how far the peak stands above the higher of the two troughs
    separating it from higher ground) is at least

        max(prominence x (crest-to-trough range of eta in that period), min_prominence).

    The relative part makes the count independent of the response amplitude: a secondary
    wave of an undular bore is a sizeable fraction of the bore height (a third to a half
    in the paper's records), whereas the particle-scale wiggles of an SPH free surface
    and the probe's quantisation are a few per cent of it; 0.15 sits between. The
    absolute floor ``min_prominence`` (m) guards the linear regime, where the range is
    itself comparable to the noise (``run_metrics`` passes half a particle spacing).
    Samples that are NaN (a dry probe) are set to the record's minimum, i.e. counted as
    troughs. Peaks are assigned to the period containing them.

    ``mean``/``mode`` summarise the steady periods of eta (``steady_state_start``), or the
    last ``last`` periods, or, without a steady state, the last ``min_periods`` periods.
    """
    t = np.asarray(t, dtype=float)
    eta = np.asarray(eta, dtype=float)
    windows = period_windows(t, period, t0)
    counts = np.full(len(windows), np.nan)
    if not np.any(np.isfinite(eta)) or not windows:
        return PeakCount([float(c) for c in counts], [], [], math.nan, None, False)
    filled = np.where(np.isfinite(eta), eta, np.nanmin(eta))
    ranges = period_ranges(t, eta, period, t0)
    # Per-sample prominence threshold: that of the period the sample lies in (samples
    # outside complete periods get the median, which only matters for edge peaks).
    required = np.full(t.size, float(np.nanmedian(ranges)) if np.any(np.isfinite(ranges)) else 0.0)
    for idx, r in zip(windows, ranges):
        if idx is not None and math.isfinite(r):
            required[idx] = r
    required = np.maximum(prominence * required, float(min_prominence))
    # find_peaks takes a scalar minimum prominence; filter per peak afterwards.
    peaks, props = find_peaks(filled, prominence=0.0)
    keep = props["prominences"] >= required[peaks] if peaks.size else np.array([], bool)
    peaks = peaks[keep]
    for k, idx in enumerate(windows):
        if idx is not None:
            counts[k] = float(np.count_nonzero((peaks >= idx[0]) & (peaks <= idx[-1])))
    maxima = period_maxima(t, eta, period, t0)
    start = steady_start_from_maxima(maxima, ranges, rtol, min_periods)
    complete = [k for k in range(len(counts)) if math.isfinite(counts[k])]
    if last is not None:
        used = complete[-int(last):]
    elif start is not None:
        used = [k for k in complete if k >= start]
    else:
        used = complete[-min_periods:]
    values = [int(counts[k]) for k in used]
    mode = None
    if values:
        tally = Counter(values)
        best = max(tally.values())
        # On a tie the latest period's count wins: the record's end is nearest the steady state.
        mode = next(v for v in reversed(values) if tally[v] == best)
    return PeakCount(
        counts=[float(c) for c in counts],
        peak_times=[float(x) for x in t[peaks]],
        periods=[int(k) for k in used],
        mean=float(np.mean(values)) if values else math.nan,
        mode=mode,
        steady=bool(used) and start is not None and all(k >= start for k in used),
    )


# ------------------------------------------------------------------------------ run-up


@dataclass
class RunUp:
    """Result of ``runup``: per-period maxima and impact-to-maximum delays."""

    maxima: list[float]        #: maximum elevation per period (m; NaN: incomplete)
    t_max: list[float]         #: time of that maximum (s)
    t_impact: list[float]      #: bore arrival before it (s; NaN if not found)
    delay_over_T: list[float]  #: (t_max - t_impact) / T


def runup(t, eta, period, method="threshold", t0=0.0) -> RunUp:
    """Wall run-up per period and the delay from the bore's impact to the run-up maximum.

    Use the probe nearest to the wall (1 cm). Why: when a bore hits a wall the water first
    jumps up with the front's arrival and then keeps climbing the wall; the paper finds
    the maximum about T/6 after the impact for its steep-wave case. How, for each period:
    the maximum (value and time t_max); the lowest point in the half period before it (the
    trough ahead of the bore); the impact is the bore's arrival between the two:

    - ``method="threshold"`` (default): the first upward crossing, after that trough, of
      the level midway between trough and maximum (linear interpolation between samples).
      Robust to sample noise: it needs no derivative.
    - ``method="steepest"``: the time of the fastest rise, max d eta/dt, between trough
      and maximum.

    The delay is (t_max - t_impact)/T (dimensionless). Times in s, eta in m.
    """
    if method not in ("threshold", "steepest"):
        raise ValueError(f"unknown method {method!r}; expected 'threshold' or 'steepest'")
    t = np.asarray(t, dtype=float)
    eta = np.asarray(eta, dtype=float)
    period = float(period)
    result = RunUp([], [], [], [])
    for idx in period_windows(t, period, t0):
        values = None if idx is None else eta[idx]
        if values is None or not np.any(np.isfinite(values)):
            for lst in (result.maxima, result.t_max, result.t_impact, result.delay_over_T):
                lst.append(math.nan)
            continue
        i_max = int(idx[np.nanargmax(values)])
        result.maxima.append(float(eta[i_max]))
        result.t_max.append(float(t[i_max]))
        before = np.flatnonzero((t >= t[i_max] - 0.5 * period) & (t <= t[i_max]))
        seg = eta[before]
        impact = math.nan
        if before.size >= 3 and np.any(np.isfinite(seg[:-1])):
            i_low = int(np.nanargmin(seg))
            rise_t = t[before[i_low:]]
            rise = seg[i_low:]
            if rise.size >= 2:
                if method == "threshold":
                    level = 0.5 * (rise[0] + rise[-1])
                    up = np.flatnonzero((rise[:-1] < level) & (rise[1:] >= level))
                    if up.size:
                        j = int(up[0])
                        frac = (level - rise[j]) / (rise[j + 1] - rise[j])
                        impact = float(rise_t[j] + frac * (rise_t[j + 1] - rise_t[j]))
                else:
                    rate = np.diff(rise) / np.diff(rise_t)
                    if np.any(np.isfinite(rate)):
                        j = int(np.nanargmax(rate))
                        impact = float(0.5 * (rise_t[j] + rise_t[j + 1]))
        result.t_impact.append(impact)
        result.delay_over_T.append((t[i_max] - impact) / period if math.isfinite(impact) else math.nan)
    return result
