"""Pseudo-arclength continuation against closed forms (Section 7 tip-force problem, a cubic fold
pair) and, for sparse input, against the dense path and the continuum Bratu fold."""

import numpy as np
import pytest
import scipy.sparse as sp

from deafm import presets
from deafm.continuation import ContinuationError, default_stability, solve_at, trace_branch


# ---------------------------------------------------------------------------------------------
# 1. Linear cantilever with a van der Waals tip load (ref42, nondimensional): u = w1, lam = Z.
#    Tip stiffness of a clamped-free beam: F = 3 eta w1, with F = eta3 / (Z - w1)^2, so
#    Z = Delta + eta3 / (3 eta Delta^2); dZ/dDelta = 0 at Delta* = (2 eta3 / (3 eta))^(1/3),
#    Z* = 1.5 Delta*. Stable (dR/dw1 > 0) exactly when Delta > Delta*.

@pytest.fixture(scope="module")
def tip_problem():
    nd = presets.ref42().nondim
    eta, eta3 = nd.eta, nd.eta3
    R = lambda u, Z: np.array([3 * eta * u[0] - eta3 / (Z - u[0]) ** 2])
    Ju = lambda u, Z: np.array([[3 * eta - 2 * eta3 / (Z - u[0]) ** 3]])
    Jl = lambda u, Z: np.array([2 * eta3 / (Z - u[0]) ** 3])
    d_star = (2 * eta3 / (3 * eta)) ** (1 / 3)
    branch = trace_branch(R, Ju, Jl, np.array([0.0]), nd.Z, direction=-1,
                          stop=lambda u, Z: Z - u[0] < 0.2 * d_star)
    return dict(eta=eta, eta3=eta3, d_star=d_star, branch=branch, R=R, Ju=Ju, Jl=Jl, Z0=nd.Z)


def test_tip_problem_curve_matches_closed_form(tip_problem):
    b, eta, eta3 = tip_problem["branch"], tip_problem["eta"], tip_problem["eta3"]
    assert b.info["reason"] == "stop"
    delta = b.lam - b.u[:, 0]
    z_exact = delta + eta3 / (3 * eta * delta**2)
    # corrector tolerance 1e-12 in scaled units -> the curve is exact to rounding; 1e-10 leaves room
    assert np.max(np.abs(z_exact - b.lam) / b.lam) < 1e-10
    # the trace went round the fold: it reaches gaps well below Delta*
    assert delta.min() < 0.25 * tip_problem["d_star"] and delta.max() > 10 * tip_problem["d_star"]


def test_tip_problem_fold_located(tip_problem):
    b, d_star = tip_problem["branch"], tip_problem["d_star"]
    assert len(b.folds) == 1
    f = b.folds[0]
    # fold located to solver precision: 1e-10 relative (brief), observed ~1e-15
    assert abs(f.lam / (1.5 * d_star) - 1) < 1e-10
    assert abs((f.lam - f.u[0]) / d_star - 1) < 1e-10
    # it is the extreme Z of the traced points
    assert f.lam <= b.lam.min() * (1 + 1e-14)


def test_tip_problem_stability_flags(tip_problem):
    b, d_star = tip_problem["branch"], tip_problem["d_star"]
    delta = b.lam - b.u[:, 0]
    away = np.abs(delta / d_star - 1) > 1e-6  # the flag at the fold itself is a rounding coin-toss
    assert np.array_equal(b.stable[away], (delta > d_star)[away])
    assert b.stable[0] and not b.stable[-1]


def test_corrector_converges_quadratically(tip_problem):
    # Newton at fixed Z far from the fold: residual ratios r_{k+1} / r_k^2 stay bounded.
    # In units of the load scale eta3/Z^2 the Newton constant |R''/(2 R'^2)| * scale is O(1)
    # here, so a bound of 10 could be false for linear (or worse) convergence, which gives
    # r_{k+1}/r_k^2 ~ 1/r_k -> 1e6 and beyond.
    p = tip_problem
    Z = 4 * p["d_star"]
    load = p["eta3"] / Z**2
    u, info = solve_at(p["R"], p["Ju"], np.array([0.0]), Z)
    r = np.array(info["residual_norms"]) / load
    assert r[-1] < 1e-14
    big = r[:-1] > 1e-7  # above rounding, where the ratio means something
    ratios = r[1:][big[: len(r) - 1]] / r[:-1][big] ** 2
    assert len(ratios) >= 2 and np.all(ratios < 10)
    # and the same in the arclength corrector: every accepted step converged in <= 6 iterations
    hist = p["branch"].info["residual_history"]
    assert max(len(h) for h in hist) <= 7


