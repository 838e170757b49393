"""Issue 11, ROM side: base excitation (docs/reference.md#base-excitation), the DMT law
(#tip-sample-laws), the Z ramp and the protocol adapter's tangents."""

import numpy as np
import pytest
from scipy.optimize import brentq

from deafm import presets
from deafm_rom import ROM
from deafm_rom.periodic import ROMSystem

Y_BASE = 1e-10


def _fit(t, x, Om):
    """Complex first-harmonic amplitude X of x(t) = Re(X e^{i Om t}) + const (least squares)."""
    A = np.column_stack([np.cos(Om * t), np.sin(Om * t), np.ones_like(t)])
    a, b, _ = np.linalg.lstsq(A, x, rcond=None)[0]
    return a - 1j * b


def _beam_transmissibility(eta, c, Om):
    """Exact clamped-free beam: eta W'''' - (Om^2 - i c Om) W = Om^2 (per unit Y), W(0) = W'(0) =
    W''(1) = W'''(1) = 0; returns W(1)."""
    k = ((Om**2 - 1j * c * Om) / eta) ** 0.25
    Wp = -Om**2 / (Om**2 - 1j * c * Om)
    ch, sh, co, si = np.cosh(k), np.sinh(k), np.cos(k), np.sin(k)
    A = np.array([[1, 0, 1, 0], [0, 1, 0, 1], [ch, sh, -co, -si], [sh, ch, si, -co]], dtype=complex)
    a, b, cc, d = np.linalg.solve(A, np.array([-Wp, 0, 0, 0], dtype=complex))
    return a * ch + b * sh + cc * co + d * si + Wp


def _linear(c=1.0, **kw):
    # H = 0: no tip force, so f = 0 (Eq. 22); no voltage, no stretching: the linear base-driven beam
    return presets.paper(H=0.0, phi_dc=0.0, stretching=False, c=c, y_base=Y_BASE, **kw)


def test_one_mode_base_drive_matches_single_mode_closed_form():
    prm = _linear()
    nd = prm.nondim
    beta = brentq(lambda b: 1.0 + np.cos(b) * np.cosh(b), 1.0, 3.0)
    sigma = (np.sinh(beta) - np.sin(beta)) / (np.cosh(beta) + np.cos(beta))
    om1 = np.sqrt(nd.eta) * beta**2
    Om = 0.9 * om1
    rom = ROM(prm.replace(Omega=Om), 1)
    # phi_1(1) int phi_1 = 2 * 2 sigma / beta for the unit-norm clamped-free mode
    T = 4.0 * sigma / beta * Om**2 / (om1**2 - Om**2 + 1j * nd.c * Om)
    orbit = rom.periodic_orbit(Om, harmonics=3)
    X = _fit(orbit.t, orbit.tip, Om) / Y_BASE
    assert abs(X - T) <= 1e-9 * abs(T)
    assert abs(np.angle(X) - np.angle(T)) <= 1e-9
    # simulate started on the HB orbit stays on it over two periods
    n = rom.n_modes
    y0 = np.asarray(orbit.info["state0"], dtype=float)
    P = 2 * np.pi / Om
    tr = rom.simulate(2 * P, W0=y0[:n], Wdot0=y0[n:], t_eval=np.linspace(P, 2 * P, 201), rtol=1e-11)
    Xs = _fit(tr.t, tr.tip, Om) / Y_BASE
    assert tr.status == 0 and abs(Xs - T) <= 1e-6 * abs(T)
    assert np.allclose(tr.tip_abs, tr.tip + Y_BASE * np.cos(Om * tr.t), rtol=0, atol=1e-22)
    assert np.allclose(tr.gap, prm.Z - tr.tip_abs, rtol=0, atol=1e-20)


