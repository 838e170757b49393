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

Any law of :mod:`deafm.laws` (``params.force_law``, docs/reference.md#tip-sample-laws): f =
-F(Z - w1) / eta, R and K_t from :class:`deafm_rom.equations.FullModel`. A law that is not
singular (a contact law, e.g. "dmt") has equilibria in contact (gap below its onset, or negative):
nothing stops at the sample. The base drive does not act at rest
(y_b = 0 at Omega = 0; equilibria are at the DC state with y_b = 0).

The Section 7 curve (Fig. 12) is traced in the separation Z by pseudo-arclength continuation
(:func:`deafm.continuation.trace_branch`), through the fold where the tip jumps to contact.
"""

from __future__ import annotations

import math

import numpy as np

from deafm.api import ROUND_OFF_FACTOR
from deafm.constants import CONTACT_GAP
from deafm.continuation import ContinuationError, StartError, trace_branch
from deafm.errors import StaticSolveError
from deafm.results import Equilibrium, StaticCurve

__all__ = ["equilibrium", "force_scale", "frequencies", "linear_eigenvalues", "static_curve",
           "StaticSolveError"]

_EPS = np.finfo(float).eps
_IMAG_TOL = 1e-10  # |Im lam| below this fraction of max|lam| counts as real (rounding)


def linear_eigenvalues(rom, W, Z=None):
    """Eigenvalues of M(W)^{-1} K_t(W) of Eq. 27 linearised at W (squared circular frequencies),
    sorted by real part. ``Z`` nondimensional (default the parameter's)."""
    W = np.asarray(W, dtype=float)
    _, K = rom.static_residual(W, Z=Z)
    M = np.eye(rom.n_modes) + rom.lift(rom.tip(W), Z)[1] * rom.equations.Y1p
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
    V = rom.nd.V_DC if V is None else V
    W = np.asarray(W, dtype=float)
    f = rom.lift(rom.tip(W), Z)[0]
    return max(float(np.max(np.abs(t))) for t in rom.equations.restoring_terms(W[:, None], V, f))


def equilibrium(rom, guess=None, *, tol=1e-12, max_iter=50) -> Equilibrium:
    """Static equilibrium (Eq. 27 at rest, f exact from Eq. 22) under the DC voltage by Newton's method with the exact Jacobian K_t.

    Starts from ``guess`` (modal amplitudes W; default 0, the undeflected beam) and converges to
    the nearest equilibrium. Stops at the first iterate with ||R||_inf <= tol F + 64 eps F, F the
    largest term of R (:func:`force_scale`): the relative-residual meaning of ``tol`` shared with
    the FE (:mod:`deafm.api`). ``info``: ``iterations``, ``residual_norms``, ``relative_residuals``
    and ``step_norms`` (inf-norms per iteration, for checking the quadratic convergence),
    ``eigenvalues`` (of M^{-1} K_t). A step that would put the tip through the sample is halved.
    When Newton from the guess does not converge, the equilibrium is sought along the load path
    (voltage and tip force scaled by a fraction 0 -> 1 from the unloaded beam, pseudo-arclength
    continuation); ``info['load_continuation']`` then says so. Raises
    :class:`deafm.errors.StaticSolveError` (a RuntimeError) with ``diagnostics['cause']`` "fold"
    (a located fold of that path: the evidence that no equilibrium exists) or why it failed.
    """
    n = rom.n_modes
    W = np.zeros(n) if guess is None else _modal_vector("guess", guess, n)
    if isinstance(tol, bool) or not (isinstance(tol, (int, float, np.floating)) and 0 < tol < 1):
        raise ValueError(f"tol must be a number in (0, 1), got {tol!r}")
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or max_iter < 1:
        raise ValueError(f"max_iter must be an integer >= 1, got {max_iter!r}")
    if rom.nd.law.singular and not rom.nd.Z - rom.tip(W) > 0:
        raise ValueError(f"guess puts the tip at or beyond the sample (w(1) = {rom.tip(W)!r} >= Z)")
    try:
        W, it, res, rel, steps = _newton(rom, W, tol, max_iter)
        extra = {}
    except _Stall as first:
        W1, extra = _load_path(rom)
        try:
            W, it, res, rel, steps = _newton(rom, W1, tol, max_iter)
        except _Stall as stall:
            raise StaticSolveError(f"equilibrium: the load continuation reached the full load but Newton "
                                   f"did not polish it: {stall}", cause=stall.cause,
                                   residual_norms=stall.res, u_last=stall.W, **extra) from None
        extra["first_attempt"] = {"message": str(first), "cause": first.cause, "residual_norms": first.res}
    Z = rom.nd.Z
    lam = linear_eigenvalues(rom, W)
    w1 = rom.tip(W)
    L = rom.params.L
    return Equilibrium(u=W, tip=float(w1 * L), gap=float((Z - w1) * L), stable=_is_stable(lam),
                       info={"iterations": it, "residual_norms": res, "relative_residuals": rel,
                             "step_norms": steps, "eigenvalues": lam, "tol": tol, **extra})


class _Stall(Exception):
    def __init__(self, message, cause, res, W):
        super().__init__(message)
        self.cause, self.res, self.W = cause, res, W


def _newton(rom, W, tol, max_iter):
    """Newton with the exact Jacobian (steps halved while they cross the sample); raises _Stall."""
    Z = rom.nd.Z
    res, rel, steps = [], [], []
    for it in range(max_iter + 1):
        R, K = rom.static_residual(W)
        F = force_scale(rom, W)
        res.append(float(np.max(np.abs(R))))
        rel.append(res[-1] / F if F > 0 else 0.0)
        if res[-1] <= tol * F + ROUND_OFF_FACTOR * _EPS * F:
            return W, it, res, rel, steps
        if it == max_iter or not np.isfinite(res[-1]):
            raise _Stall(f"Newton did not converge in {max_iter} iterations (last step "
                         f"{steps[-1] if steps else float('nan'):.3e}, relative residual {rel[-1]:.3e}, "
                         f"tol {tol!r})", "max_iter", res, W)
        try:
            dW = -np.linalg.solve(K, R)
        except np.linalg.LinAlgError as exc:
            raise _Stall(f"singular Jacobian at iteration {it}", "stall", res, W) from exc
        step = 1.0
        while rom.nd.law.singular and not Z - rom.tip(W + step * dW) > 0:
            step *= 0.5
            if step < 1e-12:
                raise _Stall("Newton step keeps crossing the sample", "contact", res, W)
        W = W + step * dW
        steps.append(float(np.max(np.abs(step * dW))))


def _load_path(rom):
    """Equilibrium at the full load by continuation in the load fraction lam from the unloaded beam
    (W = 0 at lam = 0): V -> lam V and f -> lam f (Eq. 22) in R (Eq. 27 at rest). Returns
    (W, info); raises StaticSolveError naming a located fold (the evidence of no equilibrium) or
    why the path ended."""
    V, p, Z, L = rom.nd.V_DC, rom.p, rom.nd.Z, rom.params.L
    c, eq, singular = rom.coefficients, rom.equations, rom.nd.law.singular

    def residual(W, lam):
        f = rom.lift(p @ W)[0]
        return eq.restoring(W[:, None], lam * V, lam * f)[:, 0]

    def jac_u(W, lam):
        f, f1, _, _ = rom.lift(p @ W)
        return eq.static_tangent(W[:, None], lam * V, lam * f, lam * f1)[0]

    def jac_lam(W, lam):
        f = rom.lift(p @ W)[0]
        dRdf = eq.restoring_tangents(W[:, None], lam * V, lam * f)[1][:, 0]
        return V * (c.Y10 @ W + c.Y11 * (lam * f)) + dRdf * f

    def stop(W, lam):
        return singular and not Z - p @ W > 0

    try:
        br = trace_branch(residual, jac_u, jac_lam, np.zeros(rom.n_modes), 0.0, lam_bounds=(-1.0, 1.0),
                          ds=0.05, ds_max=0.25, direction=1, max_steps=400, tol=1e-12, stop=stop,
                          stability=lambda W, lam, J: True)
    except ContinuationError as exc:
        raise StaticSolveError(f"equilibrium: no equilibrium found; the load continuation could not "
                               f"start ({exc})", cause="stall") from exc
    info = {"load_continuation": {"steps": br.info["n_steps"], "reason": br.info["reason"],
                                  "lam_reached": float(br.lam[-1])}}
    folds = [f for f in br.folds if 0.0 < f.lam < 1.0]
    if folds and not rom.nd.law.contact_event and br.lam[-1] == 1.0:
        # a law without a contact event: the path went on past the jump-in fold, back along the
        # unstable branch and up to the full load on the contact (repulsive) branch, as in the FE
        info["load_continuation"]["folds"] = [float(f.lam) for f in folds]
        return br.u[-1], info
    if folds:
        f = folds[0]
        raise StaticSolveError(
            f"equilibrium: no equilibrium; the load path from the unloaded beam has a fold (limit "
            f"point) at {f.lam:.6g} of the load (voltage and tip force), tip deflection "
            f"{(p @ f.u) * L:.6g} m there (the jump to contact or pull-in)", cause="fold",
            fold_load_fraction=float(f.lam), u_fold=f.u, u_last=br.u[-1], **info)
    if br.lam[-1] != 1.0:
        raise StaticSolveError(
            f"equilibrium: no equilibrium found; the load continuation ended at {br.lam[-1]:.6g} of "
            f"the load ({br.info['reason']}) without locating a fold",
            cause="contact" if br.info["reason"] == "stop" else "stall", u_last=br.u[-1], **info)
    return br.u[-1], info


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
    if rom.nd.law.singular and not rom.nd.Z - rom.tip(W) > 0:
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
    gap reaches ``contact_gap``. Without a contact event (a contact law such as "dmt") there is no
    contact stop: the branch crosses each kink of the law (the contact onset g = a0 of "dmt"),
    where the tip stiffness jumps (a kink of :func:`deafm.continuation.trace_branch`,
    a point put on it, listed in ``info['kinks']``), and goes on along the contact branch; where Z
    turns there, the onset is the pull-off fold (kind "kink"). Returns a :class:`StaticCurve` in
    continuation order (metres), ``folds`` as (Z, Delta) pairs located to solver precision;
    ``info['W']`` the modal amplitudes.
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
    p, n, law, eq = rom.p, rom.n_modes, rom.nd.law, rom.equations

    def residual(u, lam):
        return rom.static_residual(u, Z=lam)[0]

    def jac_u(u, lam):
        return rom.static_residual(u, Z=lam)[1]

    def jac_lam(u, lam):  # df/dZ = -f'(w1)
        f, f1, _, _ = rom.lift(p @ u, lam)
        return -eq.restoring_tangents(u[:, None], rom.nd.V_DC, f)[1][:, 0] * f1

    def stop(u, lam):  # without a contact event (e.g. a contact law) the branch goes on into contact
        g = lam - p @ u
        return (law.contact_event and g * L <= contact_gap) or (law.singular and not g > 0)

    def kink(u, lam):  # prod_j (g - k_j) over the law's kinks, g = Z - w(1) = lam - p . u (Eq. 10)
        k, dk = law.kink_function(lam - p @ u)
        return k, -dk * p, dk

    def stability(u, lam, J):
        return _is_stable(linear_eigenvalues(rom, u, lam))

    try:
        branch = trace_branch(residual, jac_u, jac_lam, np.zeros(n), hi, lam_bounds=(lo, hi), ds=ds,
                              ds_max=ds_max, direction=-1, max_steps=max_steps, tol=tol, stop=stop,
                              stability=stability, kink=kink if law.kinks else None)
    except StartError as exc:
        raise ValueError(f"Z: no equilibrium reachable from the undeflected beam at max(Z) = "
                         f"{hi * L!r} m (below the jump-to-contact separation?); the branch must start "
                         f"at a larger separation ({exc})") from exc
    w1 = branch.u @ p
    folds = [(float(fp.lam * L), float((fp.lam - p @ fp.u) * L)) for fp in branch.folds]
    info = dict(branch.info)
    info.update(W=branch.u, folds_W=[fp.u for fp in branch.folds], contact_gap=contact_gap,
                formulation=rom.formulation, n_modes=n, fold_kinds=[fp.kind for fp in branch.folds])
    return StaticCurve(Z=branch.lam * L, delta=(branch.lam - w1) * L, stable=branch.stable,
                       folds=folds, info=info)
