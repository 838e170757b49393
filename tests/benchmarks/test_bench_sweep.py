"""Sweep engine and FE scale benchmarks of issue 10 (``pytest tests/benchmarks --benchmark-only``).

* ``test_fe_sweep_two_workers``: a 64-point FE simulate sweep (16 elements) on 1 and 2 local
  worker processes; the speed-up (bar: >= 1.8 on a 2-core machine) in extra_info.
* ``test_dask_overhead_per_point``: 64 cheap points (ROM equilibrium) on a 1-worker Dask
  LocalCluster against the same points in this process: the per-point overhead.
* ``test_fe_step_scale``: the generalized-alpha step at 1024, 8192, 65536 and 10^5 elements in the
  default environment (BLAS threads as the user has them), with the single-threaded kernels of
  :mod:`deafm.threads` and without them (the "before"); growth factors and bytes per element.
"""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from deafm.sweeps import DaskExecutor, ProcessExecutor, SerialExecutor, sweep

FE_GRID = {"phi_dc": "0:140:8", "Z": "50e-9:85e-9:8"}
FE_OPTS = {"t_end": 1.0}


def _timed_fe_sweep(jobs):
    ex = ProcessExecutor(jobs)
    try:
        sweep("equilibrium", {"phi_dc": [0.0, 1.0]}, model="fe", executor=ex, progress=None)  # start the workers
        t0 = time.perf_counter()
        ds = sweep("simulate", FE_GRID, model="fe", model_options={"n_elements": 16}, options=FE_OPTS,
                   executor=ex, progress=None)
        return time.perf_counter() - t0, ds
    finally:
        ex.close()


_SOLO = """
import time
from deafm import presets
from deafm_fe import BeamFE
from deafm.threads import pin_threads
pin_threads()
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

    alone = solo()
    procs = [subprocess.Popen([sys.executable, "-c", _SOLO], stdout=subprocess.PIPE, text=True) for _ in range(2)]
    pair = max(float(p.communicate()[0]) for p in procs)
    return 2.0 * alone / pair


def test_fe_sweep_two_workers(benchmark):
    def run():
        t1, d1 = _timed_fe_sweep(1)
        t2, d2 = _timed_fe_sweep(2)
        return t1, t2, d1, d2

    t1, t2, d1, d2 = benchmark.pedantic(run, rounds=1, iterations=1)
    ceiling = _machine_ceiling()
    benchmark.extra_info.update(seconds_1_worker=t1, seconds_2_workers=t2, speedup=t1 / t2, n_points=64,
                                machine_ceiling=ceiling, load_average=os.getloadavg())
    assert d1.identical(d2) and (d1.status == "ok").all()
    assert t1 / t2 >= 1.8


def test_dask_overhead_per_point(benchmark):
    pytest.importorskip("distributed")
    grid = {"phi_dc": "0:63:64"}

    def run():
        t0 = time.perf_counter()
        sweep("equilibrium", grid, model="rom", executor=SerialExecutor(), progress=None)
        ts = time.perf_counter() - t0
        dx = DaskExecutor(n_workers=1)
        try:
            sweep("equilibrium", {"phi_dc": [0.5]}, model="rom", executor=dx, progress=None)  # warm the worker
            t0 = time.perf_counter()
            sweep("equilibrium", grid, model="rom", executor=dx, progress=None)
            td = time.perf_counter() - t0
        finally:
            dx.close()
        return ts, td

    ts, td = benchmark.pedantic(run, rounds=1, iterations=1)
    benchmark.extra_info.update(serial_seconds=ts, dask_seconds=td, overhead_per_point=(td - ts) / 64)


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
