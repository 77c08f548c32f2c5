"""Depth-averaged sweeps through the command line: the response curve and the occurrence
diagram (issue 13, point 3; README, "Depth-averaged sweeps").

    PYTHONPATH=src python benchmarks/depth_sweeps.py rao [--scheme sgn] [--ratios 0.8:1.8:41]
    PYTHONPATH=src python benchmarks/depth_sweeps.py occurrence [--scheme swe] \
        [--depth-ratios 0.03:0.15:15] [--ratios 0.8:1.8:41]

Each runs ``sloshsph rao`` as a fresh process into a temporary folder (``--out`` keeps it),
exactly as a user would, its dask LocalCluster included, and prints the wall time, the
CPU time of the command and every process it started (its dask workers), the members'
own loop time (the sum of summary.csv's wall_time_s) and the load average before and
after: the development machine has 2 cores shared with other jobs, so the wall time grows
with the load, the CPU time much less. Not a test: it reports, it asserts nothing.
"""

from __future__ import annotations

import argparse
import csv
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def run_rao(args: list[str], out: Path) -> dict:
    env = dict(os.environ, NUMBA_NUM_THREADS=os.environ.get("NUMBA_NUM_THREADS", "1"))
    cmd = [sys.executable, "-m", "sloshsph.cli", "rao", "--quiet", "--out", str(out), *args]
    load0 = os.getloadavg()[0]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    with open(out / "summary.csv", newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    loops = sum(float(r["wall_time_s"] or 0.0) for r in rows)
    completed = sum(r["status"] == "completed" for r in rows)
    regimes: dict[str, int] = {}
    for r in rows:
        regimes[r["regime"] or "-"] = regimes.get(r["regime"] or "-", 0) + 1
    return dict(status=done.returncode, wall=wall, cpu=cpu, members=len(rows),
                completed=completed, loops=loops, load0=load0, load1=os.getloadavg()[0],
                regimes=regimes, stderr=done.stderr[-2000:])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=("rao", "occurrence"))
    ap.add_argument("--scheme", default=None, help="swe or sgn (default: sgn for rao, swe "
                                                   "for occurrence, the issue's commands)")
    ap.add_argument("--ratios", default="0.8:1.8:41")
    ap.add_argument("--depth-ratios", default="0.03:0.15:15")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--out", default=None, help="keep the sweep folder here")
    args = ap.parse_args()
    scheme = args.scheme or ("sgn" if args.what == "rao" else "swe")
    rao_args = ["--ratios", args.ratios, "--set", f'numerics.scheme="{scheme}"']
    if args.what == "occurrence":
        rao_args += ["--depth-ratios", args.depth_ratios]
    for item in args.set:
        rao_args += ["--set", item]
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(args.out) if args.out else Path(tmp) / "sweep"
        r = run_rao(rao_args, out)
    print(f"sloshsph rao {' '.join(rao_args)}")
    print(f"  exit {r['status']}; {r['completed']} of {r['members']} members completed; "
          f"regimes {r['regimes']}")
    print(f"  wall {r['wall']:.1f} s; CPU {r['cpu']:.1f} s (the command and its workers, "
          f"{os.cpu_count()} cores); members' loops {r['loops']:.1f} s summed; load average "
          f"{r['load0']:.1f} before, {r['load1']:.1f} after")
    if r["status"] != 0:
        print(r["stderr"])


if __name__ == "__main__":
    main()
