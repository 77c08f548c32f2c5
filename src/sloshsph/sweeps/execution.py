"""Running a sweep: members as dask.distributed tasks (those on the device batched in this
process instead: sweeps/batched.py), reruns that skip finished work, and the progress
display. The design choices are in the package docstring.
"""

from __future__ import annotations

import logging
import os
import socket
import time
import uuid
from collections.abc import Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..config import MACHINE_FREE, Config, comparable, load_config
from ..errors import ConfigError
from ..errors import SweepSchedulerError
from ..io.runhandle import open_run
from .batched import run_batched
from .definition import Member, Sweep, write_sweep_record
from .tables import SUMMARY_CSV, SUMMARY_NC, error_text, member_row, write_summary_table

__all__ = ["SweepResult", "run_sweep"]

_log = logging.getLogger("sloshsph.sweep")


@dataclass
class SweepResult:
    """What a sweep produced: the table rows (also in summary.csv) and the counts."""

    out: Path
    rows: list[dict[str, Any]]
    ran: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    resumed: list[str] = field(default_factory=list)
    only: list[str] | None = None

    @property
    def failed(self) -> list[str]:
        """Members not completed (with ``only``: among those selected)."""
        return [r["member"] for r in self.rows if r["status"] != "completed"
                and (self.only is None or r["member"] in self.only)]

    @property
    def summary_csv(self) -> Path:
        return self.out / SUMMARY_CSV

    @property
    def summary_nc(self) -> Path:
        return self.out / SUMMARY_NC


def run_sweep(sweep: Sweep, *, scheduler: str | None = None, client: Any = None,
              n_workers: int | None = None, quiet: bool = False,
              only: Sequence[str] | None = None) -> SweepResult:
    """Run the members not yet completed, then write ``out/summary.csv`` and ``summary.nc``.

    ``scheduler``: address of a running dask scheduler (``tcp://host:8786``); ``client``: a
    ``distributed.Client`` to use as it is (not closed here); neither: a LocalCluster of
    ``n_workers`` processes (default: one per core, at most one per member to run), closed
    at the end. A member's exception is recorded, never raised. The run folders must be on
    a file system the workers and this process share. ``only``: names of the members to
    run (ConfigError for a name not in the sweep); the table still has every member.
    Members with ``run.device = "cuda"`` run here, batched on the device
    (sweeps/batched.py), before the others go to dask; with ``scheduler`` or ``client``
    they are dask tasks too (each worker its own device).
    """
    names = [m.name for m in sweep.members]
    if only is not None:
        unknown = [n for n in only if n not in names]
        if unknown:
            raise ConfigError(f"{unknown[0]!r} is not a member of this sweep; members: "
                              f"{', '.join(names)}", key="--only")
        only = list(dict.fromkeys(only))
    out = sweep.out
    out.mkdir(parents=True, exist_ok=True)
    write_sweep_record(sweep)
    outcome: dict[str, dict[str, str]] = {}
    pending: list[Member] = []
    skipped: list[str] = []
    resumable: set[str] = set()
    for member in sweep.members:
        folder = out / member.name
        state = _previous_state(folder, member.config)
        if state == "completed":
            skipped.append(member.name)
        elif only is not None and member.name not in only:
            outcome[member.name] = {"status": state, "error": "not run (--only)"}
        else:
            pending.append(member)
            if _can_resume(folder, member.config, state):
                resumable.add(member.name)
    shown = len(sweep.members) if only is None else len(only)
    with _SweepProgress(shown, len(skipped) if only is None else
                        len([n for n in skipped if n in only]), quiet) as progress:
        here = scheduler is None and client is None
        on_device = [m for m in pending if here and m.config.run.device == "cuda"]
        if on_device:
            run_batched(on_device, out, outcome, progress, resumable, _run_member)
        on_dask = [m for m in pending if m not in on_device]
        if on_dask:
            with _connect(scheduler, client, n_workers, len(on_dask)) as (dask_client, threads):
                _submit_and_wait(dask_client, on_dask, out, threads, outcome, progress, resumable)
    rows = [member_row(sweep, m, outcome.get(m.name)) for m in sweep.members]
    write_summary_table(rows, out, sweep)
    return SweepResult(out=out, rows=rows, ran=[m.name for m in pending], skipped=skipped,
                       resumed=[n for n, r in outcome.items() if r.get("resumed")], only=only)


