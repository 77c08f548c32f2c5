"""Exceptions for the run folder's file system, importable without the solver.

The command line maps them to exit statuses (README, "Reliability"): a location that
cannot hold a run folder is bad input (2, nothing was run); a write that fails while a
run is going (a full disk) fails the run (1, summary.json says ``failed``).
"""

from __future__ import annotations


class _MessageOSError(OSError):
    """An OSError whose str() is the message alone, keeping the errno of its cause."""

    def __init__(self, message: str, errno: int | None = None):
        super().__init__(message)
        self.errno = errno

    def __reduce__(self):
        return (type(self), (str(self), self.errno))


class RunFolderError(_MessageOSError):
    """The output location cannot hold a run folder: a read-only directory, a parent that
    is a file, no permission. Raised before anything is computed (exit status 2)."""

    exit_status = 2


class OutputError(_MessageOSError):
    """Writing the run folder failed during a run (e.g. ENOSPC, a full disk). The run is
    marked ``failed`` and what was written before stays readable (exit status 1)."""

    exit_status = 1


class SweepSchedulerError(RuntimeError):
    """The dask scheduler given with --scheduler cannot be reached."""


class ExperimentError(ValueError):
    """The experiment CSV is missing or malformed; the message names the problem."""
