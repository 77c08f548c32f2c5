"""Experiment records for ``sloshsph report --experiment``: a wave-probe record (``eta``, m)
or a wall-pressure record (``p``, Pa gauge), read from CSV and checked."""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path

import numpy as np

from ..errors import ExperimentError

__all__ = ["RECORDS", "load_experiment"]

#: the value column of each kind of record: (kind, unit)
RECORDS = {"eta": ("wave", "m"), "p": ("pressure", "Pa")}


def load_experiment(path: str | os.PathLike, period: float | None = None) -> dict[str, np.ndarray]:
    """Read an experiment's record: {"kind": "wave", "t_over_T": ..., "eta": ...} (eta in
    m) for a probe record, {"kind": "pressure", "t_over_T": ..., "p": ...} (p in Pa, gauge)
    for a wall-pressure record.

    The file is CSV with a header row; lines starting with ``#`` and blank lines are
    skipped. Columns: exactly one value column, ``eta`` (m above the still level) or ``p``
    (Pa), and exactly one time column, ``t`` (s, converted with ``period``) or ``t_over_T``.
    Other columns are ignored. Every value must be a finite number, time strictly
    increasing, and |eta| at most 1 m (a record in mm is refused rather than drawn 1000
    times too large). Raises ExperimentError naming the file, and the line and column where
    relevant.
    """
    path = Path(path)
    name = str(path)
    if not path.is_file():
        what = "is not a file" if path.exists() else "does not exist"
        raise ExperimentError(f"experiment file {name!r} {what}")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as e:
        raise ExperimentError(f"experiment file {name!r} cannot be read: {e}") from None
    rows = [(n, row) for n, row in enumerate(csv.reader(text.splitlines()), start=1)
            if row and any(cell.strip() for cell in row) and not row[0].lstrip().startswith("#")]
    if not rows:
        raise ExperimentError(f"experiment file {name!r} is empty (expected a header row "
                              "with columns eta or p, and t or t_over_T)")
    header_line, header = rows[0]
    columns = [cell.strip() for cell in header]
    values = [c for c in RECORDS if c in columns]
    if len(values) != 1:
        what = (f"no column 'eta' (m, a wave record) or 'p' (Pa, a pressure record) in the header "
                f"(line {header_line}: {', '.join(columns)})" if not values else
                "both the columns 'eta' and 'p'; give one record per file")
        raise ExperimentError(f"experiment file {name!r}: {what}")
    value_col = values[0]
    has_t, has_tt = "t" in columns, "t_over_T" in columns
    if has_t == has_tt:
        what = "both" if has_t else "neither"
        raise ExperimentError(f"experiment file {name!r} has {what} of the time columns 't' (s) "
                              "and 't_over_T'; give exactly one")
    time_col = "t" if has_t else "t_over_T"
    t, value = _columns(name, rows[1:], columns, (time_col, value_col))
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        line = rows[1 + int(bad[0]) + 1][0]
        raise ExperimentError(f"experiment file {name!r}, line {line}: column {time_col!r} "
                              "must increase strictly")
    if value_col == "eta" and np.max(np.abs(value)) > 1.0:
        raise ExperimentError(f"experiment file {name!r}: |eta| reaches {np.max(np.abs(value)):g}; "
                              "eta must be in metres (is the file in mm?)")
    if time_col == "t":
        if period is None or not (math.isfinite(period) and period > 0):
            raise ExperimentError(f"experiment file {name!r} gives t in s but the run has no "
                                  "forcing period to convert it; give t_over_T")
        t = t / period
    return {"kind": RECORDS[value_col][0], "t_over_T": t, value_col: value}


def _columns(name: str, rows, columns: list[str], wanted: tuple[str, str]):
    """The ``wanted`` columns of the data ``rows`` as float arrays (at least 2 rows)."""
    index = [columns.index(c) for c in wanted]
    out: tuple[list[float], list[float]] = ([], [])
    for line, row in rows:
        if len(row) != len(columns):
            raise ExperimentError(f"experiment file {name!r}, line {line}: {len(row)} fields, "
                                  f"the header has {len(columns)}")
        for col, i, store in zip(wanted, index, out):
            cell = row[i].strip()
            try:
                value = float(cell)
            except ValueError:
                raise ExperimentError(f"experiment file {name!r}, line {line}, column {col!r}: "
                                      f"{cell!r} is not a number") from None
            if not math.isfinite(value):
                raise ExperimentError(f"experiment file {name!r}, line {line}, column {col!r}: "
                                      f"{cell!r} is not a finite number")
            store.append(value)
    if len(out[0]) < 2:
        raise ExperimentError(f"experiment file {name!r} has {len(out[0])} data rows; need at least 2")
    return np.array(out[0]), np.array(out[1])
