"""The one place that chooses the model class: the registry entry of ``numerics.scheme``
names its family, and the family its model (docs/method.md §D); ``run.device = "cuda"``
the GPU's (sloshsph.gpu, docs/gpu.md)."""

from __future__ import annotations

from ..depth import DepthAveragedModel
from ..model import Model
from ..schemes import PARTICLES, family
from ..schemes.depth_averaged import DEPTH_AVERAGED

MODELS = {PARTICLES: Model, DEPTH_AVERAGED: DepthAveragedModel}


def make_model(cfg):
    """The model that runs ``cfg``: ``Model`` for a particle scheme, ``DepthAveragedModel``
    for "swe" and "sgn", ``CudaModel`` for run.device = "cuda" (ConfigError naming
    run.device where no CUDA device can be used), a member of this thread's device pool
    if it has one (gpu/pool.py)."""
    if cfg.run.device == "cuda":
        require_device(cfg)
        from ..gpu import CudaModel
        from ..gpu.pool import current_pool

        return CudaModel(cfg, pool=current_pool())
    return MODELS[family(cfg.numerics.scheme)](cfg)


def require_device(cfg) -> None:
    """ConfigError naming run.device if ``cfg`` asks for a device this machine lacks
    (before a run folder is made)."""
    if cfg.run.device == "cuda":
        from ..gpu import require_cuda

        require_cuda()
