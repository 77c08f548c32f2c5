"""The CUDA path against the CPU path in numba's CUDA simulator, step by step; run as a
child process (``python tests/gpu_sim.py``) by tests/unit/test_gpu.py, since the simulator
must be chosen (NUMBA_ENABLE_CUDASIM=1) before numba is first imported. Prints one JSON
object: per case and step the largest difference of each field over the field's range.

The tank is small (0.2 m x 0.1 m, 4 particles over a 0.06 m depth: 52 particles, every
one within a support of a wall, lid ghosts included) and starts from a standing wave, so
that a few steps move every field: the simulator runs each GPU thread as a Python
thread, about 1.5 s of CPU time a step here.
"""

from __future__ import annotations

import json
import os
import sys

os.environ["NUMBA_ENABLE_CUDASIM"] = "1"

import numpy as np  # noqa: E402

from sloshsph.config import load_config  # noqa: E402
from sloshsph.model import Model  # noqa: E402

FIELDS = ("x", "y", "u", "v", "logj")

SMALL_TANK = {"tank.length": 0.2, "tank.height": 0.1, "tank.fill_depth": 0.06,
              "numerics.particles_per_depth": 4, "initial.standing_wave_amplitude": 0.01,
              "probes.x": [0.05, 0.15], "run.threads": 1, "run.duration": 0.1}
CASES = {
    "sway": {"motion.kind": "sway", "motion.amplitude": 0.01},
    "roll": {"motion.kind": "roll", "motion.amplitude_deg": 4.0},
    # the coefficients that switch a piece off: no wall contact, no M10b, no delta term
    "off": {"motion.kind": "sway", "motion.amplitude": 0.01, "numerics.wall_contact": 0.0,
            "numerics.volume_relaxation": 0.0, "numerics.delta": 0.0},
}


def configs(case: str, **more):
    """(cpu, cuda) configurations of one case."""
    keys = {**SMALL_TANK, **CASES[case], **more}
    return load_config("C47", keys), load_config("C47", {**keys, "run.device": "cuda"})


def differences(a, b) -> dict:
    """max |a - b| / range(a) of each field of two states (0 for a constant field)."""
    out = {}
    for f in FIELDS:
        p, q = getattr(a, f), getattr(b, f)
        scale = float(np.ptp(p)) or 1.0
        out[f] = float(np.max(np.abs(p - q)) / scale)
    return out


def compare(case: str, steps: int, kept: list | None = None,
            measured: list | None = None) -> list[dict]:
    """Both models from the same start, step by step; the CUDA states (t, a copy of the
    state and its snapshot after each step) appended to ``kept``; with ``measured``, the
    device's measurements against the CPU's on its state (``measurements``) after each
    of the first two steps (the next step must not see them)."""
    import copy

    from sloshsph.gpu.model import CudaModel

    cpu_cfg, gpu_cfg = configs(case)
    cpu, gpu = Model(cpu_cfg), CudaModel(gpu_cfg)
    rows = []
    for _ in range(steps):
        cpu.step(1.0)
        gpu.step(1.0)
        rows.append(dict(t=[cpu.t, gpu.t], n=cpu.state.n, **differences(cpu.state, gpu.state)))
        if measured is not None and len(measured) < 2:
            measured.append(measurements(cpu, gpu, cpu_cfg))
        if kept is not None:
            kept.append((gpu.t, copy.deepcopy(gpu.state), copy.deepcopy(gpu.snapshot())))
    return rows


# M15's lines (both walls too) and M17's points on the side walls and the floor, wet and
# dry (the depth is 0.06 m), for the small tank
LINES = (0.0, 0.05, 0.1, 0.15, 0.2)
POINTS = ((0.0, 0.01), (0.0, 0.05), (0.0, 0.09), (0.2, 0.03), (0.2, 0.085), (0.05, 0.0),
          (0.1, 0.0), (0.17, 0.0))
BAND = (0.9999, 1.0001)  # a band that the hydrostatic floor leaves: violators to name


def _relative(a, b, scale) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / (scale or 1.0))


def _checks_differences(a, b) -> dict:
    """Two ParticleChecks: their extremes' differences over the density's range or the
    quantity's size, and each count and particle of both."""
    scales = dict(rho_min=a.rho_max - a.rho_min, rho_max=a.rho_max - a.rho_min,
                  speed2_max=a.speed2_max, outside_max=a.outside_max)
    out = {f: _relative(getattr(a, f), getattr(b, f), scale) for f, scale in scales.items()}
    for f in ("density_outside", "density_worst", "fastest", "non_finite",
              "first_non_finite", "outside", "farthest"):
        out[f] = [getattr(a, f), getattr(b, f)]
    return out


