"""Multiple scales: Eq. 38/39 (free), Eq. 46 (forced, corrected and as printed), slow flow, jumps."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from deafm import presets

from deafm_rom import ROM
from deafm_rom.multiple_scales import (backbone, free_vibration, frequency_response, jump_points,
                                       kappa, slow_flow, slow_flow_jacobian)

# a synthetic Eq. 45 (no parametric term) with a visibly nonlinear, multi-valued resonance
W0, AQ, AC, CB, F1 = 1.0, 0.3, 0.4, 0.01, 0.003


def test_fig5_backbone_paper_softening_variational_hardening():
    rom = ROM(presets.paper())
    c = rom.coefficients
    a = np.linspace(0, 2e-4, 5)
    om = rom.backbone(a)
    # Eq. 39 with the printed alphas: kappa = (9 alpha_c w0^2 - 10 alpha_q^2)/(24 w0^3)
    k_printed = (9 * -1.34858e8 * c.omega0**2 - 10 * 0.0441058**2) / (24 * c.omega0**3)
    # the shift omega - omega0 follows the printed alphas to their 1e-5 agreement (alpha_c dominates)
    np.testing.assert_allclose(om - c.omega0, k_printed * a**2, rtol=1e-5)
    assert np.all(np.diff(om) < 0)  # softening (Section 5)
    rv = ROM(presets.paper(), formulation="variational")
    assert rv.coefficients.alpha_c > 0 and np.all(np.diff(rv.backbone(a)) > 0)  # hardening


def test_free_vibration_initial_state():
    # Eq. 38 at t = 0, beta0 = 0: W = a0 - a0^2 alpha_q / (3 omega0^2), W' = 0
    t = np.array([0.0, 1e-7])
    x = free_vibration(t, 0.1, 0.0, W0, AQ, AC)
    assert x[0] == pytest.approx(0.1 - 0.01 * AQ / 3, rel=1e-14)
    # zero slope: the difference quotient is O(dt) = 1e-7 times W'' ~ 0.1
    assert abs(x[1] - x[0]) / 1e-7 < 1e-6
    # and the frequency is the backbone's: after one period of Eq. 39 the state repeats
    T = 2 * np.pi / backbone(0.1, W0, AQ, AC)
    assert free_vibration(np.array([T]), 0.1, 0.0, W0, AQ, AC)[0] == pytest.approx(x[0], rel=1e-12)


def test_curve_satisfies_eq46_both_forms():
    for printed in (False, True):
        fr = frequency_response(W0, AQ, AC, CB, F1, printed=printed, n=300)
        mu = CB if printed else CB / 2  # printed: C^2; corrected: (C/2)^2 (docs/reference.md#e5)
        ac = AQ if printed else AC  # printed: alpha_q in place of alpha_c (docs/reference.md#e4)
        k = (9 * ac * W0**2 - 10 * AQ**2) / (24 * W0**3)
        for s in fr.sigma:
            lhs = (mu**2 + (s - k * fr.a**2) ** 2) * fr.a**2
            np.testing.assert_allclose(lhs, (F1 / (2 * W0)) ** 2, rtol=1e-9)  # round-off in sqrt
        np.testing.assert_allclose(fr.Omega, W0 + fr.sigma, rtol=0, atol=1e-15)


def test_stability_and_jumps_from_the_slow_flow():
    fr = frequency_response(W0, AQ, AC, CB, F1, n=2000)
    k, mu, G = fr.kappa, fr.mu, fr.G
    assert len(fr.jumps) == 2  # hardening: two saddle-nodes on the bent-over upper branch
    for Om, a in fr.jumps:
        s = Om - W0
        # on the curve, and the slow-flow Jacobian is singular there (saddle-node), to round-off
        assert (mu**2 + (s - k * a * a) ** 2) * a * a == pytest.approx(G * G, rel=1e-12)
        gam = np.arctan2(mu * a / G, -(s - k * a * a) * a / G)
        np.testing.assert_allclose(slow_flow(a, gam, s, k, mu, G), 0.0, atol=1e-14)
        J = slow_flow_jacobian(a, gam, s, k, mu, G)
        assert abs(np.linalg.det(J)) < 1e-12 * np.abs(J).max() ** 2
    # each stable flag equals the sign of the exact slow-flow Jacobian determinant
    for b in range(2):
        for i in range(0, fr.a.size, 97):
            a, s = fr.a[i], fr.sigma[b, i]
            gam = np.arctan2(mu * a / G, -(s - k * a * a) * a / G)
            d = np.linalg.det(slow_flow_jacobian(a, gam, s, k, mu, G))
            if abs(d) > 1e-9 * mu * mu:
                assert fr.stable[b, i] == (d > 0)
    # the middle (unstable) branch lies between the jump frequencies
    assert not fr.stable.all() and fr.stable.any()
    lo, hi = sorted(o for o, _ in fr.jumps)
    unst = fr.Omega[~fr.stable]
    assert np.all(unst >= lo - 1e-12) and np.all(unst <= hi + 1e-12)


def test_jumps_undamped_closed_form():
    # mu = 0: one saddle-node, u^3 = G^2/(4 kappa^2), sigma = kappa u + G^2/(2 kappa u^2)
    k, G = -0.2, 1e-3
    (s, a), = jump_points(k, 0.0, G)
    u = (G * G / (4 * k * k)) ** (1 / 3)
    assert a * a == pytest.approx(u, rel=1e-14) and s == pytest.approx(k * u + G * G / (2 * k * u * u), rel=1e-14)


def _steady_amplitude(Om, a0, gamma0):
    """First-harmonic amplitude of the numerical steady state of the synthetic Eq. 45."""
    T = 2 * np.pi / Om

    def f(t, y):
        return [y[1], -CB * y[1] - W0**2 * y[0] - AQ * y[0] ** 2 - AC * y[0] ** 3 + F1 * np.cos(Om * t)]

    t_end = np.ceil(1000.0 / T) * T  # transient decays like exp(-C t/2): e^-5 from a start near it
    y0 = [a0 * np.cos(gamma0), a0 * Om * np.sin(gamma0)]  # W = a cos(Om t - gamma)
    with np.errstate(under="ignore"):  # scipy's nextafter(0) underflows harmlessly
        sol = solve_ivp(f, (0, t_end), y0, method="DOP853", rtol=1e-9, atol=1e-12, dense_output=True)
    tt = np.linspace(t_end - 10 * T, t_end, 2001)
    return abs(2 * np.trapezoid(sol.sol(tt)[0] * np.exp(-1j * Om * tt), tt) / (tt[-1] - tt[0]))


def test_slow_flow_against_numerical_steady_states():
    fr = frequency_response(W0, AQ, AC, CB, F1)
    k, mu, G = fr.kappa, fr.mu, fr.G
    for s in (-0.01, 0.0, 0.02):  # single-valued detunings
        g = lambda a: (mu**2 + (s - k * a * a) ** 2) * a * a - G * G  # noqa: E731
        a_ms = brentq(g, 1e-9, fr.info["a_max"])
        gam = np.arctan2(mu * a_ms / G, -(s - k * a_ms * a_ms) * a_ms / G)
        a_num = _steady_amplitude(W0 + s, a_ms, gam)
        # first-order multiple scales: relative error O(eps^2) with eps = alpha_q a / omega0^2 ~ 0.09
        # and O(alpha_c a^2) ~ 0.036 corrections to kappa; measured <= 1.2 %, bound 3 %
        assert a_num == pytest.approx(a_ms, rel=3e-2), s
        if s == 0.0:
            # Eq. 46 as printed (C^2, alpha_q in kappa) misses the same steady state by far more
            frp = frequency_response(W0, AQ, AC, CB, F1, printed=True)
            gp = lambda a: (frp.mu**2 + (s - frp.kappa * a * a) ** 2) * a * a - G * G  # noqa: E731
            a_pr = brentq(gp, 1e-9, frp.info["a_max"])
            assert abs(a_pr / a_num - 1) > 0.2  # measured 30 % (10x the corrected error bound)


def test_paper_forced_response_runs():
    rom = ROM(presets.paper(phi_ac=20.0, c=0.1))
    fr = rom.multiple_scales_response()
    assert fr.kappa < 0 and not fr.jumps  # softening; damping removes the jump (Fig. 6b)
    rom0 = ROM(presets.paper(phi_ac=20.0, c=0.0))
    fr0 = rom0.multiple_scales_response()
    assert len(fr0.jumps) == 1 and fr0.jumps[0][0] < rom0.coefficients.omega0  # Fig. 6a


@pytest.mark.parametrize("kw, name", [
    (dict(omega0=-1.0), "omega0"), (dict(omega0=float("nan")), "omega0"), (dict(C=-0.1), "C"),
    (dict(F1=0.0), "F1"), (dict(alpha_c=float("inf")), "alpha_c"), (dict(a=np.array([-1.0])), "a"),
])
def test_frequency_response_rejects_bad_input(kw, name):
    args = dict(omega0=W0, alpha_q=AQ, alpha_c=AC, C=CB, F1=F1)
    args.update(kw)
    with pytest.raises(ValueError, match=name):
        frequency_response(**args)
    with pytest.raises(ValueError, match="omega0"):
        kappa(0.0, 1.0, 1.0)
