"""Flow regime of a run (standing wave, bore, undular bore, breaking) from one probe.

A crude rule on the shape of the probe signal nearest 5 cm from the left wall, used for
the sweep table's ``regime`` column and the markers of ``sloshsph rao``'s plots. It is
its own quantity with its own windows (the last half of the forcing periods [kT, (k+1)T)),
not a wave height: the mean maximum is ``waves.probe_mean_maximum``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.signal import find_peaks

from .periods import period_windows

__all__ = ["PROBE_X", "REGIMES", "classify_regime"]

REGIMES = ("standing wave", "bore", "undular bore", "breaking")
"""What :func:`classify_regime` answers (or "unknown" when the signal cannot tell)."""


def _last_half_windows(time_s: np.ndarray, period: float) -> list[np.ndarray]:
    """Index arrays of the complete forcing periods in the last half of the record.

    The windows of ``periods.period_windows`` ([kT, (k+1)T), complete when the samples
    reach its end); the last half is the last max(1, n // 2) of n periods: the start-up
    transient is left out.
    """
    if time_s.size < 2 or not (math.isfinite(period) and period > 0):
        return []
    windows = period_windows(time_s, period)
    first = len(windows) - max(1, len(windows) // 2)
    return [w for w in windows[max(first, 0):] if w is not None and w.size >= 2]


# Regime rule (classify_regime). Constants, and why:
STEEP_LAG_PERIODS = 1 / 40  # rise measured over T/40 (13 samples at C47's period): spans
                            # the probe's sample-to-sample jitter, short enough to see a front
STEEP_BORE = 3.0            # a sine scores 1; a step of the whole range within T/40 scores
                            # 1/sin(pi/40) = 12.7. Measured at 5 cm, omega/omega1 = 1.0, 6 per
                            # depth: 1.7 in the smooth first period, 5-8 once the bore forms
FRONT_MIN = 0.2            # and that rise must be at least 0.2 H: off resonance (omega/omega1
                            # = 1.6, 1.8) the coarse runs' small, irregular signals score S = 3-4
                            # with rises of 0.05-0.07 H; the bores at 1.0 rise by 0.5-0.7 H
PEAK_PROMINENCE = 0.25      # crests count if they stand out by a quarter of the period's range
PEAKS_UNDULAR = 1.5         # more than one crest per period on average: a wave train
JUMP_BREAKING = 1.6         # (H + max)/(H + min): Favre's undular bores exist up to a depth
                            # ratio of about 1.28 across the front; the reflection at the wall
                            # 5 cm away raises that to about 1.6 (shallow-water jump relations)
PROBE_X = 0.05              # m from the left wall: the seed's eta2 probe


def classify_regime(handle, probe_x: float = PROBE_X) -> str:
    """Flow regime from the shape of the probe signal nearest ``probe_x`` (m).

    Over the complete periods of the last half of the run, with a the half range of eta:

    1. front: the largest rise of eta over T/40 in each period; the steepness S is that
       rise over the rise of a sine of the same period and range (2 a sin(pi/40)). With the
       medians over the periods, S < 3 or a rise below 0.2 H: "standing wave".
    2. crests per period P (peaks with prominence >= a quarter of the range). P >= 1.5:
       "undular bore" (the wave train behind the front).
    3. jump J = (H + max eta)/(H + min eta), median over the periods. J >= 1.6: "breaking";
       otherwise "bore".

    "unknown" when there is no complete period or no finite signal. A crude rule from one
    probe; replace it freely (the sweep table takes whatever string it returns).
    """
    probes = handle.probes
    xs = np.asarray(probes["probe_x"].values, float)
    if xs.size == 0:
        return "unknown"
    i = int(np.argmin(np.abs(xs - probe_x)))
    t = np.asarray(probes["time"].values, float)
    eta = np.asarray(probes["eta"].transpose("probe_x", "time").values[i], float)
    period = float(probes.attrs.get("period", math.nan))
    depth = float(probes.attrs.get("fill_depth", math.nan))
    windows = _last_half_windows(t, period)
    finite = np.isfinite(eta)
    if not windows or finite.sum() < 8 or not math.isfinite(depth):
        return "unknown"
    eta = np.interp(t, t[finite], eta[finite])  # a dry or splashed sample: bridge the gap
    step = float(np.median(np.diff(t)))
    lag = max(1, int(round(STEEP_LAG_PERIODS * period / step)))
    steep, front, jump, ranges = [], [], [], []
    for w in windows:
        seg = eta[w]
        lo, hi = float(seg.min()), float(seg.max())
        ranges.append(hi - lo)
        if hi - lo <= 1e-3 * depth:  # flat: nothing moves at the probe
            steep.append(0.0)
            front.append(0.0)
            jump.append(1.0)
            continue
        end = min(w[-1] + lag, eta.size - 1)
        window_eta = eta[w[0]:end + 1]
        rise = float(np.max(window_eta[lag:] - window_eta[:-lag])) if window_eta.size > lag else 0.0
        sine_rise = (hi - lo) * math.sin(math.pi * lag * step / period)
        steep.append(rise / sine_rise)
        front.append(rise / depth)
        jump.append((depth + hi) / (depth + lo) if depth + lo > 1e-3 * depth else math.inf)
    if np.median(steep) < STEEP_BORE or np.median(front) < FRONT_MIN:
        return "standing wave"
    span = eta[windows[0][0]:windows[-1][-1] + 1]
    peaks, _ = find_peaks(span, prominence=PEAK_PROMINENCE * float(np.median(ranges)))
    if peaks.size / len(windows) >= PEAKS_UNDULAR:
        return "undular bore"
    return "breaking" if np.median(jump) >= JUMP_BREAKING else "bore"
