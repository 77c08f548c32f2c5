"""First-order MLS algebra (docs/method.md §3, M5).

The moment matrix is built in scaled coordinates, P_j = [1, (x_j - x_i)/h, (y_j - y_i)/h],
so its entries are O(1) and its condition number kappa = lambda_max/lambda_min is
independent of the resolution: this is the kappa-test that chooses set A (kappa <= kappa_max)
or set B. Matrices are symmetric 3x3 stored as six numbers (a00, a01, a02, a11, a12, a22).
"""

from __future__ import annotations

import math

import numba as nb


@nb.njit(cache=True)
def sym3_eigenvalues(a00, a01, a02, a11, a12, a22):
    """Eigenvalues (ascending) of a symmetric 3x3 matrix, closed form (trigonometric)."""
    p1 = a01 * a01 + a02 * a02 + a12 * a12
    q = (a00 + a11 + a22) / 3.0
    if p1 <= 1e-30 * (a00 * a00 + a11 * a11 + a22 * a22 + 1e-300):
        e0, e1, e2 = a00, a11, a22
        # sort three numbers
        if e0 > e1:
            e0, e1 = e1, e0
        if e1 > e2:
            e1, e2 = e2, e1
        if e0 > e1:
            e0, e1 = e1, e0
        return e0, e1, e2
    p2 = (a00 - q) ** 2 + (a11 - q) ** 2 + (a22 - q) ** 2 + 2.0 * p1
    p = math.sqrt(p2 / 6.0)
    b00 = (a00 - q) / p
    b11 = (a11 - q) / p
    b22 = (a22 - q) / p
    b01 = a01 / p
    b02 = a02 / p
    b12 = a12 / p
    detb = (b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02)
            + b02 * (b01 * b12 - b11 * b02))
    r = 0.5 * detb
    if r <= -1.0:
        phi = math.pi / 3.0
    elif r >= 1.0:
        phi = 0.0
    else:
        phi = math.acos(r) / 3.0
    e2 = q + 2.0 * p * math.cos(phi)
    e0 = q + 2.0 * p * math.cos(phi + 2.0 * math.pi / 3.0)
    e1 = 3.0 * q - e0 - e2
    return e0, e1, e2


@nb.njit(cache=True)
def condition_number(a00, a01, a02, a11, a12, a22):
    """kappa = lambda_max/lambda_min of the (positive semi-definite) moment matrix; inf if singular."""
    e0, _, e2 = sym3_eigenvalues(a00, a01, a02, a11, a12, a22)
    if e0 <= 1e-12 * abs(e2):
        return math.inf
    return e2 / e0


@nb.njit(cache=True)
def sym3_inverse(a00, a01, a02, a11, a12, a22):
    """Inverse of a symmetric 3x3 matrix by cofactors, as six numbers (b00, b01, b02, b11, b12, b22)."""
    c00 = a11 * a22 - a12 * a12
    c01 = a02 * a12 - a01 * a22
    c02 = a01 * a12 - a02 * a11
    c11 = a00 * a22 - a02 * a02
    c12 = a01 * a02 - a00 * a12
    c22 = a00 * a11 - a01 * a01
    det = a00 * c00 + a01 * c01 + a02 * c02
    inv = 1.0 / det
    return c00 * inv, c01 * inv, c02 * inv, c11 * inv, c12 * inv, c22 * inv


@nb.njit(cache=True, fastmath=True, inline="always")
def mls_weight(c0, c1, c2, sx, sy, w):
    """One row of the MLS corrected kernel at a neighbour (docs/method.md, M5/M7/M8).

    W^MLS_j = (c0 + c1 sx + c2 sy) w with (sx, sy) = (x_j - x_i)/h the scaled offset,
    w = W_ij dV_j (times 1/h for a gradient row) and (c0, c1, c2) a row of A_i^-1:
    row 1 is the corrected kernel of M8 (which moments_pass sums as b00 m0 + b01 m1 +
    b02 m2 from its moments), rows 2-3 the diffuse gradient weights G_j of M7 (form b).
    Reproduces linear fields exactly wherever A_i is invertible.
    """
    return (c0 + c1 * sx + c2 * sy) * w
