"""The device pool's protocol (gpu/pool.py) with a fake batch, no numba.cuda: the
rendezvous, members leaving, a failing member, a stop, groups and the threads' turns.
Every thread is joined with a timeout, so a deadlock fails in a second, not a hang."""

from __future__ import annotations

import threading
import time

import pytest

from sloshsph.driver.signals import Stopped
from sloshsph.gpu.pool import DevicePool, current_pool

TIMEOUT = 5.0


class FakeModel:
    def __init__(self, name, key=0, fail_at=None):
        self.name, self.key, self.fail_at = name, key, fail_at
        self.t, self.steps, self._slot = 0.0, 0, None


class FakeBatch:
    """Steps each model to its t_limit; a model's ``fail_at`` step gives "failed"."""

    log: list = []

    def __init__(self, models):
        self.models = list(models)
        FakeBatch.log.append(("build", [m.name for m in self.models]))

    def step(self, t_limits):
        FakeBatch.log.append(("step", [m.name for m in self.models]))
        out = []
        for m, t in zip(self.models, t_limits):
            out.append("failed" if m.fail_at == m.steps + 1 else (t, len(self.models)))
        return out

    def whoami(self, slot):
        return self.models[slot]

    def upload(self, slot, state):
        FakeBatch.log.append(("upload", [self.models[slot].name]))


class Failed(Exception):
    pass


def drive(pool, model, steps, results, before=None, after_each=None):
    """A member thread: join, ``steps`` steps (a "failed" result raises), leave."""
    try:
        with pool.member():
            if before is not None:
                before()
            view = pool.join(model)
            for k in range(steps):
                r = pool.step(model, 0.1 * (k + 1))
                if r == "failed":
                    raise Failed(model.name)
                assert view.whoami(model._slot) is model  # the slot follows rebuilds
                model.t, model.steps = r[0], model.steps + 1
                if after_each is not None:
                    after_each(model)
        results[model.name] = ("completed", model.steps)
    except BaseException as exc:  # noqa: BLE001
        results[model.name] = (type(exc).__name__, model.steps)


def run_threads(pool, jobs):
    results: dict = {}
    threads = [threading.Thread(target=drive, args=(pool, *job[:2], results), kwargs=job[2]
                                if len(job) > 2 else {}, daemon=True) for job in jobs]
    for t in threads:
        t.start()
    for t in threads:
        t.join(TIMEOUT)
    assert not any(t.is_alive() for t in threads), "deadlock"
    return results


