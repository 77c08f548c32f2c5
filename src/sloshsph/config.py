"""Configuration of a run: pydantic models, TOML cases, ``--set`` overrides, derived values.

A case is data (a TOML file) so that a sweep can vary any key and the resolved
configuration saved with a run reproduces it. Input arrives in layers (a case file, then
overrides); the layers are merged as plain dicts and validated once, so that every error
can name the dotted key the user typed (``numerics.kernal``) rather than a Python path.

Some keys are alternatives of each other (``EXCLUSIVE_GROUPS``): within one layer at most
one member may be given, and a later layer that sets one member replaces the earlier
layer's choice. That is what lets ``--set motion.omega=2.0`` work on a case that states
``frequency_ratio``.
"""

from __future__ import annotations

import difflib
import math
import os
import re
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, ClassVar, Literal, Union, get_args, get_origin

import tomli_w
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

__all__ = [
    "BUILTIN_CASES",
    "EXCLUSIVE_GROUPS",
    "Config",
    "ConfigError",
    "Derived",
    "apply_overrides",
    "builtin_case_path",
    "config_to_toml",
    "load_config",
    "parse_set_options",
]

BUILTIN_CASES: tuple[str, ...] = ("C54", "C47", "C48", "Ccc", "still", "dambreak")
"""Names of the case files shipped in ``sloshsph/cases`` (Table 1 of the seed, then checks)."""

_CASES_DIR = Path(__file__).resolve().parent / "cases"

EXCLUSIVE_GROUPS: tuple[tuple[str, ...], ...] = (
    ("tank.fill_depth", "tank.blocks"),
    ("motion.frequency_ratio", "motion.omega", "motion.period"),
    ("numerics.particles_per_depth", "numerics.dx"),
    ("run.periods", "run.duration"),
)
"""Keys that state the same thing in different ways; the first member is the default."""


class ConfigError(ValueError):
    """Bad input, reported as one line naming the dotted key (the CLI exits with status 2).

    A ValueError so that pydantic wraps it when raised inside a validator; the wrapper is
    unwrapped again in :func:`_from_validation_error`, keeping the key.
    """

    def __init__(self, message: str, key: str | None = None):
        self.key = key
        self.message = message
        super().__init__(f"{key}: {message}" if key else message)

    def __reduce__(self):  # keep key and message across processes (sweeps on a cluster)
        return (type(self), (self.message, self.key))


# ----------------------------------------------------------------------------- models

_MODEL_CONFIG = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, strict=True)
"""Unknown keys are errors; a config never changes after validation (it is what was run).
Strict types: TOML says what type a value is, so ``length = true``, ``length = "1.5"`` or
``vtk = 1`` are wrong types, not values to convert (an integer is still a float)."""


class _Section(BaseModel):
    model_config = _MODEL_CONFIG
    _section: ClassVar[str] = ""  # this model's table name, for its EXCLUSIVE_GROUPS

    @model_validator(mode="before")
    @classmethod
    def _choose_alternatives(cls, data: Any) -> Any:
        """Within each group the given member wins; the default member applies if none is."""
        if not isinstance(data, Mapping):
            return data  # a type error, reported by pydantic
        data = dict(data)
        for name, value in data.items():  # numpy values from Python callers: plain types
            if type(value).__module__ == "numpy" and hasattr(value, "tolist"):
                data[name] = value.tolist()
        for name, info in cls.model_fields.items():  # TOML arrays are lists; strict wants tuples
            if isinstance(data.get(name), list) and _is_tuple(info.annotation):
                data[name] = tuple(data[name])
        for group in EXCLUSIVE_GROUPS:
            section, _ = group[0].split(".")
            if section != cls._section:
                continue
            names = [k.split(".")[1] for k in group]
            given = [n for n in names if data.get(n) is not None]
            if len(given) > 1:
                raise ConfigError(_alternatives_message(group, given, ""), key=f"{section}.{given[0]}")
            for n in names:
                if given and n not in given:
                    data[n] = None
                elif not given:
                    data.pop(n, None)  # explicit None everywhere: fall back to the default
        return data


def _is_tuple(annotation: Any) -> bool:
    if get_origin(annotation) is tuple:
        return True
    return get_origin(annotation) is Union and any(_is_tuple(a) for a in get_args(annotation))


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
        None, description="m, fluid rectangles [{x=[x0,x1], y=[y0,y1]}] instead of fill_depth"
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
    gravity: float = Field(9.81, gt=0, description="m/s^2, gravitational acceleration g")


