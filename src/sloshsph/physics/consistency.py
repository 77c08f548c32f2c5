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
