"""Gauss integrator order, shooting vs harmonic balance, Hill vs monodromy multipliers (ROM and FE)."""

import math

import numpy as np
import pytest

from deafm import presets
from deafm.periodic.api import periodic_orbit
from deafm.periodic.examples import Oscillator
from deafm.periodic.gauss import integrate, tableau
from deafm_fe import BeamFE
from deafm_fe.periodic import FESystem
from deafm_rom import ROM
from deafm_rom.periodic import ROMSystem


@pytest.mark.parametrize("s", [2, 3])
def test_tableau_order_conditions(s):
    a, b, c = tableau(s)
    for q in range(1, 2 * s + 1):  # quadrature exact to degree 2s - 1
        assert abs(b @ c ** (q - 1) - 1.0 / q) < 1e-14
    assert np.allclose(a.sum(axis=1), c, atol=1e-15)


@pytest.mark.parametrize("stages", [2, 3])
def test_gauss_order_is_2s(stages):
    """Damped forced linear oscillator x'' + c x' + k x = F cos(W t): closed-form solution
    (homogeneous + particular); global error at t = 4 against the step, log-log slope."""
    c, k, F, W = 0.2, 4.0, 1.0, 1.7
    s = Oscillator(c=c, k=k, F=F, Omega=W)
    # particular solution X cos + Y sin; homogeneous fitted to x(0) = 1, x'(0) = 0
    den = (k - W * W) ** 2 + (c * W) ** 2
    X, Y = F * (k - W * W) / den, F * c * W / den
    wd = math.sqrt(k - c * c / 4)
    A = 1.0 - X
    B = (0.0 - W * Y + c / 2 * A) / wd
    T = 4.0

    def exact(t):
        return math.exp(-c * t / 2) * (A * math.cos(wd * t) + B * math.sin(wd * t)) + X * math.cos(W * t) + Y * math.sin(W * t)

    steps = np.array([10, 20, 40, 80])
    err = [abs(integrate(s, [1.0], [0.0], 0.0, T, int(m), stages=stages)[0][0] - exact(T)) for m in steps]
    slope = np.polyfit(np.log(T / steps), np.log(err), 1)[0]
    assert abs(slope - 2 * stages) < 0.3, (slope, err)


def test_sensitivity_is_exact_derivative_of_discrete_map():
    s = Oscillator(c=0.1, k=1.0, gamma=0.8, F=0.3, Omega=1.2)
    y0 = np.array([0.4, -0.2])
    _, _, Phi, _ = integrate(s, y0[:1], y0[1:], 0.0, 3.0, 30, sensitivity=True)
    h = 1e-6
    fd = np.zeros((2, 2))
    for i in range(2):
        e = np.zeros(2)
        e[i] = h
        up = integrate(s, (y0 + e)[:1], (y0 + e)[1:], 0.0, 3.0, 30)
        dn = integrate(s, (y0 - e)[:1], (y0 - e)[1:], 0.0, 3.0, 30)
        fd[:, i] = (np.concatenate(up[:2]) - np.concatenate(dn[:2])) / (2 * h)
    assert np.max(np.abs(Phi - fd)) < 1e-8


def test_duffing_hb_and_shooting_agree_with_multipliers():
    s = Oscillator(c=0.1, k=1.0, gamma=0.5, F=0.15, Omega=1.3)
    guess = np.zeros(2 * 15 + 1)
    guess[1] = 0.4
    hb = periodic_orbit(s, 1.3, harmonics=15, guess=guess)
    sh = periodic_orbit(s, 1.3, method="shooting", guess=hb, n_steps=256)
    assert abs(sh.amplitude / hb.amplitude - 1) < 1e-9
    assert np.allclose(np.sort_complex(hb.multipliers), np.sort_complex(sh.multipliers), atol=1e-8)


@pytest.fixture(scope="module")
def rom_sys():
    return ROMSystem(ROM(presets.paper().replace(c=0.1, phi_ac=20.0), n_modes=2))


def test_rom_hb_vs_shooting_amplitude(rom_sys):
    """Near the linear resonance (the AC forcing F1): HB (H = 9) and shooting (192 Gauss steps)."""
    hb = periodic_orbit(rom_sys, 41.05, harmonics=9)
    sh = periodic_orbit(rom_sys, 41.05, method="shooting", n_steps=192)
    assert hb.amplitude > 1e-13
    assert abs(sh.amplitude / hb.amplitude - 1) < 1e-8
    assert abs(hb.harmonics[1] - sh.harmonics[1]) < 1e-8 * abs(hb.harmonics[1])


