"""The NetCDF record writer behind probes.nc, surface.nc and particles.nc.

Design choices, and why:

* The writers buffer records in memory and write them in blocks of ``flush_every``
  records. Writing every probe sample separately would cost one HDF5 call per variable and
  step; a block of a few hundred is cheap and still bounds what a crash can lose.
* With ``flush_seconds > 0`` a full block waits until that much wall time has passed since
  the last flush (the run's outputs use FLUSH_SECONDS). Each flush is fsync'ed (below), tens
  of milliseconds on a busy disk: a depth-averaged run fills a block of 200 probe records
  in a fraction of a second, so counting records alone spent a third of its wall time in
  flushes. A killed run still has every record up to its last flush, which is now at most
  ``flush_seconds`` of wall time old (or one block, when blocks take longer than that, as
  in a particle run); a checkpoint flushes everything first, as before. The buffer never
  holds more than MAX_BLOCKS_BUFFERED blocks, whatever the clock says.
* Each block is written by opening the file, appending, ``sync()``-ing and closing it again.
  HDF5 locks a file that a process holds open for writing, so a file held open for the
  whole run could not be read by another process (a notebook watching a long run, a killed
  run's post-mortem) without ``HDF5_USE_FILE_LOCKING=FALSE``.
* The visible file is never written in place (``safe_writes``): HDF5 is not crash-safe,
  and a process killed inside a write can leave a file that no longer opens. Each writer
  keeps a hidden twin, ``.NAME.shadow``, one block behind: a flush appends the missing
  blocks to the twin, fsyncs it and swaps it in with os.replace, and the previous visible
  file (kept by a hard link) becomes the next twin. Every moment of the run therefore has
  a complete, closed file under the visible name holding every record up to the last
  flush; the cost is each block written twice plus a few renames, not a copy of the file
  per flush (README, "Reliability", measured). The twin is removed at ``close``.
* A resumed run (``resume_records``) cuts the existing file back to the records its
  checkpoint counted, so the series continues without gaps or duplicates.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Mapping
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import netCDF4
import numpy as np

from ..version import __version__
from ..errors import OutputError
from .files import atomic_write, copy_file, fsync_dir, fsync_path, jsonable, unlink_if_file

__all__ = ["DEFAULT_FLUSH_EVERY", "FLUSH_SECONDS", "MAX_BLOCKS_BUFFERED", "RecordWriter", "float_vector", "same_coordinate"]

DEFAULT_FLUSH_EVERY = 200

FLUSH_SECONDS = 2.0
"""Wall seconds a run's probes.nc and surface.nc wait, at least, between two flushes (the
driver's samplers pass it; a writer's own default is 0: flush every full block)."""

MAX_BLOCKS_BUFFERED = 50
"""With flush_seconds, a flush after this many blocks even if the time has not passed:
bounds the memory (surface.nc at 400 cells: 50 x 200 records of ~500 values, 40 MB)."""


def _clean_attrs(attrs: Mapping[str, Any]) -> dict[str, Any]:
    """Turn a dict of Python/numpy values into values netCDF4 accepts as attributes.

    netCDF has no bool, None, Path or nested types: bools become 0/1, numpy scalars
    plain numbers, numeric sequences arrays, mappings JSON text, None is dropped.
    """
    clean: dict[str, Any] = {}
    for key, value in attrs.items():
        if value is None:
            continue
        if isinstance(value, np.generic):
            value = value.item()
        if isinstance(value, bool):
            value = int(value)
        elif isinstance(value, (int, float, str)):
            pass
        elif isinstance(value, Mapping):
            value = json.dumps(jsonable(value))
        elif isinstance(value, (list, tuple, np.ndarray)):
            arr = np.asarray(value)
            value = arr if arr.dtype.kind in "iuf" else json.dumps(jsonable(list(value)))
        else:
            value = str(value)
        clean[str(key)] = value
    return clean


def _global_attrs(title: str, attrs: Mapping[str, Any]) -> dict[str, Any]:
    """Caller's attributes plus the CF bookkeeping every sloshsph file carries."""
    merged = {"title": title}
    merged.update(_clean_attrs(attrs))
    merged["Conventions"] = "CF-1.8"
    merged["source"] = f"sloshsph {__version__}"
    merged["date_created"] = datetime.now(timezone.utc).isoformat(timespec="seconds")
    return merged


class _Block:
    """Records [start, stop): their times and the subclass's stacked arrays."""

    __slots__ = ("start", "stop", "times", "data")

    def __init__(self, start: int, stop: int, times: np.ndarray, data: dict[str, np.ndarray]):
        self.start, self.stop, self.times, self.data = start, stop, times, data


