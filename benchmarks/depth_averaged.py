"""C47 with the depth-averaged schemes: wall time of 20 forcing periods through
``sloshsph.run`` (a complete run folder: probes.nc, surface.nc, checkpoint, summary),
and with ``--cells`` a resolution study of the wall probes (README, "Depth-averaged
models"; docs/method.md §DV).

    PYTHONPATH=src NUMBA_NUM_THREADS=1 python benchmarks/depth_averaged.py [--scheme swe]
    PYTHONPATH=src NUMBA_NUM_THREADS=1 python benchmarks/depth_averaged.py --cells 100,200,400,800

The figure printed is summary.json's wall_time_s (the loop, outputs and checkpoints; the
compiled kernels are cached by a warm-up run first), with the process's CPU time and the
load average beside it: on a shared machine the wall time grows with the other jobs, the
CPU time much less. Not a test: it reports, it asserts nothing.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

import sloshsph


def run_c47(scheme: str, cells: int, periods: float, folder: Path):
    cfg = sloshsph.load_config("C47", {"numerics.scheme": scheme, "numerics.cells": cells,
                                       "run.periods": periods})
    start, cpu = time.perf_counter(), time.process_time()
    run = sloshsph.run(cfg, out=folder, overwrite=True, quiet=True)
    return run, time.perf_counter() - start, time.process_time() - cpu


def wall_maxima(run, periods_kept: int = 5) -> tuple[float, float]:
    """Mean over the last ``periods_kept`` periods of the per-period maxima of eta/H at
    the probes nearest the left and right walls."""
    p = run.probes
    t = p.time.values
    period = float(p.attrs["period"])
    depth = float(p.attrs["fill_depth"])
    eta = p.eta.values
    out = []
    for k in (0, eta.shape[0] - 1):
        maxima = []
        n = int(t[-1] / period + 1e-9)
        for j in range(n - periods_kept, n):
            sel = (t >= j * period) & (t < (j + 1) * period)
            maxima.append(eta[k, sel].max())
        out.append(float(np.mean(maxima)) / depth)
    return out[0], out[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scheme", default="swe", choices=("swe", "sgn"))
    ap.add_argument("--periods", type=float, default=20.0)
    ap.add_argument("--cells", default="", help="comma list: a resolution study instead")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        run_c47(args.scheme, 400, 0.2, tmp / "warm")  # compile (cached) and warm up
        if not args.cells:
            run, outer, cpu = run_c47(args.scheme, 400, args.periods, tmp / "c47")
            s = run.summary
            load = os.getloadavg()[0]
            print(f"C47 {args.scheme}, {s['n_cells']} cells, {args.periods:g} periods "
                  f"({s['simulated_time_s']:.2f} s simulated): {s['steps']} steps, wall "
                  f"{s['wall_time_s']:.2f} s in the loop ({outer:.2f} s with set-up and "
                  f"closing; CPU time of this process {cpu:.2f} s; load average {load:.1f} "
                  f"on {os.cpu_count()} cores), mass error "
                  f"{s['diagnostics']['mass_error']:.1e}")
            return
        print("cells  steps   wall_s  left_max/H  right_max/H")
        for cells in (int(c) for c in args.cells.split(",")):
            run, _, _ = run_c47(args.scheme, cells, args.periods, tmp / f"c{cells}")
            left, right = wall_maxima(run)
            print(f"{cells:5d} {run.summary['steps']:7d} {run.summary['wall_time_s']:7.2f} "
                  f"{left:11.4f} {right:12.4f}")


if __name__ == "__main__":
    main()
