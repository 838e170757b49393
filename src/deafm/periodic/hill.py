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
import scipy.linalg as sla

from .fourier import RealBasis
from .hb import samples
from .protocol import dense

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
    n, H = system.n, basis.H
    w = float(system.Omega) / nu
    U, Ut, Utt = samples(basis, x, n, w)
    t = basis.theta / w
    N = basis.N
    Ks, Cs, Ms = (np.empty((N, n, n)) for _ in range(3))
    for j in range(N):
        Ks[j], Cs[j], Ms[j] = (dense(X) for X in system.tangents(U[j], Ut[j], Utt[j], t[j]))
    TK, TC, TM = (toeplitz_blocks(X, basis.theta, H) for X in (Ks, Cs, Ms))
    L = 2 * H + 1
    Dk = np.kron(np.diag(1j * w * np.arange(-H, H + 1)), np.eye(n))
    A0 = TK + TC @ Dk + TM @ Dk @ Dk
    A1 = TC + 2.0 * TM @ Dk
    m = L * n
    Aa = np.zeros((2 * m, 2 * m), complex)
    Aa[:m, m:] = np.eye(m)
    Aa[m:, :m] = -A0
    Aa[m:, m:] = -A1
    Bb = np.eye(2 * m, dtype=complex)
    Bb[m:, m:] = TM
    lam, Z = sla.eig(Aa, Bb)
    ok = np.isfinite(lam)
    lam, Z = lam[ok], Z[:, ok]
    q = np.abs(Z[:m]) ** 2  # (L n, m')
    energy = q.reshape(L, n, -1).sum(axis=1)  # (L, m')
    centre = (np.abs(np.arange(-H, H + 1))[:, None] * energy).sum(axis=0) / energy.sum(axis=0)
    keep = np.argsort(centre, kind="stable")[:2 * n]
    lam_k = lam[keep]
    T = 2.0 * np.pi / w
    with np.errstate(under="ignore"):
        mu = np.exp(lam_k * T)
    order = np.argsort(-np.abs(mu), kind="stable")
    return (mu[order], lam_k[order]) if return_exponents else mu[order]