def _copy_truncated(src: Path, dst: Path, n_keep: int, block: int = 256) -> None:
    """Copy NetCDF file ``src`` to ``dst`` keeping the first ``n_keep`` records along
    ``time``: same dimensions, variables, chunking, compression and attributes."""
    with netCDF4.Dataset(src) as s, netCDF4.Dataset(dst, "w", format="NETCDF4") as d:
        s.set_auto_mask(False)
        d.set_auto_mask(False)
        d.setncatts({k: s.getncattr(k) for k in s.ncattrs()})
        for name, dim in s.dimensions.items():
            d.createDimension(name, None if dim.isunlimited() else len(dim))
        for name, var in s.variables.items():
            filters = var.filters() or {}
            chunking = var.chunking()
            attrs = {k: var.getncattr(k) for k in var.ncattrs()}
            fill = attrs.pop("_FillValue", None)
            out = d.createVariable(
                name, var.dtype, var.dimensions, fill_value=fill,
                chunksizes=None if chunking == "contiguous" else chunking,
                zlib=bool(filters.get("zlib")), complevel=int(filters.get("complevel") or 4),
                shuffle=bool(filters.get("shuffle")),
            )
            out.setncatts(attrs)
            if "time" not in var.dimensions:
                out[...] = var[...]
                continue
            axis = var.dimensions.index("time")
            for a in range(0, n_keep, block):
                index = [slice(None)] * var.ndim
                index[axis] = slice(a, min(a + block, n_keep))
                out[tuple(index)] = var[tuple(index)]


