"""Grid convergence (analysis/convergence.py, docs/method.md §V11) on manufactured
sequences f = f0 + C h^p, where the observed order and the extrapolation have exact
answers, for constant and non-constant refinement ratios. Tolerances are
round-off: the order comes from differences of the values, as small as 4e-6 (C h^2 at 18
per depth) on values of 0.7, so their relative round-off is up to ~1e-16 x 0.7/4e-6 ~ 2e-11
(measured: 9e-12 at worst); rel 1e-9 on the order, abs 1e-12 on the extrapolation; oscillating and diverging ladders get their verdicts and
no order; the two-grid GCI uses the assumed order and Fs = 3."""

from __future__ import annotations

import math

import pytest

from sloshsph.analysis.convergence import (FS_THREE_GRIDS, FS_TWO_GRIDS, gci, grid_convergence,
                                           observed_order, richardson, verdict)

F0, C = 0.71, 0.35


def _manufactured(h, p, f0=F0, c=C):
    return [f0 + c * x ** p for x in h]


@pytest.mark.parametrize("p", [1.0, 2.0, 1.37])
@pytest.mark.parametrize("h", [
    (0.06 / 18, 0.06 / 12, 0.06 / 8),   # the default ladder 8, 12, 18 per depth: r = 1.5
    (0.01, 0.02, 0.04),                 # r = 2
    (0.01, 0.015, 0.027),               # r21 = 1.5, r32 = 1.8: the iterative form
])
def test_manufactured_sequences_give_their_order_and_limit(h, p):
    f = _manufactured(h, p)
    assert observed_order(h, f) == pytest.approx(p, rel=1e-9)
    g = grid_convergence(list(reversed(h)), list(reversed(f)))  # any order of the grids
    assert g.verdict == "converging" and g.order_observed
    assert 0.0 < g.ratio < 1.0
    assert g.h == tuple(sorted(h))
    assert g.order == pytest.approx(p, rel=1e-9)
    assert g.extrapolated == pytest.approx(F0, abs=1e-12)
    # the band of G4: 1.25 |f2 - f1|/(r21^p - 1) = 1.25 |f1 - f0| for an exact power law
    assert g.safety_factor == FS_THREE_GRIDS
    assert g.uncertainty == pytest.approx(1.25 * abs(f[0] - F0), rel=1e-9)
    assert g.gci == pytest.approx(g.uncertainty / f[0], rel=1e-12)
    assert abs(g.extrapolated - g.values[0]) < g.uncertainty  # the limit lies in the band


def test_richardson_removes_the_leading_error_term():
    h1, h2 = 0.01, 0.015
    f1, f2 = _manufactured([h1, h2], 2.0)
    assert richardson(f1, f2, h2 / h1, 2.0) == pytest.approx(F0, abs=1e-14)
    # with the wrong order the extrapolation misses, by what the order error implies
    assert abs(richardson(f1, f2, h2 / h1, 1.0) - F0) > 1e-5


def test_a_fourth_coarser_grid_is_kept_but_the_three_finest_decide():
    h = [0.01, 0.015, 0.0225, 0.06]
    f = _manufactured(h[:3], 2.0) + [5.0]  # the coarsest is far off the curve
    g = grid_convergence(h, f)
    assert g.values == tuple(f) and g.order == pytest.approx(2.0, rel=1e-9)
    assert g.extrapolated == pytest.approx(F0, abs=1e-12)


def test_an_oscillating_ladder_has_no_order_and_a_wide_band():
    h = [0.01, 0.015, 0.0225]
    f = [0.70, 0.74, 0.66]  # up, then down: R = 0.04/(-0.08) < 0
    assert verdict(*f) == "oscillating"
    assert math.isnan(observed_order(h, f))
    g = grid_convergence(h, f)
    assert g.verdict == "oscillating" and g.ratio == pytest.approx(-0.5)
    assert math.isnan(g.order) and math.isnan(g.extrapolated)
    assert g.uncertainty == pytest.approx(3.0 * (0.74 - 0.66))  # G5


def test_a_diverging_ladder_has_no_order_and_no_band():
    h = [0.01, 0.015, 0.0225]
    f = [0.50, 0.62, 0.66]  # the finer pair differs more than the coarser: R = 3
    g = grid_convergence(h, f)
    assert g.verdict == "diverging" and g.ratio == pytest.approx(3.0)
    assert math.isnan(g.order) and math.isnan(g.extrapolated) and math.isnan(g.uncertainty)
    assert math.isnan(observed_order(h, f))


def test_equal_values_and_missing_ones():
    h = [0.01, 0.015, 0.0225]
    assert grid_convergence(h, [0.7, 0.7, 0.7]).verdict == "converged"
    # the finest pair agrees (peaks per period often do): R = 0 (not -0), an unbounded order
    g = grid_convergence(h, [0.7, 0.7, 0.6])
    assert g.verdict == "converging" and math.copysign(1.0, g.ratio) == 1.0 and g.ratio == 0.0
    assert g.order == math.inf and g.extrapolated == 0.7 and g.uncertainty == 0.0
    g = grid_convergence(h, [0.7, math.nan, 0.6])  # a failed member
    assert g.verdict == "undefined" and math.isnan(g.order) and math.isnan(g.uncertainty)


def test_two_grids_use_the_assumed_order_and_safety_factor_three():
    h = [0.01, 0.02]
    f1, f2 = _manufactured(h, 1.0)
    g = grid_convergence(h, [f1, f2])  # the default assumed order is 1
    assert g.verdict == "two grids" and not g.order_observed and g.order == 1.0
    assert g.safety_factor == FS_TWO_GRIDS
    # U = 3 |f2 - f1|/(2 - 1) = 3 C h1; with the true order the extrapolation is exact
    assert g.uncertainty == pytest.approx(3.0 * C * 0.01, rel=1e-12)
    assert g.extrapolated == pytest.approx(F0, abs=1e-13)
    band, rel = gci(f1, f2, 2.0, 2.0, FS_TWO_GRIDS)  # an assumed order 2: a narrower band
    assert band == pytest.approx(3.0 * C * 0.01 / 3.0, rel=1e-12) and rel == band / f1
    assert grid_convergence(h, [f1, f2], assumed_order=2.0).uncertainty == pytest.approx(band)


def test_bad_ladders_are_refused():
    with pytest.raises(ValueError, match="two grids"):
        grid_convergence([0.01], [1.0])
    with pytest.raises(ValueError, match="distinct"):
        grid_convergence([0.01, 0.01, 0.02], [1.0, 1.0, 2.0])
