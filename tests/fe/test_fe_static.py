"""Static analyses: Newton, the ref42 Delta-Z curve and fold, manufactured solutions, bad input."""

import math

import numpy as np
import pytest

from deafm_fe import BeamFE
from deafm_fe.convergence import loglog_slope
from deafm_fe.static import StaticSolveError, solve_static
from deafm import presets


@pytest.mark.parametrize("formulation, P", [("variational", 30.0), ("paper", 0.3)])
def test_newton_converges_quadratically(formulation, P):
    # strongly nonlinear: stretching beta1 w'^2 dominates bending at these tip loads. (The paper
    # formulation softens and has no equilibrium at large loads, see the next test.)
    p = presets.paper(Z=60e-6, phi_dc=100.0)
    fe = BeamFE(p, 16, formulation, tip_load=lambda t: P)
    u, info = solve_static(fe.system)
    r = info["residual_norms"] / info["residual_norms"][0]
    pairs = [(a, b) for a, b in zip(r[:-1], r[1:]) if a < 0.1 and b > 1e-14]  # asymptotic, above round-off
    assert pairs, r
    for a, b in pairs:
        assert b <= 10.0 * a * a, r  # quadratic: r_{k+1} <= C r_k^2 with C ~ 0.2-0.5 measured


def test_paper_formulation_has_no_equilibrium_under_a_large_tip_load():
    # "paper" = "variational" plus the tip force (beta1/3) w'(1)^3 towards +w (docs/reference.md#natural-boundary-condition): it softens
    p = presets.paper(Z=60e-6, phi_dc=100.0)
    fe = BeamFE(p, 8, "paper", tip_load=lambda t: 30.0)
    with pytest.raises(StaticSolveError):
        solve_static(fe.system, max_iter=40)
    assert BeamFE(p, 8, "variational", tip_load=lambda t: 30.0).equilibrium().stable


def test_ref42_static_curve_and_fold_match_the_closed_form():
    # linear cantilever with tip force eta3/Delta^2: Delta = Z - F/(3 eta) exactly for Hermite
    # cubics, so Z = Delta + eta3/(3 eta Delta^2); fold Delta* = (2 eta3/(3 eta))^(1/3), Z* = 1.5 Delta*
    p = presets.ref42()
    nd = p.nondim
    fe = BeamFE(p, 4)
    curve = fe.static_curve(np.array([0.5e-9, 20e-9]))
    D = curve.delta / p.L
    Z_closed = (D + nd.eta3 / (3 * nd.eta * D**2)) * p.L
    assert np.max(np.abs(curve.Z - Z_closed) / curve.Z) < 1e-10  # corrector tol 1e-12, round-off
    d_star = (2 * nd.eta3 / (3 * nd.eta)) ** (1 / 3)
    assert len(curve.folds) == 1
    Zf, Df = curve.folds[0]
    assert Zf == pytest.approx(1.5 * d_star * p.L, rel=1e-10)
    assert Df == pytest.approx(d_star * p.L, rel=1e-6)  # Delta is flat in s at the fold: sqrt(tol)
    # stable (upper) branch above the fold, unstable past it; ends at the contact distance
    upper = curve.delta > Df * (1 + 1e-6)
    lower = curve.delta < Df * (1 - 1e-6)
    assert np.all(curve.stable[upper]) and not np.any(curve.stable[lower])
    assert curve.info["reason"] == "stop" and curve.delta[-1] < 0.2e-9


def _mms_case(formulation, n):
    """w_m = a (1 - cos(pi x / 2)): clamped, w''(1) = 0. s from Eq. 19, P from the tip condition."""
    p = presets.paper(phi_dc=150.0)
    nd = p.nondim
    a, k = 2e-4, math.pi / 2
    eta, b1, P_v, eta3, Z = nd.eta, nd.beta1, nd.beta2 * nd.V, nd.eta3, nd.Z
    w = lambda x: a * (1 - np.cos(k * x))
    w1 = lambda x: a * k * np.sin(k * x)
    w2 = lambda x: a * k**2 * np.cos(k * x)
    w3 = lambda x: -a * k**3 * np.sin(k * x)
    w4 = lambda x: -a * k**4 * np.cos(k * x)
    s = lambda x, t: eta * w4(x) - b1 * w1(x) ** 2 * w2(x) + P_v * w2(x)
    tip_f = eta3 / (Z - w(1.0)) ** 2
    if formulation == "paper":
        P = -eta * w3(1.0) - tip_f
    else:
        P = (b1 / 3) * w1(1.0) ** 3 - P_v * w1(1.0) - tip_f - eta * w3(1.0)
    fe = BeamFE(p, n, formulation, load=s, tip_load=lambda t: P)
    u = fe.equilibrium().u
    ops = fe.system.ops
    errs = []
    for kk, exact in enumerate((w, w1, w2)):
        e = ops.at_points(u, kk) - exact(ops.xq)
        errs.append(math.sqrt(np.sum(ops.dx * e * e)))
    return errs


@pytest.mark.parametrize("formulation", ["paper", "variational"])
def test_manufactured_solution_converges_at_orders_4_3_2(formulation):
    ns = [4, 8, 16, 32]
    E = np.array([_mms_case(formulation, n) for n in ns])
    h = 1.0 / np.array(ns)
    for j, (lo, hi) in enumerate([(3.7, 4.3), (2.7, 3.3), (1.7, 2.3)]):  # L2, H1, H2 seminorms
        slope = loglog_slope(h, E[:, j])
        assert lo < slope < hi, (j, slope, E[:, j])
    # size too: the Hermite interpolation error bound h^4 max|w^(4)| / 384 is 1.5e-8 a at h = 1/32;
    # the FE error (measured 6.6e-9 a) must stay within a small multiple of it
    assert E[-1, 0] < 5 * (1 / 32) ** 4 * (math.pi / 2) ** 4 * 2e-4 / 384


def test_bad_input_raises_value_error():
    p = presets.paper()
    with pytest.raises(ValueError, match="formulation"):
        BeamFE(p, 8, "weak")
    with pytest.raises(ValueError, match="n_elements"):
        BeamFE(p, 0)
    with pytest.raises(ValueError, match="mesh"):
        BeamFE(p, mesh=[0.0, 0.6, 0.5, 1.0])
    with pytest.raises(ValueError, match="load"):
        BeamFE(p, 4, load=3.0)
    fe = BeamFE(p, 4)
    with pytest.raises(ValueError, match="u0"):
        solve_static(fe.system, np.zeros(3))
    with pytest.raises(ValueError, match="gap"):
        u = np.zeros(fe.system.n)
        u[fe.system.tip] = 2 * fe.system.Z
        solve_static(fe.system, u)
    with pytest.raises(ValueError, match="Z"):
        fe.static_curve([1e-9])
