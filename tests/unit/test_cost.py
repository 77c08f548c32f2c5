"""The cost model (sloshsph.cost): its counts against the solver's own, its step count
against the time step rule, and its arithmetic.

Timing itself is not tested here (benchmarks/cost_model.py measures the estimate against
real runs and prints the figures)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from sloshsph import cost
from sloshsph.config import load_config
from sloshsph.integrators.timestep import dynamic_time_step, steps_to_land

# one-thread constants for the arithmetic checks (any positive numbers would do)
CONSTANTS = cost.Constants(1e-7, {"swe": 2e-7, "sgn": 4e-7}, "test", {"csph": 3.0, "swe": 1.0,
                                                                      "sgn": 1.0})


def test_restated_rules_agree_with_the_solver():
    """cost.py restates two constants of compiled modules; they must not drift apart."""
    from sloshsph.depth.stepper import COURANT
    from sloshsph.schemes.csph import neighbour_skin

    assert cost.DEPTH_COURANT == COURANT
    for support, h, courant in ((0.04, 0.0133, 2.0), (0.04, 0.0133, 0.5), (0.1, 0.05, 2.8)):
        assert cost.neighbour_skin(support, h, courant) == neighbour_skin(support, h, courant)


@pytest.mark.parametrize("case, overrides", [
    ("C47", {"numerics.particles_per_depth": 6}),
    ("Ccc", {"numerics.particles_per_depth": 5}),
    ("dambreak", {"numerics.particles_per_depth": 5}),
    ("spheric10", {"numerics.particles_per_depth": 4}),
])
def test_particles_and_ghosts_are_the_solvers(case, overrides):
    """The fluid count is the initial lattice's exactly; the ghosts those count_ghosts
    finds for it (tilted or wavy starts aside: none of these)."""
    from sloshsph.model import Model
    from sloshsph.physics.ghosts import count_ghosts

    cfg = load_config(case, overrides)
    model = Model(cfg)
    d = cfg.derived()
    fluid, ghosts = cost.particle_counts(cfg, d)
    assert fluid == model.state.n
    s = model.scheme
    assert ghosts == count_ghosts(model.state.x, model.state.y, s.length, s.height,
                                  s.support + s.skin)


def test_steps_follow_duration_over_dt():
    """Without outputs the steps are duration/dt rounded up, less one where stretching
    every step by under 2 % (LANDING_STRETCH) saves it; with outputs every interval, each
    interval takes steps_to_land(interval, dt)."""
    for dt in (0.0125, 0.011, 0.01, 0.0031):
        steps = cost.count_steps(1.0, dt, [])
        assert steps == steps_to_land(1.0, dt)
        assert 1.0 / (dt * 1.02) <= steps <= math.ceil(1.0 / dt)
    assert cost.count_steps(1.0, 0.01, []) == 99  # 1/99 = 0.0101 s, 1 % longer
    assert cost.count_steps(1.0, 1 / 10.5, []) == 11  # 10 steps would each be 5 % longer
    # 0.005 s probes at 0.00157 s: 4 steps each (3.18 rounds up), 200 intervals
    assert cost.count_steps(1.0, 0.00157, [0.005]) == 200 * steps_to_land(0.005, 0.00157) == 800
    # two output grids: their union's gaps (0.004, 0.001, 0.003, 0.002, ...) each land
    union = sorted({round(k * 0.005, 12) for k in range(1, 5)} | {round(k * 0.004, 12) for k in range(1, 6)})
    gaps = np.diff([0.0] + union)
    assert cost.count_steps(0.02, 0.0015, [0.005, 0.004]) == sum(steps_to_land(g, 0.0015) for g in gaps)


def test_c47_estimate_arithmetic():
    """C47 at 8 per depth: particles, neighbours, dt from M14 once developed, wall time as
    the product the docstring states."""
    cfg = load_config("C47", {"numerics.particles_per_depth": 8, "run.threads": 1,
                              "run.periods": 2})
    d = cfg.derived()
    est = cost.estimate(cfg, CONSTANTS)
    assert est.particles == round(1.0 / d.dx) * 8
    assert est.neighbours == pytest.approx(math.pi * (d.support / d.dx) ** 2)
    umax = math.sqrt(9.81 * 0.06) + 0.03 * d.omega  # sqrt(g H) + A omega
    assert est.umax == pytest.approx(umax)
    assert est.dt == pytest.approx(dynamic_time_step(
        h=d.h, c0=d.c0, umax=umax, amax=9.81 + 0.03 * d.omega ** 2, nu=d.nu, courant=2.0))
    # the steps lie between the ones at the developed step and at the start's (slower flow)
    assert est.evaluations_per_step == 4
    probes = cfg.probes.interval
    developed = round(d.duration / probes) * steps_to_land(probes, est.dt)
    assert 0.5 * developed < est.steps <= developed
    expected = (cost.RUN_OVERHEAD_SECONDS + CONSTANTS.startup("csph")
                + est.steps * 4 * est.particles * est.list_neighbours * CONSTANTS.pair_seconds)
    assert est.wall_time == pytest.approx(expected)
    assert est.memory > cost.BASELINE_MEMORY


def test_symplectic_halves_the_evaluations_and_threads_divide():
    base = {"numerics.particles_per_depth": 6, "run.periods": 1}
    rk4 = cost.estimate(load_config("C47", {**base, "run.threads": 1}), CONSTANTS)
    sym = cost.estimate(load_config("C47", {**base, "run.threads": 1,
                                            "numerics.integrator": "symplectic"}), CONSTANTS)
    assert sym.evaluations_per_step == 2
    # Courant 0.5 instead of 2: about four times the steps, half the evaluations each
    # (the skin, hence the lists, grow with the Courant number: per listed neighbour)
    fixed = cost.RUN_OVERHEAD_SECONDS + CONSTANTS.startup("csph")
    per_eval = lambda e: ((e.wall_time - fixed)  # noqa: E731
                          / (e.steps * e.evaluations_per_step * e.list_neighbours))
    assert per_eval(sym) == pytest.approx(per_eval(rk4))
    two = cost.estimate(load_config("C47", {**base, "run.threads": 2}), CONSTANTS)
    assert (two.wall_time - fixed) == pytest.approx((rk4.wall_time - fixed)
                                                    / (2 * cost.PARALLEL_EFFICIENCY))


def test_depth_averaged_cells_and_step():
    cfg = load_config("C47", {"numerics.scheme": "swe", "run.threads": 1, "run.periods": 2})
    est = cost.estimate(cfg, CONSTANTS)
    assert (est.particles, est.cells, est.evaluations_per_step) == (0, 400, 2)
    speed = math.sqrt(9.81 * 0.06)
    assert est.dt == pytest.approx(cost.DEPTH_COURANT * (1.0 / 400) / (speed + est.umax - speed))
    assert est.wall_time == pytest.approx(cost.RUN_OVERHEAD_SECONDS + 1.0
                                          + est.steps * 2 * 400 * 2e-7)


def test_estimated_steps_match_a_still_run(tmp_path):
    """Still water (max|u| about 0, as the estimate assumes): the estimate's step count
    is the run's, both from M14 and the landing on the probe times."""
    import sloshsph

    cfg = load_config("still", {"tank.length": 0.3, "numerics.particles_per_depth": 4,
                                "run.duration": 0.05, "run.threads": 1, "probes.x": [0.1],
                                "output.snapshot_interval": 0.0})
    est = cost.estimate(cfg, CONSTANTS)
    sloshsph.run(cfg, tmp_path / "run", quiet=True)
    steps = json.loads((tmp_path / "run" / "summary.json").read_text())["steps"]
    assert est.steps == steps


