"""Base excitation and the DMT law in the FE (docs/reference.md#base-excitation, #tip-sample-laws)."""

import math

import numpy as np
import pytest

from deafm import presets
from deafm_fe import BeamFE
from deafm_rom import ROM

BETA1 = 1.8751040687119611  # first root of 1 + cos b cosh b = 0


def exact_tip(eta, c, Omega, Y):
    """Complex tip amplitude W(1) of eta W'''' - (Omega^2 - i c Omega) W = Omega^2 Y with
    W(0) = W'(0) = W''(1) = W'''(1) = 0 (the clamped-free beam driven at the holder): W = W_p +
    A cosh kx + B sinh kx + C cos kx + D sin kx, W_p = -Omega^2 Y / (Omega^2 - i c Omega),
    k^4 = (Omega^2 - i c Omega) / eta; the four conditions are a 4x4 linear system in A..D."""
    lam = Omega**2 - 1j * c * Omega
    k = (lam / eta) ** 0.25
    Wp = -Omega**2 * Y / lam
    ch, sh, co, si = np.cosh(k), np.sinh(k), np.cos(k), np.sin(k)
    A = np.array([[1, 0, 1, 0], [0, 1, 0, 1], [ch, sh, -co, -si], [sh, ch, si, -co]], dtype=complex)
    a = np.linalg.solve(A, np.array([-Wp, 0, 0, 0], dtype=complex))
    return a[0] * ch + a[1] * sh + a[2] * co + a[3] * si + Wp


def linear_base(**kw):
    return presets.paper(stretching=False, H=0.0, phi_dc=0.0, phi_ac=0.0, c=1.0, **kw)


Y_BASE = 1e-10  # m: small amplitude (the beam is linear anyway without H and stretching)


@pytest.mark.parametrize("formulation", ["paper", "variational"])
@pytest.mark.parametrize("ratio", [0.5, 0.97, 1.0, 1.5])
def test_transmissibility_hb_against_closed_form(formulation, ratio):
    # 32 elements: the FE error is h^4 (below), 6.7e-7 at the peak, < 1e-7 away from it
    p = linear_base()
    nd = p.nondim
    om1 = math.sqrt(nd.eta) * BETA1**2
    Om = ratio * om1
    fe = BeamFE(p.replace(y_base=Y_BASE, Omega=Om), 32, formulation)
    orb = fe.periodic_orbit(Om, harmonics=3)
    ex = exact_tip(nd.eta, nd.c, Om, Y_BASE / p.L) * p.L
    assert abs(orb.harmonics[1] - ex) <= 1e-6 * abs(ex)
    # linear: no mean, no higher harmonics (beyond the solver's residual)
    assert np.all(np.abs(orb.harmonics[[0, 2, 3]]) <= 1e-9 * abs(ex))


def test_transmissibility_converges_as_h4():
    p = linear_base()
    nd = p.nondim
    om1 = math.sqrt(nd.eta) * BETA1**2
    errs = []
    for ne in (8, 16, 32):
        s = BeamFE(p.replace(y_base=Y_BASE, Omega=om1), ne).system
        M, K = s.M.toarray(), s.K_bend.toarray()
        e = []
        for Om in (0.9 * om1, om1, 2.0 * om1):
            U = np.linalg.solve(-Om**2 * M + 1j * Om * nd.c * M + K, Om**2 * (Y_BASE / p.L) * s.base_vector)
            ex = exact_tip(nd.eta, nd.c, Om, Y_BASE / p.L)
            e.append(abs(U[s.tip] - ex) / abs(ex))
        errs.append(max(e))
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(rates - 4.0) < 0.1), (errs, rates)


def dmt_linear(**kw):
    return presets.paper(stretching=False, phi_dc=0.0, phi_ac=0.0, force_law="dmt", E_star=1e9, **kw)


