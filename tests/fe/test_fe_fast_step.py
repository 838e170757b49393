"""The fast generalized-alpha step (BLAS band products, fused kernels) against the readable
reference step built from the element routines: same iterates, same result, to round-off."""

import numpy as np
import pytest

from deafm_fe import BeamFE
from deafm_fe.alpha import GeneralizedAlpha
from deafm_fe.banded import BandedLU
from deafm_fe.kernels import StretchKernel
from deafm_fe.transient import initial_state
from deafm import presets

GRADED = np.r_[0.0, np.cumsum(np.linspace(1.0, 3.0, 12))] / np.sum(np.linspace(1.0, 3.0, 12))

CASES = {
    "paper": dict(p={}, n=16),
    "variational": dict(p={}, n=16, formulation="variational"),
    "graded": dict(p={}, mesh=GRADED),
    "graded-variational": dict(p={}, mesh=GRADED, formulation="variational"),
    "ac+damping+loads": dict(p=dict(c=0.3, phi_ac=20.0, Omega=5.0), n=8,
                             load=lambda x, t: 1e-3 * np.sin(3 * x) * np.cos(7 * t), tip_load=lambda t: 1e-4 * t),
    "no-stretching": dict(p=dict(stretching=False), n=8),
    "tiny-mesh": dict(p={}, n=2),  # n_dof = 4 < 10: dense products instead of dgbmv
    "linear": dict(p=dict(stretching=False, H=0.0, phi_dc=0.0), n=8),
}


def _fe(case):
    c = dict(CASES[case])
    p = presets.paper(**c.pop("p"))
    return BeamFE(p, c.pop("n", 32), c.pop("formulation", "paper"), mesh=c.pop("mesh", None), **c)


def _fast(s, rho_inf, path):
    ga = GeneralizedAlpha(s, rho_inf)
    if path == "compiled" and not ga.compiled:
        pytest.skip("numba not installed (or the system not covered): no compiled step")
    ga.compiled = path == "compiled"
    return ga


@pytest.mark.parametrize("path", ["compiled", "numpy"])
@pytest.mark.parametrize("rho_inf", [1.0, 0.6])
@pytest.mark.parametrize("case", sorted(CASES))
def test_fast_step_equals_reference_step(case, rho_inf, path):
    fe = _fe(case)
    s = fe.system
    u, v = initial_state(fe, W0=2e-4, Wdot0=5e-3)
    a = BandedLU(s.M_band).solve(s.external_force(0.0) - s.c * (s.M @ v) - s.internal_force(u))
    fast, ref = _fast(s, rho_inf, path), GeneralizedAlpha(s, rho_inf)
    t = 0.0
    for dt in (2e-3, 2e-3, 5e-4, 8e-3):  # dt changes: the cached effective matrix is rebuilt
        out_f = fast.step(t, u, v, a, dt)
        rf = np.array(fast.last_residuals)
        out_r = ref.step_reference(t, u, v, a, dt)
        rr = np.array(ref.last_residuals)
        assert out_f[3] == out_r[3]  # same number of Newton iterations
        # same residual history up to round-off: the sums are ordered differently (inertia c1 M u
        # against its constant part, and bending, cancel); measured difference <= 1.3e-11 of ||R_0||
        np.testing.assert_allclose(rf, rr, rtol=1e-7, atol=1e-10 * rr[0])
        for x, y in zip(out_f[:3], out_r[:3]):
            # u, v, a: both converged to ||R|| <= 1e-10 of the forces; a = c1 (u - ...) amplifies
            # the round-off of u by 1/dt^2, hence the relative 1e-8 on the whole vector
            assert np.abs(x - y).max() <= 1e-8 * np.abs(y).max(), case
        u, v, a = out_r[:3]
        t += dt


@pytest.mark.parametrize("formulation", ["paper", "variational"])
@pytest.mark.parametrize("mesh", [None, GRADED])
def test_stretch_kernel_equals_element_routines(formulation, mesh):
    fe = BeamFE(presets.paper(), 12, formulation, mesh=mesh)
    s = fe.system
    u = 1e-3 * np.random.default_rng(3).standard_normal(s.n)
    k = StretchKernel(s, tangent_factor=0.7)
    N = k.force(u, np.zeros(s.n))
    ue = s.ops.local(u)
    fe_all, Ke = s.element_forces(ue, 0.0, tangent=True)
    N_ref = s.ops.scatter_vector(fe_all) - s.K_bend @ u  # the element forces minus bending (V = 0)
    assert np.abs(N - N_ref).max() <= 1e-9 * np.abs(N_ref).max()  # bending (1e5 larger) cancels
    band = np.ascontiguousarray(k.tangent_band_T().T)
    ref = 0.7 * s.layout.from_elements(Ke)
    assert np.abs(band - ref).max() <= 1e-13 * np.abs(ref).max()  # same products, other order


