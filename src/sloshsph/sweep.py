"""Parameter sweeps: one run folder per member, each member a dask.distributed task.

A sweep file (docs/INTERFACE.md, "Reports and sweeps") names a base case, overrides for
every member (``[set]``) and lists of values (``[vary]``) whose Cartesian product gives
the members::

    base = "C47"                       # built-in case, or a case TOML relative to this file
    out = "sweeps/rao-h006"            # default sweeps/<file stem>, relative to the cwd
    [set]
    "run.periods" = 10
    [vary]
    "motion.frequency_ratio" = [0.8, 0.9, 1.0]

Everything is validated once, before any member runs: the sweep file's own keys and every
member's configuration (through :func:`sloshsph.config.load_config`), so a typo fails in
a second with a message naming the key, not after an hour on a cluster.

Design choices, and why:

* **One member per worker process, one dask thread per worker.** The solver parallelises
  inside a run (numba threads) and its run log is a process-wide logger, so two members
  must not share a process. A member's ``run.threads`` (unless the sweep sets it) is the
  cores of its host divided by the task slots dask has there, so workers x threads never
  exceeds the cores: on a 2-core machine, two workers running one-threaded members;
  with three members on 16 cores, three workers of five threads each.
* **Reruns skip finished work.** A member whose folder's summary.json says ``completed``
  and whose saved configuration equals the member's (``run.threads`` aside) is not run
  again; an interrupted or killed member (``interrupted`` or still ``running`` in its
  summary, with a checkpoint and the same configuration) resumes from its checkpoint
  (:func:`sloshsph.driver.resume`); anything else (new, failed, or a changed
  ``[set]``) is run into its folder again. So an interrupted sweep resumes by running the
  same command. ``only`` (``--only NAME``) runs just the named members, by the same rules.
* **A failing member fails alone.** Its exception is caught inside its task and recorded
  (``status = failed`` and the error text in the summary table); the other members finish
  and :func:`run_sweep` returns normally.
* **The table is derived from the run folders only** (``member_metrics``,
  ``classify_regime``), so skipped and freshly run members are measured the same way and
  either function can be replaced by a richer analysis without touching the runner.
"""

from __future__ import annotations

import csv
import hashlib
import itertools
import json
import logging
import math
import os
import re
import socket
import time
import tomllib
import uuid
from collections.abc import Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from .analysis import period_windows
from .config import BUILTIN_CASES, EXCLUSIVE_GROUPS, Config, load_config
from .errors import ConfigError
from .io.runhandle import RunHandle, open_run

__all__ = [
    "SWEEP_KEYS",
    "REGIMES",
    "Member",
    "Sweep",
    "SweepResult",
    "classify_regime",
    "load_sweep",
    "make_sweep",
    "member_metrics",
    "member_names",
    "read_summary_csv",
    "run_sweep",
]

SWEEP_KEYS = ("base", "out", "set", "vary")
"""The top-level keys of a sweep file; anything else is an error."""

SUMMARY_CSV = "summary.csv"
SUMMARY_NC = "summary.nc"
SWEEP_RECORD = "sweep.toml"

REGIMES = ("standing wave", "bore", "undular bore", "breaking")
"""What :func:`classify_regime` answers (or "unknown" when the signal cannot tell)."""

_log = logging.getLogger("sloshsph.sweep")


# ------------------------------------------------------------------------ definition


@dataclass(frozen=True)
class Member:
    """One point of the sweep: its folder name, varied values and validated configuration."""

    name: str
    values: dict[str, Any]
    config: Config


@dataclass(frozen=True)
class Sweep:
    """A validated sweep: the members run into ``out / member.name``."""

    base: str
    out: Path
    set: dict[str, Any]
    vary: dict[str, list[Any]]
    members: tuple[Member, ...]
    source: Path | None = None


