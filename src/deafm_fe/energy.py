"""Energies of the FE beam (Eq. 7, 8, 11, 13 in the nondimensional form of Eq. 18).

    kinetic    T     = 1/2 int w_t^2                 = 1/2 v^T M v
    bending    U_b   = eta/2 int w''^2               = 1/2 u^T (eta K_b) u
    stretching U_s   = beta1/12 int w'^4
    electric   U_e   = -beta2 V(t)/2 int w'^2
    tip        U_tip = -eta3 / (Z - w(1))             (Eq. 11)

H = T + U_b + U_s + U_e + U_tip is the Hamiltonian of the *variational* formulation, so along its
solutions

    H(t) - H(0) + D(t) - W_V(t) - W_F(t) = 0,
    D   = int c v^T M v dt                 (work of viscous damping, Eq. 14),
    W_V = int dV/dt (dU_e/dV) dt = int -(beta2/2) dV/dt int w'^2 dt   (work of the time-varying voltage),
    W_F = int F(t) . v dt                  (work of the MMS loads s and P).

For the ``"paper"`` formulation the voltage acts as a follower load and the stretching term misses
its boundary part (docs/reference.md#natural-boundary-condition), neither of which derives from U_e / U_s: the same balance then shows
a defect -- the physical content of the difference, not an error of the integrator.
"""

from __future__ import annotations

import numpy as np

__all__ = ["energy_terms", "ENERGY_KEYS", "balance"]

ENERGY_KEYS = ("kinetic", "bending", "stretching", "electric", "tip")


def energy_terms(system, u: np.ndarray, v: np.ndarray, t: float = 0.0) -> dict:
    """The five energies of the module docstring at one state (nondimensional)."""
    ops = system.ops
    w1q = ops.at_points(u, 1)
    int_w1sq = float(np.sum(ops.dx * w1q * w1q))
    out = {
        "kinetic": 0.5 * float(v @ (system.M @ v)),
        "bending": 0.5 * float(u @ (system.K_bend @ u)),
        "stretching": system.beta1 / 12.0 * float(np.sum(ops.dx * w1q**4)) if system.beta1 else 0.0,
        "electric": -0.5 * system.beta2 * system.voltage(t) * int_w1sq,
        "tip": -system.eta3 / system.gap(u) if system.eta3 else 0.0,
    }
    out["_int_w1sq"] = int_w1sq
    return out


def balance(system, t, terms: dict, power_damping, power_voltage, power_load) -> dict:
    """Energy series from per-output terms and powers: adds total H, the cumulative works
    (trapezoidal rule in t) and the balance defect H - H0 + D - W_V - W_F."""
    t = np.asarray(t, dtype=float)

    def cumulative(p):
        p = np.asarray(p, dtype=float)
        out = np.zeros_like(p)
        if p.size > 1:
            out[1:] = np.cumsum(0.5 * (p[1:] + p[:-1]) * np.diff(t))
        return out

    E = {k: np.asarray(terms[k], dtype=float) for k in ENERGY_KEYS}
    H = sum(E[k] for k in ENERGY_KEYS)
    D, WV, WF = cumulative(power_damping), cumulative(power_voltage), cumulative(power_load)
    E.update(total=H, damping_work=D, voltage_work=WV, load_work=WF,
             defect=H - H[0] + D - WV - WF)
    return E
