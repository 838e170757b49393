"""Generalized-alpha step control: the dt asked for is the dt used (order 2 on a manufactured
solution), Newton in a step converges quadratically, contact inside a step is an event, and only an
unrecoverable Newton failure ends a run with status -1."""

import math

import numpy as np
import pytest

from deafm_fe import BeamFE
from deafm_fe.convergence import loglog_slope
from deafm import presets

A_M, K_M, NU = 2e-4, math.pi / 2, 30.0  # w_m = A (1 - cos(K x)) cos(NU t): w(0) = w'(0) = w''(1) = 0


def w_m(x, k=0):
    """k-th x-derivative of A (1 - cos K x)."""
    x = np.asarray(x, dtype=float)
    return A_M * (1.0 - np.cos(K_M * x)) if k == 0 else -A_M * K_M**k * np.cos(K_M * x + k * math.pi / 2)


def mms_loads(nd, formulation):
    """s(x, t) from the strong form Eq. 19 and P(t) from the formulation's natural tip condition
    (deafm_fe.system docstring), both for w = w_m(x) cos(NU t)."""
    eta, b1, b2, e3, Z, c = nd.eta, nd.beta1, nd.beta2, nd.eta3, nd.Z, nd.c

    def s(x, t):
        T, Td, Tdd = math.cos(NU * t), -NU * math.sin(NU * t), -NU**2 * math.cos(NU * t)
        w1, w2 = T * w_m(x, 1), T * w_m(x, 2)
        return eta * T * w_m(x, 4) - b1 * w1**2 * w2 + b2 * float(nd.voltage(t)) * w2 + (Tdd + c * Td) * w_m(x)

    def P(t):
        T = math.cos(NU * t)
        out = -eta * T * w_m(1.0, 3) - e3 / (Z - T * w_m(1.0)) ** 2
        if formulation == "variational":
            out += b1 / 3 * (T * w_m(1.0, 1)) ** 3 - b2 * float(nd.voltage(t)) * T * w_m(1.0, 1)
        return float(out)

    return s, P


@pytest.mark.parametrize("formulation", ["paper", "variational"])
def test_generalized_alpha_order_two_on_a_manufactured_solution(formulation):
    # stretching, DC + AC voltage, damping and the tip force all active; 16 elements keep the
    # spatial tip error (~1e-13 m) far below the temporal one (>= 1e-11 m here)
    p = presets.paper(c=0.1, phi_ac=20.0, Omega=5.0)
    s, P = mms_loads(p.nondim, formulation)
    fe = BeamFE(p, 16, formulation, load=s, tip_load=P)
    dts = [0.01, 0.005, 0.0025, 0.00125]
    errs, tips = [], []
    for dt in dts:
        tr = fe.simulate(0.5, dt=dt, w0=w_m, w0dot=lambda x: 0.0 * x, energy=False)
        assert tr.status == 0, tr.message
        # the step asked for is the step taken: no cuts, and the output grid is dt
        assert tr.info["n_step_cuts"] == 0 and tr.info["dt_min"] == dt
        assert np.allclose(np.diff(tr.t), dt, rtol=1e-9, atol=0.0)
        exact = w_m(1.0) * np.cos(NU * tr.t) * p.L
        errs.append(float(np.max(np.abs(tr.tip - exact))))
        tips.append(tr.tip[-1])
    order = loglog_slope(dts, errs)
    assert 1.8 < order < 2.2, (order, errs)  # Chung & Hulbert 1993: second order; measured 2.0
    # the two coarsest runs differ (the defect was: identical to 10 digits)
    assert abs(tips[0] - tips[1]) > 1e-3 * abs(tips[1])


