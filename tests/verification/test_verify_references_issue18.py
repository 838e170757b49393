"""The issue-18 references of verification.references (computed from the Params fields alone) against
printed values and closed forms: the single-mode coefficients, the damped Mathieu edges, the
dimensional DMT exact beam and the FM-AFM first-order shift with the exact beam's k1."""

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq
from scipy.special import mathieu_a, mathieu_b

from deafm import presets
from deafm_verify import references as R

BETA = np.array([1.87510407, 4.69409113, 7.85475744, 10.99554073])  # cos b cosh b = -1 (Blevins, Table 8-1)


def test_mode_shape_closed_form_properties():
    b, _, nrm = R._mode1_constants()
    assert b == pytest.approx(BETA[0], abs=5e-9)
    # with this form the unscaled mode already has int phi^2 = 1 and phi(1) = -2 (docs/reference.md#mode-shapes)
    assert nrm == pytest.approx(1.0, abs=1e-13)
    assert R.mode1(1.0) == pytest.approx(-2.0, abs=1e-12)
    # clamped and free end conditions
    assert abs(R.mode1(0.0)) < 1e-14 and abs(R.mode1(0.0, 1)) < 1e-13
    assert abs(R.mode1(1.0, 2)) < 1e-12 and abs(R.mode1(1.0, 3)) < 1e-11
    # phi'''' = b^4 phi
    x = np.linspace(0, 1, 7)
    np.testing.assert_allclose(R.mode1(x, 4), b**4 * R.mode1(x), atol=1e-12)
    # the lift g of Eq. 23 meets Eq. 24
    assert [float(R.lift_g(v, k)) for v, k in ((0, 0), (0, 1), (1, 0), (1, 1), (1, 2), (1, 3))] == \
        pytest.approx([0, 0, 0, 0, 0, 1], abs=1e-15)


def test_single_mode_coefficients_reproduce_the_printed_section5_values():
    c = R.single_mode_coefficients(presets.paper())
    # printed to 6 digits; the computed values are 8.6e-6 and 3.9e-6 off (sec5-coefficients case)
    assert c["alpha_q"] == pytest.approx(0.0441058, rel=2e-5)
    assert c["alpha_c"] == pytest.approx(-1.34858e8, rel=1e-5)
    assert c["alpha_q"] != pytest.approx(0.0441058, rel=1e-6)  # the known 8.6e-6 discrepancy is really there


def test_single_mode_integrals_against_closed_forms_and_adaptive_quadrature():
    p = presets.paper()
    G = R.groups(p)
    c = R.single_mode_coefficients(p)
    b = R._mode1_constants()[0]
    # Y2 = eta int phi phi'''' = eta b^4 (int phi^2 = 1); Y10 = beta2 int phi phi'' and, integrating by parts,
    # = beta2 (phi(1) phi'(1) - int phi'^2)
    assert c["Y2"] == pytest.approx(G.eta * b**4, rel=1e-13)
    d1sq = quad(lambda x: float(R.mode1(x, 1)) ** 2, 0, 1, epsabs=0, epsrel=1e-13)[0]
    assert c["Y10"] == pytest.approx(G.beta2 * (float(R.mode1(1.0)) * float(R.mode1(1.0, 1)) - d1sq), rel=1e-11)
    # Y7 by adaptive quadrature
    y7 = -quad(lambda x: G.beta1 * float(R.mode1(x) * R.lift_g(x, 2) * R.mode1(x, 1) ** 2), 0, 1,
               epsabs=0, epsrel=1e-13)[0]
    assert c["Y7"] == pytest.approx(y7, rel=1e-11)
    # variational: Y9 = (beta1/3) int phi'^4, Y10 = -beta2 int phi'^2
    v = R.single_mode_coefficients(p, "variational")
    assert v["Y10"] == pytest.approx(-G.beta2 * d1sq, rel=1e-11)
    assert v["Y9"] > 0 > c["Y9"]


def test_forcing_groups_follow_eq44():
    p = presets.paper(phi_ac=20.0)
    c = R.single_mode_coefficients(p)
    G = R.groups(p)
    assert G.VdVa == pytest.approx(G.V_DC * 20.0 / 100.0, rel=1e-14)
    assert c["F2"] * c["M"] == pytest.approx(-2 * G.VdVa * c["Y10"], rel=1e-14)
    assert c["F1"] / c["F3"] == pytest.approx(c["A"] / c["B"], rel=1e-12)
    assert c["eps"] == pytest.approx(-(c["F2"] + c["F3"]) / c["omega0"] ** 2, rel=1e-14)
    assert R.single_mode_coefficients(presets.paper(phi_ac=0.0))["eps"] == 0.0


