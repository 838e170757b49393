"""Critical DC voltage: divergence (variational, Euler) and flutter (paper, Beck) against the exact
characteristic equations of tests/fe/fe_exact.py, with the linearised tip spring."""

import math

import numpy as np
import pytest
from fe_exact import divergence_load, flutter_load

from deafm_fe import BeamFE
from deafm_fe.convergence import loglog_slope
from deafm import presets


def case():
    # linear beam, tip spring made visible (kappa / eta ~ 0.3), tip force's constant part cancelled
    p = presets.paper(stretching=False, H=2.96e-19 * 2e4)
    nd = p.nondim
    F0 = nd.eta3 / nd.Z**2
    return p, nd, (lambda t: -F0), 2 * nd.eta3 / nd.Z**3


def phi_from_P(p, P):
    nd = p.nondim
    return p.d * math.sqrt(P / nd.beta2 * p.mu / p.eps)


def test_variational_loses_stability_by_divergence_at_the_exact_load():
    p, nd, tip, kappa = case()
    P_exact = divergence_load(nd.eta, kappa)
    assert P_exact / nd.eta < math.pi**2 / 4  # the softening tip spring lowers Euler's load
    cv = BeamFE(p, 16, "variational", tip_load=tip).critical_voltage(rtol=1e-9)
    assert cv.kind == "divergence"
    # FE discretisation error of the critical load ~h^4 (measured 1.0e-7 at 16 elements), bisection 1e-9
    assert cv.P_over_eta * nd.eta == pytest.approx(P_exact, rel=1e-6)
    assert cv.phi_dc == pytest.approx(phi_from_P(p, P_exact), rel=1e-6)


def test_paper_loses_stability_by_flutter_at_the_exact_load():
    p, nd, tip, kappa = case()
    eta = nd.eta
    P_exact = flutter_load(eta, kappa, 15 * eta, 22 * eta, lam_max=1.2 * eta * 4.7**4, rtol=1e-11)
    errs = []
    for n in (4, 8, 16):
        cv = BeamFE(p, n, "paper", tip_load=tip).critical_voltage(rtol=1e-10)
        assert cv.kind == "flutter"
        errs.append(abs(cv.P_over_eta * eta - P_exact) / P_exact)
    slope = loglog_slope([1 / 8, 1 / 16], errs[1:])
    assert 3.7 < slope < 4.3, errs  # eigenvalue-type h^4 convergence of the merging pair
    assert errs[-1] < 2e-5  # measured 1.06e-5 at 16 elements
    # and the bare Beck column (no tip spring): P/eta = 20.05 (Beck 1952)
    p0 = presets.paper(stretching=False, H=0.0)
    cv0 = BeamFE(p0, 16, "paper").critical_voltage()
    assert cv0.kind == "flutter" and cv0.P_over_eta == pytest.approx(20.051, abs=1e-3)
    # just below: two real frequencies; just above: a complex pair
    below = BeamFE(p0.replace(phi_dc=cv0.bracket[0]), 16, "paper").frequencies(2)
    above = BeamFE(p0.replace(phi_dc=cv0.bracket[1] * 1.001), 16, "paper").frequencies(2)
    assert not np.iscomplexobj(below) and np.iscomplexobj(above) and above[0].imag != 0


def test_paper_preset_critical_voltages():
    # the full nonlinear paper() problem (stretching, real tip force), both formulations
    cvv = BeamFE(presets.paper(), 8, "variational").critical_voltage(rtol=1e-6)
    cvp = BeamFE(presets.paper(), 8, "paper").critical_voltage(rtol=1e-6)
    assert cvv.kind == "divergence" and 270 < cvv.phi_dc < 285  # docs/reference.md#natural-boundary-condition: ~278 V (Euler)
    assert cvp.kind == "flutter" and 780 < cvp.phi_dc < 800  # docs/reference.md#natural-boundary-condition: ~791 V (Beck)
    with pytest.raises(ValueError, match="eps"):
        BeamFE(presets.ref42(), 4).critical_voltage()
