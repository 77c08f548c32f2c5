"""The response curve's error bars (sweeps/rao_uncertainty.py, issue 12 point 3) on fake
sweep-table rows: per point, the values over the resolutions give grid_convergence's own
verdict and band (dx = H/ppd), and the regime is kept only where every resolution shows
it. Also the sweep that ``rao --ppd`` runs: the resolution as a second varied key."""

from __future__ import annotations

import math

import pytest

from sloshsph.analysis.convergence import grid_convergence
from sloshsph.errors import ConfigError
from sloshsph.sweeps.rao import rao_sweep
from sloshsph.sweeps.rao_uncertainty import UNDECIDED, reduce_resolutions, with_resolutions

PPD = "numerics.particles_per_depth"
COLUMN = "eta_max_mean_x0.05"


def _row(ratio, ppd, value, regime="standing wave", status="completed", depth_ratio=0.06):
    return {"member": f"frequency_ratio-{ratio}_particles_per_depth-{ppd}", PPD: ppd,
            "status": status, "frequency_ratio": ratio, "depth_ratio": depth_ratio,
            "amplitude_ratio": 0.03, "tank_length": 1.0, "regime": regime, COLUMN: value}


def test_two_resolutions_give_the_two_grid_gci_and_the_common_regime():
    rows = [_row(1.0, 6, 0.050), _row(1.0, 9, 0.047), _row(1.2, 9, 0.020, "bore"),
            _row(1.2, 6, 0.031, "standing wave")]  # any order; regimes differ at 1.2
    points = reduce_resolutions(rows)
    assert [p["frequency_ratio"] for p in points] == [1.0, 1.2]
    for point, values in zip(points, ([0.050, 0.047], [0.031, 0.020])):
        g = grid_convergence([0.06 / 6, 0.06 / 9], values)
        assert point["verdict"] == g.verdict == "two grids"
        assert point["uncertainty"] == pytest.approx(g.uncertainty, rel=1e-12)
        # Fs = 3, p = 1, r = 1.5: U = 3 |f2 - f1| / 0.5 = 6 |f2 - f1|, about the finest value
        assert point["uncertainty"] == pytest.approx(6 * abs(values[1] - values[0]), rel=1e-12)
        assert point["extrapolated"] == pytest.approx(g.extrapolated, rel=1e-12)
        assert (point["value_ppd6"], point["value_ppd9"]) == tuple(values)
        assert point["finest_ppd"] == 9
    assert points[0]["regime"] == "standing wave"
    assert (points[1]["regime_ppd6"], points[1]["regime_ppd9"]) == ("standing wave", "bore")
    assert points[1]["regime"] == UNDECIDED


def test_three_resolutions_observed_order_and_oscillating_band():
    h = [0.06 / 13, 0.06 / 9, 0.06 / 6]
    converging = [0.0400 + 0.5 * x for x in h]            # order 1 exactly
    oscillating = [0.043, 0.046, 0.040]                    # finest first: R < 0
    rows = [_row(1.0, p, v) for p, v in zip((13, 9, 6), converging)]
    rows += [_row(1.4, p, v, "bore") for p, v in zip((13, 9, 6), oscillating)]
    first, second = reduce_resolutions(rows)
    g = grid_convergence(h, converging)
    assert first["verdict"] == g.verdict == "converging"
    assert first["order"] == pytest.approx(1.0, rel=1e-9)
    assert first["uncertainty"] == pytest.approx(g.uncertainty, rel=1e-12)
    assert first["extrapolated"] == pytest.approx(0.04, abs=1e-12)
    g = grid_convergence(h, oscillating)
    assert second["verdict"] == g.verdict == "oscillating"
    assert second["uncertainty"] == pytest.approx(3 * (0.046 - 0.040), rel=1e-12)
    assert second["regime"] == "bore"


def test_a_failed_member_leaves_its_point_undefined_and_failed():
    rows = [_row(1.0, 6, 0.05), _row(1.0, 9, None, regime="", status="failed")]
    (point,) = reduce_resolutions(rows)
    assert point["verdict"] == "undefined" and math.isnan(point["uncertainty"])
    assert point["regime"] == "failed" and point["status"] == "failed"
    assert point["regime_ppd6"] == "standing wave" and point["regime_ppd9"] == "failed"


def test_points_are_kept_apart_by_depth():
    rows = [_row(1.0, 6, 0.05), _row(1.0, 9, 0.05), _row(1.0, 6, 0.1, depth_ratio=0.1),
            _row(1.0, 9, 0.1, depth_ratio=0.1)]
    points = reduce_resolutions(rows)
    assert [p["depth_ratio"] for p in points] == [0.06, 0.1]
    assert all(p["uncertainty"] == 0.0 for p in points)  # equal values: no band


def test_the_resolution_becomes_a_second_varied_key():
    base = rao_sweep(ratios=[1.0, 1.2], overrides={"run.periods": 2})
    assert [m.name for m in base.members] == ["frequency_ratio-1.0", "frequency_ratio-1.2"]
    sweep = with_resolutions(base, [9, 6])
    assert sweep.out == base.out
    assert [m.name for m in sweep.members] == [
        "frequency_ratio-1.0_particles_per_depth-6", "frequency_ratio-1.0_particles_per_depth-9",
        "frequency_ratio-1.2_particles_per_depth-6", "frequency_ratio-1.2_particles_per_depth-9"]
    assert [m.config.numerics.particles_per_depth for m in sweep.members] == [6, 9, 6, 9]
    assert all(m.config.run.periods == 2 and m.config.run.stop_when_steady
               for m in sweep.members)  # the rao defaults and --set reach every member
    assert PPD not in sweep.set


@pytest.mark.parametrize("overrides, key", [({PPD: 12}, PPD), ({"numerics.dx": 0.01}, "numerics.dx")])
def test_a_fixed_resolution_is_refused(overrides, key):
    base = rao_sweep(ratios=[1.0])
    with pytest.raises(ConfigError) as err:
        with_resolutions(base, [6, 9], overrides)
    assert err.value.key == key


def test_depth_averaged_schemes_and_bad_ladders_are_refused():
    swe = rao_sweep(ratios=[1.0], overrides={"numerics.scheme": "swe"})
    with pytest.raises(ConfigError) as err:
        with_resolutions(swe, [6, 9])
    assert err.value.key == "--ppd" and "cells" in err.value.message
    for bad in ([6], [6, 6]):
        with pytest.raises(ConfigError):
            with_resolutions(rao_sweep(ratios=[1.0]), bad)
