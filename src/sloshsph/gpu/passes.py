"""The corrected SPH passes on the device, one thread per fluid particle (docs/method.md
M1, M4-M10, M12b, M16, M10b); schemes/csph_passes.py and physics/shifting.py,
physics/consistency.py are the CPU's.

Each thread visits the 3 x 3 cells around its particle (gpu/cells.py) and sums over the
fluid and ghost particles within the support, in the same order from run to run. The
kernel is evaluated per pair in each pass (``kernel_pair`` then ``kernel_from_pair``, the
CPU's values exactly) rather than stored per pair: no pair list is kept.
"""

from __future__ import annotations

import math

from numba import cuda

from ..physics.kernels import GAUSSIAN
from ..physics.shifting import CLUSTER_R, LAMBDA_ISOLATED, LAMBDA_SURFACE
from .cells import member_cells
from .kernels import (condition_number, delta_psi, device, frame_force, kernel_from_pair, kernel_pair,
                      mls_weight, pressure_from_density, sym2_min_eigenvalue, sym3_inverse,
                      viscosity_pi)


@device
def cell_range(i, xi, yi, grid):
    """The cells (ix0, ix1, iy0, iy1) to visit around fluid particle i at (xi, yi), and
    the first cell of its member's block (cell iy, ix is base + iy ncx + ix); ``grid`` =
    (xmin, ymin, size, ncx, ncy, fluid particles per member)."""
    return member_cells(i // grid[5], xi, yi, grid, 1)


@device
def pair_number(kind, r2, h):
    """The CPU pass 1's number s of a pair (0 outside the support and for r = 0)."""
    _, _, s = kernel_pair(kind, r2, h)
    return s if r2 > 0.0 else 0.0


@cuda.jit
def fluid_fields(nf, x, y, u, v, logj, mass, dv0, rho0, c0, ax, ay, au, av, ap, arho, adv):
    """The fluid's entries of the combined arrays: dV = dV0 exp(ln J), rho = m/dV, p by
    M1."""
    i = cuda.grid(1)
    if i < nf:
        dvi = dv0[i] * math.exp(logj[i])
        rho = mass[i] / dvi
        ax[i] = x[i]
        ay[i] = y[i]
        au[i] = u[i]
        av[i] = v[i]
        adv[i] = dvi
        arho[i] = rho
        ap[i] = pressure_from_density(rho, rho0, c0)


@cuda.jit
def moments(nf, ax, ay, adv, arho, start, order, grid, h, kappa_max, kappa_filter, delta,
            surface, ashep, binv, set_a, agrad, alam, nrm):
    """Pass 1 (``csph_passes.moments_pass`` without M8's density): M4's Shepard sum
    c_i = sum_j W_ij dV_j, M5's scaled moment matrix, its inverse where kappa_i <=
    max(kappa_max, kappa_filter), set A where kappa_i <= kappa_max; with ``delta`` M10's
    renormalised density gradient L_i sum_j (rho_j - rho_i) grad W_ij dV_j (zero where L_i
    is near singular); with ``surface`` M16's indicator lambda_i and outward normal."""
    i = cuda.grid(1)
    if i >= nf:
        return
    kind = GAUSSIAN
    inv_h = 1.0 / h
    xi, yi, rhoi = ax[i], ay[i], arho[i]
    l00 = l01 = l11 = 0.0
    grx = gry = gcx = gcy = 0.0
    a00 = a01 = a02 = a11 = a12 = a22 = 0.0
    ix0, ix1, iy0, iy1, base = cell_range(i, xi, yi, grid)
    for iy in range(iy0, iy1):
        for ix in range(ix0, ix1):
            c = base + iy * grid[3] + ix
            for kk in range(start[c], start[c + 1]):
                j = order[kk]
                dxj = ax[j] - xi
                dyj = ay[j] - yi
                r2 = dxj * dxj + dyj * dyj
                wij, fij, _ = kernel_pair(kind, r2, h)
                if wij == 0.0:
                    continue
                if (delta or surface) and r2 > 0.0:
                    f = fij * adv[j]
                    gxv = f * dxj
                    gyv = f * dyj
                    l00 += gxv * dxj
                    l01 += gxv * dyj
                    l11 += gyv * dyj
                    gcx += gxv
                    gcy += gyv
                    drho = arho[j] - rhoi
                    grx += drho * gxv
                    gry += drho * gyv
                wv = wij * adv[j]
                sx = dxj * inv_h
                sy = dyj * inv_h
                a00 += wv
                a01 += wv * sx
                a02 += wv * sy
                a11 += wv * sx * sx
                a12 += wv * sx * sy
                a22 += wv * sy * sy
    ashep[i] = a00
    kap = condition_number(a00, a01, a02, a11, a12, a22)
    if kap <= kappa_max or kap <= kappa_filter:
        b00, b01, b02, b11, b12, b22 = sym3_inverse(a00, a01, a02, a11, a12, a22)
        binv[i, 0] = b00
        binv[i, 1] = b01
        binv[i, 2] = b02
        binv[i, 3] = b11
        binv[i, 4] = b12
        binv[i, 5] = b22
        set_a[i] = kap <= kappa_max
    else:
        set_a[i] = False
    if delta:
        det = l00 * l11 - l01 * l01
        fro2 = l00 * l00 + 2.0 * l01 * l01 + l11 * l11
        if det != 0.0 and fro2 <= kappa_filter * abs(det):
            agrad[i, 0] = (l11 * grx - l01 * gry) / det
            agrad[i, 1] = (-l01 * grx + l00 * gry) / det
        else:
            agrad[i, 0] = 0.0
            agrad[i, 1] = 0.0
    if surface:
        alam[i] = sym2_min_eigenvalue(l00, l01, l11)
        det = l00 * l11 - l01 * l01
        if det != 0.0:
            nx = -(l11 * gcx - l01 * gcy) / det
            ny = -(-l01 * gcx + l00 * gcy) / det
        else:
            nx = -gcx
            ny = -gcy
        norm = math.sqrt(nx * nx + ny * ny)
        nrm[i, 0] = nx / norm if norm > 0.0 else 0.0
        nrm[i, 1] = ny / norm if norm > 0.0 else 0.0


@cuda.jit
def rates(nf, ax, ay, au, av, ap, adv, arho, ashep, agrad, binv, set_a, start, order, grid,
          h, visc_coef, rho0, delta_coef, frames, dl, du, dvel):
    """Pass 2 (``csph_passes.rates_pass`` with the symmetric pressure sum): M7's MLS
    divergence in set A, M6's in set B, M6's symmetric pressure gradient for all, M9's
    viscosity, M10's diffusion -delta h c0 sum psi_ij.grad W_ij dV_j / rho_i in d ln J/dt,
    and M12b's body force at the particle (row ``frames[member]`` = (bx, by, omega,
    alpha, px, py), the frame of the particle's member)."""
    i = cuda.grid(1)
    if i >= nf:
        return
    kind = GAUSSIAN
    inv_h = 1.0 / h
    eps2 = 0.01 * h * h
    xi, yi, ui, vi, pi_ = ax[i], ay[i], au[i], av[i], ap[i]
    ci = ashep[i]
    rhoi = arho[i]
    use_a = set_a[i]
    b10, b11, b12 = binv[i, 1], binv[i, 3], binv[i, 4]
    b20, b21, b22 = binv[i, 2], binv[i, 4], binv[i, 5]
    pc_i = pi_ / ci
    gri_x, gri_y = agrad[i, 0], agrad[i, 1]
    diff = div = apx = apy = avx = avy = 0.0
    ix0, ix1, iy0, iy1, base = cell_range(i, xi, yi, grid)
    for iy in range(iy0, iy1):
        for ix in range(ix0, ix1):
            c = base + iy * grid[3] + ix
            for kk in range(start[c], start[c + 1]):
                j = order[kk]
                if j == i:
                    continue
                dxj = ax[j] - xi
                dyj = ay[j] - yi
                r2 = dxj * dxj + dyj * dyj
                sij = pair_number(kind, r2, h)
                if sij == 0.0:
                    continue
                wij, f = kernel_from_pair(kind, sij, h)
                vj = adv[j]
                gx = f * dxj
                gy = f * dyj
                duj = au[j] - ui
                dvj = av[j] - vi
                pij = viscosity_pi(duj, dvj, dxj, dyj, r2, eps2)
                avx += pij * gx * vj
                avy += pij * gy * vj
                if delta_coef > 0.0:
                    psi = delta_psi(arho[j] - rhoi, gri_x + agrad[j, 0], gri_y + agrad[j, 1],
                                    dxj, dyj)
                    diff += psi * f * vj
                if use_a:
                    wv = wij * vj * inv_h
                    sx = dxj * inv_h
                    sy = dyj * inv_h
                    gax = mls_weight(b10, b11, b12, sx, sy, wv)
                    gay = mls_weight(b20, b21, b22, sx, sy, wv)
                    div += duj * gax + dvj * gay
                else:
                    div += (duj * gx + dvj * gy) * vj / ci
                s = (ap[j] / ashep[j] + pc_i) * vj
                apx += s * gx
                apy += s * gy
    dl[i] = div - delta_coef * diff / rhoi
    visc = visc_coef * rho0 / rhoi
    m = i // grid[5]
    fx, fy = frame_force(frames[m, 0], frames[m, 1], frames[m, 2], frames[m, 3], frames[m, 4],
                         frames[m, 5], xi, yi, ui, vi)
    du[i] = -apx / rhoi + visc * avx + fx
    dvel[i] = -apy / rhoi + visc * avy + fy


@cuda.jit
def shift_direction(nf, ax, ay, adv, alam, nrm, start, order, grid, h, w_dx, out):
    """M16 without its factor (``physics.shifting.shifting_pass``): -sum_j [1 + R
    (W_ij/W(dx))^4] grad_i W_ij dV_j, tangential near the free surface, zero for an
    isolated particle."""
    i = cuda.grid(1)
    if i >= nf:
        return
    kind = GAUSSIAN
    out[i, 0] = 0.0
    out[i, 1] = 0.0
    if alam[i] < LAMBDA_ISOLATED:
        return
    near_surface = alam[i] <= LAMBDA_SURFACE
    sx = sy = 0.0
    xi, yi = ax[i], ay[i]
    ix0, ix1, iy0, iy1, base = cell_range(i, xi, yi, grid)
    for iy in range(iy0, iy1):
        for ix in range(ix0, ix1):
            c = base + iy * grid[3] + ix
            for kk in range(start[c], start[c + 1]):
                j = order[kk]
                if j == i:
                    continue
                dxj = ax[j] - xi
                dyj = ay[j] - yi
                s = pair_number(kind, dxj * dxj + dyj * dyj, h)
                if s == 0.0:
                    continue
                w, f = kernel_from_pair(kind, s, h)
                if alam[j] <= LAMBDA_SURFACE:
                    near_surface = True
                q = w / w_dx
                q2 = q * q
                weight = (1.0 + CLUSTER_R * q2 * q2) * f * adv[j]
                sx -= weight * dxj
                sy -= weight * dyj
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


@cuda.jit
def interior_mismatch(nf, ax, ay, alam, ashep, c_lattice, start, order, grid, h, out):
    """M10b's ln(c_i/c_lattice) of an interior particle (no surface particle within its
    support, ghosts included), 0 elsewhere (``physics.consistency``)."""
    i = cuda.grid(1)
    if i >= nf:
        return
    ok = alam[i] > LAMBDA_SURFACE and ashep[i] > 0.0
    xi, yi = ax[i], ay[i]
    ix0, ix1, iy0, iy1, base = cell_range(i, xi, yi, grid)
    for iy in range(iy0, iy1):
        for ix in range(ix0, ix1):
            c = base + iy * grid[3] + ix
            for kk in range(start[c], start[c + 1]):
                j = order[kk]
                dxj = ax[j] - xi
                dyj = ay[j] - yi
                if ok and pair_number(GAUSSIAN, dxj * dxj + dyj * dyj, h) != 0.0 \
                        and alam[j] <= LAMBDA_SURFACE:
                    ok = False
    out[i] = math.log(ashep[i] / c_lattice) if ok else 0.0


@cuda.jit
def smoothed_mismatch(nf, ax, ay, adv, mismatch, start, order, grid, h, out):
    """The interior mismatch averaged with the kernel over the interior fluid neighbours,
    self included (``physics.consistency.smoothed_mismatch``)."""
    i = cuda.grid(1)
    if i >= nf:
        return
    if mismatch[i] == 0.0:
        out[i] = 0.0
        return
    num = den = 0.0
    xi, yi = ax[i], ay[i]
    ix0, ix1, iy0, iy1, base = cell_range(i, xi, yi, grid)
    for iy in range(iy0, iy1):
        for ix in range(ix0, ix1):
            c = base + iy * grid[3] + ix
            for kk in range(start[c], start[c + 1]):
                j = order[kk]
                if j >= nf or mismatch[j] == 0.0:
                    continue
                dxj = ax[j] - xi
                dyj = ay[j] - yi
                s = 1.0 if j == i else pair_number(GAUSSIAN, dxj * dxj + dyj * dyj, h)
                if s == 0.0:
                    continue
                w, _ = kernel_from_pair(GAUSSIAN, s, h)
                num += w * adv[j] * mismatch[j]
                den += w * adv[j]
    out[i] = num / den if den > 0.0 else mismatch[i]
