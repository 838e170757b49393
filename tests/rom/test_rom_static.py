"""Static equilibrium, linearised frequencies and the Section 7 Delta(Z) curve."""

import numpy as np
import pytest
import scipy.linalg

from deafm import presets

from deafm_rom import ROM
from deafm.shapes import cantilever_beta


def test_equilibrium_newton_converges_quadratically():
    # close to the jump-to-contact fold Newton needs several iterations, so the rate is visible
    rom = ROM(presets.ref42(Z=1.40e-9), n_modes=2)
    eq = rom.equilibrium()
    R, _ = rom.static_residual(eq.u)
    assert np.max(np.abs(R)) < 1e-12 * np.max(np.abs(rom.coefficients.Y2 @ eq.u))
    e = np.array(eq.info["step_norms"]) / np.max(np.abs(eq.u))
    assert eq.info["iterations"] >= 4
    # quadratic: e_{k+1} <= C e_k^2 once in the asymptotic range (e_k < 0.1, e_{k+1} above the
    # rounding floor 1e-13). Measured steps 0.91, 8.7e-2, 1.3e-3, 2.8e-7, 1.5e-14: ratios 0.17, 0.18.
    # C = 10 is generous for an O(1) scaled problem; a linearly converging Newton (inexact
    # Jacobian) gives e_{k+1}/e_k^2 ~ 1/e_k and fails it. At least two pairs must be checked.
    pairs = [(a, b) for a, b in zip(e[:-1], e[1:]) if a < 0.1 and b > 1e-13]
    assert len(pairs) >= 2 and all(b <= 10 * a * a for a, b in pairs)
    # observed order log(e_{k+1}/e_k) / log(e_k/e_{k-1}) of the last asymptotic triple: 1.99
    (a, b), (_, c) = pairs[-2], pairs[-1]
    assert 1.8 < np.log(c / b) / np.log(b / a) < 2.3
    assert eq.stable and eq.gap > 0


def test_frequencies_bare_beam():
    # no tip force (H = 0) and no voltage: omega_n = sqrt(eta) beta_n^2 for every mode
    rom = ROM(presets.paper(H=0.0, phi_dc=0.0), n_modes=4)
    om = rom.frequencies(4)
    expected = np.sqrt(rom.nd.eta) * cantilever_beta(4) ** 2
    np.testing.assert_allclose(om, expected, rtol=1e-10)  # quadrature round-off in Y2


def test_single_mode_frequency_is_omega0():
    rom = ROM(presets.paper())
    om = rom.frequencies(1)
    # omega0 linearises the Taylor model at W = 0, frequencies() the exact model at W* = -2.5e-9:
    # they differ at O(alpha_q W*/omega0^2) ~ 1e-13 plus the f-Taylor remainder ~1e-12
    assert om[0] == pytest.approx(rom.coefficients.omega0, rel=1e-9)


def _critical_V(rom_factory, unstable, lo, hi):
    """V (nondimensional) where the undeflected beam first becomes unstable, by bisection."""
    def g(V):
        return 1.0 if unstable(rom_factory(V)) else -1.0
    while hi - lo > 1e-5 * hi:  # far below the 0.5 % the Beck check needs
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if g(mid) > 0 else (mid, hi)
    return 0.5 * (lo + hi)


def _phi_for_V(p, V):
    return p.d * np.sqrt(V * p.mu / p.eps)


def test_voltage_is_euler_load_in_variational_and_beck_load_in_paper_formulation():
    """docs/reference.md#natural-boundary-condition: with H = 0 the voltage is an axial compressive end load P = beta2 V. Variational
    (conservative) -> divergence at P/eta = pi^2/4; paper (tangential follower, Beck's column) ->
    flutter at P/eta = 20.05 (Beck 1952; Ziegler, Principles of Structural Stability)."""
    p0 = presets.paper(H=0.0)
    nd = p0.nondim
    to_V = nd.beta2 / nd.eta

    def make(form, n):
        return lambda V: ROM(p0.replace(phi_dc=_phi_for_V(p0, V)), n, form)

    def flutter(rom):
        return np.iscomplexobj(rom.frequencies(about=np.zeros(rom.n_modes)))

    ns = np.array([2, 4, 8, 16])
    errs = []
    for n in ns:  # divergence: smallest P/eta with det(Y2 + V Y10) = 0 (generalised eigenproblem)
        c = ROM(p0, n, "variational").coefficients
        mu = scipy.linalg.eigvals(c.Y2, -c.Y10) * to_V
        errs.append(min(mu.real[mu.real > 0]) / (np.pi**2 / 4) - 1)
    errs = np.array(errs)
    # Rayleigh-Ritz converges from above; measured 5.8e-3, 9.4e-4, 1.3e-4, 1.6e-5: slope -2.85
    assert np.all(errs > 0) and np.all(np.diff(errs) < 0)
    slope = np.polyfit(np.log(ns), np.log(errs), 1)[0]
    assert -3.3 < slope < -2.5
    Vb = _critical_V(make("paper", 6), flutter, 10.0 / to_V, 30.0 / to_V)
    # 6 clamped-free modes give Beck's load to better than 0.5 % (literature value 20.05)
    assert Vb * to_V == pytest.approx(20.05, rel=5e-3)


