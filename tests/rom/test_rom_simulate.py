"""Time integration of the full (Eq. 27/35/42) and cubic (Eq. 37/45) models."""

import numpy as np
import pytest

from deafm import presets

from deafm_rom import ROM
from deafm_rom.equations import FullModel, OneModeFullModel
from deafm_rom.integrate import _ode


def _upward_crossing_times(t, y):
    i = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    return t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])


@pytest.fixture(scope="module")
def fig2():
    rom = ROM(presets.paper())  # phi_dc = 100 V, c = 0
    # BDF (the paper's method) at rtol 1e-9: error vs a rtol-1e-13 Radau run measured 4.6e-6 of a0
    traj = rom.simulate(10.0, W0=1e-4, t_eval=4001, rtol=1e-9, atol=1e-13)
    return rom, traj


def test_fig2_full_model_vs_multiple_scales(fig2):
    rom, traj = fig2
    assert traj.status == 0 and traj.event is None
    a0 = 1e-4
    ms = rom.free_vibration(traj.t, a0, 0.0)  # Eq. 38, a0 = 1e-4, beta0 = 0 (Section 4)
    err = np.max(np.abs(traj.W - ms)) / a0
    # Measured 2.2e-4 over 10 time units (~65 periods). It is the sum of (i) the first-order
    # multiple-scales error: the neglected third harmonic alpha_c a0^2/(32 omega0^2) ~ 2.5e-5
    # plus an O(eps^2) phase drift, eps = |alpha_c| a0^2/omega0^2 = 8e-4, and (ii) the Taylor
    # truncation of f (Eq. 30) that the full model does not make, which shifts the frequency by
    # ~4e-7 relative (phase drift ~1.7e-4 at t = 10). 5e-4 bounds both with margin; a sign or
    # coefficient error in Eq. 38/39 would give errors of order 1.
    assert err < 5e-4
    # the cubic model (Eq. 37) integrated numerically isolates the multiple-scales part (i)
    cub = rom.simulate(10.0, W0=1e-4, model="cubic", t_eval=traj.t, method="LSODA", rtol=1e-10)
    assert np.max(np.abs(cub.W - ms)) / a0 < 1e-4  # measured 5.6e-5, of the order eps/32 + drift


def test_fig2_frequency_vs_eq39(fig2):
    rom, traj = fig2
    c = rom.coefficients
    tc = _upward_crossing_times(traj.t, traj.W - np.mean(traj.W))
    omega_sim = 2 * np.pi / np.mean(np.diff(tc))
    omega_ms = rom.backbone(1e-4)
    shift_ms = omega_ms - c.omega0  # kappa a0^2 ~ -0.0123: softening
    assert shift_ms < 0
    # the nonlinear shift itself is reproduced to 2 %: crossing-time interpolation error on a
    # 4001-point grid is ~1e-6 in omega, and the higher-order terms are O(eps) = 1e-3 of the shift
    assert omega_sim - c.omega0 == pytest.approx(shift_ms, rel=2e-2)


@pytest.mark.parametrize("n_modes", [1, 3])
@pytest.mark.parametrize("form", ["paper", "variational"])
def test_full_jacobian_is_exact(n_modes, form):
    rng = np.random.default_rng(1)
    rom = ROM(presets.paper(phi_ac=20.0, Omega=5.0, c=0.1), n_modes=n_modes, formulation=form)
    fun, jac = _ode(OneModeFullModel(rom) if n_modes == 1 else FullModel(rom))
    y = np.concatenate([rng.normal(0, 1e-4, n_modes), rng.normal(0, 3e-3, n_modes)])
    t = 0.37
    J = jac(t, y)
    h = 1e-6 * np.maximum(np.abs(y), 1e-5)
    Jn = np.column_stack([(fun(t, y + h[j] * e) - fun(t, y - h[j] * e)) / (2 * h[j])
                          for j, e in enumerate(np.eye(2 * n_modes))])
    # central differences have relative error ~h^2 * (nonlinear scale) + rounding ~1e-8
    np.testing.assert_allclose(J, Jn, rtol=1e-6, atol=1e-8 * np.abs(J).max())


def test_scalar_and_tensor_paths_agree():
    rom = ROM(presets.paper(phi_ac=20.0, Omega=5.0, c=0.1))
    a, b = _ode(FullModel(rom)), _ode(OneModeFullModel(rom))
    y = np.array([2e-4, -3e-3])
    # same formulas in a different order of operations: round-off only
    np.testing.assert_allclose(a[0](0.3, y), b[0](0.3, y), rtol=1e-13, atol=0)
    np.testing.assert_allclose(a[1](0.3, y), b[1](0.3, y), rtol=1e-12, atol=1e-12)