def _submit_and_wait(client, pending, out, threads, outcome, progress, resumable=frozenset()) -> None:
    from distributed import as_completed

    token = uuid.uuid4().hex[:8]  # task keys unique on a long-lived shared scheduler
    futures = {}
    for member in pending:
        cfg = member.config
        if cfg.run.threads == 0:  # the sweep did not choose: fill the host, never more
            cfg = cfg.with_overrides({"run.threads": threads})
        folder = (out / member.name).resolve()  # workers may have another cwd
        future = client.submit(_run_member, cfg, str(folder), member.name in resumable,
                               pure=False, key=f"sloshsph-{member.name}-{token}")
        futures[future] = member
    try:
        for future in as_completed(list(futures)):
            member = futures[future]
            try:
                result = future.result()
            except Exception as exc:  # the task itself died (worker killed, lost, ...)
                result = {"status": "failed", "error": error_text(exc)}
            outcome[member.name] = result
            progress.member_done(member.name, result)
    except BaseException:
        client.cancel(list(futures))
        raise


def _run_member(cfg: Config, folder: str, resume: bool = False) -> dict[str, Any]:
    """The task: run one member into its folder, or with ``resume`` continue it from its
    checkpoint (afresh if that cannot be read); an exception becomes a 'failed' record.

    Whether to resume is looked at again when the task starts: a task the scheduler gives
    to another worker after losing the first one (killed, out of memory) finds the folder
    its first try left, ``running`` with a checkpoint, and continues from there."""
    from ..errors import ResumeError, RunInUseError
    from ..api import resume as resume_run, run
    from ..schemes import PARTICLES, family

    # probes.png costs as much as a depth-averaged member's run (~0.6-1.5 s of CPU at 8
    # periods); the sweep's own rao.png shows those members, so it is left out for them
    plot = family(cfg.numerics.scheme) == PARTICLES
    try:
        path = Path(folder)
        if not resume:
            resume = _can_resume(path, cfg, _previous_state(path, cfg))
        if resume:
            try:
                resume_run(folder, overrides={"run.threads": cfg.run.threads}, quiet=True,
                           plot=plot)
                return {"status": "completed", "error": "", "resumed": True}
            except RunInUseError:
                raise
            except ResumeError as exc:  # e.g. no readable checkpoint: start over
                _log.warning("cannot resume %s (%s); running it afresh", folder, exc)
        run(cfg, folder, overwrite=True, quiet=True, plot=plot)
    except Exception as exc:
        return {"status": "failed", "error": error_text(exc)}
    return {"status": "completed", "error": ""}


def _can_resume(folder: Path, cfg: Config, state: str) -> bool:
    """An interrupted or killed member with a checkpoint and this member's configuration."""
    from ..io.checkpoint import CHECKPOINT, PREVIOUS_CHECKPOINT

    if state not in ("interrupted", "running"):
        return False
    if not any((folder / n).is_file() for n in (CHECKPOINT, PREVIOUS_CHECKPOINT)):
        return False
    try:
        return comparable(load_config(folder), MACHINE_FREE) == comparable(cfg, MACHINE_FREE)
    except ConfigError:
        return False


