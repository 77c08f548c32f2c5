"""The run folder's NetCDF files (README, The run folder): probes.nc, surface.nc and
particles.nc.

The file names, variable names, dimension orders and attributes written here are the
user-facing contract: analysis scripts, the report and outside checks read them by name.
How records are buffered, flushed and kept readable through a kill is the record
writer's (sloshsph.io.records).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from typing import Any

import netCDF4
import numpy as np

from .records import DEFAULT_FLUSH_EVERY, RecordWriter, float_vector, same_coordinate

__all__ = ["PARTICLE_FIELDS", "ParticleWriter", "ProbeWriter", "SurfaceWriter", "read_probe_record"]


class ProbeWriter(RecordWriter):
    """probes.nc: wave-probe elevations ``eta(probe_x, time)`` and ``tank_x(time)``, and
    with ``theta`` (a rotating tank: motion.kind "roll" or "table") the tank's angle
    ``theta(time)``.

    ``attrs`` must name the quantities needed to read the probes without the config
    (README, The run folder): omega, omega1, period, fill_depth, case. A None value among
    the numbers is written as NaN (e.g. no forcing frequency for still water), a None
    case as "".
    """

    title = "sloshsph wave probes"
    required_attrs = ("omega", "omega1", "period", "fill_depth", "case")

    def __init__(
        self,
        path: str | os.PathLike,
        probe_x: np.ndarray,
        attrs: Mapping[str, Any],
        *,
        flush_every: int = DEFAULT_FLUSH_EVERY,
        compress: bool = True,
        resume_records: int | None = None,
        theta: bool = False,
        flush_seconds: float = 0.0,
    ) -> None:
        missing = [key for key in self.required_attrs if key not in attrs]
        if missing:
            raise ValueError(f"probes.nc needs global attributes {missing} (missing)")
        attrs = dict(attrs)
        for key in self.required_attrs:
            if attrs[key] is None:
                attrs[key] = "" if key == "case" else math.nan
        self.probe_x = np.array(probe_x, dtype=np.float64, copy=True).reshape(-1)
        if self.probe_x.size == 0:
            raise ValueError("ProbeWriter needs at least one probe position")
        self._eta: list[np.ndarray] = []
        self._tank_x: list[float] = []
        self.theta = bool(theta)
        self._theta: list[float] = []
        super().__init__(path, attrs, flush_every, compress, resume_records,
                         flush_seconds=flush_seconds)

    def _define(self, ds: netCDF4.Dataset) -> None:
        n = self.probe_x.size
        ds.createDimension("probe_x", n)
        px = ds.createVariable("probe_x", "f8", ("probe_x",))
        px.setncatts(
            {
                "units": "m",
                "long_name": "probe position from the left wall (tank frame)",
                "axis": "X",
            }
        )
        px[:] = self.probe_x
        self._data_var(
            ds,
            "eta",
            ("probe_x", "time"),
            "m",
            "free-surface elevation above the still-water level",
            (n, 512),
            comment="NaN where the probe found no water",
        )
        self._data_var(
            ds, "tank_x", ("time",), "m", "tank displacement x_T in the laboratory frame", (512,),
            comment="a rolling tank: the x displacement of its pivot (zero for a roll)",
        )
        if self.theta:
            self._data_var(ds, "theta", ("time",), "rad",
                           "tank angle, counter-clockwise from the laboratory", (512,))

    def append(self, t: float, eta: np.ndarray, tank_x: float, theta: float = 0.0) -> None:
        """Buffer one probe sample: eta per probe (m, NaN if dry), tank position (m) and,
        where the file has it, tank angle (rad)."""
        eta = float_vector(eta, self.probe_x.size, "eta")
        self._start_record(t)
        self._eta.append(eta)
        self._tank_x.append(float(tank_x))
        self._theta.append(float(theta))
        self._end_record()

    def _block_data(self):
        data = {"eta": np.stack(self._eta, axis=1),
                "tank_x": np.asarray(self._tank_x, dtype=np.float64)}
        if self.theta:
            data["theta"] = np.asarray(self._theta, dtype=np.float64)
        return data

    def _write_block(self, ds, start, stop, data):
        ds["eta"][:, start:stop] = data["eta"]
        ds["tank_x"][start:stop] = data["tank_x"]
        if self.theta:
            ds["theta"][start:stop] = data["theta"]

    def _check_layout(self, ds):
        same_coordinate(ds, "probe_x", self.probe_x, self.path)

    def _clear_block(self):
        self._eta.clear()
        self._tank_x.clear()
        self._theta.clear()


def read_probe_record(path: str | os.PathLike, n_records: int) -> tuple[np.ndarray, np.ndarray]:
    """The first ``n_records`` samples of probes.nc: ``(time (n,), eta (probe_x, n))``, both
    float64 exactly as written (NaN where a probe was dry, not masked).

    Why: a resumed run's callbacks that keep the probe record (the steady-state stop)
    rebuild it from the file, cut back to the checkpoint, so they continue with the very
    numbers the uninterrupted run held in memory."""
    with netCDF4.Dataset(path) as ds:
        ds.set_auto_mask(False)
        if ds.dimensions["time"].size < n_records:
            raise ValueError(f"{path} holds {ds.dimensions['time'].size} records, "
                             f"{n_records} were asked for")
        t = np.asarray(ds["time"][:n_records], dtype=np.float64)
        eta = np.asarray(ds["eta"][:, :n_records], dtype=np.float64)
    return t, eta


class SurfaceWriter(RecordWriter):
    """surface.nc: free-surface profiles ``eta(time, x)`` on a fixed regular x grid.

    The space-time field shows the bore travelling between the walls; a regular grid
    makes it a plain 2D image for plotting and Fourier analysis.
    """

    title = "sloshsph free-surface profiles"

    def __init__(
        self,
        path: str | os.PathLike,
        x: np.ndarray,
        attrs: Mapping[str, Any],
        *,
        flush_every: int = DEFAULT_FLUSH_EVERY,
        compress: bool = True,
        resume_records: int | None = None,
        flush_seconds: float = 0.0,
    ) -> None:
        self.x = np.array(x, dtype=np.float64, copy=True).reshape(-1)
        if self.x.size == 0:
            raise ValueError("SurfaceWriter needs at least one x position")
        self._eta: list[np.ndarray] = []
        super().__init__(path, attrs, flush_every, compress, resume_records,
                         flush_seconds=flush_seconds)

    def _define(self, ds: netCDF4.Dataset) -> None:
        n = self.x.size
        ds.createDimension("x", n)
        x = ds.createVariable("x", "f8", ("x",))
        x.setncatts(
            {"units": "m", "long_name": "distance from the left wall (tank frame)", "axis": "X"}
        )
        x[:] = self.x
        self._data_var(
            ds,
            "eta",
            ("time", "x"),
            "m",
            "free-surface elevation above the still-water level",
            (min(self.flush_every, 64), n),
            comment="NaN where no water was found",
        )

    def append(self, t: float, eta: np.ndarray) -> None:
        """Buffer one profile: eta (m) at each grid point x."""
        eta = float_vector(eta, self.x.size, "eta")
        self._start_record(t)
        self._eta.append(eta)
        self._end_record()

    def _block_data(self):
        return {"eta": np.stack(self._eta, axis=0)}

    def _write_block(self, ds, start, stop, data):
        ds["eta"][start:stop, :] = data["eta"]

    def _check_layout(self, ds):
        same_coordinate(ds, "x", self.x, self.path)

    def _clear_block(self):
        self._eta.clear()


#: particles.nc variables: name -> (units, long_name). Units are CF/udunits strings.
PARTICLE_FIELDS: dict[str, tuple[str, str]] = {
    "x": ("m", "particle position from the left wall (tank frame)"),
    "y": ("m", "particle height above the tank floor (tank frame)"),
    "u": ("m s-1", "particle horizontal velocity (tank frame)"),
    "v": ("m s-1", "particle vertical velocity (tank frame)"),
    "p": ("Pa", "pressure"),
    "rho": ("kg m-3", "density"),
}


class ParticleWriter(RecordWriter):
    """particles.nc: fluid-particle snapshots ``x, y, u, v, p, rho(time, particle)``.

    The particle count is fixed for a run (no inflow/outflow), so ``particle`` is a
    fixed dimension and one snapshot is one chunk. Snapshots are large, hence the
    smaller default ``flush_every`` and zlib compression.
    """

    title = "sloshsph particle snapshots"

    def __init__(
        self,
        path: str | os.PathLike,
        n_particles: int,
        attrs: Mapping[str, Any],
        *,
        flush_every: int = 10,
        compress: bool = True,
        resume_records: int | None = None,
    ) -> None:
        self.n_particles = int(n_particles)
        if self.n_particles < 1:
            raise ValueError(f"n_particles must be >= 1, got {n_particles!r}")
        self._fields: dict[str, list[np.ndarray]] = {name: [] for name in PARTICLE_FIELDS}
        super().__init__(path, attrs, flush_every, compress, resume_records)

    def _define(self, ds: netCDF4.Dataset) -> None:
        ds.createDimension("particle", self.n_particles)
        for name, (units, long_name) in PARTICLE_FIELDS.items():
            self._data_var(ds, name, ("time", "particle"), units, long_name, (1, self.n_particles))

    def append(self, t: float, fields: Mapping[str, np.ndarray]) -> None:
        """Buffer one snapshot; ``fields`` holds exactly x, y, u, v, p, rho per particle."""
        missing = [name for name in PARTICLE_FIELDS if name not in fields]
        unknown = [name for name in fields if name not in PARTICLE_FIELDS]
        if missing or unknown:
            raise ValueError(
                f"particle snapshot fields must be {list(PARTICLE_FIELDS)}; "
                f"missing {missing}, unknown {unknown}"
            )
        arrays = {name: float_vector(fields[name], self.n_particles, name) for name in PARTICLE_FIELDS}
        self._start_record(t)
        for name, arr in arrays.items():
            self._fields[name].append(arr)
        self._end_record()

    def _block_data(self):
        return {name: np.stack(rows, axis=0) for name, rows in self._fields.items()}

    def _write_block(self, ds, start, stop, data):
        for name, rows in data.items():
            ds[name][start:stop, :] = rows

    def _check_layout(self, ds):
        n = len(ds.dimensions["particle"]) if "particle" in ds.dimensions else None
        if n != self.n_particles:
            raise ValueError(f"{self.path.name} has {n} particles, the run {self.n_particles}")

    def _clear_block(self):
        for rows in self._fields.values():
            rows.clear()