def test_methods_agree():
    rom = ROM(presets.paper(phi_ac=20.0, Omega=5.0))
    t = np.linspace(0, 0.5, 101)
    # Radau at rtol 1e-9 is ~1e-9 of a0 accurate here (measured vs rtol 1e-13 over 10 time units)
    ref = rom.simulate(0.5, W0=1e-4, t_eval=t, method="Radau", rtol=1e-9, atol=1e-15)
    for m in ("BDF", "LSODA"):
        tr = rom.simulate(0.5, W0=1e-4, t_eval=t, method=m, rtol=1e-10, atol=1e-15)
        assert tr.status == 0
        # rtol 1e-10 over ~3 periods: global error a few 1e-8 of the amplitude at most
        assert np.max(np.abs(tr.W - ref.W)) / 1e-4 < 1e-6, m
        assert tr.info["njev"] >= 1 or m == "LSODA"


def test_damped_decay_rate():
    # Eq. 37 with C_bar = c (M cancels in Eq. 33: C = c M): the envelope decays like exp(-c t / 2)
    c = 0.1
    rom = ROM(presets.paper(c=c))
    tr = rom.simulate(10.0, W0=1e-5, t_eval=8001, method="LSODA", rtol=1e-10, atol=1e-16)
    W = tr.W - rom.equilibrium().u[0]
    i = np.nonzero((W[1:-1] > W[:-2]) & (W[1:-1] >= W[2:]))[0] + 1
    rate = -np.polyfit(tr.t[i], np.log(W[i]), 1)[0]
    # a0 = 1e-5 keeps the amplitude dependence of the frequency (and so of the peak sampling)
    # at 1e-6; peaks sampled on a grid of 1/16 period bias the log by < 1e-3
    assert rate == pytest.approx(c / 2, rel=1e-2)


def test_multimode_first_mode_close_to_single_mode():
    # higher modes are hardly excited by W0 = 1e-4 in mode 1: W_1 barely changes
    p = presets.paper()
    t = np.linspace(0, 0.25, 51)
    one = ROM(p).simulate(0.25, W0=1e-4, t_eval=t, rtol=1e-9, method="LSODA")
    three = ROM(p, n_modes=3).simulate(0.25, W0=1e-4, t_eval=t, rtol=1e-9, method="LSODA")
    assert three.Q.shape == (3, 51)
    # the 3-mode omega differs by 1.4e-4 relative from the 1-mode one (ROM.frequencies), which is a
    # phase drift of ~1.5e-3 rad over 10 rad
    assert np.max(np.abs(three.W - one.W)) / 1e-4 < 1e-2
    assert np.max(np.abs(three.Q[1:])) < 1e-3 * 1e-4 * 10


def test_fig11_contact_events():
    """Fig. 11 initial conditions: report which run reaches the sample, and when."""
    rom = ROM(presets.paper(phi_ac=20.0, Omega=5.0, c=0.0))
    res = {}
    for W0 in (0.0004980, 0.0004982):
        tr = rom.simulate(5.0, W0=W0, rtol=1e-9)
        assert tr.status == 1 and tr.event is not None and tr.event.kind == "contact"
        assert "1.65e-10" in tr.event.message
        assert tr.event.gap == pytest.approx(0.165e-9, rel=1e-6)  # located by the event root finder
        assert np.all(np.isfinite(tr.W)) and np.all(tr.gap >= 0.165e-9 * (1 - 1e-6))
        res[W0] = tr.event.t
    # with the default contact distance 0.165 nm both reach the sample on an early approach
    # (t ~ 0.546 and 0.547): the tip swing 2 W0 = 0.996 Z leaves < 0.25 nm at the first approach
    assert res[0.0004980] < 1.0 and res[0.0004982] < 1.0
    # with a contact distance of 1 pm the two initial conditions separate: 0.0004982 still hits on
    # an early approach, 0.0004980 survives several more cycles (t ~ 0.576 and ~3.119; BDF and
    # LSODA at rtol 1e-9 agree on these times to 1e-4)
    t_small = {W0: rom.simulate(5.0, W0=W0, contact_gap=1e-12, rtol=1e-9, method="LSODA").event.t
               for W0 in res}
    assert t_small[0.0004982] < 1.0 < 2.0 < t_small[0.0004980]


def test_loose_tolerance_overshoot_never_gives_nan():
    # big trial steps overshoot the sample: the clipped RHS keeps values finite, the event ends it
    rom = ROM(presets.paper(phi_ac=20.0, Omega=5.0))
    tr = rom.simulate(5.0, W0=0.0004982, rtol=1e-3, atol=1e-8, method="LSODA")
    assert tr.info["n_clipped_rhs"] > 0  # the overshoot did happen (3 clipped evaluations measured)
    assert tr.status == 1 and np.all(np.isfinite(tr.W)) and np.all(np.isfinite(tr.Wdot))
    assert tr.event.gap == pytest.approx(0.165e-9, rel=1e-6)