def test_calibration_cache_round_trip(tmp_path, monkeypatch):
    monkeypatch.setenv(cost.CACHE_ENV, str(tmp_path))
    assert cost.load_constants() is cost.STATED  # nothing cached: the stated constants
    path = cost.cache_file()
    assert path.parent == tmp_path and cost.machine_key() in path.name
    path.write_text(json.dumps(dict(pair_seconds=2e-7, cell_seconds={"swe": 1e-7},
                                    startup_seconds={"csph": 4.0}, when="2026-12-21")))
    c = cost.load_constants()
    assert (c.pair_seconds, c.startup("csph")) == (2e-7, 4.0)
    assert "calibrated on this machine" in c.source
    path.write_text("{not json")
    assert cost.load_constants() is cost.STATED


def test_a_gpu_run_without_a_gpu_calibration_has_no_wall_time_and_says_how_to_get_one():
    cfg = load_config("C47", {"run.device": "cuda", "numerics.particles_per_depth": 10})
    est = cost.estimate(cfg, CONSTANTS)  # the CPU's constants alone: nothing for the GPU
    assert est.device == "cuda" and math.isnan(est.wall_time)
    assert est.steps == cost.estimate(load_config("C47", {"numerics.particles_per_depth": 10}),
                                      CONSTANTS).steps  # the same steps on either device
    line = next(x for x in est.lines() if "wall time" in x)
    assert "unknown on the GPU" in line and "--calibrate --set run.device=cuda" in line


def test_the_gpu_step_is_fitted_to_two_sizes_cached_and_batched(tmp_path, monkeypatch):
    # a fake GPU whose step takes 2 ms + 10 ns per particle, and 5 s to load its kernels
    monkeypatch.setenv(cost.CACHE_ENV, str(tmp_path))

    class Fake:
        device_name = "a fake GPU"

        def __init__(self, n):
            self.state = type("S", (), {"n": n})()

    def timed(cfg, seconds):
        n = {20: 6660, 60: 60000}[cfg.numerics.particles_per_depth]
        return 2e-3 + 1e-8 * n, 5.0, Fake(n)

    monkeypatch.setattr(cost, "_time_steps", timed)
    fitted = cost.calibrate_device(seconds=0.0).device
    assert fitted.fixed == pytest.approx(2e-3, rel=1e-9)
    assert fitted.per_particle == pytest.approx(1e-8, rel=1e-9)
    cached = cost.load_constants()  # the GPU's entry read back beside the CPU's (stated)
    assert cached.device.per_particle == pytest.approx(1e-8, rel=1e-9)
    assert "a fake GPU" in cached.device.source and cached.pair_seconds == cost.STATED_PAIR_SECONDS
    cfg = load_config("C47", {"run.device": "cuda", "numerics.particles_per_depth": 10})
    est = cost.estimate(cfg, cached)
    step = 2e-3 + 1e-8 * est.particles
    assert est.wall_time == pytest.approx(cost.RUN_OVERHEAD_SECONDS + 5.0 + est.steps * step,
                                          rel=1e-9)
    # four such members in one batch: one step of 4 x the particles, as long as the longest
    assert cost.batched_wall_time([est] * 4, cached) == pytest.approx(
        cost.RUN_OVERHEAD_SECONDS + 5.0 + est.steps * (2e-3 + 4e-8 * est.particles), rel=1e-9)
    assert math.isnan(cost.batched_wall_time([est], CONSTANTS))
    assert cost.format_duration(math.nan) == "unknown"
