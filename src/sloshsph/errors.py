"""Every exception class of sloshsph, importable without the solver.

The command line maps them to exit statuses (README, "Reliability"): bad input (a
configuration error, a run folder that cannot be resumed, an output location that cannot
hold a run folder) is 2 and nothing was run; a write that fails while a run is going (a
full disk) fails the run (1, summary.json says ``failed``).
"""

from __future__ import annotations

__all__ = [
    "ConfigError",
    "OutputError",
    "ResumeError",
    "RunFolderError",
    "RunFolderExists",
    "RunInUseError",
]


class ConfigError(ValueError):
    """Bad input, reported as one line naming the dotted key (the CLI exits with status 2).

    A ValueError so that pydantic wraps it when raised inside a validator; the wrapper is
    unwrapped again when the configuration is validated (sloshsph.config.messages),
    keeping the key.
    """

    def __init__(self, message: str, key: str | None = None):
        self.key = key
        self.message = message
        super().__init__(f"{key}: {message}" if key else message)

    def __reduce__(self):  # keep key and message across processes (sweeps on a cluster)
        return (type(self), (self.message, self.key))


class ResumeError(ConfigError):
    """The folder given to ``--resume`` cannot be resumed (exit status 2)."""


class RunInUseError(ResumeError):
    """Another process holds the run folder's lock: the run is still going."""


class RunFolderExists(FileExistsError):
    """The output folder already holds files and ``overwrite`` was not given.

    A subclass of FileExistsError so generic handlers still work, but distinct so the
    command line can turn it into a one-line message and exit status 2.
    """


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


class SimulationError(RuntimeError):
    """A run that went unstable; the message says what, when and where.

    The watchdog (``sloshsph.driver.watchdog``) also sets ``cause`` (a short name:
    non_finite, outside, reflected, density, speed, time_step), ``t``, ``step``,
    ``particle`` (index) and ``position`` (x, y), which the driver saves to summary.json.
    """

    def __init__(self, message: str, *, cause: str | None = None, t: float | None = None,
                 step: int | None = None, particle: int | None = None,
                 position: tuple[float, float] | None = None):
        super().__init__(message)
        self.cause, self.t, self.step = cause, t, step
        self.particle, self.position = particle, position

    def __reduce__(self):  # keep the details across processes (sweeps on a cluster)
        return (_rebuild_simulation_error, (str(self), self.details()))

    def details(self) -> dict:
        return dict(cause=self.cause, t=self.t, step=self.step, particle=self.particle,
                    x=None if self.position is None else self.position[0],
                    y=None if self.position is None else self.position[1])


def _rebuild_simulation_error(message: str, details: dict) -> SimulationError:
    x, y = details.pop("x"), details.pop("y")
    return SimulationError(message, position=None if x is None else (x, y), **details)
