"""Members batched in one device pool, in numba's CUDA simulator (no GPU needed): an
ensemble of two through run_sweep with run.device = "cuda" runs both in one batch and
each writes exactly the probes and wall-sensor pressures it writes alone; a member that fails (a density band only
it has) fails alone while the other goes on, in a batch of one after, with its probes
alone; a DeviceBatch member with a NaN fails alone; a member restored from a checkpoint
before its first step goes on exactly as alone. tests/gpu_pool_sim.py runs in a
child process (the simulator must be chosen before numba is imported): about 35 s of
CPU time."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent.parent
SRC = TESTS.parent / "src"


@pytest.fixture(scope="module")
def simulated():
    env = dict(os.environ, NUMBA_ENABLE_CUDASIM="1",
               PYTHONPATH=os.pathsep.join(filter(None, [str(SRC), os.environ.get("PYTHONPATH")])))
    done = subprocess.run([sys.executable, str(TESTS / "gpu_pool_sim.py")], env=env,
                          capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_an_ensemble_on_the_device_runs_batched_with_each_members_probes(simulated):
    ens = simulated["ensemble"]
    assert ens["statuses"] == ["completed", "completed"]
    assert len(ens["members"]) == 2
    for name, m in ens["members"].items():
        assert m["status"] == "completed", name
        assert m["batch"] == {"members": 2}, name
        assert m["log"] and "batch of 2 members" in m["log"][0], (name, m["log"])
        assert m["steps"] == m["alone_steps"] >= 2, name
        assert m["probes"] == 0.0, (name, m["probes"])  # the same sums: identical


def test_a_failing_member_fails_alone(simulated):
    fails = simulated["fails"]
    assert fails["rows"]["bad"][0] == "failed" and "density" in fails["rows"]["bad"][1]
    assert fails["bad"]["status"] == "failed" and fails["bad"]["cause"] == "density"
    good = fails["good"]
    assert fails["rows"]["good"][0] == good["status"] == "completed"
    assert good["batch"] == {"members": 2} and fails["bad"]["batch"] == {"members": 2}
    # the batch was built again without the failed member: the good one went on alone
    assert len(good["log"]) == 2 and "batch of 1 member " in good["log"][1], good["log"]
    assert good["probes"] == 0.0, good


def test_non_finite_rates_fail_their_member_alone(simulated):
    nf = simulated["non_finite"]
    assert nf["kinds"] == ["MemberStep", "NonFinite"]
    assert nf["failed_t"] == 0.0 and nf["member1_kept"]
    assert nf["member0_t"][0] == nf["member0_t"][1] and nf["member0"] == 0.0


def test_a_member_restored_before_its_first_step_goes_on_in_the_batch(simulated):
    # a resume in a pool: the batch is built from the restored host state
    r = simulated["restored"]
    assert r["restored"][0] == r["restored"][1] and r["restored_same"], r
    assert r["fresh"][0] == r["fresh"][1] and r["fresh_same"], r
