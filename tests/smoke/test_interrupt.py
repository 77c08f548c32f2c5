"""A run stopped by SIGTERM closes its files and says so in summary.json."""

import json
import signal
import subprocess
import sys
import time

import xarray as xr


def test_sigterm_marks_run_interrupted(tmp_path):
    out = tmp_path / "run"
    code = ("import sloshsph; cfg = sloshsph.load_config('still', overrides={"
            "'run.duration': 100.0, 'numerics.particles_per_depth': 6, 'tank.length': 0.3, "
            "'probes.x': [0.1], 'probes.interval': 0.002}); "
            f"sloshsph.run(cfg, out={str(out)!r}, quiet=True)")
    proc = subprocess.Popen([sys.executable, "-c", code])
    deadline = time.time() + 180
    while time.time() < deadline:  # wait until it is stepping (numba may compile first)
        try:
            with xr.open_dataset(out / "probes.nc") as p:
                if p.sizes["time"] >= 2:
                    break
        except (OSError, KeyError, ValueError):
            pass
        time.sleep(0.5)
    time.sleep(1.0)
    proc.send_signal(signal.SIGTERM)
    rc = proc.wait(timeout=60)
    assert rc != 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    assert 0 < summary["simulated_time_s"] < 100.0
    with xr.open_dataset(out / "probes.nc") as p:  # closed cleanly, readable to the end
        assert p.sizes["time"] >= 2
        assert abs(float(p.time[-1]) - summary["simulated_time_s"]) < 0.01
