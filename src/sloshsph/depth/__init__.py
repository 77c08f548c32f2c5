"""The depth-averaged companion models (docs/method.md §D): the nonlinear shallow-water
equations ("swe") and the Serre-Green-Naghdi equations with a breaking switch ("sgn"),
1D finite volumes in tank axes with the SPH solver's forcing.

``fluxes`` (D1-D4: reconstruction, HLL, walls, body force), ``dispersion`` (D5-D6),
``breaking`` (D7), ``stepper`` (D8), ``state`` (D10) and ``model`` (the
``DepthAveragedModel`` the driver runs).
"""

from .model import DepthAveragedModel
from .state import DepthState

__all__ = ["DepthAveragedModel", "DepthState"]
