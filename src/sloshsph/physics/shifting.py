"""Particle shifting of the delta+-SPH scheme (Sun, Colagrossi, Marrone & Zhang 2017;
docs/method.md §8b, M16).

Why: the ghost images of a free-slip wall give a particle no push away from the wall as
it nears it (the kernel gradient vanishes at r -> 0, and a particle on the wall coincides
with its own image), and stretched thin layers at p < 0 draw particles together. At the
lowest fillings the bottom row then settles onto the floor and the particle distribution
behind the bore degrades (issue 14, README). The shift moves each particle a little down
the gradient of the particle concentration, which keeps the distribution regular,
including next to the walls (the images take part in the sum), without changing the
particles' fields (the shift is small: a fraction of the step's largest displacement).

M16: dr_i = -C (U_max dt / h) (2h)^2 sum_j [1 + R (W_ij/W(dx))^n] grad_i W_ij dV_j with
R = 0.2, n = 4 (the anti-clustering term), restricted to the tangent of the free surface
in the free-surface region and switched off for isolated particles (surface indicator
lambda_i, the smallest eigenvalue of sum_j grad_i W_ij (x) (x_j - x_i) dV_j: about 1
inside, about 0.5 on the surface, near 0 for a splash).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .kernels import kernel_from_pair

# Sun et al. (2017): anti-clustering weight 1 + R (W_ij / W(dx))^N
CLUSTER_R = 0.2
CLUSTER_N = 4
# surface indicator thresholds of Sun et al. (2017): lambda below SURFACE marks a
# free-surface particle (its neighbours within the support shift tangentially only),
# below ISOLATED a splash particle that does not shift
LAMBDA_SURFACE = 0.75
LAMBDA_ISOLATED = 0.4


@nb.njit(cache=True, inline="always")
def sym2_min_eigenvalue(a, b, d):
    """Smallest eigenvalue of the symmetric 2x2 matrix [[a, b], [b, d]]."""
    m = 0.5 * (a + d)
    r = math.sqrt(0.25 * (a - d) * (a - d) + b * b)
    return m - r


@nb.njit(parallel=True, cache=True, fastmath=True)
def shifting_pass(nf, x, y, dv, lam, nrm, nstart, nidx, pair_s, kind, h, w_dx, out):
    """M16 without its scalar factor: for each fluid particle i the vector
    -sum_j [1 + R (W_ij/W(dx))^N] grad_i W_ij dV_j (ghosts included), projected on the
    surface tangent where i or a neighbour is a surface particle (lambda <= LAMBDA_SURFACE),
    zero where lambda_i < LAMBDA_ISOLATED or the normal is undefined there.

    ``lam`` covers fluid and ghosts (a ghost carries its parent's value); ``nrm`` is the
    outward unit normal of the fluid particles (zero where undefined). The caller
    multiplies by C (U_max dt / h) (2h)^2.
    """
    for i in nb.prange(nf):
        out[i, 0] = 0.0
        out[i, 1] = 0.0
        if lam[i] < LAMBDA_ISOLATED:
            continue
        near_surface = lam[i] <= LAMBDA_SURFACE
        sx = 0.0
        sy = 0.0
        xi = x[i]
        yi = y[i]
        for kk in range(nstart[i], nstart[i + 1]):
            j = nidx[kk]
            s = pair_s[kk]
            if j == i or s == 0.0:
                continue
            w, f = kernel_from_pair(kind, s, h)
            if lam[j] <= LAMBDA_SURFACE:
                near_surface = True
            q = w / w_dx
            q2 = q * q
            weight = (1.0 + CLUSTER_R * q2 * q2) * f * dv[j]  # grad_i W_ij = f (x_j - x_i)
            sx -= weight * (x[j] - xi)
            sy -= weight * (y[j] - yi)
        if near_surface:
            nx = nrm[i, 0]
            ny = nrm[i, 1]
            dot = sx * nx + sy * ny
            if nx == 0.0 and ny == 0.0:
                sx = 0.0
                sy = 0.0
            else:
                sx -= dot * nx
                sy -= dot * ny
        out[i, 0] = sx
        out[i, 1] = sy


def shift_scale(coefficient: float, h: float, umax: float, dt: float) -> float:
    """M16's factor C (U_max dt / h) (2h)^2 = 4 C h U_max dt: the shift is a fraction of
    the largest displacement of the step, whatever the Courant number."""
    return 4.0 * coefficient * h * umax * dt


def clamp_shift(shift: np.ndarray, limit: float) -> None:
    """Limit each particle's shift to ``limit`` (m) in place: a safety net that keeps the
    shift a correction, never the motion (it is not expected to bind)."""
    mag = np.sqrt(shift[:, 0] ** 2 + shift[:, 1] ** 2)
    big = mag > limit
    if big.any():
        shift[big] *= (limit / mag[big])[:, None]
