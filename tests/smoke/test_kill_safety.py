"""Kill safety of the NetCDF writers, resumed writers, a full disk and unusable output
locations (README, "Reliability")."""

from __future__ import annotations

import errno
import json
import os
import random
import signal
import subprocess
import sys
import textwrap
import time

import numba
import numpy as np
import pytest
import xarray as xr

import sloshsph
from sloshsph.cli import main
from sloshsph.io.netcdf import ParticleWriter, ProbeWriter, SurfaceWriter
from sloshsph.io.vtk import VTKSeriesWriter

ATTRS = dict(omega=1.0, omega1=1.0, period=6.0, fill_depth=0.1, case="k")

# In a subprocess: a probe writer flushing every 4 records; the third flush (records 8-11)
# meets a SIGKILL at the point named by CRASH.
CRASH_SCRIPT = textwrap.dedent("""
    import os, signal, sys
    import numpy as np
    from sloshsph.io import netcdf, records
    path, crash = sys.argv[1], sys.argv[2]
    calls = {"flush": 0, "replace": 0}
    def die():
        os.kill(os.getpid(), signal.SIGKILL)
    write = records.RecordWriter._write
    def write_then_die(self, ds, block):
        write(self, ds, block)
        if crash == "hdf5" and calls["flush"] == 3:
            ds.sync()   # data on its way, the twin open for writing, its metadata half done
            die()
    replace, link = os.replace, os.link
    def patched_replace(src, dst):
        calls["replace"] += 1
        if calls["flush"] == 3 and crash == "publish" and str(src).endswith(".shadow"):
            die()
        replace(src, dst)
        if calls["flush"] == 3 and crash == "rotate" and str(dst).endswith(".nc"):
            die()
    def patched_link(src, dst):
        if calls["flush"] == 3 and crash == "link":
            die()
        link(src, dst)
    records.RecordWriter._write = write_then_die
    records.os.replace, records.os.link = patched_replace, patched_link
    commit = records.RecordWriter._commit
    def counting_commit(self, block):
        calls["flush"] += 1
        commit(self, block)
    records.RecordWriter._commit = counting_commit
    w = netcdf.ProbeWriter(path, np.arange(3.0), dict(omega=1.0, omega1=1.0, period=6.0,
                           fill_depth=0.1, case="k"), flush_every=4)
    for k in range(12):
        w.append(0.1 * k, np.full(3, float(k)), 0.0)
    w.close()
    """)


