"""Observables (deafm.observables) against hand-built signals and closed forms."""

import math

import numpy as np
import pytest

from deafm import presets
from deafm.observables import (energy_to_joules, first_harmonic, loop_work, observables_from_samples)

P = presets.paper()
L = P.L
#: a DMT version of the paper's beam, E* = 50 GPa (a stiff sample)
PD = P.replace(force_law="dmt", E_star=50e9)


def _grid(Omega, K=1, N=256):
    return 2.0 * np.pi * K / Omega * np.arange(K * N) / (K * N)


@pytest.mark.parametrize("lag_deg", [30.0, 150.0, 250.0])
def test_amplitude_phase_mean_of_a_distorted_harmonic(lag_deg):
    Om = 0.8
    t = _grid(Om, K=3, N=64)
    a, m = 4e-9, -1.5e-9  # metres
    ph = math.radians(lag_deg)
    # the first harmonic, plus 2nd and 3rd harmonics and a sub-harmonic that must not leak into it
    tip = (m + a * np.cos(Om * t - ph) + 0.3 * a * np.sin(2 * Om * t) + 0.2 * a * np.cos(3 * Om * t - 1.0)
           + 0.5 * a * np.cos(Om * t / 3.0 + 0.4))
    ob = observables_from_samples(P, Om, t, tip, P.Z - tip)
    assert ob.periods == 3
    assert ob.amplitude_m == pytest.approx(a, rel=1e-12)
    assert ob.amplitude == pytest.approx(a / L, rel=1e-12)
    assert ob.phase_deg == pytest.approx(lag_deg, abs=1e-9)
    assert ob.mean_m == pytest.approx(m, rel=1e-12)
    assert 0.0 <= ob.phase_deg < 360.0


def test_phase_lag_is_positive_for_a_delayed_response():
    Om = 2.0
    t = _grid(Om)
    # w(t) = cos(Omega (t - tau)): a delay tau lags by Omega tau
    tau = 0.1
    _, amp, lag = first_harmonic(t, np.cos(Om * (t - tau)), Om)
    assert amp == pytest.approx(1.0, rel=1e-13)
    assert lag == pytest.approx(math.degrees(Om * tau), abs=1e-10)
    # a lead (negative lag) maps into [0, 360)
    _, _, lead = first_harmonic(t, np.cos(Om * (t + tau)), Om)
    assert lead == pytest.approx(360.0 - math.degrees(Om * tau), abs=1e-10)


def test_min_gap_and_peak_forces_of_a_signal_into_dmt_contact():
    Om = 1.0
    N = 512
    t = _grid(Om, N=N)  # includes Omega t = pi, the minimum
    g0, G = 0.3e-9, 0.6e-9  # gap from -0.3 nm (indentation, inside a0 = 0.165 nm) to 0.9 nm
    gap = g0 + G * np.cos(Om * t)
    tip = P.Z - gap
    ob = observables_from_samples(PD, Om, t, tip, gap)
    D = g0 - G
    assert ob.min_gap_m == pytest.approx(D, rel=1e-12)
    # the dimensional DMT law by hand (docs/reference.md#tip-sample-laws)
    att = PD.H * PD.R / (6.0 * PD.a0**2)
    rep = (4.0 / 3.0) * PD.E_star * math.sqrt(PD.R) * (PD.a0 - D) ** 1.5 - att
    assert rep > 0
    assert ob.f_peak_att_N == pytest.approx(att, rel=1e-12)
    assert ob.f_peak_rep_N == pytest.approx(rep, rel=1e-12)
    # conservative law: E_ts = 0 up to quadrature (an even-in-time signal gives 0 by symmetry, so
    # the check uses an asymmetric one), against the loop's scale (peak forces x gap range)
    t2 = _grid(Om, N=2048)
    g2 = g0 + G * np.cos(Om * t2) + 0.25 * G * np.sin(2 * Om * t2 + 0.3)
    ob2 = observables_from_samples(PD, Om, t2, P.Z - g2, g2)
    scale = (ob2.f_peak_att_N + ob2.f_peak_rep_N) * (g2.max() - g2.min())
    assert ob2.f_peak_rep_N > 0 and abs(ob2.E_ts_J) < 1e-7 * scale
    # the virial by hand: mean of F(g(t)) w(L, t), dimensional
    s = np.clip(PD.a0 - gap, 0.0, None)
    F = np.where(gap >= PD.a0, PD.H * PD.R / (6 * gap**2),
                 att - (4.0 / 3.0) * PD.E_star * math.sqrt(PD.R) * s**1.5)
    # abs=0: the virial is ~4e-16 J, below pytest.approx's default absolute tolerance 1e-12
    assert ob.virial_J == pytest.approx(float(np.mean(F * tip)), rel=1e-9, abs=0)


