"""Cost of the periodic engine (run with ``pytest tests/benchmarks/test_bench_periodic.py --benchmark-only``).

* ``test_rom_curve_hb``: a 200-point ROM frequency-response curve (one mode, full model, HB with
  H = 7, Hill stability at every point) around the primary resonance -- bar: under 1 s.
* ``test_fe_curve_hb``: a 200-point FE curve (16 elements, paper formulation, H = 5, variational
  monodromy stability at every point) -- bar: under 20 s.
* ``test_fe_brute_force_point``: one point of the same curve by time integration to steady state
  (generalized-alpha, the FE's own integrator, from the static state until the transient has
  decayed to 1e-3: t = ln(1e3) / (c/2), 200 steps per period so that the period error of the
  trapezoidal-like scheme, (omega h)^2 / 12, does not move the resonance by a sizeable fraction of
  its width c); its amplitude is checked against the HB orbit, and the
  cost of 200 such points is extrapolated in the report: the curve must be >= 50x faster.
* ``test_fe_chart``: a 40 x 40 stability chart of the FE static equilibrium at 16 elements --
  bar: under 60 s.

The machine's BLAS threads matter for these small dense problems: on a loaded 2-core machine
OPENBLAS_NUM_THREADS=1 is several times faster than the default.
"""

import math
import time

import numpy as np
import pytest

from deafm import presets
from deafm_fe import BeamFE
from deafm_rom import ROM

P = presets.paper().replace(c=0.1, phi_ac=20.0)
_TIMES = {}


def test_rom_curve_hb(benchmark):
    rom = ROM(P, n_modes=1)

    def run():
        return rom.frequency_response((40.0, 42.5), harmonics=7, max_points=200, ds=0.005,
                                      ds_max=0.005, switch=False)

    br = benchmark.pedantic(run, rounds=3, iterations=1)
    assert len(br) == 200
    assert benchmark.stats.stats.mean < 1.0


def test_fe_curve_hb(benchmark):
    fe = BeamFE(P, n_elements=16)

    def run():
        return fe.frequency_response((40.5, 42.0), harmonics=5, max_points=200, ds=0.005, ds_max=0.005,
                                     switch=False)

    br = benchmark.pedantic(run, rounds=1, iterations=1)
    _TIMES["fe_curve"] = benchmark.stats.stats.mean
    _TIMES["fe_branch"] = br
    assert len(br) == 200
    assert benchmark.stats.stats.mean < 20.0


def test_fe_brute_force_point(benchmark):
    fe = BeamFE(P, n_elements=16)
    Om = 40.6
    fe_O = BeamFE(P.replace(Omega=Om), n_elements=16)
    T = 2 * math.pi / Om
    t_end = math.log(1e3) / (P.c / 2)
    n_per = int(math.ceil(t_end / T))

    def run():
        return fe_O.simulate(n_per * T, dt=T / 200, energy=False)

    # warm: the compiled step (deafm_fe.compiled) is loaded on its first call (~0.5 s here), once
    # per process, not once per point of a 200-point brute-force curve
    fe_O.simulate(T, dt=T / 200, energy=False)
    traj = benchmark.pedantic(run, rounds=1, iterations=1)
    last = traj.t >= traj.t[-1] - 2 * T
    amp_bf = 0.5 * (traj.tip[last].max() - traj.tip[last].min())
    orb = fe.periodic_orbit(Om, harmonics=5)
    assert abs(amp_bf / orb.amplitude - 1) < 1e-2  # steady state reached, step error small
    per_point = benchmark.stats.stats.mean
    if "fe_curve" in _TIMES:
        ratio = 200 * per_point / _TIMES["fe_curve"]
        print(f"\nbrute force: {per_point:.3g} s per point, 200 points {200 * per_point:.4g} s; "
              f"HB curve {_TIMES['fe_curve']:.4g} s; ratio {ratio:.1f}")
        assert ratio >= 50


def test_fe_chart(benchmark):
    fe = BeamFE(P, n_elements=16)
    w1 = float(BeamFE(P.replace(phi_ac=0.0), n_elements=16).frequencies(1)[0].real)

    def run():
        return fe.stability_chart(Omega=np.linspace(0.9 * w1, 2.1 * w1, 40), phi_ac=np.linspace(0.0, 40.0, 40))

    ch = benchmark.pedantic(run, rounds=1, iterations=1)
    assert ch.max_multiplier.shape == (40, 40) and len(ch.boundaries) >= 2
    assert benchmark.stats.stats.mean < 60.0
