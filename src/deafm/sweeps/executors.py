"""Where sweep points run: in this process, in local worker processes, or on a Dask cluster.

Every executor has ``n_workers``, ``submit_all(fn, jobs)`` -- an iterator over the results of
``fn(*args)`` for each ``args`` in ``jobs``, in the order they finish -- and ``close()``; the sweep
engine stores each result as it arrives and sorts by point index, so the executor and the worker
count never change the Dataset.

* :class:`SerialExecutor` -- this process, one point after the other (``--jobs 1``).
* :class:`ProcessExecutor` -- ``jobs`` spawned worker processes (``--jobs N``), BLAS pinned to one
  thread in each (:func:`deafm.threads.pin_threads`).
* :class:`DaskExecutor` -- Dask ``distributed``: an existing cluster (``--scheduler ADDRESS``) or a
  ``LocalCluster`` of worker processes with one thread each (``--dask local``). Optional extra
  ``deafm[dask]``. The workers need this package installed, not a shared file system: results
  come back to the client, which writes the journal.
"""

from __future__ import annotations

import os

__all__ = ["SerialExecutor", "ProcessExecutor", "DaskExecutor", "make_executor"]


class SerialExecutor:
    n_workers = 1
    name = "serial"

    def submit_all(self, fn, jobs):
        for args in jobs:
            yield fn(*args)

    def close(self):
        pass


def _init_worker():
    from ..threads import pin_threads

    pin_threads()


class ProcessExecutor:
    """A pool of ``jobs`` spawned processes (spawn: no state inherited from the parent)."""

    name = "processes"

    def __init__(self, jobs: int):
        if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
            raise ValueError(f"jobs must be an integer >= 1, got {jobs!r}")
        self.n_workers = jobs
        self._pool = None

    def submit_all(self, fn, jobs):
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor, as_completed

        if self._pool is None:
            self._pool = ProcessPoolExecutor(self.n_workers, mp_context=mp.get_context("spawn"),
                                             initializer=_init_worker)
        futures = [self._pool.submit(fn, *args) for args in jobs]
        try:
            for fut in as_completed(futures):
                yield fut.result()
        finally:
            for fut in futures:
                fut.cancel()

    def close(self):
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


def _import_distributed():
    try:
        import distributed
    except ModuleNotFoundError:
        raise ValueError("Dask executors need the optional extra: pip install 'deafm[dask]'") from None
    return distributed


class DaskExecutor:
    """Dask ``distributed``: ``DaskExecutor(address)`` connects to a running scheduler;
    ``DaskExecutor(n_workers=N)`` starts a ``LocalCluster`` of N worker processes, one thread each,
    and stops it on :meth:`close`. ``client=`` uses an existing ``distributed.Client``."""

    name = "dask"

    def __init__(self, address: str | None = None, n_workers: int | None = None, client=None):
        distributed = _import_distributed()
        self._cluster = None
        self._own_client = client is None
        if client is not None:
            self.client = client
        elif address:
            if not isinstance(address, str):
                raise ValueError(f"scheduler address must be a string like tcp://host:8786, got {address!r}")
            try:
                self.client = distributed.Client(address, timeout="20s")
            except OSError as exc:
                raise ValueError(f"cannot reach the Dask scheduler at {address!r}: {exc}") from None
        else:
            n = n_workers or os.cpu_count() or 1
            if isinstance(n, bool) or not isinstance(n, int) or n < 1:
                raise ValueError(f"n_workers must be an integer >= 1, got {n_workers!r}")
            self._cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                                     dashboard_address=None)
            self.client = distributed.Client(self._cluster)
        self.client.run(_init_worker)  # pin the BLAS pools of every worker to one thread
        self.n_workers = max(1, len(self.client.scheduler_info().get("workers", {})))

    def submit_all(self, fn, jobs):
        distributed = _import_distributed()
        futures = [self.client.submit(fn, *args, pure=False) for args in jobs]
        ac = distributed.as_completed(futures)
        try:
            for fut in ac:
                res = fut.result()
                fut.release()
                yield res
        finally:
            self.client.cancel([f for f in futures if not f.done()])

    def close(self):
        if self._own_client:
            self.client.close()
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None


def make_executor(jobs: int | None = None, dask: str | None = None, scheduler: str | None = None):
    """The executor of the command-line options: ``--scheduler ADDRESS`` (a running Dask
    cluster), ``--dask local`` (a LocalCluster of ``jobs`` or cpu-count workers), or ``--jobs N``
    local processes (serial for N = 1, the default)."""
    if scheduler is not None and dask is not None:
        raise ValueError("give either --scheduler ADDRESS or --dask local, not both")
    if jobs is not None and (isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1):
        raise ValueError(f"jobs must be an integer >= 1, got {jobs!r}")
    if scheduler is not None:
        return DaskExecutor(address=scheduler)
    if dask is not None:
        if dask != "local":
            raise ValueError(f"--dask takes 'local' (a LocalCluster), got {dask!r}; for a running cluster use --scheduler ADDRESS")
        return DaskExecutor(n_workers=jobs)
    if jobs is None or jobs == 1:
        return SerialExecutor()
    return ProcessExecutor(jobs)
