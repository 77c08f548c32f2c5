"""Wall-pressure sensors: the gauge pressure at points on the walls (docs/method.md §15, M17).

A sensor at x_s averages the particles around it with the kernel of the scheme, scaled to
the sensor's radius R (the kernel's support; h_s = R / support factor), each particle's
pressure carried hydrostatically to x_s with the body force it feels, as M11 carries it
to a ghost:

    c(x_s) = sum_j W_s(x_s - x_j) dV_j,
    p(x_s) = (1/c) sum_j [p_j + rho_j f_j.(x_s - x_j)] W_s(x_s - x_j) dV_j   if c >= 1/2,
    p(x_s) = 0                                                              otherwise,

the sums over fluid and ghost particles. The body force is taken per particle (arrays
``fx``, ``fy``) so that a position-dependent one (roll, M13) needs no change here; a
uniform force is passed as constant arrays.
"""

from __future__ import annotations

import math

import numba as nb

from .kernels import kernel_w
from .neighbours import cell_of

#: M17: a sensor whose Shepard sum is below this is dry and reads 0. It is the free
#: surface of the wave probes (M15): a sensor is wet where a probe through it is.
WET_SHEPARD = 0.5


@nb.njit(parallel=True, cache=True)
def sensor_pressures(px, py, radius, support_factor, kind, x, y, p, rho, dv, fx, fy,
                     cell_start, order, xmin, ymin, size, ncx, ncy, reach, out_p, out_c):
    """M17 at the points (px[k], py[k]) into ``out_p[k]`` (Pa, gauge) and ``out_c[k]``
    (the Shepard sum c).

    ``x, y, p, rho, dv, fx, fy``: fluid and ghost particles (their body force per unit mass
    in ``fx, fy``); ``cell_start, order`` the cell list of side ``size`` they were sorted
    into, at most ``reach - radius`` ago in displacement (the neighbour skin), so that the
    cells within ``reach`` of a point hold every particle within ``radius`` of it.
    """
    h = radius / support_factor
    r2max = radius * radius
    m = int(math.ceil(reach / size))
    for k in nb.prange(px.size):
        sx = px[k]
        sy = py[k]
        c = 0.0
        s = 0.0
        cx, cy = cell_of(sx, sy, xmin, ymin, size, ncx, ncy)
        for iy in range(max(cy - m, 0), min(cy + m + 1, ncy)):
            for ix in range(max(cx - m, 0), min(cx + m + 1, ncx)):
                cell = iy * ncx + ix
                for kk in range(cell_start[cell], cell_start[cell + 1]):
                    j = order[kk]
                    ddx = sx - x[j]
                    ddy = sy - y[j]
                    r2 = ddx * ddx + ddy * ddy
                    if r2 < r2max:
                        wv = kernel_w(kind, math.sqrt(r2), h) * dv[j]
                        c += wv
                        s += wv * (p[j] + rho[j] * (fx[j] * ddx + fy[j] * ddy))
        out_c[k] = c
        out_p[k] = s / c if c >= WET_SHEPARD else 0.0
