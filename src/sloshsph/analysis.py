"""Bore metrics from run-folder data: plain numpy functions, usable from a notebook.

Everything here works on arrays (times, elevations, particle positions), never on solver
state, so the same functions measure a simulation, an experiment's record or a synthetic
signal. ``run_metrics(handle)`` applies them all to one run folder and returns a
JSON-serialisable dict (the content of ``RUN/report/metrics.json``).

Units: SI throughout (t in s, x and eta in m, speeds in m/s); ratios are stated as such
(``..._over_T``, ``..._over_H``, ``c_over_sqrt_gH``).

Periods of the forcing are numbered from the start of the record: period k covers
t0 + k T <= t < t0 + (k + 1) T (t0 = 0 for a run: the tank starts its sway at t = 0). A
period counts only if the samples cover it completely (to within one sample step);
results for the others are NaN, so that index k always means the same period.
``run_metrics`` shifts t0 per probe to the probe's quiet phase (``quiet_phase``), so that
no wall impact is cut in two by a period boundary.
"""

from __future__ import annotations

import math
import tomllib
from collections import Counter
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from scipy.ndimage import median_filter
from scipy.signal import find_peaks

__all__ = [
    "as_dict",
    "BoreFront",
    "BoreTracking",
    "Breaking",
    "MeanMaximum",
    "PeakCount",
    "RunUp",
    "breaking_per_period",
    "detect_breaking",
    "mean_period_maximum",
    "overturning",
    "peaks_per_period",
    "period_maxima",
    "period_ranges",
    "period_windows",
    "quiet_phase",
    "run_metrics",
    "run_parameters",
    "runup",
    "steady_state_start",
    "track_bore_fronts",
]

GRAVITY = 9.81

# ----------------------------------------------------------------------------- periods


def _sample_step(t: np.ndarray) -> float:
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
    step = _sample_step(t)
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


def steady_state_start(t, eta, period, rtol=0.1, min_periods=3, t0=0.0) -> int | None:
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
    return _steady_start(maxima, ranges, rtol, min_periods)


def _steady_start(maxima, ranges, rtol, min_periods) -> int | None:
    """Walk back from the last complete period while the tail stays in the band."""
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


@dataclass
class MeanMaximum:
    """Result of ``mean_period_maximum`` (values in the unit of eta, m for a probe)."""

    mean: float               #: mean of the per-period maxima over ``periods``
    std: float                #: their standard deviation (0 for a single period)
    periods: list[int]        #: the periods averaged (indices from the start of the record)
    steady: bool              #: True if every period in ``periods`` is in the steady state
    steady_start: int | None  #: first steady period (steady_state_start), None if not reached
    maxima: list[float] = field(default_factory=list)  #: all per-period maxima (NaN: incomplete)


def mean_period_maximum(t, eta, period, last=None, rtol=0.1, min_periods=3, t0=0.0) -> MeanMaximum:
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
    start = _steady_start(maxima, ranges, rtol, min_periods)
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
                     rtol=0.1, min_periods=3, t0=0.0) -> PeakCount:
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
    start = _steady_start(maxima, ranges, rtol, min_periods)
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


# --------------------------------------------------------------------------- bore front


@dataclass
class BoreFront:
    """One tracked passage of a bore front across the tank (``track_bore_fronts``)."""

    direction: int          #: +1 travelling towards +x (left wall to right), -1 the other way
    t: list[float]          #: times (s) of the front positions
    x: list[float]          #: front positions (m from the left wall)
    celerity: float         #: |slope| of the straight-line fit x_front(t) (m/s)
    celerity_first_half: float   #: the same over the half of the path nearer the start wall
    celerity_second_half: float  #: over the half nearer the wall it runs towards

    @property
    def distance(self) -> float:
        return float(abs(self.x[-1] - self.x[0]))


@dataclass
class BoreTracking:
    """Result of ``track_bore_fronts``: celerities in m/s and in units of sqrt(g H)."""

    fronts: list[BoreFront]
    celerity: float                 #: median celerity of the tracked fronts (m/s), NaN if none
    sqrt_gH: float                  #: shallow-water speed sqrt(g H) (m/s)

    @property
    def c_over_sqrt_gH(self) -> float:
        return self.celerity / self.sqrt_gH


