"""Run-folder plumbing around the driver: writers as scheduled outputs, progress,
log, summary, checkpoints and resuming (docs/INTERFACE.md, "Run folder"; README,
"Reliability").

How a run stops, and what it leaves:

* completed: every output closed, a final checkpoint, summary.json ``completed``;
* SIGINT or SIGTERM: the signal only sets a flag; the loop stops at the end of the step
  it is in (milliseconds), closes the outputs, writes a checkpoint and marks
  ``interrupted``. A second signal stops at once (no new checkpoint; the last periodic
  one stays);
* a watchdog stop (SimulationError): outputs closed up to the last good sample,
  failed_state.npz, summary.json ``failed`` with the cause; the last checkpoint is kept;
* a write that fails (OSError, e.g. a full disk): ``failed`` with the file and the
  reason, what was written before stays readable; raised as OutputError;
* SIGKILL or a crash of the machine: nothing runs, but every file is written atomically
  or through a twin, so the folder holds the last checkpoint, NetCDF files readable up
  to their last flush and a summary.json that still says ``running``.
"""

from __future__ import annotations

import json
import math
import signal
import threading
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from . import __version__
from .checkpoint import (CHECKPOINT, FAILED_STATE, ResumeError, RunInUseError, check_same_config,
                         checkpoint_config, read_checkpoint, write_checkpoint, write_failed_state)
from .errors import OutputError, RunFolderError
from .output import (ParticleWriter, ProbeWriter, SurfaceWriter, VTKSeriesWriter,
                     _atomic_write_text, check_writable, prepare_run_folder, setup_run_log,
                     write_summary)
from .simulation import Simulation, SimulationError, Schedule

try:
    import fcntl
except ImportError:  # Windows: no lock on the run folder
    fcntl = None


class _SingleFileOutput:
    """An output backed by one NetCDF writer (``self.writer``)."""

    def flush(self) -> None:
        self.writer.flush()

    def close(self) -> None:
        self.writer.close()


class ProbeOutput(_SingleFileOutput):
    """Wave probes (M15) at cfg.probes.x: eta = y_s - H, and the tank displacement."""

    name = "probes"

    def __init__(self, folder: Path, sim: Simulation, attrs: dict, resume: int | None = None):
        self.x = np.asarray(sim.cfg.probes.x, float)
        self.schedule = Schedule(sim.cfg.probes.interval, k=resume or 0)
        self.writer = ProbeWriter(folder / "probes.nc", self.x, attrs, resume_records=resume)
        self.depth = sim.derived.fill_depth

    def sample(self, sim: Simulation) -> None:
        eta = sim.surface_heights(self.x) - self.depth
        self.writer.append(sim.t, eta, sim.motion.displacement(sim.t))


class SurfaceOutput(_SingleFileOutput):
    """The space-time field eta(t, x) on a regular grid including both walls."""

    name = "surface"

    def __init__(self, folder: Path, sim: Simulation, attrs: dict, resume: int | None = None):
        cfg = sim.cfg
        spacing = cfg.output.surface_spacing or 2.0 * sim.derived.dx
        n = max(2, int(round(cfg.tank.length / spacing)))
        self.x = np.linspace(0.0, cfg.tank.length, n + 1)
        self.schedule = Schedule(cfg.output.surface_interval, k=resume or 0)
        self.writer = SurfaceWriter(folder / "surface.nc", self.x, attrs, resume_records=resume)
        self.depth = sim.derived.fill_depth

    def sample(self, sim: Simulation) -> None:
        self.writer.append(sim.t, sim.surface_heights(self.x) - self.depth)


class SnapshotOutput:
    """Particle snapshots to particles.nc (and a ParaView series with output.vtk)."""

    name = "particles"

    def __init__(self, folder: Path, sim: Simulation, attrs: dict, resume: int | None = None):
        self.schedule = Schedule(sim.cfg.output.snapshot_interval, k=resume or 0)
        self.writer = ParticleWriter(folder / "particles.nc", sim.state.n, attrs,
                                     resume_records=resume)
        self.vtk = (VTKSeriesWriter(folder / "vtk", resume_entries=resume)
                    if sim.cfg.output.vtk else None)

    def sample(self, sim: Simulation) -> None:
        s = sim.state
        fields = dict(x=s.x, y=s.y, u=s.u, v=s.v, p=sim.pressure(), rho=s.density)
        self.writer.append(sim.t, fields)
        if self.vtk is not None:
            self.vtk.append(sim.t, s.x, s.y, {k: fields[k] for k in ("u", "v", "p", "rho")})

    def flush(self) -> None:
        self.writer.flush()

    def close(self) -> None:
        try:
            self.writer.close()
        finally:
            if self.vtk is not None:
                self.vtk.close()


