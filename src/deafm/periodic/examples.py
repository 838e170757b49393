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

__all__ = ["Oscillator", "TipOscillator"]


def _check_reals(obj, names):
    """ValueError naming the first field of ``names`` that is not a finite real number."""
    for f in names:
        v = getattr(obj, f)
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) \
                or not math.isfinite(v):
            raise ValueError(f"{f} must be a finite real number, got {v!r}")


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
        _check_reals(self, ("c", "k", "gamma", "alpha", "F", "eps", "Omega", "Z", "Y"))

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


@dataclass(frozen=True)
class TipOscillator:
    """A forced oscillator above a sample with a smooth attractive/repulsive tip force (a test
    case for approach curves: the gap g = Z - u closes as Z falls, no contact singularity)::

        u'' + c u' + k u = F cos(Omega t) + h / g^2 - h s^6 / g^8,   g = Z - u.

    The h / g^2 term pulls towards the sample (van der Waals-like), the s^6 / g^8 term pushes
    back (a stiff repulsive core below g ~ s), which makes the AM approach curve bistable.
    """

    c: float = 0.02
    k: float = 1.0
    F: float = 0.02
    h: float = 1e-3
    s: float = 0.05
    Omega: float = 1.0
    Z: float = 3.0
    params: None = None
    n: int = 1

    def __post_init__(self):
        _check_reals(self, ("c", "k", "F", "h", "s", "Omega", "Z"))

    def at(self, **changes):
        return dataclasses.replace(self, **changes)

    def force(self, g, d=0):
        """The tip force F_ts(g) towards the sample (d = 0) or its d-th derivative in g (d = 1)."""
        h, s6 = self.h, self.s**6
        if d == 0:
            return h / g**2 - h * s6 / g**8
        return -2.0 * h / g**3 + 8.0 * h * s6 / g**9

    def gap(self, u):
        g = self.Z - float(u[0])
        if not g > 0:
            raise ValueError(f"gap must be > 0, got Z - u = {g!r}")
        return g

    def tip_value(self, u):
        return float(u[0])

    def residual(self, u, u_t, u_tt, t=0.0):
        g = self.gap(u)
        return np.array([u_tt[0] + self.c * u_t[0] + self.k * u[0] - self.F * math.cos(self.Omega * t)
                         - self.force(g)])

    def tangents(self, u, u_t=None, u_tt=None, t=0.0):
        g = self.gap(u)
        # d/du of -F_ts(Z - u) is +F_ts'(g)
        return np.array([[self.k + self.force(g, 1)]]), np.array([[self.c]]), np.array([[1.0]])

    def residual_dZ(self, u, u_t=None, u_tt=None, t=0.0):
        """dR/dZ at fixed u: -F_ts'(g) (the optional protocol member for continuation in Z)."""
        return np.array([-self.force(self.gap(u), 1)])

    def static_state(self):
        """k u = F_ts(Z - u) by Newton from u = 0 (the branch connected to the far sample)."""
        u = 0.0
        for _ in range(100):
            g = self.Z - u
            r = self.k * u - self.force(g)
            du = -r / (self.k + self.force(g, 1))
            u += du
            if abs(du) <= 1e-15 * max(abs(u), 1e-300) or abs(r) == 0.0:
                return np.array([u])
        raise ValueError(f"no static state of the TipOscillator at Z = {self.Z!r}")