def test_static_curve_single_mode_closed_forms():
    """ref42, one mode: Y2 W + Y3 f(W) = 0 gives Z = Delta + c1/Delta^2 exactly (parametric in
    Delta), c1 = -phi1(1) Y3 k / Y2, k = -eta3/eta; the exact Euler-Bernoulli curve is
    Z = Delta + eta3/(3 eta Delta^2), fold at Delta* = (2 eta3/(3 eta))^(1/3), Z* = 1.5 Delta*."""
    rom = ROM(presets.ref42())
    nd, L = rom.nd, rom.params.L
    c = rom.coefficients
    curve = rom.static_curve(np.linspace(0.3e-9, 20e-9, 40))
    k = -nd.eta3 / nd.eta
    c1 = -c.phi_tip[0] * c.Y["Y3"] * k / c.Y["Y2"] * L**3  # m^3
    d = curve.delta
    # every traced point satisfies the parametric closed form: corrector tolerance 1e-12
    np.testing.assert_allclose(curve.Z, d + c1 / d**2, rtol=1e-10)
    assert len(curve.folds) == 1
    Zf, df = curve.folds[0]
    d_star = (2 * c1) ** (1 / 3)
    assert df == pytest.approx(d_star, rel=1e-8)  # fold located to solver precision
    assert Zf == pytest.approx(1.5 * d_star, rel=1e-12)  # Z is stationary at the fold
    # stable branch (far from the sample) before the fold, unstable after it, ends at contact
    i = int(np.argmin(np.abs(curve.Z - Zf) + np.abs(d - df)))
    assert curve.stable[: max(i - 1, 1)].all() and not curve.stable[i + 2:].any()
    assert curve.info["reason"] == "stop" and d[-1] < 0.5e-9
    # single-mode error against exact beam theory: 1.3 % in Delta* (c1 is 3.9 % too small)
    d_exact = (2 * nd.eta3 / (3 * nd.eta)) ** (1 / 3) * L
    assert 0.005 < abs(df / d_exact - 1) < 0.02


def test_static_fold_converges_with_modes():
    """Fold Delta*_n = (2 c_n)^(1/3), c_n = (p . Y2^-1 Y3) eta3/eta, against the exact Delta*."""
    p = presets.ref42()
    nd = p.nondim
    d_exact = (2 * nd.eta3 / (3 * nd.eta)) ** (1 / 3)
    ns = np.array([2, 4, 8, 16])
    errs = []
    for n in ns:
        c = ROM(p, n).coefficients
        cn = (c.phi_tip @ np.linalg.solve(c.Y2, c.Y3)) * nd.eta3 / nd.eta
        errs.append(abs((2 * cn) ** (1 / 3) / d_exact - 1))
    errs = np.array(errs)
    assert np.all(np.diff(errs) < 0)
    slope = np.polyfit(np.log(ns), np.log(errs), 1)[0]
    # the neglected modal terms decay like beta_m^-5 with alternating sign, so the error of the
    # truncated sum falls like n^-5 asymptotically (n^-4 pre-asymptotically): measured -4.6
    assert -5.5 < slope < -3.5
    # and continuation with 4 modes finds that same fold
    curve = ROM(p, 4).static_curve(np.linspace(0.5e-9, 5e-9, 10))
    c = ROM(p, 4).coefficients
    c4 = (c.phi_tip @ np.linalg.solve(c.Y2, c.Y3)) * nd.eta3 / nd.eta
    assert curve.folds[0][1] == pytest.approx((2 * c4) ** (1 / 3) * p.L, rel=1e-8)
    # with 4 modes the stability flag needs every squared frequency positive: stable iff Delta >
    # Delta* (one mode leaves the others stiff, so "any" would flag the unstable branch stable)
    d4 = curve.folds[0][1]
    far = np.abs(curve.delta / d4 - 1) > 1e-6
    assert (curve.delta < d4).any() and np.array_equal(curve.stable[far], (curve.delta > d4)[far])


def test_static_curve_paper_preset_has_a_fold():
    rom = ROM(presets.paper())
    curve = rom.static_curve(np.array([1e-9, 60e-9]))
    assert len(curve.folds) == 1 and curve.stable[0]
    Zf, df = curve.folds[0]
    assert 1e-9 < Zf < 60e-9 and 0 < df < Zf
    # the fold is a singular point of the exact static tangent K_t (one mode: a scalar), an
    # independent property of what continuation located by the sign change of dZ/ds
    W = curve.info["folds_W"][0]
    R, K = rom.static_residual(W, Z=Zf / rom.params.L)
    Y2 = rom.coefficients.Y2[0, 0]
    assert abs(R[0]) < 1e-10 * Y2 * abs(W[0])  # equilibrium to corrector precision
    # measured 4e-16: for one mode the Z-component of the tangent that Brent zeroes is proportional
    # to K_t itself; 1e-10 leaves room for the corrector tolerance (a fold off by a step gives ~1e-2)
    assert abs(K[0, 0]) < 1e-10 * Y2
    # and the stability flag flips there
    i = int(np.argmin(np.abs(curve.Z - Zf) + np.abs(curve.delta - df)))
    assert curve.stable[max(i - 2, 0)] and not curve.stable[min(i + 2, curve.Z.size - 1)]


@pytest.mark.parametrize("Z", [[1e-9], [1e-9, float("nan")], [-1e-9, 1e-9], [2e-9, 2e-9]])
def test_static_curve_rejects_bad_Z(Z):
    with pytest.raises(ValueError, match="Z"):
        ROM(presets.ref42()).static_curve(np.array(Z))


def test_frequencies_rejects_bad_k():
    rom = ROM(presets.paper(), 2)
    for k in (0, 3, 1.5, True):
        with pytest.raises(ValueError, match="k"):
            rom.frequencies(k)
    with pytest.raises(ValueError, match="guess"):
        rom.equilibrium(np.zeros(3))
