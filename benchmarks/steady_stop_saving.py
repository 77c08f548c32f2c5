"""What run.stop_when_steady saves over a sweep (issue 12): a script, not a test.

    python benchmarks/steady_stop_saving.py FULL STEADY

FULL and STEADY are two folders of the same sweep (e.g. ``sloshsph rao`` run once with
``--set run.stop_when_steady=false --out FULL`` and once with its defaults, ``--out
STEADY``). For each member present in both it prints the periods simulated, the steps and
the wall time of each, where the steady one stopped, and whether the two mean maxima at
the stop's probes agree (the stopped run is a prefix of the full one, so they differ only
by the periods the full run adds). Reads the run folders only (summary.json, config.toml,
probes.nc).
"""

from __future__ import annotations

import argparse
import math
import tomllib
from pathlib import Path

import sloshsph
from sloshsph.analysis import member_metrics


def _periods(handle) -> float:
    derived = tomllib.loads(handle.config_text)["derived"]
    return handle.summary["simulated_time_s"] / derived["period"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("full", type=Path)
    parser.add_argument("steady", type=Path)
    args = parser.parse_args()
    names = sorted(p.name for p in args.full.iterdir() if (p / "summary.json").is_file()
                   and (args.steady / p.name / "summary.json").is_file())
    print("| member | periods full | periods steady | stopped at | steps full | steps steady "
          "| wall full (s) | wall steady (s) | mean max 5 cm full / steady (m) |")
    print("|---|---|---|---|---|---|---|---|---|")
    totals = dict(pf=0.0, ps=0.0, sf=0, ss=0, wf=0.0, ws=0.0)
    for name in names:
        full, steady = sloshsph.open_run(args.full / name), sloshsph.open_run(args.steady / name)
        if full.status != "completed" or steady.status != "completed":
            print(f"| {name} | {full.status} | {steady.status} | | | | | | |")
            continue
        pf, ps = _periods(full), _periods(steady)
        sf, ss = full.summary["steps"], steady.summary["steps"]
        wf, ws = full.summary["wall_time_s"], steady.summary["wall_time_s"]
        stop = steady.summary.get("stopped_steady")
        where = f"period {stop['period']}" if stop else "not steady"
        mf = member_metrics(full).get("eta_max_mean_x0.05", math.nan)
        ms = member_metrics(steady).get("eta_max_mean_x0.05", math.nan)
        print(f"| {name} | {pf:.2f} | {ps:.2f} | {where} | {sf} | {ss} | {wf:.0f} | {ws:.0f} "
              f"| {mf:.4f} / {ms:.4f} |")
        for key, value in (("pf", pf), ("ps", ps), ("sf", sf), ("ss", ss), ("wf", wf), ("ws", ws)):
            totals[key] += value
    t = totals
    if t["pf"]:
        print(f"| **total** | {t['pf']:.2f} | {t['ps']:.2f} | | {t['sf']} | {t['ss']} "
              f"| {t['wf']:.0f} | {t['ws']:.0f} | |")
        print(f"\nsaved: {t['pf'] - t['ps']:.2f} of {t['pf']:.2f} periods "
              f"({100 * (1 - t['ps'] / t['pf']):.0f} %), {t['sf'] - t['ss']} of {t['sf']} steps "
              f"({100 * (1 - t['ss'] / t['sf']):.0f} %), {t['wf'] - t['ws']:.0f} of {t['wf']:.0f} "
              f"member wall seconds ({100 * (1 - t['ws'] / t['wf']):.0f} %)")


if __name__ == "__main__":
    main()
