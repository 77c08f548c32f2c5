"""Run-folder writers and readers: the files of README, "The run folder" round-trip by name."""

from __future__ import annotations

import json
import logging
import os
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET

import netCDF4
import numpy as np
import pytest
import xarray as xr

import sloshsph
from sloshsph.errors import RunFolderExists
from sloshsph.io import files, runfolder
from sloshsph.io.netcdf import ParticleWriter, ProbeWriter, SurfaceWriter
from sloshsph.io.runfolder import prepare_run_folder, setup_run_log, write_summary
from sloshsph.io.runhandle import open_run
from sloshsph.io.vtk import VTKSeriesWriter
from sloshsph.io.wall_files import LoadsWriter, PressureWriter
from sloshsph.report.plots import group_probes, plot_probes

PROBE_X = np.array([0.01, 0.05, 0.95, 0.99])
PROBE_ATTRS = {"omega": 2.47, "omega1": 2.40, "period": 2.54, "fill_depth": 0.06, "case": "C47"}


def _probe_records(n, seed=0):
    """Synthetic probe samples: a standing wave with the near-right probe dry at times."""
    rng = np.random.default_rng(seed)
    t = 0.005 * np.arange(1, n + 1)
    eta = 0.01 * np.cos(np.pi * PROBE_X[:, None]) * np.sin(2.47 * t[None, :])
    eta += 1e-4 * rng.standard_normal(eta.shape)
    eta[2, ::7] = np.nan  # a probe that found no water
    tank_x = 0.03 * np.sin(2.47 * t)
    return t, eta, tank_x


def _write_probes(path, n, flush_every=200, close=True):
    t, eta, tank_x = _probe_records(n)
    writer = ProbeWriter(path, PROBE_X, PROBE_ATTRS, flush_every=flush_every)
    for k in range(n):
        writer.append(t[k], eta[:, k], tank_x[k])
    if close:
        writer.close()
    return writer, (t, eta, tank_x)


def _assert_cf_attrs(ds):
    for name in list(ds.variables):
        assert ds[name].attrs.get("units"), f"{name} has no units"
        assert ds[name].attrs.get("long_name"), f"{name} has no long_name"
    assert ds.attrs["Conventions"] == "CF-1.8"
    assert ds.attrs["source"] == f"sloshsph {sloshsph.__version__}"


# --------------------------------------------------------------------------- probes.nc


def test_probes_round_trip(tmp_path):
    path = tmp_path / "probes.nc"
    _, (t, eta, tank_x) = _write_probes(path, 450, flush_every=100)

    with netCDF4.Dataset(path) as nc:
        assert nc.dimensions["time"].isunlimited()
        assert not nc.dimensions["probe_x"].isunlimited()
        assert nc["eta"].dtype == np.float64

    with xr.open_dataset(path) as ds:
        assert ds["eta"].dims == ("probe_x", "time")
        assert ds["tank_x"].dims == ("time",)
        assert dict(ds.sizes) == {"probe_x": 4, "time": 450}
        assert ds["time"].dtype == np.float64  # "s" is not decoded as a timedelta
        assert ds["time"].attrs["units"] == "s"
        assert ds["eta"].attrs["units"] == "m"
        _assert_cf_attrs(ds)
        for key, value in PROBE_ATTRS.items():
            assert ds.attrs[key] == value
        np.testing.assert_array_equal(ds["time"].values, t)
        np.testing.assert_array_equal(ds["probe_x"].values, PROBE_X)
        np.testing.assert_array_equal(ds["eta"].values, eta)  # NaN in the same places
        np.testing.assert_array_equal(ds["tank_x"].values, tank_x)
        assert np.isnan(ds["eta"].sel(probe_x=0.95).values[0])


def test_probe_writer_copies_the_callers_array(tmp_path):
    """The solver reuses its arrays between steps; a buffered record must not change."""
    path = tmp_path / "probes.nc"
    eta = np.zeros(4)
    with ProbeWriter(path, PROBE_X, PROBE_ATTRS) as writer:
        writer.append(0.0, eta, 0.0)
        eta[:] = 1.0
        writer.append(0.1, eta, 0.0)
    with xr.open_dataset(path) as ds:
        np.testing.assert_array_equal(ds["eta"].values[:, 0], 0.0)
        np.testing.assert_array_equal(ds["eta"].values[:, 1], 1.0)


