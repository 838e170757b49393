"""The periodic engine with a moving holder and a non-singular law, on the toy oscillator, and the
orbit and trajectory observables against closed forms of the linear oscillator."""

import math

import numpy as np
import pytest

from deafm import presets
from deafm.periodic.api import frequency_response, periodic_orbit
from deafm.periodic.backbone import backbone_orbits
from deafm.periodic.branches import _min_gap
from deafm.periodic.chart import stability_chart
from deafm.periodic.examples import Oscillator
from deafm.periodic.fourier import real_basis
from deafm.results import Trajectory

P = presets.paper()
L = P.L
Zn = P.Z / L  # nondimensional separation of the paper's beam


def _linear(k, c, Om, load):
    """Complex amplitude of u'' + c u' + k u = load cos(Omega t): u = Re(U exp(i Omega t))."""
    return load / (k - Om * Om + 1j * c * Om)


@pytest.mark.parametrize("method", ["hb", "shooting"])
@pytest.mark.parametrize("drive", ["force", "base"])
def test_linear_orbit_amplitude_phase_and_damping_energy(method, drive):
    k, c, Om = 1.0, 0.1, 0.9
    F, Y = (1e-5, 0.0) if drive == "force" else (0.0, 2e-5)
    osc = Oscillator(c=c, k=k, F=F, Y=Y, Omega=Om, Z=Zn, params=P)
    orb = periodic_orbit(osc, Om, harmonics=5, method=method)
    U = _linear(k, c, Om, F + Om * Om * Y)
    A = abs(U)
    ob = orb.observables()
    assert ob.amplitude == pytest.approx(A, rel=1e-9)
    assert ob.amplitude_m == pytest.approx(A * L, rel=1e-9)
    assert ob.phase_deg == pytest.approx(math.degrees(-np.angle(U)), abs=1e-7)
    # damping energy per cycle of a linear oscillator: pi c Omega A^2
    assert ob.E_damp == pytest.approx(math.pi * c * Om * A * A, rel=1e-9)
    assert ob.E_damp_J == pytest.approx(math.pi * c * Om * A * A * P.mu * P.I / P.L, rel=1e-9)
    # the gap is Z - tip_abs, tip_abs = tip + y_b(t) L
    assert np.max(np.abs(orb.gap - (P.Z - orb.tip_abs))) <= 1e-12 * P.Z
    yb = Y * np.cos(Om * orb.t) * L
    assert np.max(np.abs(orb.tip_abs - orb.tip - yb)) <= 1e-12 * P.Z
    # the minimum gap: Z - |Y + U| (the holder and the deflection add as phasors), to the sampling
    gmin = Zn - abs(Y + U)
    assert ob.min_gap == pytest.approx(gmin, abs=1e-3 * abs(Y + U))


def test_branch_min_gap_uses_the_sample_time():
    k, c, Om, Y = 1.0, 0.1, 0.95, 3e-5
    osc = Oscillator(c=c, k=k, Y=Y, Omega=Om, Z=Zn)
    orb = periodic_orbit(osc, Om, harmonics=3)
    basis = real_basis(3)
    U = _linear(k, c, Om, Om * Om * Y)
    g = _min_gap(osc, orb.info["x"], basis)
    assert g == pytest.approx(Zn - abs(Y + U), abs=1e-3 * abs(Y + U))
    # a static-Z shortcut would give Z - |U|: different by more than the tolerance here
    assert abs((Zn - abs(U)) - g) > 1e-2 * abs(Y + U)


def test_singular_law_refuses_contact_nonsingular_goes_through():
    k, c, Om, F = 1.0, 0.2, 1.0, 0.1
    A = abs(_linear(k, c, Om, F))  # 0.5
    with pytest.raises(ValueError, match="gap"):  # the toy's gap, or the engine, refuses it
        periodic_orbit(Oscillator(c=c, k=k, F=F, Omega=Om, Z=0.5 * A, singular=True), Om,
                       harmonics=3, guess=np.array([0.0, 0.0, A, 0.0, 0.0, 0.0, 0.0]))
    orb = periodic_orbit(Oscillator(c=c, k=k, F=F, Omega=Om, Z=0.5 * A, singular=False), Om, harmonics=3)
    assert orb.min_gap == pytest.approx(0.5 * A - A, abs=1e-3 * A)  # negative: through the sample