def test_forced_cubic_model_against_the_full_model():
    """Eq. 45 (cubic, forced) against the full Eq. 42: with the constant load and the V_AC^2 term
    kept, the two differ only by the Taylor truncation of f (Eq. 30), i.e. by little; by default
    (exactly what Eq. 44-45 keep) the dropped V_AC^2 term of Eq. 43 is visible."""
    rom = ROM(presets.paper(phi_ac=20.0, Omega=5.0))
    t = np.linspace(0, 2, 801)
    kw = dict(t_eval=t, method="LSODA", rtol=1e-11, atol=1e-16)  # integration error ~1e-9 of a0
    full = rom.simulate(2.0, W0=1e-4, **kw)
    both = rom.simulate(2.0, W0=1e-4, model="cubic", keep_vac2=True, keep_constant=True, **kw)
    base = rom.simulate(2.0, W0=1e-4, model="cubic", **kw)
    assert full.status == both.status == base.status == 0
    # measured 2.8e-5 of a0 over 13 periods: the O(W^2) remainder of f shifts the frequency by
    # ~4e-7 relative (phase 3e-5 rad at t = 2); 2e-4 bounds it with margin
    assert np.max(np.abs(both.W - full.W)) / 1e-4 < 2e-4
    # the V_AC^2 term raises the mean voltage by V_AC^2/2 = 2 % (omega by 2.2e-4 relative):
    # phase drift 0.018 rad at t = 2, measured 1.8e-2 of a0 -- 100x the truncation error above
    assert np.max(np.abs(base.W - full.W)) / 1e-4 > 5e-3


def test_cubic_model_contact_event():
    # the contact event belongs to the integrator, not the model: the cubic model stops at the
    # same stated distance (it reaches it on an earlier approach than the full model, t ~ 0.23)
    rom = ROM(presets.paper(phi_ac=20.0, Omega=5.0))
    tr = rom.simulate(5.0, W0=0.0004982, model="cubic", rtol=1e-9)
    assert tr.status == 1 and tr.event.kind == "contact"
    assert tr.event.gap == pytest.approx(0.165e-9, rel=1e-6) and np.all(np.isfinite(tr.W))
    with pytest.raises(ValueError, match="n_modes"):
        ROM(presets.paper(), n_modes=2).simulate(1.0, W0=1e-4, model="cubic")


@pytest.mark.parametrize("kw, name", [
    (dict(t_end=-1.0), "t_end"), (dict(t_end=float("nan")), "t_end"), (dict(model="taylor"), "model"),
    (dict(method="RK45"), "method"), (dict(rtol=0.0), "rtol"), (dict(atol=-1.0), "atol"),
    (dict(contact_gap=0.0), "contact_gap"), (dict(contact_gap=1.0), "contact_gap"),
    (dict(W0=[1e-4, 0.0]), "W0"), (dict(W0=float("inf")), "W0"), (dict(W0=-0.000501), "W0"),
    (dict(t_eval=1), "t_eval"), (dict(t_eval=[0.5, 0.2]), "t_eval"), (dict(max_step=0.0), "max_step"),
])
def test_simulate_rejects_bad_input(kw, name):
    rom = ROM(presets.paper())
    args = dict(t_end=1.0, W0=1e-4)
    args.update(kw)
    with pytest.raises(ValueError, match=name):
        rom.simulate(args.pop("t_end"), **args)


@pytest.mark.parametrize("kw", [dict(), dict(model="cubic"), dict(model="cubic", keep_constant=True)])
def test_simulate_without_W0_starts_at_rest_at_the_models_own_equilibrium(kw):
    """W0=None: the full model starts at its equilibrium W*; Eq. 45 without the constant load at
    W = 0 (it is written about the equilibrium); with the constant load at its own root, which the
    Taylor truncation of f (Eq. 30) puts within O(W*^2) of W* (measured 8e-11 relative)."""
    rom = ROM(presets.paper())
    Wstar = rom.equilibrium().u[0]
    tr = rom.simulate(1.0, method="LSODA", **kw)
    assert tr.status == 0
    expected = 0.0 if kw.get("model") == "cubic" and not kw.get("keep_constant") else Wstar
    assert tr.W[0] == pytest.approx(expected, rel=1e-8, abs=0.0)
    assert np.max(np.abs(tr.W - tr.W[0])) <= 1e-9 * abs(Wstar)  # at rest: it stays there
    if kw.get("keep_constant"):
        assert tr.W[0] != Wstar
