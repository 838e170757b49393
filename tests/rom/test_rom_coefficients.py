"""Galerkin coefficients (Eq. 28), the groups of Eq. 31-37 and the two formulations."""

import time

import numpy as np
import pytest
from scipy.integrate import quad

from deafm import presets

from deafm_rom import ROM
from deafm_rom.coefficients import build_coefficients, default_n_quad
from deafm.shapes import cantilever_beta
from deafm_rom.static import linear_eigenvalues


# --- an independent mode: the printed closed form, evaluated naively and integrated adaptively
def _naive_mode(b):
    s = (np.cosh(b) + np.cos(b)) / (np.sinh(b) + np.sin(b))

    def raw(x, k=0):
        c = [np.cos, lambda y: -np.sin(y), lambda y: -np.cos(y), np.sin][k % 4]
        sn = [np.sin, np.cos, lambda y: -np.sin(y), lambda y: -np.cos(y)][k % 4]
        ch = np.cosh if k % 2 == 0 else np.sinh
        sh = np.sinh if k % 2 == 0 else np.cosh
        return b**k * (c(b * x) - ch(b * x) + s * (sh(b * x) - sn(b * x)))

    norm = np.sqrt(quad(lambda x: raw(x) ** 2, 0, 1, epsabs=0, epsrel=1e-13)[0])
    return lambda x, k=0: raw(x, k) / norm


def _gpoly(x, k=0):
    c = np.polynomial.Polynomial([0, 0, -1 / 6, 1 / 2, -1 / 2, 1 / 6]).deriv(k)
    return c(x)


def _q(fun):
    return quad(fun, 0, 1, epsabs=0, epsrel=1e-12, limit=200)[0]


def test_printed_alphas_reproduced():
    # Section 5 prints alpha_q = 0.0441058, alpha_c = -1.34858e8 for presets.paper(); issue: within
    # 2e-5 and 1e-5 relative (the last printed digit may differ by rounding of the paper's constants).
    c = ROM(presets.paper()).coefficients
    assert abs(c.alpha_q / 0.0441058 - 1) < 2e-5
    assert abs(c.alpha_c / -1.34858e8 - 1) < 1e-5


def test_single_mode_Y_against_adaptive_quadrature_of_eq28():
    p = presets.paper()
    nd = p.nondim
    phi = _naive_mode(cantilever_beta(1)[0])
    e, b1, b2 = nd.eta, nd.beta1, nd.beta2
    ref = {
        "Y1": _q(lambda x: _gpoly(x) * phi(x)),
        "Y2": _q(lambda x: e * phi(x) * phi(x, 4)),
        "Y3": _q(lambda x: e * _gpoly(x, 4) * phi(x)),
        "Y4": -_q(lambda x: b1 * phi(x) * _gpoly(x, 1) ** 2 * _gpoly(x, 2)),
        "Y5": -_q(lambda x: 2 * b1 * phi(x) * _gpoly(x, 1) * _gpoly(x, 2) * phi(x, 1)),
        "Y6": -_q(lambda x: b1 * phi(x) * _gpoly(x, 1) ** 2 * phi(x, 2)),
        "Y7": -_q(lambda x: b1 * phi(x) * _gpoly(x, 2) * phi(x, 1) ** 2),
        "Y8": -_q(lambda x: 2 * b1 * phi(x) * _gpoly(x, 1) * phi(x, 1) * phi(x, 2)),
        "Y9": _q(lambda x: -b1 * phi(x) * phi(x, 1) ** 2 * phi(x, 2)),
        "Y10": _q(lambda x: b2 * phi(x) * phi(x, 2)),
        "Y11": _q(lambda x: b2 * phi(x) * _gpoly(x, 2)),
    }
    Y = ROM(p).coefficients.Y
    for k, v in ref.items():
        # adaptive quad at epsrel 1e-12 vs fixed Gauss-Legendre: agreement to 1e-10 is far above both
        # errors and far below any modelling difference.
        assert Y[k] == pytest.approx(v, rel=1e-10), k
    assert ROM(p).coefficients.phi_tip[0] == pytest.approx(-2.0, rel=1e-13)  # docs/reference.md#mode-shapes