class RecordWriter:
    """Shared buffering/flushing for the NetCDF writers with an unlimited ``time``.

    Subclasses define the file layout in ``_define``, stack their buffered records in
    ``_block_data``, write a block in ``_write_block`` and check an existing file's layout
    (for a resumed run) in ``_check_layout``; this class owns when and how that happens.

    ``resume_records=n`` opens an existing file instead of creating one, keeps its first
    n records (a resumed run's checkpoint counted n) and appends after them.
    ``flush_seconds``: a full block is flushed only once this much wall time has passed
    since the last flush (module docstring); 0 flushes every full block.
    """

    title = "sloshsph output"
    #: write through the hidden twin (module docstring); False appends to the visible
    #: file in place, the old way, kept for measuring the cost
    safe_writes = True

    def __init__(
        self,
        path: str | os.PathLike,
        attrs: Mapping[str, Any],
        flush_every: int,
        compress: bool,
        resume_records: int | None = None,
        *,
        flush_seconds: float = 0.0,
    ) -> None:
        if int(flush_every) < 1:
            raise ValueError(f"flush_every must be >= 1, got {flush_every!r}")
        if not (math.isfinite(flush_seconds) and flush_seconds >= 0):
            raise ValueError(f"flush_seconds must be >= 0, got {flush_seconds!r}")
        self.path = Path(path)
        self.flush_every = int(flush_every)
        self.flush_seconds = float(flush_seconds)
        self._last_flush = time.monotonic()
        self._compression = {"zlib": True, "complevel": 1, "shuffle": True} if compress else {}
        self._times: list[float] = []
        self._n_written = 0
        self._last_time = -math.inf
        self._closed = False
        self._shadow = self.path.with_name(f".{self.path.name}.shadow")
        self._keep = self.path.with_name(f".{self.path.name}.keep")
        self._lag: _Block | None = None  # the block the twin lacks; None: twin unknown
        for stale in (self._shadow, self._keep):  # left by a killed run
            unlink_if_file(stale)
        if resume_records is None:
            self._create(attrs)
        else:
            self._reopen(int(resume_records))

    def _create(self, attrs: Mapping[str, Any]) -> None:
        def define(tmp: Path) -> None:
            with netCDF4.Dataset(tmp, "w", format="NETCDF4") as ds:
                ds.setncatts(_global_attrs(self.title, attrs))
                ds.createDimension("time", None)
                time = ds.createVariable("time", "f8", ("time",), chunksizes=(512,))
                time.setncatts(
                    {
                        "units": "s",
                        "long_name": "time since the start of the run",
                        "standard_name": "time",
                        "axis": "T",
                    }
                )
                self._define(ds)

        atomic_write(self.path, define)

    def _reopen(self, n_keep: int) -> None:
        if not self.path.is_file():
            raise FileNotFoundError(f"{self.path} is missing; cannot continue its records")
        with netCDF4.Dataset(self.path) as ds:
            self._check_layout(ds)
            times = np.asarray(ds["time"][:], dtype=np.float64)
        if times.size < n_keep:
            raise ValueError(f"{self.path.name} holds {times.size} records, the checkpoint "
                             f"counted {n_keep}")
        if times.size > n_keep:  # records written after the checkpoint: drop them
            atomic_write(self.path, lambda tmp: _copy_truncated(self.path, tmp, n_keep))
        self._n_written = n_keep
        self._last_time = float(times[n_keep - 1]) if n_keep else -math.inf

    # -- subclass hooks
    def _define(self, ds: netCDF4.Dataset) -> None:
        raise NotImplementedError

    def _block_data(self) -> dict[str, np.ndarray]:
        raise NotImplementedError

    def _write_block(self, ds: netCDF4.Dataset, start: int, stop: int,
                     data: dict[str, np.ndarray]) -> None:
        raise NotImplementedError

    def _clear_block(self) -> None:
        raise NotImplementedError

    def _check_layout(self, ds: netCDF4.Dataset) -> None:
        raise NotImplementedError

    def _data_var(self, ds, name, dims, units, long_name, chunks, **extra):
        """Float64 variable, NaN-filled so unwritten or dry values read as missing."""
        var = ds.createVariable(
            name, "f8", dims, fill_value=np.nan, chunksizes=chunks, **self._compression
        )
        var.setncatts({"units": units, "long_name": long_name, **extra})
        return var

    # -- record bookkeeping
    def _start_record(self, t: float) -> None:
        """Check the writer is open and time increases, before a record is buffered."""
        if self._closed:
            raise ValueError(f"{type(self).__name__} for {self.path} is closed")
        t = float(t)
        if not t > self._last_time:
            raise ValueError(
                f"time must increase from record to record: got t={t!r} after "
                f"t={self._last_time!r} ({self.path.name})"
            )
        self._last_time = t
        self._times.append(t)

    def _end_record(self) -> None:
        n = len(self._times)
        if n < self.flush_every:
            return
        if (self.flush_seconds <= 0.0 or n >= MAX_BLOCKS_BUFFERED * self.flush_every
                or time.monotonic() - self._last_flush >= self.flush_seconds):
            self.flush()

    @property
    def n_records(self) -> int:
        """Records appended so far, written or still buffered."""
        return self._n_written + len(self._times)

    @property
    def n_written(self) -> int:
        """Records in the file (flushed)."""
        return self._n_written

    @property
    def last_time(self) -> float:
        """Time of the last record appended (-inf before the first)."""
        return self._last_time

    def flush(self) -> None:
        """Write the buffered records and sync, so other readers see them now.

        If the write fails (a full disk) the records stay buffered and the visible file
        keeps what it had."""
        if not self._times:
            return
        start, stop = self._n_written, self._n_written + len(self._times)
        block = _Block(start, stop, np.asarray(self._times, dtype=np.float64), self._block_data())
        try:
            self._commit(block)
        except OutputError:
            raise
        except OSError as e:  # e.g. ENOSPC: name the file; the visible one is intact
            raise OutputError(f"cannot write {self.path}: {e.strerror or e}", e.errno) from e
        except RuntimeError as e:  # netCDF4's I/O errors ("NetCDF: HDF error", ...)
            if not str(e).startswith("NetCDF"):
                raise
            raise OutputError(f"cannot write {self.path}: {e}") from e
        self._n_written = stop
        self._times.clear()
        self._clear_block()
        self._last_flush = time.monotonic()

    def _write(self, ds: netCDF4.Dataset, block: _Block) -> None:
        ds["time"][block.start:block.stop] = block.times
        self._write_block(ds, block.start, block.stop, block.data)

    def _commit(self, block: _Block) -> None:
        if not self.safe_writes:
            with netCDF4.Dataset(self.path, "a") as ds:
                self._write(ds, block)
                ds.sync()
            return
        try:
            if self._lag is None:  # first flush, or after a failed one: a fresh twin
                copy_file(self.path, self._shadow)
                pending = [block]
            else:
                pending = [self._lag, block]
            with netCDF4.Dataset(self._shadow, "a") as ds:
                for b in pending:
                    self._write(ds, b)
            fsync_path(self._shadow)
            # publish: the current file keeps a second name and becomes the next twin
            unlink_if_file(self._keep)
            try:
                os.link(self.path, self._keep)
            except OSError:  # a file system without hard links: copy instead
                copy_file(self.path, self._keep)
            os.replace(self._shadow, self.path)
            os.replace(self._keep, self._shadow)
            fsync_dir(self.path.parent)
        except BaseException:
            self._lag = None
            raise
        self._lag = block

    def close(self) -> None:
        """Flush what is buffered and remove the twin; further appends raise. Safe to
        call twice (a failed flush is not retried)."""
        if self._closed:
            return
        self._closed = True
        try:
            self.flush()
        finally:
            self._lag = None
            for twin in (self._shadow, self._keep):
                try:
                    unlink_if_file(twin)
                except OSError:
                    pass

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def same_coordinate(ds, name: str, values: np.ndarray, path: Path) -> None:
    """ValueError unless the file's coordinate ``name`` equals ``values``."""
    saved = np.asarray(ds[name][:], dtype=np.float64) if name in ds.variables else None
    if saved is None or saved.shape != values.shape or not np.array_equal(saved, values):
        raise ValueError(f"{path.name}: its {name} differs from this run's")


def float_vector(values, n: int, what: str) -> np.ndarray:
    """A float64 copy of ``values`` of length n: the caller may reuse its arrays."""
    arr = np.array(values, dtype=np.float64, copy=True).reshape(-1)
    if arr.shape != (n,):
        raise ValueError(f"{what}: expected {n} values, got shape {np.shape(values)}")
    return arr

