"""Statics of the ROM: equilibrium under the DC voltage, linearised frequencies, Delta(Z) curve.

The static equations are Eq. 27 at rest, R(W, V_DC) = 0 with f = f(p . W) exact (Eq. 22); see
:mod:`deafm_rom.rom` for R. Their exact Jacobian is

    K_t = dR/dW + (dR/df) f'(w1) p^T.

Linearising the full model about an equilibrium W* gives M(W*) dW'' + c M dW' + K_t dW = 0 (the
velocity-squared term is second order), so the undamped circular frequencies are the square roots of
the eigenvalues of M(W*)^{-1} K_t. In the "paper" formulation K_t is not symmetric (follower-type
voltage load, docs/reference.md#weak-forms), so a general eigensolver is used: complex eigenvalues (flutter) and
negative ones (divergence) are reported, not hidden. An equilibrium is called stable when every
eigenvalue is real and positive.

The Section 7 curve (Fig. 12) is traced in the separation Z by pseudo-arclength continuation
(:func:`deafm.continuation.trace_branch`), through the fold where the tip jumps to contact.
"""

from __future__ import annotations

import math

import numpy as np

from deafm.api import ROUND_OFF_FACTOR
from deafm.constants import CONTACT_GAP
from deafm.continuation import StartError, trace_branch
from deafm.results import Equilibrium, StaticCurve

__all__ = ["equilibrium", "force_scale", "frequencies", "linear_eigenvalues", "static_curve"]

_EPS = np.finfo(float).eps
_IMAG_TOL = 1e-10  # |Im lam| below this fraction of max|lam| counts as real (rounding)


def linear_eigenvalues(rom, W, Z=None):
    """Eigenvalues of M(W)^{-1} K_t(W) of Eq. 27 linearised at W (squared circular frequencies),
    sorted by real part. ``Z`` nondimensional (default the parameter's)."""
    W = np.asarray(W, dtype=float)
    _, K = rom.static_residual(W, Z=Z)
    M = np.eye(rom.n_modes) + rom.lift(rom.tip(W), Z)[1] * np.outer(rom.coefficients.Y1, rom.p)
    lam = np.linalg.eigvals(np.linalg.solve(M, K))
    return lam[np.argsort(lam.real)]


def _is_stable(lam) -> bool:
    scale = float(np.max(np.abs(lam))) if lam.size else 0.0
    return bool(np.all(np.abs(lam.imag) <= _IMAG_TOL * scale) and np.all(lam.real > 0))


def _modal_vector(name, value, n):
    """A finite (n,) array of modal amplitudes, or ValueError naming ``name``."""
    try:
        W = np.atleast_1d(np.asarray(value, dtype=float)).copy()
    except (TypeError, ValueError):
        W = None
    if W is None or W.shape != (n,) or not np.all(np.isfinite(W)):
        raise ValueError(f"{name} must be a finite array of {n} modal values, got {value!r}")
    return W


def force_scale(rom, W, V=None, Z=None):
    """Size F (inf-norm) of the largest of the terms summed in R(W, V) (Eq. 27 at rest): the
    force scale of the equilibrium criterion of :mod:`deafm.api` (``tol``)."""
    c = rom.coefficients
    V = rom.nd.V_DC if V is None else V
    W = np.asarray(W, dtype=float)
    f = rom.lift(rom.tip(W), Z)[0]
    Y78W = c.Y78s @ W
    terms = (c.Y2 @ W, c.Y3 * f, V * c.Y11 * f, c.Y4 * f**3, f * f * (c.Y56 @ W), f * (Y78W @ W),
             ((c.Y9s @ W) @ W) @ W, V * (c.Y10 @ W))
    return max(float(np.max(np.abs(t))) for t in terms)


def equilibrium(rom, guess=None, *, tol=1e-12, max_iter=50) -> Equilibrium:
    """Static equilibrium (Eq. 27 at rest, f exact from Eq. 22) under the DC voltage by Newton's method with the exact Jacobian K_t.

    Starts from ``guess`` (modal amplitudes W; default 0, the undeflected beam) and converges to
    the nearest equilibrium. Stops at the first iterate with ||R||_inf <= tol F + 64 eps F, F the
    largest term of R (:func:`force_scale`): the relative-residual meaning of ``tol`` shared with
    the FE (:mod:`deafm.api`). ``info``: ``iterations``, ``residual_norms``, ``relative_residuals``
    and ``step_norms`` (inf-norms per iteration, for checking the quadratic convergence),
    ``eigenvalues`` (of M^{-1} K_t). A step that would put the tip through the sample is halved.
    Raises RuntimeError when Newton does not converge.
    """
    n = rom.n_modes
    W = np.zeros(n) if guess is None else _modal_vector("guess", guess, n)
    if isinstance(tol, bool) or not (isinstance(tol, (int, float, np.floating)) and 0 < tol < 1):
        raise ValueError(f"tol must be a number in (0, 1), got {tol!r}")
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or max_iter < 1:
        raise ValueError(f"max_iter must be an integer >= 1, got {max_iter!r}")
    if not rom.nd.Z - rom.tip(W) > 0:
        raise ValueError(f"guess puts the tip at or beyond the sample (w(1) = {rom.tip(W)!r} >= Z)")
    Z = rom.nd.Z
    res, rel, steps = [], [], []
    for it in range(max_iter + 1):
        R, K = rom.static_residual(W)
        F = force_scale(rom, W)
        res.append(float(np.max(np.abs(R))))
        rel.append(res[-1] / F if F > 0 else 0.0)
        if res[-1] <= tol * F + ROUND_OFF_FACTOR * _EPS * F:
            break
        if it == max_iter:
            raise RuntimeError(f"equilibrium: Newton did not converge in {max_iter} iterations "
                               f"(last step {steps[-1]:.3e}, relative residual {rel[-1]:.3e}, tol {tol!r})")
        dW = -np.linalg.solve(K, R)
        step = 1.0
        while not Z - rom.tip(W + step * dW) > 0:
            step *= 0.5
            if step < 1e-12:
                raise RuntimeError("equilibrium: Newton step keeps crossing the sample (no equilibrium "
                                   "with a positive gap near the guess)")
        W = W + step * dW
        steps.append(float(np.max(np.abs(step * dW))))
    lam = linear_eigenvalues(rom, W)
    w1 = rom.tip(W)
    L = rom.params.L
    return Equilibrium(u=W, tip=float(w1 * L), gap=float((Z - w1) * L), stable=_is_stable(lam),
                       info={"iterations": it, "residual_norms": res, "relative_residuals": rel,
                             "step_norms": steps, "eigenvalues": lam, "tol": tol})


