"""The multi-mode ROM's mass M(W) = I + f'(w1) Y1 p^T turns singular near the sample: the run ends in
a "singular-mass" event where det M = 1 + f' p.Y1 falls to MASS_FLOOR, located against the closed
form of the van der Waals lift, instead of a step-size failure of the integrator."""

import numpy as np
import pytest

from deafm import presets
from deafm_rom import ROM
from deafm_rom.integrate import MASS_FLOOR


def _event_gap(rom, det):
    # f = -eta3 / (eta g^2), f' = df/dw1 = -2 eta3 / (eta g^3) (g = Z - w1): det M = 1 + f' p.Y1 = det at
    # g^3 = 2 eta3 p.Y1 / (eta (1 - det))
    nd = rom.nd
    pY1 = float(rom.p @ np.atleast_1d(rom.coefficients.Y["Y1"]))
    return float(np.cbrt(2.0 * nd.eta3 * pY1 / (nd.eta * (1.0 - det)))) * rom.params.L


@pytest.mark.parametrize("Z", [1.2e-9, 1.0e-9])
def test_two_mode_jump_to_contact_ends_in_a_singular_mass_event(Z):
    rom = ROM(presets.ref42(Z=Z), n_modes=2)
    singular = _event_gap(rom, 0.0)
    assert singular > 0.165e-9  # above the contact distance: the lift breaks down first
    tr = rom.simulate(5.0, W0=0.0)
    assert tr.status == 1 and tr.event.kind == "singular-mass", tr.message
    assert "singular" in tr.message and "2 mode(s)" in tr.message
    # the event's gap against the closed form (solve_ivp locates events to ~4 eps in t)
    assert tr.event.gap == pytest.approx(_event_gap(rom, MASS_FLOOR), rel=1e-9)
    assert tr.gap[-1] == pytest.approx(tr.event.gap, rel=1e-12)
    assert np.all(np.isfinite(tr.W)) and np.all(np.isfinite(tr.Q))


def test_three_modes_reach_contact_first():
    # with 3 modes the singular gap (0.081 nm) lies below the contact distance: contact, as before
    rom = ROM(presets.ref42(Z=1.2e-9), n_modes=3)
    assert _event_gap(rom, 0.0) < 0.165e-9
    tr = rom.simulate(5.0, W0=0.0)
    assert tr.status == 1 and tr.event.kind == "contact"
