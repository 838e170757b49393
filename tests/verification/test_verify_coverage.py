"""The coverage references of verification/references.py (generalized-alpha amplification,
tip-sample laws in SI, prescribed-loop integrals) against closed forms and quadrature."""

from __future__ import annotations

import math

import numpy as np
import pytest

from deafm import presets
from deafm_verify import references as ref


def _trap(f, n=4096):
    """Periodic trapezoid rule over [0, 2 pi): spectrally exact for smooth periodic f."""
    th = 2.0 * np.pi * np.arange(n) / n
    return float(np.mean(f(th)))


# -- generalized-alpha ------------------------------------------------------------------------------

def test_chung_hulbert_parameters_at_the_ends():
    assert ref.chung_hulbert_parameters(1.0) == pytest.approx((0.5, 0.5, 0.5, 0.25), abs=1e-15)
    assert ref.chung_hulbert_parameters(0.0) == pytest.approx((-1.0, 0.0, 1.5, 1.0), abs=1e-15)
    am, af, g, b = ref.chung_hulbert_parameters(0.5)
    assert (am, af) == pytest.approx((0.0, 1.0 / 3.0), abs=1e-15)
    assert g == pytest.approx(0.5 - am + af) and b == pytest.approx((1 - am + af) ** 2 / 4)


@pytest.mark.parametrize("Oh", [0.1, 1.0, 3.0, 50.0])
def test_amplification_at_rho_one_is_the_trapezoidal_rule(Oh):
    """rho_inf = 1: the principal roots are (1 - (Oh/2)^2 +- i Oh) / (1 + (Oh/2)^2) (unit modulus)."""
    lam = np.linalg.eigvals(ref.generalized_alpha_amplification(1.0, Oh))
    q = (Oh / 2.0) ** 2
    expected = (1.0 - q + 1j * Oh) / (1.0 + q)
    assert np.min(np.abs(lam - expected)) < 1e-12
    assert np.min(np.abs(lam - np.conj(expected))) < 1e-12
    assert np.max(np.abs(lam)) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("rho", [0.0, 0.5, 0.8])
def test_spectral_radius_tends_to_rho_inf(rho):
    """Chung & Hulbert: rho(Oh) -> rho_inf from above as Oh -> infinity, and -> 1 as Oh -> 0."""
    r = [max(abs(np.linalg.eigvals(ref.generalized_alpha_amplification(rho, Oh)))) for Oh in (1e4, 1e6, 1e8)]
    assert r[0] > r[1] > r[2] > rho - 1e-9
    assert r[2] - rho < 1e-4
    assert max(abs(np.linalg.eigvals(ref.generalized_alpha_amplification(rho, 1e-3)))) == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize("rho", [0.5, 0.8, 1.0])
def test_damped_principal_roots_follow_the_exact_flow(rho):
    """A resolved step (Oh = 0.01) of x'' + 2 xi x' + x = 0: the principal pair has the modulus
    exp(-xi Oh) of the exact flow (to O(Oh^2) relative; measured 5e-8) and its argument Oh sqrt(1 - xi^2)."""
    lam = np.linalg.eigvals(ref.generalized_alpha_amplification(rho, 0.01, xi=0.1))
    pair = lam[np.argmax(lam.imag)]
    assert abs(pair) == pytest.approx(math.exp(-0.1 * 0.01), rel=1e-6)
    assert np.angle(pair) == pytest.approx(0.01 * math.sqrt(1 - 0.01), rel=1e-4)


def test_amplification_invariants_are_the_characteristic_polynomial():
    A = ref.generalized_alpha_amplification(0.8, 2.0, xi=0.05)
    c = np.poly(A)  # lambda^3 + c1 lambda^2 + c2 lambda + c3
    inv = ref.amplification_invariants(A)
    assert inv == pytest.approx([-c[1], c[2], -c[3]], rel=1e-12)


def test_amplification_rejects_bad_input():
    with pytest.raises(ValueError, match="rho_inf"):
        ref.chung_hulbert_parameters(1.5)
    with pytest.raises(ValueError, match="Omega_h"):
        ref.generalized_alpha_amplification(0.5, 0.0)


# -- tip-sample laws in SI --------------------------------------------------------------------------