@pytest.mark.parametrize("formulation", ["paper", "variational"])
@pytest.mark.parametrize("delta", [0.01e-9, 0.5e-9, 2e-9])
def test_dmt_static_indentation_closed_form(formulation, delta):
    # no stretching, no voltage: the beam carries only the tip point load F, which cubic Hermite
    # elements represent exactly, so w(1) = F / (3 eta) and the gap a0 - delta needs
    # Z = a0 - delta + F(a0 - delta) / (3 eta)
    p = dmt_linear()
    nd = p.nondim
    g = nd.a0 - delta / p.L
    F = nd.law.force(g, 0)
    Z = g + F / (3.0 * nd.eta)
    fe = BeamFE(p.replace(Z=Z * p.L), 8, formulation)
    s = fe.system
    e = np.zeros(s.n)
    e[s.tip] = 1.0
    shape = np.linalg.solve(s.K_bend.toarray(), e)
    guess = shape / shape[s.tip] * (Z - nd.a0 + 3.0 * delta / p.L)  # deeper in contact than the root
    eq = fe.equilibrium(guess, tol=1e-14)
    w1 = eq.u[s.tip]
    assert s.tip_gap(eq.u) < nd.a0  # in contact
    assert abs(w1 - F / (3.0 * nd.eta)) <= 1e-13 * abs(F / (3.0 * nd.eta))
    assert eq.gap == pytest.approx((nd.a0 - delta / p.L) * p.L, rel=1e-7)
    # exact tangent: quadratic convergence, r_{k+1} r_0 / r_k^2 bounded, over >= 3 iterations
    r = eq.info["residual_norms"]
    assert len(r) >= 4
    q = r[2:] * r[0] / r[1:-1] ** 2
    # iterates at the round-off floor (~1e-12 r_0 here; 1.3e-12 measured with the floor pins) say
    # nothing about the rate: only those above 1e-10 r_0 count
    assert np.all(q[r[2:] > 1e-10 * r[0]] < 10.0), r
    assert eq.stable



@pytest.mark.parametrize("formulation", ["paper", "variational"])
def test_dmt_static_curve_goes_through_contact_on_the_closed_form(formulation):
    # the same exact beam (tip point load F only): every point of the static curve, free or in
    # contact, has Z = Delta + F(Delta) / (3 eta). Past the jump-in fold the unstable branch meets
    # the contact onset Delta = a0, where the tip stiffness jumps; Z turns there (the pull-off
    # point, Z* = a0 + F(a0) / (3 eta)) and the stable contact branch follows to min(Z)
    p = dmt_linear(Z=60e-9)
    nd = p.nondim
    curve = BeamFE(p, 4, formulation).static_curve(np.array([0.5e-9, 60e-9]))
    D = curve.delta / p.L
    Z_closed = (D + np.asarray(nd.law.force(D)) / (3.0 * nd.eta)) * p.L
    assert np.max(np.abs(curve.Z - Z_closed) / curve.Z) < 1e-11  # corrector tol 1e-12 (scaled), round-off
    assert curve.info["reason"] == "lam_bounds" and curve.Z[-1] == pytest.approx(0.5e-9, rel=1e-12)
    assert np.sum(D < nd.a0) >= 10 and D.min() < 0  # well into contact: the tip indents past g = 0
    (i_kink,) = [k["index"] for k in curve.info["kinks"]]
    assert D[i_kink] == pytest.approx(nd.a0, rel=1e-12)
    (jump, pull) = curve.folds
    assert pull == (curve.Z[i_kink], curve.delta[i_kink])
    assert pull[0] == pytest.approx((nd.a0 + nd.law.force(nd.a0) / (3.0 * nd.eta)) * p.L, rel=1e-12)
    d_jump = curve.delta > jump[1] * (1 + 1e-6)
    between = (curve.delta < jump[1] * (1 - 1e-6)) & (np.arange(D.size) < i_kink)
    assert np.all(curve.stable[d_jump & (np.arange(D.size) < i_kink)]) and not np.any(curve.stable[between])
    assert np.all(curve.stable[i_kink + 1:])  # contact: the repulsion stiffens the tip

def tapping(Z=5e-9, **kw):
    # H / 100: the paper's Hamaker constant makes an adhesion that holds the tip on the sample
    p = presets.paper(phi_dc=0.0, phi_ac=0.0, force_law="dmt", E_star=1e9, c=1.0, Z=Z)
    om1 = math.sqrt(p.nondim.eta) * BETA1**2
    return p.replace(H=p.H / 100, y_base=0.5e-9, Omega=om1, **kw), om1


