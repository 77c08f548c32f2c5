"""An ensemble's definitions on constructed records: the statistics against numpy's, the
per-period maxima and phases, impacts and rise times; the members' draws and the initial
displacement they set (milliseconds; the runs are in tests/smoke/test_ensemble.py)."""

from __future__ import annotations

import numpy as np
import pytest

from sloshsph.analysis.spread import (default_impact_threshold, impacts, maxima_and_phases,
                                      spread)
from sloshsph.config import load_config
from sloshsph.errors import ConfigError
from sloshsph.sweeps.ensemble import ensemble_sweep, member_draw, parse_perturb

SWE = {"numerics.scheme": "swe", "motion.frequency_ratio": 0.8}


def test_the_statistics_are_numpys_with_ddof_1_and_a_failed_member_left_out():
    rng = np.random.default_rng(7)
    values = rng.normal(0.02, 0.003, size=(9, 3, 5))
    values[4, 1, 2] = np.nan  # a failed member (or a dry probe) in one cell
    s = spread(values)
    for c in range(3):
        for k in range(5):
            v = values[:, c, k]
            v = v[np.isfinite(v)]
            assert s["n"][c, k] == v.size
            assert s["mean"][c, k] == pytest.approx(np.mean(v), rel=1e-14)
            assert s["std"][c, k] == pytest.approx(np.std(v, ddof=1), rel=1e-12)
            assert s["sem"][c, k] == pytest.approx(np.std(v, ddof=1) / np.sqrt(v.size), rel=1e-12)
            for name, q in (("q05", 0.05), ("q50", 0.5), ("q95", 0.95)):
                assert s[name][c, k] == pytest.approx(np.quantile(v, q), rel=1e-14)
            assert s["range"][c, k] == pytest.approx(np.ptp(v), rel=1e-14)
    assert s["n"][1, 2] == 8
    one = spread(np.array([[1.0], [np.nan]]))
    assert one["mean"][0] == 1.0 and np.isnan(one["std"][0]) and np.isnan(one["sem"][0])


def test_members_without_a_complete_period_give_empty_statistics_of_every_kind():
    # a run shorter than one forcing period has no period maxima: (members, probes, 0)
    s = spread(np.full((2, 3, 0), np.nan))
    assert all(np.shape(s[k]) == (3, 0) for k in s), {k: np.shape(v) for k, v in s.items()}


def test_period_maxima_and_their_phases_on_a_sine():
    T, dt = 2.0, 0.005
    t = np.arange(0, 4 * T + dt / 2, dt)
    eta = 0.01 * np.sin(2 * np.pi * t / T) * (1 + 0.1 * np.floor(t / T))
    maxima, phases = maxima_and_phases(t, eta, T, periods=5)
    np.testing.assert_allclose(maxima[:4], 0.01 * (1 + 0.1 * np.arange(4)), rtol=1e-6)
    # the crest at t/T = k + 1/4, sampled to within one step
    np.testing.assert_allclose(phases[:4], 0.25, atol=dt / T)
    assert np.isnan(maxima[4]) and np.isnan(phases[4])  # padded to the asked length


def test_impacts_times_peaks_and_rise_times_of_constructed_pulses():
    rho_g, H, y = 9810.0, 0.06, 0.01
    base = rho_g * (H - y)
    threshold = default_impact_threshold(1000.0, 9.81, H, y)
    assert threshold == pytest.approx(base + rho_g * H)
    dt, T = 0.0005, 1.0
    t = np.arange(0, 3.0, dt)
    p = np.full(t.size, base)
    rise = 0.02
    expected = [(0.4, 3000.0), (1.4, 2500.0), (2.4, 200.0)]  # the last stays below
    for t_peak, excess in expected:
        up = (t > t_peak - rise) & (t <= t_peak)
        down = (t > t_peak) & (t < t_peak + rise)
        p[up] = base + excess * (t[up] - (t_peak - rise)) / rise
        p[down] = base + excess * (1 - (t[down] - t_peak) / rise)
    found = impacts(t, p, threshold, T, base)
    assert found["time"].size == 2
    np.testing.assert_allclose(found["time"], [0.4, 1.4], atol=dt)
    np.testing.assert_allclose(found["peak"], base + np.array([3000.0, 2500.0]), rtol=1e-3)
    # a linear rise: from 10 % of the excess to the peak is 90 % of it, to within a sample
    np.testing.assert_allclose(found["rise"], 0.9 * rise, atol=dt)


def test_perturbations_parse_and_refuse_with_the_option_named():
    assert parse_perturb(["phase=0.01", "amplitude=1e-6"]) == {"phase": 0.01, "amplitude": 1e-6}
    for bad in (["speed=1"], ["phase"], ["phase=x"], ["phase=-1"], ["phase=1", "phase=2"]):
        with pytest.raises(ConfigError) as err:
            parse_perturb(bad)
        assert err.value.key == "--perturb"


