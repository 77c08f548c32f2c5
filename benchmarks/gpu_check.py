"""The CUDA path on a GPU machine, in one go (issue 29): a script, not a test.

    PYTHONPATH=src python benchmarks/gpu_check.py              # on a GPU machine, < 8 min
    PYTHONPATH=src python benchmarks/gpu_check.py --simulate --tiny   # anywhere, ~1 min

Needs numba and numba-cuda (no package index: nothing is installed). In order:

1. what is there: numba, numba.cuda, the device (or why not);
2. correctness: C47 at 6 per depth over 0.2 s on the CPU and on the GPU, step by step,
   the largest difference of each field over its range (round-off: expect ~1e-13); then
   the device's probes, loads and watchdog checks (gpu/measure.py) against the CPU's on
   the GPU's final state;
3. per-step times (median over a few seconds, after a warm-up step that compiles) of the
   GPU at about 6,700 particles (C47 at 20 per depth), 1e5 and 1e6 (C47 at 78 and 245
   per depth), and of the CPU with ``--threads`` (16) threads at the same sizes;
4. a batch of 16 members of C47 at 20 per depth (initial positions perturbed by 16
   seeds) stepped together on the GPU (gpu/batch.py), per batch step, against 16 times
   one member's step;
5. a whole run through the driver (``sloshsph.run``, probes and checkpoints written) of
   C47 at 20 per depth over ``--periods`` periods on the GPU, measured whole, and a
   whole 16-member ensemble of it through ``sloshsph ensemble`` (one device pool, every
   member's run folder) over ``--ensemble-seconds``;
6. the cost model's GPU constants (``sloshsph.cost.calibrate_device``: a step's time as
   fixed + per particle x particles), as ``--dry-run --calibrate`` would cache them;
7. the issue's targets, projected from these (the cost model's step count of C47 at 20
   per depth over 20 periods times a measured step) and marked as projections;
8. one table, last.

``--budget`` (s, default 420) skips what would start after it; a missing piece (no numba
CUDA target, no device) is reported and the CPU's rows still run. ``--simulate`` sets
NUMBA_ENABLE_CUDASIM=1 before numba is imported (numba's CUDA simulator: slow, for a dry
run); ``--tiny`` shrinks every size to a few dozen particles and two steps. The exit
status is 1 if the correctness check fails, 0 otherwise.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

SIZES = {"6.7e3": 20, "1e5": 78, "1e6": 245}  # label -> C47's particles per depth
CHECK_PPD, CHECK_SECONDS = 6, 0.2
TOLERANCE = 1e-10  # of each field's range: far above round-off, far below any physics
TINY = {"tank.length": 0.3, "tank.height": 0.1, "tank.fill_depth": 0.06,
        "numerics.particles_per_depth": 4, "initial.standing_wave_amplitude": 0.01,
        "probes.x": [0.05, 0.25], "motion.amplitude": 0.01}
FIELDS = ("x", "y", "u", "v", "logj")


def parse(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--simulate", action="store_true", help="numba's CUDA simulator")
    p.add_argument("--tiny", action="store_true", help="a few dozen particles, two steps")
    p.add_argument("--threads", type=int, default=16, help="CPU threads of the CPU rows")
    p.add_argument("--budget", type=float, default=420.0, help="s, skip what starts after")
    p.add_argument("--seconds", type=float, default=3.0, help="s, timing per size")
    p.add_argument("--ensemble-seconds", type=float, default=0.1,
                   help="simulated s of the whole ensemble through the pool (0: none)")
    p.add_argument("--periods", type=float, default=1.0,
                   help="periods of the whole run through the driver (0: none)")
    return p.parse_args(argv)


class Clock:
    def __init__(self, budget):
        self.start, self.budget = time.perf_counter(), budget

    def left(self) -> float:
        return self.budget - (time.perf_counter() - self.start)


def gpu_status():
    """(usable, text): whether CudaModel can run here, and what was found."""
    try:
        import numba
    except ImportError as e:
        return False, f"no numba ({e})"
    try:
        from numba import cuda
    except ImportError as e:
        return False, f"numba {numba.__version__} without its CUDA target ({e})"
    if numba.config.ENABLE_CUDASIM:
        return True, f"numba {numba.__version__}, CUDA simulator (NUMBA_ENABLE_CUDASIM=1)"
    try:
        import numba_cuda
        extra = f", numba-cuda {getattr(numba_cuda, '__version__', '?')}"
    except ImportError:
        extra = ", numba-cuda not installed (numba's own CUDA target)"
    if not cuda.is_available():
        from sloshsph.gpu import _why_not
        return False, f"numba {numba.__version__}{extra}: no CUDA device ({_why_not(cuda)})"
    dev = cuda.get_current_device()
    name = dev.name.decode() if isinstance(dev.name, bytes) else dev.name
    return True, f"numba {numba.__version__}{extra}, {name} (cc {dev.compute_capability})"


def config(ppd, device, tiny, threads):
    from sloshsph.config import load_config

    keys = dict(TINY) if tiny else {"numerics.particles_per_depth": ppd}
    keys.update({"run.device": device, "run.threads": threads})
    return load_config("C47", keys)


def model(ppd, device, tiny, threads):
    if device == "cuda":
        from sloshsph.gpu.model import CudaModel
        return CudaModel(config(ppd, device, tiny, threads))
    from sloshsph.model import Model
    return Model(config(ppd, device, tiny, threads))


def correctness(tiny, threads):
    """Step by step over CHECK_SECONDS (two steps with --tiny): the largest difference
    of each field over its range, the worst over the steps; and the step counts."""
    import numpy as np

    cpu = model(CHECK_PPD, "cpu", tiny, threads)
    gpu = model(CHECK_PPD, "cuda", tiny, threads)
    worst = dict.fromkeys(FIELDS, 0.0)
    end = 2 if tiny else None
    while (cpu.steps < end) if tiny else (cpu.t < CHECK_SECONDS - 1e-12):
        cpu.step(CHECK_SECONDS)
        gpu.step(CHECK_SECONDS)
        a, b = cpu.state, gpu.state
        for f in FIELDS:
            p, q = getattr(a, f), getattr(b, f)
            worst[f] = max(worst[f], float(np.max(np.abs(p - q)) / (np.ptp(p) or 1.0)))
    return dict(n=cpu.state.n, steps=cpu.steps, t=(cpu.t, gpu.t), worst=worst,
                **measurements(gpu, tiny, threads))


def measurements(gpu, tiny, threads):
    """The device's measurements and watchdog checks (gpu/measure.py) of ``gpu``'s state
    against the CPU's on the same state: M15 at the probes and M18's loads, the largest
    difference over their range or size (``measured``), and whether the checks name the
    same particles with extremes within TOLERANCE (``checks``)."""
    import numpy as np

    twin = model(CHECK_PPD, "cpu", tiny, threads)
    twin.restore(gpu.snapshot())
    xs = np.asarray(twin.cfg.probes.x, float)
    h_cpu, h_gpu = twin.surface_heights(xs), gpu.surface_heights(xs)
    point = tuple(float(c) for c in twin.cfg.pivot())
    radius = twin.derived.support
    f_cpu = np.array(twin.wall_loads(radius, point))
    f_gpu = np.array(gpu.wall_loads(radius, point))
    measured = max(float(np.max(np.abs(h_cpu - h_gpu)) / (np.ptp(h_cpu) or 1.0)),
                   float(np.max(np.abs(f_cpu - f_gpu)) / (np.max(np.abs(f_cpu)) or 1.0)))
    a, b = twin.particle_checks(), gpu.particle_checks()
    rho_range = (a.rho_max - a.rho_min) or 1.0
    same = all(getattr(a, f) == getattr(b, f) for f in
               ("density_outside", "density_worst", "fastest", "non_finite", "outside"))
    close = (abs(a.rho_min - b.rho_min) < TOLERANCE * rho_range
             and abs(a.rho_max - b.rho_max) < TOLERANCE * rho_range
             and abs(a.speed2_max - b.speed2_max) <= TOLERANCE * a.speed2_max)
    return dict(measured=measured, checks=same and close)


def timed(step, tiny, seconds):
    """(median s per call of ``step``, calls timed, the first call's s): the first call
    compiles (or loads) the kernels and is not in the median."""
    import statistics

    start = time.perf_counter()
    step()
    first = time.perf_counter() - start
    times = []
    t0 = time.perf_counter()
    while len(times) < (1 if tiny else 3) or (time.perf_counter() - t0 < seconds
                                               and len(times) < 200):
        s = time.perf_counter()
        step()
        times.append(time.perf_counter() - s)
    return statistics.median(times), len(times), first


def per_step(ppd, device, tiny, threads, seconds):
    """(particles, median s per step, steps timed, first step's s) of one size."""
    m = model(ppd, device, tiny, threads)
    med, k, first = timed(lambda: m.step(m.t + 1e3), tiny, seconds)  # a far limit: M14's dt
    return m._host.n if device == "cuda" else m.state.n, med, k, first


def batch_step(members, tiny, threads, seconds):
    """(particles in all, median s per batch step, steps timed, first step's s) of
    ``members`` members of C47 at 20 per depth (initial positions perturbed by one seed
    each) stepped together."""
    from sloshsph.config import load_config
    from sloshsph.gpu.batch import CudaBatch

    keys = dict(TINY) if tiny else {"numerics.particles_per_depth": SIZES["6.7e3"]}
    cfgs = [load_config("C47", {**keys, "run.device": "cuda", "run.threads": threads,
                                "initial.position_noise": 0.05, "initial.seed": seed})
            for seed in range(1, members + 1)]
    b = CudaBatch(cfgs)
    med, k, first = timed(lambda: b.step(1e3), tiny, seconds)
    return b.batch.n, med, k, first


def whole_run(tiny, periods, threads):
    """(particles, wall s, steps, status) of C47 at 20 per depth over ``periods`` periods
    run on the GPU through ``sloshsph.run`` into a temporary folder (outputs included)."""
    import json
    import tempfile
    from pathlib import Path

    import sloshsph
    from sloshsph.config import load_config

    keys = dict(TINY) if tiny else {"numerics.particles_per_depth": SIZES["6.7e3"]}
    keys.update({"run.device": "cuda", "run.threads": threads})
    # --tiny: two probe samples a step apart (the simulator's step costs seconds)
    keys.update({"run.duration": 0.005, "probes.interval": 0.0025} if tiny else
                {"run.periods": periods})
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        sloshsph.run(load_config("C47", keys), out=Path(folder) / "run", quiet=True, plot=False)
        wall = time.perf_counter() - start
        summary = json.loads((Path(folder) / "run" / "summary.json").read_text())
    return (summary.get("n_fluid", "-"), wall, float(summary.get("wall_time_s", wall)),
            int(summary["steps"]), summary["status"],
            float(summary.get("simulated_time_s", 0.0)))


def whole_ensemble(members, tiny, seconds, threads):
    """(particles per member, wall s, steps of member 0, members completed) of an
    ensemble of ``members`` of C47 at 20 per depth over ``seconds`` simulated seconds run
    through ``sloshsph.sweeps.ensemble.ensemble`` on the device (one pool: every member's
    run folder, outputs, watchdog and host work included)."""
    import json
    import tempfile
    from pathlib import Path

    from sloshsph.sweeps.ensemble import ensemble

    keys = dict(TINY) if tiny else {"numerics.particles_per_depth": SIZES["6.7e3"]}
    keys.update({"run.device": "cuda", "run.threads": threads, "run.duration": seconds,
                 "probes.interval": seconds / 2 if tiny else 0.01})
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        ensemble("C47", n=members, overrides=keys, out=Path(folder) / "ens", quiet=True)
        wall = time.perf_counter() - start
        summaries = [json.loads(f.read_text()) for f in
                     sorted((Path(folder) / "ens").glob("*/summary.json"))]
    done = sum(s["status"] == "completed" for s in summaries)
    first = summaries[0] if summaries else {}
    # the members' loops ran together: the longest is the batched loop's time (outputs
    # and watchdog included; each member's probes.png after its loop is not)
    loop = max((float(s.get("wall_time_s", 0.0)) for s in summaries), default=0.0)
    return first.get("n_fluid", "-"), wall, loop, int(first.get("steps", 0)), done


def production_steps(tiny) -> int:
    """The cost model's step count of C47 at 20 per depth over 20 periods."""
    from sloshsph.config import load_config
    from sloshsph.cost import estimate

    keys = dict(TINY) if tiny else {"numerics.particles_per_depth": SIZES["6.7e3"]}
    return int(estimate(load_config("C47", {**keys, "run.periods": 20})).steps)


def targets(rows, members, tiny) -> list[tuple]:
    """The issue's three targets from the measured rows (projections, said so): C47 at 20
    per depth over 20 periods in 2 min, a 16-member ensemble of it in 10 min, and at 1e6
    particles 5e8 particle-evaluations per second (RK4: 4 evaluations a step)."""
    def ms(size, path):
        for r in rows:
            if r[0] == size and r[1] == path and r[3] != "-":
                return float(r[3]), r[2]
        return None, None

    out = []
    try:
        steps = production_steps(tiny)
    except Exception as e:  # noqa: BLE001
        return [("targets", "-", "-", "-", "-", f"no step count: {e}")]
    one, _ = ms("tiny" if tiny else "6.7e3", "gpu")
    whole, _ = ms("whole run", "gpu")
    for label, per_step, target in (("20 periods (step)", one, 120.0),
                                    ("20 periods (whole run)", whole, 120.0)):
        if per_step is not None:
            t = steps * per_step / 1e3
            out.append(("target", label, "-", f"{per_step:.3f}", steps,
                        f"projected {t / 60:.1f} min vs 2 min: {'met' if t <= target else 'NOT met'}"))
    for label in (f"ensemble {members}", f"batch {members}"):  # the whole one first
        batch, _ = ms(label, "gpu")
        if batch is not None:
            break
    if batch is not None:
        t = steps * batch / 1e3
        out.append(("target", f"ensemble of {members} (from '{label}')", "-", f"{batch:.3f}",
                    steps,
                    f"projected {t / 60:.1f} min vs 10 min: {'met' if t <= 600 else 'NOT met'}"
                    + (f"; its step / ({members} x one step) = {batch / (members * one):.3f}"
                       if one else "")))
    big, n = ms("tiny" if tiny else "1e6", "gpu")
    if big is not None:
        rate = 4 * float(n) / (big / 1e3)
        out.append(("target", "evaluations/s", n, f"{big:.3f}", "-",
                    f"{rate:.3g} particle-evaluations/s vs 5e8: "
                    f"{'met' if rate >= 5e8 else 'NOT met'}"))
    return out


def main(argv=None) -> int:
    args = parse(sys.argv[1:] if argv is None else argv)
    if args.simulate:
        os.environ["NUMBA_ENABLE_CUDASIM"] = "1"  # before numba is imported
    clock = Clock(args.budget)
    usable, status = gpu_status()
    print(f"gpu_check: {status}", flush=True)
    rows, failed = [], False
    if usable:
        try:
            c = correctness(args.tiny, args.threads)
            ok = (max(c["worst"].values()) < TOLERANCE and c["t"][0] == c["t"][1]
                  and c["measured"] < TOLERANCE and c["checks"])
            failed = not ok
            text = " ".join(f"{f} {v:.1e}" for f, v in c["worst"].items())
            print(f"correctness: {c['n']} particles, {c['steps']} steps to t = {c['t'][0]:.4g}"
                  f" s: max |gpu - cpu| / range {text}; probes and loads {c['measured']:.1e},"
                  f" watchdog checks {'the same' if c['checks'] else 'DIFFER'}: "
                  f"{'ok' if ok else 'FAILED'}", flush=True)
            rows.append(("correctness", "cuda vs cpu", c["n"], "-", "-",
                         f"{'ok' if ok else 'FAILED'} (worst {max(c['worst'].values()):.1e})"))
        except Exception as e:  # noqa: BLE001  (report and go on with the timings)
            failed = True
            print(f"correctness: could not run ({type(e).__name__}: {e})", flush=True)
            rows.append(("correctness", "cuda vs cpu", "-", "-", "-", f"error: {e}"))
    else:
        rows.append(("correctness", "cuda vs cpu", "-", "-", "-", f"skipped: {status}"))
    sizes = {"tiny": 4} if args.tiny else SIZES
    for label, ppd in sizes.items():
        for device in ("cuda", "cpu"):
            name = "gpu" if device == "cuda" else f"cpu {args.threads} threads"
            if device == "cuda" and not usable:
                rows.append((label, name, "-", "-", "-", f"skipped: {status}"))
                continue
            if clock.left() <= 0:
                rows.append((label, name, "-", "-", "-", "skipped: over --budget"))
                continue
            try:
                n, med, k, first = per_step(ppd, device, args.tiny, args.threads, args.seconds)
                rows.append((label, name, n, f"{1e3 * med:.3f}", k, f"first step {first:.1f} s"))
            except Exception as e:  # noqa: BLE001  (out of memory, ...: the table says)
                rows.append((label, name, "-", "-", "-", f"error: {type(e).__name__}: {e}"))
            print(f"{label} {name}: {rows[-1][2:]}", flush=True)
    members = 2 if args.tiny else 16
    label = f"batch {members}"
    if not usable:
        rows.append((label, "gpu", "-", "-", "-", f"skipped: {status}"))
    elif clock.left() <= 0:
        rows.append((label, "gpu", "-", "-", "-", "skipped: over --budget"))
    else:
        try:
            n, med, k, first = batch_step(members, args.tiny, args.threads, args.seconds)
            rows.append((label, "gpu", n, f"{1e3 * med:.3f}", k,
                         f"per member {1e3 * med / members:.3f} ms; first step {first:.1f} s"))
        except Exception as e:  # noqa: BLE001
            rows.append((label, "gpu", "-", "-", "-", f"error: {type(e).__name__}: {e}"))
        print(f"{label} gpu: {rows[-1][2:]}", flush=True)
    if usable and args.periods > 0 and clock.left() > 0:
        try:
            n, wall, loop, steps, status, simulated = whole_run(args.tiny, args.periods,
                                                                args.threads)
            rows.append(("whole run", "gpu", n, f"{1e3 * loop / max(steps, 1):.3f}", steps,
                         f"{status}: the loop {loop:.1f} s (per step, outputs included), "
                         f"{wall:.1f} s in all, for {simulated:.4g} simulated s (measured "
                         "whole)"))
        except Exception as e:  # noqa: BLE001
            rows.append(("whole run", "gpu", "-", "-", "-", f"error: {type(e).__name__}: {e}"))
        print(f"whole run gpu: {rows[-1][2:]}", flush=True)
    if usable and args.ensemble_seconds > 0 and clock.left() > 0:
        label = f"ensemble {members}"
        seconds = 0.005 if args.tiny else args.ensemble_seconds  # the simulator: two steps
        try:
            n, wall, loop, steps, done = whole_ensemble(members, args.tiny, seconds,
                                                        args.threads)
            rows.append((label, "gpu", n, f"{1e3 * loop / max(steps, 1):.3f}", steps,
                         f"{done}/{members} completed: the members' loops {loop:.1f} s "
                         f"(per batch step), {wall:.1f} s in all, for {seconds:g} simulated "
                         "s through `sloshsph ensemble` (measured whole)"))
        except Exception as e:  # noqa: BLE001
            rows.append((label, "gpu", "-", "-", "-", f"error: {type(e).__name__}: {e}"))
        print(f"{label} gpu: {rows[-1][2:]}", flush=True)
    if usable and not args.tiny and clock.left() > 0:  # the dry run's GPU constants
        try:
            from sloshsph.cost import calibrate_device

            g = calibrate_device(seconds=2.0, save=False).device
            rows.append(("cost model", "gpu", "-", f"{1e3 * g.fixed:.3f}", "-",
                         f"a step = {1e3 * g.fixed:.3f} ms + {1e9 * g.per_particle:.3f} ns x "
                         "particles (calibrate_device, C47 at 20 and 60 per depth)"))
        except Exception as e:  # noqa: BLE001
            rows.append(("cost model", "gpu", "-", "-", "-", f"error: {type(e).__name__}: {e}"))
        print(f"cost model gpu: {rows[-1][2:]}", flush=True)
    rows.extend(targets(rows, members, args.tiny))
    print("\n| size | path | particles | ms per step | steps timed | note |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print("| " + " | ".join(str(v) for v in r) + " |")
    print(f"\n{status}; {time.perf_counter() - clock.start:.0f} s in all")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
