"""First-order multiple-scales results for the cubic model Eq. 37 / Eq. 45.

Free vibration (Eq. 37 with C = 0): W = a0 cos(omega t + beta0) + a0^2 alpha_q/(6 omega0^2) [cos(2 omega t
+ 2 beta0) - 3] (Eq. 38), omega = omega0 + kappa a0^2 (Eq. 39) with

    kappa = (9 alpha_c omega0^2 - 10 alpha_q^2) / (24 omega0^3).

Primary resonance of Eq. 45, Omega = omega0 + sigma, keeping the F1 cos(Omega t) forcing only
(docs/reference.md#e6: the parametric term (F2 + F3) cos(Omega t) W is a higher-order effect at
primary resonance and is ignored, as in the paper). Writing W = a cos(Omega t - gamma) + O(eps),
the slow flow (derived for this module, the standard Duffing-type reduction with the quadratic
term folded into kappa at second order) is

    a'       = -mu a + G sin(gamma),
    a gamma' = sigma a - kappa a^3 + G cos(gamma),       G = F1 / (2 omega0),

with mu = C/2, whose fixed points give [(C/2)^2 + (sigma - kappa a^2)^2] a^2 = G^2 (Eq. 46 corrected,
docs/reference.md#e4, docs/reference.md#e5). ``printed=True`` evaluates Eq. 46 exactly as printed: alpha_q in place of
alpha_c in kappa, and C^2 in place of (C/2)^2 (mu = C).

Stability of a fixed point: the slow-flow Jacobian has trace -2 mu and determinant
    det = mu^2 + s^2 - 2 kappa a^2 s,   s = sigma - kappa a^2,
so a point is a saddle (unstable) where det < 0; saddle-nodes (jumps) are where det = 0 on the curve.
Eliminating sigma there gives the quartic mu^2 u^4 - G^2 u^3 + G^4/(4 kappa^2) = 0 in u = a^2, whose
positive roots are polished by Newton to machine precision.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from deafm import validate

__all__ = ["kappa", "free_vibration", "backbone", "slow_flow", "slow_flow_jacobian",
           "FrequencyResponse", "frequency_response", "jump_points"]


def _check_omega0(omega0):
    validate.positive("omega0", omega0, "a finite number > 0 (a stable linearisation)")


def kappa(omega0, alpha_q, alpha_c, printed=False):
    """Backbone coefficient kappa of Eq. 39/46; ``printed`` uses alpha_q for alpha_c (Eq. 46 as printed)."""
    _check_omega0(omega0)
    validate.finite("alpha_q", alpha_q)
    validate.finite("alpha_c", alpha_c)
    ac = alpha_q if printed else alpha_c
    return (9.0 * ac * omega0**2 - 10.0 * alpha_q**2) / (24.0 * omega0**3)


def free_vibration(t, a0, beta0, omega0, alpha_q, alpha_c):
    """Eq. 38 with the frequency of Eq. 39 (nondimensional time t)."""
    _check_omega0(omega0)
    validate.finite("a0", a0)
    validate.finite("beta0", beta0)
    t = validate.finite_array("t", t)
    om = backbone(a0, omega0, alpha_q, alpha_c)
    th = om * t + beta0
    return a0 * np.cos(th) + a0**2 * alpha_q / (6.0 * omega0**2) * (np.cos(2.0 * th) - 3.0)


def backbone(a, omega0, alpha_q, alpha_c):
    """Eq. 39: omega = omega0 [1 + (9 omega0^2 alpha_c - 10 alpha_q^2)/(24 omega0^4) a^2]."""
    return omega0 + kappa(omega0, alpha_q, alpha_c) * validate.finite_array("a", a) ** 2


def slow_flow(a, gamma, sigma, kap, mu, G):
    """(a', gamma') of the slow flow of Eq. 45 (module docstring), whose fixed points are Eq. 46."""
    return (-mu * a + G * np.sin(gamma),
            sigma - kap * a * a + G * np.cos(gamma) / a)


def slow_flow_jacobian(a, gamma, sigma, kap, mu, G):
    """Exact Jacobian d(a', gamma')/d(a, gamma) of :func:`slow_flow` (stability of Eq. 46 points)."""
    return np.array([[-mu, G * np.cos(gamma)],
                     [-2.0 * kap * a - G * np.cos(gamma) / a**2, -G * np.sin(gamma) / a]])


@dataclass
class FrequencyResponse:
    """Frequency-response curve of Eq. 46: for each amplitude ``a`` two detunings ``sigma[0]`` (lower,
    sigma < kappa a^2) and ``sigma[1]`` (upper), ``Omega = omega0 + sigma``, stability of every
    point, and the jump (saddle-node) points as (Omega, a) pairs."""

    a: np.ndarray
    sigma: np.ndarray  # (2, n)
    Omega: np.ndarray  # (2, n)
    stable: np.ndarray  # (2, n) bool
    jumps: list
    omega0: float
    kappa: float
    mu: float
    G: float
    printed: bool
    info: dict = field(default_factory=dict)


#: the names rom.py imports (until it calls deafm.validate itself)
_check_real, _finite_array = validate.finite, validate.finite_array  # the names rom.py imports


def jump_points(kap, mu, G):
    """Saddle-node (jump) points (sigma, a) of the Eq. 46 frequency response, ascending in a."""
    if kap == 0.0 or G == 0.0:
        return []
    # scale u = a^2 by u_s so the quartic is O(1)
    u_s = (G * G / (4.0 * kap * kap)) ** (1.0 / 3.0)
    c4, c3, c0 = mu * mu * u_s**4, -G * G * u_s**3, G**4 / (4.0 * kap * kap)
    scale = abs(c3)
    poly = np.array([c4, c3, 0.0, 0.0, c0]) / scale
    out = []
    for r in np.roots(poly) if c4 != 0.0 else np.roots(poly[1:]):
        if abs(r.imag) > 1e-6 * max(1.0, abs(r)) or r.real <= 0:
            continue
        U = r.real
        for _ in range(50):  # Newton polish
            pv = np.polyval(poly, U)
            dp = np.polyval(np.polyder(poly), U)
            step = pv / dp
            U -= step
            if abs(step) <= 4e-16 * abs(U):
                break
        u = U * u_s
        a = math.sqrt(u)
        s = G * G / (2.0 * kap * u * u)
        out.append((kap * u + s, a))
    return sorted(out, key=lambda p: p[1])


def frequency_response(omega0, alpha_q, alpha_c, C, F1, a=None, n=400, printed=False):
    """Eq. 46 solved for sigma(a) on both branches, with stability and jump frequencies.

    Parameters: omega0, alpha_q, alpha_c, C (= C_bar, the W' coefficient of Eq. 45), F1 (Eq. 45),
    ``a`` amplitudes in (0, a_max] (default: ``n`` >= 2 points up to the peak a_max = G/mu,
    clustered near it; when mu = 0, up to 4x the jump amplitude), ``printed`` -- Eq. 46 exactly as
    printed. ``info['a_max']`` is None when C = 0 (the undamped curve has no peak).
    """
    _check_omega0(omega0)
    validate.integer_at_least("n", n, 2, "an integer >= 2 (points on the curve)")
    validate.flag("printed", printed)
    for name, v in (("alpha_q", alpha_q), ("alpha_c", alpha_c), ("F1", F1)):
        validate.finite(name, v)
    validate.nonneg("C", C, "a finite number >= 0")
    if F1 == 0:
        raise ValueError("F1 must be non-zero (no primary-resonance forcing: phi_ac = 0 or phi_dc = 0?)")
    kap = kappa(omega0, alpha_q, alpha_c, printed)
    mu = C if printed else 0.5 * C
    G = abs(F1) / (2.0 * omega0)
    jumps = jump_points(kap, mu, G)
    a_max = G / mu if mu > 0 else math.inf
    if a is None:
        if mu > 0:
            a = a_max * np.sin(np.linspace(1e-3, 0.5 * np.pi, int(n)))
        else:
            top = 4.0 * (jumps[-1][1] if jumps else G / max(abs(omega0), 1.0))
            a = np.linspace(top / n, top, int(n))
    a = validate.finite_array("a", a)
    if a.ndim != 1 or a.size == 0 or np.any(a <= 0):
        raise ValueError(f"a must be a non-empty 1-d array of finite amplitudes > 0, got {a!r}")
    if np.any(a > a_max * (1 + 1e-12)):
        raise ValueError(f"a must be <= the peak amplitude |F1|/(2 omega0 mu) = {a_max!r}, "
                         f"got max(a) = {a.max()!r}")
    root = np.sqrt(np.maximum((G / a) ** 2 - mu * mu, 0.0))
    sig = np.vstack([kap * a * a - root, kap * a * a + root])
    s = sig - kap * a * a
    det = mu * mu + s * s - 2.0 * kap * a * a * s
    stable = det > 0
    return FrequencyResponse(a=a, sigma=sig, Omega=omega0 + sig, stable=stable,
                             jumps=[(omega0 + sj, aj) for sj, aj in jumps], omega0=omega0,
                             kappa=kap, mu=mu, G=G, printed=printed,
                             info={"a_max": a_max if mu > 0 else None, "jump_sigma": [sj for sj, _ in jumps]})
