"""Model-level arguments (issue 9): each bad value is a ValueError naming the argument, its value
and what is allowed; limits (n_elements, n_modes) state their reason; divergence is an event."""

import numpy as np
import pytest

from deafm import presets
from deafm_fe import BeamFE
from deafm_fe.beam import MAX_ELEMENTS
from deafm_rom import ROM
from deafm_rom.rom import MAX_MODES

P = presets.paper()


@pytest.fixture(scope="module")
def fe():
    return BeamFE(P, n_elements=4)


@pytest.fixture(scope="module")
def rom():
    return ROM(P)


def test_one_element_beam_works_and_matches_the_cantilever_formula():
    # one cubic Hermite element is exact for a tip-loaded linear cantilever: w(1) = P / (3 eta)
    p = P.replace(H=0.0, phi_dc=0.0)
    fe1 = BeamFE(p, n_elements=1, tip_load=lambda t: 1e-3)
    assert fe1.tip(fe1.equilibrium().u) == pytest.approx(1e-3 / (3 * p.nondim.eta), rel=1e-6)
    assert fe1.frequencies(2).shape == (2,)
    assert BeamFE(P, n_elements=1).simulate(0.1).status == 0


@pytest.mark.parametrize("value", [None, 0, -3, 2.5, "8", True])
def test_n_elements_is_named(value):
    with pytest.raises(ValueError, match=r"n_elements must be an integer >= 1.*got " + repr(value)[:2]):
        BeamFE(P, n_elements=value)


def test_n_elements_limit_states_the_round_off_reason_and_force_overrides():
    with pytest.raises(ValueError, match=rf"n_elements = {MAX_ELEMENTS + 1} exceeds the round-off limit.*h\^-4.*force=True"):
        BeamFE(P, n_elements=MAX_ELEMENTS + 1)
    assert BeamFE(P, n_elements=MAX_ELEMENTS + 1, force=True).n_elements == MAX_ELEMENTS + 1
    with pytest.raises(ValueError, match="force must be True or False"):
        BeamFE(P, n_elements=4, force="yes")


def test_n_modes_limit_states_the_memory_estimate():
    with pytest.raises(ValueError, match=r"n_modes = 200 exceeds MAX_MODES = 64.*44.8 GB"):
        ROM(P, n_modes=200)
    with pytest.raises(ValueError, match=r"n_modes = 200 needs about 44.8 GB"):
        ROM(P, n_modes=200, force=True) if 44.8e9 > _memory() else pytest.skip("machine has > 45 GB")
    assert MAX_MODES == 64


def _memory():
    import os

    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


@pytest.mark.parametrize("options, match", [
    ({"scheme": "BDF", "rtol": -1}, r"rtol must be a number in \[100 eps, 1\), got -1"),
    ({"scheme": "Radau", "rtol": 2.0}, r"rtol must be .*got 2.0"),
    ({"scheme": "Radau", "atol": 0.0}, r"atol must be a finite number > 0, got 0.0"),
    ({"dt": "x"}, r"dt must be a finite number > 0 or None .*got 'x'"),
    ({"dt": float("nan")}, r"dt must be .*got nan"),
    ({"max_newton": 0}, r"max_newton must be an integer >= 1 .*got 0"),
    ({"max_newton": 2.5}, r"max_newton must be an integer >= 1 .*got 2.5"),
    ({"newton_tol": 0.0}, r"newton_tol must be a number in \(0, 1\).*got 0.0"),
    ({"rho_inf": 1.5}, r"rho_inf must be a number in \[0, 1\], got 1.5"),
    ({"energy": "no"}, r"energy must be True or False, got 'no'"),
    ({"scheme": 3}, r"scheme must be 'generalized-alpha' or one of"),
    ({"max_step": -1.0}, r"max_step must be a number > 0"),
    ({"snapshots": 0}, r"snapshots must be a positive integer"),
])
def test_fe_simulate_options_are_named(fe, options, match):
    with pytest.raises(ValueError, match=match):
        fe.simulate(0.1, **options)


@pytest.mark.parametrize("t_end", [0.0, -1.0, float("inf"), "1", None])
def test_fe_simulate_t_end(fe, t_end):
    with pytest.raises(ValueError, match=r"t_end must be a finite number > 0"):
        fe.simulate(t_end)


@pytest.mark.parametrize("options, match", [
    ({"rtol": 2}, r"rtol must be in \[100 \* machine epsilon = 2.22e-14, 1\).*got 2"),
    ({"rtol": 1.0}, r"rtol must be in .*got 1.0"),
    ({"atol": -1.0}, r"atol must be a finite number > 0, got -1.0"),
    ({"t_eval": 1}, r"t_eval as a point count must be >= 2"),
])
def test_rom_simulate_options_are_named(rom, options, match):
    with pytest.raises(ValueError, match=match):
        rom.simulate(1.0, **options)


def test_rom_amplitudes_are_non_negative(rom):
    with pytest.raises(ValueError, match=r"a \(the amplitude of Eq. 38\) must be >= 0, got \[-1.0\]"):
        rom.backbone([-1.0])
    with pytest.raises(ValueError, match=r"a0 .* must be >= 0, got -1.0"):
        rom.free_vibration([0.0, 1.0], -1.0)
    with pytest.raises(ValueError, match=r"a must be finite"):
        rom.backbone([np.nan])
    om = rom.backbone([0.0])
    assert om[0] == pytest.approx(rom.coefficients.omega0, rel=1e-15)


def test_rom_divergence_is_an_event_with_a_message_not_nan(rom):
    tr = rom.simulate(50.0, W0=5e-3)
    assert tr.status == 1 and tr.event.kind == "divergence", tr.message
    assert "diverged" in tr.message and "beam length" in tr.message
    assert np.all(np.isfinite(tr.W)) and np.all(tr.gap > 0)
    # the event sits where |w(1)| reached one beam length
    assert abs(tr.tip[-1]) == pytest.approx(P.L, rel=1e-6)
    # a bounded run is untouched by the divergence event
    assert rom.simulate(5.0, W0=1e-4).status == 0