def test_probe_writer_rejects_bad_input(tmp_path):
    with pytest.raises(ValueError, match="period"):
        ProbeWriter(tmp_path / "a.nc", PROBE_X, {k: 1.0 for k in ("omega", "omega1")})
    writer = ProbeWriter(tmp_path / "b.nc", PROBE_X, PROBE_ATTRS)
    with pytest.raises(ValueError, match="expected 4"):
        writer.append(0.0, np.zeros(3), 0.0)
    writer.append(0.0, np.zeros(4), 0.0)
    with pytest.raises(ValueError, match="increase"):
        writer.append(0.0, np.zeros(4), 0.0)
    writer.close()
    with pytest.raises(ValueError, match="closed"):
        writer.append(1.0, np.zeros(4), 0.0)


def test_probe_attrs_none_become_nan(tmp_path):
    path = tmp_path / "probes.nc"
    attrs = {**PROBE_ATTRS, "omega": None, "period": None, "case": "still"}
    ProbeWriter(path, PROBE_X, attrs).close()
    with xr.open_dataset(path) as ds:
        assert np.isnan(ds.attrs["omega"]) and np.isnan(ds.attrs["period"])
        assert ds.sizes["time"] == 0  # a file with no records is still valid


def test_partial_flush_visible_to_second_reader(tmp_path):
    path = tmp_path / "probes.nc"
    writer, (t, eta, _) = _write_probes(path, 25, flush_every=10, close=False)
    # Two automatic flushes happened (20 records); 5 are buffered.
    with xr.open_dataset(path) as ds:
        assert ds.sizes["time"] == 20
        np.testing.assert_array_equal(ds["time"].values, t[:20])
    writer.flush()  # only flush, the writer stays open
    with xr.open_dataset(path) as ds:
        assert ds.sizes["time"] == 25
        np.testing.assert_array_equal(ds["eta"].values, eta)
    # Another process, with HDF5's default file locking, can read it too.
    code = f"import netCDF4; print(len(netCDF4.Dataset({str(path)!r})['time']))"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "25"
    writer.append(1.0, eta[:, 0], 0.0)
    writer.close()
    with xr.open_dataset(path) as ds:
        assert ds.sizes["time"] == 26


