"""The checks a kernel with fewer neighbours must pass before it becomes the default
(issue 10, point 2): a script, not a test.

    python validation/kernel_check.py                        # every candidate, every check
    python validation/kernel_check.py --only wend15_C1.5 --checks free_decay_shallow

For each candidate numerics (``CANDIDATES``: the current default and the Pareto-best of
the accuracy-per-cost study, README "Performance") it measures, one thread each:

* ``free_decay``: the suite's standing wave (L = 1, H = 0.25, a = 0.1 H, 10 per depth)
  over 10 first-mode periods: period error against 2 pi/omega1 and the amplitude of each
  period (fraction of a); too few neighbours over-damp gravity waves (Colagrossi et al.
  2013), which is what this row shows;
* ``free_decay_shallow``: the same at C47's depth ratio (L = 1, H = 0.06, a = 0.1 H, 10
  per depth), 10 periods. Not a linear check (not in the default list): at this depth
  a = 0.1 H has an Ursell number a/H / (kH)^2 = 2.8, the wave steepens into a bore and
  its zero-crossing period and range are not the first mode's (the Gaussian read -19 %
  and ranges growing to 1.14 a); a linear amplitude there is below the particle spacing;
* ``still``: C47's tank at rest, 8 per depth, 20 of C47's periods: max |eta| / dx at the
  probes, the density range and the fraction of particles in MLS set A (the condition
  numbers of §C6: a kernel with fewer neighbours has worse-conditioned moment matrices);
* ``linear_sway``: the suite's linear sway (L = 1, H = 0.5, A = 0.02 m, 0.7 omega1, 16 per
  depth, 3 periods): RMS of eta - linear theory at 5 cm over its peak;
* ``long_bore``: bouscasse2013 at 4 per depth over 8 periods (the CI long-run test's
  settings): per-period maxima from window 3 against their median, the phase, and wall
  crossings.

Writes validation/out/kernel_check/<candidate>.json and prints a table.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
OUT = HERE / "out" / "kernel_check"

CANDIDATES = {
    "gauss133_C2.0": {"numerics.kernel": "gaussian", "numerics.smoothing_ratio": 1.33,
                      "numerics.courant": 2.0},
    "wend15_C1.5": {"numerics.kernel": "wendland", "numerics.smoothing_ratio": 1.5,
                    "numerics.courant": 1.5},
}
CHECKS = ("free_decay", "still", "linear_sway", "long_bore")
EXTRA_CHECKS = ("free_decay_shallow",)


def _simulate(case, overrides, t_end, probes_x, interval):
    sys.path.insert(0, str(HERE.parent / "tests"))
    from simruns import simulate

    return simulate(case, {**overrides, "run.threads": 1}, t_end, probes_x, interval)


def _period_amplitudes(t, eta, period):
    """Half the range of eta in each whole period."""
    out = []
    k = 0
    while (k + 1) * period <= t[-1] + 1e-9:
        w = (t >= k * period) & (t < (k + 1) * period)
        out.append(0.5 * float(eta[w].max() - eta[w].min()))
        k += 1
    return out


def free_decay(num, depth):
    sys.path.insert(0, str(HERE.parent / "tests"))
    from simruns import zero_crossing_period
    from sloshsph.theory import natural_frequency

    L, a = 1.0, 0.1 * depth
    T1 = 2 * np.pi / natural_frequency(1, L, depth)
    ov = {**num, "tank.length": L, "tank.fill_depth": depth, "tank.height": 0.6,
          "motion.kind": "none", "initial.standing_wave_amplitude": a,
          "numerics.particles_per_depth": 10, "probes.x": [0.02]}
    sim, rec = _simulate("still", ov, 10.0 * T1, [0.02], 0.005)
    t, eta, _, _ = rec.arrays()
    amps = _period_amplitudes(t, eta[:, 0], T1)
    return {"period_error": zero_crossing_period(t, eta[:, 0])[0] / T1 - 1,
            "amplitude_per_period_over_a": [x / a for x in amps],
            "set_a_fraction": sim.diagnostics.set_a_fraction, "steps": sim.steps}


def still(num):
    ov = {**num, "motion.kind": "none", "numerics.particles_per_depth": 8,
          "probes.x": [0.05, 0.5, 0.95]}
    sim, rec = _simulate("C47", ov, 20 * 2.6222, [0.05, 0.5, 0.95], 0.02)
    t, eta, _, _ = rec.arrays()
    d = sim.diagnostics
    return {"max_abs_eta_over_dx": float(np.nanmax(np.abs(eta)) / sim.derived.dx),
            "density_min": d.rho_min, "density_max": d.rho_max,
            "set_a_fraction": d.set_a_fraction, "steps": sim.steps}


def linear_sway(num):
    from sloshsph.theory import linear_sway_elevation, natural_frequency

    L, H, A = 1.0, 0.5, 0.02
    w = 0.7 * natural_frequency(1, L, H)
    ov = {**num, "tank.length": L, "tank.fill_depth": H, "tank.height": 1.1,
          "motion.amplitude": A, "motion.frequency_ratio": 0.7,
          "numerics.particles_per_depth": 16, "probes.x": [0.05]}
    sim, rec = _simulate("C47", ov, 3 * 2 * np.pi / w, [0.05], 0.01)
    t, eta, _, _ = rec.arrays()
    ref = linear_sway_elevation(0.05, t, L, H, A, w)
    return {"rms_over_peak": float(np.sqrt(np.mean((eta[:, 0] - ref) ** 2)) / np.max(np.abs(ref))),
            "steps": sim.steps}


def long_bore(num):
    sys.path.insert(0, str(HERE))
    import long_bore as lb

    args = ["bouscasse2013", "--ppd", "4", "--periods", "8", "--threads", "1"]
    for k, v in num.items():
        args += ["--set", f"{k}={json.dumps(v)}"]  # TOML values: strings quoted
    r = lb.main(args)
    return {k: r[k] for k in ("steadiness", "crossings", "maxima", "phases", "max_u_over_c0",
                              "density", "steps", "failure")}


def check(name, what):
    num = CANDIDATES[name]
    t0 = time.perf_counter()
    if what == "free_decay":
        res = free_decay(num, 0.25)
    elif what == "free_decay_shallow":
        res = free_decay(num, 0.06)
    else:
        res = {"still": still, "linear_sway": linear_sway, "long_bore": long_bore}[what](num)
    res["wall_s"] = time.perf_counter() - t0
    return name, what, res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", help="comma-separated candidate names")
    ap.add_argument("--checks", help="comma-separated checks, of: " + ", ".join(CHECKS + EXTRA_CHECKS))
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    names = args.only.split(",") if args.only else list(CANDIDATES)
    checks = args.checks.split(",") if args.checks else list(CHECKS)
    OUT.mkdir(parents=True, exist_ok=True)
    results = {n: (json.loads((OUT / f"{n}.json").read_text()) if (OUT / f"{n}.json").is_file()
                   else {}) for n in names}
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        futs = [pool.submit(check, n, c) for c in checks for n in names]
        for f in futs:
            n, c, r = f.result()
            results[n][c] = r
            (OUT / f"{n}.json").write_text(json.dumps(results[n], indent=2, default=float))
            print(f"{n} {c}: {json.dumps(r, default=float)[:400]}", flush=True)
    return results


if __name__ == "__main__":
    main()
