"""run.stop_when_steady end to end: a tiny run stops before its planned end, completed,
with summary.json saying where; an interrupted and resumed one stops at the same step
with the same records; the configuration refuses what cannot be judged steady.

The run: C47's tank at 4 particles per depth (268 particles), omega/omega1 = 4 (a small,
non-breaking response, 0.66 s per period), one thread, 8 periods planned. At the report's
rtol 0.1 this coarse response is not steady within 8 periods (its maxima scatter by about
0.3 of the range), so the stop is asked for with a wide band (rtol 0.5, 2 periods): what
is tested here is the mechanism, the rule itself is tested in tests/unit/test_steady_stop.py.
"""

from __future__ import annotations


import numba
import numpy as np
import pytest

import sloshsph
from sloshsph.analysis import probe_mean_maximum
from sloshsph.cli import main
from sloshsph.errors import ConfigError
from simruns import interrupted_run

STEADY = {
    "numerics.particles_per_depth": 4,
    "motion.frequency_ratio": 4.0,
    "run.periods": 8,
    "run.threads": 1,
    "run.stop_when_steady": True,
    "run.steady_rtol": 0.5,
    "run.steady_periods": 2,
    "run.steady_probes": [0.05],
    "output.snapshot_interval": 0.0,
    "output.surface_interval": 0.0,
    "checkpoint.wall_interval": 0.0,
}


@pytest.fixture
def one_thread():
    before = numba.get_num_threads()
    yield
    numba.set_num_threads(before)


@pytest.fixture(scope="module")
def stopped(tmp_path_factory):
    cfg = sloshsph.load_config("C47", STEADY)
    return cfg, sloshsph.run(cfg, out=tmp_path_factory.mktemp("steady") / "run", quiet=True)


def test_a_steady_run_stops_early_and_says_so(stopped, one_thread):
    cfg, run = stopped
    s = run.summary
    T = cfg.derived().period
    assert s["status"] == "completed"
    rec = s["stopped_steady"]
    assert 1 <= rec["period"] < 8  # before the planned end
    assert rec["t"] == pytest.approx(s["simulated_time_s"], abs=1e-12)
    assert rec["t"] == pytest.approx(rec["period"] * T, abs=cfg.probes.interval + 1e-9)
    assert rec["periods_saved"] == pytest.approx(8 - rec["t"] / T, rel=1e-9)
    assert rec["steady_rtol"] == 0.5 and rec["steady_periods"] == 2
    # probes.nc ends at the stopping sample, and the report's function, with the stop's
    # rtol and periods, finds the same steady windows in it
    p = run.probes
    t = p["time"].values
    assert t[-1] == pytest.approx(rec["t"], abs=1e-12)
    (probe,) = rec["probes"]
    _, mm = probe_mean_maximum(t, p["eta"].sel(probe_x=0.05).values, T, rtol=0.5, min_periods=2)
    assert mm.steady and mm.steady_start == probe["steady_start_period"]
    assert len(mm.periods) == probe["steady_windows"] >= 2
    log = (run.path / "log.txt").read_text(encoding="utf-8")
    assert "the probes are steady" in log


def test_an_interrupted_steady_run_resumes_to_the_same_stop(stopped, tmp_path, one_thread):
    cfg, ref = stopped
    out = tmp_path / "interrupted"
    t_stop = 0.6 * ref.summary["stopped_steady"]["t"]
    interrupted_run(cfg, out, t_stop)  # SIGINT at the first step from t_stop
    assert sloshsph.open_run(out).status == "interrupted"
    assert main(["run", "--resume", str(out), "--quiet"]) == 0
    again = sloshsph.open_run(out)
    assert again.summary["status"] == "completed"
    assert again.summary["stopped_steady"] == ref.summary["stopped_steady"]
    assert again.summary["steps"] == ref.summary["steps"]
    np.testing.assert_array_equal(again.probes["time"].values, ref.probes["time"].values)
    # one thread, the same steps: the same operations (as tests/smoke/test_checkpoint.py)
    np.testing.assert_allclose(again.probes["eta"].values, ref.probes["eta"].values,
                               rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("overrides, key", [
    ({"run.stop_when_steady": True, "motion.kind": "none"}, "run.stop_when_steady"),
    ({"run.steady_probes": [0.5]}, "run.steady_probes[0]"),
    ({"run.steady_periods": 1}, "run.steady_periods"),
    ({"run.steady_rtol": 0.0}, "run.steady_rtol"),
])
def test_what_cannot_be_judged_steady_is_refused(overrides, key):
    with pytest.raises(ConfigError) as e:
        sloshsph.load_config("C47", overrides)
    assert e.value.key == key