# ---------------------------------------------------------------------------------------------
# 2. Two unknowns, two folds: R = (x^2 + y + 1 - lam, y - x^3) -> lam = 1 + x^2 + x^3,
#    dlam/dx = 2x + 3x^2 = 0 at x = 0 (lam = 1) and x = -2/3 (lam = 1 + 4/27).
#    J_u = [[2x, 1], [-3x^2, 1]], det = 2x + 3x^2, trace = 1 + 2x: all eigenvalues have positive
#    real part for x > 0, a negative one for x < 0.

def _cubic():
    R = lambda u, lam: np.array([u[0] ** 2 + u[1] + 1 - lam, u[1] - u[0] ** 3])
    Ju = lambda u, lam: np.array([[2 * u[0], 1.0], [-3 * u[0] ** 2, 1.0]])
    Jl = lambda u, lam: np.array([-1.0, 0.0])
    return R, Ju, Jl


def test_two_unknowns_two_folds():
    R, Ju, Jl = _cubic()
    b = trace_branch(R, Ju, Jl, np.array([1.0, 1.0]), 3.0, lam_bounds=(0.0, 4.0), direction=-1,
                     scale_u=1.0, scale_lam=1.0, ds=0.05, ds_max=0.1)
    assert b.info["reason"] == "lam_bounds"
    assert b.lam[-1] == 0.0  # lands exactly on the bound
    x = b.u[:, 0]
    np.testing.assert_allclose(b.lam, 1 + x**2 + x**3, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.u[:, 1], x**3, rtol=0, atol=1e-12)
    assert len(b.folds) == 2
    f1, f2 = b.folds
    # 1e-10: the brief's fold precision; observed at rounding level
    assert abs(f1.lam - 1.0) < 1e-10 and abs(f1.u[0]) < 1e-5  # x = 0 is a double root of lam - 1
    assert abs(f2.lam - (1 + 4 / 27)) < 1e-10 and abs(f2.u[0] + 2 / 3) < 1e-5
    away = np.abs(x) > 1e-6
    assert np.array_equal(b.stable[away], (x > 0)[away])
    # the bordered corrector converges quadratically on every step, folds included: r_{k+1} / r_k^2
    # (for r_k above 1e-8, i.e. above rounding after squaring) stays below 20 (observed 2.7);
    # linear convergence would give ratios ~ 1 / r_k > 1e8
    ratios = [h[k + 1] / h[k] ** 2 for h in b.info["residual_history"] for k in range(len(h) - 1)
              if h[k] > 1e-8]
    assert len(ratios) > 50 and max(ratios) < 20


def test_fold_index_brackets_the_fold():
    """FoldPoint.index names the accepted point before the fold: the fold's x lies between
    x[index] and x[index + 1] (the step it was located in)."""
    R, Ju, Jl = _cubic()
    b = trace_branch(R, Ju, Jl, np.array([1.0, 1.0]), 3.0, lam_bounds=(0.0, 4.0), direction=-1,
                     scale_u=1.0, scale_lam=1.0, ds=0.05, ds_max=0.1)
    x = b.u[:, 0]
    assert len(b.folds) == 2
    for f in b.folds:
        i = f.index
        assert 0 <= i < len(x) - 1 and min(x[i], x[i + 1]) <= f.u[0] <= max(x[i], x[i + 1]), (i, f.u[0])


def test_fold_x_precision():
    # lam - lam* ~ (x - x*)^2 near a fold, so x* is only good to sqrt(solver precision):
    # 1e-5 above is that bound. Here check the lam extremum property directly instead.
    R, Ju, Jl = _cubic()
    b = trace_branch(R, Ju, Jl, np.array([1.0, 1.0]), 3.0, lam_bounds=(0.0, 4.0), direction=-1,
                     scale_u=1.0, scale_lam=1.0)
    f2 = b.folds[1]
    near = np.abs(b.u[:, 0] + 2 / 3) < 0.2
    assert np.all(b.lam[near] <= f2.lam + 1e-14)


