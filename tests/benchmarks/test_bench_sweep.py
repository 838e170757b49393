"""Sweep engine and FE scale benchmarks of issue 10 (``pytest tests/benchmarks --benchmark-only``).

* ``test_fe_sweep_two_workers``: the 64-point FE sweep (task ``simulate``, t_end = 1, W0 = 1e-4,
  16 elements, phi_dc 0..140 V x Z 50..85 nm, 8 x 8) on 1 and 2 local worker processes, as a user
  runs it (journal and netCDF file written). Each side gets a started pool (workers spawned, model
  packages imported: :meth:`ProcessExecutor.start`) and one warm-up sweep of one simulate point per
  worker; then the same 64 points are timed, 1 and 2 workers alternating, five times each, best of five (the same work took
  0.73 s in one run and 1.0 s in the next on this shared 2-CPU machine: the best round is the
  machine at its own speed).
  The speed-up (bar: >= 1.8 on 2 cores) is in extra_info with where the rest goes: the points' own
  time (their ``elapsed`` in the journal), the wait at the end, the start-up (not timed), the
  journal write and the machine's own ceiling for two processes at the time of the run.
* ``test_dask_overhead_per_point``: the same worker count (2) through local processes and a Dask
  LocalCluster: a trivial task (``operator.add``, 400 tasks: the round trip) and the real one (32
  of the FE points above through the sweep engine); the added wall time per point.
* ``test_fe_step_scale``: the generalized-alpha step at 1024, 8192, 65536 and 10^5 elements in the
  default environment (BLAS threads as the user has them), with the single-threaded kernels of
  :mod:`deafm.threads` and without them (the "before"); growth factors and bytes per element.
"""

import json
import operator
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from deafm.sweeps import DaskExecutor, ProcessExecutor, run_sweep
from deafm.sweeps.journal import Journal, journal_dir

FE_GRID = {"phi_dc": "0:140:8", "Z": "50e-9:85e-9:8"}
FE_OPTS = {"t_end": 1.0}
FE_MODEL = {"n_elements": 16}
ROUNDS = 5


def _fe_sweep(ex, out, grid=FE_GRID):
    t0 = time.perf_counter()
    ds, stats = run_sweep("simulate", grid, model="fe", model_options=FE_MODEL, options=FE_OPTS, executor=ex,
                          out=out, progress=None)
    return time.perf_counter() - t0, ds, stats


def _point_seconds(out, n):
    """The points' own wall time in the workers (model built, task run), from the journal."""
    j = Journal.open(journal_dir(out))
    return [j.read(i)["elapsed"] for i in range(n)]


def _started(n):
    ex = ProcessExecutor(n).start()
    # one simulate point per worker first: the FE transient path's lazy imports and first calls
    warm = {"phi_dc": [float(k) for k in range(n)]}
    run_sweep("simulate", warm, model="fe", model_options=FE_MODEL, options={"t_end": 0.05}, executor=ex,
              progress=None)
    return ex


_SOLO = """
import time
from deafm import presets
from deafm_fe import BeamFE
from deafm.threads import pin_threads
pin_threads()
BeamFE(presets.paper(), 16).simulate(0.05, W0=1e-4)
t = time.perf_counter()
for phi in range(0, 80, 10):
    BeamFE(presets.paper(phi_dc=float(phi)), 16).simulate(1.0, W0=1e-4)
print(time.perf_counter() - t)
"""


def _machine_ceiling():
    """2 t(one process alone) / t(two independent processes at once): the speed-up this machine
    gives two processes at the time of the run (2.0 on two idle cores), without the sweep engine."""
    def solo():
        return float(subprocess.run([sys.executable, "-c", _SOLO], capture_output=True, text=True,
                                    check=True).stdout)

    def pair():
        procs = [subprocess.Popen([sys.executable, "-c", _SOLO], stdout=subprocess.PIPE, text=True) for _ in range(2)]
        return max(float(p.communicate()[0]) for p in procs)

    # best of three each, alternating: one of each gave 1.25x to 2.87x on this shared machine
    alone, both = [], []
    for _ in range(3):
        alone.append(solo())
        both.append(pair())
    return 2.0 * min(alone) / min(both)


