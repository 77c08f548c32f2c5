"""A sweep's members on the device (``run.device = "cuda"``), batched: they run in this
process, a host thread each, every one its ordinary run (``_run_member``) inside one
device pool (gpu/pool.py), which steps members of one tank geometry and particle count
together, the member an extra index of one set of launches (docs/gpu.md, "Members in one
batch"). Not dask tasks: worker processes would each take the device for one member.

The main thread waits. SIGINT or SIGTERM stops every member at its next step (each
writes its checkpoint and says ``interrupted``, so a rerun resumes it) and then raises
KeyboardInterrupt, as a sweep on dask does; a second signal stops them at once.
"""

from __future__ import annotations

import queue
import threading
from pathlib import Path

from ..driver.signals import Stopped, StopRequest, stop_signals
from ..io.runfolder import write_summary
from .tables import error_text

__all__ = ["run_batched"]


def run_batched(pending, out: Path, outcome: dict, progress, resumable, run_member) -> None:
    """Run the members ``pending`` in one device pool, each by ``run_member(cfg, folder,
    resume)`` (a sweep's task); each one's result into ``outcome[name]`` and
    ``progress.member_done`` as it ends."""
    from ..gpu.pool import DevicePool

    pool = DevicePool(len(pending))
    done: queue.Queue = queue.Queue()

    def work(member) -> None:
        folder = (out / member.name).resolve()
        record = None
        try:
            with pool.member() as record:
                result = run_member(member.config, str(folder), member.name in resumable)
        except KeyboardInterrupt:  # the run says interrupted (and why) in its summary
            result = {"status": "interrupted", "error": "interrupted"}
        except BaseException as exc:  # noqa: BLE001  (recorded, as a dask task's would be)
            result = {"status": "failed", "error": error_text(exc)}
        if record is not None and record.members:
            _note_batch(folder, record.members)
        done.put((member, result))

    threads = [threading.Thread(target=work, args=(m,), name=f"sloshsph-{m.name}", daemon=True)
               for m in pending]
    stop = StopRequest()
    with stop_signals(stop):
        for t in threads:
            t.start()
        left = len(threads)
        while left:
            try:
                member, result = done.get(timeout=0.2)
            except queue.Empty:
                if stop.signal is not None and pool.stopping is None:
                    pool.stop(Stopped, stop.signal)
                continue
            except KeyboardInterrupt:  # a second signal: at once, no checkpoints
                pool.stop(KeyboardInterrupt)
                continue
            outcome[member.name] = result
            progress.member_done(member.name, result)
            left -= 1
    for t in threads:
        t.join()
    if stop.signal is not None:
        raise KeyboardInterrupt


def _note_batch(folder: Path, members: int) -> None:
    """summary.json says the run was batched: ``"batch": {"members": N}``, N the
    largest batch it stepped in (its log says when each began)."""
    import json

    path = folder / "summary.json"
    try:
        summary = json.loads(path.read_text(encoding="utf-8"))
        summary["batch"] = {"members": int(members)}
        write_summary(path, summary)
    except (OSError, ValueError):
        pass