# ---------------------------------------------------------------------------------------------
# 3. Sparse Jacobian: 1-d Bratu problem -u'' = lam exp(u), u(0) = u(1) = 0, central differences.
#    Continuum fold lam_c = 3.513830719125162 (from 8 cosh^-2(theta/4) = lam with theta the root of
#    theta = sqrt(2 lam) cosh(theta/4)); the O(h^2) discretisation error at N = 60 is ~1e-4.

def _bratu(N, sparse):
    h = 1.0 / (N + 1)
    A = sp.diags([-np.ones(N - 1), 2 * np.ones(N), -np.ones(N - 1)], [-1, 0, 1]) / h**2
    A = A.tocsr()
    R = lambda u, lam: A @ u - lam * np.exp(u)
    if sparse:
        Ju = lambda u, lam: (A - sp.diags(lam * np.exp(u))).tocsc()
    else:
        Ad = A.toarray()
        Ju = lambda u, lam: Ad - np.diag(lam * np.exp(u))
    Jl = lambda u, lam: -np.exp(u)
    return R, Ju, Jl


def _bratu_fold(N, sparse, **kw):
    R, Ju, Jl = _bratu(N, sparse)
    return trace_branch(R, Ju, Jl, np.zeros(N), 0.5, lam_bounds=(0.2, 4.0), direction=1,
                        stop=lambda u, lam: u.max() > 3.0, ds=0.05, ds_max=0.3, **kw)


def test_sparse_matches_dense_and_continuum():
    N = 60
    bs, bd = _bratu_fold(N, True), _bratu_fold(N, False)
    assert bs.info["reason"] == "stop" and len(bs.folds) == 1 and len(bd.folds) == 1
    # the same discrete problem: folds agree to solver precision
    assert abs(bs.folds[0].lam - bd.folds[0].lam) < 1e-10 * bd.folds[0].lam
    # and approach the continuum value within the O(h^2) discretisation error (h^2 = 2.7e-4)
    lam_c = 3.513830719125162
    e1 = lam_c - bs.folds[0].lam
    assert 0 < e1 < 1e-3  # central differences under-estimate (sign could be false)
    # halving h divides the error by 4: observed order log2(e(h)/e(h/2)) in a window around 2
    b2 = _bratu_fold(2 * N + 1, True, stability=lambda u, l, J: True)
    e2 = lam_c - b2.folds[0].lam
    assert 1.9 < np.log2(e1 / e2) < 2.1
    # the arclength uses the RMS of u, so the number of steps does not grow with the mesh
    # (observed: 56 and 56; a 2-norm arclength would need ~sqrt(2) times more on the finer mesh)
    assert abs(b2.info["n_steps"] - bs.info["n_steps"]) <= 0.1 * bs.info["n_steps"]
    # lower branch stable, upper unstable
    assert bs.stable[0] and not bs.stable[-1]
    # the fold is where J_u is singular: its smallest singular value vanishes relative to ||J||
    Jf = bd.folds[0]
    s = np.linalg.svd(_bratu(N, False)[1](Jf.u, Jf.lam), compute_uv=False)
    assert s[-1] / s[0] < 1e-9


# ---------------------------------------------------------------------------------------------
# 4. Edge cases

