"""A gap-rate dependent tip law (``force_law="dmt_kv"``, deafm.laws.DMTKelvinVoigt) in the FE: the
rate part enters the residual, the exact tangents (stiffness and damping), the generalized-alpha
step (both paths), the energy balance and the HB orbit's E_ts. References: central differences,
the reference step, the balance itself, and the conservative law (E_ts = 0) for contrast."""

import math

import numpy as np
import pytest

from deafm import presets
from deafm_fe import BeamFE

P = presets.tapping(force_law="dmt_kv", eta_v=50.0, Z=1.5e-9)  # the soft lever stuck in contact


def _contact_state(fe):
    return fe.equilibrium().u


def test_hb_tangents_match_central_differences_in_u_and_u_t():
    from deafm_fe.periodic import FESystem

    fe = BeamFE(P, 6, "variational")
    sysp = FESystem(fe.system)
    s = fe.system
    u = _contact_state(fe)
    ut = np.zeros(s.n)
    ut[s.tip] = 0.3  # moving in contact: the rate part acts
    utt = np.zeros(s.n)
    t = 0.4
    assert s.tip_gap(u, t) < s.a0
    K, C, _ = sysp.tangents(u, ut, utt, t)
    for j in (s.tip, s.tip - 2):
        e = np.zeros(s.n)
        e[j] = 1e-9
        fdK = (sysp.residual(u + e, ut, utt, t) - sysp.residual(u - e, ut, utt, t)) / 2e-9
        fdC = (sysp.residual(u, ut + e * 1e3, utt, t) - sysp.residual(u, ut - e * 1e3, utt, t)) / 2e-6
        assert np.abs(fdK - K[:, j]).max() <= 1e-6 * np.abs(K[:, j]).max()
        assert np.abs(fdC - C[:, j]).max() <= 1e-6 * np.abs(C[:, j]).max() + 1e-12
    # the tip damping is the law's nu sqrt(a0 - g) on top of c M
    g = s.tip_gap(u, t)
    assert C[s.tip, s.tip] - s.c * sysp._M[s.tip, s.tip] == pytest.approx(
        P.nondim.law.nu * math.sqrt(P.nondim.a0 - g), rel=1e-12)
    # the batched tangents agree with the single-state ones
    Kb, Cb, _ = sysp.tangents_batch(u[None], ut[None], utt[None], np.array([t]))
    assert np.abs(Kb[0] - K).max() <= 1e-12 * np.abs(K).max()
    assert np.abs(Cb[0] - C).max() <= 1e-12 * np.abs(C).max()
    Rb = sysp.residual_batch(u[None], ut[None], utt[None], np.array([t]))[0]
    R = sysp.residual(u, ut, utt, t)
    assert np.abs(Rb - R).max() <= 1e-12 * np.abs(R).max()


def test_alpha_step_paths_agree_and_newton_is_quadratic():
    from deafm_fe.alpha import GeneralizedAlpha
    from deafm_fe.banded import BandedLU

    fe = BeamFE(P, 8, "variational")
    s = fe.system
    u = _contact_state(fe)
    v = np.zeros(s.n)
    v[s.tip] = 2e-4
    a = BandedLU(s.M_band).solve(s.applied_force(0.0) - s.internal_force(u))
    fast, ref = GeneralizedAlpha(s, 0.8, newton_tol=1e-15), GeneralizedAlpha(s, 0.8, newton_tol=1e-15)
    assert not fast.compiled  # the compiled kernel is van der Waals only
    out_f, out_r = fast.step(0.0, u, v, a, 2e-3), ref.step_reference(0.0, u, v, a, 2e-3)
    for x, y in zip(out_f[:3], out_r[:3]):
        assert np.abs(x - y).max() <= 1e-8 * np.abs(y).max()
    # a far first iterate: 50x the velocity at the tip, so Newton needs several steps
    v[s.tip] = 1e-2
    fast.step(0.0, u, v, a, 5e-3)
    r = np.array(fast.last_residuals)
    r = r / r[0]
    # r_{k+1} <= C r_k^2 with one C: measured 1, 4.5e-3, 6.2e-5, 1.3e-8, 7.6e-16 (C = 3.1, 3.4, 4.5);
    # a tangent missing the rate terms converges linearly (a fixed ratio r_{k+1} / r_k) instead
    pairs = [(x, y) for x, y in zip(r[:-1], r[1:]) if x < 1e-2]
    assert len(pairs) >= 2 and all(y <= 10.0 * x * x for x, y in pairs), r
    assert r[-1] < 1e-12


def test_energy_balance_closes_with_the_tip_dissipation():
    fe = BeamFE(P, 8, "variational")
    T = 2 * math.pi / P.Omega
    defects = []
    for N in (200, 400):
        tr = fe.simulate(3 * T, dt=T / N)
        assert tr.status == 0
        E = tr.energy
        scale = max(np.max(np.abs(E["total"])), np.max(np.abs(E["load_work"])), np.max(E["damping_work"]))
        defects.append(np.max(np.abs(E["defect"])) / scale)
    # second order in dt (trapezoidal works at the outputs): the defect falls ~4x
    assert defects[1] < 0.4 * defects[0], defects


def test_tapping_orbit_dissipates_through_the_tip_and_the_conservative_law_does_not():
    o = BeamFE(P, 16).periodic_orbit(P.Omega, harmonics=7)
    ob = o.observables()
    assert ob.E_ts > 0.05 * ob.E_damp  # measured 1.24e-12 against 1.21e-11 (10 %)
    # E_damp is the structure's c int u_t^T M u_t only: the tip's viscous work is E_ts's
    from deafm.observables import _orbit_states

    _, Ut, _ = _orbit_states(o)
    s = o.system.system
    struct = s.c * np.mean(np.einsum("ij,ij->i", Ut, (s.M @ Ut.T).T)) * o.period
    assert ob.E_damp == pytest.approx(struct, rel=1e-9)
    ob0 = BeamFE(P.replace(force_law="dmt"), 16).periodic_orbit(P.Omega, harmonics=7).observables()
    assert abs(ob0.E_ts) < 1e-10 * ob0.E_damp
