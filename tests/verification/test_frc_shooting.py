"""The reference shooter of the frequency-response cases (verification.cases._frc): its Newton uses
the exact monodromy from the variational equations."""

import math
from types import SimpleNamespace

import numpy as np
from scipy.integrate import solve_ivp

from deafm_verify.cases._frc import cubic_rhs, shoot


def _co(**kw):
    base = dict(omega0=30.0, alpha_q=0.0, alpha_c=0.0, C_bar=0.1, F1=1e-9, F2=0.0, F3=0.0)
    base.update(kw)
    return SimpleNamespace(**base)


def test_linear_oscillator_closed_form_in_one_newton_step():
    """W'' + C W' + w0^2 W = F1 cos(Omega t): a = F1 / sqrt((w0^2 - Omega^2)^2 + (C Omega)^2). The
    map is affine, so Newton with the exact Jacobian lands on the orbit in one step."""
    co = _co()
    for Om in (29.5, 30.0, 30.7):
        a, res, it = shoot(cubic_rhs(co, Om), Om, [0.0, 0.0], 1e-9 / 3.0)
        exact = co.F1 / math.hypot(co.omega0**2 - Om**2, co.C_bar * Om)
        assert abs(a / exact - 1) < 1e-9  # DOP853 at rtol 1e-12; 64 samples of a pure sinusoid are exact
        assert it == 1 and res < 1e-10


def test_variational_block_is_the_flow_derivative():
    """The last four state entries are d(W, V)/d(W0, V0): against central differences of the flow
    of the nonlinear, parametrically forced Eq. 45 (with the V_AC^2 terms)."""
    co = _co(alpha_q=2e10, alpha_c=3e18, F2=40.0, F3=-5.0)
    Om = 60.0
    f = cubic_rhs(co, Om, vac2=(7.0, 1e-10))
    y0 = np.array([2e-9, 1e-8])
    T = 2 * math.pi / Om

    def flow(y):
        # from T to 2 T, as the shooter (the forcing is T-periodic; t = 0 trips scipy's first step
        # into denormals under the suite's floating-point discipline)
        s = solve_ivp(f, (T, 2 * T), [y[0], y[1], 1.0, 0.0, 0.0, 1.0], method="DOP853", rtol=1e-12,
                      atol=1e-24)
        return s.y[:, -1]

    end = flow(y0)
    Phi = end[2:].reshape(2, 2)
    fd = np.empty((2, 2))
    for j, h in enumerate((1e-12, 1e-11)):
        d = np.zeros(2)
        d[j] = h
        fd[:, j] = (flow(y0 + d)[:2] - flow(y0 - d)[:2]) / (2 * h)
    # central differences: truncation O(h^2 |W'''|) and round-off 1e-12 |W| / h, ~1e-6 relative here
    assert np.max(np.abs(Phi - fd) / np.max(np.abs(Phi), axis=0)) < 1e-5