def test_failure_reports_reason_not_nan():
    # R = u^2 + lam has no solution for lam > 0; traced with direction +1 from lam = -1 the branch
    # turns at lam = 0 and comes back; with lam_bounds=(-1, 0.5) and stop at u < -0.9 it ends cleanly.
    R = lambda u, lam: np.array([u[0] ** 2 + lam])
    Ju = lambda u, lam: np.array([[2 * u[0]]])
    Jl = lambda u, lam: np.array([1.0])
    b = trace_branch(R, Ju, Jl, np.array([1.0]), -1.0, lam_bounds=(-1.0, 0.5), direction=1,
                     scale_u=1.0, scale_lam=1.0)
    assert b.info["reason"] == "lam_bounds" and np.all(np.isfinite(b.u))
    assert abs(b.folds[0].lam) < 1e-12 and abs(b.u[-1, 0] + 1) < 1e-12

    # a residual that raises past some point: the trace stops with a 'ds_min' reason, all finite
    def R2(u, lam):
        if lam > 0.5:
            raise ValueError("gap <= 0")
        return np.array([u[0] - lam])

    b2 = trace_branch(R2, lambda u, l: np.eye(1), lambda u, l: np.array([-1.0]), np.zeros(1), 0.0,
                      direction=1, scale_u=1.0, scale_lam=1.0)
    assert b2.info["reason"].startswith("ds_min") and "gap" in b2.info["reason"]
    assert np.all(np.isfinite(b2.lam)) and b2.lam.max() <= 0.5


def test_bad_input_raises():
    R, Ju, Jl = _cubic()
    with pytest.raises(ValueError, match="direction"):
        trace_branch(R, Ju, Jl, np.ones(2), 3.0, direction=0)
    with pytest.raises(ValueError, match="lam0"):
        trace_branch(R, Ju, Jl, np.ones(2), 3.0, lam_bounds=(0, 1))
    with pytest.raises(ValueError, match="ds_min"):
        trace_branch(R, Ju, Jl, np.ones(2), 3.0, ds=1.0, ds_max=0.1)
    with pytest.raises(ValueError, match="shape"):
        trace_branch(lambda u, l: np.zeros(3), Ju, Jl, np.ones(2), 3.0)
    with pytest.raises(ValueError, match="scale_u"):
        trace_branch(R, Ju, Jl, np.ones(2), 3.0, scale_u=-1.0)
    with pytest.raises(ContinuationError):  # no solution at lam0 = -5 (lam >= 1 + x^2 + x^3 ...)
        solve_at(lambda u, l: np.array([u[0] ** 2 + 1.0]), lambda u, l: np.array([[2 * u[0]]]),
                 np.array([0.5]), 0.0, max_iter=20)


def test_default_stability_sparse_and_dense_agree():
    # tridiag(-1, 2 + a, -1) of size n has eigenvalues 2 + a - 2 cos(k pi / (n + 1)), k = 1..n:
    # the smallest is a + 2 (1 - cos(pi / (n + 1))) = a + 4.9e-5 for n = 450 (sparse path: > 400),
    # a + 9.7e-4 for the leading 100 x 100 block (dense path): the sign of the smallest follows a
    n = 450
    for a, expected in ((-1e-3, False), (1e-3, True), (-0.5, False)):
        J = sp.diags([-np.ones(n - 1), (2 + a) * np.ones(n), -np.ones(n - 1)], [-1, 0, 1], format="csc")
        assert default_stability(None, 0.0, J) is expected
        assert default_stability(None, 0.0, J[:100, :100].toarray()) is expected  # dense path
    # exactly singular sparse J (a zero eigenvalue at the shift): falls back to the dense spectrum
    d = np.linspace(0.0, 5.0, n)
    assert default_stability(None, 0.0, sp.diags(d, format="csc")) is True
    d[3] = -1.0
    assert default_stability(None, 0.0, sp.diags(d, format="csc")) is False


# ---------------------------------------------------------------------------------------------
# 4. A kink: R continuous, its Jacobian jumping across k(u, lam) = u0 - a = 0.
#    R = [u0 - lam + kappa max(0, u0 - a), u1 - u0^2]: the branch is u0 = lam below the kink and
#    lam = (1 + kappa) u0 - kappa a above it (u1 = u0^2 throughout). With kappa < -1, d lam/ds changes
#    sign at the kink (a fold of kind "kink"); with kappa > -1 it does not.

def _kinked(kappa, a=0.5):
    R = lambda u, lam: np.array([u[0] - lam + kappa * max(0.0, u[0] - a), u[1] - u[0] ** 2])
    Ju = lambda u, lam: np.array([[1.0 + kappa * (u[0] > a), 0.0], [-2.0 * u[0], 1.0]])
    Jl = lambda u, lam: np.array([-1.0, 0.0])
    kink = lambda u, lam: (u[0] - a, np.array([1.0, 0.0]), 0.0)
    return R, Ju, Jl, kink


