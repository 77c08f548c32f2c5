"""What a run will cost before it runs: particles, steps, wall time and memory.

Pure arithmetic on a validated configuration (no numba, no scipy), so that ``sloshsph run
--dry-run`` and ``sloshsph cases`` answer at once. The pieces:

* particles: the initial lattice's count (``model.particles.column_lattice``'s rule:
  round(L/dx) columns of round(H/dx) rows, or one lattice per block) and the ghosts its
  particles within reach (support + skin) of a wall get at the start (``physics.ghosts``);
* neighbours per particle: the lattice points within the kernel support, pi (support/dx)^2,
  and within the Verlet lists' radius (support + skin), which the compiled passes loop over;
* the time step: M14 (``integrators.timestep.dynamic_time_step``) with max|u| estimated
  (``expected_umax``: rising over the first period to sqrt(g H) + U, a bore's speed plus
  the walls' speed U of the sound speed) and max|a| as g + A omega^2 (sway), landed on the
  union of the output times exactly as the models land (``steps_to_land``); a
  depth-averaged scheme's step is COURANT dx/(sqrt(g H) + max|u|);
* evaluations per step: the integrator's stages (rk4 4, symplectic 2), the depth-averaged
  Heun step 2;
* wall time: the process's time outside the loop (imports, set-up, the probes' figure;
  a stated constant), the first step's loading of the compiled kernels, plus steps x evaluations x
  particles x list neighbours x a cost per particle-neighbour evaluation (cells x a cost
  per cell evaluation for swe/sgn), divided among the threads; the outputs' sampling and
  writing are not counted; the constants come from a short measurement on this machine
  (``calibrate``, cached per machine) or, without one, the stated ``STATED_*`` constants;
* peak memory: a baseline for the interpreter and libraries plus bytes per particle and per
  neighbour-list entry (counted from the arrays csph and the integrator hold).

On the GPU (``run.device = "cuda"``) a step's time is not the pairs' over the threads: at
a few thousand particles it is the launches', at a million the memory's. It is taken as
fixed + per particle x particles, both measured on this machine's GPU
(``calibrate_device``, cached beside the CPU's constants); without that measurement the
wall time is unknown, and the estimate says so rather than give the CPU's.

The estimate is the start's: a run whose sloshing brings many particles to the walls, or
whose impacts raise max|u| above the estimate, takes longer (benchmarks/cost_model.py
measures it against real runs).
"""

from __future__ import annotations

import json
import math
import os
import platform
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from .integrators.timestep import dynamic_time_step, steps_to_land
from .version import __version__

# A particle-neighbour evaluation's cost on one thread when this machine has no calibration
# (s): ``calibrate`` on the development machine with one core free (Dec 2026: 4.2e-8 and
# 4.7e-8; a whole C47 run at 20 per depth, one thread, gave 4.3e-8). Under a load of 4-9 on
# its 2 cores it measured 1e-7 to 2.7e-7: calibrate on the machine as it will run.
STATED_PAIR_SECONDS = 4.5e-8
# A cell evaluation's cost of the depth-averaged schemes on one thread (s), likewise
# (swe 4.4e-8 to 5.6e-8, sgn 8.6e-8 to 1.1e-7).
STATED_CELL_SECONDS = {"swe": 5.0e-8, "sgn": 1.0e-7}
# The first step's extra time: loading the compiled kernels from numba's cache (s; a first
# run on a machine compiles them instead, minutes), likewise stated.
# (measured 1.8 s for csph; swe 0.1 s where csph's kernels were loaded before)
STATED_STARTUP_SECONDS = {"csph": 2.0, "swe": 1.0, "sgn": 1.0}
# A run's time outside its time loop: imports, set-up, probes.png and closing the files (s):
# the whole `sloshsph run` process less summary.json's wall_time_s, measured 9.3-11.1 s
# over six runs of C47 and Ccc at load 4-8 on the 2 shared cores (benchmarks/cost_model.py,
# Dec 2026); stated, not calibrated.
RUN_OVERHEAD_SECONDS = 10.0
# Parallel efficiency assumed for more than one thread (not measured on a quiet machine).
PARALLEL_EFFICIENCY = 0.7
# Resident memory of a run's process with numpy, numba, xarray and the solver loaded
# (bytes): the peak resident set of C47 at 4 per depth, 268 particles, measured 392 MB
# (benchmarks/cost_model.py, Dec 2026).
BASELINE_MEMORY = 390e6
# Bytes per fluid particle: 7 state arrays, 4 stages x 5 rates, the stage state and the
# step's start (5 each), csph's 15 per-particle fields and its fluid+ghost buffers
# (16 values at 1.5 x the fluid and ghosts), float64.
BYTES_PER_PARTICLE = 8 * (7 + 20 + 10 + 15)
BYTES_PER_BUFFERED = 8 * 16 * 1.5
# Bytes per Verlet-list entry (int32 index) and per cell of a depth-averaged scheme.
BYTES_PER_NEIGHBOUR = 4
BYTES_PER_CELL = 8 * 20

