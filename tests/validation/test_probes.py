"""Wave probes (M15) against the cross-check of docs/method.md §11: the highest fluid
particle within |x_j - x0| < dx, plus dx/2, during a sloshing run (C47, 6 per depth,
half a period: the bore forms at the left wall). The two measures of the free surface
differ by the particle arrangement, so they must agree to within a particle spacing.
"""

import numpy as np

from sloshsph.config import load_config
from sloshsph.driver import Schedule, Simulation


class CrossCheck:
    def __init__(self, xs, interval):
        self.xs = np.asarray(xs)
        self.schedule = Schedule(interval)
        self.rows = []

    def sample(self, sim):
        s, dx = sim.state, sim.derived.dx
        shep = sim.model.surface_heights(self.xs)
        top = [s.y[np.abs(s.x - x0) < dx].max() + 0.5 * dx for x0 in self.xs]
        self.rows.append((shep, np.array(top)))


def test_shepard_probe_matches_highest_particle():
    cfg = load_config("C47", overrides={"numerics.particles_per_depth": 6})
    cc = CrossCheck([0.01, 0.05, 0.3, 0.5, 0.95, 0.99], 0.02)
    sim = Simulation.from_config(cfg, outputs=[cc])
    sim.run_until(0.5 * sim.derived.period)
    shep = np.array([r[0] for r in cc.rows])
    top = np.array([r[1] for r in cc.rows])
    dx = sim.derived.dx
    diff = np.abs(shep - top)
    assert np.median(diff) < 0.5 * dx
    assert np.percentile(diff, 95) < 1.0 * dx
    # and the probes see the wave: the left-wall elevation moves by more than dx
    assert np.ptp(shep[:, 0]) > dx
