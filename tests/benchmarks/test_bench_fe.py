"""Cost of one FE time step (run with ``pytest tests/benchmarks --benchmark-only``).

* ``test_nonlinear_step``: one generalized-alpha step of the full nonlinear problem (paper()
  parameters, "paper" formulation, stretching, van der Waals tip force, DC voltage), Newton with the
  exact tangent and a banded LU per iteration -- the quantity of the issue's performance bar
  (anchor: a compiled structural code, ~190 us per *linear* Newmark step at 32 elements,
  ~1.5 ms at 256).
* ``test_nonlinear_step_reference``: the same step through the readable reference implementation
  (``GeneralizedAlpha.step_reference``), the "before" of the fast path.
* ``test_linear_newmark_baseline``: in-run baseline, one linear Newmark (average acceleration)
  step with a prefactored banded LU (dgbtrs only) on the same mesh: the cheapest step this
  machine can do in numpy for the same matrices.
* ``test_opensees_linear_newmark``: the anchor itself, measured in the same run, if ``openseespy``
  is importable (optional; not a project dependency).
* ``test_step_cost_grows_linearly``: log-log slope of the nonlinear step cost over 1024..10^4.
"""

import numpy as np
import pytest

from deafm_fe import BeamFE
from deafm_fe.banded import BandedLU
from deafm_fe.transient import GeneralizedAlpha
from deafm_fe.convergence import loglog_slope
from deafm import presets
from deafm.shapes import Modes

SIZES = [32, 256, 1024, 4096, 10000]


def _start(n):
    fe = BeamFE(presets.paper(), n, "paper", force=True)  # 4096, 10^4: past MAX_ELEMENTS, timing only
    s = fe.system
    m = Modes(1)
    u = fe.equilibrium().u
    v = s.ops.interpolate(lambda x: 1e-3 * m(x, 0)[0], lambda x: 1e-3 * m(x, 1)[0])
    a = BandedLU(s.M_band).solve(-s.internal_force(u))
    return fe, s, [0.0, u, v, a]


def _stepper(n, dt=1.6e-3, reference=False, path="compiled"):
    fe, s, state = _start(n)
    ga = GeneralizedAlpha(s)
    if path == "compiled" and not ga.compiled:
        pytest.skip("numba not installed: no compiled step")
    ga.compiled = path == "compiled"
    fun = ga.step_reference if reference else ga.step

    def step():
        t, u, v, a = state
        state[1], state[2], state[3], _ = fun(t, u, v, a, dt)
        state[0] = t + dt

    return step, ga


@pytest.mark.parametrize("path", ["compiled", "numpy"])
@pytest.mark.parametrize("n", SIZES)
def test_nonlinear_step(benchmark, n, path):
    # "compiled": GeneralizedAlpha.step as one numba call (deafm_fe.compiled); "numpy": the numpy
    # fast path it replaces (the "before", measured in the same run)
    step, ga = _stepper(n, path=path)
    step()
    benchmark.extra_info["n_elements"] = n
    benchmark(step)
    benchmark.extra_info["mean_newton_iterations"] = float(np.mean(ga.newton_history))
    assert np.mean(ga.newton_history) <= 2.0


@pytest.mark.parametrize("n", [32, 256, 1024])
def test_nonlinear_step_reference(benchmark, n):
    # the readable reference step (element routines, the first implementation's algorithm): the
    # "before" of the fast step, measured in the same run
    step, ga = _stepper(n, reference=True)
    step()
    benchmark.extra_info["n_elements"] = n
    benchmark(step)
    assert np.mean(ga.newton_history) <= 2.0


def _linear_newmark(n, dt=1.6e-3):
    fe, s, state = _start(n)
    K = s.layout.to_sparse(s.linear_band(s.voltage(0.0))).tocsr()
    M = s.M
    c0 = 4.0 / dt**2
    lu = BandedLU(c0 * s.M_band + s.linear_band(s.voltage(0.0)))

    def step():
        _, u, v, a = state
        rhs = M @ (c0 * u + (4.0 / dt) * v + a)
        u1 = lu.solve(rhs)
        a1 = c0 * (u1 - u) - (4.0 / dt) * v - a
        state[1], state[2], state[3] = u1, v + 0.5 * dt * (a + a1), a1

    del K
    return step


@pytest.mark.parametrize("n", SIZES)
def test_linear_newmark_baseline(benchmark, n):
    step = _linear_newmark(n)
    benchmark.extra_info["n_elements"] = n
    benchmark(step)


@pytest.mark.parametrize("n", [32, 256])
def test_opensees_linear_newmark(benchmark, n):
    ops = pytest.importorskip("openseespy.opensees")
    p = presets.paper()
    E, A, Iz, L = 52 * p.mu, p.A, p.I, p.L
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 3)
    for i in range(n + 1):
        ops.node(i + 1, L * i / n, 0.0, "-mass", p.rho * A * L / n, p.rho * A * L / n, 0.0)
    ops.fix(1, 1, 1, 1)
    ops.geomTransf("Linear", 1)
    for i in range(n):
        ops.element("elasticBeamColumn", i + 1, i + 1, i + 2, A, E, Iz, 1)
    ops.timeSeries("Constant", 1)
    ops.pattern("Plain", 1, 1)
    ops.load(n + 1, 0.0, 1e-9, 0.0)
    ops.constraints("Plain")
    ops.numberer("Plain")
    ops.system("BandGeneral")
    ops.test("NormDispIncr", 1e-12, 10)
    ops.algorithm("Linear")
    ops.integrator("Newmark", 0.5, 0.25)
    ops.analysis("Transient")
    dt = 1e-8
    ops.analyze(1, dt)
    benchmark.extra_info["n_elements"] = n
    benchmark(lambda: ops.analyze(1, dt))


