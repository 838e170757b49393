"""Gauss-Legendre collocation (s stages, order 2s) for R(u, u_t, u_tt, t) = 0, with exact
discrete sensitivities.

On the first-order form y = (u, v), v = u_t, one step of length h from (u0, v0) takes the stage
accelerations A_i (i = 1..s) as unknowns:

    V_i = v0 + h sum_j a_ij A_j,   U_i = u0 + h c_i v0 + h^2 sum_j (a^2)_ij A_j,
    R(U_i, V_i, A_i, t0 + c_i h) = 0,

then u1 = u0 + h v0 + h^2 sum_i (b a)_i A_i, v1 = v0 + h sum_i b_i A_i. This is the s-stage Gauss
Runge-Kutta method (A-stable, symplectic for conservative systems). Newton's matrix is

    G_ij = h^2 (a^2)_ij K_i + h a_ij C_i + delta_ij M_i     ((K, C, M)_i the tangents at stage i),

and the derivative of the step map, dA/d(u0, v0) = -G^{-1} [K_i, h c_i K_i + C_i], uses G at the
converged stages, so the product of the step derivatives is the exact Jacobian of the discrete
map: the monodromy matrix of the discretised orbit (shooting, Floquet multipliers).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from deafm.errors import SolverError

from .protocol import dense

__all__ = ["tableau", "integrate", "stage_times", "monodromy_from_stages"]


@lru_cache(maxsize=None)
def tableau(s: int):
    """(a, b, c) of the s-stage Gauss-Legendre method (collocation at the Legendre nodes on [0, 1])."""
    if s not in (1, 2, 3, 4):
        raise ValueError(f"stages must be 1, 2, 3 or 4, got {s!r}")
    x, _ = np.polynomial.legendre.leggauss(s)
    c = 0.5 * (x + 1.0)
    a = np.empty((s, s))
    b = np.empty(s)
    for j in range(s):
        others = np.delete(c, j)
        lj = np.poly1d(np.poly(others)) / np.prod(c[j] - others)  # Lagrange basis l_j
        Lj = lj.integ()
        b[j] = Lj(1.0) - Lj(0.0)
        a[:, j] = Lj(c) - Lj(0.0)
    return a, b, c


def _check_steps(n_steps):
    if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
        raise ValueError(f"n_steps must be an integer >= 1, got {n_steps!r}")
    return int(n_steps)


def integrate(system, u0, v0, t0, t_end, n_steps, *, stages=3, sensitivity=False, tol=1e-13,
              max_iter=20, record=False):
    """Integrate from (u0, v0) at t0 to t_end in ``n_steps`` equal Gauss steps.

    Returns (u, v, Phi, info): Phi the (2n, 2n) derivative of (u, v)(t_end) with respect to
    (u0, v0) when ``sensitivity`` (else None); info the Newton iteration count and, with
    ``record``, ``u_steps`` (n_steps + 1, n), the state at every step. Stage Newton has converged
    when h^2 |dA| is below ``tol`` times the size of the state (or stagnates at the round-off
    floor below 1e-9 of it, as it does for stiff FE meshes, K h^2 >> 1); a failure raises
    SolverError with the update history.
    """
    n_steps = _check_steps(n_steps)
    a, b, c = tableau(stages)
    s, n = stages, system.n
    h = (t_end - t0) / n_steps
    a2 = a @ a
    beta = h * h * (b @ a)
    u, v = np.array(u0, dtype=float), np.array(v0, dtype=float)
    Phi = np.eye(2 * n) if sensitivity else None
    Acc = None
    n_newton = 0
    rec = [u.copy()] if record else None
    for k in range(n_steps):
        tk = t0 + k * h
        ts = tk + c * h
        if Acc is None:  # first guess: the acceleration at t0 from R(u, v, A, t0) = 0
            _, _, M0 = system.tangents(u, v, np.zeros(n), tk)
            r0 = system.residual(u, v, np.zeros(n), tk)
            Acc = np.tile(-np.linalg.solve(dense(M0), r0), (s, 1))
        upd = []
        for it in range(max_iter + 1):
            Vs = v + h * (a @ Acc)
            Us = u + h * np.outer(c, v) + h * h * (a2 @ Acc)
            R = np.concatenate([system.residual(Us[i], Vs[i], Acc[i], ts[i]) for i in range(s)])
            G = np.zeros((s * n, s * n))
            tang = [tuple(dense(X) for X in system.tangents(Us[i], Vs[i], Acc[i], ts[i])) for i in range(s)]
            for i in range(s):
                Ki, Ci, Mi = tang[i]
                for j in range(s):
                    blk = (h * h * a2[i, j]) * Ki + (h * a[i, j]) * Ci
                    if i == j:
                        blk = blk + Mi
                    G[i * n:(i + 1) * n, j * n:(j + 1) * n] = blk
            dA = -np.linalg.solve(G, R).reshape(s, n)
            # the update's effect on the step's displacement, relative to the state's size
            sigma = max(float(np.max(np.abs(u))), h * float(np.max(np.abs(v))),
                        h * h * float(np.max(np.abs(Acc))), 1e-300)
            upd.append(h * h * float(np.max(np.abs(dA))) / sigma)
            done = upd[-1] <= tol or (it >= 2 and upd[-1] > 0.5 * upd[-2] and upd[-1] <= 1e-9)
            if done or it == max_iter:
                break
            Acc = Acc + dA
            n_newton += 1
        if not done:
            raise SolverError(f"Gauss collocation: stage Newton did not converge at t = {tk!r} "
                              f"(step {k} of {n_steps}, h = {h!r}; scaled updates {upd[-4:]})", t=tk, step=k,
                              update_history=upd)
        Acc = Acc + dA  # final (tiny) correction; G (at the converged stages) serves the sensitivity
        if sensitivity:
            rhs = np.zeros((s * n, 2 * n))
            for i in range(s):
                Ki, Ci, _ = tang[i]
                rhs[i * n:(i + 1) * n, :n] = Ki
                rhs[i * n:(i + 1) * n, n:] = (h * c[i]) * Ki + Ci
            X = -np.linalg.solve(G, rhs).reshape(s, n, 2 * n)
            S = np.zeros((2 * n, 2 * n))
            S[:n] = np.tensordot(beta, X, axes=1)
            S[:n, :n] += np.eye(n)
            S[:n, n:] += h * np.eye(n)
            S[n:] = h * np.tensordot(b, X, axes=1)
            S[n:, n:] += np.eye(n)
            Phi = S @ Phi
        u = u + h * v + np.tensordot(beta, Acc, axes=1)
        v = v + h * np.tensordot(b, Acc, axes=1)
        if record:
            rec.append(u.copy())
    info = {"stage_newton_iterations": n_newton, "n_steps": n_steps, "stages": stages}
    if record:
        info["u_steps"] = np.array(rec)
    return u, v, Phi, info


def stage_times(T, n_steps, stages):
    """(n_steps, stages) stage times of the Gauss method with n_steps equal steps over [0, T]."""
    _, _, c = tableau(stages)
    h = T / n_steps
    return h * (np.arange(n_steps)[:, None] + c[None, :])


def monodromy_from_stages(K, C, M, T):
    """Monodromy (2n, 2n) over [0, T] of the linear periodic system M(t) d'' + C(t) d' + K(t) d = 0
    by the Gauss method, from its tangents at the stage times (:func:`stage_times`), each
    (n_steps, stages, n, n). The step is linear, so all step matrices come from one batched solve
    (G X = -[K_i, h c_i K_i + C_i], G as in the module docstring), then their product."""
    n_steps, s, n, _ = K.shape
    a, b, c = tableau(s)
    h = T / n_steps
    a2 = a @ a
    G = (h * h) * np.einsum("ij,kiab->kiajb", a2, K) + h * np.einsum("ij,kiab->kiajb", a, C)
    idx = np.arange(s)
    G[:, idx, :, idx, :] += M.transpose(1, 0, 2, 3)
    G = G.reshape(n_steps, s * n, s * n)
    rhs = np.concatenate([K, h * c[None, :, None, None] * K + C], axis=3).reshape(n_steps, s * n, 2 * n)
    X = -np.linalg.solve(G, rhs).reshape(n_steps, s, n, 2 * n)
    beta = h * h * (b @ a)
    S = np.zeros((n_steps, 2 * n, 2 * n))
    S[:, :n] = np.einsum("s,ksab->kab", beta, X)
    S[:, n:] = h * np.einsum("s,ksab->kab", b, X)
    eye = np.eye(n)
    S[:, :n, :n] += eye
    S[:, :n, n:] += h * eye
    S[:, n:, n:] += eye
    Phi = S[0]
    for k in range(1, n_steps):
        Phi = S[k] @ Phi
    return Phi