class MotionConfig(_Section):
    """Sway of the tank, x_T = A sin(omega t + phase); omega from exactly one of three keys."""

    _section: ClassVar[str] = "motion"

    kind: Literal["none", "sway"] = Field("sway", description='"none" (tank at rest) or "sway" (horizontal)')
    amplitude: float = Field(0.03, ge=0, description="m, sway amplitude A")
    frequency_ratio: float | None = Field(
        1.0, gt=0, description="1, omega/omega1 (default; or give omega or period)"
    )
    omega: float | None = Field(None, gt=0, description="rad/s, forcing angular frequency")
    period: float | None = Field(None, gt=0, description="s, forcing period 2 pi/omega")
    phase: float = Field(0.0, description="rad, phase of the sway at t = 0")
    start: Literal["rest_in_lab", "rest_in_tank"] = Field(
        "rest_in_lab",
        description='"rest_in_lab" (fluid velocity -A omega cos(phase) in tank axes) or "rest_in_tank"',
    )
    ramp_periods: float = Field(0.0, ge=0, description="periods, smooth amplitude ramp (0 = none)")


class InitialConfig(_Section):
    """Initial free surface (fluid at rest); a standing wave for free-decay tests."""

    standing_wave_amplitude: float = Field(
        0.0, description="m, a in the initial surface H + a cos(pi x/L) (0 = flat)"
    )


class NumericsConfig(_Section):
    """Discretisation of the corrected SPH scheme (docs/METHOD.md)."""

    _section: ClassVar[str] = "numerics"

    scheme: Literal["csph"] = Field("csph", description="the paper's corrected SPH (only choice for now)")
    kernel: Literal["gaussian", "wendland"] = Field(
        "gaussian", description='"gaussian" (support 3h) or "wendland" (support 2h)'
    )
    particles_per_depth: int | None = Field(
        20, ge=4, description="1, particles across the fill depth, dx = H/particles_per_depth (or give dx)"
    )
    dx: float | None = Field(None, gt=0, description="m, particle spacing")
    smoothing_ratio: float = Field(1.33, ge=1.0, le=3.0, description="1, h/dx")
    sound_speed_factor: float = Field(
        10.0, ge=1, description="1, c0 = factor*(2 sqrt(g H) + A omega)"
    )
    courant: float = Field(0.5, gt=0, le=2.8, description="1, time step dt = courant*h/c0 (RK4 limit 2.8)")
    viscosity_alpha: float = Field(0.02, ge=0, description="1, artificial viscosity alpha, nu = alpha h c0/8")
    mls_condition_max: float = Field(
        4.0, ge=1, description="1, MLS correction used only where the moment matrix condition number is below this"
    )
    filter: Literal["mls", "delta", "none"] = Field(
        "delta", description='"mls" density re-initialisation (METHOD.md section 6, option 1), "delta" diffusion term (option 3, M10) or "none"'
    )
    pressure_gradient: Literal["mls", "symmetric"] = Field(
        "symmetric", description='set A momentum: "mls" corrected gradient (M7) or "symmetric" set B sum (M6) for every particle'
    )
    delta: float = Field(0.1, ge=0, le=1, description='1, delta-SPH coefficient of the "delta" filter (M10)')
    filter_interval: int = Field(1, ge=1, description="steps; with filter = \"mls\": re-initialise density every this many steps (1: the paper's 'at each time step')")
    filter_condition_max: float = Field(
        20.0, ge=1, description="1, the density filter (mls) and the delta gradient use MLS up to this condition number, Shepard/no correction beyond (the surface layer has about 6)"
    )


class RunConfig(_Section):
    """How long to run, and on how many cores."""

    _section: ClassVar[str] = "run"

    periods: float | None = Field(20.0, gt=0, description="periods of the forcing (default; or give duration)")
    duration: float | None = Field(None, gt=0, description="s, simulated time")
    threads: int = Field(0, ge=0, description="threads for the compiled kernels (0 = all cores)")


class ProbesConfig(_Section):
    """Wave probes: free-surface elevation at fixed x in tank axes."""

    x: tuple[float, ...] = Field((0.01, 0.05, 0.95, 0.99), min_length=1, description="m from the left wall")
    interval: float = Field(0.005, gt=0, description="s between probe samples")