def _fit_speed(t, x) -> float:
    t = np.asarray(t, float)
    x = np.asarray(x, float)
    if t.size < 2 or np.ptp(t) == 0:
        return math.nan
    return float(abs(np.polyfit(t - t.mean(), x, 1)[0]))


def _vertex(values, i) -> float:
    """Sub-cell offset in (-0.5, 0.5) of the extremum at i from a parabola through 3 points."""
    if i <= 0 or i >= values.size - 1:
        return 0.0
    a, b, c = values[i - 1], values[i], values[i + 1]
    denom = a - 2.0 * b + c
    if denom == 0 or not np.isfinite(denom):
        return 0.0
    return float(np.clip(0.5 * (a - c) / denom, -0.5, 0.5))


def track_bore_fronts(time, x, eta, depth, gravity=GRAVITY, jump=0.25, base=None,
                      margin=None, max_speed=4.0, max_gap=None, min_distance=None,
                      min_points=5) -> BoreTracking:
    """Track bore fronts in the space-time field ``eta(time, x)`` and measure their speed.

    Why: the paper reads the bore celerity off its time-space plots (figures 4, 6, 7): the
    front leaves a wall at about sqrt(g H) and may speed up to 2 sqrt(g H) before the
    impact. Here the front is the steepest face of the free surface, followed from time to
    time:

    1. ``eta`` (m, shape (time, x), tank frame) is median-filtered over 3 neighbouring x
       (removes one-cell spikes of the SPH surface extraction, e.g. a column momentarily
       read as dry under an overturning jet); NaN counts as dry (-H).
    2. The jump across each x, J_d(x) = d (eta(x - b/2) - eta(x + b/2)) over a base b
       (default: H rounded to an even number of grid cells, at least two), measures a face facing direction d (+1 for a
       front running towards +x, water higher behind it). A front is a maximum of J_d of
       at least ``jump`` x H: a bore raises the level by a sizeable fraction of the depth
       over about one depth, while the smooth part of the wave and particle-scale noise
       (one spacing, dx = H/ppd) change it by less over that base. The position is refined
       between grid points by a parabola through the three values at the maximum.
    3. Tracking: a front is picked up at the strongest face in the interior (more than
       ``margin`` from both walls, default 0.1 L: run-up and reflection at a wall make the
       steepest faces there but are not a travelling front), then followed at later times
       by the strongest face in the window it can reach, between one grid cell behind its
       last position and ``max_speed`` x sqrt(g H) times the elapsed time ahead of it
       (4 sqrt(gH): twice the fastest front the paper reports). It ends after ``max_gap``
       s without a qualifying face (default 10 samples; ``run_metrics`` uses 0.05 T) or
       when its window leaves the interior.
    4. A track counts if it covers at least ``min_distance`` (default 0.3 L) with at least
       ``min_points`` positions; its celerity is the slope of a least-squares straight line
       x_front(t), also fitted separately over the halves of its path (leaving a wall,
       arriving at the other).

    ``celerity`` is the median over the fronts (robust to one badly tracked passage).
    Returns a ``BoreTracking``; ``c_over_sqrt_gH`` is NaN when no front qualified.
    """
    time = np.asarray(time, dtype=float)
    x = np.asarray(x, dtype=float)
    eta = np.asarray(eta, dtype=float)
    if eta.shape != (time.size, x.size):
        raise ValueError(f"eta must have shape (time, x) = ({time.size}, {x.size}), got {eta.shape}")
    depth = float(depth)
    c_ref = math.sqrt(gravity * depth)
    result = BoreTracking([], math.nan, c_ref)
    if time.size < 2 or x.size < 5:
        return result
    dxg = float(np.median(np.diff(x)))
    length = float(x[-1] - x[0])
    half = max(1, int(round(0.5 * (depth if base is None else float(base)) / dxg)))
    margin = 0.1 * length if margin is None else float(margin)
    min_distance = 0.3 * length if min_distance is None else float(min_distance)
    step = _sample_step(time)
    max_gap = 10 * step if max_gap is None else float(max_gap)

    field_ = np.where(np.isfinite(eta), eta, -depth)
    field_ = median_filter(field_, size=(1, 3), mode="nearest")
    # J[:, i] is the jump centred on x[i + half]; positions xc.
    drop = field_[:, :-2 * half] - field_[:, 2 * half:]
    xc = x[half:x.size - half]
    interior = (xc >= x[0] + margin) & (xc <= x[-1] - margin)
    threshold = jump * depth

    for direction in (+1, -1):
        strength = direction * drop
        track_t: list[float] = []
        track_x: list[float] = []
        last_t = -math.inf

        def close():
            if len(track_t) >= min_points and abs(track_x[-1] - track_x[0]) >= min_distance:
                result.fronts.append(_make_front(direction, track_t, track_x))
            track_t.clear()
            track_x.clear()

        for n in range(time.size):
            row = strength[n]
            if track_t:
                elapsed = time[n] - last_t
                if elapsed > max_gap:
                    close()
            if track_t:
                x_last = track_x[-1]
                reach = max_speed * c_ref * (time[n] - last_t)
                if direction > 0:
                    lo, hi = x_last - dxg, x_last + reach + dxg
                else:
                    lo, hi = x_last - reach - dxg, x_last + dxg
                window = interior & (xc >= lo) & (xc <= hi)
            else:
                window = interior
            if not np.any(window):
                if track_t:
                    close()
                continue
            candidates = np.flatnonzero(window)
            i = int(candidates[np.argmax(row[candidates])])
            if row[i] < threshold:
                continue
            pos = xc[i] + _vertex(row, i) * dxg
            track_t.append(float(time[n]))
            track_x.append(float(pos))
            last_t = time[n]
        close()

    result.fronts.sort(key=lambda f: f.t[0])
    if result.fronts:
        result.celerity = float(np.median([f.celerity for f in result.fronts]))
    return result