class Progress:
    """Progress display (rich) and periodic log lines: simulated time, steps, ETA."""

    def __init__(self, sim: Simulation, t_end: float, logger, quiet: bool):
        self.t_end = t_end
        self.logger = logger
        self.start = time.perf_counter()
        self.last_log = self.start
        self.bar = None
        if not quiet:
            from rich.progress import (BarColumn, Progress as RichProgress, TextColumn,
                                       TimeElapsedColumn, TimeRemainingColumn)
            self.bar = RichProgress(TextColumn("[bold]{task.description}"), BarColumn(),
                                    TextColumn("t = {task.completed:.3f}/{task.total:.3f} s"),
                                    TextColumn("{task.fields[steps]} steps"),
                                    TimeElapsedColumn(), TimeRemainingColumn(), transient=False)
            self.bar.start()
            self.task = self.bar.add_task(sim.cfg.name, total=t_end, steps=0)

    def __call__(self, sim: Simulation) -> None:
        now = time.perf_counter()
        if self.bar is not None and sim.steps % 20 == 0:
            self.bar.update(self.task, completed=sim.t, steps=sim.steps)
        if now - self.last_log > 30.0:
            self.last_log = now
            self.logger.info("t = %.4f s of %.4f, %d steps, dt = %.3e s, wall %.0f s",
                             sim.t, self.t_end, sim.steps, sim.dt, now - self.start)

    def close(self, sim: Simulation) -> None:
        if self.bar is not None:
            self.bar.update(self.task, completed=sim.t, steps=sim.steps)
            self.bar.stop()


class _StopRequest:
    """Set by SIGINT/SIGTERM; the loop checks it between steps."""

    def __init__(self):
        self.signal: str | None = None


class _Stopped(KeyboardInterrupt):
    """Raised between two steps after a stop request: the state is consistent."""


