"""Liouville's formula guards Hill's method under stability="auto".

det Phi(T) = exp(int_0^T tr A dt), tr A = -tr(M^{-1} C), for any linear periodic system: the
product of the exact multipliers is known without computing them. Hill's truncated spectrum can
select wrong exponents (period-doubled ROM orbits within ~0.4 nm of the sample: |mu| 0.04 where
the monodromy gives 46-70); "auto" then falls back to the monodromy.
"""

import math

import numpy as np
import pytest

from deafm import presets
from deafm.periodic import orbits
from deafm.periodic.api import periodic_orbit
from deafm.periodic.orbits import LIOUVILLE_TOL, liouville_defect
from deafm.periodic.examples import Oscillator
from deafm.periodic.fourier import real_basis
from deafm.periodic.hill import liouville_log_det
from deafm_rom import ROM
from deafm_rom.periodic import ROMSystem


def test_liouville_of_a_damped_oscillator_is_minus_c_T():
    # x'' + c x' + k x + gamma x^3 = F cos(W t): tr A = -c whatever the orbit, log det = -c T
    s = Oscillator(c=0.1, k=1.0, gamma=0.5, F=0.15, Omega=1.3)
    guess = np.zeros(2 * 15 + 1)
    guess[1] = 0.4
    orb = periodic_orbit(s, 1.3, harmonics=15, guess=guess, stability="monodromy", n_steps=256)
    basis = real_basis(15)
    x = orb.info["x"]
    assert liouville_log_det(orb.system, basis, 1, x) == pytest.approx(-0.1 * 2 * math.pi / 1.3, rel=1e-12)
    # the monodromy's multipliers (time integration) meet it: measured 6e-17
    assert liouville_defect(orb.system, basis, 1, x, orb.multipliers) < 1e-12


@pytest.fixture(scope="module")
def rom_sys():
    return ROMSystem(ROM(presets.paper().replace(c=0.1, phi_ac=20.0), n_modes=2))


def test_hill_meets_liouville_on_a_rom_orbit_and_auto_keeps_it(rom_sys):
    # the state-dependent mass of the full model makes tr(M^-1 C) vary along the orbit
    orb = periodic_orbit(rom_sys, 82.24, harmonics=7)
    assert orb.info["stability_method"] == "hill"
    mono = periodic_orbit(rom_sys, 82.24, harmonics=7, stability="monodromy", n_steps=256)
    # measured defects: Hill 7e-16, the 256-step monodromy 1e-13 (bounds: 100x and 1e4x)
    basis = real_basis(7)
    x = orb.info["x"]
    assert liouville_defect(orb.system, basis, 1, x, orb.multipliers) < 1e-13
    assert liouville_defect(orb.system, basis, 1, x, mono.multipliers) < 1e-9


def test_auto_falls_back_to_the_monodromy_when_hill_breaks_liouville(rom_sys, monkeypatch):
    good = periodic_orbit(rom_sys, 82.24, harmonics=7, stability="monodromy")
    real_hill = orbits.hill_multipliers

    def wrong_selection(system, basis, nu, x):  # one exponent of a wrong copy: product off by e
        mu = real_hill(system, basis, nu, x).copy()
        mu[0] *= math.e
        return mu

    monkeypatch.setattr(orbits, "hill_multipliers", wrong_selection)
    orb = periodic_orbit(rom_sys, 82.24, harmonics=7)
    assert orb.info["stability_method"] == "monodromy"
    np.testing.assert_allclose(np.sort_complex(orb.multipliers), np.sort_complex(good.multipliers), atol=1e-12)
    assert LIOUVILLE_TOL < 1.0  # an error of a factor e in the product is always refused
