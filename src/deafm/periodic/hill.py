"""Hill's method: Floquet exponents of a harmonic-balance orbit.

A perturbation d(t) = exp(lam t) sum_{k=-H}^{H} q_k exp(i k w t) of the orbit satisfies the
linear variational equation M(t) d'' + C(t) d' + K(t) d = 0 ((K, C, M) the exact tangents along
the orbit). Projected on exp(i l w t) it gives the quadratic eigenproblem

    [lam^2 T_M + lam (T_C + 2 T_M D) + (T_K + T_C D + T_M D^2)] q = 0,

T_X[l, k] = (1/N) sum_j exp(-i l theta_j) X(theta_j) exp(i k theta_j) the Toeplitz (Hill) blocks of
X sampled at the HB phases, D = diag(i k w). It is solved by companion linearisation; of its
2 n (2H + 1) eigenvalues the 2 n whose eigenvectors are most centred in the harmonic index
(smallest energy-weighted mean |k|) are kept, and the multipliers are exp(lam 2 pi / w).
"""

from __future__ import annotations

import numpy as np

from .fourier import RealBasis
from .hb import samples
from .protocol import tangents_at

__all__ = ["hill_multipliers", "toeplitz_blocks"]


def toeplitz_blocks(Xs, theta, H):
    """(L n, L n) complex T[l, k] = mean_j e^{-i l th_j} X_j e^{i k th_j} = Xhat_{l-k}, l, k = -H..H
    (Xhat by the FFT of the samples at the equally spaced phases ``theta``)."""
    N, n, _ = Xs.shape
    Xhat = np.fft.fft(Xs, axis=0) / N
    k = np.arange(-H, H + 1)
    L = k.size
    T = Xhat[(k[:, None] - k[None, :]) % N]  # (L, L, n, n)
    return T.transpose(0, 2, 1, 3).reshape(L * n, L * n)


def hill_multipliers(system, basis: RealBasis, nu: int, x, return_exponents=False):
    """Floquet multipliers (2n, by decreasing modulus) of the HB orbit ``x`` by Hill's method.

    Assembled in the real Fourier basis (similar to the complex one of the module docstring, so
    the spectrum is the same): with T_X = P X E the projected multiplication by X(t) and
    d/dt -> lam + w D, the pencil is lam^2 T_M + lam (T_C + 2 w T_M D) + J_HB, J_HB the HB
    Jacobian. The harmonic index of rows 2k-1, 2k is k.
    """
    n, H = system.n, basis.H
    w = float(system.Omega) / nu
    U, Ut, Utt = samples(basis, x, n, w)
    t = basis.theta / w
    N, L = basis.N, 2 * H + 1
    Ks, Cs, Ms = tangents_at(system, U, Ut, Utt, t)
    TK, TC, TM = (_project(basis, X) for X in (Ks, Cs, Ms))
    Dw = np.kron(w * basis.D, np.eye(n))
    A0 = TK + TC @ Dw + TM @ Dw @ Dw
    A1 = TC + 2.0 * TM @ Dw
    m = L * n
    S = np.linalg.solve(TM, np.hstack([A0, A1]))
    comp = np.zeros((2 * m, 2 * m))
    comp[:m, m:] = np.eye(m)
    comp[m:, :m] = -S[:, :m]
    comp[m:, m:] = -S[:, m:]
    lam, Z = np.linalg.eig(comp)
    q = np.abs(Z[:m]) ** 2
    energy = q.reshape(L, n, -1).sum(axis=1)  # (L, 2m)
    index = np.concatenate([[0], np.repeat(np.arange(1, H + 1), 2)])
    centre = (index[:, None] * energy).sum(axis=0) / energy.sum(axis=0)
    lam_k = _select(lam[np.argsort(centre, kind="stable")], 2 * n, w)
    T = 2.0 * np.pi / w
    with np.errstate(under="ignore"):
        mu = np.exp(lam_k * T)
    order = np.argsort(-np.abs(mu), kind="stable")
    return (mu[order], lam_k[order]) if return_exponents else mu[order]


def liouville_log_det(system, basis: RealBasis, nu: int, x) -> float:
    """log det Phi(T) of the variational equation along the HB orbit ``x`` by Liouville's formula:
    for M du'' + C du' + K du = 0 in the state (du, du'), tr A(t) = -tr(M^{-1} C), so
    log det Phi = -int_0^T tr(M^{-1} C) dt (the trapezoidal rule on the basis samples: exact for
    the periodic trigonometric integrand up to aliasing). Equals sum(log |mu|) of the exact
    multipliers, whatever method computed them."""
    n = system.n
    w = float(system.Omega) / nu
    U, Ut, Utt = samples(basis, x, n, w)
    _, Cs, Ms = tangents_at(system, U, Ut, Utt, basis.theta / w)
    tr = np.trace(np.linalg.solve(Ms, Cs), axis1=1, axis2=2)
    return float(-np.mean(tr) * 2.0 * np.pi / w)


def _select(lam_sorted, count, w):
    """The first ``count`` exponents in centrality order, skipping copies lam + i k w (k != 0) of
    one already taken: at a multiplier on the negative real axis the copies sigma +- i w/2 are
    equally centred, and only one of them is an exponent."""
    out = []
    tol = 1e-6 * w
    for lam in lam_sorted:
        dup = False
        for a in out:
            d = lam - a
            k = round(d.imag / w)
            if k != 0 and abs(d.real) < tol and abs(d.imag - k * w) < tol:
                dup = True
                break
        if not dup:
            out.append(lam)
            if len(out) == count:
                break
    return np.array(out)


def _project(basis: RealBasis, Xs):
    """(L n, L n) matrix of c -> P (X_j (E c)_j): multiplication by the sampled X(t), projected."""
    N, n, _ = Xs.shape
    L = basis.E.shape[1]
    W = basis.jacobian_weights[:, :N]  # (L^2, N): P[l, j] E[j, m], the E block of the HB weights
    T = (W @ Xs.reshape(N, n * n)).reshape(L, L, n, n)
    return T.transpose(0, 2, 1, 3).reshape(L * n, L * n)