@pytest.mark.parametrize("formulation", ["paper", "variational"])
def test_multi_mode_tip_transmissibility_converges_to_exact_beam(formulation):
    prm = _linear()
    nd = prm.nondim
    om1 = np.sqrt(nd.eta) * ROM(prm, 1).modes.beta[0] ** 2
    errs = {}
    for fac in (0.9, 3.0):
        Om = fac * om1
        Te = _beam_transmissibility(nd.eta, nd.c, Om)
        for n in (1, 2, 4):
            orbit = ROM(prm.replace(Omega=Om), n, formulation).periodic_orbit(Om, harmonics=3)
            errs[fac, n] = abs(_fit(orbit.t, orbit.tip, Om) / Y_BASE - Te) / abs(Te)
    # measured (paper): 0.9 om1: 2.6e-3, 1.7e-4, 8.0e-6; 3 om1: 0.12, 6.5e-3, 2.9e-4
    for fac in (0.9, 3.0):
        assert errs[fac, 4] < errs[fac, 2] / 10 < errs[fac, 1] / 100
    assert errs[0.9, 4] < 2e-5 and errs[3.0, 4] < 1e-3


def _dmt(**kw):
    return presets.paper(phi_dc=0.0, stretching=False, force_law="dmt", E_star=1e9, **kw)


@pytest.mark.parametrize("n", [1, 2, 4])
def test_dmt_static_indentation_against_closed_form(n):
    prm = _dmt(Z=1e-9)
    nd = prm.nondim
    c = ROM(prm, n).coefficients
    k = nd.eta / (ROM(prm, n).p @ np.linalg.solve(c.Y2, c.Y3))  # the ROM's static tip stiffness
    for delta in np.array([0.1, 1.0, 5.0, 10.0]) * nd.a0:
        g = nd.a0 - delta
        w1 = nd.law.force(g) / k
        Z = g + w1  # Z(delta) = a0 - delta + F(a0 - delta) / k
        rom = ROM(prm.replace(Z=Z * prm.L), n)
        guess = np.zeros(n)
        guess[0] = (w1 + 0.5 * delta) / rom.p[0]  # deeper in contact than the solution
        e = rom.equilibrium(guess)
        assert e.info["iterations"] >= 2
        assert abs(e.gap - g * prm.L) <= 1e-9 * delta * prm.L
        assert e.stable
    # the ROM's tip stiffness against the exact 3 eta (Euler-Bernoulli): truncation error


def test_dmt_tip_stiffness_truncation_error_falls():
    prm = _dmt(Z=1e-9)
    nd = prm.nondim
    err = []
    for n in (1, 2, 4, 8):
        rom = ROM(prm, n)
        c = rom.coefficients
        err.append(abs(nd.eta / (rom.p @ np.linalg.solve(c.Y2, c.Y3)) / (3 * nd.eta) - 1))
    # measured: 4.0e-2, 3.2e-3, 1.6e-4, 6.4e-6
    assert all(b < a / 5 for a, b in zip(err, err[1:])) and err[-1] < 1e-5


def test_dmt_tapping_goes_through_contact_with_kink_restarts():
    prm = _dmt(Z=20e-9, c=1.0, y_base=1.5e-9)
    om1 = ROM(prm, 1).frequencies(1)[0]
    rom = ROM(prm.replace(Omega=om1), 1)
    tr = rom.simulate(0.6, rtol=1e-8, atol=1e-12)
    a0 = prm.a0
    assert tr.status == 0 and tr.event is None
    assert tr.info["kinks"] >= 2  # in and out of contact at least once
    assert tr.gap.min() < a0 < tr.gap[-1]
    assert np.allclose(tr.gap, prm.Z - tr.tip_abs, rtol=0, atol=1e-20)


