"""Single-degree-of-freedom oscillators that satisfy the periodic protocol (test cases).

``Oscillator``:  u'' + c u' + (k + eps cos(Omega t)) u + alpha u^2 + gamma u^3 = F cos(Omega t).

With eps = 0 it is the forced Duffing oscillator (folds of the frequency response); with F = 0
and alpha = gamma = 0 the damped Mathieu equation, whose undamped transition curves are
a_r(q), b_r(q) of scipy.special.mathieu_a / mathieu_b after t -> 2 z / Omega:
z'' + (a - 2 q cos 2z) u = 0 with a = 4 k / Omega^2, q = -2 eps / Omega^2.

Base drive (docs/reference.md#base-excitation): with ``Y`` the holder moves as y_b = Y cos(Omega t),
u stays relative to it, the mass feels the inertial load -y_b'' = Omega^2 Y cos(Omega t), and the
gap is Z - y_b(t) - u. ``singular`` says whether a gap <= 0 is refused (like "vdw") or allowed
(like "dmt"); the oscillator itself has no tip force. ``params`` (optional) a Params used only for
the units of observables.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Oscillator"]


@dataclass(frozen=True)
class Oscillator:
    c: float = 0.0
    k: float = 1.0
    gamma: float = 0.0
    alpha: float = 0.0
    F: float = 0.0
    eps: float = 0.0
    Omega: float = 1.0
    Z: float = 1e6  # a notional gap far away (no contact)
    params: object = None
    n: int = 1
    Y: float = 0.0  # base (holder) amplitude: y_b(t) = Y cos(Omega t)
    singular: bool = True

    def __post_init__(self):
        for f in ("c", "k", "gamma", "alpha", "F", "eps", "Omega", "Z", "Y"):
            v = getattr(self, f)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) \
                    or not math.isfinite(v):
                raise ValueError(f"{f} must be a finite real number, got {v!r}")

    def at(self, **changes):
        return dataclasses.replace(self, **changes)

    def residual(self, u, u_t, u_tt, t=0.0):
        x = float(u[0])
        cs = math.cos(self.Omega * t)
        r = (u_tt[0] + self.c * u_t[0] + (self.k + self.eps * cs) * x + self.alpha * x * x
             + self.gamma * x**3 - (self.F + self.Omega**2 * self.Y) * cs)
        return np.array([r])

    def tangents(self, u, u_t=None, u_tt=None, t=0.0):
        x = float(u[0])
        K = self.k + self.eps * math.cos(self.Omega * t) + 2.0 * self.alpha * x + 3.0 * self.gamma * x * x
        return np.array([[K]]), np.array([[self.c]]), np.array([[1.0]])

    def tip_value(self, u):
        return float(u[0])

    def base_displacement(self, t):
        return self.Y * np.cos(self.Omega * np.asarray(t, dtype=float))

    def gap(self, u, t=0.0):
        g = self.Z - float(self.base_displacement(t)) - float(u[0])
        if self.singular and not g > 0:
            raise ValueError(f"gap must be > 0, got Z - y_b - u = {g!r}")
        return g

    def static_state(self):
        return np.zeros(1)
