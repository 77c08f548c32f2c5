"""The driver: the loop around the model, its outputs, callbacks and run folder.

``run(cfg)`` runs a configuration into a run folder, ``resume(path)`` continues one;
``Simulation`` is the loop itself, for in-memory use.
"""

from .factory import make_model
from .launch import resume, run
from .schedule import Schedule
from .simulation import Simulation
from .watchdog import Diagnostics, Watchdog

__all__ = ["Diagnostics", "Schedule", "Simulation", "Watchdog", "make_model", "resume", "run"]
