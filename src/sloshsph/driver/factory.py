"""The one place that chooses the model class: the registry entry of ``numerics.scheme``
names its family, and the family its model (docs/method.md §D)."""

from __future__ import annotations

from ..depth import DepthAveragedModel
from ..model import Model
from ..schemes import PARTICLES, family
from ..schemes.depth_averaged import DEPTH_AVERAGED

MODELS = {PARTICLES: Model, DEPTH_AVERAGED: DepthAveragedModel}


def make_model(cfg):
    """The model that runs ``cfg``: ``Model`` for a particle scheme, ``DepthAveragedModel``
    for "swe" and "sgn"."""
    return MODELS[family(cfg.numerics.scheme)](cfg)
