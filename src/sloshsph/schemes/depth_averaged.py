"""The depth-averaged schemes' registry entries: "swe" and "sgn" (docs/method.md §D).

They are not right-hand sides of the particle model: their entries only say which model
family drives them (``family = "depth_averaged"``, built by
``sloshsph.depth.DepthAveragedModel``) and whether the Serre-Green-Naghdi dispersive
correction (D5-D6) and its breaking switch (D7) are on. The compiled kernels live in
``sloshsph.depth``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from .registry import add_scheme

DEPTH_AVERAGED = "depth_averaged"


@dataclass(frozen=True)
class DepthAveragedScheme:
    """A depth-averaged 1D scheme in tank axes: ``dispersive`` False is the nonlinear
    shallow-water equations (D1-D4), True adds the SGN correction (D5-D7)."""

    name: str
    dispersive: bool
    description: str
    family: ClassVar[str] = DEPTH_AVERAGED

    def __call__(self, cfg, derived, state):
        raise TypeError(f"scheme {self.name!r} is depth-averaged: it is no right-hand side "
                        "of sloshsph.model.Model; build it with sloshsph.driver.make_model")


add_scheme("swe", DepthAveragedScheme(
    "swe", False, "nonlinear shallow-water equations, HLL finite volumes (docs/method.md D1-D4)"))
add_scheme("sgn", DepthAveragedScheme(
    "sgn", True, "Serre-Green-Naghdi equations with a breaking switch to shallow water "
    "(docs/method.md D5-D7)"))
