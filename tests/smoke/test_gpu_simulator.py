"""run.device = "cuda" against the CPU in numba's CUDA simulator (no GPU needed): the
state of every particle after each step, the device's measurements (M15, M17, M18) and
watchdog checks against the CPU's on the same state, a checkpoint of each device
continued on the other, a short run through the driver (watchdog, probes, sensors,
loads, checkpoints, summary) that copies the state back only for its checkpoints, a
batch of two members against each run alone, and the wall contact and safety net
particle by particle. The simulator
must be chosen before numba is imported, so tests/gpu_sim.py runs in a child process
(about 30 s of CPU time: the simulator makes a Python thread of every GPU thread)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent.parent
SRC = TESTS.parent / "src"
RTOL = 1e-12  # of each field's range: round-off of different summation orders only
FIELDS = ("x", "y", "u", "v", "logj")


@pytest.fixture(scope="module")
def simulated():
    env = dict(os.environ, NUMBA_ENABLE_CUDASIM="1",
               PYTHONPATH=os.pathsep.join(filter(None, [str(SRC), os.environ.get("PYTHONPATH")])))
    done = subprocess.run([sys.executable, str(TESTS / "gpu_sim.py"), "3"], env=env,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("case", ["sway", "roll", "off"])
def test_every_particle_after_each_step_is_the_cpus(simulated, case):
    # "off": wall contact, volume relaxation and the delta term switched off
    rows = simulated[case]
    assert len(rows) >= 1
    for step, row in enumerate(rows, 1):
        assert row["t"][0] == row["t"][1], step  # the same dt (M14) from the same maxima
        worst = {f: row[f] for f in FIELDS}
        assert max(worst.values()) < RTOL, (step, worst)
    print(case, [{f: f"{r[f]:.1e}" for f in FIELDS} for r in rows])


@pytest.mark.parametrize("direction", ["cpu_to_cuda", "cuda_to_cpu", "reordered_cpu_to_cuda"])
def test_a_checkpoint_continues_on_the_other_device(simulated, direction):
    row = simulated["checkpoint"][direction]
    assert row["t"][0] == row["t"][1] and row["steps"][0] == row["steps"][1]
    assert max(row[f] for f in FIELDS) < RTOL, row
    if direction.startswith("reordered"):  # the CPU had moved its slots; the device kept them
        assert row["permuted"] and row["ids"], row


def test_a_run_through_the_driver_writes_the_cpus_probes(simulated):
    # probes, the pressure sensor and the loads measured on the device
    run = simulated["run"]
    assert run["cpu"] == run["cuda"] == "completed"
    assert run["samples"] >= 3 and run["eta"] < RTOL, run
    assert run["p"] < RTOL and run["loads"] < RTOL, run


def test_a_run_through_the_driver_copies_the_state_only_for_checkpoints(simulated):
    # the watchdog and the measurements read the device: the state comes to the host once
    # per state a checkpoint holds (every 0.0025 s; the final one repeats the last), not
    # once per step
    copies = simulated["run"]["copies"]
    assert copies["checkpoints"] >= 2 and copies["steps"] > copies["states"] >= 2, copies
    assert copies["arrays"] == copies["states"], copies


@pytest.mark.parametrize("case", ["sway", "roll"])
def test_the_device_measures_what_the_cpu_measures_on_the_same_state(simulated, case):
    # M15 heights, M17 pressures at wet and dry wall points (and their Shepard sums) at
    # two radii, M18 loads: to round-off of each quantity's range or size
    rows = simulated["measured"][case]
    assert len(rows) == 2
    for step, row in enumerate(rows, 1):
        for radius in ("support", "2dx"):
            cpu_wet, gpu_wet, differ = row[f"wet_{radius}"]
            assert 0 < cpu_wet < 8 and differ == 0, (step, radius, row)  # wet and dry
        worst = {k: row[k] for k in ("heights", "pressure_support", "shepard_support",
                                     "pressure_2dx", "shepard_2dx", "forces", "moment")}
        assert max(worst.values()) < RTOL, (step, worst)
    print(case, [{k: f"{r[k]:.1e}" for k in worst} for r in rows])


def _same_checks(checks, extremes=("rho_min", "rho_max", "speed2_max", "outside_max")):
    for f in extremes:
        assert checks[f] < RTOL, (f, checks)
    for f in ("density_outside", "density_worst", "fastest", "non_finite",
              "first_non_finite", "outside", "farthest"):
        assert checks[f][0] == checks[f][1], (f, checks)


@pytest.mark.parametrize("case", ["sway", "roll"])
def test_the_devices_watchdog_checks_are_the_cpus(simulated, case):
    for row in simulated["measured"][case]:
        checks = row["checks"]
        _same_checks(checks)
        assert checks["density_outside"][0] > 0 and checks["density_worst"][0] >= 0, checks
        assert row["set_a"][0] == row["set_a"][1], row
        # the ghosts of the measurement's neighbourhood: the images within the support
        assert row["ghosts"][0] == row["ghosts"][1] == row["ghosts"][2] > 0, row


def test_the_devices_checks_name_the_cpus_particles_on_a_failing_state(simulated):
    # one particle beyond a wall, one above the lid, one fast, one too light; then a NaN
    failing, nan = simulated["hand_made"]["failing"], simulated["hand_made"]["nan"]
    _same_checks(failing)
    assert failing["outside"][0] == 2 and failing["farthest"][0] == 3, failing
    assert failing["fastest"][0] == 9 and failing["density_worst"][0] == 11, failing
    # with non-finite values only their count and first particle are asked for
    assert nan["non_finite"] == [2, 2] and nan["first_non_finite"] == [13, 13], nan
    # the watchdog's stop on each device: the same cause, particle and message
    for state, cause, particle in ((failing, "density", 11), (nan, "non_finite", 13)):
        cpu, gpu = state["watchdog"]
        assert cpu == gpu and cpu[:2] == [cause, particle], state["watchdog"]


def test_a_batch_of_two_is_two_runs_alone(simulated):
    rows = simulated["batch"]
    assert len(rows) == 2
    for row in rows:
        for member in ("member0", "member1"):
            r = row[member]
            assert r["t"][0] == r["t"][1]
            # the same sums in the same order: identical
            assert all(r[f] == 0.0 for f in FIELDS), (member, r)


def test_the_wall_contact_and_the_safety_net_are_the_cpus(simulated):
    # particles scattered about the walls, a third beyond one: each particle's result
    walls = simulated["walls"]
    assert walls["held"] > 0 and walls["counts"][1] > 0 and walls["counts"][2] > 0, walls
    assert walls["hold_differs"] == 0 and walls["net_differs"] == 0, walls
    assert walls["counts"] == walls["cpu_counts"]
