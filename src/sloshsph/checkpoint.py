"""Checkpoints, the state a run resumes from, and the failed state a watchdog stop leaves.

``checkpoint.npz`` (README, "Reliability") is a plain ``numpy.savez`` archive, readable
with ``numpy.load(path)`` and no pickles:

* ``x, y, u, v, logj, mass, dv0``: the particle arrays (float64, one entry per particle);
* ``meta``: a JSON text with ``format`` ("sloshsph-checkpoint"), ``format_version``,
  ``sloshsph`` (version), ``created`` (UTC), ``t``, ``steps``, ``dt``, ``diagnostics``
  (the running extremes of summary.json), ``counters`` (records written per output:
  ``probes``, ``surface``, ``particles``, i.e. their schedules' ``k``), ``wall_time_s``
  (wall time spent so far), ``config`` (the resolved configuration as TOML) and
  ``config_sha256`` (hash of what must not change on a resume).

Floats go through JSON as their shortest round-trip text, so t and dt come back exact.
Together with the configuration these are all a continuation needs: the scheme rebuilds its
neighbour structure at the start of every step, so a resumed run repeats the uninterrupted
one step for step.

A checkpoint is written atomically: a temporary file in the run folder, fsync, then the
previous ``checkpoint.npz`` is renamed ``checkpoint.prev.npz`` and the new one takes its
name (os.replace). Whenever the process dies, at least one complete checkpoint is left, and
:func:`read_checkpoint` falls back to the previous one if the newest cannot be read.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import tomllib
import zipfile
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from . import __version__
from .config import Config, ConfigError, config_to_toml

__all__ = [
    "CHECKPOINT",
    "FAILED_STATE",
    "PREVIOUS_CHECKPOINT",
    "ResumeError",
    "RunInUseError",
    "comparable_config",
    "config_difference",
    "read_checkpoint",
    "write_checkpoint",
    "write_failed_state",
]

CHECKPOINT = "checkpoint.npz"
PREVIOUS_CHECKPOINT = "checkpoint.prev.npz"
FAILED_STATE = "failed_state.npz"
FORMAT = "sloshsph-checkpoint"
FORMAT_VERSION = 1
ARRAYS = ("x", "y", "u", "v", "logj", "mass", "dv0")

#: configuration keys a resume may change: they do not alter the computed trajectory
#: (threads change round-off only; the watchdog only decides whether to stop)
RESUME_FREE = ("run.threads", "checkpoint", "watchdog")


class ResumeError(ConfigError):
    """The folder given to ``--resume`` cannot be resumed (exit status 2)."""


class RunInUseError(ResumeError):
    """Another process holds the run folder's lock: the run is still going."""


# ------------------------------------------------------------------ configuration


def comparable_config(cfg: Config) -> dict[str, Any]:
    """The configuration less the keys a resume may change (RESUME_FREE)."""
    data = cfg.model_dump(mode="json")
    for key in RESUME_FREE:
        *tables, leaf = key.split(".")
        node = data
        for t in tables:
            node = node.get(t, {})
        node.pop(leaf, None)
    return data


