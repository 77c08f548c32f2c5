"""First-mode free decay of a standing wave against linear theory (docs/method.md §V1, §V3).

Tank L = 1 m, H = 0.25 m (H/L = 0.25: dispersive enough that the third-order
Tadjbakhsh-Keller correction is 0.2 % at this amplitude), initial surface
H + a cos(pi x/L) with a = 0.1 H, 10 particles per depth, three periods.
The period from zero crossings of the wall probe must be within 2 % of 2 pi/omega1.
The test runs over the integrator registry: every registered integrator must pass it.
"""

import numpy as np
import pytest

from sloshsph import integrators
from sloshsph.analysis.periods import period_maxima

from sloshsph.theory import natural_frequency, standing_wave_frequency
from simruns import simulate, zero_crossing_period

L, H, A0 = 1.0, 0.25, 0.025


@pytest.mark.parametrize("integrator", integrators.names())
def test_first_mode_period(integrator):
    omega1 = natural_frequency(1, L, H)
    T1 = 2 * np.pi / omega1
    ov = {"tank.length": L, "tank.fill_depth": H, "tank.height": 0.6, "motion.kind": "none",
          "initial.standing_wave_amplitude": A0, "numerics.particles_per_depth": 10,
          "probes.x": [0.02, 0.98], "numerics.integrator": integrator}
    sim, rec = simulate("still", ov, 3.2 * T1, ov["probes.x"], 0.005)
    t, eta, _, _ = rec.arrays()
    period, crossings = zero_crossing_period(t, eta[:, 0])
    assert crossings.size >= 2
    # nonlinear (third-order) frequency differs from omega1 by < 0.3 %: the 2 % is numerical
    assert abs(standing_wave_frequency(A0, L, H) / omega1 - 1) < 3e-3
    assert abs(period / T1 - 1.0) < 0.02, f"period {period:.4f} s vs {T1:.4f} s"
    # the wave starts at the right amplitude (left wall crest a) and the two walls oppose
    assert abs(eta[0, 0] - A0 * np.cos(np.pi * 0.02)) < 0.25 * sim.derived.dx
    assert np.corrcoef(eta[:, 0], eta[:, 1])[0, 1] < -0.9


def test_shifting_does_not_damp_the_wave():
    # Particle shifting (M16, the default) moves particles without a force; it must not
    # add damping of its own. Tank L = 0.5 m, H = 0.2 m, a = 0.01 m, 8 per depth, five
    # periods: the per-period maximum at the wall falls from 9.22 to 5.57 mm without
    # shifting and from 9.19 to 5.49 mm with it (C = 1), 1.7 % more decay. Accepted: up
    # to 10 % more decay than without (the decay itself is the viscosity's, Lamb's
    # exp(-2 nu k^2 t), and numerical).
    over = {"tank.length": 0.5, "tank.fill_depth": 0.2, "tank.height": 0.5,
            "initial.standing_wave_amplitude": 0.01, "numerics.particles_per_depth": 8,
            "probes.x": [0.025]}
    from sloshsph.config import load_config

    period = load_config("still", overrides=over).derived().period
    decay = {}
    for mode in ("none", "fickian"):
        _, rec = simulate("still", {**over, "numerics.shifting": mode}, 6 * period, [0.025],
                          0.002)
        t, eta, _, _ = rec.arrays()
        maxima = period_maxima(t, eta[:, 0], period, t0=-0.25 * period)[1:]
        decay[mode] = 1.0 - maxima[-1] / maxima[0]
    assert 0.3 < decay["none"] < 0.5, decay  # measured 0.396: the yardstick itself
    assert decay["fickian"] <= 1.1 * decay["none"], decay
