"""Bad input to the periodic engine: ValueError naming the argument; results refuse NaN."""

import numpy as np
import pytest

from deafm.errors import NonFiniteResult
from deafm.periodic import Branch, PeriodicOrbit
from deafm.periodic.api import continuation, frequency_response, periodic_orbit
from deafm.periodic.examples import Oscillator
from deafm.periodic.fourier import real_basis
from deafm.periodic.gauss import tableau

S = Oscillator(c=0.1, gamma=0.1, F=0.1, Omega=1.0)


@pytest.mark.parametrize("kwargs, match", [
    (dict(harmonics=-1), "harmonics"),
    (dict(harmonics=2.5), "harmonics"),
    (dict(harmonics=3, n_samples=6), "n_samples"),
    (dict(subharmonic=0), "subharmonic"),
    (dict(method="fd"), "method"),
    (dict(stability="lyapunov"), "stability"),
    (dict(harmonics=3, guess=np.zeros(4)), "guess"),
])
def test_periodic_orbit_rejects(kwargs, match):
    with pytest.raises(ValueError, match=match):
        periodic_orbit(S, 1.0, **kwargs)


@pytest.mark.parametrize("Omega", [0.0, -1.0, float("nan"), float("inf"), True])
def test_periodic_orbit_rejects_omega(Omega):
    with pytest.raises(ValueError, match="Omega"):
        periodic_orbit(S, Omega)


def test_branch_drivers_reject():
    with pytest.raises(ValueError, match="Omega_range"):
        frequency_response(S, (2.0, 1.0))
    with pytest.raises(ValueError, match="method"):
        frequency_response(S, (1.0, 2.0), method="shooting")
    with pytest.raises(ValueError, match="parameter"):
        continuation(S, "rho", (1.0, 2.0))
    with pytest.raises(ValueError, match="stages"):
        tableau(7)
    with pytest.raises(ValueError, match="n_samples"):
        real_basis(4, 8)


def test_results_refuse_nan():
    kw = dict(Omega=1.0, period=6.28, t=np.zeros(3), tip=np.zeros(3), gap=np.ones(3), amplitude=0.0,
              harmonics=np.zeros(2, complex), multipliers=np.zeros(2, complex), stable=True, residual=0.0)
    PeriodicOrbit(**kw)
    with pytest.raises(NonFiniteResult, match="tip"):
        PeriodicOrbit(**dict(kw, tip=np.array([0.0, np.nan, 0.0])))
    with pytest.raises(NonFiniteResult, match="amplitude"):
        Branch("Omega", np.ones(2), np.ones(2), np.array([1.0, np.inf]), np.ones(2, bool), [], "range done", [])
    with pytest.raises(ValueError, match="end_reason"):
        Branch("Omega", np.ones(2), np.ones(2), np.ones(2), np.ones(2, bool), [], "done", [])