def test_damping_energy_is_per_drive_cycle():
    """E_damp = (1/K) int_0^{K T} u_t^T C u_t dt: a constant power p over K = 3 periods gives p T."""
    Om, K, p = 1.7, 3, 0.25
    t = _grid(Om, K=K, N=64)
    gap = 20e-9 + 5e-9 * np.cos(Om * t)
    ob = observables_from_samples(P, Om, t, P.Z - gap, gap, damping_power=np.full(t.shape, p))
    assert ob.periods == K
    assert ob.E_damp == pytest.approx(p * 2.0 * math.pi / Om, rel=1e-12, abs=0)


def test_vdw_far_signal_has_no_repulsion_and_conservative_loop():
    Om = 1.3
    t = _grid(Om)
    gap = 20e-9 + 5e-9 * np.cos(Om * t) + 1e-9 * np.cos(2 * Om * t)
    ob = observables_from_samples(P, Om, t, P.Z - gap, gap)
    gmin = float(np.min(gap))
    assert ob.f_peak_rep_N == 0.0
    assert ob.f_peak_att_N == pytest.approx(P.H * P.R / (6 * gmin**2), rel=1e-12)
    # smooth conservative loop: E_ts vanishes to rounding
    assert abs(ob.E_ts_J) < 1e-12 * ob.f_peak_att_N * 12e-9


def test_loop_work_is_the_area_of_an_ellipse():
    th = 2 * np.pi * np.arange(64) / 64
    A, F1, span = 3.0, 0.7, 5.0
    x = 1.0 + A * np.cos(th)
    F = 2.0 + F1 * np.sin(th)  # higher while x falls: dissipative
    assert loop_work(F, x, span) == pytest.approx(math.pi * A * F1, rel=1e-13)
    assert loop_work(F[::-1], x[::-1], span) == pytest.approx(-math.pi * A * F1, rel=1e-13)
    # a single-valued (conservative) F(x) encloses nothing
    assert abs(loop_work(np.exp(-x), x, span)) < 1e-12


@pytest.mark.parametrize("N", [256, 2048])
def test_loop_work_of_a_hysteretic_step_loop(N):
    """Adhesion hysteresis: an extra pull dF towards the sample while the tip withdraws (x falling);
    the loop's area is dF (x_max - x_min) = 2 A dF."""
    th = 2 * np.pi * np.arange(N) / N
    A, dF = 2.0, 0.3
    x = A * np.cos(th)
    F = -x + np.where(np.sin(th) > 0, dF, 0.0)
    E = loop_work(F, x, 1.0)
    # trapezoid on the kinked integrand dF A max(sin, 0): h sum sin(j h) = h cot(h / 2), i.e. a
    # relative error h^2 / 12 = pi^2 / (3 N^2) to leading order (h = 2 pi / N), from below
    assert E < 2 * A * dF
    assert E == pytest.approx(2 * A * dF, rel=1.01 * math.pi**2 / (3 * N**2))


def test_energy_units():
    F, x = 0.37, 2.1e-3
    assert float(energy_to_joules(P, F * x)) == pytest.approx(
        float(P.force_to_newtons(F)) * float(P.to_metres(x)), rel=1e-14)


@pytest.mark.parametrize("kwargs, match", [
    (dict(params=None), "params"),
    (dict(Omega=0.0), "Omega"),
    (dict(t=np.sort(np.random.default_rng(1).uniform(0, 6, 64))), "uniform"),
    (dict(t=np.linspace(0, 5.0, 64, endpoint=False)), "whole drive periods"),
    (dict(tip=np.zeros(10)), "tip"),
    (dict(gap=np.full(64, np.nan)), "gap"),
])
def test_bad_samples_raise(kwargs, match):
    Om = 1.0
    t = _grid(Om, N=64)
    args = dict(params=P, Omega=Om, t=t, tip=np.zeros(64), gap=np.full(64, P.Z))
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        observables_from_samples(**args)


def test_loop_work_rejects_mismatched_shapes():
    with pytest.raises(ValueError, match="F and x"):
        loop_work(np.zeros(8), np.zeros(9), 1.0)


def test_vdw_signal_into_contact_raises():
    t = _grid(1.0, N=64)
    gap = 1e-9 * np.cos(t)
    with pytest.raises(ValueError, match="gap"):
        observables_from_samples(P, 1.0, t, P.Z - gap, gap)