def load_sweep(path: str | os.PathLike, out: str | os.PathLike | None = None) -> Sweep:
    """Read and validate a sweep file; ``out`` (the command's --out) replaces the file's."""
    path = Path(path)
    where = f" (in {path})"
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path}: invalid TOML: {e}") from None
    except OSError as e:
        raise ConfigError(f"cannot read sweep file {path}: {e.strerror or e}") from None
    unknown = [k for k in data if k not in SWEEP_KEYS]
    if unknown:
        raise ConfigError(f"unknown sweep key{where}; a sweep file has {', '.join(SWEEP_KEYS)}",
                          key=unknown[0])
    if "base" not in data:
        raise ConfigError(f"missing{where}: give a built-in case name ({', '.join(BUILTIN_CASES)}) "
                          "or the path of a case TOML file", key="base")
    base = data["base"]
    if not isinstance(base, str) or not base.strip():
        raise ConfigError(f"expected a case name or path, got {base!r}{where}", key="base")
    if base not in BUILTIN_CASES:
        candidate = Path(base)
        if not candidate.is_absolute():
            candidate = path.parent / candidate
        if candidate.exists() or "/" in base or "\\" in base or base.endswith(".toml"):
            base = str(candidate.resolve())
        # else: a bare name, maybe a case-folded built-in; load_config decides and explains
    if out is None:
        file_out = data.get("out")
        if file_out is not None and (not isinstance(file_out, str) or not file_out.strip()):
            raise ConfigError(f"expected a folder path, got {file_out!r}{where}", key="out")
        out = file_out if file_out is not None else Path("sweeps") / path.stem
    for table in ("set", "vary"):
        if table in data and not isinstance(data[table], Mapping):
            raise ConfigError(f"must be a table ([{table}]){where}", key=table)
    return make_sweep(base, data.get("vary", {}), data.get("set", {}), out=out, source=path)


def make_sweep(base: str | os.PathLike, vary: Mapping[str, Any], set: Mapping[str, Any] | None = None,
               out: str | os.PathLike | None = None, source: Path | None = None) -> Sweep:
    """Validate a sweep given as data; every member's configuration is built here.

    ``vary`` maps dotted keys (or nested tables) to non-empty lists; the members are their
    Cartesian product, the first key varying slowest. ``set`` applies to every member.
    """
    where = f" (in {source})" if source is not None else ""
    fixed = _flatten(set or {}, "set", where)
    varied = _flatten(vary, "vary", where)
    if not varied:
        raise ConfigError(f"no values to vary{where}: give [vary] at least one key with a list "
                          "of values (a sweep without variation is a plain `sloshsph run`)", key="vary")
    for key, values in varied.items():
        if not isinstance(values, list):
            raise ConfigError(f"expected a list of values, got {values!r}{where} "
                              f"(write [{_cell(values)}] for a single value)", key=f"vary.{key}")
        if not values:
            raise ConfigError(f"empty list{where}: give at least one value", key=f"vary.{key}")
        if key in fixed:
            raise ConfigError(f"set in both [set] and [vary]{where}; keep one", key=key)
        for group in EXCLUSIVE_GROUPS:
            other = next((k for k in group if k in fixed and key in group and k != key), None)
            if other is not None:
                raise ConfigError(f"[vary] gives {key} and [set] gives {other}: they are "
                                  f"alternatives{where}; keep one", key=key)
    keys = list(varied)
    points = [dict(zip(keys, combo)) for combo in itertools.product(*(varied[k] for k in keys))]
    names = member_names(points)
    base = str(base)
    members = []
    for name, values in zip(names, points):
        try:
            cfg = load_config(base, {**fixed, **values})
        except ConfigError as e:
            if e.key is None and "unknown case" in e.message:
                raise ConfigError(f"{e.message}{where}", key="base") from None
            point = ", ".join(f"{k} = {_cell(v)}" for k, v in values.items())
            raise ConfigError(f"{e.message} (sweep member {name}: {point}){where}", key=e.key) from None
        members.append(Member(name=name, values=values, config=cfg))
    out_path = Path(out) if out is not None else Path("sweeps") / (source.stem if source else "sweep")
    return Sweep(base=base, out=out_path, set=fixed, vary=varied, members=tuple(members),
                 source=source)


def _flatten(table: Mapping[str, Any], name: str, where: str, prefix: str = "") -> dict[str, Any]:
    """{"run": {"periods": 3}} and {"run.periods": 3} mean the same; no config leaf is a table."""
    flat: dict[str, Any] = {}
    for key, value in table.items():
        dotted = f"{prefix}{key}"
        if isinstance(value, Mapping):
            inner = _flatten(value, name, where, dotted + ".")
        else:
            inner = {dotted: value}
        for k, v in inner.items():
            if k in flat:
                raise ConfigError(f"given twice in [{name}]{where}", key=k)
            flat[k] = v
    return flat


# ----------------------------------------------------------------------- member names

_UNSAFE = re.compile(r"[^A-Za-z0-9._+-]+")
_MAX_PART = 40