def measurements(cpu, gpu, cpu_cfg) -> dict:
    """The device's M15 heights, M17 pressures (and Shepard sums), M18 loads and
    ParticleChecks of ``gpu``'s state against a CPU model restored from its snapshot
    (the same state), differences over each quantity's range or largest size; set A's
    share against ``cpu``, which took the same steps; the ghost count against the
    images of the state's particles within the support."""
    from sloshsph.physics.ghosts import count_ghosts

    twin = Model(cpu_cfg)
    twin.restore(gpu.snapshot())
    out = {}
    h_cpu, h_gpu = twin.surface_heights(LINES), gpu.surface_heights(LINES)
    out["heights"] = _relative(h_cpu, h_gpu, np.ptp(h_cpu))
    xs, ys = np.array(POINTS).T
    d = twin.derived
    for name, radius in (("support", d.support), ("2dx", 2.0 * d.dx)):
        p_cpu, c_cpu = twin.scheme.wall_pressure(xs, ys, radius)
        p_gpu, c_gpu = gpu._batch.wall_pressure(gpu._slot, xs, ys, radius)
        out[f"pressure_{name}"] = _relative(p_cpu, p_gpu, np.max(np.abs(p_cpu)))
        out[f"shepard_{name}"] = _relative(c_cpu, c_gpu, np.max(np.abs(c_cpu)))
        out[f"wet_{name}"] = [int(np.sum(p_cpu != 0.0)), int(np.sum(p_gpu != 0.0)),
                              int(np.sum((p_cpu != 0.0) != (p_gpu != 0.0)))]
    point = tuple(float(c) for c in cpu_cfg.pivot())
    f_cpu, f_gpu = np.array(twin.wall_loads(d.support, point)), np.array(
        gpu.wall_loads(d.support, point))
    out["forces"] = _relative(f_cpu[:2], f_gpu[:2], np.max(np.abs(f_cpu[:2])))
    out["moment"] = _relative(f_cpu[2], f_gpu[2], abs(f_cpu[2]))
    a, b = twin.particle_checks(BAND), gpu.particle_checks(BAND)
    out["checks"] = _checks_differences(a, b)
    out["set_a"] = [cpu.particle_checks().set_a_fraction, b.set_a_fraction]
    s = twin.state
    t = cpu_cfg.tank
    out["ghosts"] = [int(count_ghosts(s.x, s.y, t.length, t.height, d.support)), b.n_ghost,
                     gpu._batch.device.n_total - gpu._batch.device.nf]
    return out


def _watchdog_stop(model):
    """(cause, particle, message) of the watchdog's stop on the model's state, or None."""
    from types import SimpleNamespace

    from sloshsph.driver.watchdog import Watchdog
    from sloshsph.errors import SimulationError

    try:
        Watchdog()(SimpleNamespace(model=model))
    except SimulationError as e:
        return [e.cause, e.particle, str(e)]
    return None


def hand_made(snapshot) -> dict:
    """The ParticleChecks of a state made to fail each check (one particle beyond the
    left wall, one above the lid, one fast, one too light) and of one with a NaN, on
    each device, and the watchdog's stop on each (a band of 1 % about rho0)."""
    from sloshsph.gpu.model import CudaModel

    cpu_cfg, gpu_cfg = configs("sway", **{"watchdog.density_band": [0.99, 1.01]})
    cpu, gpu = Model(cpu_cfg), CudaModel(gpu_cfg)
    out = {}
    arrays = {k: np.array(v) for k, v in snapshot["arrays"].items()}
    arrays["x"][3] = -0.004
    arrays["y"][7] = 0.1 + 0.003
    arrays["u"][9] = 2.0
    arrays["logj"][11] = 0.02
    for name in ("failing", "nan"):
        if name == "nan":
            arrays["v"][13] = np.nan
            arrays["logj"][20] = np.inf
        snap = dict(snapshot, arrays=arrays)
        cpu.restore(snap)
        gpu.restore(snap)
        a, b = cpu.particle_checks(BAND, 0.001), gpu.particle_checks(BAND, 0.001)
        out[name] = dict(_checks_differences(a, b),
                         watchdog=[_watchdog_stop(cpu), _watchdog_stop(gpu)])
    return out


