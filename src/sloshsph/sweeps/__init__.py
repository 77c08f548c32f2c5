"""Parameter sweeps: one run folder per member, each member a dask.distributed task.

A sweep file (README, "Sweeps") names a base case, overrides for every member (``[set]``)
and lists of values (``[vary]``) whose Cartesian product gives the members::

    base = "C47"                       # built-in case, or a case TOML relative to this file
    out = "sweeps/rao-h006"            # default sweeps/<file stem>, relative to the cwd
    [set]
    "run.periods" = 10
    [vary]
    "motion.frequency_ratio" = [0.8, 0.9, 1.0]

Everything is validated once, before any member runs: the sweep file's own keys and every
member's configuration (through :func:`sloshsph.config.load_config`), so a typo fails in
a second with a message naming the key, not after an hour on a cluster.

Design choices, and why:

* **One member per worker process, one dask thread per worker.** The solver parallelises
  inside a run (numba threads) and its run log is a process-wide logger, so two members
  must not share a process. A member's ``run.threads`` (unless the sweep sets it) is the
  cores of its host divided by the task slots dask has there, so workers x threads never
  exceeds the cores: on a 2-core machine, two workers running one-threaded members;
  with three members on 16 cores, three workers of five threads each.
* **Members on the device are batched, here.** Members with ``run.device = "cuda"`` run in
  the sweep's own process, a thread each, in one device pool that steps members of one
  geometry together (``batched``, gpu/pool.py; docs/gpu.md): dask workers would each take
  the GPU for one member. Their run logs stay apart (each thread its own file). With a
  scheduler or client of the user's they are dask tasks like the others.
* **Reruns skip finished work.** A member whose folder's summary.json says ``completed``
  and whose saved configuration equals the member's (``run.threads`` aside) is not run
  again; an interrupted or killed member (``interrupted`` or still ``running`` in its
  summary, with a checkpoint and the same configuration) resumes from its checkpoint
  (:func:`sloshsph.driver.resume`); anything else (new, failed, or a changed
  ``[set]``) is run into its folder again. So an interrupted sweep resumes by running the
  same command. ``only`` (``--only NAME``) runs just the named members, by the same rules.
* **A failing member fails alone.** Its exception is caught inside its task and recorded
  (``status = failed`` and the error text in the summary table); the other members finish
  and :func:`run_sweep` returns normally.
* **The table is derived from the run folders only** (``sloshsph.analysis.member_metrics``,
  ``classify_regime``), so skipped and freshly run members are measured the same way, and
  with the definitions of ``sloshsph report`` (the mean maximum of a member equals the
  ``mean_max_m`` of its metrics.json).
* **Depth-averaged members leave out probes.png** ("swe", "sgn"): it cost as much CPU
  as their run (README, "Depth-averaged sweeps"); particle members keep it. The
  occurrence diagram over a grid of depths and frequencies is ``rao_grid``
  (``sloshsph rao --depth-ratios``).

Rooms: ``definition`` (sweep files, members, their names), ``execution`` (dask, reruns,
progress), ``batched`` (the device members in one pool), ``tables`` (summary.csv / summary.nc), ``rao`` (the response-curve sweep and
its plots), ``rao_uncertainty`` (``rao --ppd``: the curve over resolutions, error bars,
agreed regimes), ``converge`` (the resolution ladder of ``sloshsph converge`` and its table),
``ensemble`` (``sloshsph ensemble``: N perturbed members of one case) and
``ensemble_tables`` (their ensemble.nc and ensemble.json).
"""

from __future__ import annotations

from .definition import SWEEP_KEYS, Member, Sweep, load_sweep, make_sweep, member_names
from .execution import SweepResult, run_sweep
from .tables import read_summary_csv, write_summary_table

__all__ = [
    "SWEEP_KEYS",
    "Member",
    "Sweep",
    "SweepResult",
    "load_sweep",
    "make_sweep",
    "member_names",
    "read_summary_csv",
    "run_sweep",
    "write_summary_table",
]