CACHE_ENV = "SLOSHSPH_CACHE_DIR"
# depth.stepper.COURANT (that package compiles; tests/unit/test_cost.py checks the two agree)
DEPTH_COURANT = 0.45


@dataclass(frozen=True)
class CostEstimate:
    """The expected cost of one run (``estimate``); times in s, memory in bytes."""

    case: str
    scheme: str
    particles: int          # fluid particles (0 for a depth-averaged scheme)
    ghosts: int             # ghost images at the start
    cells: int              # finite-volume cells (0 for a particle scheme)
    neighbours: float       # per particle, within the kernel support
    list_neighbours: float  # per particle, within the neighbour lists (support + skin)
    dt: float               # s, the step the estimate assumes (before landing)
    umax: float             # m/s, the max|u| it assumes
    steps: int
    evaluations_per_step: int
    threads: int
    seconds_per_evaluation: float  # s per particle-neighbour (or cell) evaluation, one thread
    constant_source: str    # "calibrated on this machine ..." or "stated constant ..."
    wall_time: float        # s
    memory: float           # bytes, peak resident
    device: str = "cpu"     # run.device: "cuda" times a step by the GPU's constants

    def as_dict(self) -> dict:
        return asdict(self)

    def lines(self) -> list[str]:
        """The dry run's report, one fact a line."""
        if self.cells:
            size = [f"cells {self.cells} ({self.scheme}, depth-averaged)"]
        else:
            size = [f"particles {self.particles} fluid + about {self.ghosts} ghosts at the start",
                    f"neighbours per particle {self.neighbours:.0f} within the kernel support "
                    f"({self.list_neighbours:.0f} in the neighbour lists)"]
        return size + [
            f"expected steps {self.steps} (dt about {self.dt:.3g} s at max|u| about "
            f"{self.umax:.2g} m/s, {self.evaluations_per_step} evaluations per step)",
            (f"estimated wall time {format_duration(self.wall_time)} on the GPU "
             f"({self.constant_source})" if self.device == "cuda" else
             f"estimated wall time {format_duration(self.wall_time)} on {self.threads} "
             f"thread{'s' if self.threads != 1 else ''} ({self.constant_source})"),
            f"peak memory about {format_bytes(self.memory)}",
        ]


def format_duration(seconds: float) -> str:
    """'45 s', '12 min', '3.4 h'; 'unknown' for NaN (a GPU without a calibration)."""
    if math.isnan(seconds):
        return "unknown"
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def format_bytes(n: float) -> str:
    return f"{n / 1e6:.0f} MB" if n < 1e9 else f"{n / 1e9:.1f} GB"


# --------------------------------------------------------------------- the pieces


def _lattice(length: float, depth: float, dx: float, x0: float = 0.0, y0: float = 0.0):
    """(column centres, row centres) of column_lattice over [x0, x0+length] x [y0, y0+depth]."""
    ncol = max(1, int(round(length / dx)))
    nrow = max(1, int(round(depth / dx)))
    sx, sy = length / ncol, depth / nrow
    return ([x0 + (i + 0.5) * sx for i in range(ncol)], [y0 + (j + 0.5) * sy for j in range(nrow)])


