"""The criteria of verification.references_labels (the stability-labels case) against closed forms
and against each other: each could be false if its derivation were."""

import math

import numpy as np
import pytest

from deafm import presets
from deafm_verify import references_labels as RL
from deafm_verify.references import ref42_fold


def test_tip_stiffness_is_3EI_over_L3_for_ref42():
    p = presets.ref42()  # mu = E / 52, ell = 0: 52 mu I = E I
    assert RL.tip_stiffness(p) == pytest.approx(3 * 170e9 * 3.57e-23 / p.L**3, rel=1e-12)


def test_fold_gap_agrees_with_the_nondimensional_closed_form():
    """Our dimensional D* and Z* = D* + F(D*)/k against references.ref42_fold (Eq. 18 groups)."""
    p = presets.ref42()
    nd = p.nondim
    Zs, Ds = (v * p.L for v in ref42_fold(nd.eta, nd.eta3))
    D = RL.exact_fold_gap(p)
    assert D == pytest.approx(Ds, rel=1e-12)
    assert float(RL.exact_Z(p, D)) == pytest.approx(Zs, rel=1e-12)
    assert abs(float(RL.exact_dZdD(p, D))) < 1e-12
    assert RL.exact_dZdD(p, 1.01 * D) > 0 > RL.exact_dZdD(p, 0.99 * D)


def test_dmt_law_is_continuous_with_a_slope_jump_at_a0():
    p = presets.paper(stretching=False, phi_dc=0.0, force_law="dmt", E_star=1e9)
    a0, HR = p.a0, p.H * p.R
    lo, hi = a0 * (1 - 1e-12), a0 * (1 + 1e-12)
    assert float(RL.tip_force(p, lo)) == pytest.approx(float(RL.tip_force(p, hi)), rel=1e-9)
    assert float(RL.tip_force(p, hi, 1)) == pytest.approx(-HR / (3 * a0**3), rel=1e-9)
    assert abs(float(RL.tip_force(p, lo, 1))) < 1e-6 * HR / a0**3
    # the derivative is the derivative of the force (central difference inside contact)
    D, h = 0.5 * a0, 1e-6 * a0
    fd = (RL.tip_force(p, D + h) - RL.tip_force(p, D - h)) / (2 * h)
    assert float(RL.tip_force(p, D, 1)) == pytest.approx(float(fd), rel=1e-6)
    assert RL.exact_beam_applies(p) and not RL.exact_beam_applies(presets.paper())


def test_slope_criterion_on_a_closed_form_curve():
    p = presets.ref42()
    Ds = RL.exact_fold_gap(p)
    D = np.linspace(3 * Ds, 0.6 * Ds, 41)  # continuation order: the gap shrinks through the fold
    st, known = RL.curve_slope_stability(RL.exact_Z(p, D), D)
    assert known[1:-1].sum() >= 37 and not known[0] and not known[-1]
    np.testing.assert_array_equal(st[known], (D > Ds)[known])


def test_fd_jacobian_and_stability_margin():
    A = np.array([[2.0, 1.0], [0.5, 3.0]])
    r = lambda u: A @ u + 0.1 * u**3
    u = np.array([0.3, -0.2])
    J = RL.fd_jacobian(r, u)
    np.testing.assert_allclose(J, A + np.diag(0.3 * u**2), rtol=1e-9)
    assert RL.fd_stable(J)[0] and not RL.fd_stable(-J)[0]


def _cartesian_flow(x, sigma, kap, mu, G):
    p, q = x
    s = sigma - kap * (p * p + q * q)
    return np.array([-mu * p - s * q, -mu * q + s * p + G])


@pytest.mark.parametrize("printed", [False, True])
def test_eq46_points_are_fixed_points_and_det_matches_differences(printed):
    co = dict(omega0=1.0, alpha_q=0.3, alpha_c=0.4, C=0.04, F1=0.1)
    kap = RL.eq46_kappa(co["omega0"], co["alpha_q"], co["alpha_c"], printed)
    mu, G = (co["C"] if printed else co["C"] / 2), co["F1"] / 2
    a = np.array([0.3, 0.6, 0.95]) * (G / mu)
    sig = RL.eq46_sigma(a, **co, printed=printed)
    tr, det = RL.eq46_slow_jacobian(a, sig, **co, printed=printed)
    for b in (0, 1):
        for j in range(a.size):
            s = sig[b, j] - kap * a[j] ** 2
            x = np.array([-G * s, G * mu]) / (mu * mu + s * s)
            assert np.hypot(*x) == pytest.approx(a[j], rel=1e-12)
            assert np.max(np.abs(_cartesian_flow(x, sig[b, j], kap, mu, G))) < 1e-14
            J = RL.fd_jacobian(lambda y: _cartesian_flow(y, sig[b, j], kap, mu, G), x)
            assert np.trace(J) == pytest.approx(tr[b, j], abs=1e-8)
            assert np.linalg.det(J) == pytest.approx(det[b, j], rel=1e-6, abs=1e-9)


