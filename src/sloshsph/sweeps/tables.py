"""The sweep's summary table: one row per member, derived from its run folder only.

``out/summary.csv`` (empty cell = no value) and ``out/summary.nc`` (xarray, dimension
``member``), and reading summary.csv back (``sloshsph rao`` redraws its plots from it).
"""

from __future__ import annotations

import csv
import logging
import math
import os
from collections.abc import Mapping, Sequence
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis import classify_regime, member_metrics
from ..config import Config
from ..io.files import atomic_write
from ..io.runhandle import open_run
from .definition import Member, Sweep, cell

__all__ = ["SUMMARY_CSV", "SUMMARY_NC", "error_text", "member_row", "read_summary_csv",
           "write_summary_table"]

SUMMARY_CSV = "summary.csv"
SUMMARY_NC = "summary.nc"

_log = logging.getLogger("sloshsph.sweep")


def error_text(exc: BaseException) -> str:
    """A member's exception as one line (a cell of summary.csv); a SimulationError's own
    message is already the explanation, any other gets its type name in front."""
    from ..errors import SimulationError

    text = str(exc) if isinstance(exc, SimulationError) else f"{type(exc).__name__}: {exc}"
    return " ".join(text.split())  # one line: it is a cell of summary.csv


def _config_columns(cfg: Config) -> dict[str, float]:
    """The dimensionless position of a member in the seed's diagrams, from its configuration."""
    d = cfg.derived()
    length = cfg.tank.length
    swaying = cfg.motion.kind == "sway"
    return {
        "frequency_ratio": d.frequency_ratio if d.omega > 0 else math.nan,
        "depth_ratio": d.fill_depth / length,
        "amplitude_ratio": cfg.motion.amplitude / length if swaying else 0.0,
        "tank_length": length,
    }


def member_row(sweep: Sweep, member: Member, result: Mapping[str, str] | None) -> dict[str, Any]:
    """The table row of ``member``: its name, varied values, outcome (``result``; None for a
    member skipped because it completed before), position in the seed's diagrams and,
    once completed, the metrics of its run folder (``member_metrics``, ``classify_regime``)."""
    folder = sweep.out / member.name
    row: dict[str, Any] = {"member": member.name}
    row.update({key: cell(member.values[key]) for key in sweep.vary})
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
            row["error"] = f"metrics: {error_text(exc)}"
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
    "regime": ("1", "flow regime at the 5 cm probe (sloshsph.analysis.classify_regime)"),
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


def write_rows_csv(path: Path, rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """``rows`` as a CSV table at ``path`` (atomically): the columns in order of first
    appearance, an empty cell for a missing or NaN value. Returns the columns."""
    columns = _columns(rows)

    def fill(tmp: Path) -> None:
        with open(tmp, "w", newline="", encoding="utf-8") as f:
            writer = csv.writer(f)
            writer.writerow(columns)
            for row in rows:
                writer.writerow([_csv_cell(row.get(c)) for c in columns])

    atomic_write(path, fill)
    return columns


def write_summary_table(rows: Sequence[Mapping[str, Any]], out: Path, sweep: Sweep | None = None) -> None:
    """summary.csv (one row per member, empty cell = no value) and summary.nc (dim ``member``)."""
    columns = write_rows_csv(out / SUMMARY_CSV, rows)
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
    atomic_write(out / SUMMARY_NC, lambda tmp: ds.to_netcdf(tmp, engine="netcdf4"))


def _metric_attrs(column: str, sweep: Sweep | None) -> tuple[str, str]:
    if column.startswith("eta_mean_x"):
        return "m", (f"mean of eta over the periods of eta_max_mean at the probe "
                     f"{column[len('eta_mean_x'):]} m from the left wall")
    if column.startswith("eta_max_mean_x"):
        return "m", (f"mean over the steady periods (else the last 3) of the per-period maximum "
                     f"of eta at the probe {column[len('eta_max_mean_x'):]} m from the left wall "
                     f"(= mean_max_m of the member's report/metrics.json)")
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