def test_dmt_tapping_run_goes_through_contact_with_a_closing_energy_balance():
    p, om1 = tapping()
    T = 2 * math.pi / om1
    fe = BeamFE(p, 8, "variational")
    defects = []
    for N in (200, 400):
        tr = fe.simulate(6 * T, dt=T / N)
        assert tr.status == 0 and tr.event is None
        assert tr.info["kinks"] >= 6 and tr.info["force_law"] == "dmt"
        inside = tr.gap < p.a0
        assert np.any(inside) and np.any(tr.gap < 0)  # through contact: indentation
        assert np.count_nonzero(np.diff(inside.astype(int))) >= 4  # in and out again, repeatedly
        np.testing.assert_allclose(tr.tip_abs, tr.tip + p.y_base * np.cos(om1 * tr.t), rtol=0, atol=1e-15)
        np.testing.assert_allclose(tr.gap, p.Z - tr.tip_abs, rtol=0, atol=1e-15)
        E = tr.energy
        scale = max(np.max(np.abs(E["total"])), np.max(np.abs(E["load_work"])), np.max(E["damping_work"]))
        defects.append(np.max(np.abs(E["defect"])) / scale)
    # measured: 2.0e-3 and 5.0e-4 (the trapezoidal works at the outputs, second order)
    assert defects[0] < 4e-3 and defects[1] < 0.5 * defects[0], defects


def test_time_domain_base_drive_reaches_the_hb_orbit():
    p = presets.paper(phi_dc=0.0, phi_ac=0.0, c=8.0)  # vdw tip force and stretching on
    om1 = math.sqrt(p.nondim.eta) * BETA1**2
    Om = 0.95 * om1
    fe = BeamFE(p.replace(y_base=1e-9, Omega=Om), 8, "variational")
    orb = fe.periodic_orbit(Om, harmonics=5)
    T = 2 * math.pi / Om
    err = []
    for N in (100, 200):
        tr = fe.simulate(20 * T, dt=T / N, energy=False)  # transient decays as exp(-c t / 2): e^-13
        tip, tt = tr.tip[-N - 1:-1], tr.t[-N - 1:-1]
        X1 = 2.0 / N * np.sum(tip * np.exp(-1j * Om * tt))
        err.append(abs(X1 - orb.harmonics[1]) / abs(orb.harmonics[1]))
        # the mean (vdW pull, 3.3e-13 m): within the transient left, e^-13 = 2e-6 of the amplitude
        assert abs(np.mean(tip) - orb.harmonics[0].real) <= 1e-5 * abs(orb.harmonics[1])
    # generalized-alpha's phase error is O(dt^2): measured 3.1e-3 and 7.6e-4
    assert err[0] < 5e-3
    assert 3.5 < err[0] / err[1] < 4.5, err


def _contact_state(fe, depth):
    """A static-shaped state whose gap at t = 0 is a0 - depth (nondimensional)."""
    s = fe.system
    e = np.zeros(s.n)
    e[s.tip] = 1.0
    shape = np.linalg.solve(s.K_bend.toarray(), e)
    return shape / shape[s.tip] * (s.separation(0.0) - s.base(0.0) - s.a0 + depth)


@pytest.mark.parametrize("formulation", ["paper", "variational"])
def test_fast_step_equals_reference_step_in_contact_with_a_base(formulation):
    from deafm_fe.alpha import GeneralizedAlpha
    from deafm_fe.banded import BandedLU

    p, om1 = tapping()
    fe = BeamFE(p.replace(phi_dc=5.0), 8, formulation)
    s = fe.system
    u = _contact_state(fe, 1e-5)
    v = np.zeros(s.n)
    v[s.tip] = 1e-4  # leaving contact: the step crosses the kink
    a = BandedLU(s.M_band).solve(s.applied_force(0.0) - s.internal_force(u))
    fast, ref = GeneralizedAlpha(s, 0.8), GeneralizedAlpha(s, 0.8)
    t = 0.0
    for dt in (2e-3, 2e-3, 5e-3):
        out_f, out_r = fast.step(t, u, v, a, dt), ref.step_reference(t, u, v, a, dt)
        assert out_f[3] == out_r[3]
        for x, y in zip(out_f[:3], out_r[:3]):
            assert np.abs(x - y).max() <= 1e-8 * np.abs(y).max()
        u, v, a = out_r[:3]
        t += dt


