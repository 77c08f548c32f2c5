"""Neighbour search on the device: cells by sorted cell keys (docs/method.md §C19).

The CPU path keeps a cell list and Verlet lists with a skin across steps; on the device
every evaluation sorts the particles (fluid and ghosts) by the key of their cell, a
counting sort: count per cell, exclusive prefix sum (``cell_start``), scatter, and an
insertion sort of each cell's few entries by particle index, so that the order of every
pair sum, hence the round-off, is the same from run to run. A pass then visits the 3 x 3
cells around a particle; cells of side just above the support hold every pair within it.
Also the prefix sum itself (``Scan``), which the ghosts use too.
"""

from __future__ import annotations

import math

import numpy as np
from numba import cuda

from ..physics.neighbours import Grid
from .kernels import device

THREADS = 128  # threads per block of every launch


def launch(n: int) -> tuple[int, int]:
    """(blocks, threads per block) of a launch over n items, one thread each: blocks of
    THREADS, fewer threads where n is smaller (the simulator makes a Python thread of
    each, idle or not)."""
    n = max(int(n), 1)
    return (n + THREADS - 1) // THREADS, min(THREADS, n)


@device
def cell_of(px, py, xmin, ymin, size, ncx, ncy):
    """Clamped (cx, cy) cell of a point (``physics.neighbours.cell_of`` on the device)."""
    cx = int(math.floor((px - xmin) / size))
    cy = int(math.floor((py - ymin) / size))
    cx = min(max(cx, 0), ncx - 1)
    cy = min(max(cy, 0), ncy - 1)
    return cx, cy


@device
def member_cells(m, px, py, grid, reach):
    """(ix0, ix1, iy0, iy1, base): the cells within ``reach`` cells of the point (px, py)
    in member m's block, cell (iy, ix) being base + iy ncx + ix; ``grid`` = (xmin, ymin,
    size, ncx, ncy, fluid particles per member)."""
    xmin, ymin, size, ncx, ncy, _ = grid
    cx, cy = cell_of(px, py, xmin, ymin, size, ncx, ncy)
    return (max(cx - reach, 0), min(cx + reach + 1, ncx), max(cy - reach, 0),
            min(cy + reach + 1, ncy), m * ncx * ncy)


@cuda.jit
def _zero_two(a, b, n):
    """a[:n] = b[:n] = 0: a build's cell counts and fill cursors, in one launch."""
    k = cuda.grid(1)
    if k < n:
        a[k] = 0
        b[k] = 0


@cuda.jit
def _chunk_sums(values, n, chunk, sums):
    t = cuda.grid(1)
    if t < sums.size:
        s = 0
        for k in range(t * chunk, min((t + 1) * chunk, n)):
            s += values[k]
        sums[t] = s


@cuda.jit
def _scan_sums(sums):
    if cuda.grid(1) == 0:
        acc = 0
        for t in range(sums.size):
            v = sums[t]
            sums[t] = acc
            acc += v


@cuda.jit
def _chunk_scan(values, n, chunk, sums, out):
    t = cuda.grid(1)
    if t < sums.size:
        acc = sums[t]
        for k in range(t * chunk, min((t + 1) * chunk, n)):
            out[k] = acc
            acc += values[k]
        if t == sums.size - 1:
            out[n] = acc


class Scan:
    """Exclusive prefix sum of n integers into n + 1 (the last the total), in chunks of
    about sqrt(n): one thread per chunk sums it, one thread scans the chunk sums, one
    thread per chunk writes its part. Plain and free of block synchronisation."""

    def __init__(self, n: int):
        self.n = int(n)
        self.chunk = max(64, int(math.ceil(math.sqrt(max(self.n, 1)))))
        self.sums = cuda.device_array(max(1, -(-self.n // self.chunk)), dtype=np.int64)

    def __call__(self, values, out) -> None:
        p = self.sums.size
        _chunk_sums[launch(p)](values, self.n, self.chunk, self.sums)
        _scan_sums[1, 1](self.sums)
        _chunk_scan[launch(p)](values, self.n, self.chunk, self.sums, out)


@cuda.jit
def _cell_keys(x, y, n, n_fluid, per, parent, xmin, ymin, size, ncx, ncy, key, count):
    """The key of particle k: its member's block of cells, then its cell (a ghost is in
    its parent's member; members of ``per`` fluid particles each, fluid first)."""
    k = cuda.grid(1)
    if k < n:
        cx, cy = cell_of(x[k], y[k], xmin, ymin, size, ncx, ncy)
        owner = k if k < n_fluid else parent[k]
        c = (owner // per) * (ncx * ncy) + cy * ncx + cx
        key[k] = c
        cuda.atomic.add(count, c, 1)


@cuda.jit
def _scatter(key, n, start, fill, order):
    k = cuda.grid(1)
    if k < n:
        c = key[k]
        order[start[c] + cuda.atomic.add(fill, c, 1)] = k


@cuda.jit
def _sort_cells(start, ncells, order):
    """Each cell's entries by particle index (the scatter's order is the atomics')."""
    c = cuda.grid(1)
    if c < ncells:
        for a in range(start[c] + 1, start[c + 1]):
            v = order[a]
            b = a - 1
            while b >= start[c] and order[b] > v:
                order[b + 1] = order[b]
                b -= 1
            order[b + 1] = v


class CellList:
    """The cells of one evaluation: ``start`` (ncells + 1, CSR) and ``order`` (particle
    indices by cell) over a grid covering the tank, its ghost layer and a margin; cells of
    side ``support`` (m) and a little more; one such grid per member of a batch, so that
    members never meet."""

    def __init__(self, length: float, height: float, support: float, capacity: int,
                 members: int = 1):
        size = 1.001 * support  # a pair at r < support lies in neighbouring cells
        self.grid = g = Grid.covering(-2.0 * size, length + 2.0 * size, -2.0 * size,
                                      height + 2.0 * size, size)
        self.ncells = members * g.ncx * g.ncy
        self.count = cuda.device_array(self.ncells, dtype=np.int64)
        self.fill = cuda.device_array(self.ncells, dtype=np.int64)
        self.start = cuda.device_array(self.ncells + 1, dtype=np.int64)
        self.scan = Scan(self.ncells)
        self.reserve(capacity)

    def reserve(self, capacity: int) -> None:
        self.capacity = int(capacity)
        self.key = cuda.device_array(self.capacity, dtype=np.int64)
        self.order = cuda.device_array(self.capacity, dtype=np.int64)

    def build(self, x, y, n: int, n_fluid: int, per: int, parent) -> None:
        """Sort the first n particles of (x, y) by member and cell: fluid first
        (``n_fluid``, members of ``per``), then ghosts (their ``parent``'s member)."""
        g, nc = self.grid, self.ncells
        _zero_two[launch(nc)](self.count, self.fill, nc)
        _cell_keys[launch(n)](x, y, n, n_fluid, per, parent, g.xmin, g.ymin, g.size, g.ncx,
                              g.ncy, self.key, self.count)
        self.scan(self.count, self.start)
        _scatter[launch(n)](self.key, n, self.start, self.fill, self.order)
        _sort_cells[launch(nc)](self.start, nc, self.order)
