"""Linear beam problems with exact solutions: tip point load, frequencies, formulations."""

import math

import numpy as np
import pytest
from fe_exact import eigenvalues

from deafm_fe import BeamFE
from deafm_fe.convergence import loglog_slope
from deafm import presets


def linear(**kw):
    """paper() without stretching; the tip force is linearised about w = 0 by cancelling its
    constant part with an opposite tip load (so u = 0 is the equilibrium)."""
    return presets.paper(stretching=False, **kw)


def cancel_tip(p):
    nd = p.nondim
    F0 = nd.eta3 / nd.Z**2
    return lambda t: -F0


@pytest.mark.parametrize("formulation", ["paper", "variational"])
@pytest.mark.parametrize("mesh", [None, np.array([0.0, 0.05, 0.2, 0.5, 0.9, 1.0])])
def test_tip_point_load_is_exact(formulation, mesh):
    # eta w'''' = 0, eta w'''(1) = -P: w = P x^2 (3 - x) / (6 eta); cubic Hermite is exact, so
    # only round-off remains (condition number ~1e7 at these sizes: 1e-11 relative is generous).
    p = presets.ref42(H=0.0)
    P = 1e-3
    fe = BeamFE(p, 7, formulation, mesh=mesh, tip_load=lambda t: P)
    u = fe.equilibrium().u
    eta = p.nondim.eta
    x = np.linspace(0, 1, 23)
    exact = P * x**2 * (3 - x) / (6 * eta)
    assert np.max(np.abs(fe.deflection(x, u=u) - exact)) <= 1e-11 * exact[-1]
    assert u[fe.system.tip] == pytest.approx(P / (3 * eta), rel=1e-12)


def test_working_matrices_match_scikit_fem_assembly():
    # independent assembly of the same bilinear forms; skfem's global Hermite basis is accurate at
    # this size (its own round-off is ~1e-11 here, see deafm_fe.operators), hence 1e-10
    fe = BeamFE(presets.paper(), 12)
    ops = fe.system.ops
    S = ops.skfem_matrices()
    for name, ours in (("M", ops.M), ("Kb", ops.Kb), ("paper", ops.KV["paper"]),
                       ("variational", ops.KV["variational"])):
        assert abs(S[name] - ours).max() <= 1e-10 * abs(ours).max(), name


@pytest.mark.parametrize("formulation", ["paper", "variational"])
def test_frequencies_converge_at_order_four_to_the_characteristic_equation(formulation):
    # voltage at ~40 % of Euler's load and a tip spring kappa made visible by a larger Hamaker constant
    p = linear(phi_dc=170.0, H=2.96e-19 * 2e4)
    nd = p.nondim
    eta, P, kappa = nd.eta, nd.beta2 * nd.V, 2 * nd.eta3 / nd.Z**3
    exact = np.sqrt(eigenvalues(eta, P, kappa, formulation, lam_max=1.05e6)[:3])
    assert len(exact) == 3
    ns = [2, 4, 8, 16]
    errs = []
    for n in ns:
        om = BeamFE(p, n, formulation, tip_load=cancel_tip(p)).frequencies(3, about=np.zeros(2 * n))
        errs.append(np.abs(om - exact) / exact)
    errs = np.array(errs)
    for j in range(3):
        slope = loglog_slope(1.0 / np.array(ns[1:]), errs[1:, j])
        assert 3.7 < slope < 4.3, (j, slope, errs[:, j])  # h^4 for eigenvalues of cubic Hermite
    assert errs[-1, 0] < 1e-6  # absolute accuracy too: first frequency to < 1 ppm at 16 elements


def test_formulations_agree_without_voltage_and_stretching_and_differ_with_voltage():
    p0 = linear(phi_dc=0.0)
    a = BeamFE(p0, 16, "paper").frequencies(32)
    b = BeamFE(p0, 16, "variational").frequencies(32)
    # identical weak forms; the two eigensolvers (eig, eigh) differ by round-off, which for
    # lambda_j is ~ eps * lambda_max (relative: eps * lambda_max / lambda_j)
    tol = 50 * np.finfo(float).eps * (a[-1] / a) ** 2
    assert np.all(np.abs(a - b) / a <= tol)
    p1 = linear(phi_dc=200.0)
    a = BeamFE(p1, 16, "paper").frequencies(1)
    b = BeamFE(p1, 16, "variational").frequencies(1)
    # follower vs conservative end load: the variational first frequency drops more (docs/reference.md#natural-boundary-condition)
    assert b[0] < a[0] * 0.9


def test_bare_beam_frequencies_match_the_modes():
    fe = BeamFE(presets.ref42(H=0.0), 24)
    om = fe.frequencies(3)
    beta = np.array([1.8751040687119611, 4.6940911329741745, 7.8547574382376126])
    exact = math.sqrt(fe.system.eta) * beta**2
    # relative error of cubic Hermite frequencies: leading term (beta_j h)^4 / 1440 (measured
    # constant, e.g. 2.6e-8 for mode 1 here); bound it by (beta_j h)^4 / 1000
    h = 1.0 / 24
    assert np.all(om >= exact)  # Rayleigh-Ritz: upper bounds
    assert np.all((om - exact) / exact <= (beta * h) ** 4 / 1000)
    modes = fe.modes(2)
    assert modes.shapes.shape == (2, 25) and np.all(modes.shapes[:, -1] > 0)
