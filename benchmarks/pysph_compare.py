"""Side-by-side timing of sloshsph's `dambreak` case and PySPH's 2D dam break.

Run from the repository root:

    .venv/bin/python benchmarks/pysph_compare.py                     # dx = 0.05 m, tf = 0.2 s, 3 repeats
    .venv/bin/python benchmarks/pysph_compare.py --dx 0.02 --tf 0.5 --repeats 5
    .venv/bin/python benchmarks/pysph_compare.py --variants wendland --threads 2

How long it takes: the first call creates benchmarks/.venv-pysph (python -m venv) and pip
installs PySPH from PyPI into it (not a project dependency), which builds its Cython
extensions: 3-6 minutes on 2 cores. PySPH's first run then generates and compiles the dam
break's code (about 15-60 s, cached in ~/.pysph afterwards). With the defaults (dx = 0.05 m,
~800 fluid particles, tf = 0.2 s) each timed run takes a few seconds, the whole comparison
under two minutes once installed; the cost grows like dx^-3 (particles x steps).

What runs, alternating in one process tree (ours, PySPH, ours, PySPH, ... --repeats times),
each run in its own subprocess:

* PySPH: ``pysph.examples.dam_break_2d`` with the WCSPH scheme (Wendland quintic, support
  2h, h = 1.3 dx, PEC integrator: one acceleration evaluation per step, adaptive step,
  4 layers of boundary particles), ``--disable-output``, ``--tf``, ``--dx``. The example keeps
  h = 1.3*0.03 and m = rho0*0.03^2 from its default dx = 0.03 m when --dx changes; the
  driver (benchmarks/pysph_dambreak_driver.py) sets h = hdx*dx and m = rho0*dx^2 on fluid
  and boundary consistently, and the output says so.
* ours: the built-in ``dambreak`` case through ``sloshsph.driver.Simulation.run_until``
  (no output objects: no probes, surface or snapshots, like --disable-output), with
  numerics.dx = the same dx, run.duration = tf, run.threads = --threads. Variants:
  ``wendland`` - Wendland C2 kernel with h/dx = 1.3, support 2h = 2.6 dx as PySPH's, so the
  neighbour counts are comparable; ``gaussian`` - the case as shipped (Gaussian, support
  3h, h/dx = 1.33: about 2.4x as many neighbours). Ghost particles are rebuilt per RHS
  evaluation and not counted as particles.

Printed per code: fluid particles, steps, RHS (acceleration) evaluations, wall time of the
time loop to tf (set-up and compilation excluded, shown apart), throughput in
particle-evaluations per second = fluid particles x RHS evaluations / wall s (ours: 4 per
RK4 step; PySPH: 1 per PEC step, the two stages of a PEC step share one evaluation),
steps per second, the mean neighbour count at tf, and the ratios ours/PySPH (throughput)
and PySPH/ours (time to tf, >1 means ours is faster). The medians over the repeats are
used. Single thread by default (PySPH runs single-threaded unless --openmp; ours
NUMBA_NUM_THREADS=1); with --threads N both get N threads (PySPH with --openmp and
OMP_NUM_THREADS=N; both with OMP_WAIT_POLICY=PASSIVE unless set, as sloshsph sets it for
itself: with GOMP's default spinning, a 2-thread PySPH run on a busy 2-core machine took
20 s where single-threaded it takes 0.15 s).

The two codes also differ in sound speed (ours c0 = 10*2 sqrt(gH) = 88.6 m/s, PySPH
10 sqrt(2gH) = 62.6 m/s for H = 2 m) and hence step size; --match-c0 sets ours to PySPH's.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
VENV = HERE / ".venv-pysph"
VPY = VENV / "bin" / "python"
DRIVER = HERE / "pysph_dambreak_driver.py"
PYSPH_C0 = 10.0 * math.sqrt(2 * 9.81 * 2.0)  # dam_break_2d: co = 10 sqrt(2 g H), H = 2 m


# ----------------------------------------------------------------------------- install


def _pip(args, log):
    cmd = [str(VPY), "-m", "pip", "install", *args]
    print(f"  $ {' '.join(cmd)}", flush=True)
    r = subprocess.run(cmd, capture_output=True, text=True)
    log.append((cmd, r))
    return r.returncode == 0


def _importable() -> bool:
    r = subprocess.run([str(VPY), "-c", "import pysph.examples.dam_break_2d"],
                       capture_output=True, text=True)
    return r.returncode == 0


def ensure_pysph(version: str | None) -> None:
    """benchmarks/.venv-pysph with PySPH from PyPI; tries fallbacks and reports errors."""
    if VPY.exists() and _importable():
        return
    if not VPY.exists():
        print(f"creating {VENV} (python -m venv)", flush=True)
        subprocess.run([sys.executable, "-m", "venv", str(VENV)], check=True)
    spec = f"pysph=={version}" if version else "pysph"
    print(f"installing {spec} into {VENV} (builds Cython extensions: minutes)", flush=True)
    log = []
    attempts = [
        [spec],
        # the build needs Cython, numpy, mako, cyarray, compyle: install them first and
        # build against them
        None,
        ["--no-build-isolation", spec],
        ["--no-build-isolation", "pysph==1.0b1"],
    ]
    for a in attempts:
        if a is None:
            _pip(["cython", "numpy", "mako", "cyarray", "compyle", "beaker", "setuptools",
                  "wheel"], log)
            continue
        if _pip(a, log) and _importable():
            return
        cmd, r = log[-1]
        tail = (r.stderr or r.stdout).strip().splitlines()[-25:]
        print("  failed:\n    " + "\n    ".join(tail), flush=True)
    raise SystemExit("could not install PySPH into benchmarks/.venv-pysph (errors above)")


# ----------------------------------------------------------------------------- ours


OURS_SNIPPET = r"""
import json, sys, time
t0 = time.perf_counter()
import numpy as np
import sloshsph
from sloshsph.driver import Simulation
sys.path.insert(0, sys.argv[1])
from bench_csph import count_pairs
t_import = time.perf_counter() - t0
opts = json.loads(sys.argv[2])
over = {"numerics.dx": opts["dx"], "run.duration": opts["tf"], "run.threads": opts["threads"],
        "output.snapshot_interval": 0.0, "output.surface_interval": 0.0}
