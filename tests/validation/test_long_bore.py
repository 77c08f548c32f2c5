"""Issue 14: a long forced run at the lowest filling keeps its bore (docs/method.md §13).

``bouscasse2013`` (H/L = 0.03, A = 0.07 m, omega/omega1 = 1.231) at 4 particles per depth
for 8 periods: the coarsest resolution the configuration allows, where the defect showed
soonest. Without particle shifting the bore at 5 cm held 2-4 periods and then fell to
about 0.44 of its height (maxima 0.043, 0.064, 0.050, 0.041, 0.029, 0.028, 0.028 m in
windows 0-6; 4,345 wall crossings, 8.2 per particle), with shifting it holds (0.049,
0.065, 0.069, 0.068, 0.068, 0.064, 0.063 m; phase 0.86-0.88 T from window 2; 68 crossings).
"""

import numpy as np
import pytest

from sloshsph.analysis.periods import period_windows
from sloshsph.config import load_config

from simruns import simulate

PROBE = 0.05


@pytest.fixture(scope="module")
def bore():
    over = {"numerics.particles_per_depth": 4, "run.periods": 8.0}
    period = load_config("bouscasse2013", overrides=over).derived().period
    sim, rec = simulate("bouscasse2013", over, 8.0 * period, [PROBE], 0.005)
    t, eta, _, _ = rec.arrays()
    maxima, phases = [], []
    for k, w in enumerate(period_windows(t, period, t0=0.25 * period)):
        if w is None:
            continue
        i = w[np.argmax(eta[w, 0])]
        maxima.append(eta[i, 0])
        phases.append(t[i] / period - k)
    return sim, np.array(maxima), np.array(phases)


def test_bore_height_is_steady_from_the_fourth_period(bore):
    # the criterion: each maximum within 10 % of their median from window 3 on
    _, maxima, _ = bore
    late = maxima[3:]
    assert late.size >= 4
    assert np.all(np.abs(late - np.median(late)) <= 0.1 * np.median(late)), maxima


def test_bore_does_not_collapse(bore):
    # a collapsed run is steady too (0.028 m from window 4 without shifting): the late
    # bore must keep 80 % of the height it reached in windows 1-2 (0.44 before the fix)
    _, maxima, _ = bore
    assert np.median(maxima[3:]) >= 0.8 * np.max(maxima[1:3]), maxima


def test_bore_phase_is_steady(bore):
    # the criterion: the bore's arrival phase steady within 0.03 T
    _, _, phases = bore
    late = phases[3:]
    assert np.all(np.abs(late - np.median(late)) <= 0.03), phases


def test_wall_crossings_stay_rare(bore):
    # 8.2 per particle before the fix, 0.13 after; a layer is one particle thick here, so
    # the 1 % target of the default resolution is not asked of this run: 0.25 per particle
    # (twice the measured value) separates the two by a factor 30
    sim, _, _ = bore
    assert sim.diagnostics.reflected / sim.state.n < 0.25