def test_vdw_force_and_potential_in_si():
    p = presets.paper()
    D = 10e-9
    assert float(ref.tip_force_SI(p, D)) == pytest.approx(p.H * p.R / (6 * D * D), rel=1e-15)
    h = 1e-13
    dU = (float(ref.tip_potential_SI(p, D + h)) - float(ref.tip_potential_SI(p, D - h))) / (2 * h)
    assert dU == pytest.approx(float(ref.tip_force_SI(p, D)), rel=1e-6)
    with pytest.raises(ValueError, match="gap"):
        ref.tip_force_SI(p, 0.0)


def test_dmt_law_in_si_is_continuous_and_its_potential_integrates_it():
    q = presets.tapping()
    a0 = q.a0
    below, above = float(ref.tip_force_SI(q, a0 * (1 - 1e-12))), float(ref.tip_force_SI(q, a0))
    assert below == pytest.approx(above, rel=1e-9)
    # Hertz at 1 nm indentation: (4/3) E* sqrt(R) delta^1.5 below the adhesion at a0
    d = 1e-9
    assert float(ref.tip_force_SI(q, a0 - d)) == pytest.approx(
        q.H * q.R / (6 * a0**2) - 4.0 / 3.0 * q.E_star * math.sqrt(q.R) * d**1.5, rel=1e-14)
    for D in (a0 - 2e-9, a0 - 0.3e-9, a0 + 1e-9):
        h = 1e-14
        dU = (float(ref.tip_potential_SI(q, D + h)) - float(ref.tip_potential_SI(q, D - h))) / (2 * h)
        assert dU == pytest.approx(float(ref.tip_force_SI(q, D)), rel=1e-5)
    assert float(ref.tip_potential_SI(q, a0 * (1 - 1e-12))) == pytest.approx(float(ref.tip_potential_SI(q, a0)),
                                                                             rel=1e-9)


def test_unit_conversions():
    p = presets.paper()
    I = p.b * p.d**3 / 12
    assert float(ref.force_to_nondim(p, 1.0)) == pytest.approx(p.L**2 / (p.mu * I))
    assert ref.joules_per_unit_energy(p) == pytest.approx(p.mu * I / p.L)


# -- prescribed loops -------------------------------------------------------------------------------

def test_vdw_loop_integrals_against_quadrature():
    D, a = 1.0, 0.6
    J0, J1, J2 = ref.vdw_loop_integrals(D, a)
    g = lambda th: D - a * np.cos(th)  # noqa: E731
    assert J0 == pytest.approx(_trap(lambda th: 1 / g(th)), rel=1e-13)
    assert J1 == pytest.approx(_trap(lambda th: np.cos(th) / g(th) ** 2), rel=1e-13)
    assert J2 == pytest.approx(_trap(lambda th: 1 / g(th) ** 2), rel=1e-13)
    with pytest.raises(ValueError, match="a < D"):
        ref.vdw_loop_integrals(1.0, 1.0)


def test_virial_and_phase_shifted_work_against_quadrature():
    p = presets.paper()
    Z, m, a = p.Z, 4e-9, 20e-9
    F = lambda g: p.H * p.R / (6 * g * g)  # noqa: E731
    vir = _trap(lambda th: F(Z - m - a * np.cos(th)) * (m + a * np.cos(th)))
    assert ref.vdw_loop_virial_SI(p, Z, m, a) == pytest.approx(vir, rel=1e-12)
    D, ax, psi = Z - m, 15e-9, 0.5
    # -oint F dx over one cycle, x = ax cos(th - psi): dx = -ax sin(th - psi) dth
    work = 2 * np.pi * _trap(lambda th: F(D - a * np.cos(th)) * ax * np.sin(th - psi))
    assert ref.vdw_phase_shifted_loop_work_SI(p, D, a, ax, psi) == pytest.approx(work, rel=1e-12)
    assert ref.vdw_phase_shifted_loop_work_SI(p, D, a, ax, 0.0) == 0.0