if opts["variant"] == "wendland":
    over.update({"numerics.kernel": "wendland", "numerics.smoothing_ratio": opts["hdx"]})
if opts["sound_speed_factor"]:
    over["numerics.sound_speed_factor"] = opts["sound_speed_factor"]
cfg = sloshsph.load_config("dambreak", overrides=over)
# warm-up: load the cached kernels (or compile them) outside the timing
t0 = time.perf_counter()
warm = Simulation.from_config(cfg.with_overrides({"numerics.dx": 0.2}))
warm.step(1e6); warm.step(1e6)
t_warm = time.perf_counter() - t0
t0 = time.perf_counter()
sim = Simulation.from_config(cfg)
t_build = time.perf_counter() - t0
n_rhs = [0]
rates = sim.model.scheme.rates
def counted(*a, **k):
    n_rhs[0] += 1
    return rates(*a, **k)
sim.model.scheme.rates = counted
t0 = time.perf_counter()
sim.run_until(sim.derived.duration)
wall = time.perf_counter() - t0
nbh = sim.model.scheme.last
pairs, tests = count_pairs(nbh.n_fluid, nbh.x[:nbh.n_total], nbh.y[:nbh.n_total],
                           sim.model.scheme.support)
import numba
print(json.dumps(dict(code="ours-" + opts["variant"], n_fluid=int(sim.state.n),
    n_ghost_end=int(nbh.n_total - nbh.n_fluid), dx=sim.derived.dx, h0=sim.derived.h,
    c0=sim.derived.c0, kernel=cfg.numerics.kernel, steps=sim.steps, acc_evals=n_rhs[0],
    t_final=sim.t, wall_s=wall, setup_s=t_import + t_warm + t_build, import_s=t_import,
    mean_neighbours=float(pairs.mean()), threads=numba.get_num_threads(),
    reflected=sim.diagnostics.reflected,
    front=float(sim.state.x[sim.state.y < 2 * sim.derived.dx].max() + 0.5 * sim.derived.dx))))
