"""The breaking switch of the "sgn" scheme (docs/method.md §D, D7), compiled.

After Tissier, Bonneton, Marche, Chazel & Lannes (2012, Coastal Eng. 67, 54) and Kazolea,
Delis & Synolakis (2014, J. Comput. Phys. 271, 281): a front is breaking where the
surface rises faster than a fraction of the long-wave speed,

    |eta_t| > gamma_on sqrt(g h),   gamma_on = 0.6,

with eta_t = -q_x from the mass equation (centred difference, no time history). Hysteresis:
a cell already breaking, or next to a breaking cell within one still depth, stays (or
becomes) breaking while |eta_t| > gamma_off sqrt(g h), gamma_off = 0.3, so the flag moves
with a bore and ends when the bore has weakened to an undular one. Where a cell breaks,
the dispersion is switched off over one still depth on each side (the roller), and the
shallow-water equations there dissipate the bore's energy in the shock (Tissier et al.).
Nearly dry cells (h below DRY_FRACTION of the still depth) have no dispersion either.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

GAMMA_ON = 0.6
GAMMA_OFF = 0.3
DRY_FRACTION = 1e-3


@nb.njit(cache=True, error_model="numpy")
def update_breaking(h, q, g, dx, reach, gamma_on, gamma_off, breaking, off, h_min):
    """D7: the new ``breaking`` flags from the old ones and the state (h, q), and ``off``,
    the cells without dispersion (breaking ones widened by ``reach`` cells, and the nearly
    dry ones, h < h_min). Returns how many cells break."""
    n = h.size
    near = np.zeros(n, dtype=np.bool_)  # the old flags widened by reach
    for i in range(n):
        if breaking[i]:
            for j in range(max(0, i - reach), min(n, i + reach + 1)):
                near[j] = True
    count = 0
    for i in range(n):
        qm = q[i - 1] if i > 0 else -q[0]  # q odd about a wall
        qp = q[i + 1] if i < n - 1 else -q[n - 1]
        rate = abs(qp - qm) / (2.0 * dx)
        c = math.sqrt(g[i] * max(h[i], 0.0))
        new = rate > gamma_on * c or (near[i] and rate > gamma_off * c)
        breaking[i] = new
        count += new
    for i in range(n):
        off[i] = h[i] < h_min
    for i in range(n):
        if breaking[i]:
            for j in range(max(0, i - reach), min(n, i + reach + 1)):
                off[j] = True
    return count
