"""The run folder's wall records (README, Sensors and wall loads): pressure.nc and loads.nc.

As in netcdf.py, the names, dimensions and attributes written here are the user-facing
contract; the buffering, flushing and kill safety are the record writer's
(sloshsph.io.records).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

import netCDF4
import numpy as np

from .records import DEFAULT_FLUSH_EVERY, RecordWriter, float_vector, same_coordinate

__all__ = ["LOAD_FIELDS", "LoadsWriter", "PressureWriter"]


class PressureWriter(RecordWriter):
    """pressure.nc: gauge pressure ``p(point, time)`` (Pa) at wall sensors, their positions
    ``point_x(point)``, ``point_y(point)`` (m, tank frame) and the coordinate ``point``
    (the sensor's index in ``pressure.points``)."""

    title = "sloshsph wall-pressure sensors"

    def __init__(self, path: str | os.PathLike, points: np.ndarray, attrs: Mapping[str, Any], *,
                 flush_every: int = DEFAULT_FLUSH_EVERY, compress: bool = True,
                 resume_records: int | None = None) -> None:
        self.points = np.array(points, dtype=np.float64, copy=True).reshape(-1, 2)
        if self.points.shape[0] == 0:
            raise ValueError("PressureWriter needs at least one sensor")
        self._p: list[np.ndarray] = []
        super().__init__(path, attrs, flush_every, compress, resume_records)

    def _define(self, ds: netCDF4.Dataset) -> None:
        n = self.points.shape[0]
        ds.createDimension("point", n)
        index = ds.createVariable("point", "i4", ("point",))
        index.setncatts({"units": "1", "long_name": "sensor index in pressure.points"})
        index[:] = np.arange(n)
        for name, column, long_name in (
                ("point_x", 0, "sensor position from the left wall (tank frame)"),
                ("point_y", 1, "sensor height above the tank floor (tank frame)")):
            var = ds.createVariable(name, "f8", ("point",))
            var.setncatts({"units": "m", "long_name": long_name})
            var[:] = self.points[:, column]
        self._data_var(ds, "p", ("point", "time"), "Pa", "gauge pressure on the wall",
                       (n, 512), comment="0 where the sensor is dry (docs/method.md M17)")

    def append(self, t: float, p: np.ndarray) -> None:
        """Buffer one sample: the gauge pressure (Pa) at each sensor."""
        p = float_vector(p, self.points.shape[0], "p")
        self._start_record(t)
        self._p.append(p)
        self._end_record()

    def _block_data(self):
        return {"p": np.stack(self._p, axis=1)}

    def _write_block(self, ds, start, stop, data):
        ds["p"][:, start:stop] = data["p"]

    def _check_layout(self, ds):
        same_coordinate(ds, "point_x", self.points[:, 0], self.path)
        same_coordinate(ds, "point_y", self.points[:, 1], self.path)

    def _clear_block(self):
        self._p.clear()


#: loads.nc variables: name -> (units, long_name)
LOAD_FIELDS: dict[str, tuple[str, str]] = {
    "fx": ("N m-1", "horizontal force of the liquid on the tank per unit breadth (tank axes)"),
    "fy": ("N m-1", "vertical force of the liquid on the tank per unit breadth (tank axes)"),
    "moment": ("N m m-1", "moment of the liquid's force on the tank per unit breadth about "
               "(moment_x, moment_y), counter-clockwise positive"),
}


class LoadsWriter(RecordWriter):
    """loads.nc: ``fx(time)``, ``fy(time)`` (N/m) and ``moment(time)`` (N m/m), the wall
    pressure integrated along the walls (docs/method.md M18). ``attrs`` must give
    ``moment_x``, ``moment_y`` (m, tank coordinates of the moment's reference point)."""

    title = "sloshsph wall loads"

    def __init__(self, path: str | os.PathLike, attrs: Mapping[str, Any], *,
                 flush_every: int = DEFAULT_FLUSH_EVERY, compress: bool = True,
                 resume_records: int | None = None) -> None:
        missing = [k for k in ("moment_x", "moment_y") if k not in attrs]
        if missing:
            raise ValueError(f"loads.nc needs global attributes {missing} (missing)")
        self._rows: list[tuple[float, float, float]] = []
        super().__init__(path, attrs, flush_every, compress, resume_records)

    def _define(self, ds: netCDF4.Dataset) -> None:
        for name, (units, long_name) in LOAD_FIELDS.items():
            self._data_var(ds, name, ("time",), units, long_name, (512,))

    def append(self, t: float, fx: float, fy: float, moment: float) -> None:
        """Buffer one sample of the force (N/m) and moment (N m/m)."""
        self._start_record(t)
        self._rows.append((float(fx), float(fy), float(moment)))
        self._end_record()

    def _block_data(self):
        rows = np.asarray(self._rows, dtype=np.float64).reshape(-1, 3)
        return {name: rows[:, k] for k, name in enumerate(LOAD_FIELDS)}

    def _write_block(self, ds, start, stop, data):
        for name, values in data.items():
            ds[name][start:stop] = values

    def _check_layout(self, ds):
        missing = [name for name in LOAD_FIELDS if name not in ds.variables]
        if missing:
            raise ValueError(f"{self.path.name} lacks {missing}")

    def _clear_block(self):
        self._rows.clear()