def checkpoints(kept: list) -> dict:
    """A snapshot of each device continued one step on the other, against the same
    device continuing: CPU -> CUDA, and CUDA -> CPU from ``kept`` (the CUDA run of
    ``compare``: its snapshot after step 1 and its state after step 2)."""
    from sloshsph.gpu.model import CudaModel

    cpu_cfg, gpu_cfg = configs("sway")
    cpu, gpu = Model(cpu_cfg), CudaModel(gpu_cfg)
    cpu.step(1.0)
    gpu.restore(cpu.snapshot())
    cpu.step(1.0)
    gpu.step(1.0)
    out = {"cpu_to_cuda": dict(t=[cpu.t, gpu.t], steps=[cpu.steps, gpu.steps],
                               **differences(cpu.state, gpu.state))}
    later = Model(cpu_cfg)
    later.restore(kept[0][2])
    later.step(1.0)
    t2, state2, snap2 = kept[1]
    out["cuda_to_cpu"] = dict(t=[t2, later.t], steps=[snap2["steps"], later.steps],
                              **differences(state2, later.state))
    # a CPU checkpoint after the CPU reordered its particles by cell (docs/method.md
    # §C21, every REORDER_EVERY steps): the device takes the slots as they are
    from sloshsph.model.model import REORDER_EVERY

    moved = Model(cpu_cfg)
    for _ in range(REORDER_EVERY + 1):
        moved.step(10.0)
    permuted = bool(np.any(moved.state.ids != np.arange(moved.state.n)))
    gpu = CudaModel(gpu_cfg)
    gpu.restore(moved.snapshot())
    moved.step(10.0)
    gpu.step(10.0)
    out["reordered_cpu_to_cuda"] = dict(t=[moved.t, gpu.t], steps=[moved.steps, gpu.steps],
                                        permuted=permuted,
                                        ids=bool(np.array_equal(moved.state.ids, gpu.state.ids)),
                                        **differences(moved.state, gpu.state))
    return out


def batch(kept: list) -> list[dict]:
    """Two members in one batch against each run alone, step by step: the "sway" case
    (``kept``: its run alone in ``compare``) and the same with its initial positions
    perturbed (``initial.position_noise``), which makes its own step sizes."""
    from sloshsph.gpu.batch import CudaBatch
    from sloshsph.gpu.model import CudaModel

    cfgs = [configs("sway")[1], configs("sway", **{"initial.position_noise": 0.05,
                                                   "initial.seed": 1})[1]]
    together, other = CudaBatch(cfgs), CudaModel(cfgs[1])
    rows = []
    for t0, state0, _ in kept:
        together.step(1.0)
        other.step(1.0)
        rows.append({"member0": dict(t=[together.models[0].t, t0],
                                     **differences(together.state(0), state0)),
                     "member1": dict(t=[together.models[1].t, other.t],
                                     **differences(together.state(1), other.state))})
    return rows


RUN = {"run.duration": 0.005, "probes.interval": 0.0025, "pressure.points": [[0.0, 0.03]],
       "pressure.interval": 0.0025, "pressure.loads": True, "output.snapshot_interval": 0.0,
       "checkpoint.interval": 0.0025, "checkpoint.wall_interval": 0.0}


def runs(folder) -> dict:
    """The same short run through the driver (watchdog, probes, a pressure sensor, loads,
    a checkpoint mid-way, summary) on each device: each output's largest difference over
    its range, each status; on the device, how many times the state came to the host
    (``DeviceBatch.arrays``) against the checkpoints written, the states they hold (the
    final one may repeat the last) and the steps."""
    from pathlib import Path

    import sloshsph
    from sloshsph.driver import checkpointer
    from sloshsph.gpu.batch import DeviceBatch

    calls = {"arrays": 0, "checkpoints": 0}
    checkpointed = set()  # the steps whose states a checkpoint holds

    def counted(name, fn):
        def wrapper(*args, **kwargs):
            calls[name] += 1
            if name == "checkpoints":
                checkpointed.add(args[1].steps)  # write_checkpoint(folder, sim, ...)
            return fn(*args, **kwargs)
        return wrapper

    out = {}
    outputs = []
    for device in ("cpu", "cuda"):
        # one step (M14's, stretched to land) between two samples
        cpu_cfg, gpu_cfg = configs("sway", **RUN)
        cfg = cpu_cfg if device == "cpu" else gpu_cfg
        if device == "cuda":
            DeviceBatch.arrays = counted("arrays", DeviceBatch.arrays)
            checkpointer.write_checkpoint = counted("checkpoints", checkpointer.write_checkpoint)
        handle = sloshsph.run(cfg, out=Path(folder) / device, quiet=True, plot=False)
        summary = json.loads((Path(folder) / device / "summary.json").read_text())
        out[device] = summary["status"]
        outputs.append(dict(eta=np.asarray(handle.probes["eta"]),
                            p=np.asarray(handle.pressure["p"]),
                            loads=np.stack([np.asarray(handle.loads[k]) for k in
                                            ("fx", "fy", "moment")])))
    for k, a in outputs[0].items():
        out[k] = float(np.max(np.abs(a - outputs[1][k])) / (np.ptp(a) or 1.0))
    out["samples"] = int(outputs[0]["eta"].shape[-1])
    out["copies"] = dict(calls, states=len(checkpointed), steps=summary["steps"])
    return out


