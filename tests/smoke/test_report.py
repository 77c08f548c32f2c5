"""``sloshsph report``: the report of a real (small, quick) run renders completely.

One coarse C47 run is made per module: 4 particles per depth (268 particles), 2 periods,
and a sound speed factor of 5 with Courant number 1.0 (still inside RK4's limit 2.8) to
take a quarter of the default steps: about 10 s on 2 cores. It has two wall-pressure
sensors and the wall loads ([pressure]). The physics of such a run
is rough; these tests check the report's contract (files, embedding, JSON, exit
statuses), and the metric definitions are tested on exact signals in test_analysis.py.
"""

from __future__ import annotations

import base64
import json
import re

import numpy as np
import pytest
from matplotlib.image import imread
from PIL import Image

import sloshsph
from sloshsph.cli import main
from sloshsph.errors import ExperimentError
from sloshsph.report import load_experiment, write_report

FIGURES = ("probes.png", "snapshots.png", "spacetime.png", "pressure.png", "loads.png",
           "maxima.png", "animation.gif")


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    cfg = sloshsph.load_config("C47", overrides={
        "numerics.particles_per_depth": 4,
        "numerics.sound_speed_factor": 5.0,
        "numerics.courant": 1.0,
        "run.periods": 2,
        "pressure.points": [[0.0, 0.03], [1.0, 0.02]],
        "pressure.interval": 0.005,
    })
    out = tmp_path_factory.mktemp("report") / "C47"
    sloshsph.run(cfg, out=out, quiet=True)
    return out


@pytest.fixture(scope="module")
def report(run_folder):
    return write_report(run_folder)


def test_report_writes_every_figure(report, run_folder):
    assert report == run_folder / "report"
    for name in FIGURES:
        path = report / name
        assert path.is_file() and path.stat().st_size > 0, name
        if name.endswith(".png"):
            image = imread(path)
            assert image.ndim == 3 and image.shape[0] > 100 and image.shape[1] > 100, name
    with Image.open(report / "animation.gif") as gif:
        assert 10 <= gif.n_frames <= 60  # "a few dozen frames"


def test_index_html_is_self_contained(report):
    page = (report / "index.html").read_text(encoding="utf-8")
    for name in FIGURES:
        assert name in page, name
    # Every figure is embedded as a data URI that decodes to the file's bytes.
    uris = re.findall(r'src="data:image/(png|gif);base64,([A-Za-z0-9+/=]+)"', page)
    assert len(uris) == len(FIGURES)
    embedded = {base64.b64decode(data) for _, data in uris}
    for name in FIGURES:
        assert (report / name).read_bytes() in embedded, name
    # Nothing to fetch: no scripts, stylesheets or remote addresses.
    assert "<script" not in page and "<link" not in page
    assert "http://" not in page and "https://" not in page


def test_metrics_json(report):
    metrics = json.loads((report / "metrics.json").read_text(encoding="utf-8"))
    for key in ("case", "period_s", "fill_depth_m", "sqrt_gH_m_s", "n_periods", "probes",
                "celerity", "breaking", "runup"):
        assert key in metrics, key
    assert metrics["case"] == "C47" and metrics["n_periods"] == 2
    assert [p["x_m"] for p in metrics["probes"]] == pytest.approx([0.01, 0.05, 0.95, 0.99])
    for probe in metrics["probes"]:
        for key in ("period_maxima_m", "mean_max_over_H", "steady", "peaks_per_period", "peaks_mode"):
            assert key in probe, key
    assert set(metrics["runup"]) == {"left", "right"}
    assert metrics["runup"]["left"]["probe_x_m"] == pytest.approx(0.01)
    assert "c_over_sqrt_gH" in metrics["celerity"]
    assert len(metrics["breaking"]["per_period"]) == 2


def test_experiment_overlay(run_folder, tmp_path):
    # The run's own 5 cm record written as an "experiment" in each accepted time unit.
    probes = sloshsph.open_run(run_folder).probes
    t = probes["time"].values[::10]
    eta = probes["eta"].sel(probe_x=0.05, method="nearest").values[::10]
    period = probes.attrs["period"]
    csv_s = tmp_path / "exp_s.csv"
    csv_s.write_text("# INSEAN, 5 cm probe\nt,eta\n" + "".join(f"{a},{b}\n" for a, b in zip(t, eta)))
    loaded = load_experiment(csv_s, period)
    np.testing.assert_allclose(loaded["t_over_T"], t / period)
    np.testing.assert_allclose(loaded["eta"], eta)
    csv_tt = tmp_path / "exp_tt.csv"
    csv_tt.write_text("t_over_T,eta,comment\n" + "".join(f"{a / period},{b},x\n" for a, b in zip(t, eta)))
    out = write_report(run_folder, csv_tt)
    assert "experiment" in (out / "index.html").read_text(encoding="utf-8")
    assert imread(out / "probes.png").size > 0


