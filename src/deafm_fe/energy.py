"""Energies of the FE beam (Eq. 7, 8, 11, 13 in the nondimensional form of Eq. 18).

    kinetic    T     = 1/2 int w_t^2                 = 1/2 v^T M v
    bending    U_b   = eta/2 int w''^2               = 1/2 u^T (eta K_b) u
    stretching U_s   = beta1/12 int w'^4
    electric   U_e   = -beta2 V(t)/2 int w'^2
    tip        U_tip = U(g), g = Z(t) - y_b(t) - w(1)  (Eq. 11 under "vdw": -eta3 / g;
                                                    deafm.model.law_potential for either law)

H = T + U_b + U_s + U_e + U_tip is the Hamiltonian of the *variational* formulation, so along its
solutions

    H(t) - H(0) + D(t) - W_V(t) - W_F(t) = 0,
    D   = int c v^T M v dt                 (work of viscous damping, Eq. 14),
    W_V = int dV/dt (dU_e/dV) dt = int -(beta2/2) dV/dt int w'^2 dt   (work of the time-varying voltage),
    W_F = int [F(t) . v + Omega^2 Y cos(Omega t) (int v dx) . v + F(g) (dZ/dt - dy_b/dt)] dt
                                           (work of the MMS loads s and P, of the inertial base
                                            load, and of the moving holder/sample on the tip
                                            potential, whose explicit time dependence is through g:
                                            dU/dt at fixed u is F(g) (dZ/dt - dy_b/dt);
                                            docs/reference.md#base-excitation).

For the ``"paper"`` formulation the voltage acts as a follower load and the stretching term misses
its boundary part (docs/reference.md#natural-boundary-condition), neither of which derives from U_e / U_s: the same balance then shows
a defect -- the physical content of the difference, not an error of the integrator.
"""

from __future__ import annotations

import numpy as np

__all__ = ["energy_terms", "ENERGY_KEYS", "balance", "power_load"]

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
        "tip": system.tip_energy(u, t),
    }
    out["_int_w1sq"] = int_w1sq
    return out


def power_load(system, u: np.ndarray, v: np.ndarray, t: float = 0.0) -> float:
    """dW_F/dt of the module docstring: hooks, base load and the moving holder/sample."""
    p = float(system.applied_force(t) @ v) if system.has_applied else 0.0
    if system.has_tip:
        rate = system.separation_rate() - system.base_rate(t)
        if rate != 0.0:
            p += system.tip_terms(u, t)[1] * rate
    return p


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
