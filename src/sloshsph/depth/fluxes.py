"""The shallow-water residual: reconstruction, HLL fluxes, reflective walls and the body
force (docs/method.md §D, D1-D4). Pure compiled functions over plain arrays.

Cells i = 0..N-1 of width dx cover the tank [0, L]; h is the depth (m), q = h u the
discharge (m^2/s), both cell averages in tank axes. The walls are faces 0 and N, closed by
mirror ghosts (D3): h_{-1} = h_0, u_{-1} = -u_0 and likewise at the right wall, so the
mass flux through a wall is zero to the last bit and the momentum flux is the HLL
solution of a wall impact.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np


@nb.njit(cache=True, error_model="numpy")
def velocity(h, q, h_dry):
    """u = q/h in a wet cell, 0 in a dry one (h <= h_dry) (D4)."""
    return q / h if h > h_dry else 0.0


@nb.njit(cache=True, error_model="numpy")
def limited_slope(d_minus, d_plus):
    """The MC (monotonised central) limiter of the cell's slope from its one-sided
    differences (D2): zero at an extremum, otherwise min(2|d-|, 2|d+|, |d- + d+|/2) with
    their sign. Face values stay between the neighbours' (a positive depth stays
    positive)."""
    if d_minus * d_plus <= 0.0:
        return 0.0
    s = min(2.0 * abs(d_minus), 2.0 * abs(d_plus), 0.5 * abs(d_minus + d_plus))
    return s if d_minus > 0.0 else -s


@nb.njit(cache=True, error_model="numpy")
def hll_flux(hl, ul, hr, ur, g, h_dry):
    """HLL flux (mass, momentum) of D3 between the face states (hl, ul) and (hr, ur),
    with the wave-speed estimates of Toro (2001, §10.5): two-rarefaction for wet states,
    the dry-front speeds u -/+ 2c next to a dry side. Returns (f_mass, f_momentum,
    the larger wave speed |s|)."""
    wet_l = hl > h_dry
    wet_r = hr > h_dry
    if not wet_l and not wet_r:
        return 0.0, 0.0, 0.0
    cl = math.sqrt(g * hl) if wet_l else 0.0
    cr = math.sqrt(g * hr) if wet_r else 0.0
    if not wet_l:
        ul = 0.0
        sl = ur - 2.0 * cr
        sr = ur + cr
    elif not wet_r:
        ur = 0.0
        sl = ul - cl
        sr = ul + 2.0 * cl
    else:
        u_star = 0.5 * (ul + ur) + cl - cr
        c_star = max(0.5 * (cl + cr) + 0.25 * (ul - ur), 0.0)
        sl = min(ul - cl, u_star - c_star)
        sr = max(ur + cr, u_star + c_star)
    ql = hl * ul
    qr = hr * ur
    fl_m = ql
    fl_q = ql * ul + 0.5 * g * hl * hl
    fr_m = qr
    fr_q = qr * ur + 0.5 * g * hr * hr
    speed = max(abs(sl), abs(sr))
    if sl >= 0.0:
        return fl_m, fl_q, speed
    if sr <= 0.0:
        return fr_m, fr_q, speed
    inv = 1.0 / (sr - sl)
    return ((sr * fl_m - sl * fr_m + sl * sr * (hr - hl)) * inv,
            (sr * fl_q - sl * fr_q + sl * sr * (qr - ql)) * inv, speed)


@nb.njit(cache=True, error_model="numpy")
def swe_residual(h, q, dx, bx, by, omega, alpha, px, py, h_dry, dh, dq):
    """D1 in finite-volume form: dh/dt and dq/dt of every cell into ``dh``, ``dq``;
    returns the largest HLL wave speed (m/s) over the faces, the speed of the time step D8.

    Second order in space: h and u reconstructed linearly in each cell with the MC slope
    (D2), the HLL flux at every face (D3), mirror ghosts at the walls (D3). The tank frame
    (physics/frame.py, M12a-M12b) enters as the along-tank force at mid-depth
    f_x = b_x + alpha (h/2 - p_y) + Omega^2 (x - p_x) (a source h f_x) and the effective
    gravity g = -(b_y - alpha (x - p_x)) in the hydrostatic pressure g h^2/2, taken at
    each face (D1). Without rotation f_x = b_x and g = -b_y exactly.
    """
    n = h.size
    u = np.empty(n)
    sh = np.empty(n)
    su = np.empty(n)
    for i in range(n):
        u[i] = velocity(h[i], q[i], h_dry)
    for i in range(n):
        hp, up = (h[i - 1], u[i - 1]) if i > 0 else (h[0], -u[0])  # mirror ghosts
        hn, un = (h[i + 1], u[i + 1]) if i < n - 1 else (h[n - 1], -u[n - 1])
        sh[i] = limited_slope(h[i] - hp, hn - h[i])
        su[i] = limited_slope(u[i] - up, un - u[i])
    # face 0, the left wall: cell 0's left face state against its mirror image
    hr = max(h[0] - 0.5 * sh[0], 0.0)
    ur = u[0] - 0.5 * su[0]
    _, flux_q, smax = hll_flux(hr, -ur, hr, ur, -(by + alpha * px), h_dry)
    flux_m = 0.0  # exactly (the mirror's HLL mass flux is zero)
    w2 = omega * omega
    inv_dx = 1.0 / dx
    for k in range(1, n + 1):  # face k between cells k-1 and k
        i = k - 1
        hl = max(h[i] + 0.5 * sh[i], 0.0)
        ul = u[i] + 0.5 * su[i]
        if k < n:
            hr = max(h[k] - 0.5 * sh[k], 0.0)
            ur = u[k] - 0.5 * su[k]
        else:  # face N, the right wall: the mirror image
            hr, ur = hl, -ul
        f_m, f_q, s = hll_flux(hl, ul, hr, ur, -(by - alpha * (k * dx - px)), h_dry)
        if k == n:
            f_m = 0.0
        smax = max(smax, s)
        fx = bx + alpha * (0.5 * h[i] - py) + w2 * ((i + 0.5) * dx - px)
        dh[i] = (flux_m - f_m) * inv_dx
        dq[i] = (flux_q - f_q) * inv_dx + h[i] * fx
        flux_m, flux_q = f_m, f_q
    return smax


@nb.njit(cache=True, error_model="numpy")
def cell_gravity(n, dx, by, alpha, px, g):
    """The effective gravity at the cell centres, g_i = -(b_y - alpha (x_i - p_x)) (D1),
    into ``g``."""
    for i in range(n):
        g[i] = -(by - alpha * ((i + 0.5) * dx - px))


def cell_centres(length: float, cells: int) -> np.ndarray:
    """x of the cell centres, (i + 1/2) L/N."""
    return (np.arange(cells) + 0.5) * (length / cells)
