"""Transient FE: generalized-alpha vs the method of lines, order in dt, energy balance, contact."""

import numpy as np
import pytest

from deafm_fe import BeamFE
from deafm_fe.convergence import dt_study
from deafm import presets


def first_mode_start(fe, amp=1e-2):
    """Equilibrium plus a velocity along the first linearised mode: a smooth start that leaves the
    high FE modes (nearly) unexcited, so the error-controlled path can take large steps."""
    md = fe.modes(1)
    return (fe.equilibrium().u, amp * md.vectors[:, 0].real), 2 * np.pi / md.omega[0]


def test_generalized_alpha_is_second_order_and_agrees_with_radau():
    fe = BeamFE(presets.paper(), 4, "paper")
    st, T = first_mode_start(fe)
    ref = fe.simulate(T, state0=st, scheme="Radau", rtol=1e-9, atol=1e-13, energy=False)
    assert ref.status == 0 and ref.info["njev"] > 0
    scale = np.max(np.abs(ref.tip))
    table = dt_study(lambda dt: fe.simulate(T, dt=dt, state0=st, energy=False).tip[-1] / scale,
                     [T / 50, T / 100, T / 200], reference=ref.tip[-1] / scale)
    assert all(1.8 < o < 2.2 for o in table.order[1:]), table.to_text()  # second order (CH 1993)
    assert table.error[-1] < 2e-3  # T/200: phase error (omega dt)^2 / 12 per radian, measured 1.5e-3


def test_linear_conservative_beam_conserves_energy_to_round_off():
    # average acceleration (rho_inf = 1) is exactly energy-conserving for the linear undamped beam
    p = presets.paper(stretching=False, H=0.0)
    fe = BeamFE(p, 6, "variational")
    tr = fe.simulate(1.0, W0=1e-4, dt=2e-3)
    E = tr.energy
    assert np.max(np.abs(E["defect"])) < 1e-11 * E["total"][0]


def test_energy_balance_of_the_nonlinear_variational_beam_converges_in_dt():
    # stretching, tip force, damping and an AC voltage: H - H0 + D - W_V -> 0 at O(dt^2)
    p = presets.paper(c=0.5, phi_ac=20.0, Omega=30.0)
    fe = BeamFE(p, 6, "variational")
    d = [np.max(np.abs(fe.simulate(0.5, W0=1e-4, dt=dt).energy["defect"])) for dt in (4e-3, 2e-3)]
    assert 3.0 < d[0] / d[1] < 5.0  # ratio 4: second order (trapezoidal works and the scheme)
    tr = fe.simulate(0.5, W0=1e-4, dt=2e-3)
    assert tr.energy["damping_work"][-1] > 0 and tr.energy["voltage_work"][-1] != 0
    assert d[1] < 1e-2 * tr.energy["damping_work"][-1]  # measured 0.2 % of the dissipated work


def test_paper_formulation_shows_a_non_conservative_defect():
    # the follower voltage load does no work that U_e accounts for: the defect does not shrink with dt
    fe = BeamFE(presets.paper(), 6, "paper")
    d = [np.max(np.abs(fe.simulate(0.5, W0=1e-4, dt=dt).energy["defect"])) for dt in (4e-3, 2e-3)]
    H0 = fe.simulate(0.01, W0=1e-4, dt=2e-3).energy["total"][0]
    assert d[1] > 1e-2 * abs(H0) and d[0] / d[1] < 1.5  # measured 16 % of H0 over half a second


def test_W0_start_and_projection():
    fe = BeamFE(presets.paper(), 16, "paper")
    tr = fe.simulate(0.05, W0=1e-4, energy=False, snapshots=5, store_states=True)
    # projection of the interpolated shape: O(h^4) error of the interpolant (measured 2.6e-7)
    assert tr.W[0] == pytest.approx(1e-4, rel=1e-6)
    assert tr.Q.shape == (fe.system.n, len(tr.t)) and tr.snapshots["u"].shape[1] == fe.system.n
    assert tr.tip[0] == pytest.approx(-2e-4 * fe.params.L, rel=1e-6)  # phi_1(1) = -2, f g(1) = 0


def test_jump_to_contact_is_an_event():
    # ref42 below the fold separation Z* = 1.277 nm: no equilibrium, the tip snaps to the sample
    p = presets.ref42(Z=1.2e-9)
    fe = BeamFE(p, 4)
    tr = fe.simulate(5.0, W0=0.0, energy=False)
    assert tr.status == 1 and tr.event is not None and tr.event.kind == "contact"
    assert tr.gap[-1] == pytest.approx(0.165e-9, rel=1e-9)
    assert tr.t[-2] < tr.event.t == tr.t[-1]


def test_simulate_rejects_bad_input():
    fe = BeamFE(presets.paper(), 4)
    with pytest.raises(ValueError, match="t_end"):
        fe.simulate(-1.0)
    with pytest.raises(ValueError, match="dt"):
        fe.simulate(1.0, dt=0.0)
    with pytest.raises(ValueError, match="scheme"):
        fe.simulate(1.0, scheme="Euler")
    with pytest.raises(ValueError, match="rho_inf"):
        fe.simulate(1.0, rho_inf=1.5)
    with pytest.raises(ValueError, match="W0"):
        fe.simulate(1.0, W0=1e-4, w0=lambda x: x)


@pytest.mark.parametrize("rho_inf", [0.5, 0.8, 1.0])
def test_spectral_radius_of_an_unresolved_mode_is_rho_inf(rho_inf):
    # the highest FE mode stepped at omega dt = 200 pi: its amplitude sqrt(omega^2 x^2 + xdot^2)
    # shrinks per step by the scheme's spectral radius, which tends to rho_inf (Chung-Hulbert 1993)
    fe = BeamFE(presets.paper(stretching=False, H=0.0, phi_dc=0.0), 4, "variational")
    md = fe.modes(fe.system.n)
    q, om = md.vectors[:, -1].real, md.omega[-1]
    dt = 100 * 2 * np.pi / om
    tr = fe.simulate(60 * dt, dt=dt, state0=(1e-6 * q, 0 * q), rho_inf=rho_inf, energy=False,
                     store_states=True)
    Mq = fe.system.M @ q
    A = np.hypot(om * (tr.Q.T @ Mq), tr.Qdot.T @ Mq)
    radius = (A[-1] / A[20]) ** (1 / 40)
    assert radius == pytest.approx(rho_inf, abs=0.03)  # measured 0.505, 0.820, 1.000