@pytest.mark.parametrize("crash, records", [
    ("hdf5", 8),     # killed while HDF5 writes the twin: the visible file is untouched
    ("link", 8),     # killed before the swap
    ("publish", 8),  # killed just before the twin takes the visible name
    ("rotate", 12),  # killed just after: the new file is the visible one
])
def test_writer_killed_inside_a_flush_keeps_every_flushed_record(tmp_path, crash, records):
    path = tmp_path / "probes.nc"
    result = subprocess.run([sys.executable, "-c", CRASH_SCRIPT, str(path), crash],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == -signal.SIGKILL, result.stderr
    with xr.open_dataset(path) as ds:
        assert ds.sizes["time"] == records
        np.testing.assert_array_equal(ds["eta"].values[0], np.arange(float(records)))
    # and a resumed writer continues it (the twin left by the kill is replaced)
    w = ProbeWriter(path, np.arange(3.0), ATTRS, flush_every=4, resume_records=records)
    w.append(0.1 * records, np.full(3, float(records)), 0.0)
    w.close()
    with xr.open_dataset(path) as ds:
        np.testing.assert_array_equal(ds["eta"].values[0], np.arange(records + 1.0))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["probes.nc"]


RANDOM_KILL_SCRIPT = textwrap.dedent("""
    import sys
    import numpy as np
    from sloshsph.io.netcdf import SurfaceWriter
    w = SurfaceWriter(sys.argv[1], np.linspace(0, 1, 400), {"case": "k", "fill_depth": 0.06},
                      flush_every=1)
    print("ready", flush=True)
    rng = np.random.default_rng(0)
    k = 0
    while True:   # every record is a flush: a kill lands inside one nearly always
        w.append(0.01 * k, rng.standard_normal(400))
        k += 1
    """)


def test_writer_killed_at_random_moments_stays_readable(tmp_path):
    """Measured before the twin design, with in-place appends: 1 of 100 kills left a file
    that no longer opened ("NetCDF: HDF error"). Here a few random kills, each must read."""
    rng = random.Random(0)
    for trial in range(5):
        path = tmp_path / f"surface{trial}.nc"
        proc = subprocess.Popen([sys.executable, "-c", RANDOM_KILL_SCRIPT, str(path)],
                                stdout=subprocess.PIPE, text=True)
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(rng.uniform(0.05, 0.5))
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
        proc.stdout.close()
        with xr.open_dataset(path) as ds:
            eta = ds["eta"].load()
        assert eta.shape[1] == 400 and np.isfinite(eta.values).all()


def test_resumed_writers_drop_records_after_the_checkpoint(tmp_path):
    x = np.linspace(0.0, 1.0, 5)
    with SurfaceWriter(tmp_path / "surface.nc", x, ATTRS, flush_every=4) as w:
        for k in range(10):
            w.append(0.1 * k, np.full(5, float(k)))
    w = SurfaceWriter(tmp_path / "surface.nc", x, ATTRS, flush_every=4, resume_records=6)
    assert w.n_written == 6 and w.last_time == pytest.approx(0.5)
    with pytest.raises(ValueError, match="increase"):
        w.append(0.5, np.zeros(5))  # the last kept record's time: would be a duplicate
    for k in range(6, 9):
        w.append(0.1 * k, np.full(5, 10.0 * k))
    w.close()
    with xr.open_dataset(tmp_path / "surface.nc") as ds:
        np.testing.assert_allclose(ds["time"].values, 0.1 * np.arange(9))
        np.testing.assert_array_equal(ds["eta"].values[:, 0],
                                      [0, 1, 2, 3, 4, 5, 60, 70, 80])
        assert ds["eta"].attrs["units"] == "m" and ds.attrs["case"] == "k"
        assert ds["eta"].encoding.get("zlib")  # compression and chunking survive the cut

    with ParticleWriter(tmp_path / "particles.nc", 3, ATTRS, flush_every=2) as w:
        for k in range(5):
            w.append(0.1 * k, {name: np.full(3, float(k)) for name in ("x", "y", "u", "v", "p", "rho")})
    with pytest.raises(ValueError, match="holds 5 records"):
        ParticleWriter(tmp_path / "particles.nc", 3, ATTRS, resume_records=7)
    with pytest.raises(ValueError, match="particles"):
        ParticleWriter(tmp_path / "particles.nc", 4, ATTRS, resume_records=2)
    with pytest.raises(ValueError, match="x differs"):
        SurfaceWriter(tmp_path / "surface.nc", x + 1.0, ATTRS, resume_records=2)

    vtk = VTKSeriesWriter(tmp_path / "vtk")
    for k in range(4):
        vtk.append(0.1 * k, np.zeros(3), np.zeros(3), {"p": np.zeros(3)})
    vtk.close()
    vtk = VTKSeriesWriter(tmp_path / "vtk", resume_entries=2)
    vtk.append(0.2, np.zeros(3), np.zeros(3), {"p": np.zeros(3)})
    vtk.close()
    assert sorted(p.name for p in (tmp_path / "vtk").glob("*.vtp")) == [
        "particles_000000.vtp", "particles_000001.vtp", "particles_000002.vtp"]


# ------------------------------------------------------------------ full disk, locations

SMALL = ["--set", "numerics.particles_per_depth=6", "--set", "tank.length=0.3",
         "--set", "probes.x=[0.1]", "--set", "probes.interval=0.002",
         "--set", "run.duration=0.1", "--set", "run.threads=1",
         "--set", "checkpoint.interval=0.02", "--set", "checkpoint.wall_interval=0"]


@pytest.fixture
def one_thread():
    before = numba.get_num_threads()
    yield
    numba.set_num_threads(before)


def test_full_disk_fails_the_run_keeps_what_was_written_and_resumes(tmp_path, monkeypatch,
                                                                    capsys, one_thread):
    commit = ProbeWriter._commit
    calls = []

    def disk_full_from_the_third_flush(self, block):
        calls.append(block.stop)
        if len(calls) >= 3:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        commit(self, block)

    monkeypatch.setattr(ProbeWriter, "_commit", disk_full_from_the_third_flush)
    out = tmp_path / "run"
    assert main(["run", "still", "--out", str(out), "--quiet", *SMALL]) == 1
    err = capsys.readouterr().err
    assert "No space left on device" in err and "probes.nc" in err
    assert err.count("\n") == 1 and "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and "No space left on device" in summary["error"]
    # the checkpoints at 0.02 and 0.04 s flushed the probes; the one at 0.06 s met the full
    # disk: probes.nc holds its samples up to 0.04 s, every 0.002 s
    with xr.open_dataset(out / "probes.nc") as p:
        np.testing.assert_allclose(p["time"].values, 0.002 * np.arange(21), atol=1e-12)
    assert summary["checkpoint"]["t"] == pytest.approx(0.04)

    # space again: the run continues from its checkpoint to its end
    monkeypatch.setattr(ProbeWriter, "_commit", commit)
    assert main(["run", "--resume", str(out), "--quiet"]) == 0
    with xr.open_dataset(out / "probes.nc") as p:
        np.testing.assert_allclose(p["time"].values, 0.002 * np.arange(51), atol=1e-12)
    assert sloshsph.open_run(out).summary["resumed"][0]["previous_status"] == "failed"


def _no_traceback_exit_2(argv, capsys, *words):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("sloshsph: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    for w in words:
        assert w in err, err
    return err


def test_output_under_a_file_is_a_clear_error(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    _no_traceback_exit_2(["run", "still", "--quiet", "--out", str(blocker / "run")], capsys,
                         "cannot create the run folder", str(blocker / "run"))
    _no_traceback_exit_2(["run", "still", "--quiet", "--out", str(blocker)], capsys, "not a folder")


def test_unwritable_output_folder_is_a_clear_error(tmp_path, capsys, monkeypatch):
    folder = tmp_path / "ro"
    folder.mkdir()
    # root ignores permission bits, so refuse the test file the way a read-only mount does
    import sloshsph.io.runfolder as runfolder

    def read_only(*args, **kwargs):
        raise PermissionError(errno.EROFS, os.strerror(errno.EROFS))

    monkeypatch.setattr(runfolder.tempfile, "mkstemp", read_only)
    _no_traceback_exit_2(["run", "still", "--quiet", "--out", str(folder / "run")], capsys,
                         "not writable", "Read-only file system")
    assert not (folder / "run" / "summary.json").exists()


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only directories")
def test_read_only_directory_is_a_clear_error(tmp_path, capsys):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        _no_traceback_exit_2(["run", "still", "--quiet", "--out", str(folder / "run")], capsys,
                             "cannot create the run folder")
    finally:
        folder.chmod(0o755)