@contextmanager
def _stop_signals(stop: _StopRequest):
    """SIGINT (Ctrl-C) and SIGTERM (a scheduler's kill, `kill PID`) end the run at the next
    step boundary: files closed, a checkpoint written, summary.json ``interrupted``. A
    second signal raises KeyboardInterrupt at once. Only the main thread may install
    handlers (a sweep member in a dask worker runs without them)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        if stop.signal is not None:
            raise KeyboardInterrupt
        stop.signal = signal.Signals(signum).name

    previous = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


class Checkpointer:
    """Callback after every step: stops on a stop request, writes checkpoint.npz every
    ``checkpoint.interval`` simulated and ``checkpoint.wall_interval`` wall seconds."""

    def __init__(self, folder: Path, sim: Simulation, outputs, stop: _StopRequest,
                 wall_time, on_save=None):
        c = sim.cfg.checkpoint
        self.folder, self.outputs, self.stop = folder, outputs, stop
        self.wall_time, self.on_save = wall_time, on_save
        self.interval, self.wall_interval = c.interval, c.wall_interval
        self.next_t = self._after(sim.t)
        self.last_wall = time.monotonic()
        self.saved_t: float | None = None
        self.saved_steps: int | None = None
        self.count = 0
        self.seconds = 0.0  # wall time spent writing checkpoints (and the flushes they need)

    def _after(self, t: float) -> float:
        if self.interval <= 0:
            return math.inf
        return (math.floor(t / self.interval * (1 + 1e-12)) + 1) * self.interval

    def __call__(self, sim: Simulation) -> None:
        if self.stop.signal is not None:
            raise _Stopped(self.stop.signal)
        if sim.t >= self.next_t * (1 - 1e-12) or (
                self.wall_interval > 0 and time.monotonic() - self.last_wall >= self.wall_interval):
            self.save(sim)

    def counters(self) -> dict[str, int]:
        return {o.name: o.schedule.k for o in self.outputs}

    def save(self, sim: Simulation, flush: bool = True) -> None:
        start = time.perf_counter()
        if flush:  # the files must hold every record the counters count
            for o in self.outputs:
                o.flush()
        write_checkpoint(self.folder, sim, self.counters(), self.wall_time())
        self.last_wall = time.monotonic()
        self.next_t = self._after(sim.t)
        self.saved_t, self.saved_steps = sim.t, sim.steps
        self.count += 1
        self.seconds += time.perf_counter() - start
        if self.on_save is not None:
            self.on_save(sim)


def derived_table(sim: Simulation) -> dict:
    d = sim.derived.as_dict()
    d["n_fluid"] = int(sim.state.n)
    d["particle_mass_total"] = sim.total_mass0
    return d


LOCK_FILE = ".sloshsph.lock"


def _lock(folder: Path):
    """An exclusive lock on the run folder while a run writes it (released by the OS when
    the process dies): a resume of a run that is still going is refused."""
    if fcntl is None:
        return None
    fh = open(folder / LOCK_FILE, "a+")
    try:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        fh.close()
        raise RunInUseError(f"run folder {folder} is in use by a running sloshsph process") from None
    except OSError:  # a file system without locks (some NFS set-ups): run unlocked
        fh.close()
        return None
    return fh


def _outputs(folder: Path, sim: Simulation, counters: dict | None):
    cfg = sim.cfg
    d = sim.derived
    attrs = dict(omega=d.omega, omega1=d.omega1, period=d.period, fill_depth=d.fill_depth,
                 case=cfg.name)
    kinds = [ProbeOutput]
    if cfg.output.surface_interval > 0:
        kinds.append(SurfaceOutput)
    if cfg.output.snapshot_interval > 0:
        kinds.append(SnapshotOutput)
    outputs = []
    for kind in kinds:
        resume = None if counters is None else int(counters.get(kind.name, 0))
        outputs.append(kind(folder, sim, attrs, resume))
    return outputs


def execute(cfg, out=None, overwrite: bool = False, quiet: bool = False):
    """Run ``cfg`` into the folder ``out`` (default runs/<name>); returns a RunHandle."""
    from .config import config_to_toml

    target = Path(out) if out is not None else Path("runs") / cfg.name
    if overwrite and (target / LOCK_FILE).is_file():
        _unlock(_lock(target))  # RunInUseError before deleting a live run's files
    folder = prepare_run_folder(target, overwrite)
    lock = _lock(folder)
    with _setting_up(folder, lock):
        logger = setup_run_log(folder / "log.txt")
        sim = Simulation(cfg)
        d = sim.derived
        _atomic_write_text(folder / "config.toml", config_to_toml(cfg, derived_table(sim)))
        logger.info("sloshsph %s: case %s, %d fluid particles, dx = %.4g m, h = %.4g m, "
                    "c0 = %.4g m/s, duration %.4g s", __version__, cfg.name, sim.state.n, d.dx,
                    d.h, d.c0, d.duration)
        outputs = _outputs(folder, sim, None)
        summary = dict(status="running", version=__version__, case=cfg.name,
                       n_fluid=int(sim.state.n))
        write_summary(folder / "summary.json", summary)
    return _drive(folder, sim, outputs, logger, summary, quiet, 0.0, lock)


def _unlock(lock) -> None:
    if lock is not None:
        lock.close()


@contextmanager
def _setting_up(folder: Path, lock):
    """Setting up a run folder: on any failure release the folder's lock; an OSError
    becomes an OutputError naming the folder."""
    try:
        yield
    except OSError as exc:
        _unlock(lock)
        raise OutputError(f"cannot write the run folder {folder}: {exc}", exc.errno) from exc
    except BaseException:
        _unlock(lock)
        raise


def resume_run(path, overrides=None, quiet: bool = False):
    """Continue the run in ``path`` from its newest checkpoint to its end.

    ResumeError (a ConfigError, exit status 2) if ``path`` is not a run folder, is
    completed, is in use, or has no readable checkpoint; ConfigError naming the key if its
    configuration (with ``overrides``) differs from the checkpoint's in anything but
    run.threads, [checkpoint] and [watchdog].
    """
    from .config import config_to_toml, load_config

    folder = Path(path)
    if not (folder / "config.toml").is_file():
        raise ResumeError(f"{folder} is not a sloshsph run folder (no config.toml)")
    try:
        previous = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        previous = {}
    if previous.get("status") == "completed":
        raise ResumeError(f"run {folder} is completed; there is nothing to resume (start it "
                          "again with --overwrite, or choose another --out)")
    try:
        check_writable(folder)
    except RunFolderError as e:
        raise ResumeError(str(e)) from None
    lock = _lock(folder)
    with _setting_up(folder, lock):
        cfg = load_config(folder, overrides)
        ckpt = read_checkpoint(folder)
        check_same_config(checkpoint_config(ckpt), cfg, f"{ckpt['path'].name}")
        logger = setup_run_log(folder / "log.txt")
        sim = Simulation(cfg)
        try:
            sim.restore({"arrays": ckpt["arrays"], "t": ckpt["t"], "steps": ckpt["steps"],
                         "dt": ckpt["dt"], "diag": ckpt["diagnostics"]})
        except (ValueError, TypeError) as e:
            raise ResumeError(f"{ckpt['path']} does not fit {folder}/config.toml: {e}") from None
        if sim.t >= sim.derived.duration - 1e-9 * max(sim.derived.duration, 1.0):
            raise ResumeError(f"run {folder} reached its end (t = {sim.t:.6g} s) at its last "
                              "checkpoint; nothing to resume")
        try:
            outputs = _outputs(folder, sim, ckpt["counters"])
        except (FileNotFoundError, ValueError) as e:
            raise ResumeError(f"cannot continue the outputs of {folder}: {e}") from None
        eps = 1e-9 * max(sim.derived.duration, 1.0)
        for o in outputs:  # the files end exactly at the checkpoint's last sample
            k = o.schedule.k
            if k and abs(o.writer.last_time - (k - 1) * o.schedule.interval) > eps:
                raise ResumeError(f"{o.writer.path.name} of {folder} does not end at its "
                                  f"checkpoint's sample {k - 1} (t = {o.writer.last_time!r})")
        (folder / FAILED_STATE).unlink(missing_ok=True)  # of the failure being resumed
        _atomic_write_text(folder / "config.toml", config_to_toml(cfg, derived_table(sim)))
        logger.info("sloshsph %s: resuming %s (was %s) from %s at t = %.6g s, step %d",
                    __version__, folder, previous.get("status", "unknown"), ckpt["path"].name,
                    sim.t, sim.steps)
        resumed = list(previous.get("resumed", []))
        resumed.append(dict(from_t=sim.t, from_steps=sim.steps,
                            previous_status=previous.get("status"),
                            checkpoint=ckpt["path"].name))
        summary = dict(status="running", version=__version__, case=cfg.name,
                       n_fluid=int(sim.state.n), resumed=resumed)
        write_summary(folder / "summary.json", summary)
    return _drive(folder, sim, outputs, logger, summary, quiet, float(ckpt["wall_time_s"]), lock)


def _drive(folder: Path, sim: Simulation, outputs, logger, summary: dict, quiet: bool,
           wall_before: float, lock):
    """Advance ``sim`` to its end with outputs, progress and checkpoints; record how it
    ended in summary.json; raise SimulationError, OutputError or KeyboardInterrupt unless
    it completed."""
    from .runfolder import open_run

    cfg = sim.cfg
    d = sim.derived
    wall0 = time.perf_counter()

    def wall_time() -> float:
        return wall_before + time.perf_counter() - wall0

    def progress_summary(s: Simulation) -> None:  # every checkpoint: where the run is
        summary.update(simulated_time_s=s.t, steps=s.steps, wall_time_s=wall_time(),
                       checkpoint=dict(file=CHECKPOINT, t=s.t, steps=s.steps))
        write_summary(folder / "summary.json", summary)

    stop = _StopRequest()
    progress = Progress(sim, d.duration, logger, quiet)
    checkpointer = Checkpointer(folder, sim, outputs, stop, wall_time, progress_summary)
    status, error, failure, cause = "failed", None, None, None  # never "completed" by accident
    try:
        with _stop_signals(stop):
            try:
                sim.advance(d.duration, outputs=outputs, callbacks=[progress, checkpointer])
                status = "completed"
            except SimulationError as exc:
                status, error, failure, cause = "failed", str(exc), exc.details(), exc
                logger.error("run failed: %s", exc)
                try:
                    path = write_failed_state(folder, sim, exc)
                    logger.error("state before the failing step saved to %s", path.name)
                except OSError as e:
                    logger.error("could not save %s: %s", FAILED_STATE, e)
            except _Stopped as exc:
                status, error = "interrupted", f"interrupted by {exc.args[0]}"
                logger.warning("run interrupted (%s) at t = %.6g s", exc.args[0], sim.t)
            except KeyboardInterrupt:
                status, error = "interrupted", "interrupted (forced: no final checkpoint)"
                logger.warning("run interrupted at once at t = %.6g s", sim.t)
            except OSError as exc:
                error = str(exc) if isinstance(exc, OutputError) else (
                    f"cannot write the run folder {folder}: {exc}")
                status, cause = "failed", exc
                logger.error("run failed: %s", error)
            except BaseException as exc:
                error = f"{type(exc).__name__}: {exc}"
                logger.exception("run failed")
                raise
            finally:
                progress.close(sim)
                for o in outputs:
                    try:
                        o.close()
                    except OSError as exc:  # a full disk on the last flush
                        logger.error("closing %s failed: %s", o.writer.path.name, exc)
                        if status == "completed":
                            status, cause, error = "failed", exc, str(exc)
                if status == "completed" or (status == "interrupted" and
                                             error.startswith("interrupted by")):
                    try:  # the outputs are closed, so flushed: the counters hold
                        checkpointer.save(sim, flush=False)
                    except OSError as exc:
                        logger.error("final checkpoint failed: %s", exc)
                        if status == "interrupted":
                            error += f"; the final checkpoint failed ({exc})"
                _finish_summary(folder, sim, summary, status, error, failure, checkpointer,
                                wall_time(), logger)
    finally:
        _unlock(lock)
    if status == "failed":
        if isinstance(cause, SimulationError):
            raise cause
        if isinstance(cause, OSError):
            raise OutputError(error, cause.errno) from cause
        raise SimulationError(error)
    if status == "interrupted":
        raise KeyboardInterrupt
    try:
        from .report.plots import plot_probes
        plot_probes(folder / "probes.nc", folder / "probes.png", title=cfg.name)
    except Exception as exc:  # a plot must never lose a finished run
        logger.warning("probe plot failed: %s", exc)
    return open_run(folder)


def _finish_summary(folder, sim, summary, status, error, failure, checkpointer, wall,
                    logger) -> None:
    mass = float(sim.state.mass.sum())
    summary.update(
        status=status, wall_time_s=wall, steps=sim.steps, simulated_time_s=sim.t,
        n_ghost_last=sim.diag.n_ghost,
        diagnostics=dict(mass_error=abs(mass - sim.total_mass0) / sim.total_mass0,
                         **sim.diag.as_dict()),
    )
    summary.pop("checkpoint", None)
    if checkpointer.saved_t is not None:
        summary["checkpoint"] = dict(file=CHECKPOINT, t=checkpointer.saved_t,
                                     steps=checkpointer.saved_steps,
                                     written=checkpointer.count,
                                     wall_time_s=checkpointer.seconds)
    elif (folder / CHECKPOINT).is_file():
        try:
            ck = read_checkpoint(folder)
            summary["checkpoint"] = dict(file=ck["path"].name, t=ck["t"], steps=ck["steps"])
        except Exception:
            pass
    if error:
        summary["error"] = error
    if failure:
        summary["failure"] = failure
    if sim.diag.max_u_over_c0 > 0.1:
        logger.warning("max|u|/c0 reached %.3f (> 0.1, METHOD.md section 9): raise "
                       "numerics.sound_speed_factor for a weakly compressible flow",
                       sim.diag.max_u_over_c0)
    if sim.diag.reflected:
        logger.warning("%d particle crossings of a wall were mirrored back by the safety "
                       "net (thin layers at p ~ 0; fewer at finer resolution)",
                       sim.diag.reflected)
    try:
        write_summary(folder / "summary.json", summary)
    except OSError as exc:  # a full disk: the old summary (running) stays, never completed
        logger.error("cannot write summary.json: %s", exc)
    logger.info("%s after %d steps, t = %.4f s, wall %.1f s", status, sim.steps, sim.t, wall)
