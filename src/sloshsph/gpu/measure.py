"""Measurements on the device (docs/method.md M15, M17) and the watchdog's numbers
(model/checks.py), so that a sample or a step's check sends a few numbers to the host
instead of the state.

M15 and M17 sum over the combined fluid + ghost arrays and the cells of the last
neighbourhood (``DeviceScheme.neighbourhood``: member m's cells in a block of their own),
the CPU's loops (``csph_passes.shepard_columns``, ``physics.wall_pressure.
sensor_pressures``) with the member an extra index: one thread per (member, line) and per
(member, sensor point). The watchdog's extremes and worst particles are a reduction in
chunks of about sqrt(n) particles (as gpu/cells.py's ``Scan``): one thread per chunk,
then one thread per member over its chunks, each keeping the first particle of equals
as numpy's argmax does.
"""

from __future__ import annotations

import math

import numpy as np
from numba import cuda

from ..model.checks import ParticleChecks
from ..physics.wall_pressure import WET_SHEPARD
from .cells import launch, member_cells
from .kernels import device, frame_force, kernel_w

#: M15: the Shepard sum below which a point of a vertical line is above the surface
SURFACE_SHEPARD = 0.5


@device
def _shepard_at(m, px, py, x, y, dv, h, r2max, kind, start, order, grid):
    """M4's c = sum_j W(x - x_j) dV_j at (px, py) over member m's particles."""
    ix0, ix1, iy0, iy1, base = member_cells(m, px, py, grid, 1)
    s = 0.0
    for iy in range(iy0, iy1):
        for ix in range(ix0, ix1):
            c = base + iy * grid[3] + ix
            for kk in range(start[c], start[c + 1]):
                j = order[kk]
                ddx = x[j] - px
                ddy = y[j] - py
                r2 = ddx * ddx + ddy * ddy
                if r2 < r2max:
                    s += kernel_w(kind, math.sqrt(r2), h) * dv[j]
    return s


@cuda.jit
def surface_columns(m0, n_lines, n_members, xs, y_top, step, x, y, dv, h, support, kind,
                    start, order, grid, out):
    """M15 (``csph_passes.shepard_columns``) along x = xs[k] in members m0, m0 + 1, ...
    (``n_members`` of them), thread t = (m - m0) n_lines + k into out[t]: the Shepard sum
    sampled every ``step`` from the bottom up, the surface where it first drops below
    1/2, linearly interpolated; 0 for a dry bottom, ``y_top`` if it never drops."""
    t = cuda.grid(1)
    if t >= n_lines * n_members:
        return
    m = m0 + t // n_lines
    px = xs[t % n_lines]
    r2max = support * support
    nsteps = int(y_top / step) + 1
    s_prev = 0.0
    y_prev = 0.0
    found = y_top
    for q in range(nsteps):
        py = q * step
        s = _shepard_at(m, px, py, x, y, dv, h, r2max, kind, start, order, grid)
        if s < SURFACE_SHEPARD:
            if q == 0:
                found = 0.0
            else:
                found = y_prev + step * (s_prev - SURFACE_SHEPARD) / (s_prev - s)
            break
        s_prev = s
        y_prev = py
    out[t] = found


@cuda.jit
def sensor_pressures(m0, n_points, n_members, px, py, radius, support_factor, kind, nf, x, y,
                     u, v, p, rho, dv, gfx, gfy, frames, start, order, grid, reach, out_p,
                     out_c):
    """M17 (``physics.wall_pressure.sensor_pressures``) at (px[k], py[k]) in members m0,
    m0 + 1, ..., thread t = (m - m0) n_points + k into out_p[t] (Pa, gauge, 0 where dry)
    and out_c[t] (the Shepard sum), over the cells within ``reach`` cells of the point.
    Each particle's pressure is carried to the point with its own body force (M12b): a
    fluid particle's (j < nf) from its member's frame as the CPU's ``fill_body_force``
    gives it, a ghost's as ``fill_ghosts`` left it in (gfx, gfy)."""
    t = cuda.grid(1)
    if t >= n_points * n_members:
        return
    m = m0 + t // n_points
    sx = px[t % n_points]
    sy = py[t % n_points]
    h = radius / support_factor
    r2max = radius * radius
    bx, by, omega, alpha = frames[m, 0], frames[m, 1], frames[m, 2], frames[m, 3]
    ox, oy = frames[m, 4], frames[m, 5]
    c = 0.0
    s = 0.0
    ix0, ix1, iy0, iy1, base = member_cells(m, sx, sy, grid, reach)
    for iy in range(iy0, iy1):
        for ix in range(ix0, ix1):
            cell = base + iy * grid[3] + ix
            for kk in range(start[cell], start[cell + 1]):
                j = order[kk]
                ddx = sx - x[j]
                ddy = sy - y[j]
                r2 = ddx * ddx + ddy * ddy
                if r2 < r2max:
                    if j < nf:
                        fx, fy = frame_force(bx, by, omega, alpha, ox, oy, x[j], y[j], u[j],
                                             v[j])
                    else:
                        fx, fy = gfx[j], gfy[j]
                    wv = kernel_w(kind, math.sqrt(r2), h) * dv[j]
                    c += wv
                    s += wv * (p[j] + rho[j] * (fx * ddx + fy * ddy))
    out_c[t] = c
    out_p[t] = s / c if c >= WET_SHEPARD else 0.0


