"""The FE residual and tangent at N states at once (the periodic engine's samples) against the
state-by-state routines of BeamSystem."""

import numpy as np
import pytest

from deafm import presets
from deafm_fe import BeamFE
from deafm_fe.periodic import FESystem

GRADED = np.r_[0.0, np.cumsum(np.linspace(1.0, 3.0, 7))] / np.sum(np.linspace(1.0, 3.0, 7))
CASES = {
    "paper": dict(p={}),
    "variational": dict(p={}, formulation="variational"),
    "ac+damping": dict(p=dict(c=0.3, phi_ac=20.0, Omega=5.0)),
    "base+dmt": dict(p=dict(y_base=2e-9, Omega=3.0, force_law="dmt", E_star=1e9, Z=3e-9)),
    "no-stretching": dict(p=dict(stretching=False)),
    "graded": dict(p=dict(phi_ac=10.0, Omega=2.0), mesh=GRADED),
}


def _states(s, m=7, seed=0):
    rng = np.random.default_rng(seed)
    U = 1e-4 * rng.standard_normal((m, s.n))
    return U, 1e-2 * rng.standard_normal((m, s.n)), rng.standard_normal((m, s.n)), np.linspace(0.0, 1.3, m)


@pytest.mark.parametrize("case", sorted(CASES))
def test_batch_residual_and_tangents_equal_the_state_by_state_ones(case):
    c = dict(CASES[case])
    fe = BeamFE(presets.paper(**c.pop("p")), c.pop("n", 7) if "mesh" not in c else None, **c)
    s = fe.system
    U, Ut, Utt, t = _states(s)
    R = s.residual_batch(U, Ut, Utt, t)
    K = s.stiffness_tangent_batch(U, t)
    for j in range(len(t)):
        r = s.residual(U[j], Ut[j], Utt[j], t[j])
        # the same sums in another order: round-off of the largest summand (inertia, bending)
        assert np.max(np.abs(R[j] - r)) <= 1e-12 * np.max(np.abs(r)), j
        k = s.stiffness_tangent(U[j], t[j], fmt="dense")
        assert np.max(np.abs(K[j] - k)) <= 1e-13 * np.max(np.abs(k)), j
    ps = FESystem(s)
    Kb, Cb, Mb = ps.tangents_batch(U, Ut, Utt, t)
    k0, c0, m0 = ps.tangents(U[0], Ut[0], Utt[0], t[0])
    assert np.array_equal(Cb[3], c0) and np.array_equal(Mb[5], m0)


def test_batch_residual_refuses_contact_under_vdw():
    fe = BeamFE(presets.paper(), 4)
    s = fe.system
    U, Ut, Utt, t = _states(s, m=3)
    U[1, s.tip] = s.Z + 1e-3  # past the sample
    with pytest.raises(ValueError, match="gap must be > 0"):
        s.residual_batch(U, Ut, Utt, t)
