"""dRhat/dOmega of harmonic balance with a base drive (explicit Omega^2 Y cos(Omega t) load) against
a central difference of Rhat in Omega: the predictor/corrector of the frequency continuation and
the fold location use this column, so it must be exact (docs/reference.md#base-excitation)."""

import numpy as np
import pytest

from deafm import presets
from deafm.periodic.fourier import real_basis
from deafm.periodic.hb import hb_residual


def _systems():
    from deafm_fe import BeamFE
    from deafm_fe.periodic import FESystem

    p = presets.paper(y_base=2e-9, c=0.2, Omega=3.3)
    yield "fe", FESystem(BeamFE(p, 6).system)
    try:
        from deafm_rom import ROM
        from deafm_rom.periodic import ROMSystem
    except ImportError:  # pragma: no cover
        return
    yield "rom", ROMSystem(ROM(p, 2))


@pytest.mark.parametrize("which", ["fe", "rom"])
def test_domega_column_matches_central_difference(which):
    systems = dict(_systems())
    system = systems[which]
    basis = real_basis(3)
    rng = np.random.default_rng(3)
    x = 1e-6 * rng.standard_normal((2 * 3 + 1) * system.n)
    x[: system.n] += system.static_state()
    _, _, dOm = hb_residual(system, basis, 1, x)
    h = 1e-5 * system.Omega  # central difference: truncation ~h^2 ~ 1e-10 relative
    Rp = hb_residual(system.at(Omega=system.Omega + h), basis, 1, x, jacobian=False)[0]
    Rm = hb_residual(system.at(Omega=system.Omega - h), basis, 1, x, jacobian=False)[0]
    fd = (Rp - Rm) / (2 * h)
    scale = np.max(np.abs(fd))
    assert scale > 0
    assert np.max(np.abs(dOm - fd)) <= 1e-6 * scale
