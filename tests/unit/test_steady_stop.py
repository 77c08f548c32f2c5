"""The steady-state stop (driver/steady.py) on synthetic probe records: it stops at the
first forcing-period end where the report's rule finds enough steady windows, not
before; never on a growing record; only the chosen probes count; a record seeded from a
file (a resume) stops where the uninterrupted one does."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sloshsph.analysis import probe_mean_maximum
from sloshsph.driver.steady import SteadyStateReached, SteadyStop

PERIOD = 2.0
STEP = 0.005
PROBES = [0.01, 0.05]


def _record(amplitudes_01, amplitudes_05):
    """Samples of two probes, eta = A_k sin(2 pi t / T) with A_k constant over forcing
    period k: each window of the report (one period from the quiet phase, the trough at
    0.75 T) holds one crest, so window k's maximum is A_k."""
    n = len(amplitudes_05)
    t = np.arange(int(round(n * PERIOD / STEP)) + 1) * STEP
    k = np.minimum((t / PERIOD + 1e-9).astype(int), n - 1)
    wave = np.sin(2 * math.pi * t / PERIOD)
    eta = np.vstack([np.asarray(amplitudes_01)[k] * wave, np.asarray(amplitudes_05)[k] * wave])
    return t, eta


# window 3 on at 0.02; window 2's 0.03 is 0.01 away, outside the band 0.1 x range (~0.004)
SETTLING = [0.05, 0.04, 0.03, 0.02, 0.02, 0.02, 0.02, 0.02, 0.02, 0.02]
GROWING = [0.01 * (1 + k) for k in range(10)]


def _feed(stop, t, eta, start=0):
    """Feed samples from index ``start`` as the driver does (the probe output's listener,
    then the callback after the step); returns (index of the stopping sample, record)."""
    for i in range(start, t.size):
        stop.record(t[i], eta[:, i])
        try:
            stop(None)
        except SteadyStateReached as exc:
            return i, exc.record
    return None, None


def test_stops_at_the_first_period_end_with_enough_steady_windows():
    t, eta = _record(GROWING, SETTLING)
    stop = SteadyStop(PERIOD, PROBES, [0.05], rtol=0.1, periods=3, duration=10 * PERIOD)
    i, record = _feed(stop, t, eta)
    # steady windows 3, 4, 5; window 5 ends at about 5.76 T, so the first period end that
    # sees three of them is t = 6 T (at 5 T only windows 3 and 4 were complete)
    assert i is not None and t[i] == pytest.approx(6 * PERIOD, abs=1e-12)
    assert record["period"] == 6 and record["t"] == t[i]
    assert record["probes"] == [{"x_m": 0.05, "steady_start_period": 3, "steady_windows": 3}]
    assert record["periods_saved"] == pytest.approx(4.0)
    assert stop.checks == 6  # once per period end (1 T ... 6 T), not once per sample
    # the report's own function on the record where the run stops: the same steady windows
    _, mm = probe_mean_maximum(t[:i + 1], eta[1, :i + 1], PERIOD)
    assert mm.steady and mm.steady_start == 3 and mm.periods == [3, 4, 5]
    assert mm.mean == pytest.approx(0.02, rel=1e-9)


def test_more_steady_periods_wait_longer():
    t, eta = _record(GROWING, SETTLING)
    stop = SteadyStop(PERIOD, PROBES, [0.05], rtol=0.1, periods=5, duration=10 * PERIOD)
    i, record = _feed(stop, t, eta)
    assert record["period"] == 8 and record["probes"][0]["steady_windows"] == 5


def test_never_stops_on_a_growing_record():
    t, eta = _record(SETTLING, GROWING)
    stop = SteadyStop(PERIOD, PROBES, [0.05], rtol=0.1, periods=3, duration=10 * PERIOD)
    assert _feed(stop, t, eta) == (None, None)
    assert stop.checks == 10


def test_every_chosen_probe_must_be_steady():
    t, eta = _record(GROWING, SETTLING)
    stop = SteadyStop(PERIOD, PROBES, PROBES, rtol=0.1, periods=3, duration=10 * PERIOD)
    assert _feed(stop, t, eta) == (None, None)  # the 1 cm probe keeps growing


def test_a_seeded_record_stops_where_the_uninterrupted_one_does():
    """A resume rebuilds the record from probes.nc up to the checkpoint's sample: the
    period ends already checked are not checked again, and the stop is the same."""
    t, eta = _record(GROWING, SETTLING)
    ref = SteadyStop(PERIOD, PROBES, [0.05], rtol=0.1, periods=3, duration=10 * PERIOD)
    i_ref, rec_ref = _feed(ref, t, eta)
    for cut in (1, 400, 401, 1000, 1001, 1100):  # 400 samples = 1 T: before, at, after ends
        seeded = SteadyStop(PERIOD, PROBES, [0.05], rtol=0.1, periods=3, duration=10 * PERIOD,
                            t=t[:cut], eta=eta[:, :cut])
        i, rec = _feed(seeded, t, eta, start=cut)
        assert (i, rec) == (i_ref, rec_ref), cut
        assert seeded.checks == ref.checks - math.floor((t[cut - 1] + 1e-9) / PERIOD), cut


def test_needs_a_forcing_period():
    with pytest.raises(ValueError, match="forcing period"):
        SteadyStop(math.nan, PROBES, [0.05], rtol=0.1, periods=3)