def _near(values, low: float, high: float, reach: float) -> tuple[int, int]:
    """How many values lie within reach of low, and of high (physics.ghosts' test)."""
    return (sum(1 for v in values if 0.0 < v - low <= reach),
            sum(1 for v in values if 0.0 < high - v <= reach))


def particle_counts(cfg, d) -> tuple[int, int]:
    """(fluid particles, ghosts at the start) of a particle scheme's initial lattice."""
    t = cfg.tank
    reach = d.support + neighbour_skin(d.support, d.h, cfg.numerics.courant)
    blocks = ([(b.x, b.y) for b in t.blocks] if t.blocks else
              [((0.0, t.length), (0.0, t.fill_depth))])
    fluid = ghosts = 0
    for (x0, x1), (y0, y1) in blocks:
        cols, rows = _lattice(x1 - x0, y1 - y0, d.dx, x0, y0)
        fluid += len(cols) * len(rows)
        left, right = _near(cols, 0.0, t.length, reach)
        bottom, top = _near(rows, 0.0, t.height, reach)
        # one image per wall, one per corner, for each particle near it
        ghosts += ((left + right) * len(rows) + (bottom + top) * len(cols)
                   + (left + right) * (bottom + top))
    return fluid, ghosts


def neighbour_skin(support: float, h: float, courant: float) -> float:
    """schemes.csph.neighbour_skin (that module compiles; its rule, restated here, is
    checked against it in tests/unit/test_cost.py)."""
    return max(0.1 * support, 0.2 * courant * h)


def _wall_speed(cfg, d) -> float:
    """m/s, U: the walls' speed in the sound speed c0 = factor (2 sqrt(g H) + U)."""
    factor = cfg.numerics.sound_speed_factor
    return max(0.0, d.c0 / factor - 2.0 * math.sqrt(cfg.fluid.gravity * d.fill_depth))


def expected_umax(cfg, d) -> tuple[float, float, float]:
    """(max|u| at the start, max|u| once the flow is developed, the time it takes; m/s,
    m/s, s) the estimate assumes. Forced: from the initial wall speed (A omega for a sway
    at rest in the laboratory, else 0) to a bore's sqrt(g H) plus the walls' U, over one
    period (the sloshing builds up over the first periods; an assumption, not a measured
    law); a dam break: its collapse speed sqrt(2 g H) at once; still water or a free
    standing wave: its orbital speed."""
    g, depth = cfg.fluid.gravity, d.fill_depth
    m = cfg.motion
    if cfg.tank.blocks:
        speed = math.sqrt(2.0 * g * depth)
        return speed, speed, 0.0
    if m.kind == "none":
        a = cfg.initial.standing_wave_amplitude
        speed = a * d.omega1 / math.tanh(math.pi * depth / cfg.tank.length) if a else 0.0
        return speed, speed, 0.0
    start = (m.amplitude * d.omega * abs(math.cos(m.phase))
             if m.kind == "sway" and m.start == "rest_in_lab" else 0.0)
    return start, math.sqrt(g * depth) + _wall_speed(cfg, d), d.period


def _umax_at(umax: tuple[float, float, float]):
    u0, u1, build = umax
    return lambda t: u1 if t >= build else u0 + (u1 - u0) * t / build


def _expected_amax(cfg, d) -> float:
    m = cfg.motion
    wall = m.amplitude * d.omega ** 2 if m.kind == "sway" else 0.0
    return cfg.fluid.gravity + wall


def output_intervals(cfg, particles: bool) -> list[float]:
    """The sampling intervals the run lands on (probes, surface, snapshots, pressure)."""
    iv = [cfg.probes.interval, cfg.output.surface_interval]
    if particles:
        iv.append(cfg.output.snapshot_interval)
    if getattr(cfg, "pressure", None) is not None:
        iv.append(cfg.pressure.interval)
    return [float(x) for x in iv if x and x > 0]


