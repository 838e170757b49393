"""The executor layer shared by the sweeps and ``deafm verify`` (issue 10): a task is a picklable
callable and its arguments; ``imap`` starts them in the order given and yields ``(k, result)`` as
they finish; an error in a task is raised; leaving early kills the workers; workers start once,
pinned to one BLAS thread, with SIGINT ignored and the model packages imported."""

from __future__ import annotations

import operator
import os
import signal
import sys
import time

import pytest

from deafm.sweeps.executors import THREAD_VARS, ProcessExecutor, SerialExecutor, make_executor


def worker_state(_):
    """What a worker looks like from inside (a module-level function: picklable by reference)."""
    from deafm.threads import blas_threads

    return {"pid": os.getpid(), "env": {k: os.environ.get(k) for k in THREAD_VARS},
            "sigint_ignored": signal.getsignal(signal.SIGINT) == signal.SIG_IGN,
            "models_loaded": {"deafm_rom", "deafm_fe"} <= set(sys.modules), "blas_threads": blas_threads()}


def sleep_span(seconds):
    t0 = time.time()
    time.sleep(seconds)
    return os.getpid(), t0, time.time()


JOBS = [(k, 10 * k) for k in range(12)]


@pytest.fixture(scope="module")
def pool2():
    """Two workers started once for the tests below (the model packages preloaded)."""
    saved = {k: os.environ.pop(k, None) for k in THREAD_VARS}  # a parent without the variables
    try:
        ex = ProcessExecutor(2).start()
        yield ex
        ex.close()
    finally:
        for k, v in saved.items():
            if v is not None:
                os.environ[k] = v


def test_imap_gives_every_task_once_with_its_position(pool2):
    for ex in (SerialExecutor(), pool2):
        got = list(ex.imap(operator.add, JOBS))
        again = list(ex.imap(operator.mul, JOBS))  # the same workers, a second batch
        assert sorted(k for k, _ in got) == list(range(len(JOBS)))
        assert dict(got) == {k: a + b for k, (a, b) in enumerate(JOBS)}
        assert dict(again) == {k: a * b for k, (a, b) in enumerate(JOBS)}


def test_one_worker_runs_the_tasks_in_the_order_given():
    # one worker takes the tasks from the queue in submission order: they finish in that order
    # even when the first is the slowest (callers rely on it to start long tasks first)
    with ProcessExecutor(1, preload=()) as ex:
        got = [k for k, _ in ex.imap(time.sleep, [(0.3,), (0.0,), (0.1,), (0.0,)])]
    assert got == [0, 1, 2, 3]


def test_workers_start_once_pinned_with_sigint_ignored_and_models_imported(pool2):
    assert pool2.startup_seconds > 0
    first = [r for _, r in pool2.imap(worker_state, [(i,) for i in range(8)])]
    second = [r for _, r in pool2.imap(worker_state, [(i,) for i in range(8)])]
    pids = {r["pid"] for r in first}
    assert len(pids) <= 2 and os.getpid() not in pids
    assert {r["pid"] for r in second} <= pids  # the same processes: started once, kept
    for r in first:
        assert r["env"] == {k: "1" for k in THREAD_VARS} and r["blas_threads"] == 1
        assert r["sigint_ignored"] and r["models_loaded"]
    assert all(os.environ.get(k) is None for k in THREAD_VARS)  # the parent's environment restored


def test_start_brings_up_every_worker(pool2):
    # both workers are up: two 1 s tasks run at the same time, in two processes (a worker
    # spawned only now would start its task after the other had ended)
    (p1, a1, b1), (p2, a2, b2) = [r for _, r in pool2.imap(sleep_span, [(1.0,), (1.0,)])]
    assert p1 != p2 and max(a1, a2) < min(b1, b2), (a1, b1, a2, b2)


def _state(pid):
    """The kernel's state letter of process ``pid`` (``None`` when it no longer exists)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return None
    except OSError:  # no /proc: ask with signal 0
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return None
        return "?"


def _running(pid):
    """Alive and not a zombie (a killed worker not yet reaped is dead: state Z or X)."""
    return _state(pid) not in (None, "Z", "X")


def test_an_error_or_leaving_early_stops_the_workers_and_the_executor_recovers(pool2):
    with pytest.raises(ZeroDivisionError):
        list(pool2.imap(operator.truediv, [(1.0, 1.0), (1.0, 2.0), (1.0, 0.0), (1.0, 4.0)]))
    with pytest.raises(ZeroDivisionError):
        list(SerialExecutor().imap(operator.truediv, [(1.0, 0.0)]))
    # a new pool on the next use; leaving its iteration early kills the running tasks at once
    it = pool2.imap(time.sleep, [(0.0,), (60.0,), (60.0,)])
    assert next(it) == (0, None)
    pids = [w.pid for w in pool2._pool._processes.values()]
    assert pids
    it.close()  # what an exception or Ctrl-C in the caller does to the iteration
    # the workers running the 60 s tasks are killed, not waited for: dead when close() returns (a
    # structural check, no wall-clock bound). Asked of the kernel: Process.is_alive() says True for
    # a worker the pool's own thread has already reaped (its waitpid fails), which flaked once
    assert not any(_running(pid) for pid in pids), [(pid, _state(pid)) for pid in pids]
    assert sorted(r for _, r in pool2.imap(operator.truediv, [(1.0, 2.0), (3.0, 4.0)])) == [0.5, 0.75]


def test_make_executor_choices():
    assert isinstance(make_executor(), SerialExecutor) and isinstance(make_executor(1), SerialExecutor)
    one = make_executor(1, serial_for_one=False)
    assert isinstance(one, ProcessExecutor) and one.n_workers == 1
    assert make_executor(3).n_workers == 3
    for bad in (0, -2, 1.5, True):
        with pytest.raises(ValueError, match="jobs must be an integer >= 1"):
            make_executor(bad)
    with pytest.raises(ValueError, match="preload must be a sequence of module names"):
        ProcessExecutor(2, preload="deafm_fe")
