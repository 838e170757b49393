"""Timing script for the FE scale benchmark (run as a child process, default environment).

``python scale_timing.py '[1024, 8192]' fast|numpy|unpinned`` (``fast``: ``GeneralizedAlpha.step``,
compiled where numba is; ``numpy``: the numpy fast path; ``unpinned``: that path without the
one-thread BLAS limit) prints JSON: for each size the best mean
seconds per generalized-alpha step (paper problem, rounds of 10 steps from the same start, the
sizes interleaved, at least 15 rounds and 1 s per size: the best round, as timeit takes it; on a
shared 2-CPU machine 5 rounds of one size after the other left 30-40 % spread between runs), the BLAS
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

ROUNDS = 15
MIN_SECONDS = 1.0  # and at least this long per size (measure_all)


def prepare(n, mode):
    """The model at n elements and a function timing one round of steps from the same start:
    returns (info, round) with round() -> seconds per step of that round (inf if fewer than 3
    steps succeeded)."""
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
    dt = 1.6e-3
    try:
        step(0.0, u, v, a, dt)
    except RuntimeError as exc:
        # Newton does not converge here (round-off: see the closing note of issue 10); time the
        # work of a one-iteration step (predictor residual, tangent, banded LU, residual), which is
        # what a converging step costs at this size
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        ga1 = GeneralizedAlpha(s, max_newton=1)
        ga1.compiled = ga1.compiled and mode != "numpy"
        f = ga1.step if mode in ("fast", "numpy") else GeneralizedAlpha._step_numpy.__wrapped__.__get__(ga1)

        def one_iteration_round():
            try:
                f(0.0, *start, dt)  # untimed: back in cache
            except RuntimeError:
                pass
            t0 = time.perf_counter()
            for _ in range(10):
                try:
                    f(0.0, *start, dt)
                except RuntimeError:
                    pass
            return (time.perf_counter() - t0) / 10

        info = {"n_elements": n, "bytes_per_element": peak / n, "converged": False, "error": str(exc)}
        return info, one_iteration_round
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    info = {"n_elements": n, "bytes_per_element": peak / n, "compiled": bool(ga.compiled), "failed_rounds": 0,
            "converged": True, "ga": ga}

    def timed_round():
        u, v, a = start
        t, done, spent = 0.0, 0, 0.0
        try:
            step(t, u, v, a, dt)  # untimed: this size's data back in cache after the other sizes' rounds
            for _ in range(10):
                t0 = time.perf_counter()
                u, v, a, _ = step(t, u, v, a, dt)
                spent += time.perf_counter() - t0
                t += dt
                done += 1
        except RuntimeError:
            # at 65536 elements and more the fp64 solve is round-off (cond(J) ~ n^4): the state
            # drifts and a later step may fail; the steps that succeeded until then are timed
            info["failed_rounds"] += 1
        return spent / done if done >= 3 else np.inf

    return info, timed_round


def measure_all(sizes, mode):
    """Every size prepared first, then timed in interleaved rounds (one round of each size in
    turn), at least ROUNDS rounds and MIN_SECONDS per size: a burst of other work on a shared
    machine then slows a round of every size alike instead of the whole run of one size."""
    prepared = [prepare(n, mode) for n in sizes]
    best = [np.inf] * len(sizes)
    rounds, wall0 = 0, time.perf_counter()
    while rounds < ROUNDS or time.perf_counter() - wall0 < MIN_SECONDS * len(sizes):
        rounds += 1
        for k, (_, fun) in enumerate(prepared):
            best[k] = min(best[k], fun())
    out = []
    for (info, _), b in zip(prepared, best):
        ga = info.pop("ga", None)
        if ga is not None:
            info["newton_mean"] = float(np.mean(ga.newton_history))
        out.append(dict(info, seconds_per_step=b, rounds=rounds))
    return out


if __name__ == "__main__":
    sizes = json.loads(sys.argv[1])
    mode = sys.argv[2] if len(sys.argv) > 2 else "fast"
    out = measure_all(sizes, mode)
    print(json.dumps({"mode": mode, "blas_threads_outside": blas_threads(), "results": out}))