"""


def run_ours(variant, args) -> dict:
    env = dict(os.environ, OMP_NUM_THREADS=str(args.threads), NUMBA_NUM_THREADS=str(args.threads))
    opts = dict(dx=args.dx, tf=args.tf, threads=args.threads, variant=variant, hdx=args.hdx,
                sound_speed_factor=(PYSPH_C0 / (2 * math.sqrt(9.81 * 2.0))) if args.match_c0 else None)
    py = args.python or sys.executable
    r = subprocess.run([py, "-c", OURS_SNIPPET, str(HERE), json.dumps(opts)], env=env,
                       capture_output=True, text=True, cwd=ROOT)
    if r.returncode != 0:
        raise RuntimeError(f"our run failed:\n{r.stderr[-4000:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def run_pysph(args) -> dict:
    env = dict(os.environ, OMP_NUM_THREADS=str(args.threads))
    # as sloshsph does for itself: spinning OpenMP workers stall on a shared machine
    env.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    cmd = [str(VPY), str(DRIVER), "--dx", repr(args.dx), "--tf", repr(args.tf),
           "--hdx", repr(args.hdx)]
    if args.threads > 1:
        cmd.append("--openmp")
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=HERE)
    if r.returncode != 0:
        raise RuntimeError(f"PySPH run failed:\n{r.stdout[-2000:]}\n{r.stderr[-4000:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


# ----------------------------------------------------------------------------- report


def koshizuka_oka_front(t: float, a: float = 1.0) -> float:
    """The experiment's surge front (m from the wall behind the column) at time t,
    interpolated in tests/data/dam_break_koshizuka_oka.csv (Z(T), T = t sqrt(2g/a))."""
    import numpy as np

    d = np.loadtxt(ROOT / "tests" / "data" / "dam_break_koshizuka_oka.csv", delimiter=",",
                   comments="#", skiprows=4)
    return float(a * np.interp(t * math.sqrt(2 * 9.81 / a), d[:, 0], d[:, 1]))


def summarise(runs):
    walls = [r["wall_s"] for r in runs]
    tp = [r["n_fluid"] * r["acc_evals"] / r["wall_s"] for r in runs]
    r0 = runs[0]
    return dict(code=r0["code"], n_fluid=r0["n_fluid"], steps=r0["steps"], acc_evals=r0["acc_evals"],
                t_final=r0["t_final"], wall_s=statistics.median(walls), wall_min=min(walls),
                wall_max=max(walls), throughput=statistics.median(tp),
                steps_per_s=r0["steps"] / statistics.median(walls),
                mean_neighbours=r0["mean_neighbours"], setup_first=r0["setup_s"],
                setup_last=runs[-1]["setup_s"], evals_per_step=r0["acc_evals"] / max(r0["steps"], 1),
                front=r0.get("front", float("nan")))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dx", type=float, default=0.05, help="particle spacing, m (default 0.05)")
    ap.add_argument("--tf", type=float, default=0.2, help="physical end time, s (default 0.2)")
    ap.add_argument("--hdx", type=float, default=1.3,
                    help="h/dx for PySPH and ours-wendland (default 1.3, the example's)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--threads", type=int, default=1, help="threads for both (default 1)")
    ap.add_argument("--variants", default="wendland,gaussian",
                    help="our variants, comma separated: wendland (matched neighbours), gaussian (case default)")
    ap.add_argument("--match-c0", action="store_true", help="give ours PySPH's sound speed 10 sqrt(2gH)")
    ap.add_argument("--pysph-version", default=None, help="pin the PySPH version to install")
    ap.add_argument("--python", default=None, help="python of the sloshsph environment (default: this one)")
    args = ap.parse_args(argv)
    variants = [v for v in args.variants.split(",") if v]

    ensure_pysph(args.pysph_version)
    print(f"dam break, dx = {args.dx} m, tf = {args.tf} s, {args.threads} thread(s), "
          f"{args.repeats} alternating repeats; ours: {', '.join(variants)}")
    print(f"note: PySPH's dam_break_2d fixes h = 1.3*0.03 m and m = rho0*0.03^2 at module level; "
          f"they are reset here to h = {args.hdx}*dx = {args.hdx * args.dx:.4g} m and "
          f"m = rho0*dx^2 = {1000 * args.dx ** 2:.4g} kg/m on fluid and boundary particles")
    if os.getloadavg()[0] > 0.5:
        print(f"note: load average {os.getloadavg()[0]:.2f}: other work is running, timings include contention")
    runs = {}
    for k in range(args.repeats):
        for which in [*variants, "pysph"]:
            r = run_pysph(args) if which == "pysph" else run_ours(which, args)
            runs.setdefault(r["code"], []).append(r)
            tp = r["n_fluid"] * r["acc_evals"] / r["wall_s"]
            print(f"  [{k + 1}/{args.repeats}] {r['code']:>14}: {r['n_fluid']} fluid, {r['steps']} steps, "
                  f"{r['acc_evals']} evals, t = {r['t_final']:.4g} s in {r['wall_s']:.3f} s "
                  f"(setup {r['setup_s']:.1f} s), {tp:.3g} particle-evals/s, "
                  f"{r['mean_neighbours']:.1f} neighbours", flush=True)
    p = runs["pysph"][0]
    print(f"\nPySPH {p['pysph_version']}: {p['n_fluid']} fluid + {p['n_boundary']} boundary particles "
          f"(the boundary particles are evaluated too and not counted), kernel {p['kernel']}, "
          f"{p['integrator']}, h = {p['h0']:.4g} m (mean h at tf {p['h_mean_end']:.4g}), "
          f"c0 = {PYSPH_C0:.1f} m/s")
    for v in variants:
        o = runs[f"ours-{v}"][0]
        print(f"ours-{v}: {o['n_fluid']} fluid (+{o['n_ghost_end']} ghosts at tf, not counted), "
              f"kernel {o['kernel']}, h = {o['h0']:.4g} m, c0 = {o['c0']:.1f} m/s, "
              f"{o['threads']} numba thread(s), RK4")
    sp = summarise(runs["pysph"])
    rows = [summarise(runs[f"ours-{v}"]) for v in variants] + [sp]
    ko = koshizuka_oka_front(args.tf)
    print(f"\nsurge front at tf (furthest fluid particle below 2 dx + dx/2, m from the wall "
          f"behind the column); Koshizuka & Oka (1996): {ko:.3f} m")
    print("\n| code | fluid particles | steps to tf | evals/step | wall s to tf (median, min-max) "
          "| particle-evals/s | steps/s | mean neighbours | throughput ours/PySPH | time PySPH/ours "
          "| front at tf (m) | front / experiment |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for s in rows:
        ratio_tp = s["throughput"] / sp["throughput"]
        ratio_t = sp["wall_s"] / s["wall_s"]
        print(f"| {s['code']} | {s['n_fluid']} | {s['steps']} | {s['evals_per_step']:.0f} "
              f"| {s['wall_s']:.3f} ({s['wall_min']:.3f}-{s['wall_max']:.3f}) | {s['throughput']:.3g} "
              f"| {s['steps_per_s']:.1f} | {s['mean_neighbours']:.1f} "
              f"| {ratio_tp:.2f} | {ratio_t:.2f} | {s['front']:.3f} | {s['front'] / ko:.3f} |")
    print("\nset-up (import, warm-up/code generation, particles), first and last repeat: "
          + "; ".join(f"{s['code']} {s['setup_first']:.1f}/{s['setup_last']:.1f} s" for s in rows))
    print("throughput = fluid particles x RHS evaluations / wall s of the time loop; "
          "time PySPH/ours > 1: ours reaches tf sooner")
    return 0


if __name__ == "__main__":
    sys.exit(main())