# the entries of a reduction row: extremes (0, 1, 4, 5, 10), counts (2, 7, 9, 12) and
# particles (3, 6, 8, 11: -1 for none), the ghost count (13, the member's row only)
(RHO_MIN, RHO_MAX, N_BAND, WORST, WORST_DEV, SPEED2, FASTEST, N_NON_FINITE, FIRST_NON_FINITE,
 N_OUTSIDE, OUTSIDE_MAX, FARTHEST, N_SET_A, N_GHOST) = range(14)
ROW = 14


@device
def _start_row(r):
    r[RHO_MIN] = math.inf
    r[RHO_MAX] = -math.inf
    r[WORST_DEV] = -1.0
    r[SPEED2] = -1.0
    r[OUTSIDE_MAX] = -1.0
    for q in (N_BAND, N_NON_FINITE, N_OUTSIDE, N_SET_A, N_GHOST):
        r[q] = 0.0
    for q in (WORST, FASTEST, FIRST_NON_FINITE, FARTHEST):
        r[q] = -1.0


@device
def _larger(r, value, index, at, best):
    """r[best] = value and r[at] = index where value is strictly larger (the first of
    equals stays, as numpy's argmax; NaN never wins, checked apart as non-finite)."""
    if value > r[best]:
        r[best] = value
        r[at] = index