def count_steps(duration: float, step, intervals: list[float], settled: float = 0.0) -> int:
    """Steps to ``duration`` landing on every k*interval the way the models do
    (``steps_to_land`` over each gap between consecutive output times); ``step`` is the
    step size, a number or a function of the gap's start time, constant from ``settled``
    on."""
    import numpy as np

    marks = [np.arange(1, math.ceil(duration / iv * (1 - 1e-12))) * iv for iv in intervals]
    times = np.unique(np.round(np.concatenate([*marks, [0.0, duration]]), 12))
    starts, gaps = times[:-1], np.round(np.diff(times), 12)
    dt_at = step if callable(step) else (lambda t: step)
    early = starts < settled
    total = sum(steps_to_land(float(g), dt_at(float(t)))
                for g, t in zip(gaps[early], starts[early]) if g > 0)
    dt = dt_at(settled)
    values, counts = np.unique(gaps[~early], return_counts=True)
    return int(total + sum(int(n) * steps_to_land(float(g), dt)
                           for g, n in zip(values, counts) if g > 0))


def _threads(cfg) -> int:
    if cfg.run.threads > 0:
        return cfg.run.threads
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def _family(scheme: str) -> str:
    from .schemes.registry import family  # the registry's declarations: no compiled code

    try:
        return family(scheme)
    except KeyError:
        return "particles"


def estimate(cfg, constants: "Constants | None" = None, threads: int | None = None) -> CostEstimate:
    """The cost of running ``cfg`` (a validated Config), with ``constants`` (default:
    this machine's calibration if cached, else the stated ones) on ``threads`` (default:
    run.threads, 0 meaning every core)."""
    c = constants or load_constants()
    d = cfg.derived()
    n = cfg.numerics
    threads = threads or _threads(cfg)
    speedup = 1.0 if threads == 1 else threads * PARALLEL_EFFICIENCY
    g, depth = cfg.fluid.gravity, d.fill_depth
    if _family(n.scheme) != "particles":
        cells = n.cells
        dx = cfg.tank.length / cells
        # the wave speed |u| + sqrt(g h): sqrt(g H) plus the flow's max|u|
        u_of_t = _umax_at(expected_umax(cfg, d))
        speed = math.sqrt(g * depth)

        def dt_at(t: float) -> float:
            return DEPTH_COURANT * dx / (speed + u_of_t(t))

        steps = count_steps(d.duration, dt_at, output_intervals(cfg, particles=False),
                            settled=expected_umax(cfg, d)[2])
        umax, dt = speed + u_of_t(d.duration), dt_at(d.duration)
        per = c.cell_seconds.get(n.scheme, max(c.cell_seconds.values()))
        wall = RUN_OVERHEAD_SECONDS + c.startup(n.scheme) + steps * 2 * cells * per / speedup
        return CostEstimate(cfg.name, n.scheme, 0, 0, cells, 0.0, 0.0, dt, umax, steps, 2,
                            threads, per, c.source, wall,
                            BASELINE_MEMORY + cells * BYTES_PER_CELL)
    from .integrators import get_integrator  # numpy only

    stages = get_integrator(n.integrator).stages
    fluid, ghosts = particle_counts(cfg, d)
    skin = neighbour_skin(d.support, d.h, n.courant)
    neighbours = math.pi * (d.support / d.dx) ** 2
    listed = math.pi * ((d.support + skin) / d.dx) ** 2
    u_of_t = _umax_at(expected_umax(cfg, d))
    amax = _expected_amax(cfg, d)

    def dt_at(t: float) -> float:
        return dynamic_time_step(h=d.h, c0=d.c0, umax=u_of_t(t), amax=amax, nu=d.nu,
                                 courant=n.courant)

    steps = count_steps(d.duration, dt_at, output_intervals(cfg, particles=True),
                        settled=expected_umax(cfg, d)[2])
    umax = u_of_t(d.duration)
    dt = dt_at(d.duration)
    memory = (BASELINE_MEMORY + fluid * BYTES_PER_PARTICLE
              + (fluid + ghosts) * BYTES_PER_BUFFERED + fluid * listed * BYTES_PER_NEIGHBOUR)
    if cfg.run.device == "cuda":
        g = c.device
        wall = (math.nan if g is None else RUN_OVERHEAD_SECONDS + g.startup
                + steps * g.step_seconds(fluid))
        source = (f"{g.source}: {1e3 * g.step_seconds(fluid):.3g} ms a step" if g else
                  "no GPU measured on this machine: `sloshsph run --dry-run --calibrate "
                  "--set run.device=cuda` measures one")
        return CostEstimate(cfg.name, n.scheme, fluid, ghosts, 0, neighbours, listed, dt,
                            umax, steps, stages, threads, math.nan, source, wall, memory,
                            device="cuda")
    wall = (RUN_OVERHEAD_SECONDS + c.startup(n.scheme)
            + steps * stages * fluid * listed * c.pair_seconds / speedup)
    return CostEstimate(cfg.name, n.scheme, fluid, ghosts, 0, neighbours, listed, dt, umax,
                        steps, stages, threads, c.pair_seconds, c.source, wall, memory)