def test_pressure_experiment_overlay(run_folder, tmp_path):
    # A pressure record (t, p in Pa) goes on the first sensor's panel, a wave record on the
    # probes' at the same time; one of each kind at most, and a pressure record needs the
    # run's sensors.
    handle = sloshsph.open_run(run_folder)
    t = handle.pressure["time"].values[::10]
    p = handle.pressure["p"].isel(point=0).values[::10]
    csv_p = tmp_path / "sensor.csv"
    csv_p.write_text("# wall sensor\nt,p\n" + "".join(f"{a},{b}\n" for a, b in zip(t, p)))
    loaded = load_experiment(csv_p, handle.probes.attrs["period"])
    assert loaded["kind"] == "pressure"
    np.testing.assert_allclose(loaded["p"], p)
    csv_eta = tmp_path / "probe.csv"
    csv_eta.write_text("t,eta\n0,0\n1,0.01\n")
    assert main(["report", str(run_folder), "--experiment", str(csv_eta),
                 "--experiment", str(csv_p)]) == 0
    page = (run_folder / "report" / "index.html").read_text(encoding="utf-8")
    assert "experiment sensor.csv" in page and "experiment probe.csv" in page
    # refused before anything is drawn
    with pytest.raises(ExperimentError, match="both pressure records"):
        write_report(run_folder, [csv_p, csv_p])
    bare = tmp_path / "bare"
    bare.mkdir()
    for name in ("config.toml", "probes.nc", "summary.json"):
        (bare / name).write_bytes((run_folder / name).read_bytes())
    with pytest.raises(ExperimentError, match="no pressure.nc"):
        write_report(bare, csv_p)


@pytest.mark.parametrize("text, problem", [
    ("time,eta\n0,0\n1,0\n", "neither of the time columns"),
    ("t,t_over_T,eta\n0,0,0\n1,1,0\n", "both of the time columns"),
    ("t,height\n0,0\n1,0\n", "no column 'eta'"),
    ("t,eta,p\n0,0,1\n1,0,1\n", "both the columns 'eta' and 'p'"),
    ("t,p\n0,0\n1,inf\n", "line 3, column 'p': 'inf' is not a finite number"),
    ("t,eta\n0,0\n1,abc\n", "line 3, column 'eta': 'abc' is not a number"),
    ("t,eta\n0,0\n1\n", "line 3: 1 fields"),
    ("t,eta\n0,0\n1,nan\n", "not a finite number"),
    ("t,eta\n0,0\n0,0.01\n", "must increase strictly"),
    ("t,eta\n0,0\n1,25.0\n", "in metres"),
    ("t,eta\n0,0\n", "need at least 2"),
    ("# only a comment\n", "is empty"),
])
def test_bad_experiment_csv_is_named(tmp_path, text, problem):
    path = tmp_path / "exp.csv"
    path.write_text(text)
    with pytest.raises(ExperimentError, match=re.escape(problem)):
        load_experiment(path, 2.5)


def _no_traceback(captured):
    assert "Traceback" not in captured.out + captured.err


def test_cli_report(run_folder, capsys):
    assert main(["report", str(run_folder)]) == 0
    captured = capsys.readouterr()
    assert "index.html" in captured.out
    _no_traceback(captured)


def test_cli_missing_run_folder(tmp_path, capsys):
    assert main(["report", str(tmp_path / "nowhere")]) == 2
    captured = capsys.readouterr()
    assert "does not exist" in captured.err and captured.err.count("\n") == 1
    _no_traceback(captured)
    assert main(["report", str(tmp_path)]) == 2  # a folder, but not a run folder
    captured = capsys.readouterr()
    assert "not a sloshsph run folder" in captured.err
    _no_traceback(captured)


def test_cli_bad_experiment(run_folder, tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,eta\n0,0\n1,oops\n")
    assert main(["report", str(run_folder), "--experiment", str(bad)]) == 2
    captured = capsys.readouterr()
    assert "'oops' is not a number" in captured.err and captured.err.count("\n") == 1
    _no_traceback(captured)
    assert main(["report", str(run_folder), "--experiment", str(tmp_path / "none.csv")]) == 2
    captured = capsys.readouterr()
    assert "does not exist" in captured.err
    _no_traceback(captured)
