"""Where BLAS threads pay (issue 10; ``pytest tests/benchmarks --benchmark-only``): an FE periodic
orbit whose HB Newton solves are dense LUs of n (2H + 1) = 1920 unknowns (64 elements, H = 7,
stability off), with those solves on the caller's threads (the default, ``deafm.threads.dense_threads``
from 1024 unknowns) against one thread for everything (``DEAFM_DENSE_THREADS_MIN`` set past the
size). Best of 3 each, alternating, in one process."""

import time

import pytest

from deafm import presets
from deafm.threads import blas_threads
from deafm_fe import BeamFE

P = presets.paper().replace(c=0.1, phi_ac=20.0, phi_dc=100.0, Omega=41.0)


def test_hb_dense_solves_on_threads(benchmark, monkeypatch):
    if blas_threads() < 2:
        pytest.skip("one BLAS thread on this machine: nothing to compare")
    fe = BeamFE(P, 64)
    fe.periodic_orbit(41.0, harmonics=3, stability="none")  # warm
    times = {"threads": [], "one": []}

    def run():
        for _ in range(3):
            for mode, env in (("threads", None), ("one", str(10**9))):
                if env is None:
                    monkeypatch.delenv("DEAFM_DENSE_THREADS_MIN", raising=False)
                else:
                    monkeypatch.setenv("DEAFM_DENSE_THREADS_MIN", env)
                t0 = time.perf_counter()
                fe.periodic_orbit(41.0, harmonics=7, stability="none")
                times[mode].append(time.perf_counter() - t0)

    benchmark.pedantic(run, rounds=1, iterations=1)
    t_thr, t_one = min(times["threads"]), min(times["one"])
    benchmark.extra_info.update(unknowns=128 * 15, blas_threads=blas_threads(), seconds_threads=t_thr,
                                seconds_one_thread=t_one, speedup=t_one / t_thr, rounds=times)
    # on 2 idle cores the dense LU alone gains 1.47x at 2048 unknowns (deafm.threads); the orbit
    # measured 1.54x (0.52 against 0.81 s): threads must at least not lose here
    assert t_one / t_thr >= 1.1