def test_eq33_groups_are_the_taylor_coefficients_of_the_force():
    """K + Gamma, Knq, Knc and the constants from a cubic fit of R(W, V_DC, f = A + B W) (Eq. 30),
    computed by the ROM's generic n-mode force routine (a different code path than Eq. 33)."""
    rom = ROM(presets.paper())
    c = rom.coefficients
    W = np.linspace(-2e-4, 2e-4, 9)
    R = np.array([rom.equations.restoring(np.array([[w]]), rom.nd.V_DC, c.A + c.B * w)[0, 0] for w in W])
    fit = np.polynomial.polynomial.polyfit(W / 2e-4, R, 3)
    scale = 2e-4 ** np.arange(4)
    k0, k1, k2, k3 = fit / scale
    # a cubic is fitted exactly; relative 1e-8 allows the conditioning of the scaled fit
    assert k1 == pytest.approx(c.K + c.Gamma, rel=1e-10)
    assert k2 == pytest.approx(c.Knq, rel=1e-6)  # Knq is ~1e-12 of the other terms at W = 2e-4
    assert k3 == pytest.approx(c.Knc, rel=1e-8)
    assert k0 == pytest.approx(c.K0_vdw + c.K1, rel=1e-8)
    # omega0^2 = (K + Gamma)/M is the eigenvalue of M(0)^-1 K_t(0) of the exact model linearised at
    # W = 0 (generic n-mode Jacobian of static.py, f and f' exact): f(0) = A, f'(0) p = B exactly
    lam = linear_eigenvalues(rom, np.zeros(1))
    assert lam.real[0] == pytest.approx(c.omega0**2, rel=1e-13) and lam.imag[0] == 0


@pytest.mark.parametrize("n_modes", [1, 3])
def test_formulations_differ_by_the_closed_form_boundary_terms(n_modes):
    p = presets.paper()
    nd = p.nondim
    cp = build_coefficients(p, n_modes, "paper")
    cv = build_coefficients(p, n_modes, "variational")
    ph, dph = cp.phi_tip, cp.dphi_tip
    # -(beta1/3) phi_m(1) w'(1)^3 and +beta2 V phi_m(1) w'(1), with w'(1) = sum phi_n'(1) W_n (g'(1)=0)
    dY9 = -(nd.beta1 / 3) * np.einsum("m,n,k,l->mnkl", ph, dph, dph, dph)
    dY10 = nd.beta2 * np.outer(ph, dph)
    # round-off of sums of O(max|Y|) terms: 1e-11 of the largest entry
    np.testing.assert_allclose(cp.Y9s - cv.Y9s, dY9, rtol=0, atol=1e-11 * np.abs(cp.Y9s).max())
    np.testing.assert_allclose(cp.Y10 - cv.Y10, dY10, rtol=0, atol=1e-11 * np.abs(cp.Y10).max())
    for name in ("Y1", "Y2", "Y3", "Y4", "Y56", "Y78s", "Y11"):
        a, b = getattr(cp, name), getattr(cv, name)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-11 * np.abs(a).max(), err_msg=name)
    if n_modes == 1:  # the single-mode cubic coefficient changes sign (docs/reference.md#natural-boundary-condition)
        assert cp.Y["Y9"] < 0 < cv.Y["Y9"]


def test_multimode_tensors_shapes_and_orthonormality():
    rom = ROM(presets.paper(), n_modes=4)
    c = rom.coefficients
    Y = c.Y
    assert Y["Y2"].shape == (4, 4) and Y["Y7"].shape == (4, 4, 4) and Y["Y9"].shape == (4, 4, 4, 4)
    beta = cantilever_beta(4)
    # phi_n'''' = beta_n^4 phi_n and orthonormal modes: Y2 = eta diag(beta^4); quadrature round-off
    np.testing.assert_allclose(c.Y2, rom.nd.eta * np.diag(beta**4), rtol=0, atol=1e-10 * c.Y2.max())
    # the first-mode entries are the single-mode model
    one = ROM(presets.paper()).coefficients
    for k in ("Y1", "Y3", "Y4", "Y11"):
        assert Y[k][0] == pytest.approx(one.Y[k], rel=1e-12)
    assert Y["Y9"][0, 0, 0, 0] == pytest.approx(one.Y["Y9"], rel=1e-12)


def test_quadrature_is_converged():
    p = presets.paper()
    for n in (1, 4):
        a = build_coefficients(p, n)
        b = build_coefficients(p, n, n_quad=2 * default_n_quad(n))
        for name in ("Y1", "Y3", "Y4", "Y56", "Y78s", "Y9s", "Y10", "Y11"):
            x, y = getattr(a, name), getattr(b, name)
            # doubling the Gauss points changes nothing beyond round-off
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-12 * np.abs(y).max(), err_msg=name)


