"""The Serre-Green-Naghdi dispersive correction (docs/method.md §D, D5-D6), compiled.

With D = u_t + u u_x the fluid's horizontal acceleration, the flat-bottom SGN momentum
equation (Serre 1953; Green & Naghdi 1976; in the splitting of Bonneton, Chazel, Lannes,
Marche & Tissier 2011, J. Comput. Phys. 230, 1479, with their alpha = 1) is

    (I + T) D = -g h_x + f_x - Q,   T w = -(1/(3h)) (h^3 w_x)_x,   Q = (2/(3h)) (h^3 u_x^2)_x.

The shallow-water step gives D_swe = -g h_x + f_x, so the dispersive correction to the
momentum is h phi with (D5)

    phi = D - D_swe = D + g h_x - f_x.

D comes from one tridiagonal solve per evaluation (D6), second-order differences, the
equation multiplied by h so that it stays regular as h -> 0; D is the acceleration of
fluid that cannot cross a wall, so odd about it (D_{-1} = -D_0, D = 0 on the wall). h_x
is centred inside and one-sided in the two wall cells, exact for a linear depth: a tank
held tilted (-g h_x + f_x = 0 everywhere) gets D = 0 and phi = 0 to round-off. Where the
dispersion is switched off (breaking, D7, or nearly dry cells) the row is D = D_swe, i.e.
phi = 0: the shallow-water equations there.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .fluxes import velocity


@nb.njit(cache=True, error_model="numpy")
def solve_tridiagonal(a, b, c, r, w):
    """Thomas algorithm: a_i w_{i-1} + b_i w_i + c_i w_{i+1} = r_i into ``w`` (``b`` and
    ``r`` are overwritten; the matrix is diagonally dominant, no pivoting needed)."""
    n = b.size
    for i in range(1, n):
        m = a[i] / b[i - 1]
        b[i] -= m * c[i - 1]
        r[i] -= m * r[i - 1]
    w[n - 1] = r[n - 1] / b[n - 1]
    for i in range(n - 2, -1, -1):
        w[i] = (r[i] - c[i] * w[i + 1]) / b[i]


@nb.njit(cache=True, error_model="numpy")
def add_dispersion(h, q, g, dx, bx, omega, alpha, px, py, off, h_dry, dq):
    """D5-D6: adds h phi to ``dq`` in every cell where ``off`` is False; ``g`` is the
    effective gravity per cell and (bx, omega, alpha, px, py) the frame of D1's f_x."""
    n = h.size
    u = np.empty(n)
    for i in range(n):
        u[i] = velocity(h[i], q[i], h_dry)
    # faces k = 0..n: h^3 and u_x there (mirror ghosts: h even, u odd)
    h3 = np.empty(n + 1)
    ux2 = np.empty(n + 1)
    h3[0] = h[0] ** 3
    ux2[0] = (2.0 * u[0] / dx) ** 2
    h3[n] = h[n - 1] ** 3
    ux2[n] = (2.0 * u[n - 1] / dx) ** 2
    for k in range(1, n):
        h3[k] = (0.5 * (h[k - 1] + h[k])) ** 3
        ux2[k] = ((u[k] - u[k - 1]) / dx) ** 2
    a = np.zeros(n)
    b = np.empty(n)
    c = np.zeros(n)
    r = np.empty(n)
    d_swe = np.empty(n)
    e = 1.0 / (3.0 * dx * dx)
    w2 = omega * omega
    for i in range(n):
        if i == 0:
            hx = (h[1] - h[0]) / dx
        elif i == n - 1:
            hx = (h[n - 1] - h[n - 2]) / dx
        else:
            hx = (h[i + 1] - h[i - 1]) / (2.0 * dx)
        fx = bx + alpha * (0.5 * h[i] - py) + w2 * ((i + 0.5) * dx - px)
        d_swe[i] = -g[i] * hx + fx
        if off[i]:
            b[i] = 1.0
            r[i] = d_swe[i]
            continue
        lo = h3[i] * e
        hi = h3[i + 1] * e
        b[i] = h[i] + lo + hi
        if i > 0:
            a[i] = -lo
        else:
            b[i] += lo  # D_{-1} = -D_0
        if i < n - 1:
            c[i] = -hi
        else:
            b[i] += hi  # D_n = -D_{n-1}
        r[i] = h[i] * d_swe[i] - (2.0 / (3.0 * dx)) * (h3[i + 1] * ux2[i + 1] - h3[i] * ux2[i])
    d = np.empty(n)
    solve_tridiagonal(a, b, c, r, d)
    for i in range(n):
        if not off[i]:
            dq[i] += h[i] * (d[i] - d_swe[i])
