"""Free vibration of the FE beam linearised about a static equilibrium u* (Eq. 19-20).

Small motions u = u* + q e^{i omega t} of the undamped system satisfy the generalised eigenproblem

    K_t(u*) q = lambda M q,   lambda = omega^2,

with K_t the exact tangent. For ``"variational"`` K_t is symmetric and lambda real; for
``"paper"`` it is not (the voltage acts as a follower load, docs/reference.md#paper): lambda may come in complex
conjugate pairs, and then omega = sqrt(lambda) is returned complex (flutter). Negative lambda
(divergence) gives an imaginary omega. Dense problems are reduced to standard form with the
Cholesky factor of M and solved by LAPACK (eigh / eig); large ones (n > ``DENSE_LIMIT`` DOFs) use
ARPACK shift-invert about 0 (scipy.sparse.linalg.eigsh / eigs).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse.linalg as spla

from deafm import validate

__all__ = ["eigen", "omega_from_lambda", "DENSE_LIMIT"]

DENSE_LIMIT = 800


def omega_from_lambda(lam: np.ndarray) -> np.ndarray:
    """omega = sqrt(lambda); real array when every lambda is real and >= 0, else complex."""
    lam = np.asarray(lam)
    if np.iscomplexobj(lam) and np.all(lam.imag == 0):
        lam = lam.real
    if not np.iscomplexobj(lam) and np.all(lam >= 0):
        return np.sqrt(lam)
    return np.sqrt(lam.astype(complex))


def _sort(lam, vecs):
    order = np.lexsort((np.abs(np.imag(lam)), np.real(lam)))
    return lam[order], (None if vecs is None else vecs[:, order])


def eigen(system, u_eq: np.ndarray, k: int | None = None, t: float = 0.0, vectors: bool = False):
    """The k lowest (by real part) eigenvalues lambda of K_t(u_eq) q = lambda M q, and modes.

    Returns ``(lam, Q)``: lam real (symmetric case or all-real spectrum) or complex, ascending by
    real part; Q (n, k) mass-normalised mode shapes (coefficient vectors), or None.
    """
    n = system.n
    if k is None:
        k = n  # internal use: the whole spectrum
    validate.integer_at_least("k", k, 1, f"an integer in [1, {n}] (number of DOFs)", most=n)
    k = int(k)
    symmetric = system.formulation == "variational"
    if n <= DENSE_LIMIT or k > n // 2:
        Kt = system.stiffness_tangent(u_eq, t, fmt="dense")
        M = system.M.toarray()
        if symmetric:
            Ks = 0.5 * (Kt + Kt.T)  # exact symmetry up to round-off
            if vectors:
                return sla.eigh(Ks, M, subset_by_index=(0, k - 1))
            return sla.eigh(Ks, M, subset_by_index=(0, k - 1), eigvals_only=True), None
        L = sla.cholesky(M, lower=True)
        A = sla.solve_triangular(L, sla.solve_triangular(L, Kt, lower=True).T, lower=True).T
        if vectors:
            lam, Y = sla.eig(A)
            Q = sla.solve_triangular(L.T, Y, lower=False)
        else:
            lam, Q = sla.eigvals(A), None
        lam = lam.real if np.all(lam.imag == 0) else lam
        lam, Q = _sort(lam, Q)
        lam = lam[:k]
        if Q is not None:
            Q = Q[:, :k]
            Q = Q / np.sqrt(np.einsum("ik,ij,jk->k", Q.conj(), M, Q).real)
        return lam, Q
    Kt = system.stiffness_tangent(u_eq, t, fmt="csc")
    M = system.M.tocsc()
    if symmetric:
        lam, Q = spla.eigsh(0.5 * (Kt + Kt.T), k=k, M=M, sigma=0.0, which="LM")
    else:
        lam, Q = spla.eigs(Kt, k=k, M=M, sigma=0.0, which="LM")
        lam = lam.real if np.all(np.abs(lam.imag) <= 1e-12 * np.abs(lam)) else lam
    lam, Q = _sort(lam, Q)
    return lam, (Q if vectors else None)
