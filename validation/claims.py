"""The paper's claims (issue #4, point 5), checked on our runs and written down.

    python validation/claims.py [--ppd 8] [--periods 6] [--rao sweeps/rao-h0.06-a0.03]

Runs C47, C48 and Ccc (Table 1 of the paper) into validation/out/claims_<case>/, computes
their metrics with ``sloshsph.analysis.run_metrics`` and, when a ``sloshsph rao`` sweep
folder is given, reads its summary table for the response curve. Writes
validation/claims.md (the table quoted in the README) and validation/claims.json.

The claims (paper, section 3): the response near resonance peaks at about twice the fill
depth and drops abruptly above about 1.4 omega1; C48's eta1 shows four peaks per period
and C47's three; C47 develops a breaking bore before mid-tank; the bore celerity lies
between sqrt(gH) and 2 sqrt(gH); Ccc's run-up peaks about T/6 after the impact.
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
OUT = HERE / "out"
CASES = ("C47", "C48", "Ccc")


def _run(case, ppd, periods):
    import sloshsph

    cfg = sloshsph.load_config(case, overrides={"numerics.particles_per_depth": ppd,
                                                "run.periods": periods, "run.threads": 1,
                                                "output.snapshot_interval": 0.02})
    t0 = time.perf_counter()
    run = sloshsph.run(cfg, out=OUT / f"claims_{case}", overwrite=True, quiet=True)
    return case, str(run.path), time.perf_counter() - t0


def _probe(m, x):
    return min(m["probes"], key=lambda p: abs(p["x_m"] - x))


def _finite(values):
    return [v for v in values if v is not None and np.isfinite(v)]


def case_rows(metrics):
    rows = []
    for case in ("C48", "C47"):
        m = metrics[case]
        p = _probe(m, 0.01)
        want = 4 if case == "C48" else 3
        per = ", ".join("-" if v is None else f"{v:g}" for v in p["peaks_per_period"])
        rows.append((f"{case}: peaks per period of eta1 (1 cm from the left wall)",
                     f"{p['peaks_mode']} (mean {p['peaks_mean']:.2f} over periods "
                     f"{p['peaks_periods']}; per period {per}; steady: {p['steady']})", f"{want}"))
    m = metrics["C47"]
    b = m["breaking"]
    rows.append(("C47: breaking (overturning surface) detected, periods with breaking",
                 f"{sum(bool(v) for v in b['per_period'])} of {len(b['per_period'])}",
                 "a breaking bore before mid-tank"))
    for case in ("C47", "C48", "Ccc"):
        c = metrics[case]["celerity"]
        rows.append((f"{case}: bore celerity c/sqrt(gH)",
                     f"{c.get('c_over_sqrt_gH', float('nan')):.2f} ({len(c.get('fronts', []))} fronts)",
                     "between 1 and 2"))
    r = metrics["Ccc"]["runup"]
    for side in ("left", "right"):
        d = _finite(r[side]["delay_over_T"])
        mx = _finite(r[side]["max_over_H"])
        rows.append((f"Ccc: run-up delay after the impact, {side} wall (T)",
                     f"{np.mean(d):.3f} (per period {', '.join(f'{v:.2f}' for v in d)}); "
                     f"run-up max {np.mean(mx):.2f} H" if d else "no impact found", "about 1/6 = 0.167"))
    return rows


def rao_rows(folder):
    rows = []
    table = Path(folder) / "summary.csv"
    if not table.is_file():
        return rows, None
    with table.open() as f:
        members = [r for r in csv.DictReader(f) if r.get("status") == "completed"]
    key = next((k for k in members[0] if k.startswith("eta_max_mean_x0.05")), None) if members else None
    pts = []
    for r in members:
        try:
            pts.append((float(r["frequency_ratio"]), float(r[key]) / (float(r["depth_ratio"]) * float(r["tank_length"]))))
        except (KeyError, TypeError, ValueError):
            continue
    pts.sort()
    if not pts:
        return rows, None
    peak = max(pts, key=lambda p: p[1])
    rows.append(("response at 5 cm: peak mean max eta/H and where (omega/omega1)",
                 f"{peak[1]:.2f} at {peak[0]:.2f}", "about 2 near resonance"))
    rows.append(("response at 5 cm: mean max eta/H by omega/omega1",
                 ", ".join(f"{w:.2f}: {v:.2f}" for w, v in pts), "abrupt drop above about 1.4"))
    return rows, pts


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ppd", type=int, default=8, help="particles per depth (default 8)")
    ap.add_argument("--periods", type=float, default=6, help="forcing periods (default 6)")
    ap.add_argument("--rao", help="folder of a `sloshsph rao` sweep to read the response curve from")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--reuse", action="store_true", help="use existing run folders, run nothing")
    args = ap.parse_args(argv)

    import sloshsph
    from sloshsph.analysis import run_metrics

    t0 = time.perf_counter()
    walls = {}
    if not args.reuse:
        with ProcessPoolExecutor(args.workers) as pool:
            for case, path, wall in pool.map(_run, CASES, [args.ppd] * 3, [args.periods] * 3):
                walls[case] = wall
                print(f"{case}: {wall:.0f} s", flush=True)
    metrics = {c: run_metrics(sloshsph.open_run(OUT / f"claims_{c}")) for c in CASES}
    rows = case_rows(metrics)
    rrows, pts = rao_rows(args.rao) if args.rao else ([], None)
    rows += rrows
    cmd = f"python validation/claims.py --ppd {args.ppd} --periods {args.periods:g}" + (
        f" --rao {args.rao}" if args.rao else "")
    lines = ["| claim (paper) | measured | paper |", "|---|---|---|"]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in rows]
    text = (f"Measured with `{cmd}` ({args.ppd} particles per depth, {args.periods:g} periods; "
            f"metrics over the steady periods, see sloshsph.analysis).\n\n" + "\n".join(lines) + "\n")
    (HERE / "claims.md").write_text(text)
    (HERE / "claims.json").write_text(json.dumps({"metrics": metrics, "rao": pts, "wall_s": walls},
                                                 indent=1, default=str))
    print(text)
    print(f"total {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
