"""Static equilibria of the FE beam: f(u, t) = F(t) (Eq. 19-20 without inertia), by Newton.

Newton uses the exact tangent df/du (:meth:`BeamSystem.force_and_tangent_band`) and a backtracking
line search on ||R||_2 (Armijo, halving), which also halves any step that would put the tip at or
past the sample (where the van der Waals law of Eq. 9 is singular). Convergence: ||R||_inf below
``tol`` times the size of the forces in play (bending, tip force, applied loads) plus 64 eps times
the size of the summands that cancel in the bending force (its round-off floor): the
relative-residual meaning of ``tol`` that the ROM shares (:mod:`deafm.api`).
"""

from __future__ import annotations

import numpy as np

from deafm.api import ROUND_OFF_FACTOR
from deafm.threads import single_threaded_call

from .banded import banded_solve

__all__ = ["solve_static", "StaticSolveError", "force_scale"]

_EPS = np.finfo(float).eps


class StaticSolveError(RuntimeError):
    """Newton did not converge to an equilibrium (message says why)."""


def force_scale(system, u, t=0.0):
    """(physical, round-off) sizes of the force balance at u: the larger of ||eta K_b u||, the tip
    force and the applied loads; and || |eta K_b| |u| ||, the size of the summands that cancel in
    the bending force, which sets its round-off (inf-norms)."""
    phys = float(np.max(np.abs(system.K_bend @ u)))
    if system.eta3 != 0.0:
        g = system.Z - u[system.tip]
        if g > 0:
            phys = max(phys, system.eta3 / (g * g))
    if system.has_loads:
        phys = max(phys, float(np.max(np.abs(system.external_force(t)))))
    return phys, float(np.max(system.K_bend_abs @ np.abs(u)))


@single_threaded_call  # banded solves of this size lose to BLAS threads (deafm.threads)
def solve_static(system, u0=None, t: float = 0.0, tol: float = 1e-12, max_iter: int = 60):
    """Equilibrium u at time t (voltage V(t), loads at t) from the start ``u0`` (default: zero).

    Returns ``(u, info)``; ``info['residual_norms']`` holds ||R||_inf per iteration so the
    quadratic convergence of the exact-tangent Newton can be checked. Raises
    :class:`StaticSolveError` if the iteration stalls or exceeds ``max_iter``.
    """
    if not tol > 0:
        raise ValueError(f"tol must be > 0, got {tol!r}")
    n = system.n
    u = np.zeros(n) if u0 is None else np.array(u0, dtype=float, copy=True)
    if u.shape != (n,):
        raise ValueError(f"u0 must have shape ({n},), got {u.shape}")
    system.gap(u)  # raises for a start at or past contact
    norms, rel = [], []
    F = system.external_force(t) if system.has_loads else None

    def resid(v):
        r, ab = system.force_and_tangent_band(v, t)
        if F is not None:
            r = r - F
        return r, ab

    r, ab = resid(u)
    for it in range(max_iter + 1):
        rn = float(np.max(np.abs(r)))
        norms.append(rn)
        phys, roundoff = force_scale(system, u, t)
        rel.append(rn / phys if phys > 0 else 0.0)
        if rn == 0.0 or rn <= tol * phys + ROUND_OFF_FACTOR * _EPS * roundoff:
            return u, {"iterations": it, "residual_norms": np.array(norms),
                       "relative_residuals": np.array(rel), "converged": True, "tol": tol}
        if it == max_iter:
            break
        du = banded_solve(ab, -r)
        a, r2 = 1.0, float(r @ r)
        for _ in range(40):
            trial = u + a * du
            if system.Z - trial[system.tip] > 0:
                rt, abt = resid(trial)
                if float(rt @ rt) <= (1.0 - 1e-4 * a) * r2 or a < 1e-10:
                    break
            a *= 0.5
        else:
            raise StaticSolveError("line search failed: no step reduces the residual")
        if system.Z - trial[system.tip] <= 0:
            raise StaticSolveError("Newton steps keep reaching the sample: no equilibrium found")
        u, r, ab = trial, rt, abt
    raise StaticSolveError(
        f"Newton did not converge in {max_iter} iterations (||R||_inf = {norms[-1]:.3e}); "
        "the equilibrium may not exist (past the jump-to-contact fold)"
    )