def test_tangent_matches_central_differences_in_contact_and_with_a_base():
    p, om1 = tapping()
    fe = BeamFE(p.replace(stretching=False), 6, "variational")
    s = fe.system
    u = _contact_state(fe, 2e-5)
    t = 0.3
    assert s.tip_gap(u, t) < s.a0
    K = s.stiffness_tangent(u, t, fmt="dense")
    h = 1e-9
    for j in (s.tip, s.tip - 2, 1):
        du = np.zeros(s.n)
        du[j] = h
        fd = (s.internal_force(u + du, t) - s.internal_force(u - du, t)) / (2 * h)
        assert np.abs(fd - K[:, j]).max() <= 1e-6 * np.abs(K[:, j]).max()
    # the base enters the gap: y_b(t) shifts the force like Z
    g, F, dF = s.tip_terms(u, t)
    assert g == pytest.approx(p.Z / p.L - p.y_base / p.L * math.cos(om1 * t) - u[s.tip], rel=1e-14)
    # the step loop's scalar fast path against the law's array form: s sqrt(s) against s**1.5, an ulp
    assert F == pytest.approx(p.nondim.law.force(g, 0), rel=1e-14)
    assert dF == pytest.approx(-p.nondim.law.force(g, 1), rel=1e-14)


def test_base_load_vector_and_static_offset():
    # int v dx: the load vector of a unit distributed load gives the uniform-load tip deflection
    # 1 / (8 eta) exactly (cubic Hermite reproduces it at the nodes); with Omega = 0 the holder is
    # held at y_base (gap Z - y_base - w1), at rest and in the snapshot at t = 0 alike; driven
    # (Omega > 0), the equilibrium at rest (the default, the ROM's) has the holder at its mean, 0
    p = presets.paper(stretching=False, H=0.0, phi_dc=0.0, phi_ac=0.0)
    s = BeamFE(p, 5).system
    u = np.linalg.solve(s.K_bend.toarray(), s.base_vector)
    assert u[s.tip] == pytest.approx(1.0 / (8.0 * p.nondim.eta), rel=1e-12)
    q = presets.paper(y_base=2e-9)
    fe, fe0 = BeamFE(q, 8), BeamFE(q.replace(y_base=0.0, Z=q.Z - 2e-9), 8)
    e, e0 = fe.equilibrium(t=0.0), fe0.equilibrium()
    np.testing.assert_allclose(e.u, e0.u, rtol=1e-12, atol=0)
    assert np.all(fe.system.base_force(0.0) == 0.0)
    np.testing.assert_array_equal(fe.equilibrium().u, e.u)
    driven = BeamFE(q.replace(Omega=40.0), 8)
    rest = driven.equilibrium()
    np.testing.assert_array_equal(rest.u, BeamFE(q.replace(y_base=0.0, Omega=40.0), 8).equilibrium().u)
    assert rest.gap == pytest.approx(q.Z - rest.tip, rel=1e-15)


def test_equilibrium_at_rest_is_the_roms():
    # the shared verb means the same on both models: the DC voltage alone and the holder at rest,
    # whatever phi_ac and the base drive (here the tapping preset: base drive at resonance, DMT),
    # in and out of contact; the snapshot at t = 0 carries V(0) and the base load and differs
    for p in (presets.paper(phi_ac=20.0, Omega=40.0), presets.tapping(Z=10e-9), presets.tapping(Z=1e-9)):
        fe, rom = BeamFE(p, 16).equilibrium(), ROM(p, n_modes=4).equilibrium()
        # modal truncation of the 4-mode ROM: ~1e-6 of the deflection here, far below the
        # snapshot's offset (y_b(0) and the inertial load: 1e-2 of the gap at Z = 10 nm)
        assert fe.gap == pytest.approx(rom.gap, rel=1e-5, abs=1e-16)
        snap = BeamFE(p, 16).equilibrium(t=0.0)
        assert abs(snap.gap - fe.gap) > 1e-3 * abs(fe.gap) or p.y_base == 0.0


