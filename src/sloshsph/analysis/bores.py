"""Bore fronts in the space-time field eta(t, x) (surface.nc): tracking and celerity.

Units: SI (t in s, x and eta in m, speeds in m/s); ``c_over_sqrt_gH`` is the celerity in
units of the shallow-water speed sqrt(g H).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import median_filter

from ..constants import GRAVITY
from .periods import sample_step

__all__ = ["BoreFront", "BoreTracking", "track_bore_fronts"]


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
    step = sample_step(time)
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
