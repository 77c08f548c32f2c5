"""The CPU path's scalar physics as CUDA device functions (docs/method.md M1, M2, M3, M5,
M9, M10, M12b, M16).

Each is the plain Python function of the CPU's compiled one (``.py_func``) compiled again
for the device, so that the two paths evaluate the same formulas from one source: the
kernel's value and pair form (M2, M3: ``gaussian_w``, ``wendland_w``, ``kernel_pair``/
``kernel_from_pair``), the MLS algebra (M5), the pair terms of viscosity (M9) and
delta-SPH (M10), the frame's body force (M12b), the equation of state (M1) and M16's
surface indicator. The two that call another compiled function on the CPU
(``condition_number``, ``kernel_w``) are written out here over the device versions.
Importing this module imports ``numba.cuda``.
"""

from __future__ import annotations

import math

from numba import config, cuda

from ..physics import eos, frame, kernels, mls, pair, shifting


def device(fn):
    """``fn`` as a CUDA device function; in numba's simulator the plain function itself
    (the simulator's wrapper of a device function costs more than the arithmetic, and
    these use no CUDA intrinsics)."""
    return fn if config.ENABLE_CUDASIM else cuda.jit(device=True)(fn)


_device = device

gaussian_w = _device(kernels.gaussian_w.py_func)
wendland_w = _device(kernels.wendland_w.py_func)
kernel_pair = _device(kernels.kernel_pair.py_func)
kernel_from_pair = _device(kernels.kernel_from_pair.py_func)
sym3_eigenvalues = _device(mls.sym3_eigenvalues.py_func)
sym3_inverse = _device(mls.sym3_inverse.py_func)
mls_weight = _device(mls.mls_weight.py_func)
viscosity_pi = _device(pair.viscosity_pi.py_func)
delta_psi = _device(pair.delta_psi.py_func)
frame_force = _device(frame.frame_force.py_func)
pressure_from_density = _device(eos.pressure_from_density.py_func)
density_from_pressure = _device(eos.density_from_pressure.py_func)
sym2_min_eigenvalue = _device(shifting.sym2_min_eigenvalue.py_func)


@device
def condition_number(a00, a01, a02, a11, a12, a22):
    """M5's kappa = lambda_max/lambda_min of the moment matrix; inf if singular
    (``physics.mls.condition_number`` on the device)."""
    e0, _, e2 = sym3_eigenvalues(a00, a01, a02, a11, a12, a22)
    if e0 <= 1e-12 * abs(e2):
        return math.inf
    return e2 / e0


@device
def kernel_w(kind, r, h):
    """W(r) of the kernel ``kind`` (M2, M3; ``physics.kernels.kernel_w`` on the device)."""
    if kind == kernels.GAUSSIAN:
        return gaussian_w(r, h)
    return wendland_w(r, h)