@pytest.mark.parametrize("path", ["compiled", "numpy"])
def test_newton_in_a_step_converges_quadratically(path):
    p = presets.paper(c=0.1, phi_ac=20.0, Omega=5.0)
    s, P = mms_loads(p.nondim, "paper")
    fe = BeamFE(p, 16, "paper", load=s, tip_load=P)
    from deafm_fe.transient import GeneralizedAlpha, initial_state
    from deafm_fe.banded import BandedLU

    sys_ = fe.system
    u, v = initial_state(fe, w0=lambda x: 3.0 * w_m(x))  # 3x the shape, dt = 0.05: a far first iterate
    a = BandedLU(sys_.M_band).solve(sys_.external_force(0.0) - sys_.internal_force(u))
    ga = GeneralizedAlpha(sys_, newton_tol=1e-15)
    if path == "compiled" and not ga.compiled:
        pytest.skip("numba not installed: no compiled step")
    ga.compiled = path == "compiled"
    ga.step(0.0, u, v, a, 0.05)
    r = np.array(ga.last_residuals)
    r = r / r[0]
    assert len(r) >= 4, r  # measured 1, 2.7e-3, 1.3e-7, 3.2e-12
    # quadratic: r_{k+1} <= C r_k^2 (C = 0.018 measured) while above the round-off floor of the
    # cancelling inertia and bending sums (measured ~3e-12 relative; 1e-9 keeps clear of it)
    pairs = [(x, y) for x, y in zip(r[:-1], r[1:]) if y > 1e-9]
    assert len(pairs) >= 2 and all(y <= 0.2 * x * x for x, y in pairs), r
    assert r[-1] < 1e-10  # and it reaches round-off


FIG11 = dict(phi_dc=100.0, phi_ac=20.0, Omega=5.0, c=0.0)


@pytest.mark.parametrize("W0", [0.0004980, 0.0004982])
def test_fig11_contact_at_the_default_dt(W0):
    # the defect: the default dt ended with status -1 ("Newton iterate reaches the sample")
    fe = BeamFE(presets.paper(**FIG11), 8)
    tr = fe.simulate(0.2, W0=W0, energy=False)
    assert tr.status == 1 and tr.event is not None and tr.event.kind == "contact", tr.message
    assert tr.gap[-1] == pytest.approx(0.165e-9, rel=1e-9) and tr.event.gap == pytest.approx(0.165e-9)
    assert tr.info["n_step_cuts"] > 0  # the crossing step was cut
    fine = fe.simulate(0.2, W0=W0, dt=1e-4, energy=False)
    half = fe.simulate(0.2, W0=W0, dt=tr.info["dt"] / 4, energy=False)
    e_def, e_quarter = abs(tr.event.t - fine.event.t), abs(half.event.t - fine.event.t)
    # measured: default dt (1.52e-3) 1.4e-3 relative, dt/4 1.1e-4 (dt = 1e-4 agrees with
    # dt = 5e-6 to 6e-6 relative, so it is a reference for both)
    assert e_def < 3e-3 * fine.event.t
    assert e_quarter < e_def / 4


def test_unrecoverable_newton_failure_is_status_minus_one():
    # a load hook that breaks down (NaN from t = 0.005 on): no step size can help, so after the
    # cuts the run ends with status -1 and says why -- never a NaN state returned as a result
    fe = BeamFE(presets.paper(), 4, tip_load=lambda t: 0.0 if t < 0.005 else float("nan"))
    tr = fe.simulate(0.01, W0=1e-4, dt=1e-3, energy=False)
    assert tr.status == -1 and tr.event is None
    assert "non-finite" in tr.message and "t = 0.005" in tr.message, tr.message
    assert np.all(np.isfinite(tr.tip)) and tr.t[-1] == pytest.approx(0.005)


def test_newton_that_cannot_converge_at_any_step_is_status_minus_one():
    # the stretching term makes the step nonlinear: with no Newton iteration allowed the step is
    # cut until the predictor u + h v is exact to round-off (h ~ 1e-9 here), which would creep;
    # the run must end with status -1 and a message instead
    # (simulate refuses max_newton=0 as a user argument; the integrator underneath still allows it)
    from deafm_fe.transient import _Recorder, _run_alpha, initial_state

    fe = BeamFE(presets.paper(), 4)
    u0, v0 = initial_state(fe, W0=1e-4)
    tr = _run_alpha(fe, _Recorder(fe, False, None, False), u0, v0, 0.01, 1e-3, 1.0,
                    1.65e-10 / fe.params.L, 1e-10, 0)
    assert tr.status == -1 and tr.event is None and len(tr.t) == 1
    assert "cut sub-steps did not cover" in tr.message or "halvings" in tr.message, tr.message