@pytest.mark.parametrize("kappa", [-3.0, -1.5, 1.0, 4.0])
def test_branch_crosses_a_kink_on_the_closed_form(kappa):
    a = 0.5
    R, Ju, Jl, kink = _kinked(kappa, a)
    br = trace_branch(R, Ju, Jl, np.zeros(2), 0.0, lam_bounds=(-1.0, 1.0), direction=1, ds=0.05, ds_max=0.1,
                      scale_lam=1.0, kink=kink)
    u0 = br.u[:, 0]
    exact = np.where(u0 > a, (1 + kappa) * u0 - kappa * a, u0)
    assert br.info["reason"] == "lam_bounds"
    assert np.max(np.abs(br.lam - exact)) < 1e-12  # corrector tolerance 1e-12 (scaled), round-off
    assert np.max(np.abs(br.u[:, 1] - u0 ** 2)) < 1e-12
    # one point on the kink, to Newton's precision, and the branch went past it
    assert len(br.info["kinks"]) == 1
    i = br.info["kinks"][0]["index"]
    assert abs(br.u[i, 0] - a) < 1e-13 and abs(br.lam[i] - a) < 1e-13
    # the far end: lam at its bound on the side the slope (1 + kappa) says, past the kink
    assert br.lam[-1] == (1.0 if kappa > -1 else -1.0)
    assert u0[-1] > a + 0.09 and abs(u0[-1] - (br.lam[-1] + kappa * a) / (1 + kappa)) < 1e-12
    kink_folds = [f for f in br.folds if f.kind == "kink"]
    if kappa < -1:  # d lam/ds changes sign at the kink: the fold is the kink point itself
        assert len(kink_folds) == 1 and kink_folds[0].index == i and kink_folds[0].lam == br.lam[i]
        assert np.all(br.stable[:i]) and not np.any(br.stable[i + 1:])  # dR/du0 = 1 + kappa < 0 past it
    else:
        assert not kink_folds and np.all(br.stable)
    assert not [f for f in br.folds if f.kind == "smooth"]


def test_without_the_kink_hook_the_reversing_branch_stalls_at_the_kink():
    # what the hook is for: the smooth corrector cannot turn the corner (the tangent turns by
    # more than the step control allows at every step size), so the trace ends there
    R, Ju, Jl, _ = _kinked(-3.0)
    br = trace_branch(R, Ju, Jl, np.zeros(2), 0.0, lam_bounds=(-1.0, 1.0), direction=1, ds=0.05, ds_max=0.1,
                      scale_lam=1.0)
    assert br.info["reason"].startswith("ds_min") and br.u[:, 0].max() <= 0.5 + 1e-6
    assert br.info["kinks"] == []


def test_kink_hook_bad_return_is_a_clear_error():
    R, Ju, Jl, _ = _kinked(1.0)
    with pytest.raises(ValueError, match="kink must return"):
        trace_branch(R, Ju, Jl, np.zeros(2), 0.0, lam_bounds=(-1.0, 1.0), direction=1, scale_lam=1.0,
                     kink=lambda u, lam: (u[0] - 0.5, np.array([1.0]), 0.0))


def _there_and_back(a=0.5, kappa=2.0):
    """psi(u0) = u0 + kappa max(0, u0 - a) = phi(lam) = 1 - (lam - 1)^2: as lam runs over [0, 2], phi
    rises through a to 1 and falls back, so the branch crosses u0 = a twice, at lam = 1 -+ sqrt(1 - a);
    u0 = phi below the kink and (phi + kappa a) / (1 + kappa) above it (u1 = u0^2)."""
    phi = lambda lam: 1.0 - (lam - 1.0) ** 2
    R = lambda u, lam: np.array([u[0] + kappa * max(0.0, u[0] - a) - phi(lam), u[1] - u[0] ** 2])
    Ju = lambda u, lam: np.array([[1.0 + kappa * (u[0] > a), 0.0], [-2.0 * u[0], 1.0]])
    Jl = lambda u, lam: np.array([2.0 * (lam - 1.0), 0.0])
    kink = lambda u, lam: (u[0] - a, np.array([1.0, 0.0]), 0.0)
    return R, Ju, Jl, kink, phi


