"""Static solves that find what exists (issue 9): the variational beam under a tip load against an
independent boundary-value solve of its strong form; load continuation; "no equilibrium" only with
a located fold; the failure types carry diagnostics."""

import numpy as np
import pytest
from scipy.integrate import solve_bvp

from deafm import presets
from deafm.errors import SolverError, StaticSolveError
from deafm_fe import BeamFE
from deafm_fe.static import solve_static
from deafm_rom import ROM

BARE = presets.paper().replace(H=0.0, phi_dc=0.0)  # no tip-sample force, no voltage


def bvp_tip(P, eta, beta1):
    """w(1) of the variational strong form (docs/reference.md#weak-forms) with V = 0, eta3 = 0:
    eta w'''' - beta1 w'^2 w'' = 0, w(0) = w'(0) = 0, w''(1) = 0, eta w'''(1) = beta1/3 w'(1)^3 - P."""
    def rhs(x, y):
        return np.vstack([y[1], y[2], y[3], beta1 / eta * y[1] ** 2 * y[2]])

    def bc(a, b):
        return np.array([a[0], a[1], b[2], eta * b[3] - beta1 / 3.0 * b[1] ** 3 + P])

    x = np.linspace(0.0, 1.0, 201)
    c = P / (6.0 * eta)  # the linear solution as the guess
    y = np.vstack([c * (3 * x**2 - x**3), c * (6 * x - 3 * x**2), c * (6 - 6 * x), -6 * c + 0 * x])
    sol = solve_bvp(rhs, bc, x, y, tol=1e-12, max_nodes=200000)
    assert sol.status == 0, sol.message
    return float(sol.sol(1.0)[0])


# measured |w1_FE / w1_BVP - 1|: 4.0e-10 (P = 0.3) and 1.1e-8 (P = 1) at 64 elements, the same at 128:
# the FE is mesh-converged there, the rest is the collocation solve's own error
@pytest.mark.parametrize("P, bound", [(0.3, 1e-9), (1.0, 3e-8)])
def test_variational_tip_load_matches_the_boundary_value_solve(P, bound):
    nd = BARE.nondim
    fe = BeamFE(BARE, n_elements=64, formulation="variational", tip_load=lambda t: P)
    eq = fe.equilibrium()
    w1 = fe.tip(eq.u)
    ref = bvp_tip(P, nd.eta, nd.beta1)
    assert abs(w1 / ref - 1.0) < bound, (w1, ref)
    linear = P / (3.0 * nd.eta)
    if P == 1.0:  # the case: stretching stiffens it about 18 % below the linear deflection
        assert 0.80 < w1 / linear < 0.84
    assert eq.stable


def test_load_continuation_finds_the_equilibrium_newton_alone_misses():
    # Newton alone needs ~7 iterations here; with 2 it stalls and the load path is taken
    p = presets.paper(Z=60e-6, phi_dc=100.0)
    fe = BeamFE(p, 8, "variational", tip_load=lambda t: 1e4)
    u_ref, info_ref = solve_static(fe.system)
    assert "load_continuation" not in info_ref
    with pytest.raises(StaticSolveError) as exc:
        solve_static(fe.system, max_iter=2, continuation=False)
    assert exc.value.diagnostics["cause"] == "max_iter"
    assert len(exc.value.diagnostics["residual_norms"]) == 3
    u, info = solve_static(fe.system, max_iter=2)
    assert info["load_continuation"]["lam_reached"] == 1.0
    assert np.max(np.abs(u - u_ref)) <= 1e-9 * np.max(np.abs(u_ref))


def test_no_equilibrium_is_reported_with_the_located_fold_fe():
    # the paper formulation softens under a tip load (docs/reference.md#natural-boundary-condition)
    # (no voltage, no tip-sample force: the load fraction scales the tip load alone)
    p = BARE
    fe = BeamFE(p, 8, "paper", tip_load=lambda t: 100.0)
    with pytest.raises(StaticSolveError, match="fold") as exc:
        fe.equilibrium()
    d = exc.value.diagnostics
    assert d["cause"] == "fold" and 0 < d["fold_load_fraction"] < 1
    # the evidence holds: a smaller load than the fold's has an equilibrium, a bit more has none
    lam = d["fold_load_fraction"]
    BeamFE(p, 8, "paper", tip_load=lambda t: 100.0 * lam * 0.99).equilibrium()
    with pytest.raises(StaticSolveError):
        BeamFE(p, 8, "paper", tip_load=lambda t: 100.0 * lam * 1.01).equilibrium()
    assert isinstance(exc.value, SolverError) and isinstance(exc.value, RuntimeError)


def test_no_equilibrium_is_reported_with_the_located_fold_rom():
    # past the jump to contact: for a linear spring with the tip force eta3/gap^2 the fold has the
    # tip at Z/3; one mode is close to that (measured 3.3333e-10 m at Z = 1 nm)
    p = presets.paper(Z=1e-9)
    with pytest.raises(StaticSolveError, match="fold") as exc:
        ROM(p).equilibrium()
    d = exc.value.diagnostics
    assert d["cause"] == "fold" and 0 < d["fold_load_fraction"] < 1
    assert ROM(p).tip(d["u_fold"]) * p.L == pytest.approx(p.Z / 3.0, rel=1e-2)
    # above the jump distance it converges, and a starved Newton is rescued by the load path
    rom = ROM(presets.paper(Z=2e-9))
    ref = rom.equilibrium()
    eq = rom.equilibrium(max_iter=2)
    assert eq.info["load_continuation"]["lam_reached"] == 1.0
    assert eq.u == pytest.approx(ref.u, rel=1e-10)


def test_failure_types_are_solver_errors():
    from deafm.continuation import ContinuationError
    from deafm_fe.alpha import NewtonFailure
    from deafm_fe.static import StaticSolveError as FEError

    assert FEError is StaticSolveError
    for cls in (StaticSolveError, ContinuationError, NewtonFailure):
        assert issubclass(cls, SolverError) and issubclass(cls, RuntimeError)
