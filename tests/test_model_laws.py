"""The tip-sample laws of deafm.model (docs/reference.md#tip-sample-laws) against their formulas.

References are independent of the implementation: the dimensional DMT and van der Waals formulas
evaluated in SI and converted with F L^2 / (mu I), central differences for the derivatives (step
and tolerance chosen so that truncation ~h^2 and round-off ~eps/h are both below the bound), and
the potential's derivative.
"""

import math

import numpy as np
import pytest

from deafm import presets
from deafm.model import lift_f, tip_force


P = presets.paper(force_law="dmt", E_star=3.0e9)
ND = P.nondim


def _si_force(D):
    """The issue's DMT law in SI, as a force towards the sample (N)."""
    p = P
    if D >= p.a0:
        return p.H * p.R / (6.0 * D * D)
    return p.H * p.R / (6.0 * p.a0**2) - (4.0 / 3.0) * p.E_star * math.sqrt(p.R) * (p.a0 - D) ** 1.5


@pytest.mark.parametrize("D", [-0.3e-9, 0.0, 0.05e-9, 0.16e-9, 0.165e-9, 0.2e-9, 5e-9])
def test_dmt_force_matches_the_dimensional_formula(D):
    F = ND.law.force(D / P.L)
    assert P.force_to_newtons(F) == pytest.approx(_si_force(D), rel=1e-12)


def test_force_is_continuous_at_a0_with_a_kink():
    a0 = ND.a0
    lo, hi = ND.law.force(a0 * (1 - 1e-12)), ND.law.force(a0 * (1 + 1e-12))
    assert lo == pytest.approx(hi, rel=1e-9)
    # the slope jumps from -2 eta3 / a0^3 (outside) to ~0 (inside)
    assert ND.law.force(a0 * 1.000001, 1) == pytest.approx(-2 * ND.eta3 / a0**3, rel=1e-5)
    assert abs(ND.law.force(a0 * 0.999999, 1)) < 1e-2 * abs(ND.law.force(a0 * 1.000001, 1))


@pytest.mark.parametrize("law", ["vdw", "dmt"])
@pytest.mark.parametrize("frac", [0.3, 0.8, 1.3, 4.0])
@pytest.mark.parametrize("k", [0, 1, 2])
def test_derivatives_by_central_differences(law, frac, k):
    nd = presets.paper(force_law=law, E_star=3.0e9).nondim
    if law == "vdw" and frac < 1:
        frac += 1.0
    g = frac * nd.a0
    h = 1e-4 * nd.a0  # truncation (h/s)^2 ~ 1e-7 relative at these distances from the kink
    fd = (nd.law.force(g + h, k) - nd.law.force(g - h, k)) / (2 * h)
    assert fd == pytest.approx(nd.law.force(g, k + 1), rel=1e-5)


@pytest.mark.parametrize("law", ["vdw", "dmt"])
def test_potential_is_the_antiderivative(law):
    nd = presets.paper(force_law=law, E_star=3.0e9).nondim
    for g in nd.a0 * np.array([0.4, 0.9, 1.5, 3.0]):
        if law == "vdw" and g < nd.a0:
            continue
        h = 1e-4 * nd.a0
        dU = (nd.law.potential(g + h) - nd.law.potential(g - h)) / (2 * h)
        assert dU == pytest.approx(nd.law.force(g), rel=1e-6)


def test_vdw_refuses_contact_and_dmt_does_not():
    vdw = presets.paper().nondim
    with pytest.raises(ValueError, match="gap"):
        vdw.law.force(0.0)
    with pytest.raises(ValueError, match="gap"):
        tip_force(vdw, vdw.Z)
    # 5 nm indentation: the repulsion (about 40 nN at E* = 3 GPa) beats the 18 nN adhesion
    deep = ND.Z + 5e-9 / P.L
    assert np.isfinite(tip_force(ND, deep)) and tip_force(ND, deep) < 0
    assert list(ND.law.in_contact([0.5 * ND.a0, 2 * ND.a0])) == [True, False]
    assert not vdw.law.in_contact(0.5 * ND.a0)


def test_lift_is_minus_force_over_eta_with_signed_derivatives():
    w1 = ND.Z - 0.5 * ND.a0
    g = ND.Z - w1
    for k in range(4):
        assert lift_f(ND, w1, k) == pytest.approx(-((-1) ** k) * ND.law.force(g, k) / ND.eta, rel=1e-14)


def test_params_refuse_dmt_without_modulus_and_a0_beyond_Z():
    with pytest.raises(ValueError, match="E_star"):
        presets.paper(force_law="dmt")
    with pytest.raises(ValueError, match="a0"):
        presets.paper(force_law="dmt", E_star=1e9, a0=70e-9)
    with pytest.raises(ValueError, match="force_law"):
        presets.paper(force_law="hooke")
    with pytest.raises(ValueError, match="y_base"):
        presets.paper(y_base=-1e-9)