class OutputConfig(_Section):
    """What the run folder receives, and how often."""

    snapshot_interval: float = Field(0.05, ge=0, description="s between particle snapshots (0 = none)")
    surface_interval: float = Field(0.01, ge=0, description="s between free-surface profiles eta(x) (0 = none)")
    surface_spacing: float | None = Field(
        None, gt=0, description="m, spacing of the eta(x) grid (default 2 dx)"
    )
    vtk: bool = Field(False, description="also write ParaView files")


class CheckpointConfig(_Section):
    """When the run folder receives checkpoint.npz, the state a run resumes from
    (``sloshsph run --resume RUN``). A checkpoint is also written when a run is
    interrupted (SIGINT, SIGTERM) and when it ends."""

    interval: float = Field(0.0, ge=0, description="s of simulated time between checkpoints (0 = none by simulated time)")
    wall_interval: float = Field(60.0, ge=0, description="s of wall-clock time between checkpoints (0 = none by wall time)")


class WatchdogConfig(_Section):
    """Limits that stop a run going unstable, with a message naming the cause, the time and
    the particle, and the state saved to failed_state.npz. The defaults never stop the
    built-in cases (measured: README, Reliability)."""

    density_band: tuple[float, float] = Field(
        (0.8, 1.2), description="1, stop when a particle's density leaves [lo, hi] times rho0"
    )
    max_speed_over_c0: float = Field(
        0.5, gt=0, description="1, stop when max|u|/c0 exceeds this (the run log warns above 0.1)"
    )
    outside_distance: float = Field(
        0.0, ge=0, description="m, stop when a particle is farther than this outside the tank after the wall safety net's mirror"
    )
    reflected_fraction: float = Field(
        0.1, gt=0, le=1, description="1, stop when the safety net mirrors back more than this fraction of the particles in one step (1 = never)"
    )
    dt_min_ratio: float = Field(
        1e-3, gt=0, lt=1, description="1, stop when the time step falls below this fraction of the acoustic step courant*h/c0"
    )

    @model_validator(mode="after")
    def _band_contains_one(self) -> WatchdogConfig:
        lo, hi = self.density_band
        if not 0.0 < lo < 1.0 < hi:
            raise ConfigError(f"[{lo}, {hi}] must satisfy 0 < lo < 1 < hi (times rho0)",
                              key="watchdog.density_band")
        return self


class Config(_Section):
    """A complete, validated run configuration (see docs/INTERFACE.md for the TOML form)."""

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
                raise ConfigError(_alternatives_message(group, given, ""), key=given[0])
            if not given:
                raise ConfigError(f"give one of {', '.join(group)}", key=group[0])
        length = self.tank.length
        for xp in self.probes.x:
            if not 0.0 <= xp <= length:
                raise ConfigError(f"probe at x = {xp} m is outside the tank [0, {length}] m", key="probes.x")
        depth = _fill_depth(self)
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
        return self

    def derived(self) -> Derived:
        """Quantities computed from the configuration (SI), as saved in ``[derived]``."""
        return _derive(self)

    def with_overrides(self, overrides: Mapping[str, Any]) -> Config:
        """A new Config with dotted-key overrides applied as one layer (see :func:`apply_overrides`)."""
        return _validate(apply_overrides(self.model_dump(exclude_none=True), overrides))


def _alternatives_message(group: Sequence[str], given: Sequence[str], where: str) -> str:
    section = group[0].split(".")[0]
    full = [g if "." in g else f"{section}.{g}" for g in given]
    return (f"{full[0]} and {full[1]} are alternatives; give only one of "
            f"{', '.join(group)}{where}")


def _get_attr(obj: Any, dotted: str) -> Any:
    for part in dotted.split("."):
        obj = getattr(obj, part)
    return obj


# ---------------------------------------------------------------------------- derived


@dataclass(frozen=True)
class Derived:
    """Quantities derived from a Config, all SI; the physics reads these, not raw keys."""

    fill_depth: float = field(metadata={"doc": "m, H: tank.fill_depth or the tallest block top"})
    omega1: float = field(metadata={"doc": "rad/s, first natural frequency sqrt(g k1 tanh(k1 H)), k1 = pi/L"})
    omega: float = field(metadata={"doc": "rad/s, forcing frequency (0 without motion)"})
    period: float = field(metadata={"doc": "s, 2 pi/omega when swaying, else 2 pi/omega1"})
    frequency_ratio: float = field(metadata={"doc": "1, omega/omega1 (0 without motion)"})
    dx: float = field(metadata={"doc": "m, particle spacing"})
    h: float = field(metadata={"doc": "m, smoothing length smoothing_ratio*dx"})
    support: float = field(metadata={"doc": "m, kernel support radius (3h gaussian, 2h wendland)"})
    c0: float = field(metadata={"doc": "m/s, artificial sound speed"})
    nu: float = field(metadata={"doc": "m^2/s, equivalent kinematic viscosity alpha h c0/8"})
    reynolds: float = field(metadata={"doc": "1, sqrt(g H) H/nu"})
    duration: float = field(metadata={"doc": "s, simulated time"})

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


