"""``sloshsph converge`` end to end on a tiny ladder: C47's tank at 4, 5 and 6 particles
per depth (268 to 600 particles), two forcing periods of omega/omega1 = 4 (a small,
non-breaking response, 0.66 s each), no snapshots, on the command's own LocalCluster.
Checked: the files exist, the table has every metric with values equal to the members'
own metrics (the functions of metrics.json), the JSON and the figures agree with it, and a
second call reuses the finished members. Whether this coarse ladder converges is not
asserted (the maths is tested in tests/unit/test_convergence.py)."""

from __future__ import annotations

import csv
import json
import math

import pytest

import sloshsph
from sloshsph.analysis import member_metrics, run_metrics, scalar_metrics
from sloshsph.analysis.convergence import VERDICTS, richardson
from sloshsph.cli import main

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
TINY = ["--set", "run.periods=2", "--set", "motion.frequency_ratio=4.0",
        "--set", "output.snapshot_interval=0", "--set", "checkpoint.wall_interval=0"]
PROBES = (0.01, 0.05, 0.95, 0.99)
METRICS = ([f"eta_max_mean_x{x:g}" for x in PROBES] + [f"peaks_mean_x{x:g}" for x in PROBES]
           + ["celerity_over_sqrt_gH", "runup_max_left_m", "runup_max_right_m",
              "runup_delay_left_over_T", "runup_delay_right_over_T"])


def _number(text):
    return float(text) if text != "" else math.nan


@pytest.fixture(scope="module")
def ladder(tmp_path_factory):
    out = tmp_path_factory.mktemp("converge") / "ladder"
    status = main(["converge", "C47", "--ppd", "6,4,5", "--out", str(out), "--quiet", *TINY])
    return status, out


def test_converge_writes_the_table_json_and_figures(ladder, capsys):
    status, out = ladder
    assert status == 0
    with open(out / "convergence.csv", newline="", encoding="utf-8") as f:
        rows = {r["metric"]: r for r in csv.DictReader(f)}
    assert sorted(rows) == sorted(METRICS)
    info = json.loads((out / "convergence.json").read_text(encoding="utf-8"))
    assert info["ppd"] == [4, 5, 6] and info["case"] == "C47"
    assert info["dx_m"] == pytest.approx([0.06 / 4, 0.06 / 5, 0.06 / 6], rel=1e-12)
    assert [m["status"] for m in info["members"]] == ["completed"] * 3
    for ppd in (4, 5, 6):  # the sweep's own member folders and table beside the results
        assert (out / f"particles_per_depth-{ppd}" / "summary.json").is_file()
    assert (out / "summary.csv").is_file()
    handles = {p: sloshsph.open_run(out / f"particles_per_depth-{p}") for p in (4, 5, 6)}
    for name, row in rows.items():
        assert row["verdict"] in VERDICTS
        assert (out / f"convergence-{name}.png").read_bytes()[:8] == PNG_SIGNATURE
        entry = info["metrics"][name]
        assert entry["verdict"] == row["verdict"] and entry["figure"] == f"convergence-{name}.png"
        for p, handle in handles.items():
            expected = scalar_metrics(run_metrics(handle))[name][0]  # metrics.json's numbers
            got = _number(row[f"value_ppd{p}"])
            assert (got == expected) or (math.isnan(got) and math.isnan(expected)), (name, p)
        if row["verdict"] == "converging":  # the table's own numbers hang together
            f1, f2 = _number(row["value_ppd6"]), _number(row["value_ppd5"])
            p = _number(row["order"])
            assert p > 0
            assert _number(row["extrapolated"]) == pytest.approx(
                richardson(f1, f2, 6 / 5, p), rel=1e-12, abs=1e-15)
    # the mean maxima are the sweep table's numbers, exactly (one function)
    mm = member_metrics(handles[6])
    assert _number(rows["eta_max_mean_x0.05"]["value_ppd6"]) == mm["eta_max_mean_x0.05"]
    assert math.isfinite(mm["eta_max_mean_x0.05"])


def test_a_second_call_reuses_the_finished_members(ladder):
    status, out = ladder
    before = (out / "convergence.csv").read_text(encoding="utf-8")
    result = sloshsph.converge("C47", ppd=[4, 5, 6], out=out, quiet=True, overrides={
        "run.periods": 2, "motion.frequency_ratio": 4.0, "output.snapshot_interval": 0.0,
        "checkpoint.wall_interval": 0.0})
    assert result.sweep.ran == [] and len(result.sweep.skipped) == 3
    assert result.failed == [] and result.ppd == [4, 5, 6]
    assert (out / "convergence.csv").read_text(encoding="utf-8") == before
    assert set(result.metrics) == set(METRICS)
    g = result.metrics["eta_max_mean_x0.05"]
    assert g.h == tuple(sorted(result.dx)) and len(g.values) == 3


def test_bad_ladders_exit_2_without_running(tmp_path, capsys):
    out = tmp_path / "never"
    assert main(["converge", "C47", "--ppd", "8", "--out", str(out)]) == 2
    assert "--ppd" in capsys.readouterr().err
    assert main(["converge", "C47", "--ppd", "8,x", "--out", str(out)]) == 2
    assert main(["converge", "C47", "--set", "numerics.particles_per_depth=8", "--out",
                 str(out)]) == 2
    err = capsys.readouterr().err
    assert "numerics.particles_per_depth" in err and "Traceback" not in err
    assert not out.exists()