def _name_value(value: Any) -> str:
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, (int, float)):
        text = repr(value)  # shortest round-trip form: distinct floats, distinct names
    elif isinstance(value, str):
        text = value
    else:
        text = json.dumps(value, separators=(",", ":"), sort_keys=True, default=str)
    text = _UNSAFE.sub("_", text).strip("._") or "_"
    if len(text) > _MAX_PART:
        digest = hashlib.sha1(text.encode()).hexdigest()[:8]
        text = f"{text[:_MAX_PART - 9]}~{digest}"
    return text


def member_names(points: Sequence[Mapping[str, Any]]) -> list[str]:
    """Folder names built from the varied values, e.g. ``frequency_ratio-0.9_amplitude-0.01``.

    Each part is the key's last component (the whole dotted key where two varied keys share
    it), ``-``, and the value (floats in their shortest round-trip form). Characters outside
    ``A-Z a-z 0-9 . _ + -`` become ``_``; a part longer than 40 characters is cut and
    given a hash. Names that still coincide (compared case-insensitively, for
    case-insensitive file systems) get ``~2``, ``~3``, ... in order, so a sweep file always
    maps to the same folders.
    """
    keys: list[str] = []
    for point in points:
        keys += [k for k in point if k not in keys]
    last = [k.split(".")[-1] for k in keys]
    label = {k: (short if last.count(short) == 1 else k) for k, short in zip(keys, last)}
    names: list[str] = []
    seen: dict[str, int] = {}
    for point in points:
        name = "_".join(f"{label[k]}-{_name_value(v)}" for k, v in point.items()) or "member"
        folded = name.lower()
        if folded in seen:
            seen[folded] += 1
            name = f"{name}~{seen[folded]}"
        else:
            seen[folded] = 1
        names.append(name)
    return names


def _cell(value: Any) -> Any:
    """A varied value as a table cell: scalars as they are, lists and tables as JSON text."""
    if isinstance(value, (bool, int, float, str)):
        return value
    return json.dumps(value, default=str)


# ------------------------------------------------------------------------- running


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
    _write_sweep_record(sweep)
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
        if pending:
            with _connect(scheduler, client, n_workers, len(pending)) as (dask_client, threads):
                _submit_and_wait(dask_client, pending, out, threads, outcome, progress, resumable)
    rows = [_member_row(sweep, m, outcome.get(m.name)) for m in sweep.members]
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
                result = {"status": "failed", "error": _error_text(exc)}
            outcome[member.name] = result
            progress.member_done(member.name, result)
    except BaseException:
        client.cancel(list(futures))
        raise


def _run_member(cfg: Config, folder: str, resume: bool = False) -> dict[str, Any]:
    """The task: run one member into its folder, or with ``resume`` continue it from its
    checkpoint (afresh if that cannot be read); an exception becomes a 'failed' record."""
    from .driver import resume as resume_run, run
    from .errors import ResumeError, RunInUseError

    try:
        if resume:
            try:
                resume_run(folder, overrides={"run.threads": cfg.run.threads}, quiet=True)
                return {"status": "completed", "error": "", "resumed": True}
            except RunInUseError:
                raise
            except ResumeError as exc:  # e.g. no readable checkpoint: start over
                _log.warning("cannot resume %s (%s); running it afresh", folder, exc)
        run(cfg, folder, overwrite=True, quiet=True)
    except Exception as exc:
        return {"status": "failed", "error": _error_text(exc)}
    return {"status": "completed", "error": ""}


def _can_resume(folder: Path, cfg: Config, state: str) -> bool:
    """An interrupted or killed member with a checkpoint and this member's configuration."""
    from .io.checkpoint import CHECKPOINT, PREVIOUS_CHECKPOINT

    if state not in ("interrupted", "running"):
        return False
    if not any((folder / n).is_file() for n in (CHECKPOINT, PREVIOUS_CHECKPOINT)):
        return False
    try:
        return _comparable(load_config(folder)) == _comparable(cfg)
    except ConfigError:
        return False


def _error_text(exc: BaseException) -> str:
    from .errors import SimulationError

    text = str(exc) if isinstance(exc, SimulationError) else f"{type(exc).__name__}: {exc}"
    return " ".join(text.split())  # one line: it is a cell of summary.csv


def _comparable(cfg: Config) -> dict[str, Any]:
    data = cfg.model_dump()
    data["run"].pop("threads", None)  # chosen per machine; the same physics either way
    return data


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
    return "completed" if _comparable(saved) == _comparable(cfg) else "changed"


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


