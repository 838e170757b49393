"""The periodic verbs on the ROM and the FE at the paper's voltages (c = 0.1, phi_ac = 20 V)."""

import numpy as np
import pytest

from deafm import presets
from deafm.periodic import Branch, PeriodicOrbit, StabilityChart
from deafm_fe import BeamFE
from deafm_rom import ROM

P = presets.paper().replace(c=0.1, phi_ac=20.0)


@pytest.fixture(scope="module")
def rom1():
    return ROM(P, n_modes=1)


@pytest.fixture(scope="module")
def tongue(rom1):
    return rom1.frequency_response((81.8, 82.8), harmonics=5, max_points=120)


def test_rom_principal_tongue_from_branch_and_chart_agree(rom1, tongue):
    """The trivial branch's period doublings (HB + Hill, Brent on |mu| = 1) against the stability
    chart's boundaries at phi_ac = 20 V (static equilibrium, Gauss monodromy, bisection)."""
    assert isinstance(tongue, Branch) and tongue.end_reason == "range done"
    pd = [b.Omega for b in tongue.bifurcations if b.kind == "period-doubling"]
    assert len(pd) == 2 and pd[0] < 2 * rom1.coefficients.omega0 < pd[1]
    ch = rom1.stability_chart(Omega=np.linspace(81.8, 82.8, 11), phi_ac=np.array([19.0, 20.0, 21.0]),
                              n_steps=96, stages=3)
    assert isinstance(ch, StabilityChart) and ch.info["kinds"] == ["period-doubling"] * 2
    edges = sorted(b[1, 0] for b in ch.boundaries)  # the phi_ac = 20 V row
    # the trivial orbit carries the small forced response; the chart linearises about the static state
    assert np.max(np.abs(np.subtract(pd, edges))) < 1e-4


def test_rom_softening_subharmonic_branch(tongue):
    """Paper formulation (softening): the period-doubled branch bifurcates subcritically (towards
    lower Omega) and is unstable at first."""
    (child,) = tongue.children
    assert child.orbits[0].info["subharmonic"] == 2
    assert child.values[0] < tongue.bifurcations[0].Omega and not child.stable[0]
    assert child.amplitude.max() > 1e3 * tongue.amplitude.max()


def test_rom_multiple_scales_branch(rom1):
    """Eq. 46 is the small-forcing limit of the cubic model Eq. 45 about W = 0: at phi_ac = 2 V its
    peak and the HB peak of the cubic model agree closely. (The full model about the deflected
    static state is forced also by the parametric term acting on the static deflection, which
    Eq. 45 drops with the constant load: its peak at 20 V is 17 times larger.)"""
    rom = ROM(P.replace(phi_ac=2.0), n_modes=1)
    ms = rom.multiple_scales_branch((40.0, 42.5))
    hb = rom.frequency_response((40.0, 42.5), harmonics=3, max_points=120, model="cubic")
    assert ms.end_reason == "range done" and ms.stable.all()
    assert abs(ms.amplitude.max() / hb.amplitude.max() - 1) < 2e-3
    assert abs(ms.Omega[np.argmax(ms.amplitude)] - hb.Omega[np.argmax(hb.amplitude)]) < 0.01
    # the existing Eq. 46 verb is unchanged
    fr = rom1.multiple_scales_response()
    assert fr.a.size > 0 and not isinstance(fr, Branch)


def test_rom_continuation_in_phi_ac(rom1):
    o = rom1.periodic_orbit(41.0, harmonics=3)
    assert isinstance(o, PeriodicOrbit)
    rom = ROM(P.replace(Omega=41.0), n_modes=1)
    br = rom.continuation("phi_ac", (20.0, 30.0), start=o, max_points=30)
    assert br.end_reason in ("range done", "point limit") and br.values[0] == 20.0
    assert br.amplitude[-1] > br.amplitude[0]  # the direct forcing F1 grows with phi_ac


def test_verbs_reject_bad_input(rom1):
    with pytest.raises(ValueError, match="Omega"):
        rom1.periodic_orbit(-1.0)
    with pytest.raises(ValueError, match="method"):
        rom1.periodic_orbit(41.0, method="collocation")
    with pytest.raises(ValueError, match="subharmonic"):
        rom1.periodic_orbit(41.0, subharmonic=4)
    with pytest.raises(ValueError, match="model"):
        rom1.periodic_orbit(41.0, model="quintic")
    with pytest.raises(ValueError, match="parameter"):
        rom1.continuation("L", (1.0, 2.0))


def test_fe_frequency_response_and_orbit():
    fe = BeamFE(P, n_elements=4)
    br = fe.frequency_response((40.5, 42.0), harmonics=3, max_points=40, ds_max=0.05, stability="monodromy")
    assert br.end_reason in ("range done", "point limit")
    i = int(np.argmax(br.amplitude))
    w1 = float(BeamFE(P.replace(phi_ac=0.0), n_elements=4).frequencies(1)[0].real)  # at the DC voltage
    assert abs(br.Omega[i] - w1) < 0.1  # the linear resonance, within the damping bandwidth c
    assert np.all(br.stable)


def test_rom_softening_branch_ends_at_contact(rom1):
    """Paper formulation: the subcritical period-doubled branch grows as Omega falls until the orbit
    reaches the contact distance -- the branch ends with the reason "contact"."""
    from deafm.constants import CONTACT_GAP

    br = rom1.frequency_response((78.0, 82.8), harmonics=5)
    (child,) = br.children
    assert child.end_reason == "contact"
    last = child.orbits[-1]
    assert CONTACT_GAP < last.min_gap < 1e-9
    assert last.tip.max() > 0.98 * P.Z and last.amplitude > 50e-9  # a swing of about +-Z


@pytest.mark.parametrize("parameter, rng", [("Z", (50e-9, 60e-9)), ("c", (0.05, 0.1)), ("phi_dc", (90.0, 100.0))])
def test_rom_continuation_in_other_parameters(parameter, rng):
    """Continuation from the system's value to the other end of the range; an interior point
    against a fresh HB solve of a ROM built at that parameter value."""
    rom = ROM(P.replace(Omega=41.0), n_modes=1)
    br = rom.continuation(parameter, rng, harmonics=3, max_points=60)
    assert br.end_reason == "range done" and br.values[-1] == rng[0]
    j = len(br) // 2
    v = float(br.values[j])
    fresh = ROM(P.replace(Omega=41.0, **{parameter: v}), n_modes=1).periodic_orbit(41.0, harmonics=3)
    assert abs(br.amplitude[j] / fresh.amplitude - 1) < 1e-8


def test_rom_multiple_scales_branch_jump_indices_bracket_the_jumps():
    """Each Eq. 46 jump is a fold between branch points index and index + 1 (they were all stored
    with index 0): its amplitude lies between theirs, and it sits where the stability flag flips."""
    rom = ROM(P.replace(c=1e-4, phi_ac=50.0, Z=5e-9), n_modes=1)
    om0 = rom.coefficients.omega0
    ms = rom.multiple_scales_branch((om0 - 2.0, om0 + 1.0))
    assert len(ms.bifurcations) == 2
    for b in ms.bifurcations:
        i = b.index
        assert 0 < i < ms.amplitude.size - 1
        lo, hi = sorted(ms.amplitude[i:i + 2])
        assert lo <= b.amplitude <= hi, (i, b.amplitude, lo, hi)
        # the flag flips within one point of the jump (a vertical tangent of the slow flow)
        assert ms.stable[i - 1] != ms.stable[i + 2]