def batched_wall_time(estimates, constants: "Constants") -> float:
    """The wall time of GPU members run in one pool (docs/gpu.md): members of one particle
    count share a batch, whose step costs the GPU's step at their particles together;
    each batch steps as long as its longest member; NaN without the GPU's constants."""
    g = constants.device
    if g is None:
        return math.nan
    groups: dict = {}
    for e in estimates:
        groups.setdefault(e.particles, []).append(e)
    return RUN_OVERHEAD_SECONDS + g.startup + sum(
        max(e.steps for e in group) * g.step_seconds(sum(e.particles for e in group))
        for group in groups.values())


# --------------------------------------------------------------------- calibration


@dataclass(frozen=True)
class Constants:
    """Cost constants on one thread: s per particle-neighbour evaluation (csph) and per
    cell evaluation (by depth-averaged scheme); ``source`` says where they come from."""

    pair_seconds: float
    cell_seconds: dict
    source: str
    startup_seconds: dict | None = None  # by scheme: the first step's loading of the kernels
    device: "DeviceConstants | None" = None  # this machine's GPU, if measured

    def startup(self, scheme: str) -> float:
        table = self.startup_seconds or STATED_STARTUP_SECONDS
        return float(table.get(scheme, max(table.values())))


@dataclass(frozen=True)
class DeviceConstants:
    """A GPU step's wall time as ``fixed + per_particle x particles`` (s), fitted to two
    sizes of C47 (``calibrate_device``), its first step's extra seconds, and its source."""

    fixed: float
    per_particle: float
    startup: float
    source: str

    def step_seconds(self, particles: int) -> float:
        return self.fixed + self.per_particle * particles


STATED = Constants(STATED_PAIR_SECONDS, dict(STATED_CELL_SECONDS),
                   "stated constant; `sloshsph run --dry-run --calibrate` measures this machine",
                   dict(STATED_STARTUP_SECONDS))


def machine_key() -> str:
    """CPU model, core count and package version: a calibration holds for these."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    safe = "".join(ch if ch.isalnum() else "-" for ch in cpu).strip("-")[:60]
    return f"{safe}-{os.cpu_count()}cores-{__version__}"


def cache_file() -> Path:
    root = os.environ.get(CACHE_ENV)
    if root:
        base = Path(root)
    else:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "sloshsph"
    return base / f"cost-{machine_key()}.json"


def load_constants() -> Constants:
    """This machine's cached calibration, or the stated constants."""
    try:
        data = json.loads(cache_file().read_text())
    except (OSError, ValueError):
        return STATED
    device = None
    try:
        g = data["device"]
        device = DeviceConstants(float(g["fixed"]), float(g["per_particle"]),
                                 float(g["startup"]), f"measured on {g['name']} {g['when']}")
    except (KeyError, TypeError, ValueError):
        pass
    try:
        return Constants(float(data["pair_seconds"]), dict(data["cell_seconds"]),
                         f"calibrated on this machine {data['when']}",
                         dict(data["startup_seconds"]), device)
    except (KeyError, TypeError, ValueError):
        return Constants(STATED.pair_seconds, STATED.cell_seconds, STATED.source,
                         STATED.startup_seconds, device)