def test_a_branch_that_crosses_the_kink_there_and_back():
    a, kappa = 0.5, 2.0
    R, Ju, Jl, kink, phi = _there_and_back(a, kappa)
    br = trace_branch(R, Ju, Jl, np.zeros(2), 0.0, lam_bounds=(-0.5, 2.0), direction=1, ds=0.05, ds_max=0.1,
                      scale_lam=1.0, kink=kink)
    assert br.info["reason"] == "lam_bounds" and br.lam[-1] == 2.0
    f = phi(br.lam)
    exact = np.where(f > a, (f + kappa * a) / (1 + kappa), f)
    assert np.max(np.abs(br.u[:, 0] - exact)) < 1e-12
    lams = [k["lam"] for k in br.info["kinks"]]
    assert np.allclose(lams, [1 - np.sqrt(1 - a), 1 + np.sqrt(1 - a)], rtol=0, atol=1e-12)
    assert not br.folds  # lam keeps growing: neither crossing is a turning point


def test_a_start_on_the_kink_takes_the_side_its_tangent_enters():
    # the there-and-back branch started exactly on its first crossing (k = 0): the present piece is
    # the one the tangent enters, so the second crossing is still found and put on the surface
    a = 0.5
    R, Ju, Jl, kink, _ = _there_and_back(a)
    lam1 = 1 - np.sqrt(1 - a)
    br = trace_branch(R, Ju, Jl, np.array([a, a * a]), lam1, lam_bounds=(-0.5, 2.0), direction=1, ds=0.05,
                      ds_max=0.1, scale_lam=1.0, kink=kink)
    assert br.info["reason"] == "lam_bounds"
    assert [round(k["lam"], 12) for k in br.info["kinks"]] == [round(1 + np.sqrt(1 - a), 12)]


def test_small_sparse_bordered_systems_solved_dense_agree_with_superlu(monkeypatch):
    """A sparse J_u of at most DENSE_BORDERED_MAX unknowns is solved dense (LAPACK); SuperLU,
    forced by a threshold of 0, gives the same fold to solver precision, and a larger system
    still goes through SuperLU."""
    import deafm.continuation as cont

    N = 60
    assert N <= cont.DENSE_BORDERED_MAX
    dense_path = _bratu_fold(N, True)
    monkeypatch.setattr(cont, "DENSE_BORDERED_MAX", 0)
    superlu = _bratu_fold(N, True)
    assert len(dense_path.folds) == len(superlu.folds) == 1
    assert abs(dense_path.folds[0].lam - superlu.folds[0].lam) < 1e-10 * superlu.folds[0].lam
    monkeypatch.undo()
    # one bordered solve of a well-conditioned sparse system both ways: equal to round-off
    rng = np.random.default_rng(3)
    n = 100
    J = sp.diags([rng.uniform(2, 3, n), rng.uniform(-0.5, 0.5, n - 1), rng.uniform(-0.5, 0.5, n - 1)],
                 [0, 1, -1], format="csc")
    args = (J, rng.standard_normal(n), rng.standard_normal(n), 5.0, rng.standard_normal(n), 0.3, 1.7, 0.9)
    a1, b1 = cont._bordered_solve(*args)
    monkeypatch.setattr(cont, "DENSE_BORDERED_MAX", 0)
    calls = []
    real_splu = cont.spla.splu
    monkeypatch.setattr(cont.spla, "splu", lambda M: calls.append(M.shape) or real_splu(M))
    a2, b2 = cont._bordered_solve(*args)
    assert calls == [(n + 1, n + 1)]
    assert np.max(np.abs(a1 - a2)) < 1e-13 * np.max(np.abs(a2)) and abs(b1 - b2) < 1e-13 * abs(b2)
    # above the threshold SuperLU is used whatever the caller's size
    monkeypatch.setattr(cont, "DENSE_BORDERED_MAX", n - 1)
    cont._bordered_solve(*args)
    assert calls == [(n + 1, n + 1)] * 2
