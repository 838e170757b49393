"""Static equilibria of the FE beam: f(u, t) = F(t) (Eq. 19-20 without inertia), by Newton.

Newton uses the exact tangent df/du (:meth:`BeamSystem.force_and_tangent_band`) and a backtracking
line search (Armijo, halving) that also halves any step that would put the tip at or past the
sample (where the van der Waals law of Eq. 9 is singular; with H = 0 there is no tip force and no
such limit). The merit function is the total potential energy where the formulation has one
(``"variational"``: Pi = U_b + U_s + U_e + U_tip - F . u, :mod:`deafm_fe.energy`, whose gradient is
the residual; used while the Newton step descends it), else ||R||_2.
Convergence: ||R||_inf below ``tol`` times the size of the forces in play (bending, tip force,
applied loads) plus 64 eps times the size of the summands that cancel in the bending force (its
round-off floor): the relative-residual meaning of ``tol`` that the ROM shares (:mod:`deafm.api`).

When Newton from the start stalls, the equilibrium is sought along the load path instead: all loads
(voltage V, tip force eta3 / (Z - w(1))^2, the hooks F) scaled by a load fraction lam from the
unloaded beam (u = 0 at lam = 0) to lam = 1, by pseudo-arclength continuation
(:func:`deafm.continuation.trace_branch`; R is affine in lam). "No equilibrium" is reported only
with the evidence: a fold (limit point) of that path at lam < 1, located to solver precision.
Under "dmt" the path goes on past such a fold through the contact onset (a kink) and the
equilibrium in contact at lam = 1 is the answer (below the jump-in separation the free state is
gone; the tip rests on the sample). A
Newton stall at the round-off floor (a mesh too fine for double precision: the h^-4 conditioning
of the bending operator) is reported as such, not as a fold.
"""

from __future__ import annotations

import numpy as np

from deafm.api import ROUND_OFF_FACTOR
from deafm.continuation import ContinuationError, trace_branch
from deafm.errors import StaticSolveError
from deafm.threads import single_threaded_call
from deafm import validate

from .banded import banded_solve
from .energy import energy_terms

__all__ = ["solve_static", "StaticSolveError", "force_scale", "potential_energy"]

_EPS = np.finfo(float).eps
#: A stalled Newton whose residual is within this factor of the round-off floor stalled *at* it.
_ROUND_OFF_STALL = 1e3


def force_scale(system, u, t=0.0):
    """(physical, round-off) sizes of the force balance at u: the larger of ||eta K_b u||, the tip
    force and the applied loads; and || |eta K_b| |u| ||, the size of the summands that cancel in
    the bending force, which sets its round-off (inf-norms)."""
    phys = float(np.max(np.abs(system.K_bend @ u)))
    if system.has_tip:
        g = system.tip_gap(u, t)
        if g > 0 or not system.singular:
            phys = max(phys, abs(system.tip_terms(u, t)[1]))
    if system.has_applied:
        phys = max(phys, float(np.max(np.abs(system.applied_force(t)))))
    return phys, float(np.max(system.K_bend_abs @ np.abs(u)))


def potential_energy(system, u, t=0.0, F=None):
    """Total potential energy Pi(u) = U_b + U_s + U_e + U_tip - F . u of the variational formulation
    (Eq. 7, 8, 11, 13 nondimensional; :mod:`deafm_fe.energy`); its gradient is the static residual."""
    e = energy_terms(system, u, np.zeros_like(u), t)
    pi = e["bending"] + e["stretching"] + e["electric"] + e["tip"]
    return pi - (float(F @ u) if F is not None else 0.0)


class _Stall(Exception):
    """Newton from the start did not converge; ``cause`` and the history say how."""

    def __init__(self, message, cause, norms, u):
        super().__init__(message)
        self.cause, self.norms, self.u = cause, norms, u


def _check(system, u0, tol, max_iter):
    validate.number("tol", tol, "a number in (0, 1) (relative force residual)", lo=0.0, hi=1.0, lo_open=True,
                    hi_open=True)
    validate.integer_at_least("max_iter", max_iter, 1)
    n = system.n
    u = np.zeros(n) if u0 is None else np.array(u0, dtype=float, copy=True)
    if u.shape != (n,):
        raise ValueError(f"u0 must have shape ({n},), got {u.shape}")
    if system.has_tip:
        system.gap(u)  # raises for a start at or past contact (only under a singular law)
    return u