def test_opensees_linear_newmark_200_steps(benchmark):
    # the anchor as a user runs it: 200 steps inside one analyze() call (per step = benchmark / 200)
    ops = pytest.importorskip("openseespy.opensees")
    p = presets.paper()
    n = 32
    E, A, Iz, L = 52 * p.mu, p.A, p.I, p.L
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 3)
    for i in range(n + 1):
        ops.node(i + 1, L * i / n, 0.0, "-mass", p.rho * A * L / n, p.rho * A * L / n, 0.0)
    ops.fix(1, 1, 1, 1)
    ops.geomTransf("Linear", 1)
    for i in range(n):
        ops.element("elasticBeamColumn", i + 1, i + 1, i + 2, A, E, Iz, 1)
    ops.timeSeries("Constant", 1)
    ops.pattern("Plain", 1, 1)
    ops.load(n + 1, 0.0, 1e-9, 0.0)
    ops.constraints("Plain")
    ops.numberer("Plain")
    ops.system("BandGeneral")
    ops.test("NormDispIncr", 1e-12, 10)
    ops.algorithm("Linear")
    ops.integrator("Newmark", 0.5, 0.25)
    ops.analysis("Transient")
    ops.analyze(1, 1e-8)
    benchmark.extra_info.update(n_elements=n, steps=200)
    benchmark(lambda: ops.analyze(200, 1e-8))


@pytest.mark.parametrize("path", ["compiled", "numpy"])
def test_simulate_step_32(benchmark, path):
    # the step as a user runs it: simulate() over 200 steps (recorder, sub-step logic, checks),
    # energy recording off (OpenSees records nothing either); time per step = benchmark / 200
    from deafm_fe import transient

    fe = BeamFE(presets.paper(), 32, "paper")
    if path == "numpy":
        orig = transient.GeneralizedAlpha

        class NumpyStep(orig):
            def __init__(self, *args, **kwargs):
                super().__init__(*args, **kwargs)
                self.compiled = False

        transient.GeneralizedAlpha = NumpyStep
    try:
        run = lambda: transient.simulate(fe, 200 * 1.6e-3, W0=1e-4, dt=1.6e-3, energy=False)  # noqa: E731
        tr = run()
        assert tr.status == 0 and tr.info["n_steps"] == 200
        benchmark.extra_info.update(n_elements=32, steps=200)
        benchmark(run)
    finally:
        if path == "numpy":
            transient.GeneralizedAlpha = orig


_TIMING_SCRIPT = """
import json, sys, time
import numpy as np
from deafm_fe import BeamFE
from deafm_fe.banded import BandedLU
from deafm_fe.transient import GeneralizedAlpha
from deafm import presets
from deafm.shapes import Modes
out = []
for n in json.loads(sys.argv[1]):
    fe = BeamFE(presets.paper(), n, "paper", force=True)  # 4096, 10^4: past MAX_ELEMENTS, timing only
    s = fe.system
    m = Modes(1)
    u = fe.equilibrium().u
    v = s.ops.interpolate(lambda x: 1e-3 * m(x, 0)[0], lambda x: 1e-3 * m(x, 1)[0])
    a = BandedLU(s.M_band).solve(-s.internal_force(u))
    ga = GeneralizedAlpha(s)
    t, dt, best = 0.0, 1.6e-3, np.inf
    for _ in range(7):
        t0 = time.perf_counter()
        for _ in range(10):
            u, v, a, _ = ga.step(t, u, v, a, dt)
            t += dt
        best = min(best, (time.perf_counter() - t0) / 10)
    out.append(best)
print(json.dumps(out))
"""


def test_step_cost_grows_linearly(benchmark):
    # timed in a child process with single-threaded BLAS: the kernels' matrix products are
    # (n_el x 5) @ (5 x 16), too thin to gain from threads, and on a loaded machine a threaded
    # BLAS makes the large sizes look superlinear (measured here: slope 0.9-1.4 with threads)
    import json
    import os
    import subprocess
    import sys

    ns = [1024, 2048, 4096, 10000]
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")

    def run():
        res = subprocess.run([sys.executable, "-c", _TIMING_SCRIPT, json.dumps(ns)], env=env,
                             capture_output=True, text=True, check=True)
        return json.loads(res.stdout)

    times = benchmark.pedantic(run, rounds=1, iterations=1)
    slope = loglog_slope(ns, times)
    benchmark.extra_info.update(n_elements=ns, seconds_per_step=times, loglog_slope=slope)
    assert slope < 1.2  # linear growth: O(n) kernels and banded LU (slope 1, allowing cache effects)