_DERIVED_DOCS = {f.name: f.metadata["doc"] for f in fields(Derived)}


def _fill_depth(cfg: Config) -> float:
    if cfg.tank.blocks is not None:
        return max(b.y[1] for b in cfg.tank.blocks)
    return cfg.tank.fill_depth  # type: ignore[return-value]  # validated: one of the two is set


def _derive(cfg: Config) -> Derived:
    g, length = cfg.fluid.gravity, cfg.tank.length
    depth = _fill_depth(cfg)
    k1 = math.pi / length
    omega1 = math.sqrt(g * k1 * math.tanh(k1 * depth))
    m = cfg.motion
    swaying = m.kind == "sway"
    if not swaying:
        omega = 0.0
    elif m.omega is not None:
        omega = m.omega
    elif m.period is not None:
        omega = 2 * math.pi / m.period
    else:
        omega = m.frequency_ratio * omega1  # type: ignore[operator]
    period = 2 * math.pi / (omega if swaying else omega1)
    n = cfg.numerics
    dx = n.dx if n.dx is not None else depth / n.particles_per_depth  # type: ignore[operator]
    h = n.smoothing_ratio * dx
    support = (3.0 if n.kernel == "gaussian" else 2.0) * h
    c0 = n.sound_speed_factor * (2 * math.sqrt(g * depth) + (m.amplitude * omega if swaying else 0.0))
    nu = n.viscosity_alpha * h * c0 / 8
    reynolds = math.sqrt(g * depth) * depth / nu if nu > 0 else math.inf
    duration = cfg.run.duration if cfg.run.duration is not None else cfg.run.periods * period  # type: ignore[operator]
    return Derived(
        fill_depth=depth, omega1=omega1, omega=omega, period=period,
        frequency_ratio=omega / omega1, dx=dx, h=h, support=support, c0=c0, nu=nu,
        reynolds=reynolds, duration=duration,
    )


# ------------------------------------------------------------------- loading, layers


def builtin_case_path(name: str) -> Path:
    """Path of the TOML file of a built-in case."""
    if name not in BUILTIN_CASES:
        raise ConfigError(f"unknown built-in case {name!r}; built-in cases: {', '.join(BUILTIN_CASES)}")
    return _CASES_DIR / f"{name}.toml"


def load_config(case: str | os.PathLike = "C47", overrides: Mapping[str, Any] | None = None) -> Config:
    """Read a case (built-in name, TOML file, or run folder), apply overrides, validate once.

    A ``[derived]`` table (as in a run folder's config.toml) is ignored, so a saved
    configuration can be rerun. A file without ``name`` is named after its stem, so that
    its default run folder is not the shared ``runs/custom``.
    """
    path = _resolve_case(case)
    data = _read_toml(path)
    data.pop("derived", None)
    check_layer(data, where=f" (both set in {path})")
    data.setdefault("name", path.stem if path.name != "config.toml" else path.parent.name)
    if overrides:
        data = apply_overrides(data, overrides)
    return _validate(data)


def _resolve_case(case: str | os.PathLike) -> Path:
    if isinstance(case, str) and case in BUILTIN_CASES:
        return builtin_case_path(case)
    path = Path(case)
    if path.is_dir() and (path / "config.toml").is_file():
        return path / "config.toml"
    if path.is_file():
        return path
    if isinstance(case, str):
        folded = [c for c in BUILTIN_CASES if c.lower() == case.lower()]
        if folded:
            return builtin_case_path(folded[0])
    raise ConfigError(
        f"unknown case {str(case)!r}: not a built-in case ({', '.join(BUILTIN_CASES)}) "
        "nor an existing TOML file"
    )


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except tomllib.TOMLDecodeError as e:  # its message carries line and column
        raise ConfigError(f"{path}: invalid TOML: {e}") from None
    except UnicodeDecodeError as e:  # tomllib reads UTF-8 only
        line = e.object[:e.start].count(b"\n") + 1
        raise ConfigError(f"{path}: invalid TOML: not UTF-8 text (byte {e.start}, line {line})") from None
    except OSError as e:
        raise ConfigError(f"cannot read {path}: {e.strerror or e}") from None


