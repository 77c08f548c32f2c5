"""The model: particle state, case set-up and one time step (``Model``)."""

from .model import Model, StepReport
from .particles import ParticleState

__all__ = ["Model", "ParticleState", "StepReport"]