def _newton(system, u, t, tol, max_iter, F, energy):
    """Line-search Newton from u; returns (u, info) or raises :class:`_Stall`."""
    norms, rel = [], []
    contact = system.singular and system.has_tip

    def ok_gap(v):  # the line search keeps the tip of a singular law off the sample
        return not contact or system.tip_gap(v, t) > 0

    def resid(v):
        r, ab = system.force_and_tangent_band(v, t)
        return (r - F if F is not None else r), ab

    r, ab = resid(u)
    floor = 0.0
    for it in range(max_iter + 1):
        rn = float(np.max(np.abs(r)))
        if not np.isfinite(rn):
            raise _Stall(f"residual is not finite at iteration {it}", "stall", norms, u)
        norms.append(rn)
        phys, roundoff = force_scale(system, u, t)
        floor = ROUND_OFF_FACTOR * _EPS * roundoff
        rel.append(rn / phys if phys > 0 else 0.0)
        if rn == 0.0 or rn <= tol * phys + floor:
            return u, {"iterations": it, "residual_norms": np.array(norms),
                       "relative_residuals": np.array(rel), "converged": True, "tol": tol}
        if it == max_iter:
            break
        try:
            du = banded_solve(ab, -r)
        except np.linalg.LinAlgError as exc:
            raise _Stall(f"singular tangent at iteration {it} ({exc})", "stall", norms, u) from exc
        # merit: the energy while du descends it (variational), else ||R||^2
        slope = float(r @ du) if energy else 0.0
        use_energy = energy and slope < 0.0
        m0 = potential_energy(system, u, t, F) if use_energy else None
        r2 = float(r @ r)
        a, accepted = 1.0, False
        for _ in range(60):
            trial = u + a * du
            if ok_gap(trial):
                rt, abt = resid(trial)
                # the residual test also near the solution, where energy changes drop below rounding
                ok = float(rt @ rt) <= (1.0 - 1e-4 * a) * r2
                if use_energy and not ok:
                    ok = potential_energy(system, trial, t, F) <= m0 + 1e-4 * a * slope
                if ok and np.all(np.isfinite(rt)):
                    accepted = True
                    break
            a *= 0.5
        if not accepted:
            cause = "contact" if not ok_gap(u + 2.0**-60 * du) else "stall"
            if rn <= _ROUND_OFF_STALL * floor:
                cause = "round-off"
            raise _Stall(f"line search found no step that reduces the "
                         f"{'energy' if use_energy else 'residual'} at iteration {it}", cause, norms, u)
        u, r, ab = trial, rt, abt
    cause = "round-off" if min(norms[-3:]) <= _ROUND_OFF_STALL * floor else "max_iter"
    raise _Stall(f"Newton did not converge in {max_iter} iterations (||R||_inf = {norms[-1]:.3e})",
                 cause, norms, u)


def _round_off_error(system, stall, tol):
    n_el = system.ops.n_elements
    return StaticSolveError(
        f"Newton stalled at the round-off floor: ||R||_inf = {stall.norms[-1]:.3e} cannot be reduced "
        f"below the rounding of the bending force on {n_el} elements (its condition number grows as "
        f"h^-4; see deafm_fe.beam.MAX_ELEMENTS); this is not a fold. Use fewer elements or a larger "
        f"tol (got {tol!r})", cause="round-off", residual_norms=np.array(stall.norms), u_last=stall.u,
        n_elements=n_el)