def frequencies(rom, k=1, *, about=None):
    """Undamped linearised circular frequencies (nondimensional) of Eq. 27 about the static equilibrium.

    ``k`` (default 1) lowest, ascending by real part. Returns a float array when
    every eigenvalue of M^{-1} K_t is real and positive; otherwise a complex array (omega = sqrt of
    the eigenvalue: a complex pair means flutter, an imaginary omega divergence). ``about``: the
    modal amplitudes W to linearise about (default :func:`equilibrium`).
    """
    n = rom.n_modes
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 1 <= k <= n:
        raise ValueError(f"k must be an integer in [1, n_modes={n}], got {k!r}")
    W = equilibrium(rom).u if about is None else _modal_vector("about", about, n)
    if not rom.nd.Z - rom.tip(W) > 0:
        raise ValueError(f"about puts the tip at or beyond the sample (gap {(rom.nd.Z - rom.tip(W)) * rom.params.L!r} m)")
    lam = linear_eigenvalues(rom, W)
    if _is_stable(lam):
        return np.sqrt(lam.real)[:k]
    om = np.sqrt(lam.astype(complex))
    return om[np.argsort(om.real, kind="stable")][:k]


def static_curve(rom, Z, *, contact_gap=CONTACT_GAP, ds=0.02, ds_max=0.1, tol=1e-12,
                 max_steps=2000) -> StaticCurve:
    """Equilibrium gap Delta versus separation Z (Section 7, Fig. 12), traced through the fold.

    ``Z``: separations in metres; the branch is traced from max(Z) towards smaller Z, through the
    fold (jump to contact) and back along the unstable branch until Z leaves [min(Z), max(Z)] or the
    gap reaches ``contact_gap``. Returns a :class:`StaticCurve` in continuation order (metres),
    ``folds`` as (Z, Delta) pairs located to solver precision; ``info['W']`` the modal amplitudes.
    Raises ValueError (naming Z) when there is no equilibrium at max(Z) to start from.
    """
    try:
        Zm = np.atleast_1d(np.asarray(Z, dtype=float))
    except (TypeError, ValueError):
        Zm = None
    if Zm is None or Zm.ndim != 1 or Zm.size < 2 or not np.all(np.isfinite(Zm)) or np.any(Zm <= 0):
        raise ValueError(f"Z must be a 1-d array of at least 2 finite separations > 0 (metres), got {Z!r}")
    if isinstance(contact_gap, bool) or not (isinstance(contact_gap, (int, float, np.floating))
                                             and math.isfinite(contact_gap) and contact_gap > 0):
        raise ValueError(f"contact_gap must be a finite number > 0 (metres), got {contact_gap!r}")
    if not contact_gap < float(Zm.max()):
        raise ValueError(f"contact_gap = {contact_gap!r} m must be below max(Z) = {float(Zm.max())!r} m "
                         "(the branch starts at max(Z) with a gap of at most max(Z))")
    L = rom.params.L
    lo, hi = float(Zm.min()) / L, float(Zm.max()) / L
    if not lo < hi:
        raise ValueError(f"Z must span an interval (min < max), got min = max = {Zm.min()!r}")
    p, n = rom.p, rom.n_modes

    def residual(u, lam):
        return rom.static_residual(u, Z=lam)[0]

    def jac_u(u, lam):
        return rom.static_residual(u, Z=lam)[1]

    def jac_lam(u, lam):  # df/dZ = -f'(w1)
        f, f1, _, _ = rom.lift(p @ u, lam)
        _, dRdf = rom.force_jacobian(u, rom.nd.V_DC, f, f1)
        return -dRdf * f1

    def stop(u, lam):
        return (lam - p @ u) * L <= contact_gap

    def stability(u, lam, J):
        return _is_stable(linear_eigenvalues(rom, u, lam))

    try:
        branch = trace_branch(residual, jac_u, jac_lam, np.zeros(n), hi, lam_bounds=(lo, hi), ds=ds,
                              ds_max=ds_max, direction=-1, max_steps=max_steps, tol=tol, stop=stop,
                              stability=stability)
    except StartError as exc:
        raise ValueError(f"Z: no equilibrium reachable from the undeflected beam at max(Z) = "
                         f"{hi * L!r} m (below the jump-to-contact separation?); the branch must start "
                         f"at a larger separation ({exc})") from exc
    w1 = branch.u @ p
    folds = [(float(fp.lam * L), float((fp.lam - p @ fp.u) * L)) for fp in branch.folds]
    info = dict(branch.info)
    info.update(W=branch.u, folds_W=[fp.u for fp in branch.folds], contact_gap=contact_gap,
                formulation=rom.formulation, n_modes=n)
    return StaticCurve(Z=branch.lam * L, delta=(branch.lam - w1) * L, stable=branch.stable,
                       folds=folds, info=info)
