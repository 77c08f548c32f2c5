"""Does a long forced run at the lowest filling hold its bore? (issue 14)

Runs a case in memory and prints, for each forcing period, the maximum of eta at a probe
(default 5 cm from the left wall) and its phase, plus the wall crossings the safety net
mirrored back, max|u|/c0 and the density range. Window k is [(k + 1/4) T, (k + 5/4) T),
so a bore arriving near the period's end keeps one window (its phase reads 0.25-1.25).

    python validation/long_bore.py bouscasse2013 --ppd 6 --periods 11 \
        --set numerics.viscosity_alpha=0.0 --threads 1

or, for a run folder written by ``sloshsph run`` (its probes.nc and summary.json; the
crossings are then the total only):

    python validation/long_bore.py --run runs/bouscasse2013

Time: about 6 min for 11 periods at 6 per depth on one core (2026 laptop-class CPU).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from sloshsph.config import load_config, parse_set_options
from sloshsph.driver import Schedule, Simulation
from sloshsph.errors import SimulationError
from sloshsph.physics.eos import pressure_from_density


class ProbeRecord:
    """eta at one x every ``interval`` seconds."""

    def __init__(self, x: float, interval: float):
        self.x = np.array([x])
        self.schedule = Schedule(interval)
        self.t: list[float] = []
        self.eta: list[float] = []

    def sample(self, sim) -> None:
        self.t.append(sim.t)
        self.eta.append(float(sim.model.surface_heights(self.x)[0] - sim.derived.fill_depth))


class CrossingLog:
    """Callback: wall crossings mirrored back by the safety net, by wall and by period
    (the wall is the one nearest to the mirrored position)."""

    WALLS = ("left", "right", "floor", "top")

    def __init__(self, period: float):
        self.period = period
        self.counts: dict[int, dict[str, int]] = {}
        self.events: list[dict] = []

    def __call__(self, sim) -> None:
        crossed = sim.model.last_step.crossed
        if crossed is None or not crossed.any():
            return
        s = sim.state
        idx = np.flatnonzero(crossed)
        length, height = sim.cfg.tank.length, sim.cfg.tank.height
        dist = np.stack([s.x[idx], length - s.x[idx], s.y[idx], height - s.y[idx]])
        k = int(sim.t // self.period)
        row = self.counts.setdefault(k, dict.fromkeys(self.WALLS, 0))
        # the particle at the start of the step that carried it across (before the mirror)
        _, _, (x0, y0, u0, v0, lj0) = sim.model.previous
        dx = sim.derived.dx
        rho0 = sim.cfg.fluid.density
        for i, w in zip(idx, np.argmin(dist, axis=0)):
            row[self.WALLS[w]] += 1
            rho = s.mass[i] / (s.dv0[i] * np.exp(lj0[i]))
            self.events.append(dict(t=float(sim.t), wall=self.WALLS[w], i=int(i),
                                    x_over_dx=float(x0[i] / dx), y_over_dx=float(y0[i] / dx),
                                    u=float(u0[i]), v=float(v0[i]),
                                    p=float(pressure_from_density(rho, rho0, sim.derived.c0))))


class BulkLog:
    """Callback: at each period end, how far the particle set's geometry has drifted from
    its volumes. ``area``: the area under the free surface (surface heights on a grid of
    2 dx) over the particles' volume sum(m/rho), 1 at the start; ``shepard``: the mean
    particle concentration sum_j W_ij dV_j of the particles more than 2 h below the top
    particle of their column (1 on the start lattice). Above 1 the particles sit closer
    than their volumes say (the set compacts, the level drops); below 1 it bulks."""

    def __init__(self, period: float):
        self.period = period
        self.next = 0
        self.rows: list[dict] = []

    def __call__(self, sim) -> None:
        if sim.t + 1e-9 < self.next * self.period:
            return
        self.next += 1
        self.rows.append(dict(t=float(sim.t), **geometry_drift(sim)))


def geometry_drift(sim) -> dict:
    """BulkLog's two numbers for the simulation's current state."""
    from sloshsph.schemes.csph import build_csph

    s, d, cfg = sim.state, sim.derived, sim.cfg
    volume = float((s.dv0 * np.exp(s.logj)).sum())
    xs = np.arange(d.dx, cfg.tank.length - 0.5 * d.dx, 2.0 * d.dx)
    area = float(np.mean(sim.model.surface_heights(xs)) * cfg.tank.length)
    scheme = build_csph(cfg, d, s)
    scheme.rates(s.x, s.y, s.u, s.v, s.logj, (0.0, -cfg.fluid.gravity))
    cols = np.floor(s.x / (2.0 * d.dx)).astype(int)
    top = np.full(cols.max() + 1, -np.inf)
    np.maximum.at(top, cols, s.y)
    deep = s.y < top[cols] - 2.0 * d.h
    return dict(area=area / volume,
                shepard=float(scheme.shep[deep].mean()) if deep.any() else float("nan"))


def per_period(t, eta, period):
    """(maxima, phases) per window [(k + 1/4) T, (k + 5/4) T)."""
    t, eta = np.asarray(t), np.asarray(eta)
    maxima, phases = [], []
    k = 0
    while (k + 1.25) * period <= t[-1] + 1e-9:
        w = (t >= (k + 0.25) * period) & (t < (k + 1.25) * period)
        i = int(np.argmax(np.where(w, eta, -np.inf)))
        maxima.append(float(eta[i]))
        phases.append(float(t[i] / period - k))
        k += 1
    return maxima, phases


def steadiness(maxima, phases, first=3) -> dict:
    """Issue 14's criteria from window ``first`` on: the largest deviation of the maxima
    from their median (fraction of it) and of the phases from theirs (periods)."""
    m, p = np.asarray(maxima[first:]), np.asarray(phases[first:])
    if m.size == 0:
        return {}
    med = float(np.median(m))
    return dict(median=med, max_rel_dev=float(np.max(np.abs(m - med)) / med),
                phase_median=float(np.median(p)),
                max_phase_dev=float(np.max(np.abs(p - np.median(p)))))


def from_run(path, probe) -> dict:
    """The same figures from a run folder."""
    from sloshsph.io.runhandle import open_run

    h = open_run(path)
    ds = h.probes
    period = float(ds.attrs["period"])
    xs = ds["probe_x"].values
    k = int(np.argmin(np.abs(xs - probe)))
    t = ds["time"].values
    eta = ds["eta"].values[k]
    maxima, phases = per_period(t, eta, period)
    summ = h.summary
    mean_level = []
    try:
        sf = h.surface
        ts, es = sf["time"].values, sf["eta"].values
        H = float(sf.attrs["fill_depth"])
        j = 0
        while (j + 1) * period <= ts[-1] + 1e-9:
            w = (ts >= j * period) & (ts < (j + 1) * period)
            mean_level.append(float(np.nanmean(es[w]) / H))
            j += 1
    except (AttributeError, KeyError, OSError):  # no surface.nc in this run folder
        pass
    n = int(summ.get("n_fluid", 0)) or None
    crossings = summ.get("diagnostics", {}).get("particles_reflected")
    result = dict(run=str(path), probe=float(xs[k]), period=period, maxima=maxima,
                  phases=phases, crossings=crossings, n=n,
                  crossings_per_particle=(crossings / n if crossings is not None and n
                                          else None),
                  steadiness=steadiness(maxima, phases), status=summ.get("status"),
                  mean_level_over_H=mean_level)
    print(f"{path}: probe x = {xs[k]:.3f} m, T = {period:.4f} s, status {result['status']}")
    print("window  max(m)   phase(T)")
    for i, (m, p) in enumerate(zip(maxima, phases)):
        print(f"{i:6d}  {m:.4f}   {p:.3f}")
    print(f"steady from window 3: {result['steadiness']}")
    print(f"crossings {crossings} of {n} particles")
    if mean_level:
        print("tank-mean surface elevation / H per period [kT, (k+1)T) (the area under the "
              "surface over L H, minus 1): " + ", ".join(f"{v:+.3f}" for v in mean_level))
    return result


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case", nargs="?", default="bouscasse2013")
    ap.add_argument("--ppd", type=int, default=None, help="particles per depth")
    ap.add_argument("--periods", type=float, default=11.0)
    ap.add_argument("--probe", type=float, default=0.05, help="m from the left wall")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--json", default=None, help="also write the result here")
    ap.add_argument("--run", default=None, help="analyse this run folder instead of running")
    args = ap.parse_args(argv)
    if args.run:
        result = from_run(args.run, args.probe)
        if args.json:
            with open(args.json, "w") as f:
                json.dump(result, f, indent=1)
        return result
    over = parse_set_options(args.set)
    over.update({"run.periods": args.periods, "run.threads": args.threads,
                 "probes.x": [args.probe]})
    if args.ppd:
        over["numerics.particles_per_depth"] = args.ppd
    cfg = load_config(args.case, overrides=over)
    rec = ProbeRecord(args.probe, cfg.probes.interval)
    crossings = CrossingLog(cfg.derived().period)
    bulk = BulkLog(cfg.derived().period)
    sim = Simulation.from_config(cfg, outputs=[rec], callbacks=[crossings, bulk])
    wall = time.perf_counter()
    failure = None
    try:
        sim.run_until(sim.derived.duration)
    except SimulationError as exc:  # report the periods before it, and why it stopped
        failure = str(exc)
    wall = time.perf_counter() - wall
    maxima, phases = per_period(rec.t, rec.eta, sim.derived.period)
    d = sim.diagnostics
    result = dict(case=args.case, set=args.set, ppd=args.ppd, n=int(sim.state.n),
                  period=sim.derived.period, maxima=maxima, phases=phases,
                  crossings=int(d.reflected), crossings_per_particle=d.reflected / sim.state.n,
                  max_u_over_c0=d.max_u_over_c0, density=[d.rho_min, d.rho_max],
                  crossings_by_period={k: v for k, v in sorted(crossings.counts.items())},
                  crossing_events=crossings.events,
                  steps=sim.steps, wall_s=wall, failure=failure, geometry=bulk.rows,
                  steadiness=steadiness(maxima, phases))
    print(f"{args.case} {' '.join(args.set)} ppd={args.ppd} n={result['n']} "
          f"T={result['period']:.4f} s wall={wall:.0f} s")
    print("period  max(m)   phase(T)   crossings (left right floor top) in [kT, (k+1)T)")
    for k, (m, p) in enumerate(zip(maxima, phases)):
        c = crossings.counts.get(k, dict.fromkeys(CrossingLog.WALLS, 0))
        print(f"{k:6d}  {m:.4f}   {p:.3f}      {' '.join(str(c[w]) for w in CrossingLog.WALLS)}")
    print(f"crossings {d.reflected} ({result['crossings_per_particle']:.2f} per particle), "
          f"max|u|/c0 {d.max_u_over_c0:.3f}, density {d.rho_min:.0f}-{d.rho_max:.0f}")
    print(f"steady from window 3: {result['steadiness']}")
    print("at period ends: area under the surface / volume "
          + ", ".join(f"{r['area']:.3f}" for r in bulk.rows)
          + "; interior concentration " + ", ".join(f"{r['shepard']:.3f}" for r in bulk.rows))
    side = [e for e in crossings.events if e["wall"] in ("left", "right")]
    if side:
        ys = np.array([e["y_over_dx"] for e in side])
        ps = np.array([e["p"] for e in side])
        un = np.array([abs(e["u"]) for e in side])
        print(f"side-wall crossings: {len(side)}, height y/dx median {np.median(ys):.1f} "
              f"(quartiles {np.percentile(ys, 25):.1f}-{np.percentile(ys, 75):.1f}), "
              f"pressure median {np.median(ps):.0f} Pa, |u| median {np.median(un):.3f} m/s, "
              f"distinct particles {len({e['i'] for e in side})}")
    if failure:
        print(f"stopped by the watchdog: {failure}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=1)
    return result


if __name__ == "__main__":
    main()