def _load_path(system, t, tol, F):
    """Equilibrium at load fraction 1 by continuation from the unloaded beam (module docstring).

    Returns (u, info) or raises StaticSolveError with the evidence (fold) or the reason."""
    p = system.params
    # the same beam, unloaded: no voltage, no tip force, no base
    s0 = system.with_params(p.replace(H=0.0, phi_dc=0.0, phi_ac=0.0, y_base=0.0, force_law="vdw"))
    tip, contact = system.tip, system.singular and system.has_tip
    Fv = np.zeros(system.n) if F is None else F

    def parts(u):
        f1, a1 = system.force_and_tangent_band(u, t)
        f0, a0 = s0.force_and_tangent_band(u, t)
        return f0, a0, f1, a1

    def residual(u, lam):
        f0, _, f1, _ = parts(u)
        return (1.0 - lam) * f0 + lam * (f1 - Fv)

    def jac_u(u, lam):
        _, a0, _, a1 = parts(u)
        return system.layout.to_sparse((1.0 - lam) * a0 + lam * a1)

    def jac_lam(u, lam):
        f0, _, f1, _ = parts(u)
        return f1 - Fv - f0

    def stop(u, lam):
        return contact and not system.tip_gap(u, t) > 0

    # without a contact event (a repulsive law) the path may go on past the jump-in fold, back
    # along the unstable branch, through the law's kinks (the tip stiffness jumps at a contact
    # onset) and on along the contact branch to the full load
    law = system.law
    through = system.has_tip and not law.contact_event
    e_tip = np.zeros(system.n)
    e_tip[tip] = -1.0

    def kink(u, lam):
        v, dv = law.kink_function(system.tip_gap(u, t))
        return v, dv * e_tip, 0.0

    try:
        br = trace_branch(residual, jac_u, jac_lam, np.zeros(system.n), 0.0, lam_bounds=(-1.0, 1.0),
                          ds=0.05, ds_max=0.25, direction=1, max_steps=400, tol=1e-10, stop=stop,
                          stability=lambda u, lam, J: True, kink=kink if law.kinks and system.has_tip else None)
    except ContinuationError as exc:
        raise StaticSolveError(f"no equilibrium found: the load continuation could not start ({exc})",
                               cause="stall") from exc
    folds = [f for f in br.folds if 0.0 < f.lam < 1.0]
    info = {"load_continuation": {"steps": br.info["n_steps"], "reason": br.info["reason"],
                                  "lam_reached": float(br.lam[-1]), "kinks": len(br.info["kinks"])}}
    if through and br.lam[-1] == 1.0:  # reached (in contact), past the folds
        info["load_continuation"]["folds"] = [float(f.lam) for f in folds]
        return br.u[-1], info
    if folds:
        f = folds[0]
        raise StaticSolveError(
            f"no equilibrium: the load path from the unloaded beam has a fold (limit point) at "
            f"{f.lam:.6g} of the load (tip deflection {f.u[tip] * p.L:.6g} m there); past it the "
            "branch turns back (e.g. the jump to contact, or a softening beam)", cause="fold",
            fold_load_fraction=float(f.lam), u_fold=f.u, u_last=br.u[-1], **info)
    if br.lam[-1] != 1.0:
        raise StaticSolveError(
            f"no equilibrium found: the load continuation ended at {br.lam[-1]:.6g} of the load "
            f"({br.info['reason']}) without locating a fold", cause="contact" if br.info["reason"] == "stop"
            else "stall", u_last=br.u[-1], **info)
    return br.u[-1], info


@single_threaded_call  # banded solves of this size lose to BLAS threads (deafm.threads)
def solve_static(system, u0=None, t: float = 0.0, tol: float = 1e-12, max_iter: int = 60,
                 continuation: bool = True):
    """Equilibrium u at time t (voltage V(t), loads at t) from the start ``u0`` (default: zero).

    Returns ``(u, info)``; ``info['residual_norms']`` holds ||R||_inf per iteration so the
    quadratic convergence of the exact-tangent Newton can be checked (after a load continuation,
    those of the final Newton solve, and ``info['load_continuation']`` says how the path went).
    Raises :class:`deafm.errors.StaticSolveError` (a SolverError) with ``diagnostics['cause']``
    ``"fold"`` (with the load fraction of the located fold), ``"round-off"``, ``"contact"``,
    ``"max_iter"`` or ``"stall"``, the residual history and the last state. ``continuation=False``
    skips the load path (the Newton failure is then reported as it is).
    """
    u = _check(system, u0, tol, max_iter)
    F = system.applied_force(t) if system.has_applied else None
    energy = system.formulation == "variational"  # the loads are fixed at t: conservative
    try:
        return _newton(system, u, t, tol, max_iter, F, energy)
    except _Stall as stall:
        if stall.cause == "round-off":
            raise _round_off_error(system, stall, tol) from None
        if not continuation:
            raise StaticSolveError(f"{stall}; no equilibrium found from the start", cause=stall.cause,
                                   residual_norms=np.array(stall.norms), u_last=stall.u) from None
        first = stall
    u1, path = _load_path(system, t, tol, F)
    try:
        u, info = _newton(system, u1, t, tol, max_iter, F, energy)
    except _Stall as stall:
        if stall.cause == "round-off":
            raise _round_off_error(system, stall, tol) from None
        raise StaticSolveError(f"the load continuation reached the full load but Newton did not polish "
                               f"it: {stall}", cause=stall.cause, residual_norms=np.array(stall.norms),
                               u_last=stall.u, **path) from None
    info.update(path, first_attempt={"message": str(first), "cause": first.cause,
                                     "residual_norms": np.array(first.norms)})
    return u, info
