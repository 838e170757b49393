"""presets.tapping(): the base drive's closed-form calibration (free tip amplitude 10 nm at
resonance, Q = 100), the reduced modulus, and its parameters."""

import math

import pytest

from deafm import presets
from deafm_rom import ROM


def test_transmissibility_closed_form():
    """|phi1(1) int phi1| = 4 sigma1 / beta1 for the unit-norm clamped-free mode, with
    sigma1 = (sinh b - sin b) / (cosh b + cos b): the classical 1.566 of base excitation."""
    b = 1.8751040687119611
    sigma = (math.sinh(b) - math.sin(b)) / (math.cosh(b) + math.cos(b))
    assert presets.base_transmissibility() == pytest.approx(4 * sigma / b, rel=1e-12)


def test_tapping_calibration():
    """The one-mode linear base-excited response at the preset's Omega, c, y_base: the tip
    amplitude |phi1(1)| Omega^2 Y int phi1 / |omega1^2 - Omega^2 + i c Omega| is 10 nm, with
    omega1 from the ROM's Galerkin coefficients (Eq. 28) without the tip force, and Q = 100."""
    p = presets.tapping()
    w1 = ROM(p.replace(H=0.0, force_law="vdw")).coefficients.omega0
    assert p.Omega == pytest.approx(w1, rel=1e-12)
    assert w1 / p.c == pytest.approx(100.0, rel=1e-12)
    nd = p.nondim
    tip = presets.base_transmissibility() * p.Omega**2 * nd.Y / abs(w1**2 - p.Omega**2 + 1j * p.c * p.Omega)
    assert tip * p.L == pytest.approx(10e-9, rel=1e-9)
    assert p.y_base == pytest.approx(10e-9 / (1.5659835 * 100), rel=1e-6)
    assert p.force_law == "dmt" and p.a0 == 0.165e-9
    # the tip force at the preset's Z moves omega1 by a few 1e-6 only: the calibration holds
    assert abs(ROM(p).coefficients.omega0 / w1 - 1) < 1e-5


def test_reduced_modulus():
    # identical bodies: E* = E / (2 (1 - nu^2))
    assert presets.reduced_modulus(2e9, 0.3, 2e9, 0.3) == pytest.approx(2e9 / (2 * 0.91), rel=1e-14)
    e = presets.tapping().E_star
    assert 3.2e9 < e < 3.4e9  # silicon on polystyrene, dominated by the polymer's E / (1 - nu^2)
    assert e == pytest.approx(presets.POLYSTYRENE_E / (1 - 0.33**2), rel=0.02)
    with pytest.raises(ValueError, match="E_s must be"):
        presets.reduced_modulus(169e9, 0.27, 0.0, 0.33)
    with pytest.raises(ValueError, match="nu_t must be"):
        presets.reduced_modulus(169e9, 0.6, 3e9, 0.33)


def test_tapping_registered_and_changes():
    assert presets.get("tapping") == presets.tapping()
    assert presets.tapping(Z=20e-9).Z == 20e-9


def test_tapping_free_amplitude_rom_and_fe():
    """With the base drive of the models (docs/reference.md#base-excitation): the periodic response
    at the preset's Omega has a tip amplitude of about 10 nm (measured 9.99 nm ROM 1 mode, 10.05 nm
    FE 16 elements: the higher modes' quasi-static share), far from the sample at Z = 60 nm."""
    from deafm_fe import BeamFE

    p = presets.tapping()
    for model in (ROM(p), BeamFE(p, n_elements=8)):
        o = model.periodic_orbit(p.Omega, harmonics=5)
        assert o.amplitude == pytest.approx(10e-9, rel=0.01), type(model).__name__
        assert o.min_gap > 45e-9  # free: the DMT law's contact is far away