def _transition(eps, r, fn, lo, hi):
    return brentq(lambda W: 4.0 / W**2 - fn(r, 2.0 * abs(eps) / W**2), lo, hi, xtol=1e-14)


@pytest.mark.parametrize("eps", [0.01, 0.05])
def test_undamped_mathieu_edges_match_scipy_transition_curves(eps):
    w0 = 41.0
    got = np.array(R.damped_mathieu_edges(w0, eps, 0.0)) / w0
    ref = sorted([_transition(eps, 1, mathieu_a, 1.5, 2.5), _transition(eps, 1, mathieu_b, 1.5, 2.5)])
    np.testing.assert_allclose(got, ref, atol=1e-11)
    got = np.array(R.damped_mathieu_edges(w0, 2 * eps, 0.0, region="first")) / w0
    ref = sorted([_transition(2 * eps, 2, mathieu_a, 0.7, 1.3), _transition(2 * eps, 2, mathieu_b, 0.7, 1.3)])
    np.testing.assert_allclose(got, ref, atol=1e-11)


def test_magnus_monodromy_is_fourth_order():
    errs = []
    exact = R.hill_monodromy_trace(80.0, 41.0, 0.05, 0.1, n_steps=3200)
    for n in (50, 100, 200):
        errs.append(abs(R.hill_monodromy_trace(80.0, 41.0, 0.05, 0.1, n_steps=n) - exact))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all((orders > 3.7) & (orders < 4.3))
    # constant coefficient: tr = 2 cos(sqrt(q) T)
    T = 2 * math.pi / 50.0
    assert R.hill_monodromy_trace(50.0, 30.0, 0.0, 0.0, 20) == pytest.approx(2 * math.cos(30.0 * T), abs=1e-12)


def test_damped_tongue_width_tends_to_first_order_averaging():
    w0, c = 41.0, 0.1
    rel = []
    for eps in (0.02, 0.01):
        lo, hi = R.damped_mathieu_edges(w0, eps, c)
        rel.append(abs((hi - lo) / R.averaged_tongue_width(w0, eps, c) - 1))
    assert rel[1] < rel[0] < 1e-3  # the averaging error falls with eps
    with pytest.raises(ValueError, match="closed"):
        R.damped_mathieu_edges(w0, 0.001, c)  # 2 c / omega0 = 4.9e-3 > eps: no tongue


def _exact_beam():
    return presets.paper(stretching=False, phi_dc=0.0, phi_ac=0.0, force_law="dmt", E_star=1e9, Z=60e-9)


def test_dmt_law_in_dimensional_form():
    p = _exact_beam()
    a0, HR6 = p.a0, p.H * p.R / 6
    assert float(R.dmt_force_si(2 * a0, p)) == pytest.approx(HR6 / (4 * a0**2), rel=1e-15)
    # continuous at a0, the Hertz part grows as the indentation to the 3/2
    assert float(R.dmt_force_si(a0 * (1 - 1e-12), p)) == pytest.approx(HR6 / a0**2, rel=1e-9)
    rep = lambda d: HR6 / a0**2 - float(R.dmt_force_si(a0 - d, p))
    assert rep(2e-11) / rep(1e-11) == pytest.approx(2**1.5, rel=1e-12)
    assert rep(1e-11) == pytest.approx(4 / 3 * p.E_star * math.sqrt(p.R) * 1e-11**1.5, rel=1e-12)
    # the derivative against a central difference on both sides of a0
    for D in (0.5 * a0, 3 * a0):
        h = 1e-6 * a0
        fd = (float(R.dmt_force_si(D + h, p)) - float(R.dmt_force_si(D - h, p))) / (2 * h)
        assert float(R.dmt_force_si(D, p, 1)) == pytest.approx(fd, rel=1e-6)


