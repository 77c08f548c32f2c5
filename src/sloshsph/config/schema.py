"""The configuration's schema: pydantic sections, their keys, defaults and checks.

Every key has a default, a unit in its description (README, Configuration, lists them)
and bounds; a Config is frozen once validated, because it is what was run. Validation
happens once, on the merged layers (:func:`validate`), and its errors name the dotted key.

The sections of the tank, the fluid, its motion and start, and the run's length are
here, with Config and its checks across sections; the numerics section is in
``numerics``, what a run records and watches (probes, pressure, output, checkpoint,
watchdog) in ``recording``, the base every section shares in ``base``. Their names are
re-exported here: ``from sloshsph.config.schema import NumericsConfig`` keeps working.
"""

from __future__ import annotations

import math
import types
from collections.abc import Mapping
from typing import Any, ClassVar, Literal, Union, get_args, get_origin

from pydantic import Field, PrivateAttr, ValidationError, field_validator, model_validator

from ..constants import GRAVITY, STEADY_MIN_PERIODS, STEADY_RTOL
from ..errors import ConfigError
from .base import _Section
from .derived import Derived, derive, fill_depth, initial_tilt, pivot
from .layers import EXCLUSIVE_GROUPS, alternatives_message, apply_overrides, set_string_key_rule
from .messages import from_validation_error
from .numerics import CUDA_NUMERICS, TEST_DEFAULTS, NumericsConfig  # noqa: F401 (re-exported)
from .recording import (ON_WALL_TOLERANCE, CheckpointConfig, OutputConfig,  # noqa: F401
                        PressureConfig, ProbesConfig, WatchdogConfig, _wall_point_problem)
from .table import MotionTable, read_motion_table

__all__ = ["Config", "validate"]


class Block(_Section):
    """A rectangle of fluid at rest, in tank axes (x from the left wall, y up)."""

    x: tuple[float, float] = Field(description="m, [x0, x1] horizontal extent")
    y: tuple[float, float] = Field(description="m, [y0, y1] vertical extent")


class TankConfig(_Section):
    """Rectangular tank and the fluid it holds at t = 0."""

    _section: ClassVar[str] = "tank"

    length: float = Field(1.0, gt=0, description="m, tank length L (x from the left wall)")
    height: float = Field(0.5, gt=0, description="m, wall height")
    fill_depth: float | None = Field(
        0.06, gt=0, description="m, still-water depth H over the whole length (or give blocks)"
    )
    blocks: list[Block] | None = Field(
        None, description="m, fluid rectangles [{x = [x0, x1], y = [y0, y1]}] instead of fill_depth"
    )

    @model_validator(mode="after")
    def _fluid_inside_tank(self) -> TankConfig:
        if self.fill_depth is None and self.blocks is None:
            raise ConfigError("give tank.fill_depth or tank.blocks", key="tank.fill_depth")
        if self.fill_depth is not None and self.fill_depth >= self.height:
            raise ConfigError(
                f"{self.fill_depth} m is not below the wall height tank.height = {self.height} m",
                key="tank.fill_depth",
            )
        if self.blocks is not None:
            if not self.blocks:
                raise ConfigError("needs at least one block", key="tank.blocks")
            for i, b in enumerate(self.blocks):
                (x0, x1), (y0, y1) = b.x, b.y
                if not (x0 < x1 and y0 < y1):
                    raise ConfigError(f"block {i} is empty (need x0 < x1 and y0 < y1)", key="tank.blocks")
                if x0 < 0 or x1 > self.length or y0 < 0 or y1 >= self.height:
                    raise ConfigError(
                        f"block {i} (x = {list(b.x)}, y = {list(b.y)}) is not inside the tank "
                        f"(0 <= x <= {self.length}, 0 <= y < {self.height})",
                        key="tank.blocks",
                    )
        return self


class FluidConfig(_Section):
    """Fluid properties; the liquid is weakly compressible (sound speed from numerics)."""

    density: float = Field(1000.0, gt=0, description="kg/m^3, reference density rho0")
    gravity: float = Field(GRAVITY, gt=0, description="m/s^2, gravitational acceleration g")