def beside(target, pool, model, steps, results):
    """``target`` in a thread beside an ordinary member (``drive``); both joined."""
    threads = [threading.Thread(target=target, daemon=True),
               threading.Thread(target=drive, args=(pool, model, steps, results), daemon=True)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(TIMEOUT)
    assert not any(t.is_alive() for t in threads), "deadlock"


@pytest.fixture(autouse=True)
def fresh_log():
    FakeBatch.log = []


def new_pool(n):
    return DevicePool(n, build=FakeBatch, key=lambda m: m.key)


def steps_of(log):
    return [names for what, names in log if what == "step"]


def builds_of(log):
    return [names for what, names in log if what == "build"]


def test_every_step_is_one_batch_step_of_all_members():
    models = [FakeModel(c) for c in "abc"]
    results = run_threads(new_pool(3), [(m, 4) for m in models])
    assert results == {c: ("completed", 4) for c in "abc"}
    assert len(builds_of(FakeBatch.log)) == 1
    assert [sorted(s) for s in steps_of(FakeBatch.log)] == [["a", "b", "c"]] * 4
    assert all(m.t == pytest.approx(0.4) for m in models)


def test_a_member_that_ends_leaves_and_the_batch_is_built_again_without_it():
    a, b, c = FakeModel("a"), FakeModel("b"), FakeModel("c")
    results = run_threads(new_pool(3), [(a, 1), (b, 3), (c, 5)])
    assert results == {"a": ("completed", 1), "b": ("completed", 3), "c": ("completed", 5)}
    sizes = [len(s) for s in steps_of(FakeBatch.log)]
    assert sizes == [3, 2, 2, 1, 1]
    assert [sorted(b) for b in builds_of(FakeBatch.log)] == [["a", "b", "c"], ["b", "c"], ["c"]]


def test_a_failing_member_fails_alone():
    bad = FakeModel("bad", fail_at=2)
    good = [FakeModel("g1"), FakeModel("g2")]
    results = run_threads(new_pool(3), [(bad, 5)] + [(m, 5) for m in good])
    assert results["bad"] == ("Failed", 1)
    assert results["g1"] == results["g2"] == ("completed", 5)
    assert [len(s) for s in steps_of(FakeBatch.log)] == [3, 3, 2, 2, 2]


def test_an_error_before_the_first_step_or_the_join_makes_nobody_wait():
    def boom():
        raise RuntimeError("setup")

    early, joined = FakeModel("early"), FakeModel("joined")
    ok = FakeModel("ok")
    results = run_threads(new_pool(3), [(early, 3, {"before": boom}), (joined, 0), (ok, 3)])
    assert results["early"] == ("RuntimeError", 0)
    assert results["joined"] == ("completed", 0) and results["ok"] == ("completed", 3)
    assert [s for s in steps_of(FakeBatch.log)] == [["ok"]] * 3


def test_a_thread_that_never_comes_is_waited_for_only_until_it_exits():
    # the pool expects 2; the second thread starts late and exits without a model
    pool = new_pool(2)
    results: dict = {}
    first = threading.Thread(target=drive, args=(pool, FakeModel("a"), 2, results), daemon=True)
    first.start()
    time.sleep(0.1)
    assert FakeBatch.log == []  # a has not stepped alone: the other may still join
    def late():
        with pool.member():
            pass

    second = threading.Thread(target=late, daemon=True)
    second.start()
    for t in (first, second):
        t.join(TIMEOUT)
    assert results == {"a": ("completed", 2)}


def test_stop_raises_stopped_at_every_members_next_step():
    pool = new_pool(3)
    seen = threading.Event()

    def after_each(model):
        if model.steps == 2:
            seen.set()
            pool.stop(Stopped, "SIGTERM")

    models = [FakeModel(c) for c in "abc"]
    results = run_threads(pool, [(models[0], 10, {"after_each": after_each})] +
                          [(m, 10) for m in models[1:]])
    assert seen.is_set()
    assert {r[0] for r in results.values()} == {"Stopped"}
    assert all(r[1] == 2 for r in results.values()), results  # every one stopped after step 2
    assert len(steps_of(FakeBatch.log)) == 2


def test_a_forced_stop_is_a_bare_keyboard_interrupt():
    pool = new_pool(1)
    pool.stop()
    results = run_threads(pool, [(FakeModel("a"), 3)])
    assert results == {"a": ("KeyboardInterrupt", 0)}


def test_members_of_different_constants_are_batched_apart():
    models = [FakeModel("a1", 1), FakeModel("b1", 2), FakeModel("a2", 1), FakeModel("b2", 2)]
    results = run_threads(new_pool(4), [(models[0], 2), (models[1], 3), (models[2], 2),
                                        (models[3], 3)])
    assert all(r[0] == "completed" for r in results.values())
    batches = [sorted(s) for s in steps_of(FakeBatch.log)]
    assert batches.count(["a1", "a2"]) == 2 and batches.count(["b1", "b2"]) == 3
    assert len(batches) == 5


def test_a_batch_step_that_raises_reaches_every_member():
    class Broken(FakeBatch):
        def step(self, t_limits):
            raise RuntimeError("device lost")

    pool = DevicePool(2, build=Broken, key=lambda m: 0)
    results = run_threads(pool, [(FakeModel("a"), 3), (FakeModel("b"), 3)])
    assert results == {"a": ("RuntimeError", 0), "b": ("RuntimeError", 0)}


def test_a_second_model_of_one_thread_replaces_its_first():
    # a resume that cannot continue, run afresh: the abandoned model must not be waited for
    pool = new_pool(2)
    results: dict = {}

    def twice():
        with pool.member():
            pool.join(FakeModel("abandoned"))
            m = FakeModel("fresh")
            pool.join(m)
            for k in range(2):
                pool.step(m, 0.1 * (k + 1))
        results["fresh"] = "completed"

    beside(twice, pool, FakeModel("other"), 2, results)
    assert results == {"fresh": "completed", "other": ("completed", 2)}
    assert all("abandoned" not in s for s in steps_of(FakeBatch.log))


def test_members_take_turns_on_the_host_and_see_their_pool():
    pool = new_pool(3)
    inside, worst = [0], [0]
    lock = threading.Lock()

    def after_each(model):
        assert current_pool() is pool
        with lock:
            inside[0] += 1
            worst[0] = max(worst[0], inside[0])
        time.sleep(0.01)
        with lock:
            inside[0] -= 1

    results = run_threads(pool, [(FakeModel(c), 3, {"after_each": after_each}) for c in "abc"])
    assert all(r == ("completed", 3) for r in results.values())
    assert worst[0] == 1
    assert current_pool() is None


class _Progress:
    def __init__(self):
        self.done = []

    def member_done(self, name, result):
        self.done.append((name, result["status"]))


def _members(names):
    from types import SimpleNamespace

    return [SimpleNamespace(name=n, config=None) for n in names]


def test_a_sweeps_device_members_run_in_one_pool_and_sigint_stops_them(monkeypatch, tmp_path):
    import os
    import signal

    import sloshsph.gpu.pool as pool_module
    from sloshsph.sweeps.batched import run_batched

    monkeypatch.setattr(pool_module, "DevicePool",
                        lambda n: DevicePool(n, build=FakeBatch, key=lambda m: 0))
    fired = threading.Event()

    def run_member(cfg, folder, resume):  # steps until stopped, as a run would
        pool = current_pool()
        model = FakeModel(folder)
        pool.join(model)
        k = 0
        while True:
            k += 1
            pool.step(model, 0.1 * k)
            if k == 3 and not fired.is_set():
                fired.set()
                threading.Timer(0.05, os.kill, (os.getpid(), signal.SIGINT)).start()

    outcome, progress = {}, _Progress()
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        run_batched(_members(["a", "b", "c"]), tmp_path, outcome, progress, set(), run_member)
    assert time.monotonic() - start < TIMEOUT
    assert {n: r["status"] for n, r in outcome.items()} == {n: "interrupted" for n in "abc"}
    assert sorted(progress.done) == [(n, "interrupted") for n in "abc"]
    assert {len(s) for s in steps_of(FakeBatch.log)} == {3}, FakeBatch.log


def test_a_sweeps_device_member_that_raises_is_recorded_failed(monkeypatch, tmp_path):
    import sloshsph.gpu.pool as pool_module
    from sloshsph.sweeps.batched import run_batched

    monkeypatch.setattr(pool_module, "DevicePool",
                        lambda n: DevicePool(n, build=FakeBatch, key=lambda m: 0))

    def run_member(cfg, folder, resume):
        model = FakeModel(folder)
        current_pool().join(model)
        for k in range(2 if folder.endswith("ok") else 1):
            current_pool().step(model, 0.1 * (k + 1))
        if folder.endswith("bad"):
            raise RuntimeError("device fault")
        return {"status": "completed", "error": ""}

    outcome = {}
    run_batched(_members(["ok", "bad"]), tmp_path, outcome, _Progress(), set(), run_member)
    assert outcome["ok"]["status"] == "completed"
    assert outcome["bad"]["status"] == "failed" and "device fault" in outcome["bad"]["error"]
    assert [len(s) for s in steps_of(FakeBatch.log)] == [2, 1]


def test_before_its_first_step_a_member_uploads_to_nothing_and_reads_a_batch_of_its_own():
    # a resume's restore sets the host state, from which the group's batch is built; a
    # measurement at t = 0 reads a batch of one of its own
    pool = new_pool(2)
    seen = {}

    def before_first():
        with pool.member():
            a = FakeModel("a")
            view = pool.join(a)
            view.upload(a._slot, None)
            seen["upload"] = list(FakeBatch.log)
            seen["solo"] = view.whoami(a._slot) is a
            pool.step(a, 0.1)
            view.upload(a._slot, None)

    results: dict = {}
    beside(before_first, pool, FakeModel("b"), 1, results)
    assert seen == {"upload": [], "solo": True}
    assert FakeBatch.log[0] == ("build", ["a"])  # the batch of its own
    assert sorted(builds_of(FakeBatch.log)[1]) == ["a", "b"]
    assert FakeBatch.log[-1] == ("upload", ["a"])  # into the group's batch now


def test_members_that_leave_on_a_stop_do_not_let_a_waiting_one_step_on():
    # b arrives last at step 1, goes on first and waits at step 2; then a asks the stop
    # and leaves: b must raise, not step alone
    pool = new_pool(2)
    results: dict = {}
    a, b = FakeModel("a"), FakeModel("b")

    def after_each(model):
        pool.stop(Stopped, "SIGINT")

    first = threading.Thread(target=drive, args=(pool, a, 5, results),
                             kwargs={"after_each": after_each}, daemon=True)
    second = threading.Thread(target=drive, args=(pool, b, 5, results), daemon=True)
    first.start()
    time.sleep(0.2)
    second.start()
    for t in (first, second):
        t.join(TIMEOUT)
    assert results == {"a": ("Stopped", 1), "b": ("Stopped", 1)}
    assert len(steps_of(FakeBatch.log)) == 1
