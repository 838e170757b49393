"""Harmonic balance with alternating frequency/time evaluation (AFT) and its exact Jacobian.

A periodic response of base frequency w = Omega / nu (``subharmonic`` nu = 1, 2, 3) is sought as
u(t) = c_0 + sum_{k=1}^{H} (c_{2k-1} cos k w t + c_{2k} sin k w t). The exact residual of the
system (Eq. 27 for the ROM, the FE weak form of Eq. 19-20) is evaluated at the N phases
theta_j = w t_j of :mod:`.fourier` -- no Taylor expansion of the van der Waals law or of f(W) --
and projected back on the harmonics:

    Rhat = P R(E c, w E1 c, w^2 E2 c, theta / w).

Its Jacobian is assembled in the frequency domain from the time-domain tangents (K, C, M)_j:

    dRhat/dc = sum_j P[:, j] (K_j E[j] + w C_j E1[j] + w^2 M_j E2[j]),

and, since the residual depends on t only through the phase Omega t (:mod:`.protocol`), the
Omega-derivative at fixed phases is dRhat/dOmega = P (C_j u_t,j + 2 M_j u_tt,j) / Omega, plus
P (dR/dOmega)_j where the system also depends on Omega itself (the optional protocol member
``residual_Omega``: the base drive's inertial load Omega^2 Y cos(Omega t),
docs/reference.md#base-excitation).
Newton's method with this Jacobian converges quadratically (tests/periodic).
"""

from __future__ import annotations

import numpy as np

from deafm.continuation import rounding_floor
from deafm.errors import SolverError
from deafm.threads import dense_threads

from .fourier import RealBasis
from .protocol import residuals_at, tangents_at

__all__ = ["samples", "hb_residual", "solve_hb", "embed_static", "check_subharmonic"]


def check_subharmonic(nu):
    if isinstance(nu, bool) or nu not in (1, 2, 3):
        raise ValueError(f"subharmonic must be 1, 2 or 3 (base frequency Omega/nu), got {nu!r}")
    return int(nu)


def samples(basis: RealBasis, x, n, w):
    """(u, u_t, u_tt) at the N phases, each (N, n), from the flat coefficients x (L n,)."""
    c = np.reshape(x, (2 * basis.H + 1, n))
    return basis.E @ c, w * (basis.E1 @ c), (w * w) * (basis.E2 @ c)


def hb_residual(system, basis: RealBasis, nu: int, x, jacobian: bool = True):
    """(Rhat (L n,), dRhat/dx (L n, L n) or None, dRhat/dOmega (L n,) or None) at ``system.Omega``."""
    n, Om = system.n, float(system.Omega)
    if not Om > 0:
        raise ValueError(f"Omega must be > 0 for a periodic response, got {Om!r}")
    w = Om / nu
    U, Ut, Utt = samples(basis, x, n, w)
    t = basis.theta / w
    N, L = basis.N, 2 * basis.H + 1
    Rs = residuals_at(system, U, Ut, Utt, t)
    Rhat = (basis.P @ Rs).ravel()
    if not jacobian:
        return Rhat, None, None
    K, C, M = tangents_at(system, U, Ut, Utt, t)
    A = np.stack([K, w * C, (w * w) * M])
    dOm = (np.einsum("Nab,Nb->Na", C, Ut) + 2.0 * np.einsum("Nab,Nb->Na", M, Utt)) / Om
    explicit = getattr(system, "residual_Omega", None)
    batch = getattr(system, "residual_Omega_batch", None)
    prm = getattr(system, "params", None)
    if batch is not None:  # a base drive Omega^2 Y cos(Omega t): Omega beyond the phase
        dOm = dOm + np.asarray(batch(U, Ut, Utt, t), dtype=float)
    elif explicit is not None and not (prm is not None and getattr(prm, "y_base", None) == 0.0):
        dOm = dOm + np.array([explicit(U[j], Ut[j], Utt[j], t[j]) for j in range(N)])
    J4 = (basis.jacobian_weights @ A.reshape(3 * N, n * n)).reshape(L, L, n, n)
    J4 = J4.transpose(0, 2, 1, 3)  # (l, a, m, b)
    return Rhat, J4.reshape(L * n, L * n), (basis.P @ dOm).ravel()


def embed_static(u_static, basis: RealBasis):
    """Flat HB coefficients of the constant response u(t) = u_static."""
    u_static = np.asarray(u_static, dtype=float)
    c = np.zeros((2 * basis.H + 1, u_static.size))
    c[0] = u_static
    return c.ravel()


def solve_hb(system, basis: RealBasis, nu: int, x0, *, tol: float = 1e-11, max_iter: int = 40):
    """Newton's method on Rhat(x) = 0 from x0. Returns (x, info) with ``residual_history``
    (||Rhat||_inf per iterate), ``update_history`` (scaled ||dx||_inf), ``iterations``.

    Converged when the update falls below ``tol`` times max(|x|_inf, tiny), or at the rounding
    floor of :func:`deafm.continuation.rounding_floor` (from the third update, one that did not
    halve while below sqrt(tol)), the rule the continuation's corrector uses. The FE's condition
    number grows as n_elements^4, so from ~24 elements the updates wander at 1e-11..1e-10 of |x|
    with the residual at 1e-16 (measured at 32 elements, H = 3: never below tol = 1e-11 in 40
    iterations); ``info`` says which test ended it (``converged_by`` "update" or "round-off"). A trial iterate at or
    past contact (the residual raises ValueError) is halved back towards the last iterate.
    Raises :class:`deafm.errors.SolverError` with the histories when it does not converge.
    """
    x = np.array(x0, dtype=float)
    hist, upd = [], []
    R, J, _ = hb_residual(system, basis, nu, x)
    for it in range(1, max_iter + 1):
        hist.append(float(np.max(np.abs(R))))
        try:
            with dense_threads(J.shape[0]):  # BLAS threads pay from ~1000 unknowns (deafm.threads)
                dx = np.linalg.solve(J, -R)
        except (np.linalg.LinAlgError, ValueError) as exc:
            raise SolverError(f"harmonic balance: singular Jacobian at iteration {it} ({exc})",
                              residual_history=hist, update_history=upd) from exc
        scale = max(float(np.max(np.abs(x))), 1e-300)
        lam = 1.0
        for _ in range(30):
            try:
                xn = x + lam * dx
                R, J, _ = hb_residual(system, basis, nu, xn)
                break
            except ValueError:  # contact in a trial iterate: damp the step
                lam *= 0.5
        else:
            raise SolverError("harmonic balance: every damped Newton step reaches contact",
                              residual_history=hist, update_history=upd)
        x = xn
        upd.append(float(np.max(np.abs(lam * dx))) / scale)
        by = None
        if lam == 1.0:
            if upd[-1] <= tol:
                by = "update"
            elif rounding_floor(upd[-1], upd[-2] if it > 1 else np.inf, it, tol):
                by = "round-off"
        if by is not None:
            hist.append(float(np.max(np.abs(R))))
            return x, {"iterations": it, "residual_history": hist, "update_history": upd,
                       "jacobian": J, "converged_by": by}
    raise SolverError(f"harmonic balance did not converge in {max_iter} Newton iterations "
                      f"(last scaled update {upd[-1]:.3e}, tol {tol:.1e})",
                      residual_history=hist, update_history=upd)
