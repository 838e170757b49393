"""The public semi-discrete system: residual and exact tangents, quadrature maps."""

import numpy as np
import pytest

from deafm_fe import BeamFE, BeamSystem
from deafm import presets


@pytest.mark.parametrize("formulation", ["paper", "variational"])
def test_tangents_match_central_differences(formulation):
    p = presets.paper(phi_dc=150.0, phi_ac=30.0, Omega=20.0, c=0.3)
    s = BeamSystem(p, 6, formulation, mesh=np.array([0, 0.1, 0.3, 0.45, 0.7, 0.9, 1.0]),
                   load=lambda x, t: 1e-3 * np.sin(3 * x + t), tip_load=lambda t: 1e-4 * np.cos(t))
    rng = np.random.default_rng(1)
    u = 3e-4 * rng.standard_normal(s.n)
    ut, utt = rng.standard_normal(s.n), rng.standard_normal(s.n)
    t = 0.37
    Ku, Cu, Mu = (A.toarray() for A in s.tangents(u, ut, utt, t))
    for J, which in ((Ku, 0), (Cu, 1), (Mu, 2)):
        # small step in u (nonlinear); unit step in u_t, u_tt (R is linear in them: no truncation,
        # and a large step keeps the round-off of the difference small)
        d = (1e-6 if which == 0 else 1.0) * rng.standard_normal(s.n)
        args = [u, ut, utt]
        plus = [a.copy() for a in args]
        minus = [a.copy() for a in args]
        plus[which] = plus[which] + d
        minus[which] = minus[which] - d
        fd = (s.residual(*plus, t) - s.residual(*minus, t)) / 2
        # central differences of a cubic-in-u residual: error O(|d|^2) relative, ~1e-10 here
        assert np.max(np.abs(fd - J @ d)) <= 1e-7 * np.max(np.abs(J @ d))
    if formulation == "variational":
        assert np.allclose(Ku, Ku.T, rtol=0, atol=1e-12 * np.abs(Ku).max())  # symmetric (Hamilton)
    else:
        assert not np.allclose(Ku, Ku.T, rtol=0, atol=1e-6 * np.abs(Ku).max())  # follower: not


def test_quadrature_maps_and_point_evaluation_agree():
    fe = BeamFE(presets.paper(), 5, mesh=np.array([0, 0.2, 0.35, 0.6, 0.8, 1.0]))
    ops = fe.system.ops
    u = np.random.default_rng(2).standard_normal(fe.system.n)
    x = ops.xq.ravel()
    for k, D in enumerate((ops.D0, ops.D1, ops.D2)):
        assert np.allclose(D @ u, fe.deflection(x, u=u, k=k), rtol=1e-12, atol=1e-12)
        assert np.allclose(D @ u, ops.at_points(u, k).ravel(), rtol=1e-12, atol=1e-12)
    # the mass matrix is the Gram matrix of D0 with the quadrature weights
    M = (ops.D0.T @ (ops.weights[:, None] * ops.D0.toarray()))
    assert np.allclose(M, ops.M.toarray(), rtol=0, atol=1e-14)
