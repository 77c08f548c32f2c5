"""A pool of runs on one device: runs of the ordinary driver (``sloshsph.run``/``resume``),
each in a host thread of its own, whose CudaModels are stepped together in DeviceBatches
(gpu/batch.py), the member an extra index of one set of launches (docs/gpu.md, "Members
in one batch").

Inside ``pool.member()`` a thread's ``make_model`` builds a CudaModel of the pool, whose
``step`` is a rendezvous: when every active member of its group asks for a step, one
batch step advances them all, each by its own dt, to its own t_limit.

* Members of different ``batch._constants`` (particle count, tank, numerics) are in
  different groups, each with a batch of its own.
* A group's batch is built at its first step from the members' host states (a resume's
  restore before it only sets the host state), and built again, from the device states,
  when a member has left. Both happen at a rendezvous only, while every remaining member
  waits, so what a member reads after its step is of the batch that stepped it. Members
  never share cells, so a member's results do not depend on who else is in its batch.
* A member that ends (completed, failed, interrupted, an error before its first step)
  leaves, in a finally: nobody waits for it. Non-finite rates fail their member alone.
* The threads take turns: one runs host code at a time (the pool's lock, released while a
  thread waits for a step), so the device buffers, numba's CPU threads (whose default
  layer is not thread-safe) and the measurements are never used by two at once.
* ``stop(Stopped, "SIGINT")``, from the main thread on Ctrl-C or SIGTERM, makes each
  member's next step raise the driver's ``Stopped("SIGINT")``: each writes its checkpoint
  and says ``interrupted``. ``stop()`` raises a bare KeyboardInterrupt instead (no
  checkpoint), as a second signal does to a run alone.

The protocol is pure Python: ``build`` (models -> an object with ``step(t_limits)``) and
``key`` (model -> its group) are the batch's unless given (the tests give fakes).
"""

from __future__ import annotations

import logging
import threading
from contextlib import contextmanager
from dataclasses import dataclass

_local = threading.local()


def current_pool():
    """The pool this thread's runs belong to (``DevicePool.member``), or None."""
    return getattr(_local, "pool", None)


@dataclass
class MemberRecord:
    """What a thread's runs saw of the pool: the largest batch they stepped in."""

    members: int = 0
    model: object = None
    group: object = None
    counted: bool = False  # its first join (or its exit) told the pool it has come
    size: int = 0          # the batch size of its last step, for the run log


class _Raised:
    """A batch step that raised: each of its members raises it."""

    def __init__(self, exc: BaseException):
        self.exc = exc


class _Group:
    """Members of one ``key``: the active ones in joining order, the steps they ask for
    (model -> t_limit), their results, and the batch with the models it holds."""

    def __init__(self):
        self.models: list = []
        self.waiting: dict = {}
        self.results: dict = {}
        self.batch = None
        self.batch_models: list = []


class BatchView:
    """``model._batch`` of a pool member: the batch that holds it now, each use under the
    pool's lock. Before its first step that is a batch of one of its own, built on first
    use (``model._slot`` is then 0); ``upload`` before then only leaves the host state,
    from which its group's batch will be built."""

    def __init__(self, pool: "DevicePool", model):
        self._pool, self._model = pool, model

    def upload(self, m: int, state) -> None:
        with self._pool._cond:
            batch = self._pool._batch_of(self._model, build=False)
            if batch is not None:
                batch.upload(m, state)

    def __getattr__(self, name):
        pool = self._pool
        with pool._cond:
            value = getattr(pool._batch_of(self._model), name)
        if not callable(value):
            return value

        def locked(*args, **kwargs):
            with pool._cond:
                return getattr(pool._batch_of(self._model), name)(*args, **kwargs)

        return locked


