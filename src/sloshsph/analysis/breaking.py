"""Breaking: an overturning free surface in particle snapshots (particles.nc)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .periods import period_windows

__all__ = ["Breaking", "breaking_per_period", "detect_breaking", "overturning"]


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