class MotionConfig(_Section):
    """Rigid motion of the tank (docs/method.md §8): sway x_T = A sin(omega t + phase), roll
    theta = theta_a sin(omega t + phase) about a pivot (omega from exactly one of three
    keys), or a measured motion read from a CSV table."""

    _section: ClassVar[str] = "motion"

    kind: Literal["none", "sway", "roll", "table"] = Field(
        "sway", description="how the tank moves: at rest, sway, roll or a measured table")
    amplitude: float = Field(0.03, ge=0, description="m, sway amplitude A")
    amplitude_deg: float = Field(
        4.0, ge=0, lt=90, description="deg, roll amplitude theta_a, counter-clockwise positive")
    frequency_ratio: float | None = Field(
        1.0, gt=0, description="1, omega/omega1 of the sway or roll (or give omega or period)"
    )
    omega: float | None = Field(None, gt=0, description="rad/s, forcing angular frequency")
    period: float | None = Field(None, gt=0, description="s, forcing period 2 pi/omega")
    phase: float = Field(0.0, description="rad, phase of the sway or roll at t = 0")
    pivot: tuple[float, float] | None = Field(
        None, description="m, [x, y] rotation axis in tank coordinates (default [L/2, 0])")
    file: str | None = Field(
        None, min_length=1, description='kind = "table": CSV of the motion (t, and x, y, theta_deg)')
    start: Literal["rest_in_lab", "rest_in_tank"] = Field(
        "rest_in_lab",
        description="initial fluid velocity: at rest in the laboratory or in the tank",
    )
    ramp_periods: float = Field(0.0, ge=0, description="periods, smooth amplitude ramp of a sway or roll (0 = none)")

    _table: MotionTable | None = PrivateAttr(None)

    @model_validator(mode="after")
    def _read_table(self) -> MotionConfig:
        """kind = "table": the CSV is read here, once (config/table.py)."""
        if self.kind != "table":
            return self
        if self.file is None:
            raise ConfigError('motion.kind = "table" needs motion.file, the CSV of the motion',
                              key="motion.file")
        if self.ramp_periods > 0:
            raise ConfigError('does not apply to kind = "table" (ramp the table itself)',
                              key="motion.ramp_periods")
        self._table = read_motion_table(self.file)
        return self

    @property
    def table(self) -> MotionTable | None:
        """The motion table read from ``file`` (kind = "table"), else None."""
        return self._table


class InitialConfig(_Section):
    """Initial free surface (fluid at rest); a standing wave for free-decay tests."""

    standing_wave_amplitude: float = Field(
        0.0, description="m, a in the initial surface H + a cos(pi x/L) (0 = flat)"
    )
    position_noise: float = Field(
        0.0, ge=0.0, le=0.25,
        description="1, half-width in dx of a uniform random initial shift of x and y (0 = none)",
    )
    seed: int = Field(
        0, ge=0, description="1, seed of numpy's default_rng for position_noise"
    )



class RunConfig(_Section):
    """How long to run, and on how many cores."""

    _section: ClassVar[str] = "run"

    periods: float | None = Field(20.0, gt=0, description="periods, run length in forcing periods (or give duration)")
    duration: float | None = Field(None, gt=0, description="s, simulated time")
    threads: int = Field(0, ge=0, description="1, threads for the compiled kernels (0 = all cores)")
    device: Literal["cpu", "cuda"] = Field(
        "cpu", description="where the particle scheme runs: cpu, or cuda (a GPU; default numerics only)")
    stop_when_steady: bool = Field(
        False, description="stop, completed, once the probes are steady over a whole start-up beat")
    steady_periods: int = Field(
        STEADY_MIN_PERIODS, ge=2, description="periods, the fewest consecutive steady periods that stop the run")
    steady_rtol: float = Field(
        STEADY_RTOL, gt=0, le=1, description="1, steady band's width over the median crest-to-trough range")
    steady_probes: tuple[float, ...] | None = Field(
        None, min_length=1, description="m, the probes among probes.x that must be steady (default all)")