def test_eq46_jumps_are_vertical_tangents_with_zero_det():
    co = dict(omega0=1.0, alpha_q=0.3, alpha_c=0.4, C=0.04, F1=0.1)
    jumps = RL.eq46_jumps(**co)
    assert len(jumps) == 2
    for s, a in jumps:
        b = int(np.argmin(np.abs(RL.eq46_sigma([a], **co)[:, 0] - s)))

        def slope(x, h=1e-7):
            return (RL.eq46_sigma([x * (1 + h)], **co)[b, 0] - RL.eq46_sigma([x * (1 - h)], **co)[b, 0]) / (2 * h * x)

        assert abs(slope(a)) < 1e-4 * min(abs(slope(0.98 * a)), abs(slope(1.02 * a)))  # d sigma / da = 0
        _, det = RL.eq46_slow_jacobian(a, s, **co)
        assert abs(det) < 1e-9 * (co["C"] / 2) ** 2 * 1e3  # the saddle-node: det = 0


def test_eq45_system_tangents_are_derivatives_of_its_residual():
    s = RL.Eq45System(1.0, 0.04, 0.1, 0.5, 0.03, 0.3, Omega=1.1)
    u, v, w, t = np.array([0.2]), np.array([-0.1]), np.array([0.05]), 0.7
    K, C, M = s.tangents(u, v, w, t)
    np.testing.assert_allclose(K, RL.fd_jacobian(lambda x: s.residual(x, v, w, t), u), rtol=1e-8)
    np.testing.assert_allclose(C, RL.fd_jacobian(lambda x: s.residual(u, x, w, t), v), rtol=1e-8)
    np.testing.assert_allclose(M, RL.fd_jacobian(lambda x: s.residual(u, v, x, t), w), rtol=1e-8)
    assert s.at(Omega=2.0).Omega == 2.0 and s.at(F23=0.1).F23 == 0.1 and s.gap(u) == s.Z - 0.2


def test_shooting_of_a_linear_oscillator_has_the_closed_form_multipliers():
    """W'' + C W' + omega0^2 W = F1 cos(Omega t): mu = exp((-C/2 +- i omega_d) T)."""
    co = dict(omega0=1.3, C=0.05, alpha_q=0.0, alpha_c=0.0, F1=0.01, F23=0.0)
    Om = np.array([0.9, 1.7])
    Y, mu, r = RL.eq45_shoot_many(co, Om, np.zeros((2, 2)), 1, steps=400)
    wd = math.sqrt(co["omega0"] ** 2 - co["C"] ** 2 / 4)
    for j, O in enumerate(Om):
        T = 2 * math.pi / O
        ref = np.exp((-co["C"] / 2 + 1j * wd) * T)
        # RK4 at 400 steps: ~(2 pi / 400)^4 omega0^4 T
        assert np.min(np.abs(mu[j] - ref)) < 1e-7 and np.min(np.abs(mu[j] - ref.conjugate())) < 1e-7
        # the steady state amplitude of the linear response
        X = co["F1"] / math.hypot(co["omega0"] ** 2 - O**2, co["C"] * O)
        assert math.hypot(Y[j, 0], Y[j, 1] / O) == pytest.approx(X, rel=1e-6)
    assert r.max() < 1e-10


def test_vectorised_shooting_agrees_with_dop853_on_a_duffing_orbit():
    co = dict(omega0=1.0, C=0.04, alpha_q=0.1, alpha_c=0.5, F1=0.03, F23=0.1)
    Y, mu2, r2 = RL.eq45_shoot_many(co, [0.8], [[0.0, 0.0]], 1, steps=400)
    y1, mu1, r1 = RL.eq45_shoot(co, 0.8, 1.001 * Y[0])  # DOP853 from a nearby start
    assert r1 < 1e-9 and r2[0] < 1e-9
    np.testing.assert_allclose(Y[0], y1, atol=1e-8)
    np.testing.assert_allclose(np.sort(np.abs(mu2[0])), np.sort(np.abs(mu1)), atol=1e-6)  # RK4 at 400 steps
    # Liouville: det of the monodromy is exp(-C T)
    assert abs(np.prod(mu1) - math.exp(-co["C"] * 2 * math.pi / 0.8)) < 1e-9
    assert abs(y1[0]) > 0.03  # a non-trivial orbit (F1 / (omega0^2 - Omega^2) ~ 0.08)


