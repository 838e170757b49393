"""The independent references themselves, against classical printed values and other closed forms."""

import math

import numpy as np
import pytest
from scipy.special import ellipk

from deafm_verify import references as R

# cos b cosh b = -1, classical roots (Blevins, Formulas for Natural Frequency and Mode Shape, Table 8-1)
BETA = np.array([1.87510407, 4.69409113, 7.85475744, 10.99554073])


def test_bare_beam_frequencies_are_the_classical_ones():
    eta = 133.7988
    for form in R.FORMULATIONS:  # P = k = 0: both formulations are the plain cantilever
        om = R.beam_frequencies(4, 0.0, eta, 0.0, form)
        # the printed roots have 9 significant digits
        np.testing.assert_allclose(om / math.sqrt(eta), BETA**2, rtol=2e-8)


def test_critical_loads():
    # Euler: cos(sqrt(P/eta)) = 0 (closed form); Beck: printed 20.05 (4 digits)
    assert R.euler_critical_load(1.0) == pytest.approx(math.pi**2 / 4, rel=1e-12)
    P_f, om_f = R.beck_flutter_load(1.0)
    assert P_f == pytest.approx(R.BECK_PRINTED, rel=2.5e-4)
    # the first two eigenvalues exist just below the flutter load and not just above it
    assert len(R.beam_frequencies(2, 0.999 * P_f, 1.0)) == 2
    with pytest.raises(ValueError, match="complex"):
        R.beam_frequencies(1, 1.001 * P_f, 1.0)
    # past Euler's load the conservative beam has a negative eigenvalue (divergence)
    assert R.beam_frequencies(1, 1.05 * math.pi**2 / 4, 1.0, 0.0, "variational")[0] < 0


def test_determinant_is_real_analytic():
    # at a root the complex-step derivative equals a central difference (D is analytic in lam; its
    # normalisation by |T|^2 is not, but it multiplies D, which vanishes there)
    lam, h = R.beam_frequencies(1, 3.0, 1.0)[0] ** 2, 1e-20
    d_cs = R.characteristic_determinant(complex(lam, h), 3.0, 1.0).imag / h
    d_fd = (R.characteristic_determinant(lam + 1e-4, 3.0, 1.0) - R.characteristic_determinant(lam - 1e-4, 3.0, 1.0)) / 2e-4
    assert d_cs == pytest.approx(d_fd, rel=1e-6)  # central-difference truncation ~1e-8


def test_tip_spring_lowers_the_frequency_like_rayleigh():
    # a negative tip spring k shifts omega1^2 by -k phi1(1)^2 / (int phi1^2) to first order = -4 k
    eta, k = 1.0, 1e-3
    om0 = R.beam_frequencies(1, 0.0, eta)[0]
    om1 = R.beam_frequencies(1, 0.0, eta, k)[0]
    assert om1**2 - om0**2 == pytest.approx(-4.0 * k, rel=1e-3)  # second-order term O(k^2)


def test_static_tip_and_ref42_fold():
    assert R.static_tip_deflection(1.0, 0.0, 2.0) == pytest.approx(1.0 / 6.0, rel=1e-13)
    assert R.cantilever_tip_deflection(1.0, 2.0) == pytest.approx(1.0 / 6.0, rel=1e-15)
    eta, eta3 = 52.0, 3e-9
    Zs, Ds = R.ref42_fold(eta, eta3)
    d = np.linspace(0.5 * Ds, 2 * Ds, 2001)
    Z = R.ref42_Z(d, eta, eta3)
    assert Z.min() == pytest.approx(Zs, rel=1e-6)  # grid minimum of a quadratic well: O(h^2)
    assert d[np.argmin(Z)] == pytest.approx(Ds, rel=1e-3)