def _fd_check(sys_, W, Wt, Wtt, t):
    K, C, M = sys_.tangents(W, Wt, Wtt, t)
    n = W.size
    for X, arg in ((K, 0), (C, 1), (M, 2)):
        fd = np.zeros((n, n))
        for j in range(n):
            args_p = [W.copy(), Wt.copy(), Wtt.copy()]
            args_m = [W.copy(), Wt.copy(), Wtt.copy()]
            h = 1e-6 * max(abs(args_p[arg][j]), 1e-6)
            args_p[arg][j] += h
            args_m[arg][j] -= h
            fd[:, j] = (sys_.residual(*args_p, t) - sys_.residual(*args_m, t)) / (2 * h)
        assert np.allclose(X, fd, rtol=1e-6, atol=1e-7 * np.max(np.abs(X))), (arg, X, fd)
    # dR/dOmega against a central difference in Omega at a fixed phase (t scaled with 1 / Omega)
    o1 = sys_.residual_Omega(W, Wt, Wtt, t)
    Om = sys_.Omega
    dO = 1e-6 * Om
    fd = (sys_.at(Omega=Om + dO).residual(W, Wt, Wtt, t * Om / (Om + dO))
          - sys_.at(Omega=Om - dO).residual(W, Wt, Wtt, t * Om / (Om - dO))) / (2 * dO)
    assert np.allclose(o1, fd, rtol=1e-6, atol=1e-8 * max(1.0, float(np.max(np.abs(fd))))), (o1, fd)


@pytest.mark.parametrize("inside", [False, True])
def test_adapter_tangents_with_base_drive_and_dmt(inside):
    prm = presets.paper(force_law="dmt", E_star=1e9, Z=20e-9, c=0.7, y_base=2e-9, phi_dc=30.0,
                        phi_ac=5.0, Omega=37.0)
    rom = ROM(prm, 3)
    sys_ = ROMSystem(rom)
    nd = prm.nondim
    t = 0.013
    yb = nd.Y * np.cos(nd.Omega * t)
    g_target = nd.a0 * (0.3 if inside else 4.0)  # away from the kink on either side
    W = np.array([1.0, 0.2, -0.05])
    W *= (nd.Z - yb - g_target) / (rom.p @ W)
    Wt, Wtt = np.array([0.02, -0.01, 0.003]), np.array([0.4, -0.2, 0.1])
    assert (sys_.gap(W, t) < nd.a0) == inside
    assert abs(sys_.gap(W, t) - g_target) < 1e-12
    _fd_check(sys_, W, Wt, Wtt, t)


def test_hb_newton_converges_quadratically_with_base_drive():
    prm = presets.paper(y_base=2e-9, c=1.0)
    om1 = ROM(prm, 2).frequencies(1)[0]
    rom = ROM(prm.replace(Omega=0.97 * om1), 2)
    orbit = rom.periodic_orbit(0.97 * om1, harmonics=5)
    r = [x for x in orbit.info["residual_history"] if x > 1e-12 * orbit.info["residual_history"][0]]
    assert len(r) >= 3
    # the final iterations are quadratic: r_{k+1} ~ C r_k^2 with the same C (measured 34, 56),
    # i.e. the exact tangents (a wrong Jacobian gives linear convergence, r_{k+1} / r_k constant)
    c1, c2 = r[-2] / r[-3] ** 2, r[-1] / r[-2] ** 2
    assert c2 < 10 * c1 and r[-1] < 1e-4 * r[-2]


def test_z_ramp_recorded_and_gap_follows_z_of_t():
    prm = presets.paper(c=2.0)
    rom = ROM(prm, 1)
    tr = rom.simulate(1.0, Z_ramp=(60e-9, 55e-9), t_eval=11)
    assert tr.info["Z_ramp"] == (60e-9, 55e-9) and tr.status == 0
    Zt = 60e-9 - 5e-9 * tr.t
    assert np.allclose(tr.gap, Zt - tr.tip_abs, rtol=0, atol=1e-20)
    # slow ramp: the tip lags the static equilibrium at the end separation only a little
    e = ROM(prm.replace(Z=55e-9), 1).equilibrium()
    assert abs(tr.tip[-1] - e.tip) < 0.05 * abs(e.tip)


@pytest.mark.parametrize("call,name", [
    (lambda r: r.simulate(1.0, contact_gap=0.3e-9), "contact_gap"),
    (lambda r: r.simulate(1.0, Z_ramp=(20e-9, -1e-9)), "Z_ramp"),
    (lambda r: r.simulate(1.0, Z_ramp=(np.nan, 1e-9)), "Z_ramp"),
    (lambda r: r.simulate(1.0, Z_ramp=(1e-9,)), "Z_ramp"),
    (lambda r: r.simulate(1.0, model="cubic"), "force_law"),
    (lambda r: ROMSystem(r, "cubic"), "force_law"),
])
def test_dmt_bad_input(call, name):
    rom = ROM(_dmt(Z=20e-9), 1)
    with pytest.raises(ValueError, match=name):
        call(rom)