class Config(_Section):
    """A complete, validated run configuration (README, Configuration, for the TOML form)."""

    name: str = Field("custom", min_length=1, description="case name; default run folder runs/<name>")
    description: str = Field("", description="free text, e.g. the case's source")
    tank: TankConfig = Field(default_factory=TankConfig, description="tank geometry and initial fluid")
    fluid: FluidConfig = Field(default_factory=FluidConfig, description="fluid properties")
    motion: MotionConfig = Field(default_factory=MotionConfig, description="tank motion")
    initial: InitialConfig = Field(default_factory=InitialConfig, description="initial free surface")
    numerics: NumericsConfig = Field(default_factory=NumericsConfig, description="discretisation")
    run: RunConfig = Field(default_factory=RunConfig, description="run length and threads")
    probes: ProbesConfig = Field(default_factory=ProbesConfig, description="wave probes")
    output: OutputConfig = Field(default_factory=OutputConfig, description="run folder contents")
    checkpoint: CheckpointConfig = Field(default_factory=CheckpointConfig, description="checkpoints for resuming")
    watchdog: WatchdogConfig = Field(default_factory=WatchdogConfig, description="limits that stop an unstable run")
    pressure: PressureConfig | None = Field(None, description="wall-pressure sensors and wall loads (none without this table)")

    @field_validator("name")
    @classmethod
    def _name_is_a_folder_name(cls, name: str) -> str:
        # the name becomes a folder (runs/<name>): keep it one path component
        if "/" in name or "\\" in name or name in (".", ".."):
            raise ValueError(f"{name!r} must be usable as a folder name (no '/' or '\\')")
        return name

    @model_validator(mode="after")
    def _consistent(self) -> Config:
        """Checks that need more than one section."""
        for group in EXCLUSIVE_GROUPS:  # sections built with explicit None or both members
            given = [k for k in group if _get_attr(self, k) is not None]
            if len(given) > 1:
                raise ConfigError(alternatives_message(group, given, ""), key=given[0])
            if not given:
                raise ConfigError(f"give one of {', '.join(group)}", key=group[0])
        length = self.tank.length
        for xp in self.probes.x:
            if not 0.0 <= xp <= length:
                raise ConfigError(f"probe at x = {xp} m is outside the tank [0, {length}] m", key="probes.x")
        depth = fill_depth(self)
        a = self.initial.standing_wave_amplitude
        if a != 0.0:
            if self.tank.blocks is not None:
                raise ConfigError("needs tank.fill_depth (it shapes the surface over the whole length), "
                                  "not tank.blocks", key="initial.standing_wave_amplitude")
            if abs(a) >= depth:
                raise ConfigError(f"|{a}| m must be below the fill depth {depth} m (the trough would "
                                  "reach the floor)", key="initial.standing_wave_amplitude")
            if depth + abs(a) >= self.tank.height:
                raise ConfigError(f"the crest {depth} + {abs(a)} m reaches the wall height "
                                  f"{self.tank.height} m", key="initial.standing_wave_amplitude")
        if self.numerics.dx is not None and self.numerics.dx > depth / 4:
            raise ConfigError(f"{self.numerics.dx} m gives fewer than 4 particles across the fill "
                              f"depth {depth} m", key="numerics.dx")
        self._check_motion(depth)
        self._check_steady_stop()
        if self.initial.position_noise > 0.0:
            self._refuse_depth_averaged_noise()
        if self.pressure is not None:
            self._refuse_depth_averaged_pressure()
            self._check_sensors()
        if self.run.device == "cuda":
            self._check_cuda_numerics()
        return self

    def _check_cuda_numerics(self) -> None:
        """run.device = "cuda" runs the default numerics alone (src/sloshsph/gpu/): every
        choice of CUDA_NUMERICS at its default value."""
        for key, value in CUDA_NUMERICS.items():
            given = getattr(self.numerics, key)
            if given != value:
                raise ConfigError(f"{given!r}: run.device = \"cuda\" supports only the default "
                                  f"{value!r}; run.device = \"cpu\" runs every choice",
                                  key=f"numerics.{key}")

    def _refuse_depth_averaged_noise(self) -> None:
        """initial.position_noise displaces particles; a depth-averaged scheme has none."""
        from ..schemes import PARTICLES, family

        if family(self.numerics.scheme) != PARTICLES:
            raise ConfigError(f"displaces particles; numerics.scheme = {self.numerics.scheme!r} "
                              "is depth-averaged and has none: perturb the forcing instead "
                              "(motion.phase, motion.amplitude)", key="initial.position_noise")

    def _refuse_depth_averaged_pressure(self) -> None:
        """[pressure] needs the particles' wall pressure (M17); a depth-averaged scheme has
        only a hydrostatic column (docs/method.md §D)."""
        from ..schemes import PARTICLES, family

        if family(self.numerics.scheme) != PARTICLES:
            raise ConfigError(f"[pressure] (wall sensors and loads) needs a particle scheme; "
                              f"numerics.scheme = {self.numerics.scheme!r} is depth-averaged "
                              "and has no wall pressure: remove the [pressure] table",
                              key="pressure")

    def _check_motion(self, depth: float) -> None:
        """A table covers the run; a tank tilted at t = 0 still holds its level surface."""
        m = self.motion
        if m.kind == "table":
            if self.run.duration is None:
                raise ConfigError('motion.kind = "table" needs run.duration (s); a table has no '
                                  "period for run.periods to count", key="run.duration")
            if self.run.duration > m.table.end:
                raise ConfigError(f"{self.run.duration:g} s runs past the end of the motion table "
                                  f"{m.table.path} (t = {m.table.end:g} s)", key="run.duration")
        tilt = initial_tilt(self)
        if tilt == 0.0 or self.tank.fill_depth is None:
            return
        # the start is level in the laboratory (docs/method.md §10): y = H - (x - L/2) tan(theta0)
        rise = abs(self.initial.standing_wave_amplitude) + 0.5 * self.tank.length * abs(math.tan(tilt))
        if depth - rise <= 0.0 or depth + rise >= self.tank.height:
            raise ConfigError(
                f"the tank starts tilted by {math.degrees(tilt):.4g} deg, so the still surface, "
                f"level in the laboratory, reaches {depth - rise:.4g} to {depth + rise:.4g} m at "
                f"the walls: outside the tank (0, {self.tank.height}) m",
                key="motion.file" if m.kind == "table" else "motion.phase")

    def _check_steady_stop(self) -> None:
        """run.stop_when_steady counts forcing periods at the probes: it needs a periodic
        motion, and run.steady_probes must name probes that are recorded."""
        probes = self.probes.x
        for k, x in enumerate(self.run.steady_probes or ()):
            if x not in probes:
                raise ConfigError(f"{x} m is not one of probes.x {list(probes)} (the stop reads "
                                  "the recorded probes)", key=f"run.steady_probes[{k}]")
        if self.run.stop_when_steady and self.motion.kind not in ("sway", "roll"):
            raise ConfigError(f'needs a periodic forcing (motion.kind "sway" or "roll"), not '
                              f'{self.motion.kind!r}: steadiness is judged period by period',
                              key="run.stop_when_steady")

    def _check_sensors(self) -> None:
        """[pressure]: every point on a wall, the radius between 2 dx and the kernel
        support (M17, docs/method.md §15), something to record."""
        pr = self.pressure
        for k, (x, y) in enumerate(pr.points):
            problem = _wall_point_problem(x, y, self.tank.length, self.tank.height)
            if problem:
                raise ConfigError(f"[{x}, {y}] m {problem}", key=f"pressure.points[{k}]")
        if not pr.points and not pr.loads:
            raise ConfigError("records nothing: give sensor points or keep pressure.loads = true",
                              key="pressure.points")
        if pr.radius is not None:
            d = derive(self)
            lo, hi = 2.0 * d.dx, d.support
            if not lo * (1 - 1e-12) <= pr.radius <= hi * (1 + 1e-12):
                raise ConfigError(f"{pr.radius} m is outside [2 dx, kernel support] = [{lo:.6g}, "
                                  f"{hi:.6g}] m (the ghost layer covers the support; fewer than "
                                  "2 dx leaves too few particles)", key="pressure.radius")

    def derived(self) -> Derived:
        """Quantities computed from the configuration (SI), as saved in ``[derived]``."""
        return derive(self)

    def pivot(self) -> tuple[float, float]:
        """m, the rotation axis in tank coordinates: motion.pivot or [L/2, 0]."""
        return pivot(self)

    def with_overrides(self, overrides: Mapping[str, Any]) -> Config:
        """A new Config with dotted-key overrides applied as one layer (see :func:`apply_overrides`)."""
        return validate(apply_overrides(self.model_dump(exclude_none=True), overrides))


