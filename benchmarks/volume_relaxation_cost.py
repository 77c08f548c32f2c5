"""What the volume relaxation (docs/method.md M10b) costs per step (a script, not a test).

    .venv/bin/python benchmarks/volume_relaxation_cost.py [--ppd 12] [--steps 40] [--repeats 3]

C47's tank at ``--ppd`` particles per depth, one thread, the default numerics otherwise.
Three variants, alternating in one process so that the noise of a shared machine falls on
each alike:

* ``off``: ``numerics.volume_relaxation = 0``;
* ``on``: the default, M10b's mismatch taken from the step's first evaluation;
* ``own pass``: the default plus the separate pass 1 on the step's end state that M10b
  used before (neighbourhood, moments with the surface indicator, the two mismatch
  loops), its result discarded: the cost of the earlier form.

Each variant takes ``--steps`` steps after 10 untimed ones (compilation, first build),
``--repeats`` times; the median ms per step and the ratio to ``off`` are printed.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

from sloshsph.config import load_config  # noqa: E402  (after the thread count)
from sloshsph.model import Model  # noqa: E402


def build(ppd: int, variant: str) -> Model:
    over = {"numerics.particles_per_depth": ppd}
    if variant == "off":
        over["numerics.volume_relaxation"] = 0.0
    model = Model(load_config("C47", overrides=over))
    if variant == "own pass":
        step = model.step

        def step_with_own_pass(t_limit, _step=step, m=model):
            _step(t_limit)
            s = m.state
            m.scheme.log_concentration(s.x, s.y, s.u, s.v, s.logj, m.motion.frame(m.t))

        model.step = step_with_own_pass
    return model


def ms_per_step(model: Model, steps: int) -> float:
    start = time.perf_counter()
    for _ in range(steps):
        model.step(1e9)
    return 1e3 * (time.perf_counter() - start) / steps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ppd", type=int, default=12)
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    variants = ("off", "on", "own pass")
    models = {v: build(args.ppd, v) for v in variants}
    for m in models.values():
        ms_per_step(m, 10)
    times = {v: [] for v in variants}
    for _ in range(args.repeats):
        for v in variants:
            times[v].append(ms_per_step(models[v], args.steps))
    n = models["off"].state.n
    print(f"C47, {args.ppd} per depth ({n} fluid particles), one thread, "
          f"{args.repeats} x {args.steps} steps per variant, alternating")
    base = statistics.median(times["off"])
    print("| volume relaxation | ms per step (median) | runs | against off |")
    print("|---|---|---|---|")
    for v in variants:
        med = statistics.median(times[v])
        runs = ", ".join(f"{t:.1f}" for t in times[v])
        print(f"| {v} | {med:.2f} | {runs} | {med / base:.3f} |")


if __name__ == "__main__":
    main()