def _time_steps(cfg, seconds: float) -> tuple[float, float, object]:
    """Wall seconds per step of ``cfg``'s model over about ``seconds`` after a first step
    (which loads or compiles the kernels); returns (s per step, the first step's extra
    seconds, model)."""
    from .driver.factory import make_model

    start = time.perf_counter()
    model = make_model(cfg)
    model.step(model.t + 1e3)  # loads (or compiles) the kernels
    first = time.perf_counter() - start
    steps = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        model.step(model.t + 1e3)  # a far limit: the step is M14's own
        steps += 1
    per = (time.perf_counter() - start) / steps
    return per, max(0.0, first - per), model


def calibrate(seconds: float = 1.5, save: bool = True) -> Constants:
    """Measure the constants on this machine (one thread): C47 at 6 per depth for about
    ``seconds``, swe and sgn for a fifth of it each; cache them for ``load_constants``."""
    from .config import load_config

    cfg = load_config("C47", {"numerics.particles_per_depth": 6, "run.threads": 1})
    per_step, first, model = _time_steps(cfg, seconds)
    startups = {"csph": first}
    d = cfg.derived()
    listed = math.pi * ((d.support + model.scheme.skin) / d.dx) ** 2
    stages = model.integrator.stages
    pair = per_step / (stages * model.state.n * listed)
    cell = {}
    for scheme in ("swe", "sgn"):
        dcfg = load_config("C47", {"numerics.scheme": scheme, "run.threads": 1})
        per, first, dmodel = _time_steps(dcfg, seconds / 5)
        startups[scheme] = first
        cell[scheme] = per / (2 * dmodel.state.n)
    when = time.strftime("%Y-%m-%d", time.gmtime())
    if save:
        _save(dict(pair_seconds=pair, cell_seconds=cell, startup_seconds=startups, when=when,
                   machine=machine_key()))
    return Constants(pair, cell, f"calibrated on this machine {when}", startups,
                     load_constants().device)


#: C47's particles per depth of the two sizes ``calibrate_device`` times (about 6,700
#: and 60,000 particles: launch-bound and beyond)
DEVICE_SIZES = (20, 60)


def calibrate_device(seconds: float = 3.0, save: bool = True, sizes=DEVICE_SIZES,
                     overrides=None) -> Constants:
    """Measure this machine's GPU: C47 at ``sizes`` particles per depth on the device
    for about ``seconds`` each, a step's time fitted as fixed + per particle x particles;
    cached beside the CPU's constants (``load_constants``)."""
    from .config import load_config

    points = []
    startup = 0.0
    for ppd in sizes:
        cfg = load_config("C47", {"numerics.particles_per_depth": ppd, "run.device": "cuda",
                                  **(overrides or {})})
        per, first, model = _time_steps(cfg, seconds)
        points.append((model.state.n, per))
        startup = max(startup, first)
    (n0, t0), (n1, t1) = points[0], points[-1]
    per_particle = max(0.0, (t1 - t0) / (n1 - n0)) if n1 != n0 else 0.0
    fixed = max(0.0, t0 - per_particle * n0)
    name = model.device_name
    when = time.strftime("%Y-%m-%d", time.gmtime())
    if save:
        _save(dict(device=dict(fixed=fixed, per_particle=per_particle, startup=startup,
                               name=name, when=when)))
    c = load_constants()
    return Constants(c.pair_seconds, c.cell_seconds, c.source, c.startup_seconds,
                     DeviceConstants(fixed, per_particle, startup, f"measured on {name} {when}"))


def _save(entries: dict) -> None:
    """The cache file with ``entries`` replacing its own (the CPU's or the GPU's)."""
    path = cache_file()
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        data = {}
    data.update(entries)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=1))