def test_vdw_bad_input():
    rom = ROM(presets.paper(y_base=1e-9, Omega=30.0), 1)
    with pytest.raises(ValueError, match="y_base"):
        rom.simulate(1.0, model="cubic")
    with pytest.raises(ValueError, match="y_base"):
        ROMSystem(rom, "cubic")
    with pytest.raises(ValueError, match="Z_ramp"):
        rom.simulate(1.0, Z_ramp=(1.1e-9, 30e-9))  # Z_start - y_base below contact_gap


@pytest.mark.parametrize("law", ["vdw", "dmt"])
def test_rom_lift_matches_the_shared_law(law):
    from deafm.model import lift_f

    prm = presets.paper(force_law=law, E_star=1e9) if law == "dmt" else presets.paper()
    rom = ROM(prm, 1)
    nd = prm.nondim
    for g in nd.a0 * np.array([0.2, 0.9, 1.0, 1.5, 30.0]) if law == "dmt" else nd.Z * np.array([0.1, 0.5, 1.0]):
        w1 = nd.Z - g
        got = rom.lift(w1)
        for k in range(4):
            assert got[k] == pytest.approx(float(lift_f(nd, w1, k)), rel=1e-12)


def test_dmt_ramp_with_sparse_output_keeps_segments_without_output_points():
    """A segment between two kinks that holds no t_eval point used to crash the join (scipy gives
    empty lists there); 7 output points over 3 tapping periods with several kinks."""
    import numpy as np

    from deafm import presets
    from deafm_rom import ROM

    p = presets.tapping()
    T = 2 * np.pi / p.Omega
    tr = ROM(p, 1).simulate(3 * T, Z_ramp=(3e-9, 1.0e-9), t_eval=np.linspace(0, 3 * T, 7))
    assert tr.status == 0 and tr.t.size == 7
    assert tr.info["kinks"] >= 2 and tr.gap.min() < 0  # it did go through contact


def test_dmt_static_curve_goes_through_the_contact_onset_on_the_linear_law():
    # at the DMT contact onset g = a0 the tip stiffness jumps, and the smooth corrector cannot
    # cross (it once leapt to the free branch at max(Z), then stalled there with ds_min). The trace
    # now puts a point on the onset and follows the contact branch: every point, free or in
    # contact, on the ROM's linear law Z = Delta + F(Delta) / k, with the pull-off fold at the
    # onset, Z* = a0 + F(a0) / k
    prm = _dmt(Z=60e-9)
    nd = prm.nondim
    rom = ROM(prm, 4)
    c = rom.coefficients
    k = nd.eta / (rom.p @ np.linalg.solve(c.Y2, c.Y3))
    curve = rom.static_curve(np.array([0.2e-9, 60e-9]))
    assert curve.info["reason"] == "lam_bounds" and curve.Z[-1] == pytest.approx(0.2e-9, rel=1e-12)
    jumps = np.hypot(np.diff(curve.Z), np.diff(curve.delta))
    assert np.max(jumps) < 0.1 * 60e-9  # no leap to another branch (ds_max = 0.1 in scaled arclength)
    D = curve.delta / prm.L
    err = np.abs(curve.Z - (D + np.asarray(nd.law.force(D)) / k) * prm.L)
    assert np.max(err) <= 1e-9 * 60e-9  # the corrector's tolerance (1e-12, scaled) and round-off
    assert np.sum(D < nd.a0) >= 10
    (i_kink,) = [kk["index"] for kk in curve.info["kinks"]]
    assert D[i_kink] == pytest.approx(nd.a0, rel=1e-12)
    assert len(curve.folds) == 2 and curve.folds[1] == (curve.Z[i_kink], curve.delta[i_kink])
    assert curve.folds[1][0] == pytest.approx((nd.a0 + nd.law.force(nd.a0) / k) * prm.L, rel=1e-9)
    assert np.all(curve.stable[i_kink + 1:])