def test_z_ramp_run_records_the_separation():
    p, om1 = tapping(Z=20e-9)
    T = 2 * math.pi / om1
    fe = BeamFE(p, 6, "variational")
    tr = fe.simulate(4 * T, dt=T / 100, Z_ramp=(20e-9, 2e-9))
    assert tr.status == 0 and tr.info["Z_ramp"] == (20e-9, 2e-9)
    Zt = 20e-9 + (2e-9 - 20e-9) * tr.t / tr.t[-1]
    np.testing.assert_allclose(tr.gap, Zt - tr.tip_abs, rtol=0, atol=1e-15)
    assert tr.gap[:20].min() > p.a0 and tr.gap.min() < 0  # approaches, then taps
    assert tr.info["kinks"] > 0
    E = tr.energy  # the ramp's work on the tip potential is in load_work
    scale = max(np.max(np.abs(E["total"])), np.max(np.abs(E["load_work"])), np.max(E["damping_work"]))
    assert np.max(np.abs(E["defect"])) < 2e-2 * scale


def test_method_of_lines_counts_kinks_and_agrees_with_alpha():
    # starts pressed 2.3 nm into the sample, bounces out and taps again: 5 crossings of a0 in a period
    p, om1 = tapping(Z=3e-9, stretching=False)
    T = 2 * math.pi / om1
    fe = BeamFE(p, 2, "variational")
    ml = fe.simulate(T, W0=-4e-5, scheme="DOP853", rtol=1e-7, atol=1e-13, energy=False)
    ga = fe.simulate(T, W0=-4e-5, dt=T / 3200, energy=False)
    assert ml.status == 0 and ml.event is None and ml.gap.min() < 0
    assert ml.info["kinks"] == ga.info["kinks"] == 5
    # measured 9e-4 (against Radau at rtol 1e-9, DOP853 agrees to 2e-6); the Hertzian contact
    # (F'' ~ (a0 - g)^-1/2) leaves generalized-alpha's convergence irregular: 2.3e-2, 3.5e-3,
    # 4.6e-3, 9.0e-4, 3.6e-4 at T/400 ... T/6400, with or without the step cuts at the kink
    assert abs(ml.tip[-1] - ga.tip[-1]) <= 2e-3 * abs(ml.tip[-1])


def test_bad_input():
    p, om1 = tapping()
    fe = BeamFE(p, 4)
    with pytest.raises(ValueError, match="contact_gap"):
        fe.simulate(1.0, contact_gap=1e-9)
    for bad in ((1e-9,), (np.nan, 1e-9), (1e-9, -1e-9), (0.0, 1e-9), "far", (True, 1e-9)):
        with pytest.raises(ValueError, match="Z_ramp"):
            fe.simulate(1.0, Z_ramp=bad)
    v = BeamFE(presets.paper(y_base=1e-9), 4)
    with pytest.raises(ValueError, match="Z_ramp"):  # vdw: a start at or inside contact
        v.simulate(1.0, Z_ramp=(1e-9, 5e-9))
    with pytest.raises(ValueError, match="gap"):
        v.system.gap(np.full(v.system.n, 1.0), 0.0)
    with pytest.raises(ValueError, match="t must be"):
        v.system.gap(np.zeros(v.system.n), "now")
    # dmt: no singularity, the gap may be negative
    assert fe.system.gap(np.full(fe.system.n, 1.0), 0.0) < 0


def test_periodic_adapter_gap_with_time():
    from deafm_fe.periodic import FESystem

    p = presets.paper(y_base=2e-9, Omega=30.0)
    s = FESystem(BeamFE(p, 4).system)
    u = np.zeros(s.n)
    Y = 2e-9 / p.L
    assert s.gap(u) == pytest.approx(p.Z / p.L - Y, rel=1e-14)
    assert s.gap(u, math.pi / 30.0) == pytest.approx(p.Z / p.L + Y, rel=1e-14)
    # the base load in the residual: R(0, 0, 0, t) at the tip = -F(g(t)) - Omega^2 Y cos(Omega t) b_tip
    t = 0.01
    r = s.residual(u, u, u, t)
    g = s.gap(u, t)
    b = s.system.base_vector
    np.testing.assert_allclose(r, -p.nondim.eta3 / g**2 * np.eye(s.n)[s.system.tip]
                               - 900.0 * Y * math.cos(0.3) * b, rtol=1e-12, atol=1e-20)


def test_equilibrium_gap_counts_the_holder_offset():
    q = presets.paper(y_base=2e-9)
    e = BeamFE(q, 6).equilibrium()
    assert e.gap == pytest.approx(q.Z - 2e-9 - e.tip, rel=1e-14)
