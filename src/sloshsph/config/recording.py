"""The sections of what a run records and watches: wave probes, wall-pressure sensors,
the run folder's output, checkpoints and the watchdog's limits.

Each section checks its own keys; what needs the tank as well (a probe inside it, a sensor
on a wall: :func:`_wall_point_problem`) is checked by schema.Config.
"""

from __future__ import annotations

from typing import Any

from pydantic import Field, field_validator, model_validator

from ..errors import ConfigError
from .base import _Section

__all__ = ["ON_WALL_TOLERANCE", "CheckpointConfig", "OutputConfig", "PressureConfig",
           "ProbesConfig", "WatchdogConfig"]


class ProbesConfig(_Section):
    """Wave probes: free-surface elevation at fixed x in tank axes."""

    x: tuple[float, ...] = Field((0.01, 0.05, 0.95, 0.99), min_length=1, description="m, probe positions from the left wall")
    interval: float = Field(0.005, gt=0, description="s, between probe samples")


#: m, how far a pressure sensor may lie from the wall it is on (a wall coordinate typed in
#: decimal is exact to far better; the estimator M17 does not see 1e-9 m)
ON_WALL_TOLERANCE = 1e-9


class PressureConfig(_Section):
    """Wall-pressure sensors and wall loads (docs/method.md §15): pressure.nc at the points,
    loads.nc from the pressure integrated along the walls, both every interval. Nothing is
    recorded without a [pressure] table."""

    interval: float = Field(0.005, gt=0, description="s, between pressure and load samples")
    radius: float | None = Field(
        None, gt=0, description="m, sensor averaging radius (M17; default the kernel support)"
    )
    loads: bool = Field(True, description="also write loads.nc: force and moment of the liquid on the tank (M18)")
    points: tuple[tuple[float, float], ...] = Field(
        (), description="m, [[x, y], ...] sensor positions in tank coordinates, on a wall"
    )

    @field_validator("points", mode="before")
    @classmethod
    def _pairs_as_tuples(cls, value: Any) -> Any:
        if isinstance(value, (list, tuple)):  # TOML arrays are lists; strict wants tuples
            return tuple(tuple(v) if isinstance(v, list) else v for v in value)
        return value


def _wall_point_problem(x: float, y: float, length: float, height: float) -> str | None:
    """Why (x, y) is not on a wall of the tank [0, L] x [0, Ht] (None if it is)."""
    tol = ON_WALL_TOLERANCE
    if not (-tol <= x <= length + tol and -tol <= y <= height + tol):
        return f"is outside the tank [0, {length}] x [0, {height}] m"
    distances = {"left wall (x = 0)": abs(x), f"right wall (x = {length})": abs(length - x),
                 "bottom (y = 0)": abs(y), f"lid (y = {height})": abs(height - y)}
    wall, d = min(distances.items(), key=lambda item: item[1])
    if d > tol:
        return f"is not on a wall: {d:.6g} m from the nearest, the {wall}"
    return None


class OutputConfig(_Section):
    """What the run folder receives, and how often."""

    snapshot_interval: float = Field(0.05, ge=0, description="s, between particle snapshots (0 = none)")
    surface_interval: float = Field(0.01, ge=0, description="s, between free-surface profiles eta(x) (0 = none)")
    surface_spacing: float | None = Field(
        None, gt=0, description="m, spacing of the eta(x) grid (default 2 dx)"
    )
    vtk: bool = Field(False, description="also write ParaView files (vtk/)")


class CheckpointConfig(_Section):
    """When the run folder receives checkpoint.npz, the state a run resumes from
    (``sloshsph run --resume RUN``). A checkpoint is also written when a run is
    interrupted (SIGINT, SIGTERM) and when it ends."""

    interval: float = Field(0.0, ge=0, description="s, of simulated time between checkpoints (0 = none)")
    wall_interval: float = Field(60.0, ge=0, description="s, of wall-clock time between checkpoints (0 = none)")


class WatchdogConfig(_Section):
    """Limits that stop a run going unstable, with a message naming the cause, the time and
    the particle, and the state saved to failed_state.npz. The defaults never stop the
    built-in cases (measured: README, Reliability)."""

    density_band: tuple[float, float] = Field(
        (0.8, 1.2), description="1, stop when a particle's density leaves [lo, hi] times rho0"
    )
    max_speed_over_c0: float = Field(
        0.5, gt=0, description="1, stop when max|u|/c0 exceeds this"
    )
    outside_distance: float = Field(
        0.0, ge=0, description="m, stop when a particle ends this far outside the tank"
    )
    reflected_fraction: float = Field(
        0.1, gt=0, le=1, description="1, stop when the safety net mirrors more than this fraction"
    )
    dt_min_ratio: float = Field(
        1e-3, gt=0, lt=1, description="1, stop when dt falls below this fraction of courant h/c0"
    )

    @model_validator(mode="after")
    def _band_contains_one(self) -> WatchdogConfig:
        lo, hi = self.density_band
        if not 0.0 < lo < 1.0 < hi:
            raise ConfigError(f"[{lo}, {hi}] must satisfy 0 < lo < 1 < hi (times rho0)",
                              key="watchdog.density_band")
        return self

