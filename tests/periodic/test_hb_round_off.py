"""Harmonic balance on fine FE meshes: the Newton updates reach round-off before tol (the FE's
condition number grows as n_elements^4), and the solve ends on the residual's round-off floor
instead of failing; the tip amplitude then converges at the Hermite elements' order 4."""

import numpy as np
import pytest

from deafm import presets
from deafm_fe import BeamFE

P = presets.paper().replace(c=0.1, phi_ac=20.0, phi_dc=100.0, Omega=41.0)


@pytest.fixture(scope="module")
def orbits():
    return {n: BeamFE(P, n).periodic_orbit(41.0, harmonics=3, stability="none") for n in (8, 16, 32, 64, 128)}


def test_fine_meshes_end_on_the_round_off_floor(orbits):
    # before: 32 and 64 elements raised SolverError ("did not converge in 40 Newton iterations",
    # last scaled update 3.2e-11 and 4.4e-11 against tol 1e-11) with the residual at 1e-16
    for n in (32, 64, 128):
        info = orbits[n].info
        assert info["converged_by"] == "round-off" and info["iterations"] <= 6, (n, info["update_history"])
        # the rounding floor of deafm.continuation.rounding_floor: the last update did not halve
        upd = info["update_history"]
        assert upd[-1] > 0.5 * upd[-2] and upd[-1] <= 1e-11 ** 0.5
    # that these orbits are converged, not stalled early, is the next test: the 32, 64 and 128
    # element orbits carry the order-4 convergence (a stall at 1e-9 would show as a bent slope)
    assert orbits[8].info["converged_by"] == "update"  # coarse meshes: the update test, as before


def test_tip_amplitude_converges_at_order_four(orbits):
    # cubic Hermite elements: nodal (tip) values converge as h^4; reference the 128-element orbit
    # (its own error ~1/16 of the 64-element one); measured slopes 3.99, 4.00
    ref = orbits[128].amplitude
    ns = np.array([8, 16, 32])
    err = np.array([abs(orbits[n].amplitude - ref) for n in ns])
    slopes = -np.diff(np.log(err)) / np.diff(np.log(ns))
    assert np.all(np.abs(slopes - 4.0) <= 0.3), slopes