def test_exact_beam_static_curve():
    p = _exact_beam()
    k = R.exact_beam_stiffness_si(p)
    # 3 EI / L^3 with the DE model's EI = (52 + 2 A ell^2 / I) mu I
    A, I = p.b * p.d, p.b * p.d**3 / 12
    assert k == pytest.approx(3 * (52 * p.mu * I + 2 * p.mu * A * p.ell**2) / p.L**3, rel=1e-14)
    z_star = R.exact_beam_pull_off(p)
    assert z_star == pytest.approx(p.a0 + p.H * p.R / (6 * p.a0**2) / k, rel=1e-14)
    Z = np.array([0.2, 0.5, 0.9]) * z_star
    D = R.exact_beam_contact_gap(Z, p)
    assert np.all(D < p.a0)
    np.testing.assert_allclose(R.exact_beam_Z(D, p), Z, rtol=1e-13)
    assert np.all(R.exact_beam_slope(D, p) > 1)  # the contact branch is stable
    with pytest.raises(ValueError, match="pull-off"):
        R.exact_beam_contact_gap(1.1 * z_star, p)
    with pytest.raises(ValueError, match="stretching"):
        R.exact_beam_Z(1e-9, presets.paper())


def test_tip_modal_stiffness_of_the_bare_beam_is_eta_b1_to_the_4_over_4():
    p = presets.paper(phi_dc=0.0)
    G = R.groups(p)
    for form in R.FORMULATIONS:
        k1, om1 = R.exact_tip_modal_stiffness(p, form)
        assert om1**2 == pytest.approx(G.eta * BETA[0] ** 4, rel=1e-7)
        assert k1 == pytest.approx(om1**2 / 4, rel=1e-12)  # modal mass 1 / phi(1)^2 = 1/4


def test_tip_modal_stiffness_with_voltage_load():
    p = presets.paper()
    kp, _ = R.exact_tip_modal_stiffness(p, "paper")
    kv, _ = R.exact_tip_modal_stiffness(p, "variational")
    # the compressive load lowers the variational (Euler) stiffness; the follower load raises omega1 (flutter side)
    k0, _ = R.exact_tip_modal_stiffness(presets.paper(phi_dc=0.0), "paper")
    assert kv < k0 < kp


def test_fm_first_order_shift_small_amplitude_limit():
    # A -> 0: Delta omega / omega1 = -eta3 / (k1 g0^3) = -(k / 2) / k1 with k = 2 eta3 / g0^3
    p = presets.paper()
    G = R.groups(p)
    df, k1, q0 = R.fm_first_order_shift_hz(p, 40e-9, 1e-14)
    _, om1 = R.exact_tip_modal_stiffness(p)
    g0 = 40e-9 / p.L - q0[0]
    assert df[0] == pytest.approx(-G.eta3 / (k1 * g0**3) * om1 / (2 * math.pi * G.time_scale), rel=1e-12)
    # and the finite-amplitude closed form grows with A as (g0^2 - a^2)^(-3/2)
    d5 = R.fm_first_order_shift_hz(p, 40e-9, 5e-9)[0][0]
    assert d5 / df[0] == pytest.approx((1 - (5e-9 / p.L / g0) ** 2) ** -1.5, rel=1e-12)


def test_fm_linear_law_error_includes_the_higher_modes():
    # bare beam, tip spring k (a negative spring, x = k / k1): lam / lam1 = 1 - x - S x^2 by second-order
    # perturbation (|phi_n(1)| = 2 for every n), S = sum_{n>=2} b1^4 / (bn^4 - b1^4); omega / omega1 - 1 =
    # -x/2 - (S/2 + 1/8) x^2, so first order / exact - 1 = -(1/4 + S) x + O(x^2)
    p = presets.paper(phi_dc=0.0)
    G = R.groups(p)
    b = np.array([BETA[0]] + [brentq(lambda x: math.cos(x) * math.cosh(x) + 1, (n - 0.5) * math.pi - 0.3,
                                     (n - 0.5) * math.pi + 0.3) for n in range(2, 40)])
    S = float(np.sum(b[0] ** 4 / (b[1:] ** 4 - b[0] ** 4)))
    k1, _ = R.exact_tip_modal_stiffness(p)
    Z = 40e-9  # x = 3e-5: the O(x^2) remainder is 1e-4 relative, the root's round-off 1e-9
    err = R.fm_linear_law_error(p, Z)[0]
    k = 2 * G.eta3 / (Z / p.L - R.exact_static_tip(p, Z)) ** 3
    assert err / (k / k1) == pytest.approx(-(0.25 + S), rel=1e-4)  # measured 1.1e-5
    assert S == pytest.approx(0.0306, abs=5e-4)  # the 12 % beyond k / (4 k1)