def test_viscous_and_hysteretic_loop_works_against_quadrature():
    b, a, Om, d = 0.7, 2.0, 3.0, 0.4
    # over one period 2 pi / Om with th = Om t: -oint F dx = -int F x' dt
    T = 2 * np.pi / Om
    visc = -T * _trap(lambda th: (-b * (-a * Om * np.sin(th))) * (-a * Om * np.sin(th)))
    assert ref.viscous_loop_work(b, a, Om) == pytest.approx(visc, rel=1e-13)
    hyst = -T * _trap(lambda th: (5 * a * np.cos(th) + d * np.sin(th)) * (-a * Om * np.sin(th)))
    assert ref.hysteretic_loop_work(d, a) == pytest.approx(hyst, rel=1e-13)


@pytest.mark.parametrize("k", [1, 2, 3])
def test_tip_force_derivatives_against_differences(k):
    """d^k F / dD^k of tip_force_SI by central differences of the (k-1)-th, both laws."""
    for p, D in ((presets.paper(), 12e-9), (presets.tapping(), presets.tapping().a0 - 1e-9),
                 (presets.tapping(), presets.tapping().a0 + 2e-9)):
        h = 1e-6 * abs(D - p.a0) if p.force_law == "dmt" else 1e-6 * D
        lo, hi = (float(ref.tip_force_derivative_SI(p, D + s * h, k - 1)) for s in (-1, 1))
        assert float(ref.tip_force_derivative_SI(p, D, k)) == pytest.approx((hi - lo) / (2 * h), rel=1e-6)
    with pytest.raises(ValueError, match="k must be"):
        ref.tip_force_derivative_SI(presets.paper(), 1e-8, 4)


# -- Galerkin references ----------------------------------------------------------------------------

def test_cantilever_roots_and_mode_conditions():
    """Roots of cos b cosh b = -1 as tabulated (Blevins, Formulas for Natural Frequency and Mode
    Shape, Table 8-1: 1.87510407, 4.69409113, 7.85475744, 10.99554073); clamped-free end
    conditions; orthonormality on [0, 1]."""
    printed = (1.87510407, 4.69409113, 7.85475744, 10.99554073)
    for n, b in enumerate(printed, start=1):
        assert ref._cantilever_root(n) == pytest.approx(b, abs=1e-8)
        assert abs(float(ref.cantilever_mode(n, 0.0))) < 1e-13 and abs(float(ref.cantilever_mode(n, 0.0, 1))) < 1e-12
        assert abs(float(ref.cantilever_mode(n, 1.0, 2))) < 1e-11 * b**2
        assert abs(float(ref.cantilever_mode(n, 1.0, 3))) < 1e-11 * b**3
    t, w = np.polynomial.legendre.leggauss(120)
    x, w = 0.5 * (t + 1), 0.5 * w
    P = np.array([ref.cantilever_mode(n, x) for n in range(1, 5)])
    assert (P * w) @ P.T == pytest.approx(np.eye(4), abs=1e-12)
    # phi'''' = b^4 phi and phi_1(1) = -2 in this sign
    b3 = ref._cantilever_root(3) ** 4
    assert ref.cantilever_mode(3, x, 4) == pytest.approx(b3 * P[2], abs=1e-11 * b3)
    assert float(ref.cantilever_mode(1, 1.0)) == pytest.approx(-2.0, abs=1e-12)


def test_lifting_g_conditions_of_eq24():
    assert [float(ref.lifting_g(0.0, k)) for k in (0, 1)] == [0.0, 0.0]
    assert [float(ref.lifting_g(1.0, k)) for k in (0, 1, 2, 3)] == pytest.approx([0, 0, 0, 1], abs=1e-14)
    x, h = 0.37, 1e-6
    for k in range(4):
        d = (float(ref.lifting_g(x + h, k)) - float(ref.lifting_g(x - h, k))) / (2 * h)
        assert d == pytest.approx(float(ref.lifting_g(x, k + 1)), rel=1e-7)