@cuda.jit
def check_chunks(per, chunk, cpm, x, y, u, v, logj, mass, dv0, set_a, rho0, lo, hi, length,
                 height, outside_distance, part):
    """Row m cpm + j of ``part``: the checks of particles [j chunk, (j + 1) chunk) of member
    m, whose particles are [m per, (m + 1) per) (indices within the member)."""
    c = cuda.grid(1)
    if c >= part.shape[0]:
        return
    r = part[c]
    _start_row(r)
    first = (c // cpm) * per
    j = c % cpm
    for k in range(j * chunk, min((j + 1) * chunk, per)):
        i = first + k
        rho = mass[i] / (dv0[i] * math.exp(logj[i]))  # ParticleState.density
        if rho < r[RHO_MIN]:
            r[RHO_MIN] = rho
        if rho > r[RHO_MAX]:
            r[RHO_MAX] = rho
        ratio = rho / rho0
        if ratio < lo or ratio > hi:
            r[N_BAND] += 1.0
            _larger(r, abs(ratio - 1.0), k, WORST, WORST_DEV)
        _larger(r, u[i] * u[i] + v[i] * v[i], k, FASTEST, SPEED2)
        finite = True
        for a in (x[i], y[i], u[i], v[i], logj[i]):
            if not math.isfinite(a):
                finite = False
        if not finite:
            r[N_NON_FINITE] += 1.0
            if r[FIRST_NON_FINITE] < 0.0:
                r[FIRST_NON_FINITE] = k
        dist = math.hypot(max(max(-x[i], x[i] - length), 0.0),
                          max(max(-y[i], y[i] - height), 0.0))
        if dist > outside_distance:
            r[N_OUTSIDE] += 1.0
        _larger(r, dist, k, FARTHEST, OUTSIDE_MAX)
        if set_a[i]:
            r[N_SET_A] += 1.0


@cuda.jit
def combine_checks(part, cpm, per, image_offset, rows):
    """Member m's row ``rows[m]`` from its chunks' rows, in chunk order, and its ghost count
    (its particles' images: ``image_offset`` of the last neighbourhood); a thread each."""
    m = cuda.grid(1)
    if m >= rows.shape[0]:
        return
    out = rows[m]
    first = m * per
    _start_row(out)
    for c in range(m * cpm, (m + 1) * cpm):
        r = part[c]
        if r[RHO_MIN] < out[RHO_MIN]:
            out[RHO_MIN] = r[RHO_MIN]
        if r[RHO_MAX] > out[RHO_MAX]:
            out[RHO_MAX] = r[RHO_MAX]
        for q in (N_BAND, N_NON_FINITE, N_OUTSIDE, N_SET_A):
            out[q] += r[q]
        _larger(out, r[WORST_DEV], r[WORST], WORST, WORST_DEV)
        _larger(out, r[SPEED2], r[FASTEST], FASTEST, SPEED2)
        _larger(out, r[OUTSIDE_MAX], r[FARTHEST], FARTHEST, OUTSIDE_MAX)
        if out[FIRST_NON_FINITE] < 0.0:
            out[FIRST_NON_FINITE] = r[FIRST_NON_FINITE]
    out[N_GHOST] = image_offset[first + per] - image_offset[first]


class ParticleReduction:
    """The buffers of the checks of ``members`` members of ``per`` particles each, all in
    one pair of launches and one copy back."""

    def __init__(self, per: int, members: int = 1):
        from .stepping import chunking

        self.per = int(per)
        self.chunk, self.cpm = chunking(self.per)
        self.part = cuda.device_array((members * self.cpm, ROW))
        self.rows = cuda.device_array((members, ROW))

    def __call__(self, state, scheme, band, outside_distance: float) -> list[ParticleChecks]:
        """Each member's checks of the device state ``state`` (x, y, u, v, ln J) with the
        masses, volumes, set A and ghost offsets of ``scheme`` (a DeviceScheme)."""
        x, y, u, v, logj = state
        lo, hi = band
        check_chunks[launch(self.part.shape[0])](
            self.per, self.chunk, self.cpm, x, y, u, v, logj, scheme.mass, scheme.dv0,
            scheme.set_a, scheme.rho0, float(lo), float(hi), scheme.length, scheme.height,
            float(outside_distance), self.part)
        combine_checks[launch(self.rows.shape[0])](self.part, self.cpm, self.per,
                                                   scheme.image_offset, self.rows)
        return [self._checks(r) for r in self.rows.copy_to_host()]

    def _checks(self, r) -> ParticleChecks:
        def count(q):
            return int(r[q])

        return ParticleChecks(
            rho_min=float(r[RHO_MIN]), rho_max=float(r[RHO_MAX]), density_outside=count(N_BAND),
            density_worst=count(WORST), speed2_max=float(r[SPEED2]), fastest=count(FASTEST),
            non_finite=count(N_NON_FINITE), first_non_finite=count(FIRST_NON_FINITE),
            outside=count(N_OUTSIDE), outside_max=float(r[OUTSIDE_MAX]),
            farthest=count(FARTHEST), set_a_fraction=float(r[N_SET_A]) / self.per,
            n_ghost=count(N_GHOST))


def surface_heights(scheme, m: int, xs: np.ndarray, step: float) -> np.ndarray:
    """M15 at each x of ``xs`` in member m, over ``scheme``'s last neighbourhood."""
    xs = np.ascontiguousarray(xs, dtype=np.float64)
    out = cuda.device_array(xs.size)
    surface_columns[launch(xs.size)](m, xs.size, 1, cuda.to_device(xs), scheme.height,
                                     float(step), scheme.ax, scheme.ay, scheme.adv, scheme.h,
                                     scheme.support, scheme.kernel_kind, scheme.cells.start,
                                     scheme.cells.order, scheme.grid, out)
    return out.copy_to_host()


def wall_pressure(scheme, m: int, xs: np.ndarray, ys: np.ndarray, radius: float):
    """M17 at the points (xs, ys) of member m averaged over ``radius`` (m), over
    ``scheme``'s last neighbourhood: (gauge pressure in Pa, Shepard sums)."""
    xs = np.ascontiguousarray(xs, dtype=np.float64)
    ys = np.ascontiguousarray(ys, dtype=np.float64)
    n = xs.size
    out_p, out_c = cuda.device_array(n), cuda.device_array(n)
    # cells of side ``grid[2]``: enough of them around a point to hold its whole radius
    reach = max(1, int(math.ceil(radius / scheme.grid[2])))
    sensor_pressures[launch(n)](m, n, 1, cuda.to_device(xs), cuda.to_device(ys),
                                float(radius), scheme.support_factor, scheme.kernel_kind,
                                scheme.nf, scheme.ax, scheme.ay, scheme.au, scheme.av,
                                scheme.ap, scheme.arho, scheme.adv, scheme.afx, scheme.afy,
                                scheme.frames, scheme.cells.start, scheme.cells.order,
                                scheme.grid, reach, out_p, out_c)
    return out_p.copy_to_host(), out_c.copy_to_host()