class SweepSchedulerError(RuntimeError):
    """The dask scheduler given with --scheduler cannot be reached."""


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
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

            self.bar = Progress(TextColumn("[bold]sweep"), BarColumn(),
                                TextColumn("{task.completed}/{task.total} members"),
                                TextColumn("{task.fields[counts]}"), TimeElapsedColumn())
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


# ------------------------------------------------------------------------- metrics


def _period_windows(time_s: np.ndarray, period: float) -> list[np.ndarray]:
    """Index arrays of the complete forcing periods in the last half of the record.

    The windows of ``analysis.period_windows`` ([kT, (k+1)T), complete when the samples
    reach its end); the last half is the last max(1, n // 2) of n periods: the start-up
    transient is left out.
    """
    if time_s.size < 2 or not (math.isfinite(period) and period > 0):
        return []
    windows = period_windows(time_s, period)
    first = len(windows) - max(1, len(windows) // 2)
    return [w for w in windows[max(first, 0):] if w is not None and w.size >= 2]


def _probe_label(x: float) -> str:
    return f"x{x:g}"


def member_metrics(handle: RunHandle) -> dict[str, Any]:
    """Per-member numbers for the sweep table, from the run folder only.

    ``eta_max_mean_x<probe>`` (m): at each probe, the mean over the last half of the
    complete forcing periods of each period's maximum of eta (the seed's "average maximum
    wave height"); ``eta_mean_x<probe>`` (m): the mean of eta over the same periods (the
    mean level, which should stay near 0); ``wall_time_s``, ``steps``, ``max_u_over_c0``
    from summary.json.
    Replaceable: the table takes whatever keys this returns.
    """
    summary = handle.summary
    metrics: dict[str, Any] = {
        "wall_time_s": summary.get("wall_time_s"),
        "steps": summary.get("steps"),
        "max_u_over_c0": (summary.get("diagnostics") or {}).get("max_u_over_c0"),
    }
    probes = handle.probes
    t = np.asarray(probes["time"].values, float)
    windows = _period_windows(t, float(probes.attrs.get("period", math.nan)))
    eta = np.asarray(probes["eta"].transpose("probe_x", "time").values, float)
    for i, x in enumerate(np.asarray(probes["probe_x"].values, float)):
        maxima = [np.nanmax(eta[i, w]) if np.isfinite(eta[i, w]).any() else math.nan for w in windows]
        finite = [m for m in maxima if math.isfinite(m)]
        metrics[f"eta_max_mean_{_probe_label(x)}"] = float(np.mean(finite)) if finite else math.nan
        samples = eta[i, np.concatenate(windows)] if windows else np.array([])
        samples = samples[np.isfinite(samples)]
        metrics[f"eta_mean_{_probe_label(x)}"] = float(samples.mean()) if samples.size else math.nan
    return metrics


# Regime rule (classify_regime). Constants, and why:
STEEP_LAG_PERIODS = 1 / 40  # rise measured over T/40 (13 samples at C47's period): spans
                            # the probe's sample-to-sample jitter, short enough to see a front
STEEP_BORE = 3.0            # a sine scores 1; a step of the whole range within T/40 scores
                            # 1/sin(pi/40) = 12.7. Measured at 5 cm, omega/omega1 = 1.0, 6 per
                            # depth: 1.7 in the smooth first period, 5-8 once the bore forms
FRONT_MIN = 0.2            # and that rise must be at least 0.2 H: off resonance (omega/omega1
                            # = 1.6, 1.8) the coarse runs' small, irregular signals score S = 3-4
                            # with rises of 0.05-0.07 H; the bores at 1.0 rise by 0.5-0.7 H
PEAK_PROMINENCE = 0.25      # crests count if they stand out by a quarter of the period's range
PEAKS_UNDULAR = 1.5         # more than one crest per period on average: a wave train
JUMP_BREAKING = 1.6         # (H + max)/(H + min): Favre's undular bores exist up to a depth
                            # ratio of about 1.28 across the front; the reflection at the wall
                            # 5 cm away raises that to about 1.6 (shallow-water jump relations)
PROBE_X = 0.05              # m from the left wall: the seed's eta2 probe


def classify_regime(handle: RunHandle, probe_x: float = PROBE_X) -> str:
    """Flow regime from the shape of the probe signal nearest ``probe_x`` (m).

    Over the complete periods of the last half of the run, with a the half range of eta:

    1. front: the largest rise of eta over T/40 in each period; the steepness S is that
       rise over the rise of a sine of the same period and range (2 a sin(pi/40)). With the
       medians over the periods, S < 3 or a rise below 0.2 H: "standing wave".
    2. crests per period P (peaks with prominence >= a quarter of the range). P >= 1.5:
       "undular bore" (the wave train behind the front).
    3. jump J = (H + max eta)/(H + min eta), median over the periods. J >= 1.6: "breaking";
       otherwise "bore".

    "unknown" when there is no complete period or no finite signal. A crude rule from one
    probe; replace it freely (the sweep table takes whatever string it returns).
    """
    from scipy.signal import find_peaks

    probes = handle.probes
    xs = np.asarray(probes["probe_x"].values, float)
    if xs.size == 0:
        return "unknown"
    i = int(np.argmin(np.abs(xs - probe_x)))
    t = np.asarray(probes["time"].values, float)
    eta = np.asarray(probes["eta"].transpose("probe_x", "time").values[i], float)
    period = float(probes.attrs.get("period", math.nan))
    depth = float(probes.attrs.get("fill_depth", math.nan))
    windows = _period_windows(t, period)
    finite = np.isfinite(eta)
    if not windows or finite.sum() < 8 or not math.isfinite(depth):
        return "unknown"
    eta = np.interp(t, t[finite], eta[finite])  # a dry or splashed sample: bridge the gap
    step = float(np.median(np.diff(t)))
    lag = max(1, int(round(STEEP_LAG_PERIODS * period / step)))
    steep, front, jump, ranges = [], [], [], []
    for w in windows:
        seg = eta[w]
        lo, hi = float(seg.min()), float(seg.max())
        ranges.append(hi - lo)
        if hi - lo <= 1e-3 * depth:  # flat: nothing moves at the probe
            steep.append(0.0)
            front.append(0.0)
            jump.append(1.0)
            continue
        end = min(w[-1] + lag, eta.size - 1)
        window_eta = eta[w[0]:end + 1]
        rise = float(np.max(window_eta[lag:] - window_eta[:-lag])) if window_eta.size > lag else 0.0
        sine_rise = (hi - lo) * math.sin(math.pi * lag * step / period)
        steep.append(rise / sine_rise)
        front.append(rise / depth)
        jump.append((depth + hi) / (depth + lo) if depth + lo > 1e-3 * depth else math.inf)
    if np.median(steep) < STEEP_BORE or np.median(front) < FRONT_MIN:
        return "standing wave"
    span = eta[windows[0][0]:windows[-1][-1] + 1]
    peaks, _ = find_peaks(span, prominence=PEAK_PROMINENCE * float(np.median(ranges)))
    if peaks.size / len(windows) >= PEAKS_UNDULAR:
        return "undular bore"
    return "breaking" if np.median(jump) >= JUMP_BREAKING else "bore"


def _config_columns(cfg: Config) -> dict[str, float]:
    """The dimensionless position of a member in the seed's diagrams, from its configuration."""
    d = cfg.derived()
    length = cfg.tank.length
    swaying = cfg.motion.kind == "sway"
    return {
        "frequency_ratio": d.frequency_ratio if swaying else math.nan,
        "depth_ratio": d.fill_depth / length,
        "amplitude_ratio": cfg.motion.amplitude / length if swaying else 0.0,
        "tank_length": length,
    }


def _member_row(sweep: Sweep, member: Member, result: Mapping[str, str] | None) -> dict[str, Any]:
    folder = sweep.out / member.name
    row: dict[str, Any] = {"member": member.name}
    row.update({key: _cell(member.values[key]) for key in sweep.vary})
    if result is None:  # skipped: completed before
        result = {"status": "completed", "error": ""}
    row.update(status=result["status"], folder=member.name, error=result.get("error", ""))
    row.update(_config_columns(member.config))
    row["regime"] = ""
    if row["status"] == "completed":
        handle = open_run(folder)
        try:
            row.update(member_metrics(handle))
            row["regime"] = classify_regime(handle)
        except Exception as exc:  # a metric must never lose the table
            row["error"] = f"metrics: {_error_text(exc)}"
            _log.warning("metrics of %s failed: %s", member.name, exc)
    return row


# --------------------------------------------------------------------- the table

_COLUMN_ATTRS = {
    "member": ("1", "member name (its folder under the sweep folder)"),
    "status": ("1", "completed / failed / interrupted"),
    "folder": ("1", "run folder, relative to the sweep folder"),
    "error": ("1", "error text of a failed member"),
    "frequency_ratio": ("1", "forcing frequency over the first natural frequency, omega/omega1"),
    "depth_ratio": ("1", "fill depth over tank length, H/L"),
    "amplitude_ratio": ("1", "sway amplitude over tank length, A/L"),
    "tank_length": ("m", "tank length L"),
    "regime": ("1", "flow regime at the 5 cm probe (sloshsph.sweep.classify_regime)"),
    "wall_time_s": ("s", "wall-clock time of the run"),
    "steps": ("1", "time steps of the run"),
    "max_u_over_c0": ("1", "largest particle speed over the sound speed"),
}


def _columns(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    columns: list[str] = []
    for row in rows:
        columns += [k for k in row if k not in columns]
    return columns


def _csv_cell(value: Any) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def write_summary_table(rows: Sequence[Mapping[str, Any]], out: Path, sweep: Sweep | None = None) -> None:
    """summary.csv (one row per member, empty cell = no value) and summary.nc (dim ``member``)."""
    columns = _columns(rows)
    tmp = out / f".{SUMMARY_CSV}.tmp"
    with open(tmp, "w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_csv_cell(row.get(c)) for c in columns])
    os.replace(tmp, out / SUMMARY_CSV)
    _write_summary_nc(rows, columns, out, sweep)


def _write_summary_nc(rows, columns, out: Path, sweep: Sweep | None) -> None:
    import xarray as xr

    data_vars = {}
    for column in columns[1:]:
        values = [row.get(column) for row in rows]
        numeric = [v for v in values if v is not None and not (isinstance(v, float) and math.isnan(v))]
        if numeric and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in numeric):
            if len(numeric) == len(values) and all(isinstance(v, int) for v in numeric):
                array = np.array(values, dtype=np.int64)
            else:
                array = np.array([math.nan if v is None else float(v) for v in values])
        else:
            array = np.array(["" if v is None else _csv_cell(v) for v in values], dtype=object)
        units, long_name = _COLUMN_ATTRS.get(column, _metric_attrs(column, sweep))
        data_vars[column] = ("member", array, {"units": units, "long_name": long_name})
    names = [row["member"] for row in rows]
    ds = xr.Dataset(data_vars, coords={"member": ("member", np.array(names, dtype=object),
                                                  {"long_name": _COLUMN_ATTRS["member"][1]})})
    ds.attrs = {"Conventions": "CF-1.8", "title": "sloshsph sweep summary",
                "history": f"{datetime.now(timezone.utc).isoformat(timespec='seconds')} sloshsph sweep",
                "base": sweep.base if sweep else "",
                "varied": ", ".join(sweep.vary) if sweep else ""}
    tmp = out / f".{SUMMARY_NC}.tmp"
    ds.to_netcdf(tmp, engine="netcdf4")
    os.replace(tmp, out / SUMMARY_NC)


def _metric_attrs(column: str, sweep: Sweep | None) -> tuple[str, str]:
    if column.startswith("eta_mean_x"):
        return "m", (f"mean of eta over the last half of the periods at the probe "
                     f"{column[len('eta_mean_x'):]} m from the left wall")
    if column.startswith("eta_max_mean_x"):
        return "m", (f"mean over the last half of the periods of the per-period maximum of eta "
                     f"at the probe {column[len('eta_max_mean_x'):]} m from the left wall")
    if sweep is not None and column in sweep.vary:
        return "", f"varied configuration key {column}"
    return "", column


def read_summary_csv(path: str | os.PathLike) -> list[dict[str, Any]]:
    """summary.csv back as rows; numbers as floats (ints where integral), empty cells as None."""
    rows = []
    with open(path, newline="", encoding="utf-8") as f:
        for raw in csv.DictReader(f):
            row: dict[str, Any] = {}
            for key, text in raw.items():
                row[key] = _parse_cell(text)
            rows.append(row)
    return rows


def _parse_cell(text: str | None) -> Any:
    if text is None or text == "":
        return None
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def _write_sweep_record(sweep: Sweep) -> None:
    """out/sweep.toml: the sweep as run, itself a sweep file (``sloshsph sweep out/sweep.toml``
    reruns it into the same folder, skipping what is done)."""
    import tomli_w

    record = {"base": sweep.base, "out": str(sweep.out.resolve()), "set": dict(sweep.set),
              "vary": dict(sweep.vary)}
    header = "# the sweep whose members are in this folder"
    if sweep.source is not None:
        header += f"; from {sweep.source}"
    try:
        text = tomli_w.dumps(record)
    except (TypeError, ValueError):  # a value TOML cannot hold: the folder works without it
        return
    (sweep.out / SWEEP_RECORD).write_text(f"{header}\n{text}", encoding="utf-8")
