"""The host's cost of a device pool's rendezvous (gpu/pool.py), without a GPU: members in
threads stepping together through a batch that does nothing, so what is timed is the
pool's own work per batch step (the lock, the condition's waits and wake-ups, the
threads' turns), the floor under a batched ensemble's step on any GPU. A figure, not a
test.

    PYTHONPATH=src python benchmarks/pool_overhead.py [--members 1,4,16] [--steps 2000]

Prints, per member count, the wall time per batch step and per member-step.
"""

from __future__ import annotations

import argparse
import threading
import time

from sloshsph.gpu.pool import DevicePool


class Model:
    def __init__(self):
        self.t, self._slot = 0.0, 0


class NoBatch:
    """A batch whose step costs nothing: each member lands on its t_limit."""

    def __init__(self, models):
        self.models = list(models)

    def step(self, t_limits):
        return list(t_limits)


def batch_steps(members: int, steps: int) -> float:
    """Wall seconds per batch step of ``members`` threads stepping ``steps`` times (their
    start and joining included: a member holds the pool's turn but while it waits for a
    step, so no barrier can line them up inside it)."""
    pool = DevicePool(members, build=NoBatch, key=lambda m: 0)

    def member():
        with pool.member():
            model = Model()
            pool.join(model)
            for k in range(steps):
                model.t = pool.step(model, (k + 1) * 1e-3)

    threads = [threading.Thread(target=member, daemon=True) for _ in range(members)]
    start = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return (time.perf_counter() - start) / steps


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--members", default="1,4,16")
    p.add_argument("--steps", type=int, default=2000)
    args = p.parse_args()
    print("| members | us per batch step | us per member-step |")
    print("|---|---|---|")
    for n in (int(x) for x in args.members.split(",")):
        per = batch_steps(n, args.steps)
        print(f"| {n} | {1e6 * per:.0f} | {1e6 * per / n:.0f} |", flush=True)


if __name__ == "__main__":
    main()