def test_cubic_oscillator_against_the_elliptic_integral():
    # pure Duffing W'' + W + eps W^3 = 0 from rest at A: omega = pi sqrt(1 + eps A^2) / (2 K(m)),
    # m = eps A^2 / (2 (1 + eps A^2)) (Nayfeh & Mook 1979, Sec. 2.1)
    for eps, A in ((0.1, 1.0), (1.0, 0.7)):
        m = eps * A * A / (2 * (1 + eps * A * A))
        exact = math.pi * math.sqrt(1 + eps * A * A) / (2 * ellipk(m))
        assert R.cubic_oscillator_frequency(1.0, 0.0, eps, A) == pytest.approx(exact, rel=1e-13)
    # Lindstedt's second-order backbone is accurate to O(a^4)
    a = 1e-2
    assert R.lindstedt_backbone(1.0, 0.0, 0.1, a) == pytest.approx(
        R.cubic_oscillator_frequency(1.0, 0.0, 0.1, a), abs=1e-8)
    with pytest.raises(ValueError, match="well|bounded|barrier"):
        R.cubic_oscillator_frequency(1.0, 0.0, -1.0, 2.0)  # beyond the softening barrier


def test_bad_input():
    with pytest.raises(ValueError, match="formulation"):
        R.characteristic_determinant(1.0, 0.0, 1.0, 0.0, "printed")
    with pytest.raises(ValueError, match="n must be"):
        R.beam_frequencies(0, 0.0, 1.0)


def test_trapezoidal_frequency_against_the_stepped_oscillator():
    # step x'' = -omega^2 x with the trapezoidal rule (Newmark average acceleration) and measure the
    # rotation per step from the eigenvalues of the one-step matrix, built numerically
    omega, dt = 41.0, 2 * math.pi / 41.0 / 100
    A = np.array([[0.0, 1.0], [-omega**2, 0.0]])
    M = np.linalg.solve(np.eye(2) - dt / 2 * A, np.eye(2) + dt / 2 * A)
    lam = np.linalg.eigvals(M)
    assert np.abs(lam) == pytest.approx(1.0, abs=1e-13)  # no numerical damping
    om_h = abs(np.angle(lam[0])) / dt
    assert R.trapezoidal_frequency(omega, dt) == pytest.approx(om_h, rel=1e-13)
    # the leading term of the period error: -(omega dt)^2 / 12; the next, +(omega dt)^4 / 80, is
    # 0.15 (omega dt)^2 = 6e-4 of it here
    assert R.trapezoidal_frequency(omega, dt) / omega - 1 == pytest.approx(-(omega * dt) ** 2 / 12, rel=1e-3)
    with pytest.raises(ValueError, match="dt"):
        R.trapezoidal_frequency(omega, 0.0)


def test_base_excited_tip_quasi_static_limits():
    eta = 1.3
    # no tip spring, no load, c = 0: the slow base acceleration is a uniform load Omega^2 Y, whose
    # cantilever tip deflection is q / (8 eta) (Euler-Bernoulli, clamped-free)
    Om = 1e-3
    for form in R.FORMULATIONS:
        assert R.base_excited_tip(Om, 0.0, eta, 0.0, 0.0, form).real == pytest.approx(Om**2 / (8 * eta), rel=1e-6)
    # with the tip spring the holder's displacement loads the tip: F = k (w(1) + Y) and
    # w(1) = F / (3 eta), so w(1) / Y -> k / (3 eta - k) as Omega -> 0
    k = 0.4
    T = R.base_excited_tip(1e-5, 0.0, eta, 0.0, k)
    assert T.real == pytest.approx(k / (3 * eta - k), rel=1e-8) and abs(T.imag) < 1e-12


@pytest.mark.parametrize("form", R.FORMULATIONS)
def test_base_excited_tip_resonates_at_the_beam_frequency(form):
    # light damping: |W(1)| peaks at the first eigenfrequency of the loaded beam with the tip spring
    # (the characteristic determinant, another derivation) to O(c^2), with the phase lag 90 degrees
    from scipy.optimize import minimize_scalar

    eta, P, k, c = 1.0, 0.8, 0.3, 1e-4
    om1 = R.beam_frequencies(1, P, eta, k, form)[0]
    r = minimize_scalar(lambda w: -abs(R.base_excited_tip(w, P, eta, c, k, form)),
                        bracket=(om1 - 1e-3, om1, om1 + 1e-3), tol=1e-12)
    assert r.x == pytest.approx(om1, rel=1e-7)
    assert abs(np.angle(R.base_excited_tip(om1, P, eta, c, k, form))) == pytest.approx(math.pi / 2, abs=1e-3)
    with pytest.raises(ValueError, match="Omega"):
        R.base_excited_tip(-1.0, P, eta, c, k, form)
