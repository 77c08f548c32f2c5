"""``sloshsph rao --depth-ratios``, run for real on a tiny grid: 2 depths x 3 frequency
ratios of the shallow-water scheme at 40 cells for 2 periods (a second or two a member,
most of the test is the LocalCluster), checking the files and the regime column."""

from __future__ import annotations

import pytest

from sloshsph.analysis import REGIMES
from sloshsph.cli import main
from sloshsph.sweeps import read_summary_csv

RUN_FOLDER = ("probes.nc", "surface.nc", "config.toml", "summary.json", "log.txt")


def test_depth_ratio_grid_runs_every_point(tmp_path):
    out = tmp_path / "grid"
    args = ["rao", "--depth-ratios", "0.04,0.08", "--ratios", "0.9,1.1,1.6", "--out", str(out),
            "--set", 'numerics.scheme="swe"', "--set", "numerics.cells=40",
            "--set", "run.periods=2", "--quiet"]
    assert main(args) == 0
    rows = read_summary_csv(out / "summary.csv")
    assert [r["member"] for r in rows] == [
        f"fill_depth-{h}_frequency_ratio-{r}" for h in ("0.04", "0.08") for r in ("0.9", "1.1", "1.6")]
    for row in rows:
        assert row["status"] == "completed", row["error"]
        assert row["regime"] in REGIMES
        assert row["eta_max_mean_x0.05"] > 0
        folder = out / row["folder"]
        for name in RUN_FOLDER:
            assert (folder / name).is_file(), (folder, name)
        assert not (folder / "probes.png").exists()  # depth-averaged members: the sweep draws
    assert [r["depth_ratio"] for r in rows] == pytest.approx([0.04] * 3 + [0.08] * 3)
    assert [r["frequency_ratio"] for r in rows] == pytest.approx([0.9, 1.1, 1.6] * 2)
    for png in ("rao.png", "occurrence.png"):
        assert (out / png).stat().st_size > 20_000
    # a rerun skips every member and redraws the plots from the table
    assert main(args) == 0
    assert [r["status"] for r in read_summary_csv(out / "summary.csv")] == ["completed"] * 6
