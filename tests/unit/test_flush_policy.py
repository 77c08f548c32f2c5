"""The record writers' flush by wall time (sloshsph.io.records, flush_seconds): full blocks
wait for the clock, a killed writer still has everything up to its last flush, and the
buffer is bounded."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from sloshsph.io import records
from sloshsph.io.netcdf import ProbeWriter

ATTRS = dict(omega=1.0, omega1=1.0, period=6.28, fill_depth=0.1, case="flush")


class _Clock:
    def __init__(self):
        self.now = 1000.0

    def __call__(self):
        return self.now


def _records_in_file(path) -> int:
    with xr.open_dataset(path) as ds:
        return ds.sizes["time"]


@pytest.fixture
def clock(monkeypatch):
    c = _Clock()
    monkeypatch.setattr(records.time, "monotonic", c)
    return c


def test_full_blocks_wait_for_the_clock(tmp_path, clock):
    path = tmp_path / "probes.nc"
    w = ProbeWriter(path, np.arange(2.0), ATTRS, flush_every=4, flush_seconds=2.0)
    for k in range(10):  # two and a half blocks within the same second: nothing flushed
        w.append(0.1 * (k + 1), np.full(2, k), 0.0)
    assert w.n_written == 0 and _records_in_file(path) == 0
    clock.now += 2.5
    w.append(1.1, np.full(2, 10), 0.0)  # the first record after 2 s: all 11 flushed
    assert w.n_written == 11 and _records_in_file(path) == 11
    for k in range(11, 15):  # a full block right after a flush waits again
        w.append(0.1 * (k + 1), np.full(2, k), 0.0)
    assert w.n_written == 11
    w.close()
    with xr.open_dataset(path) as ds:
        np.testing.assert_array_equal(ds.eta.values[0], np.arange(15.0))


def test_without_flush_seconds_every_block_flushes(tmp_path, clock):
    w = ProbeWriter(tmp_path / "probes.nc", np.arange(2.0), ATTRS, flush_every=4)
    for k in range(9):
        w.append(0.1 * (k + 1), np.zeros(2), 0.0)
    assert w.n_written == 8
    w.close()


def test_buffer_is_bounded_whatever_the_clock(tmp_path, clock):
    w = ProbeWriter(tmp_path / "probes.nc", np.arange(2.0), ATTRS, flush_every=2,
                    flush_seconds=1e9)
    cap = records.MAX_BLOCKS_BUFFERED * 2
    for k in range(cap - 1):
        w.append(0.01 * (k + 1), np.zeros(2), 0.0)
    assert w.n_written == 0
    w.append(0.01 * cap, np.zeros(2), 0.0)
    assert w.n_written == cap
    w.close()


def test_unflushed_records_are_lost_flushed_ones_kept(tmp_path, clock):
    """A writer that is never closed (a killed run) leaves the file as of its last flush."""
    path = tmp_path / "probes.nc"
    w = ProbeWriter(path, np.arange(2.0), ATTRS, flush_every=3, flush_seconds=2.0)
    for k in range(3):
        w.append(0.1 * (k + 1), np.full(2, k), 0.0)
    clock.now += 3.0
    w.append(0.4, np.full(2, 3), 0.0)  # flushes 4 records
    for k in range(4, 8):  # a full block again, but within 2 s: buffered, never flushed
        w.append(0.1 * (k + 1), np.full(2, k), 0.0)
    with xr.open_dataset(path) as ds:
        np.testing.assert_array_equal(ds.eta.values[1], np.arange(4.0))


def test_bad_flush_seconds(tmp_path):
    with pytest.raises(ValueError, match="flush_seconds"):
        ProbeWriter(tmp_path / "p.nc", np.arange(2.0), ATTRS, flush_seconds=-1.0)
