"""Compile every CUDA kernel of the GPU path to PTX without a GPU (`make gpu-compile`).

numba's CUDA simulator (the tests' way of running the kernels without a GPU) executes them
as Python and checks no types; a kernel the real compiler rejects would first show on a
GPU machine. This script closes that gap where there is no GPU, in two phases:

1. a child process runs a small tank through the CUDA path in the simulator
   (NUMBA_ENABLE_CUDASIM=1: one step of sway and of roll, the measurements and the
   watchdog's checks, a batch of two members) and records the argument types of every
   kernel launch;
2. this process compiles each kernel for those types with numba-cuda's real compiler
   (NVVM) to PTX for compute capability ``--cc`` (default 9.0, the H100 and H200), the
   device functions they call included.

It needs numba-cuda and NVVM (`pip install "numba-cuda[cu12]"`, as `make gpu-compile`
does in a venv of its own), no driver and no device. Prints one line per kernel and exits
1 if any fails to compile. What it cannot check: the launches themselves, memory, timing,
and nothing it does not see launched in the simulator run.
"""

from __future__ import annotations

import argparse
import importlib
import os
import pickle
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: a small tank whose particles all lie within a support of a wall (lid ghosts included)
SMALL = {"tank.length": 0.2, "tank.height": 0.1, "tank.fill_depth": 0.06,
         "numerics.particles_per_depth": 4, "initial.standing_wave_amplitude": 0.01,
         "probes.x": [0.05, 0.15], "run.threads": 1, "run.device": "cuda"}
MOTIONS = {"sway": {"motion.kind": "sway", "motion.amplitude": 0.01},
           "roll": {"motion.kind": "roll", "motion.amplitude_deg": 4.0}}


def parse(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cc", default="9.0", help="compute capability, e.g. 9.0 or 8.0")
    p.add_argument("--record", metavar="FILE", help=argparse.SUPPRESS)  # phase 1's output
    return p.parse_args(argv)


def record(path: str) -> None:
    """Phase 1, in the simulator: {(module, kernel name): {argument types}} into ``path``."""
    import numba
    import numpy as np
    from numba.cuda.simulator import kernel as simulated
    from numba.cuda.simulator.cudadrv.devicearray import FakeCUDAArray

    from sloshsph.config import load_config
    from sloshsph.gpu.batch import CudaBatch
    from sloshsph.gpu.model import CudaModel

    def typeof(a):
        if isinstance(a, FakeCUDAArray):
            return numba.typeof(a._ary)
        if isinstance(a, tuple):
            kinds = [typeof(x) for x in a]
            return (numba.types.UniTuple(kinds[0], len(kinds)) if len(set(kinds)) == 1
                    else numba.types.Tuple(kinds))
        return numba.typeof(a)

    seen: dict = {}
    configure = simulated.FakeCUDAKernel.__getitem__

    def configured(kernel, launch):
        run = configure(kernel, launch)

        def call(*args):
            key = (kernel.fn.__module__, kernel.fn.__name__)
            seen.setdefault(key, set()).add(tuple(typeof(a) for a in args))
            return run(*args)
        return call

    simulated.FakeCUDAKernel.__getitem__ = configured
    for keys in MOTIONS.values():
        m = CudaModel(load_config("C47", {**SMALL, **keys}))
        m.step(1.0)
        m.surface_heights(np.array([0.05, 0.15]))
        m.wall_loads(m.derived.support, (0.1, 0.0))
        m.particle_checks()
    cfgs = [load_config("C47", {**SMALL, **MOTIONS["sway"], **more}) for more in
            ({}, {"initial.position_noise": 0.05, "initial.seed": 1})]
    CudaBatch(cfgs).step(1.0)
    with open(path, "wb") as f:
        pickle.dump(seen, f)


def compile_all(seen: dict, cc: tuple[int, int]) -> int:
    """Phase 2: each recorded kernel to PTX; the number that failed."""
    import numba.cuda.dispatcher as dispatcher
    from numba import cuda

    class Target:  # a device function asks the current device for its capability
        compute_capability = cc

    dispatcher.get_current_device = lambda: Target()
    failed = 0
    jobs = [(key, sig) for key, sigs in sorted(seen.items()) for sig in sigs]
    for (module, name), sig in jobs:
        kernel = getattr(importlib.import_module(module), name)
        start = time.perf_counter()
        try:
            ptx, _ = cuda.compile_ptx(kernel.py_func, sig, cc=cc)
            print(f"ok    {module}.{name}: {len(ptx)} characters of PTX, "
                  f"{time.perf_counter() - start:.1f} s", flush=True)
        except Exception as e:  # noqa: BLE001  (each kernel's verdict, then the count)
            failed += 1
            print(f"FAIL  {module}.{name} {sig}: {type(e).__name__}: {e}", flush=True)
    print(f"{len(jobs) - failed} of {len(jobs)} compiled for compute capability "
          f"{cc[0]}.{cc[1]}; {failed} failed")
    return failed


def main(argv=None) -> int:
    args = parse(sys.argv[1:] if argv is None else argv)
    if args.record:
        record(args.record)
        return 0
    if os.environ.get("NUMBA_ENABLE_CUDASIM") == "1":
        sys.exit("gpu_compile: unset NUMBA_ENABLE_CUDASIM (phase 2 needs the real compiler)")
    cc = tuple(int(c) for c in args.cc.split("."))
    with tempfile.TemporaryDirectory() as folder:
        path = str(Path(folder) / "signatures.pkl")
        env = dict(os.environ, NUMBA_ENABLE_CUDASIM="1")
        done = subprocess.run([sys.executable, __file__, "--record", path], env=env)
        if done.returncode:
            print("gpu_compile: the simulator's run failed")
            return 1
        with open(path, "rb") as f:
            seen = pickle.load(f)
    return 1 if compile_all(seen, cc) else 0


if __name__ == "__main__":
    sys.exit(main())
