"""A measured tank motion from a CSV file (``motion.kind = "table"``), read once, at the
configuration's edge (docs/method.md §8, M12d).

The file: ``#`` lines and blank lines are comments; the first other line is the header,
naming ``t`` (s) and any of ``x``, ``y`` (m, the pivot's displacement in the laboratory)
and ``theta_deg`` (degrees, counter-clockwise positive); then one row of numbers per
time, times increasing from t = 0 (the run's start). Any fault is one ConfigError
naming the file and the line, for the key ``motion.file``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from ..errors import ConfigError

__all__ = ["COLUMNS", "MotionTable", "read_motion_table"]

COLUMNS: tuple[str, ...] = ("t", "x", "y", "theta_deg")
"""The column names a motion table may have; ``t`` and one other at least."""

KEY = "motion.file"


@dataclass(frozen=True)
class MotionTable:
    """The columns of a motion table as read (``None`` for a column it does not have)."""

    path: str
    t: tuple[float, ...]
    x: tuple[float, ...] | None = None
    y: tuple[float, ...] | None = None
    theta_deg: tuple[float, ...] | None = None

    @property
    def end(self) -> float:
        """s, the last time of the table: a run may not go past it."""
        return self.t[-1]

    def chord_speed(self, radius: float) -> float:
        """m/s, the largest speed of a point ``radius`` from the pivot between two rows
        (pivot speed plus |theta'| radius, from the differences of the rows): the wall
        speed of the sound-speed estimate (config/derived.py)."""
        best = 0.0
        for k in range(1, len(self.t)):
            dt = self.t[k] - self.t[k - 1]
            dx = 0.0 if self.x is None else self.x[k] - self.x[k - 1]
            dy = 0.0 if self.y is None else self.y[k] - self.y[k - 1]
            dth = 0.0 if self.theta_deg is None else math.radians(self.theta_deg[k] - self.theta_deg[k - 1])
            best = max(best, (math.hypot(dx, dy) + abs(dth) * radius) / dt)
        return best


def _fail(path: str, line: int | None, what: str) -> ConfigError:
    where = f"{path}, line {line}" if line is not None else path
    return ConfigError(f"{where}: {what}", key=KEY)


def _lines(path: str) -> list[tuple[int, list[str]]]:
    """(line number, comma-separated fields) of every line that is not a comment."""
    try:
        text = Path(path).read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as e:
        raise _fail(path, None, f"not UTF-8 text (byte {e.start})") from None
    except OSError as e:
        raise ConfigError(f"cannot read the motion table {path}: {e.strerror or e}", key=KEY) from None
    rows = []
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if stripped and not stripped.startswith("#"):
            rows.append((number, [f.strip() for f in stripped.split(",")]))
    return rows


def _header(path: str, number: int, names: list[str]) -> list[str]:
    for name in names:
        if name not in COLUMNS:
            raise _fail(path, number, f"unknown column {name!r} in the header (allowed: "
                        f"{', '.join(COLUMNS)})")
        if names.count(name) > 1:
            raise _fail(path, number, f"column {name!r} is named twice in the header")
    if "t" not in names:
        raise _fail(path, number, f"the header names no 't' column (time, s); it names "
                    f"{', '.join(map(repr, names))}")
    if len(names) < 2:
        raise _fail(path, number, "the header names only 't'; give one of x, y, theta_deg too")
    return names


def _number(path: str, number: int, name: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise _fail(path, number, f"{text!r} in column {name!r} is not a number") from None
    if not math.isfinite(value):
        raise _fail(path, number, f"{text!r} in column {name!r} is not a finite number")
    return value


def read_motion_table(path: str) -> MotionTable:
    """The MotionTable of the CSV file ``path``; ConfigError naming the file and the line."""
    rows = _lines(path)
    if not rows:
        raise _fail(path, None, "no header row (t and any of x, y, theta_deg) and no data")
    (head_line, head), body = rows[0], rows[1:]
    names = _header(path, head_line, head)
    columns: dict[str, list[float]] = {name: [] for name in names}
    previous = None
    for number, fields in body:
        if len(fields) != len(names):
            raise _fail(path, number, f"{len(fields)} values, the header names {len(names)} "
                        f"({', '.join(names)})")
        values = {name: _number(path, number, name, text) for name, text in zip(names, fields)}
        t = values["t"]
        if previous is None and t != 0.0:
            raise _fail(path, number, f"the first row is at t = {t:g} s; the table must start "
                        "at t = 0, the run's start")
        if previous is not None and t <= previous:
            raise _fail(path, number, f"t = {t:g} s is not after the previous row's "
                        f"t = {previous:g} s (times must increase)")
        previous = t
        for name in names:
            columns[name].append(values[name])
    if len(body) < 2:
        last = body[0][0] if body else head_line
        raise _fail(path, last, f"{len(body)} data row{'s' if len(body) != 1 else ''}; a motion "
                    "table needs at least two")
    return MotionTable(path=str(path), **{name: tuple(v) for name, v in columns.items()})
