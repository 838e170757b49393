"""Floquet multipliers: stability verdict, the crossing multiplier, and the amplitude of a
trigonometric polynomial (half its peak-to-peak value, extrema refined by Newton)."""

from __future__ import annotations

import numpy as np

__all__ = ["is_stable", "max_modulus", "crossing_kind", "half_peak_to_peak", "tip_harmonics"]

STABILITY_TOL = 1e-9


def max_modulus(mu) -> float:
    return float(np.max(np.abs(mu))) if np.size(mu) else 0.0


def is_stable(mu, tol: float = STABILITY_TOL) -> bool:
    """All |mu| < 1 + tol (the trivial multiplier +1 of autonomous systems is not excluded)."""
    return max_modulus(mu) < 1.0 + tol


def crossing_kind(mu_critical) -> str:
    """Kind of loss of stability by a multiplier leaving the unit circle at ``mu_critical``:
    near +1 a fold or a branch point (told apart by the branch's turning), near -1 a period
    doubling, otherwise a complex pair, Neimark-Sacker."""
    mu = complex(mu_critical)
    if abs(mu.imag) > 1e-3 * abs(mu):
        return "neimark-sacker"
    return "period-doubling" if mu.real < 0 else "fold"


def tip_harmonics(samples) -> np.ndarray:
    """Complex X_k (k = 0..N/2 - 1) of equally spaced samples over one period,
    s(theta) = Re sum_k X_k exp(i k theta) (X_0 real, X_k = 2 * DFT_k / N)."""
    s = np.asarray(samples, dtype=float)
    N = s.size
    F = np.fft.rfft(s) / N
    X = 2.0 * F
    X[0] = F[0]
    K = (N - 1) // 2 + 1  # drop the Nyquist term of even N
    return X[:K]


def _series(X, th, d=0):
    k = np.arange(X.size)
    ph = np.exp(1j * np.outer(th, k))
    return np.real(ph @ (X * (1j * k) ** d))


def half_peak_to_peak(X) -> float:
    """(max - min)/2 of s(theta) = Re sum_k X_k e^{i k theta}: a dense scan, then Newton on
    s'(theta) = 0 from the extreme samples (accurate to rounding)."""
    X = np.asarray(X, dtype=complex)
    if X.size < 2:
        return 0.0
    th = np.linspace(0.0, 2.0 * np.pi, 16 * X.size + 64, endpoint=False)
    s = _series(X, th)
    out = []
    for j in (int(np.argmax(s)), int(np.argmin(s))):
        t = th[j]
        for _ in range(30):
            d1, d2 = _series(X, [t], 1)[0], _series(X, [t], 2)[0]
            if d2 == 0.0:
                break
            step = d1 / d2
            t -= step
            if abs(step) < 1e-15:
                break
        v = _series(X, [t])[0]
        out.append(v if (v >= s[j]) == (j == int(np.argmax(s))) else s[j])
    return 0.5 * abs(out[0] - out[1])