def check_layer(data: Mapping[str, Any], where: str = "") -> None:
    """Raise if one layer (nested dict) gives two members of an exclusive group."""
    for group in EXCLUSIVE_GROUPS:
        given = [k for k in group if _lookup(data, k) is not None]
        if len(given) > 1:
            raise ConfigError(_alternatives_message(group, given, where), key=given[0])


def _lookup(data: Mapping[str, Any], dotted: str) -> Any:
    node: Any = data
    for part in dotted.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return None
        node = node[part]
    return node


def _flatten(overrides: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """{"run": {"periods": 3}} and {"run.periods": 3} mean the same (no leaf is a table)."""
    flat: dict[str, Any] = {}
    for key, value in overrides.items():
        if not isinstance(key, str):
            raise ConfigError(f"override keys must be strings, got {key!r}")
        dotted = f"{prefix}{key}"
        if isinstance(value, Mapping):
            flat.update(_flatten(value, dotted + "."))
        else:
            flat[dotted] = value
    return flat


def apply_overrides(data: Mapping[str, Any], overrides: Mapping[str, Any]) -> dict[str, Any]:
    """Merge one layer of dotted-key overrides into a nested dict (a new dict; no validation).

    An override of one member of an exclusive group removes the other members from the
    base, so the override's choice replaces the base's; two members within the overrides
    themselves are an error.
    """
    flat = _flatten(overrides)
    check_layer(_nest(flat), where=" (both set in the overrides)")
    merged = _deep_copy(data)
    for key, value in flat.items():
        for group in EXCLUSIVE_GROUPS:
            if key in group:
                for other in group:
                    if other != key:
                        _delete(merged, other)
        _set(merged, key, value)
    return merged


def _parts(key: str) -> list[str]:
    parts = key.split(".")
    if not all(p.strip() for p in parts):
        raise ConfigError(f"malformed key {key!r} (expected dotted names like motion.amplitude)")
    return [p.strip() for p in parts]


def _nest(flat: Mapping[str, Any]) -> dict[str, Any]:
    nested: dict[str, Any] = {}
    for key, value in flat.items():
        try:
            _set(nested, key, value)
        except ConfigError:
            pass  # a key that is both a leaf and a table: reported by _set on the real merge
    return nested


def _deep_copy(data: Mapping[str, Any]) -> dict[str, Any]:
    return {k: _deep_copy(v) if isinstance(v, Mapping) else v for k, v in data.items()}


def _set(data: dict[str, Any], key: str, value: Any) -> None:
    *tables, leaf = _parts(key)
    node = data
    for i, part in enumerate(tables):
        child = node.setdefault(part, {})
        if not isinstance(child, dict):
            where = ".".join(tables[: i + 1])
            raise ConfigError(f"{where} is a value, not a table", key=key)
        node = child
    node[leaf] = value


def _delete(data: dict[str, Any], key: str) -> None:
    *tables, leaf = key.split(".")
    node: Any = data
    for part in tables:
        node = node.get(part) if isinstance(node, dict) else None
    if isinstance(node, dict):
        node.pop(leaf, None)


def parse_set_options(items: Sequence[str]) -> dict[str, Any]:
    """Parse ``["a.b=VALUE", ...]`` from the command line; VALUE is a TOML value, else a string.

    ``motion.kind=none`` thus needs no quotes, while ``run.periods=3`` stays an integer.
    """
    result: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"--set {item!r}: expected KEY=VALUE, e.g. motion.amplitude=0.01")
        key = ".".join(_parts(key.strip()))
        text = text.strip()
        try:
            parsed = tomllib.loads("v = " + text)
            value = parsed["v"] if list(parsed) == ["v"] else text
        except tomllib.TOMLDecodeError:
            value = text
        result[key] = value
    return result


# ------------------------------------------------------------------------- validation


def _validate(data: Mapping[str, Any]) -> Config:
    try:
        return Config.model_validate(data)
    except ValidationError as e:
        raise _from_validation_error(e) from None