def test_fd_monodromy_of_a_damped_linear_oscillator():
    om0, C, Om = 1.2, 0.1, 0.8

    def residual_batch(U, Ut, Utt, t):
        return Utt + C * Ut + om0**2 * U

    x = np.array([0.0, 0.1, 0.0])  # H = 1, n = 1: any orbit; the equation is linear
    mu = RL.fd_monodromy(residual_batch, 1, x, 1, Om, steps=512)
    T = 2 * math.pi / Om
    ref = np.exp((-C / 2 + 1j * math.sqrt(om0**2 - C**2 / 4)) * T)
    assert np.min(np.abs(mu - ref)) < 1e-7 and np.min(np.abs(mu - ref.conjugate())) < 1e-7


def test_crossing_kind_and_turns():
    inside, out = np.array([0.5, -0.9]), np.array([0.5, -1.1])
    assert RL.crossing_kind_of(inside, out) == "period-doubling"
    assert RL.crossing_kind_of(np.array([1.1, 0.3]), np.array([0.9, 0.3])) == "fold/branch-point"
    assert RL.crossing_kind_of(np.array([1.01 * np.exp(1j), 1.01 * np.exp(-1j)]),
                               np.array([0.99 * np.exp(1j), 0.99 * np.exp(-1j)])) == "neimark-sacker"
    assert RL.crossing_kind_of(inside, inside) is None
    v = np.array([0.0, 1.0, 2.0, 1.5, 1.0])
    assert RL.turns_between(v, 1) is True and RL.turns_between(v, 3) is None
    assert RL.turns_between(np.arange(5.0), 1) is False and RL.turns_between(v, 0) is None


def _fake_branch(values, mx, labels):
    """A branch-like object: values, stable from the moduli ``mx`` (one real multiplier per point,
    negative: period doublings), and labels [(kind, index, value)]."""
    from types import SimpleNamespace

    from deafm.periodic.results import Bifurcation

    bifs = [Bifurcation(k, v, 1.0, v, -1 + 0j, i) for k, i, v in labels]
    return (SimpleNamespace(values=np.asarray(values, float), stable=np.asarray(mx) < 1, bifurcations=bifs),
            [np.array([-m, 0.1]) for m in mx])


def test_label_check_sees_a_shifted_index_and_a_missing_label():
    from deafm_verify.cases.stability_labels import _flag_check, _label_check

    v = np.linspace(1.8, 2.2, 9)
    mx = np.array([0.9, 0.95, 0.99, 1.05, 1.1, 1.05, 0.99, 0.95, 0.9])  # crossings in (2, 3) and (5, 6)
    labels = [("period-doubling", 2, 0.5 * (v[2] + v[3])), ("period-doubling", 5, 0.5 * (v[5] + v[6]))]
    br, mus = _fake_branch(v, mx, labels)
    assert _label_check(br, mus) == [] and _flag_check(br, mus)[0] == 0
    br, mus = _fake_branch(v, mx, [("period-doubling", 3, labels[0][2]), labels[1]])
    assert any("index 3" in m for m in _label_check(br, mus))
    br, mus = _fake_branch(v, mx, labels[:1])
    assert any("unlabelled crossing" in m for m in _label_check(br, mus))
    br.stable[4] = True  # one flag flipped
    assert _flag_check(br, mus)[:1] == (1,) and _flag_check(br, mus)[2] == [4]


def test_static_fold_bracket_sees_a_flipped_flag():
    from types import SimpleNamespace

    from deafm_verify.cases.stability_labels import _fold_bracket, _fold_indices

    p = presets.ref42()
    Ds = RL.exact_fold_gap(p)
    D = np.linspace(3 * Ds, 0.6 * Ds, 41)
    Z = RL.exact_Z(p, D)
    sc = SimpleNamespace(Z=Z, delta=D, stable=D > Ds, folds=[(float(RL.exact_Z(p, Ds)), Ds)],
                         info={"fold_kinds": ["smooth"], "kinks": []})
    (i,) = _fold_indices(sc)
    assert D[i] > Ds > D[i + 1] and _fold_bracket(sc, i, Ds) == []
    sc.stable[i + 1] = True
    assert any("flag does not change" in m for m in _fold_bracket(sc, i, Ds))
