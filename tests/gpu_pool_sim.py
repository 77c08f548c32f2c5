"""Members of a sweep batched in one device pool (gpu/pool.py, sweeps/batched.py) in
numba's CUDA simulator, against each member run alone on the device; run as a child
process (``python tests/gpu_pool_sim.py``) by tests/smoke/test_gpu_pool_simulator.py,
since the simulator must be chosen before numba is first imported. Prints one JSON
object.

The tank is tests/gpu_sim.py's (52 particles), over 0.0048 s: two steps (M14 gives
about 0.00242 s), landing on the samples of the probes and a wall sensor at 0,
0.0024 and 0.0048 s (about 1.5 s of CPU a member-step).
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
from pathlib import Path

os.environ["NUMBA_ENABLE_CUDASIM"] = "1"

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from gpu_sim import CASES, FIELDS, SMALL_TANK  # noqa: E402

SHORT = {**SMALL_TANK, **CASES["sway"], "run.duration": 0.0048, "probes.interval": 0.0024,
         "pressure.points": [[0.0, 0.03]], "pressure.interval": 0.0024,
         "run.device": "cuda"}
TIGHT = {"watchdog.density_band": [0.999, 1.001]}  # fails at its first step


def probes(folder: Path) -> dict:
    """Every variable of the run's probes and wall sensor (measured on the device,
    each member at its own clock's frame)."""
    from sloshsph.io.runhandle import open_run

    h = open_run(folder)
    return {f"{name}.{k}": np.asarray(ds[k].values)
            for name, ds in (("probes", h.probes), ("pressure", h.pressure))
            for k in ds.data_vars}


def worst(a: dict, b: dict) -> float:
    """The largest difference of any probe variable over its range (inf if they differ
    in what they hold)."""
    if a.keys() != b.keys() or any(a[k].shape != b[k].shape for k in a):
        return float("inf")
    return max(float(np.max(np.abs(a[k] - b[k])) / (np.ptp(a[k]) or 1.0)) for k in a)


def summary(folder: Path) -> dict:
    return json.loads((folder / "summary.json").read_text())


def batch_lines(folder: Path) -> list[str]:
    return [ln.split("INFO")[-1].strip() for ln in (folder / "log.txt").read_text().splitlines()
            if "stepping in a batch" in ln]


def ensemble_and_alone(root: Path) -> dict:
    """An ensemble of two through run_sweep (batched), and each member alone."""
    import sloshsph
    from sloshsph.sweeps.ensemble import ensemble_sweep
    from sloshsph.sweeps.execution import run_sweep

    plan = ensemble_sweep("C47", 2, overrides=SHORT, out=root / "ensemble")
    result = run_sweep(plan.sweep, quiet=True)
    out = {"statuses": [r["status"] for r in result.rows], "members": {}}
    for m in plan.sweep.members:
        sloshsph.run(m.config, out=root / "alone" / m.name, quiet=True, plot=False)
        folder = root / "ensemble" / m.name
        out["members"][m.name] = dict(
            status=summary(folder)["status"], batch=summary(folder).get("batch"),
            log=batch_lines(folder), steps=summary(folder)["steps"],
            alone_steps=summary(root / "alone" / m.name)["steps"],
            probes=worst(probes(root / "alone" / m.name), probes(folder)))
    return out


def one_fails(root: Path) -> dict:
    """Two members, the second with a density band no particle keeps: it fails alone, the
    first goes on (in a batch of one after) with the probes it has alone."""
    from sloshsph.config import load_config
    from sloshsph.sweeps.definition import Member, Sweep
    from sloshsph.sweeps.execution import run_sweep

    good = load_config("C47", SHORT)
    bad = load_config("C47", {**SHORT, "initial.position_noise": 1e-9, "initial.seed": 1,
                              **TIGHT})
    sweep = Sweep(base="C47", out=root / "fails", set={}, vary={}, record=False,
                  members=(Member("good", {}, good), Member("bad", {}, bad)))
    result = run_sweep(sweep, quiet=True)
    out = {"rows": {r["member"]: [r["status"], r["error"][:120]] for r in result.rows}}
    for name in ("good", "bad"):
        s = summary(root / "fails" / name)
        out[name] = dict(status=s["status"], batch=s.get("batch"),
                         cause=s.get("failure", {}).get("cause"),
                         log=batch_lines(root / "fails" / name))
    out["good"]["probes"] = worst(probes(root / "alone" / "member-000"),
                                  probes(root / "fails" / "good"))
    return out


def non_finite() -> dict:
    """A DeviceBatch of two, one velocity of member 1 NaN: member 1's step is NonFinite,
    its state as it was; member 0's step is its step alone."""
    from sloshsph.config import load_config
    from sloshsph.gpu.batch import CudaBatch, NonFinite
    from sloshsph.gpu.model import CudaModel

    cfg = load_config("C47", SHORT)
    both, alone = CudaBatch([cfg, cfg]), CudaModel(cfg)
    s = both.models[1].state
    s.u = s.u.copy()
    s.u[3] = np.nan
    both.batch.upload(1, s)
    before = [a.copy() for a in s.arrays()]
    got = both.batch.step([1.0, 1.0])
    alone.step(1.0)
    after = both.batch.arrays(1)
    zero = both.batch.arrays(0)
    return dict(kinds=[type(g).__name__ for g in got],
                failed_t=got[1].t if isinstance(got[1], NonFinite) else None,
                member1_kept=all(np.array_equal(a, b, equal_nan=True)
                                 for a, b in zip(before, after)),
                member0_t=[got[0].t, alone.t],
                member0=max(float(np.max(np.abs(getattr(alone.state, f) - z)))
                            for f, z in zip(FIELDS, zero)))


def restored() -> dict:
    """Two pool members made by the driver's factory in threads of their own, one
    restored from a checkpoint before its first step (a resume): after one batch step
    each equals the same steps alone."""
    import copy
    import threading

    from sloshsph.config import load_config
    from sloshsph.driver.factory import make_model
    from sloshsph.gpu.model import CudaModel
    from sloshsph.gpu.pool import DevicePool

    cfg = load_config("C47", SHORT)
    alone = CudaModel(cfg)
    alone.step(1.0)
    snap = copy.deepcopy(alone.snapshot())
    alone.step(1.0)
    pool, got = DevicePool(2), {}

    def member(k: int) -> None:
        with pool.member():
            model = make_model(cfg)
            if k == 0:
                model.restore(copy.deepcopy(snap))
            model.step(1.0)
            got[k] = (model.t, model.steps, [getattr(model.state, f).copy() for f in FIELDS])

    threads = [threading.Thread(target=member, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    after_one = [snap["arrays"][f] for f in FIELDS]
    after_two = [getattr(alone.state, f) for f in FIELDS]
    return dict(restored=[got[0][:2], [alone.t, alone.steps]],
                restored_same=all(np.array_equal(a, b) for a, b in zip(got[0][2], after_two)),
                fresh=[got[1][:2], [snap["t"], snap["steps"]]],
                fresh_same=all(np.array_equal(a, b) for a, b in zip(got[1][2], after_one)))


def main() -> None:
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder)
        result = {"ensemble": ensemble_and_alone(root), "fails": one_fails(root),
                  "non_finite": non_finite(), "restored": restored()}
    print(json.dumps(result))


if __name__ == "__main__":
    main()