def _make_front(direction, t, x) -> BoreFront:
    t = np.asarray(t, float)
    x = np.asarray(x, float)
    middle = 0.5 * (x[0] + x[-1])
    first = (x - middle) * direction <= 0  # the half of the path nearer the start
    speeds = []
    for part in (first, ~first):
        speeds.append(_fit_speed(t[part], x[part]) if np.count_nonzero(part) >= 3 else math.nan)
    return BoreFront(direction, [float(v) for v in t], [float(v) for v in x], _fit_speed(t, x),
                     speeds[0], speeds[1])


# ----------------------------------------------------------------------------- breaking


def overturning(x, y, dx, bin_width=2.0, gap=2.5, min_above=2, reach=2):
    """Columns where the free surface overturns in one particle snapshot.

    Why: a plunging front or a falling jet puts fluid above air; in a vertical column the
    particles are then split into layers separated by an air gap. How:

    1. The fluid particles (x, y in m, tank frame) are binned into columns ``bin_width`` x dx
       wide (two spacings: each column then holds at least one particle per layer of a
       regular lattice, so an ordinary layer shows no gap).
    2. Within a column, sorted by height, two consecutive particles further apart than
       ``gap`` x dx mark a gap (a compressed or sheared lattice spreads to about 1.5 dx,
       so 2.5 dx means at least one missing layer). It counts only if at least
       ``min_above`` particles of the column lie above it: one particle flying on its own
       is spray, not an overturning sheet.
    3. The gap must be air, open to the side: some column within ``reach`` columns has its
       highest particle below the middle of the gap, or holds no particle at all (inside
       the span of the fluid). A closed void inside the fluid, as the disordered lattice
       of a coarse SPH run makes now and then, is therefore not breaking; an overhanging
       lip ahead of a plunging front, or a jet over a thin layer, is.

    Returns the x (m) of the centres of the overturning columns (empty if none).
    """
    x = np.asarray(x, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if x.size == 0:
        return np.array([])
    width = bin_width * dx
    x_min = float(x.min())
    col = np.floor((x - x_min) / width).astype(np.int64)
    n_cols = int(col.max()) + 1
    top = np.full(n_cols, -np.inf)  # an empty column: air down to the floor
    np.maximum.at(top, col, y)
    order = np.lexsort((y, col))
    col, ys = col[order], y[order]
    hits = []
    bounds = np.flatnonzero(np.diff(col)) + 1
    for seg_col, seg_y in zip(np.split(col, bounds), np.split(ys, bounds)):
        if seg_y.size < 1 + min_above:
            continue
        c = int(seg_col[0])
        gaps = np.flatnonzero(np.diff(seg_y) > gap * dx)
        # particles above gap j: seg_y.size - (j + 1)
        gaps = gaps[seg_y.size - (gaps + 1) >= min_above]
        if gaps.size == 0:
            continue
        side = np.r_[top[max(c - reach, 0):c], top[c + 1:c + 1 + reach]]
        middle = 0.5 * (seg_y[gaps] + seg_y[gaps + 1])
        if side.size and np.any(side.min() < middle):
            hits.append(x_min + (c + 0.5) * width)
    return np.array(hits, dtype=float)


def detect_breaking(x, y, dx, **kwargs) -> np.ndarray:
    """Per snapshot: True where the surface overturns (``overturning``) anywhere.

    ``x``, ``y``: arrays of shape (snapshot, particle) in m; keyword arguments go to
    ``overturning``.
    """
    x = np.atleast_2d(np.asarray(x, dtype=float))
    y = np.atleast_2d(np.asarray(y, dtype=float))
    return np.array([overturning(xi, yi, dx, **kwargs).size > 0 for xi, yi in zip(x, y)], dtype=bool)


@dataclass
class Breaking:
    """Result of ``breaking_per_period``."""

    per_snapshot: list[bool]          #: overturning in each snapshot
    per_period: list[bool | None]     #: any overturning snapshot in the period (None: no snapshot)
    fraction_per_period: list[float]  #: share of that period's snapshots that overturn


def breaking_per_period(time, x, y, dx, period, t0=0.0, **kwargs) -> Breaking:
    """Breaking detected in particle snapshots (``detect_breaking``), aggregated per period.

    ``time`` (s) are the snapshot times; a period counts as breaking if any of its
    snapshots shows an overturning surface. Periods follow ``period_windows``.
    """
    flags = detect_breaking(x, y, dx, **kwargs)
    per_period: list[bool | None] = []
    fraction: list[float] = []
    for idx in period_windows(time, period, t0):
        if idx is None:
            per_period.append(None)
            fraction.append(math.nan)
        else:
            per_period.append(bool(np.any(flags[idx])))
            fraction.append(float(np.mean(flags[idx])))
    return Breaking([bool(f) for f in flags], per_period, fraction)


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


# ------------------------------------------------------------------------- run folder


def _jsonable(value: Any) -> Any:
    """Nested lists/dicts of plain Python values, NaN and inf as None (strict JSON)."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return [_jsonable(v) for v in value.tolist()]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else None
    return value


def _over(values, scale):
    return [v / scale if v is not None and math.isfinite(v) else math.nan for v in values]


def run_parameters(handle) -> dict[str, Any]:
    """The quantities the metrics need, from a run folder's config.toml and probes.nc.

    Keys: ``case``, ``period`` (s), ``fill_depth`` (m), ``tank_length`` (m),
    ``tank_height`` (m), ``gravity`` (m/s^2), ``dx`` (m; NaN if unknown), ``config`` (the
    parsed config.toml, {} if unreadable). The probes.nc attributes win over config.toml.
    """
    try:
        cfg = tomllib.loads(handle.config_text)
    except (FileNotFoundError, tomllib.TOMLDecodeError):
        cfg = {}
    derived = cfg.get("derived", {})
    tank = cfg.get("tank", {})
    attrs = handle.probes.attrs
    return {
        "case": str(attrs.get("case") or cfg.get("name", "")),
        "period": float(attrs.get("period", derived.get("period", math.nan))),
        "fill_depth": float(attrs.get("fill_depth", derived.get("fill_depth", math.nan))),
        "tank_length": float(tank.get("length", 1.0)),
        "tank_height": float(tank.get("height", 0.5)),
        "gravity": float(cfg.get("fluid", {}).get("gravity", GRAVITY)),
        "dx": float(derived.get("dx", math.nan)),
        "config": cfg,
    }


def run_metrics(handle, rtol=0.1, min_periods=3, celerity_periods=2) -> dict[str, Any]:
    """All bore metrics of one run folder (a ``RunHandle``) as a JSON-serialisable dict.

    Keys (NaN is written as null). Per-period lists of a probe use windows
    [t0 + k T, t0 + (k + 1) T) with the probe's own ``period_t0_s`` = (quiet phase - 1) T
    (``quiet_phase``: boundaries in the trough between two impacts, so no run-up is split;
    entry 0 is then the incomplete start-up, null). ``breaking`` uses the forcing periods
    [k T, (k + 1) T).

    - ``case``, ``period_s`` (T), ``fill_depth_m`` (H), ``sqrt_gH_m_s``, ``dx_m``,
      ``tank_length_m``, ``n_periods`` (complete periods in probes.nc), ``status`` (of the run).
    - ``probes``: one entry per probe: ``x_m``, ``wall`` (``left``/``right``, the nearer),
      ``distance_to_wall_m``, ``period_t0_s``, ``period_maxima_m`` and ``period_maxima_over_H`` (per period),
      ``steady_start_period`` (first steady period or null), ``mean_max_m``,
      ``mean_max_over_H``, ``mean_max_periods`` (periods averaged), ``steady`` (whether those
      are steady; see ``mean_period_maximum``), ``peaks_per_period`` (counts per period),
      ``peaks_mean``, ``peaks_mode``, ``peaks_periods`` (see ``peaks_per_period``).
    - ``celerity``: bore fronts tracked in surface.nc over the last ``celerity_periods``
      periods (``track_bore_fronts``): ``c_m_s`` (median over fronts), ``c_over_sqrt_gH``,
      ``window_s`` ([start, end]), ``fronts`` (each: ``direction`` +1/-1, ``t_start_s``,
      ``t_end_s``, ``x_start_m``, ``x_end_m``, ``c_m_s``, ``c_over_sqrt_gH``,
      ``c_first_half_over_sqrt_gH``, ``c_second_half_over_sqrt_gH``); null without surface.nc.
    - ``breaking``: from particles.nc (``breaking_per_period``): ``per_period`` (true/false,
      null for a period without snapshots), ``fraction_per_period``, ``any``, ``criterion``
      (the bin, gap and particle-count thresholds used); null without particles.nc.
    - ``runup``: ``left`` and ``right``, for the probe nearest each wall (``runup``):
      ``probe_x_m``, ``period_t0_s``, ``max_m``, ``max_over_H``, ``t_max_over_T``, ``t_impact_over_T``,
      ``delay_over_T`` (per period), ``mean_delay_over_T`` (over the last ``min_periods``
      periods with a delay).
    """
    p = run_parameters(handle)
    probes = handle.probes
    t = probes["time"].values.astype(float)
    probe_x = probes["probe_x"].values.astype(float)
    eta = probes["eta"].transpose("probe_x", "time").values.astype(float)
    T, H, g, L, dx = p["period"], p["fill_depth"], p["gravity"], p["tank_length"], p["dx"]
    c_ref = math.sqrt(g * H)
    floor = 0.5 * dx if math.isfinite(dx) else 0.0
    windows = period_windows(t, T)
    status = handle.status

    out: dict[str, Any] = {
        "case": p["case"], "status": status, "period_s": T, "fill_depth_m": H,
        "sqrt_gH_m_s": c_ref, "dx_m": dx, "tank_length_m": L,
        "n_periods": int(sum(w is not None for w in windows)),
    }

    entries = []
    for i, xp in enumerate(probe_x):
        wall = "left" if xp <= 0.5 * L else "right"
        t0 = (quiet_phase(t, eta[i], T) - 1.0) * T
        mm = mean_period_maximum(t, eta[i], T, rtol=rtol, min_periods=min_periods, t0=t0)
        pk = peaks_per_period(t, eta[i], T, min_prominence=floor, rtol=rtol,
                              min_periods=min_periods, t0=t0)
        entries.append({
            "x_m": float(xp), "wall": wall,
            "distance_to_wall_m": float(xp if wall == "left" else L - xp), "period_t0_s": t0,
            "period_maxima_m": mm.maxima, "period_maxima_over_H": _over(mm.maxima, H),
            "steady_start_period": mm.steady_start, "mean_max_m": mm.mean,
            "mean_max_over_H": mm.mean / H, "mean_max_periods": mm.periods, "steady": mm.steady,
            "peaks_per_period": pk.counts, "peaks_mean": pk.mean, "peaks_mode": pk.mode,
            "peaks_periods": pk.periods,
        })
    out["probes"] = entries

    # Celerity over the last periods of the space-time field.
    try:
        surf = handle.surface
    except FileNotFoundError:
        out["celerity"] = None
    else:
        ts = surf["time"].values.astype(float)
        xs = surf["x"].values.astype(float)
        es = surf["eta"].transpose("time", "x").values.astype(float)
        t_end = ts[-1] if ts.size else 0.0
        t_start = max(ts[0] if ts.size else 0.0, t_end - celerity_periods * T)
        sel = ts >= t_start
        tracking = track_bore_fronts(ts[sel], xs, es[sel], H, gravity=g, max_gap=0.05 * T)
        out["celerity"] = {
            "c_m_s": tracking.celerity, "c_over_sqrt_gH": tracking.c_over_sqrt_gH,
            "window_s": [t_start, t_end],
            "fronts": [{
                "direction": f.direction, "t_start_s": f.t[0], "t_end_s": f.t[-1],
                "x_start_m": f.x[0], "x_end_m": f.x[-1], "c_m_s": f.celerity,
                "c_over_sqrt_gH": f.celerity / c_ref,
                "c_first_half_over_sqrt_gH": f.celerity_first_half / c_ref,
                "c_second_half_over_sqrt_gH": f.celerity_second_half / c_ref,
            } for f in tracking.fronts],
        }

    try:
        parts = handle.particles
    except FileNotFoundError:
        out["breaking"] = None
    else:
        criterion = {"bin_width_dx": 2.0, "gap_dx": 2.5, "min_above": 2, "reach_columns": 2}
        br = breaking_per_period(parts["time"].values.astype(float), parts["x"].values,
                                 parts["y"].values, dx, T, bin_width=criterion["bin_width_dx"],
                                 gap=criterion["gap_dx"], min_above=criterion["min_above"],
                                 reach=criterion["reach_columns"])
        out["breaking"] = {"per_period": br.per_period, "fraction_per_period": br.fraction_per_period,
                           "any": any(bool(v) for v in br.per_period), "criterion": criterion}

    walls = {}
    for wall, i in (("left", int(np.argmin(probe_x))), ("right", int(np.argmax(probe_x)))):
        t0 = (quiet_phase(t, eta[i], T) - 1.0) * T
        ru = runup(t, eta[i], T, t0=t0)
        delays = [d for d in ru.delay_over_T if math.isfinite(d)]
        walls[wall] = {
            "probe_x_m": float(probe_x[i]), "period_t0_s": t0, "max_m": ru.maxima, "max_over_H": _over(ru.maxima, H),
            "t_max_over_T": _over(ru.t_max, T), "t_impact_over_T": _over(ru.t_impact, T),
            "delay_over_T": ru.delay_over_T,
            "mean_delay_over_T": float(np.mean(delays[-min_periods:])) if delays else math.nan,
        }
    out["runup"] = walls
    return _jsonable(out)


def as_dict(result) -> dict[str, Any]:
    """A result dataclass of this module as a JSON-serialisable dict."""
    return _jsonable(asdict(result))