@pytest.mark.parametrize("path", ["compiled", "numpy"])
@pytest.mark.parametrize("formulation", ["paper", "variational"])
def test_shortened_predictor_step_equals_reference(formulation, path):
    # a tip velocity towards the sample large enough that u + dt v would close the mid-step gap by
    # more than 75 %: the predictor is shortened. The defect (numpy fast path): the Newmark update
    # then used the shortened predictor for u + dt v, so v1, a1 were off by c1 (dt - dpred) v
    fe = BeamFE(presets.paper(), 12, formulation)
    s = fe.system
    u, v = initial_state(fe, W0=2e-4)
    m = s.ops.interpolate(lambda x: x * x, lambda x: 2 * x)  # tip value 1
    dt = 2e-3
    v = v + m * (0.9 * (s.Z - u[s.tip]) / ((1.0 - 0.5) * dt))  # rho_inf = 1: 1 - af = 1/2
    a = BandedLU(s.M_band).solve(-s.c * (s.M @ v) - s.internal_force(u))
    fast, ref = _fast(s, 1.0, path), GeneralizedAlpha(s, 1.0)
    assert (1.0 - fast.af) * dt * v[s.tip] > 0.75 * (s.Z - u[s.tip])  # the guard is active
    out_f = fast.step(0.0, u, v, a, dt)
    rf = np.array(fast.last_residuals)
    out_r = ref.step_reference(0.0, u, v, a, dt)
    rr = np.array(ref.last_residuals)
    # the same residuals while both iterate; here the last one (2.7e-10 of ||R_0|| = 15) is below
    # the reference's round-off floor but not below the fast paths' (other summand estimates), so
    # these take one more increment and stop on its size: 3 iterations against 2 (measured)
    k = min(len(rf), len(rr))
    np.testing.assert_allclose(rf[:k], rr[:k], rtol=1e-5, atol=1e-10 * rr[0])
    assert out_r[3] <= out_f[3] <= out_r[3] + 1
    for x, y in zip(out_f[:3], out_r[:3]):
        assert np.abs(x - y).max() <= 1e-8 * np.abs(y).max()


def test_compiled_step_failures_are_the_numpy_steps():
    # a non-finite load and a singular matrix end the compiled step with the same exceptions
    from deafm_fe.alpha import NewtonFailure, NonFiniteForce

    fe = BeamFE(presets.paper(), 8, load=lambda x, t: np.full_like(x, np.nan))
    s = fe.system
    u = np.zeros(s.n)
    for path in ("compiled", "numpy"):
        ga = _fast(s, 1.0, path)
        with pytest.raises(NonFiniteForce, match="non-finite state or load"):
            ga.step(0.0, u, u, u, 1e-3)
    fe = BeamFE(presets.paper(), 8)
    s = fe.system
    u, v = initial_state(fe, W0=2e-4)
    a = np.zeros(s.n)
    for path in ("compiled", "numpy"):
        ga = GeneralizedAlpha(s, max_newton=0)
        if path == "compiled" and not ga.compiled:
            continue
        ga.compiled = path == "compiled"
        with pytest.raises(NewtonFailure, match="did not converge in 0 iterations"):
            ga.step(0.0, u, v, a, 1e-2)


def test_compiled_step_only_where_it_covers_the_model():
    # ga_step has the van der Waals law and a fixed base only: the DMT law or any base
    # displacement (even constant, Omega = 0) must take the numpy path
    from deafm_fe import compiled

    if not compiled.AVAILABLE:
        pytest.skip("numba not installed")
    assert GeneralizedAlpha(BeamFE(presets.paper(), 4).system).compiled
    # DMT with H = 0 still has its contact repulsion (eta3 = 0 is no tip force only under "vdw")
    for kw in (dict(force_law="dmt", E_star=1e9), dict(force_law="dmt", E_star=1e9, H=0.0), dict(y_base=1e-9),
               dict(y_base=1e-9, Omega=0.0)):
        assert not GeneralizedAlpha(BeamFE(presets.paper(**kw), 4).system).compiled, kw