def _previous_state(folder: Path, cfg: Config) -> str:
    """'completed' if ``folder`` holds a finished run of exactly ``cfg``; else why not."""
    try:
        status = open_run(folder).status
    except FileNotFoundError:
        return "new"
    if status != "completed":
        return status or "unfinished"
    try:
        saved = load_config(folder)
    except ConfigError:
        return "changed"
    return "completed" if comparable(saved, MACHINE_FREE) == comparable(cfg, MACHINE_FREE) else "changed"


# ------------------------------------------------------------------- cluster sizing


def _host_cores() -> tuple[str, int]:
    """(host name, usable cores) of the process it runs in; runs on each dask worker."""
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cores = os.cpu_count() or 1
    return socket.gethostname(), max(1, cores)


def _threads_per_task(client) -> int:
    """Numba threads per member so that, on every host, task slots x threads <= cores."""
    try:
        hosts = client.run(_host_cores)  # {worker address: (host, cores)}
        slots = client.nthreads()        # {worker address: dask threads}
    except Exception:
        return 1
    per_host: dict[str, list[int]] = {}
    for address, (host, cores) in hosts.items():
        entry = per_host.setdefault(host, [cores, 0])
        entry[1] += slots.get(address, 1)
    if not per_host:
        return 1
    return max(1, min(cores // max(n, 1) for cores, n in per_host.values()))


@contextmanager
def _connect(scheduler: str | None, client: Any, n_workers: int | None, n_pending: int):
    """Yield (client, numba threads per member); close only what was opened here."""
    if client is not None:
        yield client, _threads_per_task(client)
        return
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            remote = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as e:
            raise SweepSchedulerError(f"cannot connect to the dask scheduler at {scheduler}: {e}") from None
        try:
            yield remote, _threads_per_task(remote)
        finally:
            remote.close()
        return
    cores = _host_cores()[1]
    workers = n_workers or max(1, min(cores, n_pending))
    # no dashboard; the scheduler's small HTTP server on a free port, not on 8787 (which
    # another sweep, or any dask user on the machine, may hold)
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=None, scheduler_kwargs={"dashboard_address": ":0"},
                           silence_logs=logging.ERROR)
    local = Client(cluster)
    try:
        yield local, max(1, cores // workers)
    finally:
        local.close()
        cluster.close()


# ------------------------------------------------------------------------ progress


class _SweepProgress:
    """Members done / failed / skipped of the total, with a line per finished member."""

    def __init__(self, total: int, skipped: int, quiet: bool):
        self.total, self.skipped, self.quiet = total, skipped, quiet
        self.done = self.failed = 0
        self.start = time.perf_counter()
        self.bar = None

    def __enter__(self):
        if not self.quiet:
            from rich.progress import (BarColumn, Progress, TextColumn, TimeElapsedColumn,
                                       TimeRemainingColumn)

            self.bar = Progress(TextColumn("[bold]sweep"), BarColumn(),
                                TextColumn("{task.completed}/{task.total} members"),
                                TextColumn("{task.fields[counts]}"),
                                TextColumn("elapsed"), TimeElapsedColumn(),
                                # ETA from the members finished so far (rich's rate)
                                TextColumn("remaining"), TimeRemainingColumn())
            self.bar.start()
            self.task = self.bar.add_task("sweep", total=self.total, completed=self.skipped,
                                          counts=self._counts())
        return self

    def _counts(self) -> str:
        return f"{self.done} done, {self.failed} failed, {self.skipped} skipped"

    def member_done(self, name: str, result: Mapping[str, str]) -> None:
        if result["status"] == "completed":
            self.done += 1
        else:
            self.failed += 1
        _log.info("member %s %s %s", name, result["status"], result.get("error", ""))
        if self.bar is not None:
            elapsed = time.perf_counter() - self.start
            note = "" if result["status"] == "completed" else f": {result['error']}"
            self.bar.console.print(f"{name}: {result['status']} ({elapsed:.0f} s into the sweep){note}",
                                   markup=False, highlight=False)
            self.bar.update(self.task, advance=1, counts=self._counts())

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.stop()
        return False