def walls(n: int = 200) -> dict:
    """M11b's hold and the safety net with its stop on particles scattered about the
    walls (a third beyond one), on the device against the CPU's functions: the number of
    particles whose results differ, and the counts (crossed, mirrored, stopped)."""
    from numba import cuda

    from sloshsph.gpu import ghosts as gpu
    from sloshsph.physics import ghosts as cpu

    rng = np.random.default_rng(7)
    length, height, contact = 0.2, 0.1, 0.004
    x = rng.uniform(-0.01, length + 0.01, n)
    y = rng.uniform(-0.01, height + 0.01, n)
    u, v, du, dv = (rng.normal(0.0, 1.0, n) for _ in range(4))
    logj, hold = rng.normal(0.0, 1e-3, n), np.zeros(n)
    kx, ky = (cuda.device_array(n) for _ in range(2))
    d = [cuda.to_device(a) for a in (x, y, u, v, du, dv, logj, hold)]
    gpu.hold_at_walls[1, n](n, *d[:7], d[7], length, height, contact, kx, ky)
    du_c, dv_c = du.copy(), dv.copy()
    rx, ry = cpu.hold_at_walls(x, y, u, v, du_c, dv_c, length, height, contact, logj, hold)
    held = [rx, ry, du_c, dv_c]
    got = [kx.copy_to_host(), ky.copy_to_host(), d[4].copy_to_host(), d[5].copy_to_host()]
    out = {"hold_differs": int(sum(np.sum(a != b) for a, b in zip(held, got))),
           "held": int(np.sum(rx != u) + np.sum(ry != v))}
    crossed, counts = cuda.device_array(n, dtype=np.bool_), cuda.to_device(np.zeros((1, 3),
                                                                                   np.int64))
    gpu.safety_net[1, n](n, n, d[0], d[1], d[2], d[3], length, height, contact, crossed, counts)
    xc, yc, uc, vc = x.copy(), y.copy(), u.copy(), v.copy()
    out_c = (xc < 0.0) | (xc > length) | (yc < 0.0) | (yc > height)
    mirrored = cpu.reflect_into_tank(xc, yc, uc, vc, length, height)
    stopped = cpu.stop_at_walls(xc, yc, uc, vc, length, height, contact)
    got = [a.copy_to_host() for a in d[:4]]
    out["net_differs"] = int(sum(np.sum(a != b) for a, b in zip((xc, yc, uc, vc), got))
                             + np.sum(out_c != crossed.copy_to_host()))
    out["counts"] = [int(c) for c in counts.copy_to_host()[0]]
    out["cpu_counts"] = [int(out_c.sum()), int(mirrored), int(stopped)]
    return out


def main(argv: list[str]) -> None:
    import tempfile

    steps = int(argv[0]) if argv else 3
    kept: list = []
    measured = {"sway": [], "roll": []}
    result = {"sway": compare("sway", steps, kept, measured["sway"]),
              "roll": compare("roll", 2, measured=measured["roll"]), "off": compare("off", 1)}
    result["measured"] = measured
    result["hand_made"] = hand_made(kept[0][2])
    result["checkpoint"] = checkpoints(kept)
    result["batch"] = batch(kept[:2])
    result["walls"] = walls()
    with tempfile.TemporaryDirectory() as folder:
        result["run"] = runs(folder)
    print(json.dumps(result))


if __name__ == "__main__":
    main(sys.argv[1:])
