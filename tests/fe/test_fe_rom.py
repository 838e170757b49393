"""The linearised FE against the single-mode ROM (deafm_rom.ROM) on omega0."""

import pytest

from deafm_fe import BeamFE
from deafm import presets
from deafm_rom import ROM


@pytest.mark.parametrize("formulation", ["paper", "variational"])
def test_fe_and_rom_agree_on_omega0(formulation):
    p = presets.paper()
    fe_omega = BeamFE(p, 48, formulation).frequencies(1)[0]  # converged to ~1e-9 at 48 elements
    rom = ROM(p, formulation=formulation)
    om0 = rom.coefficients.omega0
    # one clamped-free mode cannot follow the shape change due to the voltage term (P/eta ~ 0.32
    # of Euler's load): measured |ROM - FE| / FE = 1.5e-4 ("paper"), 6.0e-4 ("variational")
    assert abs(om0 - fe_omega) / fe_omega < 1e-3
    if formulation == "variational":
        # symmetric problem: one-mode Galerkin is Rayleigh-Ritz, an upper bound on the exact omega_1
        assert om0 > fe_omega
    assert rom.frequencies(1)[0] == pytest.approx(om0, rel=1e-6)


def test_fe_and_rom_agree_without_voltage_to_the_lifting_effect():
    # no voltage: phi_1 is the exact first mode of the bare beam, only the tiny tip spring differs
    p = presets.paper(phi_dc=0.0)
    fe_omega = BeamFE(p, 48).frequencies(1)[0]
    om0 = ROM(p).coefficients.omega0
    assert abs(om0 - fe_omega) / fe_omega < 1e-6