def _dotted(loc: Sequence[str | int]) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _model_at(loc: Sequence[str | int]) -> type[BaseModel] | None:
    """The model class whose fields live at ``loc`` (for listing allowed keys)."""
    model: type[BaseModel] = Config
    for part in loc:
        if isinstance(part, int):
            continue
        info = model.model_fields.get(part)
        if info is None:
            return None
        nested = _find_model(info.annotation)
        if nested is None:
            return None
        model = nested
    return model


def _find_model(annotation: Any) -> type[BaseModel] | None:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    if get_origin(annotation) in (list, tuple, Union) or get_args(annotation):
        for arg in get_args(annotation):
            found = _find_model(arg)
            if found is not None:
                return found
    return None


def _from_validation_error(exc: ValidationError) -> ConfigError:
    """Turn pydantic's first error into a ConfigError naming the dotted key.

    Unknown keys go first: a misspelt key usually explains a "field required" beside it.
    """
    errors = exc.errors()
    err = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
    inner = (err.get("ctx") or {}).get("error")
    if isinstance(inner, ConfigError):
        return ConfigError(inner.message, key=inner.key or _dotted(err["loc"]) or None)
    loc = err["loc"]
    key = _dotted(loc) or None
    if err["type"] == "extra_forbidden":
        model = _model_at(loc[:-1])
        allowed = list(model.model_fields) if model else []
        hint = difflib.get_close_matches(str(loc[-1]), allowed, n=1)
        parent = _dotted(loc[:-1])
        prefix = f"{parent}." if parent else ""
        message = "unknown key"
        if hint:
            message += f"; did you mean {prefix}{hint[0]}?"
        elif allowed:
            message += f" (allowed {'in [' + parent + ']' if parent else 'at top level'}: {', '.join(allowed)})"
        return ConfigError(message, key=key)
    message = err["msg"]
    if message.startswith("Value error, "):
        message = message[len("Value error, "):]
    message = message[:1].lower() + message[1:]
    value = err.get("input")
    if isinstance(value, (int, float, str, bool)) and err["type"] not in ("missing", "value_error"):
        message += f" (got {value!r})"
    return ConfigError(message, key=key)


# ----------------------------------------------------------------------------- output

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _toml_key(key: str) -> str:
    return key if _BARE_KEY.match(key) else tomli_w.dumps({"k": key})[4:].strip()


def _plain(value: Any) -> Any:
    """numpy scalars and arrays (from the solver's derived values) to TOML-able Python."""
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
        return value.tolist()
    return value


def _toml_value(value: Any) -> str:
    """One-line TOML for a value; arrays and tables stay inline (tomli_w would split them)."""
    value = _plain(value)
    if isinstance(value, Mapping):
        return "{ " + ", ".join(f"{_toml_key(k)} = {_toml_value(v)}" for k, v in value.items()) + " }"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return tomli_w.dumps({"v": value})[len("v = "):].rstrip("\n")


def _section_lines(values: Mapping[str, Any], docs: Mapping[str, str]) -> list[str]:
    body = [(f"{_toml_key(k)} = {_toml_value(v)}", docs.get(k, "")) for k, v in values.items()]
    width = min(max((len(b) for b, _ in body), default=0), 44)
    return [f"{b:<{width}}  # {d}" if d else b for b, d in body]


def config_to_toml(cfg: Config, derived: Mapping[str, Any] | Derived | None = None) -> str:
    """The full resolved configuration as TOML (None fields omitted), each key with its unit.

    With ``derived`` (e.g. ``cfg.derived().as_dict()`` plus particle counts) a ``[derived]``
    table is appended; :func:`load_config` ignores it when the file is read back.
    """
    dumped = cfg.model_dump(exclude_none=True)
    lines = ["# sloshsph configuration, fully resolved (SI units)"]
    scalars = {k: v for k, v in dumped.items() if not isinstance(v, Mapping)}
    docs = {k: f.description or "" for k, f in Config.model_fields.items()}
    lines += _section_lines(scalars, docs)
    for name, values in dumped.items():
        if not isinstance(values, Mapping):
            continue
        model = _model_at([name])
        section_docs = {k: f.description or "" for k, f in model.model_fields.items()} if model else {}
        lines += ["", f"[{name}]"] + _section_lines(values, section_docs)
    if derived is not None:
        values = derived.as_dict() if isinstance(derived, Derived) else dict(derived)
        lines += ["", "[derived]  # computed from the keys above; ignored when this file is loaded"]
        lines += _section_lines(values, _DERIVED_DOCS)
    return "\n".join(lines) + "\n"