def test_nonsingular_branch_does_not_stop_at_contact():
    osc = Oscillator(c=0.2, k=1.0, F=0.1, Omega=0.5, Z=0.3, singular=False)
    br = frequency_response(osc, (0.5, 1.5), harmonics=3, switch=False, stability="none")
    assert br.end_reason == "range done"
    assert min(o.min_gap for o in br.orbits) < 0
    sing = Oscillator(c=0.2, k=1.0, F=0.1, Omega=0.5, Z=0.3, singular=True)
    br2 = frequency_response(sing, (0.5, 1.5), harmonics=3, switch=False, stability="none")
    assert br2.end_reason == "contact"


def test_backbone_and_chart_refuse_a_moving_holder():
    osc = Oscillator(k=1.0, gamma=0.1, Y=1e-3, Omega=1.0)
    with pytest.raises(ValueError, match="y_base"):
        backbone_orbits(osc, [0.1])
    with pytest.raises(ValueError, match="y_base"):
        stability_chart(osc, [0.5, 1.0], [0.0, 0.1], parameter="eps")


def test_orbit_observables_need_params():
    orb = periodic_orbit(Oscillator(c=0.1, F=0.01, Omega=0.9), 0.9, harmonics=3)
    with pytest.raises(ValueError, match="params"):
        orb.observables()
    # the toy's lengths are nondimensional: the given Params' L makes them metres
    ob = orb.observables(P.replace(Z=1e6 * L))
    A = abs(_linear(1.0, 0.1, 0.9, 0.01))
    assert ob.amplitude == pytest.approx(A, rel=1e-9)
    assert ob.amplitude_m == pytest.approx(A * L, rel=1e-9)


def _trajectory(params, t, tip):
    nd = params.nondim
    gap = params.Z - tip - params.to_metres(nd.base(t))
    z = np.zeros_like(t)
    return Trajectory(t=t, W=z, Wdot=z, tip=tip, gap=gap, event=None, params=params)


def test_trajectory_observables_of_a_known_steady_state():
    p = P.replace(Omega=0.7, y_base=1e-9)
    Om = p.nondim.Omega
    T = 2 * np.pi / Om
    t = np.linspace(0.0, 12.3 * T, 6000)  # not aligned with the periods
    a, lag = 5e-9, math.radians(70.0)
    tip = 1e-9 + a * np.cos(Om * t - lag) + 0.1 * a * np.cos(2 * Om * t) + 2e-9 * np.exp(-t / T)
    tr = _trajectory(p, t, tip)
    ob = tr.observables(periods=3)
    assert ob.periods == 3
    # the last 3 periods: the decaying transient is down to 2 nm exp(-9.3) = 1.8e-13 m
    assert ob.amplitude_m == pytest.approx(a, rel=1e-5)
    assert ob.phase_deg == pytest.approx(70.0, abs=1e-3)
    assert ob.mean_m == pytest.approx(1e-9, rel=1e-3)
    assert ob.E_damp is None
    assert ob.min_gap_m == pytest.approx(float(np.min(tr.gap[t >= t[-1] - 3 * T])), rel=1e-6)
    with pytest.raises(ValueError, match="periods"):
        tr.observables(periods=13)
    with pytest.raises(ValueError, match="periods"):
        tr.observables(periods=0)


def test_trajectory_without_drive_frequency_raises():
    t = np.linspace(0.0, 50.0, 500)
    p0 = P.replace(Omega=0.0)
    with pytest.raises(ValueError, match="drive frequency"):
        _trajectory(p0, t, 1e-9 * np.cos(t)).observables()
    p1 = P.replace(Omega=1e5, phi_ac=0.0, y_base=0.0)
    with pytest.raises(ValueError, match="no drive"):
        _trajectory(p1, t, 1e-9 * np.cos(t)).observables()


def test_vectorised_gaps_equal_the_systems_gap_at_each_sample():
    from deafm.periodic.protocol import gap_at, gaps_at

    osc = Oscillator(Y=0.3, Omega=1.7, Z=2.0)
    rng = np.random.default_rng(3)
    U, t = rng.uniform(-1, 1, (20, 1)), rng.uniform(0, 10, 20)
    ref = np.array([osc.gap(U[j], t=t[j]) for j in range(20)])
    assert np.max(np.abs(gaps_at(osc, U, t) - ref)) <= 1e-15 * 4
    assert gap_at(osc, U[0], t[0]) == ref[0]
