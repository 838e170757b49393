"""Stability of FE equilibria under DC voltage and the critical voltage (Eq. 19-20, 34).

An equilibrium u* is stable when every eigenvalue lambda = omega^2 of K_t(u*) q = lambda M q
(:mod:`deafm_fe.modal`) is real and positive. It is lost

* by **divergence**: the lowest lambda reaches 0 (for "variational" the voltage is a conservative
  compressive end load, Euler's column), or the equilibrium itself ceases to exist (a fold:
  jump to contact);
* by **flutter**: two real lambda merge and leave the real axis as a complex pair (for "paper"
  the voltage is a tangential follower load, Beck's column).

:func:`critical_voltage` scans phi_dc upward, following the equilibrium branch, and brackets the
first loss of stability; bisection then narrows the bracket to ``rtol`` (default 1e-6) relative.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from deafm import validate

from .modal import eigen, omega_from_lambda
from .static import StaticSolveError, solve_static

__all__ = ["CriticalVoltage", "critical_voltage", "classify", "euler_voltage"]

# A pair counts as complex when |Im lambda| exceeds this fraction of |lambda|: far above the
# round-off of a real eigenvalue pair (dgeev returns those exactly real) and far below the split
# sqrt(d phi) of a genuine flutter pair at the bisection tolerance.
_COMPLEX_RTOL = 1e-9


@dataclass
class CriticalVoltage:
    """Where the linearised system loses stability: ``phi_dc`` (V), ``kind`` ("divergence" or
    "flutter"), the nondimensional V (Eq. 34) and load ratio P/eta = beta2 V/eta, and the lowest
    omega on the stable side of the bracket."""

    phi_dc: float
    kind: str
    V: float
    P_over_eta: float
    omega: np.ndarray
    bracket: tuple[float, float]
    info: dict = field(default_factory=dict)


def classify(system, u, k: int = 8):
    """('stable' | 'divergence' | 'flutter', lambda) for the equilibrium u of ``system``."""
    lam, _ = eigen(system, u, k=min(k, system.n))
    if np.iscomplexobj(lam):
        big = np.abs(lam.imag) > _COMPLEX_RTOL * np.abs(lam)
        if np.any(big):
            return "flutter", lam
        lam = lam.real
    if lam[0] <= 0.0:
        return "divergence", lam
    return "stable", lam


def euler_voltage(params) -> float:
    """phi_dc (V) of Euler's load P = beta2 V = eta pi^2 / 4 (no tip force): the scan's scale."""
    nd = params.nondim
    V = nd.eta * math.pi**2 / (4.0 * nd.beta2)
    return params.d * math.sqrt(V * params.mu / params.eps)


def critical_voltage(system, phi_max: float | None = None, n_scan: int = 40, rtol: float = 1e-6,
                     k: int = 8) -> CriticalVoltage:
    """The smallest phi_dc >= 0 at which the equilibrium of ``system`` loses stability.

    The scan runs over ``n_scan`` equal steps of [0, phi_max] (default phi_max: 4 Euler voltages,
    past Beck's 20.05/(pi^2/4) = 8.1 times Euler's load), following the equilibrium from the last
    stable one; the bracket is then bisected to ``rtol`` relative in phi_dc. The AC part of the
    parameters is ignored (a DC analysis, Eq. 34).
    """
    p = system.params
    if p.eps == 0.0:
        raise ValueError("eps = 0: the voltage has no effect, there is no critical voltage")
    validate.number("rtol", rtol, "in (0, 1e-2)", lo=0.0, hi=1e-2, lo_open=True, hi_open=True)
    validate.integer_at_least("n_scan", n_scan, 2)
    phi_max = 4.0 * euler_voltage(p) if phi_max is None else validate.positive("phi_max", phi_max, "> 0 (finite)")
    n_eval = 0

    def state(phi, u_start):
        nonlocal n_eval
        n_eval += 1
        s = system.with_params(p.replace(phi_dc=phi, phi_ac=0.0))
        try:
            u, _ = solve_static(s, u_start, continuation=False)
        except StaticSolveError:
            return "divergence", None, None  # no equilibrium near the branch: fold
        kind, lam = classify(s, u, k)
        return kind, u, lam

    kind0, u_lo, lam_lo = state(0.0, None)
    if kind0 != "stable":
        raise ValueError(f"the equilibrium is already unstable ({kind0}) at phi_dc = 0")
    lo, hi, kind_hi = 0.0, None, None
    for phi in np.linspace(0.0, phi_max, int(n_scan) + 1)[1:]:
        kind, u, lam = state(phi, u_lo)
        if kind != "stable":
            hi, kind_hi = phi, kind
            break
        lo, u_lo, lam_lo = phi, u, lam
    if hi is None:
        raise ValueError(f"no loss of stability found for phi_dc up to phi_max = {phi_max!r} V")
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        kind, u, lam = state(mid, u_lo)
        if kind == "stable":
            lo, u_lo, lam_lo = mid, u, lam
        else:
            hi, kind_hi = mid, kind
    phi_c = 0.5 * (lo + hi)
    nd = p.replace(phi_dc=phi_c, phi_ac=0.0).nondim
    return CriticalVoltage(
        phi_dc=phi_c, kind=kind_hi, V=nd.V, P_over_eta=nd.beta2 * nd.V / nd.eta,
        omega=omega_from_lambda(lam_lo), bracket=(lo, hi),
        info={"evaluations": n_eval, "formulation": system.formulation, "n_dof": int(system.n)},
    )