def test_killed_writer_leaves_file_readable_up_to_last_flush(tmp_path):
    path = tmp_path / "probes.nc"
    code = textwrap.dedent(
        f"""
        import os, signal
        import numpy as np
        from sloshsph.io.netcdf import ProbeWriter
        w = ProbeWriter({str(path)!r}, np.arange(3.0), dict(omega=1.0, omega1=1.0, period=6.0,
                        fill_depth=0.1, case="k"), flush_every=4)
        for k in range(10):   # flushes at 4 and 8; 2 records stay buffered
            w.append(0.1 * k, np.full(3, float(k)), 0.0)
        os.kill(os.getpid(), signal.SIGKILL)
        """
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == -9, result.stderr
    with xr.open_dataset(path) as ds:
        assert ds.sizes["time"] == 8
        np.testing.assert_array_equal(ds["eta"].values[0], np.arange(8.0))


# ------------------------------------------------------------------ surface.nc, particles.nc


def test_surface_round_trip(tmp_path):
    path = tmp_path / "surface.nc"
    x = np.linspace(0.0, 1.0, 51)
    times = 0.01 * np.arange(7)
    profiles = [0.005 * np.cos(np.pi * x) * np.cos(2.4 * t) for t in times]
    profiles[3][:5] = np.nan
    with SurfaceWriter(path, x, {"case": "C47", "fill_depth": 0.06}, flush_every=3) as writer:
        for t, eta in zip(times, profiles):
            writer.append(t, eta)
        assert writer.n_records == 7
    with xr.open_dataset(path) as ds:
        assert ds["eta"].dims == ("time", "x")
        assert dict(ds.sizes) == {"time": 7, "x": 51}
        assert ds["x"].attrs["units"] == "m"
        assert ds.attrs["case"] == "C47"
        _assert_cf_attrs(ds)
        np.testing.assert_array_equal(ds["x"].values, x)
        np.testing.assert_array_equal(ds["time"].values, times)
        np.testing.assert_array_equal(ds["eta"].values, np.stack(profiles))


def test_pressure_and_loads_round_trip_and_resume(tmp_path):
    # README "Sensors and wall loads": p(point, time) in Pa with point_x, point_y and the
    # coordinate point; fx, fy, moment(time); a resumed writer keeps the records its
    # checkpoint counted and appends after them
    points = np.array([[0.0, 0.093], [0.5, 0.0], [1.0, 0.5]])
    times = 0.001 * np.arange(1, 8)
    p = np.array([[200.0 + k, 580.0 - k, 0.0] for k in range(7)])
    loads = [(0.5 * k, -590.0 + k, 0.1 * k) for k in range(7)]
    with PressureWriter(tmp_path / "pressure.nc", points, {"case": "C47"}, flush_every=3) as w:
        for t, row in zip(times, p):
            w.append(t, row)
    with LoadsWriter(tmp_path / "loads.nc", {"moment_x": 0.5, "moment_y": 0.0}, flush_every=3) as w:
        for t, row in zip(times, loads):
            w.append(t, *row)
    with xr.open_dataset(tmp_path / "pressure.nc") as ds:
        assert ds["p"].dims == ("point", "time") and ds["p"].attrs["units"] == "Pa"
        assert list(ds["point"].values) == [0, 1, 2]
        np.testing.assert_array_equal(ds["point_x"].values, points[:, 0])
        np.testing.assert_array_equal(ds["point_y"].values, points[:, 1])
        np.testing.assert_array_equal(ds["p"].values, p.T)
        _assert_cf_attrs(ds)
    with xr.open_dataset(tmp_path / "loads.nc") as ds:
        assert {ds[n].attrs["units"] for n in ("fx", "fy")} == {"N m-1"}
        assert ds.attrs["moment_x"] == 0.5
        np.testing.assert_array_equal(np.stack([ds[n].values for n in ("fx", "fy", "moment")], 1),
                                      np.array(loads))
        _assert_cf_attrs(ds)
    with PressureWriter(tmp_path / "pressure.nc", points, {}, resume_records=4) as w:
        w.append(0.0045, [1.0, 2.0, 3.0])
    with LoadsWriter(tmp_path / "loads.nc", {"moment_x": 0.5, "moment_y": 0.0},
                     resume_records=4) as w:
        w.append(0.0045, 1.0, 2.0, 3.0)
    with xr.open_dataset(tmp_path / "pressure.nc") as ds:
        np.testing.assert_array_equal(ds["time"].values, np.append(times[:4], 0.0045))
        np.testing.assert_array_equal(ds["p"].values[:, -1], [1.0, 2.0, 3.0])
    with xr.open_dataset(tmp_path / "loads.nc") as ds:
        assert ds.sizes["time"] == 5 and float(ds["moment"][-1]) == 3.0
    with pytest.raises(ValueError, match="point_x"):  # another run's sensors
        PressureWriter(tmp_path / "pressure.nc", points[:2], {}, resume_records=4)
    with pytest.raises(ValueError, match="moment_x"):
        LoadsWriter(tmp_path / "other.nc", {})


def test_particles_round_trip(tmp_path):
    path = tmp_path / "particles.nc"
    n = 300
    rng = np.random.default_rng(1)
    snapshots = [
        {name: rng.standard_normal(n) for name in ("x", "y", "u", "v", "p", "rho")}
        for _ in range(5)
    ]
    writer = ParticleWriter(path, n, {"case": "C47", "dx": 0.003}, flush_every=2)
    for k, fields in enumerate(snapshots):
        writer.append(0.05 * k, fields)
    writer.flush()
    with xr.open_dataset(path) as ds:  # readable while the writer is still open
        assert ds.sizes["time"] == 5
    writer.close()
    with xr.open_dataset(path) as ds:
        assert dict(ds.sizes) == {"time": 5, "particle": n}
        _assert_cf_attrs(ds)
        for name in ("x", "y", "u", "v", "p", "rho"):
            assert ds[name].dims == ("time", "particle")
            assert ds[name].dtype == np.float64
            np.testing.assert_array_equal(
                ds[name].values, np.stack([s[name] for s in snapshots])
            )
        assert ds["p"].attrs["units"] == "Pa"
        assert ds["u"].attrs["units"] == "m s-1"


def test_particle_writer_rejects_wrong_fields(tmp_path):
    writer = ParticleWriter(tmp_path / "p.nc", 3, {})
    with pytest.raises(ValueError, match="missing \\['rho'\\]"):
        writer.append(0.0, {k: np.zeros(3) for k in ("x", "y", "u", "v", "p")})
    with pytest.raises(ValueError, match="expected 3"):
        writer.append(0.0, {k: np.zeros(4) for k in ("x", "y", "u", "v", "p", "rho")})
    writer.close()


# --------------------------------------------------------------------------- VTK


def test_vtk_series_reads_back_with_vtk(tmp_path):
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOXML import vtkXMLPolyDataReader

    folder = tmp_path / "vtk"
    rng = np.random.default_rng(2)
    times = [0.0, 0.05, 0.1]
    sizes = [17, 17, 1]
    snapshots = []
    with VTKSeriesWriter(folder) as writer:
        for t, n in zip(times, sizes):
            snap = {name: rng.standard_normal(n) for name in ("x", "y", "u", "v", "p", "rho")}
            writer.append(t, snap["x"], snap["y"], {k: snap[k] for k in ("u", "v", "p", "rho")})
            snapshots.append(snap)

    tree = ET.parse(folder / "particles.pvd")
    datasets = tree.getroot().findall("./Collection/DataSet")
    assert [float(d.get("timestep")) for d in datasets] == times
    files = [d.get("file") for d in datasets]
    assert len(set(files)) == len(times)

    for name, snap in zip(files, snapshots):
        reader = vtkXMLPolyDataReader()
        reader.SetFileName(str(folder / name))
        reader.Update()
        poly = reader.GetOutput()
        n = snap["x"].size
        assert poly.GetNumberOfPoints() == n
        assert poly.GetNumberOfVerts() == n
        points = vtk_to_numpy(poly.GetPoints().GetData())
        np.testing.assert_array_equal(points[:, 0], snap["x"])
        np.testing.assert_array_equal(points[:, 1], snap["y"])
        np.testing.assert_array_equal(points[:, 2], 0.0)
        data = poly.GetPointData()
        velocity = vtk_to_numpy(data.GetArray("velocity"))
        assert velocity.shape == (n, 3)
        np.testing.assert_array_equal(velocity[:, 0], snap["u"])
        np.testing.assert_array_equal(velocity[:, 1], snap["v"])
        np.testing.assert_array_equal(vtk_to_numpy(data.GetArray("pressure")), snap["p"])
        np.testing.assert_array_equal(vtk_to_numpy(data.GetArray("density")), snap["rho"])

    # vtkPVDReader belongs to ParaView, not to VTK: the pip `vtk` wheel (9.x) lacks it, so
    # the .pvd is checked as XML above and read with vtkPVDReader only where available.
    import vtk

    pvd_reader_class = getattr(vtk, "vtkPVDReader", None)
    if pvd_reader_class is not None:
        reader = pvd_reader_class()
        reader.SetFileName(str(folder / "particles.pvd"))
        reader.UpdateInformation()
        assert reader.GetNumberOfTimeSteps() == len(times)


# --------------------------------------------------------------------------- folder, summary, log


def test_prepare_run_folder(tmp_path):
    out = tmp_path / "runs" / "C47"
    assert prepare_run_folder(out, overwrite=False) == out
    assert out.is_dir()
    prepare_run_folder(out, overwrite=False)  # empty folder: fine

    for name in runfolder.RUN_FILES:
        (out / name).write_text("old")
    (out / "notes.md").write_text("mine")
    with VTKSeriesWriter(out / "vtk") as writer:
        writer.append(0.0, np.zeros(2), np.zeros(2), {})
    (out / "vtk" / "state.pvsm").write_text("my ParaView state")
    (out / "report").mkdir()
    (out / "report" / "index.html").write_text("stale")

    with pytest.raises(RunFolderExists) as info:
        prepare_run_folder(out, overwrite=False)
    message = str(info.value)
    assert str(out) in message and "--overwrite" in message and "--out" in message
    assert isinstance(info.value, FileExistsError)

    prepare_run_folder(out, overwrite=True)
    left = sorted(p.relative_to(out).as_posix() for p in out.rglob("*"))
    assert left == ["notes.md", "vtk", "vtk/state.pvsm"]


def test_prepare_run_folder_refuses_a_file(tmp_path):
    path = tmp_path / "file"
    path.write_text("x")
    with pytest.raises(RunFolderExists):
        prepare_run_folder(path, overwrite=True)


def test_write_summary_atomic_and_numpy(tmp_path):
    path = tmp_path / "summary.json"
    summary = {
        "status": "completed",
        "steps": np.int64(1234),
        "wall_time_s": np.float32(1.5),
        "particles": {"fluid": np.int32(600)},
        "density_range": np.array([998.0, 1003.5]),
        "converged": np.bool_(True),
        "mass_error": float("nan"),
        "folder": tmp_path,
    }
    write_summary(path, summary)
    write_summary(path, summary)  # replacing an existing summary works too
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]  # no temp file left
    data = json.loads(path.read_text())
    assert data["steps"] == 1234 and data["wall_time_s"] == 1.5
    assert data["particles"] == {"fluid": 600}
    assert data["density_range"] == [998.0, 1003.5]
    assert data["converged"] is True
    assert data["mass_error"] is None  # JSON has no NaN
    assert data["folder"] == str(tmp_path)


