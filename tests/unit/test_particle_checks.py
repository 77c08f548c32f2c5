"""The watchdog's ParticleChecks (model/checks.py) of hand-made states: the counts and
the particles it names, which the CUDA path's reduction must reproduce."""

import numpy as np
import pytest

from sloshsph.config import load_config
from sloshsph.model import Model
from sloshsph.model.checks import particle_checks
from sloshsph.model.particles import ParticleState

RHO0, L, H = 1000.0, 1.0, 0.5


def _state(n=8):
    # particles at rest inside the tank, at rho0 (mass = dv0 = 1e-3 with ln J = 0)
    x = np.linspace(0.1, 0.9, n)
    y = np.full(n, 0.2)
    zeros = np.zeros(n)
    return ParticleState(x, y, zeros.copy(), zeros.copy(), zeros.copy(), np.full(n, 1.0),
                         np.full(n, 1e-3))


def _checks(s, band=(0.9, 1.1), outside=0.01):
    return particle_checks(s, RHO0, band, outside, L, H, np.arange(s.n) % 4 != 0, 17)


def test_a_quiet_state_names_nobody():
    c = _checks(_state())
    assert c.rho_min == c.rho_max == pytest.approx(RHO0)
    assert (c.density_outside, c.density_worst, c.non_finite, c.first_non_finite) == (0, -1, 0, -1)
    assert (c.outside, c.outside_max, c.farthest) == (0, 0.0, 0)
    assert c.set_a_fraction == 0.75 and c.n_ghost == 17


def test_the_worst_of_the_band_the_fastest_and_the_farthest_are_named():
    s = _state()
    s.logj[2] = np.log(1.0 / 0.8)  # rho = 0.8 rho0: outside the band by 0.2
    s.logj[5] = np.log(1.0 / 1.15)  # 1.15 rho0: outside by 0.15
    s.u[6], s.v[6] = 3.0, 4.0
    s.x[1] = -0.05  # 0.05 m beyond the left wall
    s.y[4] = H + 0.005  # within outside_distance above the lid
    c = _checks(s)
    assert c.density_outside == 2 and c.density_worst == 2
    assert c.rho_min == pytest.approx(800.0) and c.rho_max == pytest.approx(1150.0)
    assert c.speed2_max == 25.0 and c.fastest == 6
    assert c.outside == 1 and c.farthest == 1 and c.outside_max == pytest.approx(0.05)
    # of equals the first, as numpy's argmax
    s.u[7], s.v[7] = 4.0, 3.0
    s.u[3], s.v[3] = 5.0, 0.0
    assert _checks(s).fastest == 3


def test_non_finite_values_are_counted_from_the_first():
    s = _state()
    s.v[5] = np.nan
    s.logj[3] = np.inf
    s.x[6] = -np.inf
    c = _checks(s)
    assert c.non_finite == 3 and c.first_non_finite == 3


def test_the_model_checks_its_state_with_its_watchdog_keys():
    cfg = load_config("still", {"numerics.particles_per_depth": 6, "tank.length": 0.3,
                                "probes.x": [0.1], "watchdog.density_band": [0.99, 1.01]})
    model = Model(cfg)
    c = model.particle_checks()
    assert c.density_outside == 0 and c.n_ghost is None  # no evaluation yet
    model.state.logj[4] = 0.05  # rho = exp(-0.05) of its hydrostatic value: out of the band
    model.state.u[7] = np.nan
    c = model.particle_checks()
    assert c.density_outside == 1 and c.density_worst == 4
    assert c.non_finite == 1 and c.first_non_finite == 7
    # another band, given
    assert model.particle_checks(band=(0.5, 2.0)).density_outside == 0
