"""Mode shapes (paper sign), the lifting function g of Eq. 23-24, and the force laws."""

import numpy as np
import pytest

from deafm import model, presets
from deafm.shapes import Modes, cantilever_beta, gauss_legendre, lifting_function

# Clamped-free eigenvalues, Blevins "Formulas for natural frequency and mode shape", Table 8-1
TABULATED = [1.87510407, 4.69409113, 7.85475744, 10.99554073, 14.13716839]


def test_roots_match_tables_and_asymptotics():
    b = cantilever_beta(40)
    np.testing.assert_allclose(b[:5], TABULATED, atol=5e-9)  # tables give 8 decimals
    n = np.arange(1, 41)
    # b_n -> (2n - 1) pi / 2 exponentially fast (error ~ 2 e^{-b_n}); at n >= 10 below 1e-12
    assert np.all(np.abs(b[9:] - (2 * n[9:] - 1) * np.pi / 2) < 1e-12)
    # cos b cosh b = -1 written as cos b + sech b = 0 (well conditioned; round-off of b ~ 1e-15)
    assert np.all(np.abs(np.cos(b) + 1 / np.cosh(b)) < 1e-13)


def test_paper_sign_and_tip_value():
    m = Modes(30)
    # docs/reference.md#mode-shapes: phi_1(1) = -2; for the normalised cantilever mode |phi_n(1)| = 2 exactly, alternating sign
    np.testing.assert_allclose(m.tip(), -2.0 * (-1.0) ** np.arange(30), atol=1e-9)


def test_orthonormal_and_boundary_conditions_high_modes():
    m = Modes(60)
    x, w = gauss_legendre(400)
    P = m(x)
    gram = (P * w) @ P.T
    np.testing.assert_allclose(gram, np.eye(60), atol=1e-10)
    scale = m.beta  # derivative k carries beta^k: compare relative to it
    np.testing.assert_allclose(m(np.array([0.0]), 0)[:, 0], 0.0, atol=1e-12)
    np.testing.assert_allclose(m(np.array([0.0]), 1)[:, 0] / scale, 0.0, atol=1e-12)
    np.testing.assert_allclose(m.tip(2) / scale**2, 0.0, atol=1e-10)
    np.testing.assert_allclose(m.tip(3) / scale**3, 0.0, atol=1e-10)


def test_derivatives_are_consistent_and_satisfy_the_beam_equation():
    m = Modes(6)
    x = np.linspace(0.05, 0.95, 7)
    h = 1e-5
    for k in range(4):  # central differences, error ~ h^2 beta^{k+3} / 6 (relative 1e-7 at n = 6)
        fd = (m(x + h, k) - m(x - h, k)) / (2 * h)
        err = np.max(np.abs(fd - m(x, k + 1)), axis=1) / m.beta ** (k + 1)
        assert np.all(err < 1e-6), (k, err)
    err4 = np.max(np.abs(m(x, 4) - m.beta[:, None] ** 4 * m(x, 0)), axis=1) / m.beta**4
    assert np.all(err4 < 1e-10), err4


def test_lifting_function_eq24():
    assert lifting_function(0.0) == 0 and lifting_function(0.0, 1) == 0
    assert all(abs(lifting_function(1.0, k)) < 1e-15 for k in (0, 1, 2))
    assert lifting_function(1.0, 3) == pytest.approx(1.0, abs=1e-14)
    with pytest.raises(ValueError, match="derivative order"):
        lifting_function(0.5, -1)


def test_force_laws_and_contact_guard():
    nd = presets.paper().nondim
    w1 = 0.3 * nd.Z
    assert model.tip_force(nd, w1) == pytest.approx(nd.eta3 / (0.7 * nd.Z) ** 2, rel=1e-14)
    # force = - d(potential)/d(w1) by central difference (relative error ~ (h/gap)^2 = 1e-8)
    h = 1e-4 * nd.Z
    dU = (model.tip_potential(nd, w1 + h) - model.tip_potential(nd, w1 - h)) / (2 * h)
    assert -dU == pytest.approx(model.tip_force(nd, w1), rel=1e-7)
    df = (model.tip_force(nd, w1 + h) - model.tip_force(nd, w1 - h)) / (2 * h)
    assert model.tip_force_derivative(nd, w1) == pytest.approx(df, rel=1e-7)
    assert model.lift_f(nd, w1) == pytest.approx(-model.tip_force(nd, w1) / nd.eta, rel=1e-14)
    with pytest.raises(ValueError, match="gap must be > 0"):
        model.tip_force(nd, nd.Z)
