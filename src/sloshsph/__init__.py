"""sloshsph: liquid sloshing in swaying tanks with corrected SPH.

Python API (docs in README):
    cfg = sloshsph.load_config("C47", overrides={"run.periods": 3})
    run = sloshsph.run(cfg, out="runs/C47")
    run.probes                      # xarray.Dataset of probes.nc
    sloshsph.open_run("runs/C47")
    sloshsph.resume("runs/C47")     # continue an interrupted or killed run
"""

import os as _os

# Numba's OpenMP layer spins waiting threads by default; on a shared 2-core machine a
# descheduled worker then stalls every parallel loop (measured 16x slower per step).
# Passive waiting costs little when the machine is idle. Must precede numba's start.
_os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

from .version import __version__  # noqa: E402

from .config import Config, load_config  # noqa: E402
from .api import resume, run  # noqa: E402
from .errors import ConfigError, SimulationError  # noqa: E402
from .io.runhandle import RunHandle, open_run  # noqa: E402

__all__ = ["Config", "ConfigError", "RunHandle", "SimulationError", "__version__", "load_config",
           "open_run", "resume", "run"]