def test_fe_sweep_two_workers(benchmark, tmp_path):
    pools = {1: _started(1), 2: _started(2)}
    rounds = {1: [], 2: []}
    data = {}

    def run():
        for r in range(ROUNDS):
            for n in (1, 2):
                out = tmp_path / f"w{n}-r{r}.nc"
                wall, ds, stats = _fe_sweep(pools[n], out)
                rounds[n].append(wall)
                data[n, r] = (ds, _point_seconds(out, stats.n_points))

    try:
        benchmark.pedantic(run, rounds=1, iterations=1)
    finally:
        startup = {n: pools[n].startup_seconds for n in pools}
        for ex in pools.values():
            ex.close()
    t1, t2 = min(rounds[1]), min(rounds[2])
    r2 = rounds[2].index(t2)
    work2 = sum(data[2, r2][1])  # the points' own time on 2 workers
    work1 = sum(data[1, rounds[1].index(t1)][1])
    ceiling = _machine_ceiling()
    benchmark.extra_info.update(
        n_points=64, task="simulate t_end=1 W0=1e-4", n_elements=16, seconds_1_worker=t1, seconds_2_workers=t2,
        all_rounds={str(n): v for n, v in rounds.items()}, speedup=t1 / t2, machine_ceiling=ceiling,
        speedup_over_ceiling=(t1 / t2) / ceiling,
        points_seconds_1_worker=work1, points_seconds_2_workers=work2,
        # wall time on 2 workers beyond an even split of the points' own time: the wait for the
        # last point, dispatch, results, journal, the netCDF file
        overhead_2_workers=t2 - work2 / 2, overhead_1_worker=t1 - work1,
        startup_seconds=startup, load_average=os.getloadavg())
    ref = data[1, 0][0]
    for (n, r), (ds, _) in data.items():
        assert ds.identical(ref) and (ds.status == "ok").all(), (n, r)
    assert t1 / t2 >= 1.8


def test_dask_overhead_per_point(benchmark, tmp_path):
    pytest.importorskip("distributed")
    n_workers = 2
    trivial = [(k, k) for k in range(400)]
    grid = {"phi_dc": "0:140:4", "Z": "50e-9:85e-9:8"}  # 32 of the FE points

    def timed(ex):
        list(ex.imap(operator.add, trivial[:8]))  # warm
        t0 = time.perf_counter()
        assert len(list(ex.imap(operator.add, trivial))) == len(trivial)
        tt = time.perf_counter() - t0
        _fe_sweep(ex, None, {"phi_dc": [0.0, 1.0]})  # warm: one simulate per worker
        tr, ds, _ = _fe_sweep(ex, None, grid)
        return tt, tr, ds

    def run():
        px = ProcessExecutor(n_workers).start()
        try:
            p = timed(px)
        finally:
            px.close()
        dx = DaskExecutor(n_workers=n_workers)
        try:
            d = timed(dx)
        finally:
            dx.close()
        return p, d

    (pt, pr, pds), (dt, dr, dds) = benchmark.pedantic(run, rounds=1, iterations=1)
    benchmark.extra_info.update(
        n_workers=n_workers, trivial_tasks=len(trivial), trivial_seconds_processes=pt, trivial_seconds_dask=dt,
        trivial_per_task_processes=pt / len(trivial), trivial_per_task_dask=dt / len(trivial),
        real_points=32, real_seconds_processes=pr, real_seconds_dask=dr,
        dask_overhead_per_point_trivial=(dt - pt) / len(trivial), dask_overhead_per_point_real=(dr - pr) / 32,
        load_average=os.getloadavg())
    assert pds.identical(dds)


def test_fe_step_scale(benchmark):
    script = Path(__file__).with_name("scale_timing.py")
    sizes = [1024, 8192, 65536, 100000]

    def run():
        out = {}
        for mode in ("unpinned", "fast"):
            res = subprocess.run([sys.executable, str(script), json.dumps(sizes), mode], capture_output=True,
                                 text=True, check=True)
            out[mode] = json.loads(res.stdout)
        return out

    out = benchmark.pedantic(run, rounds=1, iterations=1)
    for mode, res in out.items():
        t = [r["seconds_per_step"] for r in res["results"]]
        benchmark.extra_info[mode] = res
        benchmark.extra_info[f"{mode}_growth"] = [t[1] / t[0], t[2] / t[1], t[3] / t[2]]
    t = [r["seconds_per_step"] for r in out["fast"]["results"]]
    assert t[1] / t[0] <= 9.0 and t[2] / t[1] <= 9.0