class DevicePool:
    """Runs of ``expected`` threads (each inside ``member()``) stepped together; ``build``
    and ``key`` as in the module's docstring."""

    def __init__(self, expected: int, build=None, key=None):
        if build is None or key is None:
            from .batch import DeviceBatch, _constants

            build = DeviceBatch if build is None else build
            key = _constants if key is None else key
        self._build, self._key = build, key
        self._cond = threading.Condition(threading.RLock())
        self._unregistered = int(expected)  # threads that have not joined (or exited) yet
        self._groups: dict = {}
        self._solo: dict = {}  # model -> its batch of one, before its first step
        self._threads: dict = {}
        self.stopping: tuple | None = None  # (exception class, its arguments)

    # -- a thread's membership --------------------------------------------------------------
    @contextmanager
    def member(self):
        """This thread's runs are the pool's: yields its MemberRecord; on exit, however it
        exits, its model leaves. The thread holds the pool's turn throughout but while it
        waits for a step."""
        record = MemberRecord()
        with self._cond:
            self._threads[threading.get_ident()] = record
            _local.pool = self
            try:
                yield record
            finally:
                _local.pool = None
                self._threads.pop(threading.get_ident(), None)
                if record.model is not None:
                    self._leave(record)
                if not record.counted:
                    record.counted = True
                    self._unregistered -= 1
                    self._advance_all()

    def join(self, model) -> BatchView:
        """Register ``model`` (a CudaModel being built in a member thread); a thread runs
        one model at a time, so a model it made before leaves (e.g. a resume that could
        not continue, run afresh)."""
        with self._cond:
            record = self._threads[threading.get_ident()]
            if record.model is not None:
                self._leave(record)
            group = self._groups.setdefault(self._key(model), _Group())
            group.models.append(model)
            record.model, record.group = model, group
            model._slot = 0
            if not record.counted:
                record.counted = True
                self._unregistered -= 1
                self._advance_all()
            return BatchView(self, model)

    def _leave(self, record: MemberRecord) -> None:
        model, group = record.model, record.group
        record.model = record.group = None
        group.models.remove(model)
        group.waiting.pop(model, None)
        group.results.pop(model, None)
        self._solo.pop(model, None)
        if not group.models:  # its device memory goes with it
            self._groups = {k: g for k, g in self._groups.items() if g is not group}
            group.batch, group.batch_models = None, []
        else:
            self._advance(group)

    # -- the rendezvous ----------------------------------------------------------------------
    def step(self, model, t_limit: float):
        """``model``'s share of its group's next batch step (its MemberStep, or what the
        batch gives for it), once every active member of the group asks for one."""
        with self._cond:
            self._raise_if_stopped()
            record = self._threads[threading.get_ident()]
            group = record.group
            group.waiting[model] = t_limit
            self._advance(group)
            while model not in group.results:
                if self.stopping is not None:
                    group.waiting.pop(model, None)
                    self._raise_if_stopped()
                self._cond.wait()
            result = group.results.pop(model)
            size = len(group.batch_models)
            if isinstance(result, _Raised):
                raise result.exc
            if size != record.size:
                logging.getLogger("sloshsph.run").info(
                    "stepping in a batch of %d member%s on the device (gpu/pool.py) from "
                    "t = %.6g s", size, "" if size == 1 else "s", model.t)
                record.size = size
                record.members = max(record.members, size)
            return result

    def _advance_all(self) -> None:
        for group in list(self._groups.values()):
            self._advance(group)

    def _advance(self, group: _Group) -> None:
        """One batch step of ``group`` if every member of it asks for one (and every
        thread has joined, and no stop was asked: members that leave on a stop must not
        let the rest step on); its batch built first if it does not hold exactly them."""
        if self.stopping is not None or self._unregistered > 0 or not group.models or any(
                m not in group.waiting for m in group.models):
            return
        models = list(group.models)
        try:
            if models != group.batch_models:
                batch = self._build(models)  # reads each state through its old batch
                group.batch, group.batch_models = batch, models
                for slot, m in enumerate(models):
                    m._slot = slot
                    self._solo.pop(m, None)
            results = group.batch.step([group.waiting[m] for m in models])
        except BaseException as exc:  # every member of the step raises it
            group.batch, group.batch_models = None, []
            results = [_Raised(exc)] * len(models)
        group.waiting.clear()
        group.results.update(zip(models, results))
        self._cond.notify_all()

    def _batch_of(self, model, build: bool = True):
        """The batch holding ``model`` now: its group's, else its own batch of one."""
        for group in self._groups.values():
            if model in group.batch_models:
                return group.batch
        if model not in self._solo and build:
            self._solo[model] = self._build([model])
        return self._solo.get(model)

    # -- stopping ----------------------------------------------------------------------------
    def stop(self, error=KeyboardInterrupt, *args) -> None:
        """Every member's next step raises ``error(*args)``; members waiting for a step
        raise it now."""
        self.stopping = (error, args)
        with self._cond:
            self._cond.notify_all()

    def _raise_if_stopped(self) -> None:
        if self.stopping is not None:
            error, args = self.stopping
            raise error(*args)
