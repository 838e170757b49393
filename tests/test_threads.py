"""deafm.threads: BLAS pools at one thread inside the block, restored after, nested blocks free."""

import numpy as np
import scipy.linalg  # noqa: F401 - loads scipy's BLAS, the one the FE kernels use

from deafm.threads import blas_threads, single_threaded, single_threaded_call


def test_single_threaded_limits_and_restores():
    before = blas_threads()
    with single_threaded():
        assert blas_threads() == 1
        with single_threaded():
            assert blas_threads() == 1
        assert blas_threads() == 1  # the inner block did not restore the outer limit
    assert blas_threads() == before


def test_decorated_function_runs_single_threaded_and_returns():
    @single_threaded_call
    def f(x):
        return blas_threads(), float(np.sum(x))

    before = blas_threads()
    assert f(np.ones(3)) == (1, 3.0)
    assert blas_threads() == before


def test_fe_step_runs_single_threaded(monkeypatch):
    # the generalized-alpha step sees one BLAS thread whatever the caller has
    from deafm import presets
    from deafm_fe import BeamFE
    from deafm_fe import alpha
    from deafm_fe.banded import BandedLU

    seen = []
    real = alpha.lapack.dgbsv

    def spy(*args, **kwargs):
        seen.append(blas_threads())
        return real(*args, **kwargs)

    monkeypatch.setattr(alpha.lapack, "dgbsv", spy)
    fe = BeamFE(presets.paper(), 4)
    s = fe.system
    u = fe.equilibrium().u
    v = np.zeros_like(u)
    a = BandedLU(s.M_band).solve(-s.internal_force(u))
    v[s.tip] = 1e-3
    alpha.GeneralizedAlpha(s).step(0.0, u, v, a, 1e-3)
    assert seen and set(seen) == {1}


def _two_threads():
    """Skip unless the BLAS can run 2 threads here (a 1-core machine cannot tell 1 from "restored")."""
    import pytest
    from threadpoolctl import threadpool_limits

    if blas_threads() < 2:
        pytest.skip("the BLAS runs one thread on this machine: nothing to restore")
    return threadpool_limits(2)


def test_dense_threads_restores_the_callers_threads_for_large_solves_only(monkeypatch):
    from deafm.threads import DENSE_THREADS_MIN, dense_threads

    monkeypatch.delenv("DEAFM_DENSE_THREADS_MIN", raising=False)
    with _two_threads():
        with dense_threads(10 * DENSE_THREADS_MIN):  # outside a single-threaded block: as the caller has it
            assert blas_threads() == 2
        with single_threaded():
            with dense_threads(DENSE_THREADS_MIN - 1):
                assert blas_threads() == 1
            with dense_threads(DENSE_THREADS_MIN):
                assert blas_threads() == 2
            assert blas_threads() == 1  # back to one thread after the large solve
            with single_threaded(strict=True):  # a sweep point: one thread even for large solves
                with dense_threads(10 * DENSE_THREADS_MIN):
                    assert blas_threads() == 1
            with dense_threads(DENSE_THREADS_MIN):  # the strict block ended: not strict any more
                assert blas_threads() == 2
        assert blas_threads() == 2
        monkeypatch.setenv("DEAFM_DENSE_THREADS_MIN", "50")
        with single_threaded():
            with dense_threads(60):
                assert blas_threads() == 2


def test_dense_threads_threshold_from_the_environment_is_checked(monkeypatch):
    import pytest

    from deafm.threads import dense_threads_min

    monkeypatch.setenv("DEAFM_DENSE_THREADS_MIN", "2000")
    assert dense_threads_min() == 2000
    for bad in ("0", "-3", "many", "1.5"):
        monkeypatch.setenv("DEAFM_DENSE_THREADS_MIN", bad)
        with pytest.raises(ValueError, match=r"DEAFM_DENSE_THREADS_MIN must be an integer >= 1.*" + repr(bad)):
            dense_threads_min()


def test_hb_newton_solve_is_threaded_from_the_threshold(monkeypatch):
    # the HB Newton solve of n (2H + 1) unknowns: one thread below the threshold, the caller's from it
    from deafm import presets
    from deafm_rom import ROM

    seen = []
    real = np.linalg.solve

    def spy(A, b):
        import sys

        if sys._getframe(1).f_code.co_name == "solve_hb":  # the Newton solve (Hill's method has its own)
            seen.append((np.shape(A)[0], blas_threads()))
        return real(A, b)

    monkeypatch.setattr(np.linalg, "solve", spy)  # hb.py calls np.linalg.solve: restored after the test
    rom = ROM(presets.paper(phi_dc=100.0, phi_ac=20.0, c=0.1, Omega=41.0), n_modes=2)
    with _two_threads():
        monkeypatch.setenv("DEAFM_DENSE_THREADS_MIN", "10000")
        rom.periodic_orbit(41.0, harmonics=5)
        monkeypatch.setenv("DEAFM_DENSE_THREADS_MIN", "20")  # 2 modes x 11 = 22 unknowns
        n_low = len(seen)
        rom.periodic_orbit(41.0, harmonics=5)
    assert n_low and {n for n, _ in seen} == {22}
    assert {t for _, t in seen[:n_low]} == {1} and {t for _, t in seen[n_low:]} == {2}