def test_galerkin_linear_tensors_are_diagonal_with_beta4():
    """With orthonormal modes, Y2 = eta diag(b_n^4) in both formulations (phi'''' = b^4 phi, and
    int phi_m'' phi_n'' = int phi_m phi_n'''' by parts with the clamped-free ends)."""
    p = presets.paper()
    eta = ref.nondim_groups(p)["eta"]
    b4 = np.array([ref._cantilever_root(n) ** 4 for n in range(1, 5)])
    for form in ("paper", "variational"):
        Y = ref.galerkin_tensors(p, 4, form)
        assert Y["Y2"] == pytest.approx(eta * np.diag(b4), rel=1e-12, abs=1e-9 * eta * b4[-1])
        assert Y["Y9s"].shape == (4, 4, 4, 4) and Y["Y78s"].shape == (4, 4, 4)
    Yv = ref.galerkin_tensors(p, 3, "variational")
    assert Yv["Y10"] == pytest.approx(Yv["Y10"].T, rel=1e-13)  # -beta2 int phi_m' phi_n' is symmetric
    with pytest.raises(ValueError, match="formulation"):
        ref.galerkin_tensors(p, 2, "bogus")


def test_nondim_groups_from_fields():
    p = presets.paper(phi_dc=100.0, phi_ac=20.0)
    nd = ref.nondim_groups(p)
    assert nd["eta"] == pytest.approx(52 + 24 * p.ell**2 / p.d**2)
    assert nd["beta2"] == pytest.approx(12 * p.L**2 / p.d**2) and nd["beta1"] == pytest.approx(306 * nd["beta2"])
    assert nd["V_AC"] == pytest.approx(0.2) and nd["Z"] == pytest.approx(1e-3)


def test_slow_flow_fixed_points_are_eq46_and_their_determinant():
    """At the fixed point of the slow flow, [(C/2)^2 + (sigma - kappa a^2)^2] a^2 = G^2 (Eq. 46
    corrected) and the Jacobian determinant is mu^2 + (sigma - kappa a^2)(sigma - 3 kappa a^2)."""
    w0, aq, ac, C, F1 = 2.0, 0.3, -0.5, 0.04, 0.01
    kap = (9 * ac * w0**2 - 10 * aq**2) / (24 * w0**3)
    mu, G = C / 2, F1 / (2 * w0)
    a = 0.05
    sig = kap * a * a + math.sqrt((G / a) ** 2 - mu * mu)  # upper branch of Eq. 46
    gam = ref.primary_resonance_fixed_point_phase(a, sig, w0, aq, ac, C, F1)
    assert np.max(np.abs(ref.primary_resonance_slow_flow(a, gam, sig, w0, aq, ac, C, F1))) < 1e-15
    h = 1e-7
    J = np.column_stack([(ref.primary_resonance_slow_flow(*(np.array([a, gam]) + d), sig, w0, aq, ac, C, F1)
                          - ref.primary_resonance_slow_flow(*(np.array([a, gam]) - d), sig, w0, aq, ac, C, F1)) / (2 * h)
                         for d in (np.array([h, 0.0]), np.array([0.0, h]))])
    assert np.linalg.det(J) == pytest.approx(mu**2 + (sig - kap * a * a) * (sig - 3 * kap * a * a), rel=1e-6)
    assert np.trace(J) == pytest.approx(-2 * mu, rel=1e-6)


def test_one_mode_base_response_limits():
    """Relative tip motion vanishes as Omega^2 for a slow holder; at Omega = sqrt(eta) b1^2 the modal
    response is Omega^2 Y |Y0| / (c Omega) in quadrature (lag 90 deg); Y0 = int phi_1 = -0.7830
    (2 sigma_1 / b_1 for the classical cantilever mode, here with phi_1(1) = -2)."""
    eta = ref.nondim_groups(presets.paper())["eta"]
    b = ref._cantilever_root(1)
    w1 = math.sqrt(eta) * b * b
    p = presets.paper(H=0.0, stretching=False, phi_dc=0.0, c=0.4, y_base=1e-10)
    W1, _ = ref.one_mode_base_response(p, 1e-3 * w1)
    W2, _ = ref.one_mode_base_response(p, 2e-3 * w1)
    assert abs(W2) / abs(W1) == pytest.approx(4.0, rel=1e-5)
    W, tip = ref.one_mode_base_response(p, w1)
    sigma = (math.cosh(b) + math.cos(b)) / (math.sinh(b) + math.sin(b))
    Y0 = -2.0 * sigma / b
    assert Y0 == pytest.approx(-0.7830, abs=1e-4)
    assert abs(W) == pytest.approx(w1 * (p.y_base / p.L) * abs(Y0) / p.c, rel=1e-12)
    assert math.degrees(-np.angle(tip)) % 360 == pytest.approx(90.0, abs=1e-9)