def test_member_draws_are_reproducible_bounded_and_zero_for_member_0():
    base = load_config("C47")
    sizes = {"phase": 0.1, "amplitude": 0.01, "period": 0.02, "positions": 1e-9}
    zero = member_draw(base, 0, sizes)
    assert zero.draws == {"phase": 0.0, "amplitude": 0.0, "period": 0.0}
    assert zero.keys == {"initial.position_noise": 0.0, "initial.seed": 0,
                         "motion.phase": base.motion.phase, "motion.amplitude": base.motion.amplitude,
                         "motion.frequency_ratio": base.motion.frequency_ratio}
    draws = [member_draw(base, k, sizes) for k in range(1, 40)]
    for kind, size in (("phase", 0.1), ("amplitude", 0.01), ("period", 0.02)):
        d = np.array([m.draws[kind] for m in draws])
        assert np.all(np.abs(d) <= size) and np.unique(d).size == d.size
    assert member_draw(base, 5, sizes) == draws[4]
    # one stream per kind: adding a kind leaves the others' draws
    assert member_draw(base, 5, {"phase": 0.1}).draws["phase"] == draws[4].draws["phase"]
    m = draws[4]
    cfg = load_config("C47", m.keys)
    assert cfg.derived().period == pytest.approx(base.derived().period * (1 + m.draws["period"]))
    assert cfg.motion.amplitude == pytest.approx(base.motion.amplitude * (1 + m.draws["amplitude"]))
    assert cfg.initial.seed == 5 and cfg.initial.position_noise == 1e-9


def test_an_ensemble_member_0_is_the_case_itself(tmp_path):
    plan = ensemble_sweep("C54", 3, {"amplitude": 1e-6}, SWE, out=tmp_path)
    assert [m.name for m in plan.sweep.members] == ["member-000", "member-001", "member-002"]
    assert plan.sweep.members[0].config == load_config("C54", SWE)
    assert plan.sweep.members[1].config != plan.sweep.members[0].config
    assert not plan.sweep.record


@pytest.mark.parametrize("perturb, overrides, key", [
    (None, SWE, "--perturb"),                      # no particles for the default
    ({"positions": 1e-9}, SWE, "--perturb"),
    ({"phase": 0.1}, {"motion.kind": "none"}, "--perturb"),
    ({"positions": 1e-9}, {"initial.seed": 3}, "initial.seed"),
])
def test_an_ensemble_the_case_cannot_take_is_refused_naming_the_key(perturb, overrides, key):
    with pytest.raises(ConfigError) as err:
        ensemble_sweep("C54", 3, perturb, overrides)
    assert err.value.key == key
    with pytest.raises(ConfigError) as err:
        ensemble_sweep("C54", 1)
    assert err.value.key == "-n"


def test_position_noise_on_a_depth_averaged_scheme_is_refused():
    with pytest.raises(ConfigError) as err:
        load_config("C54", {**SWE, "initial.position_noise": 1e-9})
    assert err.value.key == "initial.position_noise"


def test_the_initial_displacement_is_bounded_seeded_and_off_by_default():
    from sloshsph.model.initial import initial_state, tank_motion

    def state(overrides):
        cfg = load_config("C47", {"numerics.particles_per_depth": 4, **overrides})
        d = cfg.derived()
        return initial_state(cfg, d, tank_motion(cfg, d)), d.dx

    exact, dx = state({})
    a, _ = state({"initial.position_noise": 0.1, "initial.seed": 1})
    b, _ = state({"initial.position_noise": 0.1, "initial.seed": 1})
    c, _ = state({"initial.position_noise": 0.1, "initial.seed": 2})
    for axis in ("x", "y"):
        shift = getattr(a, axis) - getattr(exact, axis)
        # uniform in [-0.1, 0.1] dx: none beyond, and about all of the band used (268
        # draws: the largest below 0.09 dx has probability 0.95**268, about 1e-6)
        assert np.max(np.abs(shift)) <= 0.1 * dx * (1 + 1e-12)
        assert np.max(np.abs(shift)) > 0.09 * dx
        np.testing.assert_array_equal(getattr(a, axis), getattr(b, axis))
        assert not np.array_equal(getattr(a, axis), getattr(c, axis))
    again, _ = state({"initial.seed": 9})  # no noise: the seed acts on nothing
    np.testing.assert_array_equal(again.x, exact.x)
    np.testing.assert_array_equal(again.y, exact.y)


def test_a_ladder_within_twice_the_ensembles_standard_error_reads_within_noise():
    from sloshsph.analysis.convergence import grid_convergence, within_noise

    h = [0.005, 0.0075, 0.01125]
    diverging = grid_convergence(h, [0.730, 0.717, 0.711])  # finest first: R > 1
    assert diverging.verdict == "diverging"
    # differences 0.013 and 0.006: within 2 x 0.007, not within 2 x 0.006
    noisy = within_noise(diverging, 0.007)
    assert noisy.verdict == "within noise" and noisy.ratio == diverging.ratio
    assert within_noise(diverging, 0.006).verdict == "diverging"
    assert within_noise(diverging, float("nan")).verdict == "diverging"
    two = grid_convergence(h[:2], [0.730, 0.729])
    assert within_noise(two, 0.00051).verdict == "within noise"  # difference 0.001
    assert within_noise(two, 0.00049).verdict == "two grids"
    equal = grid_convergence(h[:2], [0.5, 0.5])
    assert within_noise(equal, 0.0).verdict == "two grids"  # agreeing grids keep theirs
