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