def _get_attr(obj: Any, dotted: str) -> Any:
    for part in dotted.split("."):
        obj = getattr(obj, part)
    return obj


def validate(data: Mapping[str, Any]) -> Config:
    """The Config of a merged layer dict; ConfigError naming the key if it is not valid."""
    try:
        return Config.model_validate(data)
    except ValidationError as e:
        raise from_validation_error(e, Config) from None


def holds_only_strings(key: str) -> bool:
    """Whether the configuration key ``key`` (dotted) takes only strings (str, a Literal
    of strings, optionally None); False for an unknown key (validation names it)."""
    model: Any = Config
    *sections, leaf = key.split(".")
    for part in sections:
        info = getattr(model, "model_fields", {}).get(part)
        if info is None:
            return False
        model = next((a for a in (info.annotation, *get_args(info.annotation))
                      if hasattr(a, "model_fields")), None)
        if model is None:
            return False
    info = getattr(model, "model_fields", {}).get(leaf)
    if info is None:
        return False
    options = [info.annotation]
    if get_origin(info.annotation) in (Union, types.UnionType):
        options = [a for a in get_args(info.annotation) if a is not type(None)]
    for a in options:
        if a is str:
            continue
        if get_origin(a) is Literal and all(isinstance(v, str) for v in get_args(a)):
            continue
        return False
    return True


set_string_key_rule(holds_only_strings)  # --set keeps the typed text for these keys
