"""Timing script for the FE scale benchmark (run as a child process, default environment).

``python scale_timing.py '[1024, 8192]' fast|numpy|unpinned`` (``fast``: ``GeneralizedAlpha.step``,
compiled where numba is; ``numpy``: the numpy fast path; ``unpinned``: that path without the
one-thread BLAS limit) prints JSON: for each size the best mean
seconds per generalized-alpha step (paper problem, 10 steps x 5 rounds), the BLAS
thread count seen inside the step, and the bytes per element held by the model and the stepper
(tracemalloc, the traced peak of building them divided by n_elements).
"""

import json
import sys
import time
import tracemalloc

import numpy as np

from deafm import presets
from deafm.shapes import Modes
from deafm.threads import blas_threads
from deafm_fe import BeamFE
from deafm_fe.banded import BandedLU
from deafm_fe.transient import GeneralizedAlpha


def measure(n, mode):
    tracemalloc.start()
    fe = BeamFE(presets.paper(), n, "paper", force=True)  # beyond MAX_ELEMENTS on purpose: cost, not accuracy
    s = fe.system
    # the start of tests/benchmarks/test_bench_fe.py (the equilibrium, a first-mode velocity) with a
    # small amplitude: at 65536 elements and more, larger motions and (at 10^5) the static solve
    # lose Newton convergence to round-off (issue 10 closing note); then the undeflected beam
    m = Modes(1)
    try:
        u = fe.equilibrium().u
    except RuntimeError:
        u = np.zeros(s.n)
    v = s.ops.interpolate(lambda x: 1e-6 * m(x, 0)[0], lambda x: 1e-6 * m(x, 1)[0])
    a = BandedLU(s.M_band).solve(-s.internal_force(u))
    start = (u, v, a)
    ga = GeneralizedAlpha(s)
    ga.compiled = ga.compiled and mode != "numpy"  # "numpy": the numpy fast path, for before/after
    step = ga.step if mode in ("fast", "numpy") else GeneralizedAlpha._step_numpy.__wrapped__.__get__(ga)
    t, dt = 0.0, 1.6e-3
    try:
        u, v, a, _ = step(t, u, v, a, dt)
    except RuntimeError as exc:
        # Newton does not converge here (round-off: see the closing note of issue 10); time the
        # work of a one-iteration step (predictor residual, tangent, banded LU, residual), which is
        # what a converging step costs at this size
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        ga1 = GeneralizedAlpha(s, max_newton=1)
        ga1.compiled = ga1.compiled and mode != "numpy"
        f = ga1.step if mode in ("fast", "numpy") else GeneralizedAlpha._step_numpy.__wrapped__.__get__(ga1)
        best = np.inf
        for _ in range(5):
            t0 = time.perf_counter()
            for _ in range(10):
                try:
                    f(0.0, *start, dt)
                except RuntimeError:
                    pass
            best = min(best, (time.perf_counter() - t0) / 10)
        return {"n_elements": n, "seconds_per_step": best, "bytes_per_element": peak / n, "converged": False,
                "error": str(exc)}
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    best, failures = np.inf, 0
    for _ in range(5):
        u, v, a = start
        t = 0.0
        done, spent = 0, 0.0
        try:
            for _ in range(10):
                t0 = time.perf_counter()
                u, v, a, _ = step(t, u, v, a, dt)
                spent += time.perf_counter() - t0
                t += dt
                done += 1
        except RuntimeError:
            # at 65536 elements and more the fp64 solve is round-off (cond(J) ~ n^4): the state
            # drifts and a later step may fail; the steps that succeeded until then are timed
            failures += 1
        if done >= 3:
            best = min(best, spent / done)
    return {"n_elements": n, "seconds_per_step": best, "bytes_per_element": peak / n,
            "compiled": bool(ga.compiled), "newton_mean": float(np.mean(ga.newton_history)),
            "failed_rounds": failures, "converged": True}


if __name__ == "__main__":
    sizes = json.loads(sys.argv[1])
    mode = sys.argv[2] if len(sys.argv) > 2 else "fast"
    out = [measure(n, mode) for n in sizes]
    print(json.dumps({"mode": mode, "blas_threads_outside": blas_threads(), "results": out}))
