"""Stop signals: SIGINT and SIGTERM end a run at the next step boundary."""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager


class StopRequest:
    """Set by SIGINT/SIGTERM; the loop checks it between steps."""

    def __init__(self):
        self.signal: str | None = None


class Stopped(KeyboardInterrupt):
    """Raised between two steps after a stop request: the state is consistent."""


@contextmanager
def stop_signals(stop: StopRequest):
    """SIGINT (Ctrl-C) and SIGTERM (a scheduler's kill, `kill PID`) end the run at the next
    step boundary: files closed, a checkpoint written, summary.json ``interrupted``. A
    second signal raises KeyboardInterrupt at once. Only the main thread may install
    handlers (a sweep member in a dask worker runs without them)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        if stop.signal is not None:
            raise KeyboardInterrupt
        stop.signal = signal.Signals(signum).name

    previous = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)