def test_build_time_one_mode():
    p = presets.paper()
    build_coefficients(p)  # warm the mode-root cache
    t0 = time.perf_counter()
    for _ in range(20):
        build_coefficients(p)
    dt = (time.perf_counter() - t0) / 20
    assert dt < 0.05  # issue target: well under 50 ms (measured ~2 ms)


def test_dropped_constants_reported():
    c = ROM(presets.paper()).coefficients
    Y = c.Y
    assert c.K0_vdw == pytest.approx(Y["Y3"] * c.A + Y["Y4"] * c.A**3, rel=1e-14)
    assert c.K1 == pytest.approx(c.A * presets.paper().nondim.V_DC * Y["Y11"], rel=1e-14)
    s = c.summary()
    assert set(s) >= {"omega0", "alpha_q", "alpha_c", "F1", "F2", "F3", "K1", "K0_vdw", "Gamma"}


@pytest.mark.parametrize("kw, name", [
    (dict(n_modes=0), "n_modes"), (dict(n_modes=1.5), "n_modes"), (dict(n_modes=True), "n_modes"),
    (dict(formulation="strong"), "formulation"), (dict(n_quad=4), "n_quad"),
])
def test_rom_rejects_bad_arguments(kw, name):
    with pytest.raises(ValueError, match=name):
        ROM(presets.paper(), **kw)


def test_rom_rejects_non_params():
    with pytest.raises(ValueError, match="params"):
        ROM({"L": 1.0})


def test_unstable_linearisation_is_reported_not_hidden():
    """Beyond the divergence voltage omega0^2 < 0: reported, omega0 and Eq. 38/39/46 refuse with the
    value and the cause, and the stated divergence voltage is the single-mode closed form."""
    p = presets.paper(H=0.0, phi_dc=400.0)  # H = 0: K = Y2 = eta beta1^4, Gamma = -beta2 V int phi'^2
    rom = ROM(p, formulation="variational")
    c = rom.coefficients
    nd = p.nondim
    assert c.omega0_squared < 0 and not c.omega0_defined
    assert c.omega0_squared == pytest.approx(c.info["omega0_squared"], rel=0)
    phi = _naive_mode(cantilever_beta(1)[0])
    # Rayleigh quotient of one mode: V_cr = eta beta1^4 / (beta2 int phi'^2), phi = d sqrt(mu V/eps)
    V_cr = nd.eta * cantilever_beta(1)[0] ** 4 / (nd.beta2 * _q(lambda x: phi(x, 1) ** 2))
    phi_cr = p.d * np.sqrt(V_cr * p.mu / p.eps)
    assert 280.0 < phi_cr < 300.0  # above the exact Euler value ~278 V (Rayleigh-Ritz bound)
    note = c.info["note"]
    assert f"{phi_cr:.6g} V" in note and "divergence voltage" in note and "400 V" in note
    for call in (lambda: c.omega0, lambda: rom.backbone(1e-4), lambda: rom.free_vibration([0.0], 1e-4),
                 lambda: ROM(p.replace(phi_ac=1.0), formulation="variational").multiple_scales_response()):
        with pytest.raises(ValueError, match=r"omega0\^2 = \(K \+ Gamma\)/M = -"):
            call()
    s = c.summary()
    assert s["omega0"] is None and s["omega0_squared"] < 0 and s["note"] == note
    # just below / above the stated voltage the sign of omega0^2 flips (1e-6 relative bracket)
    below = ROM(p.replace(phi_dc=phi_cr * (1 - 1e-6)), formulation="variational").coefficients
    above = ROM(p.replace(phi_dc=phi_cr * (1 + 1e-6)), formulation="variational").coefficients
    assert below.omega0_defined and below.omega0 > 0 and not above.omega0_defined
    ok = ROM(presets.paper()).coefficients
    assert "note" not in ok.info and "note" not in ok.summary() and ok.summary()["omega0"] == ok.omega0


def test_jump_to_contact_linearisation_note():
    # Z below the single-mode jump distance: the tip-force gradient beats the stiffness (K < 0)
    c = ROM(presets.paper(Z=1.0e-9)).coefficients
    assert c.K < 0 and not c.omega0_defined and "stiffness K" in c.info["note"]
