"""The Python API's run and resume: the driver's, plus the run folder's probes.png.

The picture is drawn here, above the driver, so that the driver never imports plotting;
the command line and sweeps use these two functions.
"""

from __future__ import annotations

import logging

from .driver import resume as _resume_run, run as _run
from .io.runfolder import RUN_LOGGER


def run(cfg, out=None, overwrite: bool = False, quiet: bool = False, plot: bool = True):
    """Run ``cfg`` into the folder ``out`` (default runs/<name>); returns a RunHandle.
    Raises SimulationError (unstable: the folder says ``failed``), OutputError,
    RunFolderError or KeyboardInterrupt (interrupted: resume it with ``resume``).
    ``plot=False`` leaves out probes.png: a sweep of depth-averaged members, whose run
    takes about as long as the picture (README, "Depth-averaged sweeps"), draws its own."""
    handle = _run(cfg, out=out, overwrite=overwrite, quiet=quiet)
    if plot:
        _plot_probes(handle)
    return handle


def resume(path, overrides=None, quiet: bool = False, plot: bool = True):
    """Continue the run in folder ``path`` from its checkpoint to its end; returns a
    RunHandle. ``overrides`` may change only what does not alter the computed result
    (``run.threads``, ``[checkpoint]``, ``[watchdog]``); see README, Reliability.
    ``plot`` as for ``run``."""
    handle = _resume_run(path, overrides=overrides, quiet=quiet)
    if plot:
        _plot_probes(handle)
    return handle


def _plot_probes(handle) -> None:
    try:
        from .report.plots import plot_probes

        plot_probes(handle.path / "probes.nc", handle.path / "probes.png",
                    title=handle.summary.get("case"))
    except Exception as exc:  # a plot must never lose a finished run
        logging.getLogger(RUN_LOGGER).warning("probe plot failed: %s", exc)
