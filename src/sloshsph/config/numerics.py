"""The ``[numerics]`` section: the discretisation's keys, their defaults and checks.

The scheme and the integrator are chosen by registered name (the registries are asked
when a value is checked); a courant not given is the chosen integrator's default, within
its stability limit. CUDA_NUMERICS lists the choices run.device = "cuda" implements; the
check that a configuration keeps to them needs the run section too (schema.Config).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, ClassVar, Literal

from pydantic import Field, field_validator, model_validator

from .base import _Section

__all__ = ["CUDA_NUMERICS", "TEST_DEFAULTS", "NumericsConfig"]


def _registered(what: str, name: str, registered: Sequence[str]) -> str:
    """``name`` if it is registered; the ValueError names the registered ones."""
    if name not in registered:
        raise ValueError(f"unknown {what} {name!r}; registered: {', '.join(registered)}")
    return name



TEST_DEFAULTS: dict[str, Any] = {}
"""Testing hook, not a setting: ``numerics`` values that replace the schema's defaults
for every key a case file or override does not give (``courant``: the default integrator's,
rk4). Empty, and so without effect, except in a pytest process started with
``SLOSHSPH_MUTANT=<variant>``: tests/conftest.py fills it from tests/mutants.py, and
``make mutants`` (scripts/mutants.py) runs the validation tiers so, one variant at a time.
Nothing outside the test suite reads that variable."""


class NumericsConfig(_Section):
    """Discretisation of the corrected SPH scheme (docs/method.md)."""

    _section: ClassVar[str] = "numerics"

    scheme: str = Field("csph", description="right-hand side by registered name (particles or depth-averaged)")
    cells: int = Field(400, ge=16, le=100000, description="1, finite-volume cells over L of the depth-averaged schemes")
    integrator: str = Field("rk4", description="time integrator by registered name")
    time_stepping: Literal["stages", "frozen"] = Field(
        "stages", description="integrator stages: configuration work at each (stages) or the first (frozen)"
    )
    kernel: Literal["gaussian", "wendland"] = Field(
        "gaussian", description="smoothing kernel: gaussian (support 3h) or wendland (2h)"
    )
    particles_per_depth: int | None = Field(
        20, ge=4, description="1, particles across the fill depth, dx = H/N (or give dx)"
    )
    dx: float | None = Field(None, gt=0, description="m, particle spacing")
    smoothing_ratio: float = Field(1.33, ge=1.0, le=3.0, description="1, h/dx")
    sound_speed_factor: float = Field(
        10.0, ge=1, description="1, c0 = factor (2 sqrt(g H) + U), U the largest wall speed"
    )
    courant: float = Field(2.0, gt=0, le=2.8, description="1, dt = courant h/(c0 + max|u|) (M14); default the integrator's")
    viscosity_alpha: float = Field(0.02, ge=0, description="1, artificial viscosity alpha, nu = alpha h c0/8")
    mls_condition_max: float = Field(
        4.0, ge=1, description="1, MLS correction only below this moment-matrix condition number"
    )
    filter: Literal["mls", "delta", "none"] = Field(
        "delta", description="density filter: MLS re-initialisation, delta diffusion (M10) or none"
    )
    pressure_gradient: Literal["mls", "symmetric"] = Field(
        "symmetric", description="set A momentum: MLS-corrected gradient (M7) or symmetric sum (M6)"
    )
    delta: float = Field(0.1, ge=0, le=1, description='1, delta-SPH coefficient of the "delta" filter (M10)')
    volume_relaxation: float = Field(
        300.0, ge=0, description="h/c0, relaxation time of the particle volumes (M10b; 0 = off)"
    )
    filter_interval: int = Field(1, ge=1, description='steps, between MLS density re-initialisations (filter = "mls")')
    shifting: Literal["none", "fickian"] = Field(
        "fickian", description="particle shifting: Fickian (delta+-SPH, M16) or none"
    )
    shifting_coefficient: float = Field(
        1.0, gt=0, le=10, description="1, C of the shifting law M16"
    )
    wall_contact: float = Field(
        0.25, ge=0, le=0.5, description="1, free-slip contact distance in dx (M11b; 0 = off)"
    )
    wall_contact_stages: Literal["none", "tension", "all"] = Field(
        "tension", description="which particles the contact holds at every integrator stage"
    )

    @property
    def relaxes_volumes(self) -> bool:
        """Whether M10b acts: on, and not replaced by the "mls" filter's re-initialisation."""
        return self.volume_relaxation > 0.0 and self.filter != "mls"

    @field_validator("wall_contact_stages", mode="before")
    @classmethod
    def _stages_from_bool(cls, value):
        # the key was a switch before it had a tension-only form
        if isinstance(value, bool):
            return "all" if value else "none"
        return value

    filter_condition_max: float = Field(
        20.0, ge=1, description="1, the filters use MLS up to this condition number"
    )

    @field_validator("scheme")
    @classmethod
    def _registered_scheme(cls, name: str) -> str:
        from ..schemes import names  # the registry; imported here so config loads first

        return _registered("scheme", name, names())

    @field_validator("integrator")
    @classmethod
    def _registered_integrator(cls, name: str) -> str:
        from ..integrators import names

        return _registered("integrator", name, names())

    @model_validator(mode="before")
    @classmethod
    def _integrators_courant(cls, data: Any) -> Any:
        """No courant given: the chosen integrator's default (rk4 2.0, symplectic 0.5;
        docs/method.md §C7), so that choosing an integrator alone is safe. Keys not given
        take TEST_DEFAULTS first (empty outside the test suite's mutant runs)."""
        if isinstance(data, Mapping) and TEST_DEFAULTS:
            data = {**{k: v for k, v in TEST_DEFAULTS.items() if k != "courant"}, **data}
            if ("courant" in TEST_DEFAULTS and "courant" not in data
                    and data.get("integrator", "rk4") == "rk4"):  # the default integrator's
                data["courant"] = TEST_DEFAULTS["courant"]
        if isinstance(data, Mapping) and "courant" not in data:
            from ..integrators import get_integrator, names

            name = data.get("integrator", "rk4")
            if name in names():
                data = {**data, "courant": get_integrator(name).default_courant}
        return data

    @model_validator(mode="after")
    def _courant_within_stability(self):
        from ..integrators import get_integrator

        limit = get_integrator(self.integrator).courant_limit
        if self.courant > limit:
            raise ValueError(
                f"numerics.courant = {self.courant:g} exceeds the stability limit {limit:g} of "
                f"integrator {self.integrator!r} on the imaginary axis (docs/method.md §9)")
        return self


#: the numerics choices run.device = "cuda" implements (src/sloshsph/gpu/): the defaults;
#: the continuous coefficients (courant, delta, h/dx, ...) are free
CUDA_NUMERICS = {"scheme": "csph", "integrator": "rk4", "time_stepping": "stages",
                 "kernel": "gaussian", "filter": "delta", "pressure_gradient": "symmetric",
                 "shifting": "fickian", "wall_contact_stages": "tension"}

