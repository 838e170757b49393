"""FE backbone (free, undamped orbits continued in amplitude) against the ROM's Eq. 39 and the
ROM's own HB backbone with 1 and 4 modes; the softening (paper) / hardening (variational) verdict."""

import numpy as np
import pytest

from deafm import presets
from deafm.periodic.backbone import backbone_orbits
from deafm_fe import BeamFE
from deafm_rom import ROM
from deafm_rom.periodic import ROMSystem

P = presets.paper().replace(c=0.1, phi_ac=20.0)  # the verbs impose c = 0, phi_ac = 0
A = np.array([2e-9, 10e-9, 20e-9])  # tip amplitudes (m)


@pytest.mark.parametrize("form, sign", [("paper", -1), ("variational", +1)])
def test_fe_backbone_against_rom(form, sign):
    fe = BeamFE(P, n_elements=8, formulation=form)
    om = fe.backbone(A)
    om0 = fe.backbone(np.array([1e-12]))[0]  # the linear limit
    shift = om - om0
    assert np.all(np.sign(shift) == sign)  # softening with the paper's BC, hardening variational
    assert abs(shift[2] / shift[1] - 4.0) < 0.05  # quadratic in the amplitude (Eq. 39's form)
    free = P.replace(c=0.0, phi_ac=0.0)
    rom4 = ROMSystem(ROM(free, n_modes=4, formulation=form))
    om4, orbits = backbone_orbits(rom4, np.concatenate([[1e-12], A]) / P.L)
    assert max(abs(o["mu"]) for o in orbits) < 1e-12  # the unfolding damping vanishes
    assert np.max(np.abs((om4[1:] - om4[0]) / shift - 1)) < 5e-3
    # Eq. 39 (one mode, multiple scales) against the same ROM by HB: second order in a
    rom1 = ROM(free, n_modes=1, formulation=form)
    eq39 = rom1.backbone(A / (abs(float(rom1.p[0])) * P.L)) - rom1.coefficients.omega0
    om1, _ = backbone_orbits(ROMSystem(rom1), np.concatenate([[1e-12], A]) / P.L)
    assert np.max(np.abs((om1[1:] - om1[0]) / eq39 - 1)) < 5e-3


def test_backbone_rejects_bad_amplitudes():
    fe = BeamFE(P, n_elements=4)
    with pytest.raises(ValueError, match="amplitudes"):
        fe.backbone([1e-9, -1e-9])
