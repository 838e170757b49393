"""ROM benchmarks (skipped by default; run with ``pytest tests/benchmarks --benchmark-only``)."""

import numpy as np
import pytest

from deafm import presets

from deafm_rom import ROM
from deafm_rom.coefficients import _rule, build_coefficients, cached_modes


@pytest.mark.parametrize("n_modes", [1, 4])
def test_bench_coefficients(benchmark, n_modes):
    p = presets.paper()
    build_coefficients(p, n_modes)  # warm caches (mode roots, Gauss rule)
    c = benchmark(build_coefficients, p, n_modes)
    assert c.n_modes == n_modes


def test_bench_coefficients_cold(benchmark):
    """One mode including the Gauss-Legendre rule and the Modes set-up (caches cleared)."""
    p = presets.paper()

    def cold():
        _rule.cache_clear()
        cached_modes.cache_clear()
        return build_coefficients(p, 1)

    benchmark(cold)


def test_bench_simulate_fig2(benchmark):
    """10 time units, full model, BDF at the default tolerances (Fig. 2 / Fig. 3 run)."""
    rom = ROM(presets.paper())
    tr = benchmark.pedantic(rom.simulate, args=(10.0,), kwargs=dict(W0=1e-4, t_eval=2001), rounds=3,
                            iterations=1)
    assert tr.status == 0


def test_bench_simulate_fig2_lsoda(benchmark):
    rom = ROM(presets.paper())
    tr = benchmark.pedantic(rom.simulate, args=(10.0,), kwargs=dict(W0=1e-4, t_eval=2001, method="LSODA"),
                            rounds=3, iterations=1)
    assert tr.status == 0


def test_bench_frequency_response(benchmark):
    rom = ROM(presets.paper(phi_ac=20.0, c=0.1))
    fr = benchmark(rom.multiple_scales_response, n=1000)
    assert np.all(np.isfinite(fr.sigma))


def test_bench_simulate_fig10_cubic(benchmark):
    """10 time units of the forced cubic model Eq. 45 (Fig. 10 parameters), LSODA."""
    rom = ROM(presets.paper(phi_ac=20.0, Omega=5.0))
    tr = benchmark.pedantic(rom.simulate, args=(10.0,),
                            kwargs=dict(W0=1e-4, t_eval=2001, model="cubic", method="LSODA"), rounds=3, iterations=1)
    assert tr.status == 0


def test_bench_static_curve_ref42(benchmark):
    """Section 7 Delta(Z) curve through the fold, one mode (Fig. 12)."""
    rom = ROM(presets.ref42())
    curve = benchmark(rom.static_curve, np.linspace(0.3e-9, 20e-9, 40))
    assert len(curve.folds) == 1