def test_rom_hill_and_monodromy_agree_in_the_principal_tongue(rom_sys):
    """Omega = 2 omega0 at the paper's voltages: the trivial response is unstable, by a
    multiplier through -1 (Hill's method against the variational monodromy)."""
    hill = periodic_orbit(rom_sys, 82.24, harmonics=7, stability="hill")
    mono = periodic_orbit(rom_sys, 82.24, harmonics=7, stability="monodromy", n_steps=256)
    assert not hill.stable and not mono.stable
    assert hill.multipliers[0].real < -1.0 and abs(hill.multipliers[0].imag) < 1e-9
    assert np.allclose(np.sort_complex(hill.multipliers), np.sort_complex(mono.multipliers), atol=1e-6)


def test_rom_cubic_model_orbit(rom_sys):
    rom1 = ROM(presets.paper().replace(c=0.1, phi_ac=20.0), n_modes=1)
    cub = ROMSystem(rom1, "cubic")
    hb = periodic_orbit(cub, 41.0, harmonics=5)
    sh = periodic_orbit(cub, 41.0, method="shooting", n_steps=192)
    assert abs(sh.amplitude / hb.amplitude - 1) < 1e-8
    # forced linear response of Eq. 45 at a small AC voltage (parametric and cubic terms negligible):
    # F1 / |omega0^2 - Omega^2 + i C Omega|
    rom1 = ROM(presets.paper().replace(c=0.1, phi_ac=0.5), n_modes=1)
    hb = periodic_orbit(ROMSystem(rom1, "cubic"), 41.0, harmonics=5)
    c = rom1.coefficients
    lin = abs(c.F1) / abs(c.omega0**2 - 41.0**2 + 1j * c.C_bar * 41.0) * abs(float(rom1.p[0])) * rom1.params.L
    assert abs(hb.amplitude / lin - 1) < 1e-4


def test_fe_hb_vs_shooting_and_hill_vs_monodromy():
    fe = BeamFE(presets.paper().replace(c=0.1, phi_ac=20.0), n_elements=16)
    s = FESystem(fe.system)
    hb = periodic_orbit(s, 41.0, harmonics=5)
    sh = periodic_orbit(s, 41.0, method="shooting", guess=hb, n_steps=128)
    assert abs(sh.amplitude / hb.amplitude - 1) < 1e-6
    # at Omega = 2 omega1 the first mode's multipliers sit near -1 (the mesh's unresolved high modes
    # differ between the two discretisations and are left out)
    Om = 2.0 * float(fe.frequencies(1)[0].real)
    hill = periodic_orbit(s, Om, harmonics=2, stability="hill")
    mono = periodic_orbit(s, Om, harmonics=2, stability="monodromy", n_steps=256)
    mh = hill.multipliers[np.argsort(np.abs(hill.multipliers + 1))[:2]]
    mm = mono.multipliers[np.argsort(np.abs(mono.multipliers + 1))[:2]]
    assert np.max(np.abs(mh + 1)) < 0.05
    assert np.allclose(np.sort_complex(mh), np.sort_complex(mm), atol=1e-6)


def test_one_third_subharmonic_of_duffing_hb_and_shooting():
    """A stable 1/3 subharmonic (base frequency Omega/3) of a strongly forced Duffing oscillator:
    HB (nu = 3) and shooting over 3 forcing periods agree; the nu = 1 response from rest has no
    Omega/3 content and a smaller amplitude."""
    s = Oscillator(c=0.02, k=1.0, gamma=1.0, F=3.0, Omega=3.6)
    g = np.zeros(2 * 24 + 1)
    g[1], g[5] = 1.0, s.F / (1 - s.Omega**2)
    hb = periodic_orbit(s, 3.6, harmonics=24, subharmonic=3, guess=g)
    assert abs(hb.harmonics[1]) > 0.5 and hb.stable and abs(hb.period - 3 * 2 * np.pi / 3.6) < 1e-12
    sh = periodic_orbit(s, 3.6, method="shooting", subharmonic=3, guess=hb, n_steps=3 * 128)
    assert abs(sh.amplitude / hb.amplitude - 1) < 1e-8
    assert np.allclose(np.sort_complex(hb.multipliers), np.sort_complex(sh.multipliers), atol=1e-7)
    one = periodic_orbit(s, 3.6, harmonics=9)
    assert one.amplitude < 0.5 * hb.amplitude
