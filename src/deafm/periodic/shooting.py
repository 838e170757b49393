"""Shooting for periodic responses, with the monodromy matrix from the variational equations.

The T-periodic orbit (T = 2 pi nu / Omega) is a fixed point of the period map of the Gauss
integrator (:mod:`.gauss`): F(y0) = Phi_T(y0) - y0 = 0, y0 = (u(0), u_t(0)). Newton's matrix is
dPhi_T/dy0 - I, with dPhi_T/dy0 the monodromy of the discrete map propagated step by step with
the same Newton matrix as the stages; its eigenvalues are the Floquet multipliers.
"""

from __future__ import annotations

import numpy as np

from deafm.errors import SolverError

from .gauss import integrate

__all__ = ["solve_shooting", "default_steps"]


def default_steps(nu: int) -> int:
    """Steps per orbit: 128 per forcing period (x nu); with 3 stages (order 6) the ROM's orbits
    are accurate to about 1e-11 relative."""
    return 128 * nu


def solve_shooting(system, nu, y0, *, n_steps=None, stages=3, tol=1e-11, max_iter=30):
    """Newton on Phi_T(y0) = y0. Returns (y0, monodromy, info) with ``residual_history``
    (||Phi_T(y0) - y0||_inf), ``update_history`` and ``u_steps`` (the orbit at every step)."""
    n = system.n
    Om = float(system.Omega)
    if not Om > 0:
        raise ValueError(f"Omega must be > 0 for a periodic response, got {Om!r}")
    T = 2.0 * np.pi * nu / Om
    n_steps = default_steps(nu) if n_steps is None else n_steps
    y = np.array(y0, dtype=float)
    hist, upd = [], []
    for it in range(1, max_iter + 1):
        u1, v1, Phi, info = integrate(system, y[:n], y[n:], 0.0, T, n_steps, stages=stages,
                                      sensitivity=True)
        F = np.concatenate([u1, v1]) - y
        hist.append(float(np.max(np.abs(F))))
        try:
            dy = np.linalg.solve(Phi - np.eye(2 * n), -F)
        except (np.linalg.LinAlgError, ValueError) as exc:
            raise SolverError(f"shooting: singular Newton matrix at iteration {it} ({exc})",
                              residual_history=hist, update_history=upd) from exc
        y = y + dy
        upd.append(float(np.max(np.abs(dy))) / max(float(np.max(np.abs(y))), 1e-300))
        # converged, or stagnating at the round-off floor (multipliers near 1 of a stiff FE mesh
        # make Phi - I ill-conditioned and amplify the rounding of the stage solves)
        if upd[-1] <= tol or (it >= 3 and upd[-1] > 0.25 * upd[-2] and upd[-1] <= 1e-8):
            u1, v1, Phi, info = integrate(system, y[:n], y[n:], 0.0, T, n_steps, stages=stages,
                                          sensitivity=True, record=True)
            hist.append(float(np.max(np.abs(np.concatenate([u1, v1]) - y))))
            return y, Phi, {"iterations": it, "residual_history": hist, "update_history": upd,
                            "u_steps": info["u_steps"], "n_steps": n_steps, "stages": stages, "T": T}
    raise SolverError(f"shooting did not converge in {max_iter} Newton iterations "
                      f"(last scaled update {upd[-1]:.3e})", residual_history=hist, update_history=upd)
