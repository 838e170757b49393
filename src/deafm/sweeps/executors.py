"""Where tasks run: in this process, in local worker processes, or on a Dask cluster.

The sweep engine (:mod:`.engine`) and ``deafm verify`` (``verification.registry``) run on the same
executors. A task is a picklable top-level callable and a tuple of picklable arguments; every
executor has

* ``n_workers`` and ``name``;
* ``imap(fn, jobs)`` -- start ``fn(*args)`` for every ``args`` of ``jobs``, in that order (a caller
  that knows the costs puts the longest first), and yield ``(k, result)`` as each one finishes,
  ``k`` the position of ``args`` in ``jobs``. An exception raised by ``fn`` is raised here. Leaving
  the iteration early -- an exception or Ctrl-C in the caller, ``close()`` on the iterator --
  stops what is still running (:meth:`kill`);
* ``submit_all(fn, jobs)`` -- the results alone, in the order they finish;
* ``start()`` -- start the workers now rather than on first use; ``kill()`` -- stop every task now;
  ``close()``; and the context-manager protocol (``with ProcessExecutor(2) as ex: ...``).

Callers sort what comes back by ``k`` (the sweep by point index, verify by case id), so neither
the executor nor the worker count can change their output.

* :class:`SerialExecutor` -- this process, one task after the other (``--jobs 1`` of a sweep).
* :class:`ProcessExecutor` -- ``jobs`` spawned worker processes (``--jobs N``), started once and
  kept: BLAS/OpenMP at one thread (environment at spawn and :func:`deafm.threads.pin_threads`),
  SIGINT ignored (the parent decides and kills them), the model packages imported once at start,
  and a watchdog thread in each (:func:`start_watchdog`) that ends the worker within
  :data:`WATCHDOG_INTERVAL` s of its parent's death -- SIGKILL or SIGTERM of ``deafm verify`` or of a
  sweep leaves no worker behind, and with them gone the multiprocessing resource tracker (which
  lives until the last holder of its pipe is gone) ends too.
* :class:`DaskExecutor` -- Dask ``distributed``: an existing cluster (``--scheduler ADDRESS``) or a
  ``LocalCluster`` of worker processes with one thread each (``--dask local``). Optional extra
  ``deafm[dask]``. The workers need this package installed, not a shared file system: results
  come back to the client, which writes every file.
"""

from __future__ import annotations

import os
import time
from contextlib import contextmanager

from .. import validate

__all__ = ["SerialExecutor", "ProcessExecutor", "DaskExecutor", "make_executor", "check_executor_args",
           "THREAD_VARS", "MAX_JOBS_PER_CPU"]

#: local workers at most per CPU (``--jobs``, ``--dask local --jobs``): each worker is a process with
#: numpy, scipy and the models imported (~100-150 MB), and beyond a few per CPU more of them only
#: compete for the CPUs and the memory -- 10000 workers would take about a terabyte
MAX_JOBS_PER_CPU = 8


def max_jobs() -> int:
    return MAX_JOBS_PER_CPU * (os.cpu_count() or 1)

# the thread-count variables of OpenBLAS, OpenMP and MKL, set to 1 in the environment of spawned
# workers, so that a BLAS loaded after start-up is single-threaded from its first call too
THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")

MODELS = "models"  # preload token: every model of the deafm.models entry-point group


class _Base:
    n_workers = 1
    name = "base"

    def submit_all(self, fn, jobs):
        for _, res in self.imap(fn, jobs):
            yield res

    def start(self):
        """Nothing to start for an in-process executor; pools override this."""
        return self

    def kill(self):
        """In-process work has no workers to kill; pools override this."""

    def close(self):
        """In-process work holds no resources; pools override this."""

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.close()


class SerialExecutor(_Base):
    """This process, one task after the other, in the order given."""

    name = "serial"

    def imap(self, fn, jobs):
        for k, args in enumerate(jobs):
            yield k, fn(*args)


def _preload(names) -> None:
    """Import the modules ``names`` (``MODELS``: every registered model class). A warm-up only: a
    module that fails to import here is left alone, and fails the task that needs it with its own
    message (a worker that died of it would take every task down with it)."""
    import importlib

    for name in names:
        try:
            if name == MODELS:
                from .models import load_model, model_names

                for m in model_names():
                    try:
                        load_model(m)
                    except Exception:  # noqa: BLE001 - see the docstring
                        pass
            else:
                importlib.import_module(name)
        except Exception:  # noqa: BLE001 - see the docstring
            pass


