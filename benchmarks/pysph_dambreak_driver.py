"""PySPH's 2D dam break (pysph.examples.dam_break_2d, WCSPH) timed for pysph_compare.py.

Run with the PySPH virtual environment's python (pysph_compare.py does this for you):

    benchmarks/.venv-pysph/bin/python benchmarks/pysph_dambreak_driver.py --dx 0.05 --tf 0.1

Takes seconds at dx = 0.05 m once PySPH's generated code is compiled and cached (the first
run compiles it: about a minute; later runs reuse ~/.pysph/source).

The example sets the particles' h = 1.3 * 0.03 and m = 0.03^2 * rho0 at module level
(its default dx = 0.03 m) and keeps them when --dx changes, so at any other spacing the
mass and the smoothing length do not match the lattice (and with update_h the scheme then
drifts h towards hdx*sqrt(m/rho) of the 0.03 m lattice). This driver subclasses the
example and sets h = hdx*dx and m = rho0*dx^2 on the fluid and the boundary particles.
Everything else is the example's: WCSPH, Wendland quintic kernel (support 2h), PEC
integrator (one acceleration evaluation per step), adaptive time step, 4 layers of boundary
particles. Output is disabled (--disable-output).

Prints one JSON line last: particle counts, steps, acceleration evaluations, the wall time
of the solve (setup and code generation/compilation excluded and reported separately), the
mean neighbour count of the fluid at the end (pairs within 2 h_i, self excluded, over fluid
and boundary particles) and the final mean h.
"""

import argparse
import json
import os
import sys
import tempfile
import time

import numpy as np


def mean_neighbours(fluid, boundary, radius_scale):
    xs = np.concatenate([fluid.x, boundary.x])
    ys = np.concatenate([fluid.y, boundary.y])
    nf = fluid.get_number_of_particles()
    total = 0
    for a in range(0, nf, 256):
        b = min(nf, a + 256)
        dx = fluid.x[a:b, None] - xs[None, :]
        dy = fluid.y[a:b, None] - ys[None, :]
        r2 = dx * dx + dy * dy
        rad = radius_scale * fluid.h[a:b, None]
        total += int(np.count_nonzero(r2 < rad * rad)) - (b - a)  # self excluded
    return total / nf


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dx", type=float, required=True)
    ap.add_argument("--tf", type=float, required=True)
    ap.add_argument("--hdx", type=float, default=1.3)
    ap.add_argument("--openmp", action="store_true")
    args = ap.parse_args()

    from pysph.examples import dam_break_2d as ex

    rho0 = ex.ro

    class DamBreakConsistent(ex.DamBreak2D):
        def create_particles(self):
            parts = super().create_particles()
            for pa in parts:  # fluid and boundary
                pa.h[:] = self.h
                pa.m[:] = rho0 * self.dx ** 2
            return parts

    out = tempfile.mkdtemp(prefix="pysph-db-")
    argv = ["--scheme", "wcsph", "--dx", repr(args.dx), "--hdx", repr(args.hdx),
            "--tf", repr(args.tf), "--disable-output", "-q", "-d", out]
    if args.openmp:
        argv.append("--openmp")
    app = DamBreakConsistent(fname="dam_break_2d")
    t0 = time.perf_counter()
    app.setup(argv)
    t_setup = time.perf_counter() - t0

    integ = app.solver.integrator
    count = {"acc": 0}
    orig = integ.compute_accelerations

    def compute_accelerations(*a, **k):
        count["acc"] += 1
        return orig(*a, **k)

    integ.compute_accelerations = compute_accelerations
    fluid, boundary = app.particles
    nf = fluid.get_number_of_particles()
    # the wall behind the column and the floor: half a spacing outside the first fluid
    # particles of the example's lattice
    x_wall = float(fluid.x.min()) - 0.5 * args.dx
    y_floor = float(fluid.y.min()) - 0.5 * args.dx
    nb = boundary.get_number_of_particles()
    t0 = time.perf_counter()
    app.solver.solve(False)
    wall = time.perf_counter() - t0
    kernel = app.solver.kernel
    res = dict(
        code="pysph", n_fluid=nf, n_boundary=nb, dx=args.dx, h0=app.h, hdx=args.hdx,
        mass=float(fluid.m[0]), steps=int(app.solver.count), acc_evals=count["acc"],
        t_final=float(app.solver.t), wall_s=wall, setup_s=t_setup,
        mean_neighbours=mean_neighbours(fluid, boundary, kernel.radius_scale),
        h_mean_end=float(np.mean(fluid.h)), kernel=type(kernel).__name__,
        integrator=type(integ).__name__, openmp=bool(args.openmp),
        omp_threads=os.environ.get("OMP_NUM_THREADS", ""),
        pysph_version=__import__("pysph").__version__,
        front=float(fluid.x[fluid.y < y_floor + 2 * args.dx].max() - x_wall + 0.5 * args.dx),
    )
    print(json.dumps(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
