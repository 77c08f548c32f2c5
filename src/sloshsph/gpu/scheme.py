"""One right-hand-side evaluation on the device (docs/method.md M1, M4-M12b, M16, M10b):
the CUDA counterpart of schemes/csph.py's ``CSPH.rates`` for the default numerics.

fluid fields (M1) -> ghosts (M11: count, prefix sum, fill) -> cells (gpu/cells.py)
(``neighbourhood``: also what the measurements, gpu/measure.py, sum over) -> pass 1 (M4,
M5, M10's gradient; at a step's first evaluation M16's surface indicator) -> the ghosts'
Shepard sums and gradients -> pass 2 (M6/M7, M9, M10, M12b). A step's first evaluation
also gives M16's direction and M10b's mismatch. Every array stays on the
device; the host learns the ghost count alone (one integer per evaluation).

Members of a batch (``members`` > 1: tanks of the same geometry and particle count, e.g.
an ensemble's) are one set of arrays, member m's fluid particles at [m n, (m + 1) n),
each in a block of cells of its own, each with its own frame: one set of launches for
all.
"""

from __future__ import annotations

import numpy as np
from numba import cuda

from ..physics.kernels import kernel_w, lattice_shepard
from . import ghosts, passes
from .cells import CellList, Scan, launch


class DeviceScheme:
    """Buffers and constants of the evaluations of ``members`` tanks of ``per`` fluid
    particles each (``nf`` = members x per in all).

    ``consts``: a ``schemes.csph.CSPH`` built from the same configuration, whose
    constants (h, support, c0, coefficients) are read here once, so both paths take the
    same numbers. ``mass``, ``dv0`` (host arrays, the members' one after the other) are
    copied to the device."""

    def __init__(self, consts, mass: np.ndarray, dv0: np.ndarray, members: int = 1):
        self.nf = nf = int(mass.size)
        self.members = int(members)
        self.per = nf // self.members
        self.h = consts.h
        self.support = consts.support
        self.length, self.height = consts.length, consts.height
        self.rho0, self.c0 = consts.rho0, consts.c0
        self.visc_coef, self.delta_coef = consts.visc_coef, consts.delta_coef
        self.kappa_max, self.kappa_filter = consts.kappa_max, consts.kappa_filter
        self.kernel_kind = consts.kernel.kind  # the measurements' (gpu/measure.py)
        self.support_factor = consts.kernel.support_factor
        self.w_dx = kernel_w(consts.kernel.kind, consts.dx, consts.h)
        self.c_lattice = lattice_shepard(consts.kernel.kind, consts.h, consts.dx)
        self.relax_volumes = consts.relax_volumes
        self.mass = cuda.to_device(np.ascontiguousarray(mass, dtype=np.float64))
        self.dv0 = cuda.to_device(np.ascontiguousarray(dv0, dtype=np.float64))
        self.cells = CellList(self.length, self.height, self.support, 2 * nf + 64,
                              self.members)
        g = self.cells.grid
        self.grid = (g.xmin, g.ymin, g.size, g.ncx, g.ncy, self.per)
        self.frames = cuda.device_array((self.members, 6))
        self.image_count = cuda.device_array(nf, dtype=np.int64)
        self.image_offset = cuda.device_array(nf + 1, dtype=np.int64)
        self.image_scan = Scan(nf)
        self.binv = cuda.device_array((nf, 6))
        self.set_a = cuda.device_array(nf, dtype=np.bool_)
        self.nrm = cuda.device_array((nf, 2))
        self.direction = cuda.device_array((nf, 2))
        self.raw_mismatch = cuda.device_array(nf)
        self.mismatch = cuda.device_array(nf)
        self.n_total = nf
        self._alloc(2 * nf + 64)

    def _alloc(self, cap: int) -> None:
        """Combined fluid + ghost buffers of ``cap`` particles."""
        self.cap = cap
        (self.ax, self.ay, self.au, self.av, self.ap, self.arho, self.adv, self.ashep,
         self.alam, self.afx, self.afy) = (cuda.device_array(cap) for _ in range(11))
        self.agrad = cuda.device_array((cap, 2))
        self.parent = cuda.device_array(cap, dtype=np.int64)
        self.kind = cuda.device_array(cap, dtype=np.int64)
        if self.cells.capacity < cap:
            self.cells.reserve(cap)

    def neighbourhood(self, x, y, u, v, logj, frames) -> None:
        """The combined fluid + ghost arrays of the fluid state (device arrays) and their
        cells: the fluid's fields (M1), the ghosts (M11: count, prefix sum, fill, with
        each member's frame of M12b, ``frames`` a (members, 6) host array), the cell list
        (gpu/cells.py). An evaluation's first part; the measurements' (gpu/measure.py)
        whole neighbourhood."""
        nf = self.nf
        self.frames.copy_to_device(np.ascontiguousarray(frames, dtype=np.float64))
        passes.fluid_fields[launch(nf)](nf, x, y, u, v, logj, self.mass, self.dv0, self.rho0,
                                        self.c0, self.ax, self.ay, self.au, self.av, self.ap,
                                        self.arho, self.adv)
        ghosts.count_images[launch(nf)](x, y, nf, self.length, self.height, self.support,
                                        self.image_count)
        self.image_scan(self.image_count, self.image_offset)
        ng = int(self.image_offset[nf:nf + 1].copy_to_host()[0])
        nt = nf + ng
        if nt > self.cap:
            self._alloc(int(1.5 * nt))
            passes.fluid_fields[launch(nf)](nf, x, y, u, v, logj, self.mass, self.dv0,
                                            self.rho0, self.c0, self.ax, self.ay, self.au,
                                            self.av, self.ap, self.arho, self.adv)
        self.n_total = nt
        ghosts.fill_ghosts[launch(nf)](nf, self.per, self.image_offset, self.length, self.height,
                                       self.support, self.frames, self.rho0, self.c0,
                                       self.parent, self.kind, self.ax, self.ay, self.au,
                                       self.av, self.ap, self.arho, self.adv, self.afx, self.afy)
        self.cells.build(self.ax, self.ay, nt, nf, self.per, self.parent)

    def evaluate(self, x, y, u, v, logj, frames, first: bool, du, dv, dl) -> None:
        """(du/dt, dv/dt, d lnJ/dt) of the fluid state (device arrays) into (du, dv, dl);
        ``frames`` each member's tank frame (bx, by, omega, alpha, px, py) of M12b, a
        (members, 6) host array; ``first``: a step's first evaluation, which also leaves
        M16's ``direction`` and M10b's ``mismatch``."""
        self.neighbourhood(x, y, u, v, logj, frames)
        nf, nt, frame = self.nf, self.n_total, self.frames
        ng = nt - nf
        start, order, grid, h = self.cells.start, self.cells.order, self.grid, self.h
        surface = bool(first)
        passes.moments[launch(nf)](nf, self.ax, self.ay, self.adv, self.arho, start, order,
                                   grid, h, self.kappa_max, self.kappa_filter,
                                   self.delta_coef > 0.0, surface, self.ashep, self.binv,
                                   self.set_a, self.agrad, self.alam, self.nrm)
        if ng:
            ghosts.ghosts_from_parents[launch(ng)](
                nf, nt, self.parent, self.kind, self.c0, self.arho, self.afx, self.afy,
                self.ashep, self.agrad, self.alam, surface)
        passes.rates[launch(nf)](nf, self.ax, self.ay, self.au, self.av, self.ap, self.adv,
                                 self.arho, self.ashep, self.agrad, self.binv, self.set_a,
                                 start, order, grid, h, self.visc_coef, self.rho0,
                                 self.delta_coef, frame, dl, du, dv)
        if first:
            passes.shift_direction[launch(nf)](nf, self.ax, self.ay, self.adv, self.alam,
                                               self.nrm, start, order, grid, h, self.w_dx,
                                               self.direction)
            if self.relax_volumes:
                passes.interior_mismatch[launch(nf)](nf, self.ax, self.ay, self.alam,
                                                     self.ashep, self.c_lattice, start, order,
                                                     grid, h, self.raw_mismatch)
                passes.smoothed_mismatch[launch(nf)](nf, self.ax, self.ay, self.adv,
                                                     self.raw_mismatch, start, order, grid, h,
                                                     self.mismatch)
