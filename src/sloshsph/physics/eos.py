"""The equation of state of the weakly compressible fluid (docs/method.md, M1).

One definition of M1 for the scheme, the ghosts, the initial state and the outputs:
p = c0^2 (rho - rho0), and its inverse rho = rho0 + p/c0^2. Compiled so that the loops
call them per particle; they also take numpy arrays from plain Python.
"""

from __future__ import annotations

import numba as nb


@nb.njit(cache=True)
def pressure_from_density(rho, rho0, c0):
    """M1: p = c0^2 (rho - rho0)."""
    return c0 * c0 * (rho - rho0)


@nb.njit(cache=True)
def density_from_pressure(p, rho0, c0):
    """M1 inverted: rho = rho0 + p/c0^2."""
    return rho0 + p / (c0 * c0)
