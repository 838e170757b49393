"""Shape functions shared by the ROM and the FE: cantilever modes phi_n and the lifting g (Eq. 23).

Mode sign (docs/reference.md#mode-shapes): phi_n(x) = cos(b_n x) - cosh(b_n x) + s_n (sinh(b_n x) - sin(b_n x)),
s_n = (cosh b_n + cos b_n)/(sinh b_n + sin b_n), cos b_n cosh b_n = -1, normalised so that
int_0^1 phi_n^2 dx = 1. Then phi_1(1) = -2 and a positive modal amplitude moves the tip away from
the sample, which is what reproduces the printed alpha_q = +0.0441058.

Evaluation is written in exponentials scaled by e^{-b_n}, so it stays accurate for high modes
(no cosh - sinh cancellation, no overflow up to b_n ~ 1e5).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.polynomial import Polynomial
from scipy.optimize import brentq

__all__ = ["cantilever_beta", "Modes", "g", "G_POLY", "gauss_legendre"]


@lru_cache(maxsize=None)
def _beta(n: int) -> float:
    # cos b + 1/cosh b = 0 is cos b cosh b = -1 without overflow; one root in ((n-1) pi, n pi).
    f = lambda b: np.cos(b) + 1.0 / np.cosh(min(b, 700.0))
    return brentq(f, (n - 1) * np.pi + 1e-12, n * np.pi, xtol=1e-15, rtol=4 * np.finfo(float).eps)


def cantilever_beta(n_modes: int) -> np.ndarray:
    """First ``n_modes`` roots b_n of cos b cosh b = -1 (clamped-free beam), ascending."""
    if int(n_modes) != n_modes or n_modes < 1:
        raise ValueError(f"n_modes must be an integer >= 1, got {n_modes!r}")
    return np.array([_beta(n) for n in range(1, int(n_modes) + 1)])


@lru_cache(maxsize=64)
def _leggauss(n: int):
    x, w = np.polynomial.legendre.leggauss(n)  # an eigenvalue problem: cached, it is not free
    x.setflags(write=False)
    w.setflags(write=False)
    return x, w


def gauss_legendre(n: int, a: float = 0.0, b: float = 1.0):
    """n-point Gauss-Legendre nodes and weights on [a, b] (the reference rule is cached)."""
    if int(n) != n or n < 1:
        raise ValueError(f"number of Gauss points n must be an integer >= 1, got {n!r}")
    x, w = _leggauss(int(n))
    return 0.5 * (b - a) * x + 0.5 * (b + a), 0.5 * (b - a) * w


class Modes:
    """The first ``n_modes`` clamped-free beam modes in the paper's sign, orthonormal on [0, 1].

    ``modes(x, k)`` returns the k-th x-derivative (k = 0..4), shape (n_modes, len(x)).
    The nondimensional natural frequencies of the bare beam (Eq. 19 with no voltage, stretching
    or tip force) are ``sqrt(eta) * beta**2``.
    """

    def __init__(self, n_modes: int = 1):
        self.beta = cantilever_beta(n_modes)
        self.n_modes = len(self.beta)
        b = self.beta
        self.s = (np.cosh(np.minimum(b, 700.0)) + np.cos(b)) / (np.sinh(np.minimum(b, 700.0)) + np.sin(b))
        # 1 - s and 1 + s without cancellation; denominators scaled by e^{-b}
        den = 0.5 * (1.0 - np.exp(-2.0 * b)) + np.sin(b) * np.exp(-b)  # (sinh b + sin b) e^{-b}
        self._one_minus_s_scaled = (np.sin(b) - np.cos(b) - np.exp(-b)) / den  # (1 - s) e^{b}
        self._one_plus_s = 1.0 + self.s
        self.norm = 1.0
        xq, wq = gauss_legendre(max(64, 4 * self.n_modes + 32))
        self.norm = np.sqrt(np.sum(wq * self(xq) ** 2, axis=1))

    def __call__(self, x, k: int = 0) -> np.ndarray:
        if k not in (0, 1, 2, 3, 4):
            raise ValueError(f"derivative order k must be 0..4, got {k!r}")
        x = np.atleast_1d(np.asarray(x, dtype=float))
        b = self.beta[:, None]
        bx = b * x[None, :]
        shift = k * np.pi / 2
        trig = np.cos(bx + shift) - self.s[:, None] * np.sin(bx + shift)
        # cosh(bx) - s sinh(bx) = ((1-s) e^{bx} + (1+s) e^{-bx}) / 2, with (1-s) e^{bx} = (1-s)e^{b} e^{b(x-1)}
        hyp = 0.5 * (self._one_minus_s_scaled[:, None] * np.exp(b * (x[None, :] - 1.0))
                     + (-1) ** k * self._one_plus_s[:, None] * np.exp(-bx))
        out = b**k * (trig - hyp)
        return out / np.reshape(self.norm, (-1, 1))

    def tip(self, k: int = 0) -> np.ndarray:
        """phi_n^(k)(1) for every mode, shape (n_modes,)."""
        return self(np.array([1.0]), k)[:, 0]


#: g(x) of Eq. 23: g(0) = g'(0) = g(1) = g'(1) = g''(1) = 0, g'''(1) = 1 (Eq. 24).
G_POLY = Polynomial([0.0, 0.0, -1.0 / 6.0, 0.5, -0.5, 1.0 / 6.0])


def lifting_function(x, k: int = 0) -> np.ndarray:
    """k-th derivative of the lifting function g(x) of Eq. 23 (not named g: g is also the gap)."""
    if int(k) != k or k < 0:
        raise ValueError(f"derivative order k must be a non-negative integer, got {k!r}")
    return G_POLY.deriv(int(k))(np.asarray(x, dtype=float)) if k else G_POLY(np.asarray(x, dtype=float))