#: seconds between two looks of a worker's watchdog at its parent
WATCHDOG_INTERVAL = 0.2


def _watch_parent(parent: int, interval: float) -> None:
    """Exit this process at once when ``parent`` is no longer its parent (it died: the worker was
    re-parented to init or a subreaper). Nothing is cleaned up -- there is no one left to report to."""
    while True:
        time.sleep(interval)
        if os.getppid() != parent:
            os._exit(70)


def start_watchdog(parent: int | None = None, interval: float = WATCHDOG_INTERVAL):
    """A daemon thread that ends this process when its parent dies (SIGKILL, SIGTERM, a crash):
    a worker never outlives the sweep or the verify run that started it. Polling ``os.getppid()``
    rather than ``prctl(PR_SET_PDEATHSIG)``, which fires on the exit of the parent *thread* that
    spawned the worker -- a pool started from a helper thread would lose its workers with it."""
    import threading

    parent = os.getppid() if parent is None else int(parent)
    if os.getppid() != parent:  # already orphaned before the thread could start
        os._exit(70)
    th = threading.Thread(target=_watch_parent, args=(parent, interval), name="deafm-parent-watchdog", daemon=True)
    th.start()
    return th


def _init_worker(preload=(), parent=None) -> None:
    """A worker's start: a watchdog that ends it when ``parent`` dies (:func:`start_watchdog`),
    SIGINT ignored (Ctrl-C reaches the whole process group; the parent kills the workers), the
    modules of ``preload`` imported, every loaded BLAS pinned to one thread."""
    import signal

    from ..threads import pin_threads

    if parent is not None:
        start_watchdog(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _preload(preload)
    pin_threads()  # after the imports: the BLAS libraries they loaded are pinned too


def _worker_pid(hold: float) -> int:
    time.sleep(hold)
    return os.getpid()


@contextmanager
def _thread_env(enabled: bool):
    """The thread variables at 1 in os.environ for the block (spawned children copy the
    environment when they start), restored afterwards."""
    if not enabled:
        yield
        return
    saved = {k: os.environ.get(k) for k in THREAD_VARS}
    os.environ.update({k: "1" for k in THREAD_VARS})
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _kill_pool(pool) -> None:
    """Kill the pool's worker processes at once and wait (briefly) until they are gone."""
    kill = getattr(pool, "kill_workers", None)  # Python >= 3.14
    procs = list((getattr(pool, "_processes", None) or {}).values())  # older: no public handle
    if kill is not None:
        try:
            kill()
        except (OSError, ValueError, RuntimeError):
            pass
    for proc in procs:
        try:
            proc.kill()
        except (OSError, ValueError, AttributeError):
            pass
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        try:
            proc.join(1.0)
        except (OSError, ValueError, AssertionError):
            pass


class ProcessExecutor(_Base):
    """A pool of ``jobs`` spawned worker processes (spawn: no state inherited from the parent),
    started once (:meth:`start`, or on first use) and reused by every :meth:`imap` until
    :meth:`close`. ``preload``: modules each worker imports when it starts (default: the
    registered model packages), so that no task pays for them. ``pin_blas``: workers run with
    BLAS/OpenMP at one thread (the default; False leaves their environment alone)."""

    name = "processes"

    def __init__(self, jobs: int, preload=(MODELS,), pin_blas: bool = True):
        validate.integer_at_least("jobs", jobs, 1)
        if isinstance(preload, str) or not all(isinstance(p, str) for p in preload):
            raise ValueError(f"preload must be a sequence of module names, got {preload!r}")
        self.n_workers = jobs
        self.preload = tuple(preload)
        self.pin_blas = bool(pin_blas)
        self.startup_seconds = None  # wall time of the last start(), workers ready
        self._pool = None

    def _ensure_pool(self):
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        if self._pool is None:
            with _thread_env(self.pin_blas):
                self._pool = ProcessPoolExecutor(self.n_workers, mp_context=mp.get_context("spawn"),
                                                 initializer=_init_worker, initargs=(self.preload, os.getpid()))
        return self._pool

    def start(self, timeout: float = 300.0):
        """Start every worker now and return once each has run its start-up (imports done)."""
        from concurrent.futures import wait
        from concurrent.futures.process import BrokenProcessPool

        if self._pool is not None:
            return self
        t0 = time.perf_counter()
        pool = self._ensure_pool()
        seen = set()
        try:
            while len(seen) < self.n_workers:
                if time.perf_counter() - t0 > timeout:
                    raise RuntimeError(f"{len(seen)} of {self.n_workers} worker processes started in {timeout} s")
                # n tasks at once make the pool spawn its n workers; each holds its worker a little,
                # so a worker that is ready cannot answer for one that is still importing
                with _thread_env(self.pin_blas):
                    futs = [pool.submit(_worker_pid, 0.02) for _ in range(self.n_workers)]
                wait(futs)
                seen.update(f.result() for f in futs)
        except BrokenProcessPool as exc:
            self.kill()
            raise RuntimeError(f"a worker process failed to start (preload {self.preload!r}): {exc}") from None
        except BaseException:
            self.kill()
            raise
        self.startup_seconds = time.perf_counter() - t0
        return self

    def worker_pids(self) -> list:
        """The pids of the pool's worker processes now (empty before the first use)."""
        procs = (getattr(self._pool, "_processes", None) or {}) if self._pool is not None else {}
        return sorted(int(p) for p in procs)

    #: tasks in flight per worker: enough to keep every worker busy, few enough that a sweep of
    #: 10^5 points neither builds 10^5 futures before its first result nor holds their arguments
    WINDOW_PER_WORKER = 4

    def imap(self, fn, jobs):
        from concurrent.futures import FIRST_COMPLETED, wait

        pool = self._ensure_pool()
        source = enumerate(jobs)
        window = self.WINDOW_PER_WORKER * self.n_workers
        pending = {}

        def fill():
            with _thread_env(self.pin_blas):  # the pool spawns its workers as tasks come in
                for k, args in source:
                    pending[pool.submit(fn, *args)] = k
                    if len(pending) >= window:
                        break

        finished = False
        try:
            fill()
            while pending:
                done, _ = wait(list(pending), return_when=FIRST_COMPLETED)
                for fut in sorted(done, key=pending.get):
                    k = pending.pop(fut)
                    yield k, fut.result()
                fill()
            finished = True
        finally:
            if not finished:  # Ctrl-C, an error, or the caller stopped iterating: stop the workers now
                self.kill()

    def kill(self):
        """Kill the workers at once (running tasks are lost); the next use starts a fresh pool."""
        if self._pool is not None:
            pool, self._pool = self._pool, None
            _kill_pool(pool)

    def close(self):
        if self._pool is not None:
            pool, self._pool = self._pool, None
            pool.shutdown(wait=True, cancel_futures=True)


def _import_distributed():
    try:
        import distributed
    except ModuleNotFoundError:
        raise ValueError("Dask executors need the optional extra: pip install 'deafm[dask]'") from None
    return distributed


class DaskExecutor(_Base):
    """Dask ``distributed``: ``DaskExecutor(address)`` connects to a running scheduler;
    ``DaskExecutor(n_workers=N)`` starts a ``LocalCluster`` of N worker processes, one thread each,
    and stops it on :meth:`close`. ``client=`` uses an existing ``distributed.Client``. Every worker
    is pinned to one BLAS thread and imports ``preload`` (default: the model packages) at start."""

    name = "dask"

    def __init__(self, address: str | None = None, n_workers: int | None = None, client=None,
                 preload=(MODELS,)):
        distributed = _import_distributed()
        self._cluster = None
        self._own_client = client is None
        self._futures = []
        if client is not None:
            self.client = client
        elif address is not None:
            if not isinstance(address, str) or not address.strip():
                raise ValueError(f"scheduler address must be a non-empty string like tcp://host:8786, got {address!r}")
            try:
                # not the process's default client: a failed connection would otherwise leave dask's
                # global config pointing at it, and the next dask user (xarray's writer) waiting on it
                self.client = distributed.Client(address, timeout="20s", set_as_default=False)
            except OSError as exc:
                raise ValueError(f"cannot reach the Dask scheduler at {address!r}: {exc}") from None
            except (MemoryError, ValueError, TypeError, EOFError, KeyError, IndexError) as exc:
                # a server that is not a Dask scheduler answers bytes that Dask's protocol reads as
                # a frame length of exabytes (MemoryError) or as a garbled message
                raise ValueError(f"{address!r} is not a Dask scheduler: the server there did not speak Dask's "
                                 f"protocol ({type(exc).__name__}); give the address of a running "
                                 "`dask scheduler` (tcp://host:8786)") from None
        else:
            n = n_workers or os.cpu_count() or 1
            validate.integer_at_least("n_workers", n, 1)
            self._cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                                     dashboard_address=None, env={k: "1" for k in THREAD_VARS})
            self.client = distributed.Client(self._cluster, set_as_default=False)
        self.client.run(_dask_worker_init, tuple(preload))
        self.n_workers = max(1, len(self.client.scheduler_info().get("workers", {})))

    def imap(self, fn, jobs):
        import functools

        distributed = _import_distributed()
        jobs = [tuple(a) for a in jobs]
        if not jobs:
            return
        # one map call (tasks keep their order of submission) and results gathered in batches: a
        # submit and a result() call per task cost ~3x more round trips to the scheduler
        futures = self.client.map(functools.partial(_apply, fn), jobs, pure=False)
        self._futures = futures
        position = {f.key: k for k, f in enumerate(futures)}
        finished = False
        try:
            for fut, res in distributed.as_completed(futures, loop=self.client.loop, with_results=True):
                k = position[fut.key]
                fut.release()
                yield k, res
            finished = True
        finally:
            if not finished:
                self.kill()
            self._futures = []

    def kill(self):
        """Cancel every task of the running :meth:`imap` (a task already on a worker runs to its end
        there; its result is dropped)."""
        pending = [f for f in self._futures if not f.done()]
        if pending:
            try:
                self.client.cancel(pending, force=True)
            except Exception:  # noqa: BLE001 - a client already closing has nothing left to cancel
                pass

    def close(self):
        if self._own_client:
            self.client.close()
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None


