"""Pair terms of the evolution equations as small compiled scalar functions.

The compiled passes of the scheme (schemes/csph.py) call these once per pair i-j; the
kernel itself lives in kernels.py (M2, M3: ``kernel_pair``/``kernel_from_pair``) and the
MLS corrected-kernel weight in mls.py (M5, M7: ``mls_weight``). Conventions: dx, dy =
x_j - x_i; du, dv = u_j - u_i; F = -W'(r)/r, so grad_i W_ij = F (x_j - x_i).

``inline="always"``: numba inlines them into the loops before compiling (without it LLVM
inlines them too, but later, and rates_pass ran 2-3 % slower; measured with old and new
passes alternating on the same arrays, see the commit message). Like any change to a
fastmath loop this moves results by round-off only (~1e-14 relative after 40 steps), as
much as compiling the same loop fresh rather than from numba's cache does. With
NUMBA_DISABLE_JIT=1 they are plain Python functions.
"""

from __future__ import annotations

import numba as nb


@nb.njit(cache=True, fastmath=True, inline="always")
def viscosity_pi(du, dv, dx, dy, r2, eps2):
    """Monaghan's artificial-viscosity pair factor (docs/method.md, M9).

    pi_ij = (u_j - u_i).(x_j - x_i) / (r_ij^2 + eps^2), eps^2 = 0.01 h^2. The viscous
    acceleration is f_v,i = alpha h c0 (rho0/rho_i) sum_j pi_ij grad_i W_ij dV_j: pi_ij is
    symmetric in i, j and grad_i W_ij antisymmetric, so the pair forces are equal and
    opposite (with equal volumes), and pi_ij < 0 for approaching pairs, where it brakes.
    Applied to approaching and separating pairs alike.
    """
    return (du * dx + dv * dy) / (r2 + eps2)


@nb.njit(cache=True, fastmath=True, inline="always")
def delta_psi(drho, gsx, gsy, dx, dy):
    """delta-SPH diffusion pair term over F (docs/method.md, M10).

    The term is D_i = delta h c0 sum_j psi_ij.grad_i W_ij dV_j with
    psi_ij = 2 (rho_j - rho_i) (x_j - x_i)/r^2 - (<grad rho>_i + <grad rho>_j); as
    grad_i W_ij = F (x_j - x_i), psi_ij.grad_i W_ij = F [2 (rho_j - rho_i)
    - (<grad rho>_i + <grad rho>_j).(x_j - x_i)], and this returns the bracket.
    ``drho`` = rho_j - rho_i, (gsx, gsy) = <grad rho>_i + <grad rho>_j. It vanishes for a
    linear density field with exact gradients (hydrostatics), and is antisymmetric in i, j.
    """
    return 2.0 * drho - (gsx * dx + gsy * dy)
