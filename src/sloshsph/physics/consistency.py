"""Volume consistency (docs/method.md M10b): how far the particle positions have drifted
from the particle volumes.

Why: the continuity equation, the delta term and the shift each leave the positions and
the volumes free to part; over long forced runs at the lowest fillings the set bulks or
compacts by O(dx) and the bore's water depth with it (README, "Long forced runs"). The
Shepard sum against its regular-lattice value measures the mismatch where the support
is full.
"""

from __future__ import annotations

import math

import numba as nb

from .kernels import kernel_from_pair
from .shifting import LAMBDA_SURFACE


@nb.njit(parallel=True, cache=True)
def interior_log_concentration(nf, lam, shep, c_lattice, nstart, nidx, pair_s, out):
    """M10b's mismatch: ln(C_i / C_lattice), C_i = sum_j W_ij dV_j the particle
    concentration (the Shepard sum), for the interior particles, whose support no surface
    particle shares (lambda_j > LAMBDA_SURFACE for i and every neighbour within the
    support; C_i = C_lattice, the regular lattice's sum, when positions and volumes agree);
    0 for the others, whose C_i the truncated support lowers. ``lam`` covers fluid and
    ghosts."""
    for i in nb.prange(nf):
        ok = lam[i] > LAMBDA_SURFACE and shep[i] > 0.0
        if ok:
            for kk in range(nstart[i], nstart[i + 1]):
                if pair_s[kk] != 0.0 and lam[nidx[kk]] <= LAMBDA_SURFACE:
                    ok = False
                    break
        out[i] = math.log(shep[i] / c_lattice) if ok else 0.0


@nb.njit(parallel=True, cache=True)
def smoothed_mismatch(nf, mismatch, dv, nstart, nidx, pair_s, kind, h, out):
    """The interior mismatch averaged over each interior particle's interior neighbours
    with the kernel (a Shepard average): the drift M10b corrects spans many particles,
    the particle-scale scatter of c_i (disorder) is not a drift and would only feed
    pressure noise."""
    for i in nb.prange(nf):
        if mismatch[i] == 0.0:
            out[i] = 0.0
            continue
        num = 0.0
        den = 0.0
        for kk in range(nstart[i], nstart[i + 1]):
            j = nidx[kk]
            s = pair_s[kk]
            if s == 0.0 and j != i:
                continue
            if j >= nf or mismatch[j] == 0.0:
                continue
            w, _ = kernel_from_pair(kind, s, h) if j != i else kernel_from_pair(kind, 1.0, h)
            num += w * dv[j] * mismatch[j]
            den += w * dv[j]
        out[i] = num / den if den > 0.0 else mismatch[i]