def config_digest(cfg: Config) -> str:
    text = json.dumps(comparable_config(cfg), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def config_difference(a: Any, b: Any, prefix: str = "") -> tuple[str, Any, Any] | None:
    """The first dotted key whose value differs between two nested dicts (or None)."""
    if isinstance(a, dict) and isinstance(b, dict):
        for key in list(a) + [k for k in b if k not in a]:
            found = config_difference(a.get(key), b.get(key), f"{prefix}{key}.")
            if found is not None:
                return found
        return None
    return None if a == b else (prefix.rstrip("."), a, b)


def check_same_config(saved: Config, now: Config, where: str) -> None:
    """ConfigError naming the first key of ``now`` that differs from ``saved``."""
    diff = config_difference(comparable_config(saved), comparable_config(now))
    if diff is not None:
        key, was, is_ = diff
        raise ConfigError(
            f"differs from the configuration {where} was run with ({was!r} then, {is_!r} now); "
            f"a resume may change only {', '.join(RESUME_FREE)}", key=key)


# ------------------------------------------------------------------ writing


def _atomic_savez(path: Path, arrays: dict[str, np.ndarray], rotate_to: Path | None = None) -> None:
    """np.savez into a temporary file beside ``path``, fsync, then os.replace; with
    ``rotate_to`` the existing ``path`` is first renamed to it (the previous one kept)."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **arrays)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)
        if rotate_to is not None and path.exists():
            os.replace(path, rotate_to)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    try:
        dfd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    except OSError:
        pass


def write_checkpoint(folder: str | os.PathLike, sim, counters: dict[str, int],
                     wall_time_s: float) -> Path:
    """Write ``folder/checkpoint.npz`` for ``sim`` at a step boundary; the outputs must
    have been flushed, so that their files hold every record ``counters`` counts."""
    folder = Path(folder)
    snap = sim.snapshot()
    meta = dict(format=FORMAT, format_version=FORMAT_VERSION, sloshsph=__version__,
                created=datetime.now(timezone.utc).isoformat(timespec="seconds"),
                t=snap["t"], steps=snap["steps"], dt=snap["dt"], diagnostics=snap["diag"],
                counters={k: int(v) for k, v in counters.items()}, wall_time_s=float(wall_time_s),
                config=config_to_toml(sim.cfg), config_sha256=config_digest(sim.cfg))
    arrays = {k: np.asarray(v, dtype=np.float64) for k, v in snap["arrays"].items()}
    path = folder / CHECKPOINT
    _atomic_savez(path, {"meta": np.array(json.dumps(meta)), **arrays},
                  rotate_to=folder / PREVIOUS_CHECKPOINT)
    return path


def write_failed_state(folder: str | os.PathLike, sim, error) -> Path:
    """``folder/failed_state.npz`` after a watchdog stop: the state just before the failing
    step (``x, y, u, v, logj, rho`` at ``t_before``; the last state the watchdog passed),
    the state when it fired (``failed_x``, ...), ``mass``, ``dv0`` and a JSON ``meta``
    with the message, the cause and the particle."""
    folder = Path(folder)
    t_before, steps_before, before = sim.previous
    s = sim.state
    arrays: dict[str, np.ndarray] = {}
    for prefix, state in (("", before), ("failed_", s.arrays())):
        for name, values in zip(("x", "y", "u", "v", "logj"), state):
            arrays[prefix + name] = np.asarray(values, dtype=np.float64)
        with np.errstate(all="ignore"):
            arrays[prefix + "rho"] = s.mass / (s.dv0 * np.exp(arrays[prefix + "logj"]))
    arrays["mass"], arrays["dv0"] = s.mass, s.dv0
    details = error.details() if hasattr(error, "details") else {}
    meta = dict(format="sloshsph-failed-state", sloshsph=__version__, message=str(error),
                t_before=t_before, steps_before=steps_before, t_failed=sim.t,
                steps_failed=sim.steps, **{f"failure_{k}": v for k, v in details.items()},
                config=config_to_toml(sim.cfg))
    path = folder / FAILED_STATE
    _atomic_savez(path, {"meta": np.array(json.dumps(meta)), **arrays})
    return path


# ------------------------------------------------------------------ reading


def _load(path: Path) -> dict[str, Any]:
    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(str(z["meta"][()]))
        if meta.get("format") != FORMAT:
            raise ValueError("not a sloshsph checkpoint")
        if int(meta.get("format_version", 0)) > FORMAT_VERSION:
            raise ValueError(f"format version {meta['format_version']} is newer than this "
                             f"sloshsph ({__version__}) reads")
        arrays = {k: np.array(z[k], dtype=np.float64) for k in ARRAYS}
    n = arrays["x"].shape
    if len(n) != 1 or any(a.shape != n for a in arrays.values()):
        raise ValueError("particle arrays of different lengths")
    meta["arrays"] = arrays
    meta["path"] = path
    return meta


def read_checkpoint(folder: str | os.PathLike) -> dict[str, Any]:
    """The newest readable checkpoint of a run folder (checkpoint.npz, else
    checkpoint.prev.npz) as a dict: the meta keys, ``arrays`` and ``path``."""
    folder = Path(folder)
    problems = []
    for name in (CHECKPOINT, PREVIOUS_CHECKPOINT):
        path = folder / name
        if not path.is_file():
            continue
        try:
            return _load(path)
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as e:
            problems.append(f"{name}: {e}")
    if problems:
        raise ResumeError(f"no readable checkpoint in {folder} ({'; '.join(problems)})")
    raise ResumeError(f"{folder} has no checkpoint ({CHECKPOINT}): the run stopped before its "
                      f"first one; start it again with --overwrite")


def checkpoint_config(ckpt: dict[str, Any]) -> Config:
    """The configuration stored in a checkpoint, validated."""
    data = tomllib.loads(ckpt["config"])
    data.pop("derived", None)
    try:
        return Config.model_validate(data)
    except Exception as e:  # a checkpoint of another version with other keys
        raise ResumeError(f"{ckpt['path']}: its configuration no longer validates ({e})") from None
