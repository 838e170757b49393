"""Fourier bases for harmonic balance on N equally spaced phases theta_j = 2 pi j / N.

Real basis of H harmonics (L = 2H + 1 rows): row 0 the mean, row 2k-1 cos(k theta), row 2k
sin(k theta). ``E`` (N, L) maps coefficients to samples, ``E1``/``E2`` to samples of the first and
second theta-derivatives, ``P`` (L, N) is the discrete projection (P E = I for N > 2H); applying P
to sampled residuals is the time-to-frequency half of the AFT scheme (a real DFT, written as a
matrix because N is small).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

__all__ = ["RealBasis", "real_basis", "default_samples"]


def default_samples(H: int) -> int:
    """N = max(16, 4H + 4): a cubic term of signals of H harmonics has harmonics up to 3H, which
    alias onto the retained ones only for N <= 4H, so the projection is exact (and so are Hill's
    blocks of a quadratic tangent times an H-harmonic vector); the non-polynomial van der Waals
    law and f(W) are sampled well enough while the tip stays clear of contact (raise
    ``n_samples`` near contact)."""
    return max(16, 4 * H + 4)


@dataclass(frozen=True)
class RealBasis:
    H: int
    N: int
    theta: np.ndarray
    E: np.ndarray
    E1: np.ndarray
    E2: np.ndarray
    P: np.ndarray
    D: np.ndarray  # (L, L) d/dtheta on coefficients

    @cached_property
    def jacobian_weights(self) -> np.ndarray:
        """(L^2, 3N): column (i N + j) holds P[l, j] F_i[j, m] at row (l L + m), F = (E, E1, E2) --
        the weights that carry the time-domain tangents (K, w C, w^2 M)_j into the HB Jacobian
        (:func:`deafm.periodic.hb.hb_residual`); the first N columns, the E block, are the projection
        c -> P (X_j (E c)_j) of Hill's method (:mod:`deafm.periodic.hill`). Built once per basis,
        (3N L^2) numbers."""
        L, N = 2 * self.H + 1, self.N
        Ebig = np.concatenate([self.E, self.E1, self.E2])  # (3N, L)
        P3 = np.concatenate([self.P, self.P, self.P], axis=1)  # (L, 3N)
        Wt = P3.T[:, :, None] * Ebig[:, None, :]  # (3N, L, L): P[l, j] E[j, m]
        return Wt.reshape(3 * N, L * L).T


def real_basis(H: int, N: int | None = None) -> RealBasis:
    if isinstance(H, bool) or not isinstance(H, (int, np.integer)) or H < 0:
        raise ValueError(f"harmonics must be an integer >= 0, got {H!r}")
    H = int(H)
    N = default_samples(H) if N is None else N
    if isinstance(N, bool) or not isinstance(N, (int, np.integer)) or N <= 2 * H:
        raise ValueError(f"n_samples must be an integer > 2 H = {2 * H}, got {N!r}")
    N = int(N)
    L = 2 * H + 1
    th = 2.0 * np.pi * np.arange(N) / N
    E = np.ones((N, L))
    D = np.zeros((L, L))
    for k in range(1, H + 1):
        E[:, 2 * k - 1] = np.cos(k * th)
        E[:, 2 * k] = np.sin(k * th)
        D[2 * k, 2 * k - 1] = -k  # d/dth cos = -k sin: coefficient of sin gets -k a_k
        D[2 * k - 1, 2 * k] = k   # d/dth sin = k cos
    P = (2.0 / N) * E.T
    P[0] = 1.0 / N
    return RealBasis(H, N, th, E, E @ D, E @ D @ D, P, D)