def test_write_summary_failure_keeps_previous(tmp_path, monkeypatch):
    path = tmp_path / "summary.json"
    write_summary(path, {"status": "completed"})

    def disk_full(fd):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(files.os, "fsync", disk_full)
    with pytest.raises(OSError, match="No space"):
        write_summary(path, {"status": "failed"})
    assert json.loads(path.read_text()) == {"status": "completed"}
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]


def test_setup_run_log_twice(tmp_path):
    first, second = tmp_path / "a.txt", tmp_path / "b.txt"
    logger = setup_run_log(first)
    assert logger.name == "sloshsph.run"
    logger.info("one")
    assert setup_run_log(first) is logger
    logger.info("two")
    setup_run_log(second)  # the next run of a sweep: the old file gets nothing more
    logger.info("three")
    runfolder.close_run_log()
    lines = first.read_text().splitlines()
    assert len(lines) == 2 and lines[0].endswith("one") and lines[1].endswith("two")
    assert lines[0][:4].isdigit() and "INFO" in lines[0]  # timestamped
    assert second.read_text().strip().endswith("three")
    assert not [h for h in logger.handlers if isinstance(h, logging.FileHandler)]


# --------------------------------------------------------------------------- reading, plotting


def test_open_run(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        open_run(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match="not a sloshsph run folder"):
        open_run(tmp_path / "empty")

    out = prepare_run_folder(tmp_path / "run", overwrite=False)
    (out / "config.toml").write_text('name = "C47"\n')
    _, (t, eta, _) = _write_probes(out / "probes.nc", 30)
    write_summary(out / "summary.json", {"status": "completed", "steps": np.int64(3)})

    run = open_run(out)
    assert run.path == out
    assert run.summary["steps"] == 3 and run.status == "completed"
    assert run.config_text.startswith('name = "C47"')
    probes = run.probes
    assert probes is run.probes  # cached
    np.testing.assert_array_equal(probes["eta"].values, eta)
    assert probes["eta"].attrs["units"] == "m"
    # The file is not held open: it can be replaced underneath the handle.
    os.replace(out / "probes.nc", out / "probes_old.nc")
    _write_probes(out / "probes.nc", 5)
    assert run.refresh().probes.sizes["time"] == 5
    with pytest.raises(FileNotFoundError, match="surface.nc"):
        run.surface


def test_group_probes():
    assert group_probes(PROBE_X) == [[0, 1], [2, 3]]
    assert group_probes(np.array([0.99, 0.01]), tank_length=1.0) == [[1], [0]]
    assert group_probes(np.array([0.1, 0.2]), tank_length=1.0) == [[0, 1]]


def test_plot_probes(tmp_path):
    nc = tmp_path / "probes.nc"
    _write_probes(nc, 600)
    png = plot_probes(nc, tmp_path / "probes.png")
    assert png == tmp_path / "probes.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert png.stat().st_size > 10_000

    # All-NaN probe and no period (still water): still a figure, time in seconds.
    still = tmp_path / "still.nc"
    with ProbeWriter(still, [0.5], {**PROBE_ATTRS, "period": None, "case": "still"}) as writer:
        for k in range(50):
            writer.append(0.01 * k, [np.nan], 0.0)
    png = plot_probes(still, tmp_path / "still.png", title="still water")
    assert png.stat().st_size > 5_000