def _apply(fn, args):
    return fn(*args)


def _dask_worker_init(preload=()) -> None:
    """On every Dask worker: the modules of ``preload`` imported, BLAS pinned to one thread (the
    worker's own threads and signals belong to Dask: nothing else is changed)."""
    from ..threads import pin_threads

    _preload(preload)
    pin_threads()


def check_executor_args(jobs: int | None = None, dask: str | None = None, scheduler: str | None = None) -> None:
    """The checks of :func:`make_executor`'s arguments alone (nothing started): ValueError naming
    the option."""
    if scheduler is not None and dask is not None:
        raise ValueError("give either --scheduler ADDRESS or --dask local, not both")
    if jobs is not None:
        validate.integer_at_least("jobs", jobs, 1)
    if jobs is not None and jobs > max_jobs():
        raise ValueError(f"--jobs {jobs}: at most {max_jobs()} local workers ({MAX_JOBS_PER_CPU} per CPU, "
                         f"{os.cpu_count() or 1} CPUs); each is a process with numpy, scipy and the models loaded, "
                         "and more of them only compete for the CPUs and the memory")
    if scheduler is not None and (not isinstance(scheduler, str) or not scheduler.strip()):
        raise ValueError(f"--scheduler needs the address of a running Dask scheduler (tcp://host:8786), "
                         f"got {scheduler!r}; for a local cluster use --dask local")
    if dask is not None and dask != "local":
        raise ValueError(f"--dask takes 'local' (a LocalCluster), got {dask!r}; for a running cluster use --scheduler ADDRESS")


def make_executor(jobs: int | None = None, dask: str | None = None, scheduler: str | None = None,
                  serial_for_one: bool = True, preload=(MODELS,)):
    """The executor of the command-line options: ``--scheduler ADDRESS`` (a running Dask
    cluster), ``--dask local`` (a LocalCluster of ``jobs`` or cpu-count workers), or ``--jobs N``
    local processes (for N = 1, the default, this process unless ``serial_for_one`` is False);
    arguments checked by :func:`check_executor_args`."""
    check_executor_args(jobs, dask, scheduler)
    if scheduler is not None:
        return DaskExecutor(address=scheduler, preload=preload)
    if dask is not None:
        return DaskExecutor(n_workers=jobs, preload=preload)
    if (jobs is None or jobs == 1) and serial_for_one:
        return SerialExecutor()
    return ProcessExecutor(jobs or 1, preload=preload)
