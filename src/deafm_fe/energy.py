"""Energies of the FE beam (Eq. 7, 8, 11, 13 in the nondimensional form of Eq. 18).

    kinetic    T     = 1/2 int w_t^2                 = 1/2 v^T M v
    bending    U_b   = eta/2 int w''^2               = 1/2 u^T (eta K_b) u
    stretching U_s   = beta1/12 int w'^4
    electric   U_e   = -beta2 V(t)/2 int w'^2
    tip        U_tip = U(g), g = Z(t) - y_b(t) - w(1)  (Eq. 11 under "vdw": -eta3 / g;
                                                    nd.law.potential of deafm.laws)

H = T + U_b + U_s + U_e + U_tip is the Hamiltonian of the *variational* formulation, so along its
solutions

    H(t) - H(0) + D(t) - W_V(t) - W_F(t) = 0,
    D   = int c v^T M v dt                 (work of viscous damping, Eq. 14, plus a dissipative
                                            tip law's int Fv dg/dt dt >= 0),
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


__all__ = ["energy_terms", "energy_block", "ENERGY_KEYS", "balance", "power_load"]

ENERGY_KEYS = ("kinetic", "bending", "stretching", "electric", "tip")


def energy_terms(system, u: np.ndarray, v: np.ndarray, t: float = 0.0) -> dict:
    """The five energies of the module docstring at one state (nondimensional), and
    ``"_int_w1sq"`` = int w'^2 (:func:`energy_block` at one state)."""
    e = energy_block(system, [float(t)], np.asarray(u, dtype=float)[None], np.asarray(v, dtype=float)[None])
    return {k: float(e[k][0]) for k in (*ENERGY_KEYS, "_int_w1sq")}


def energy_block(system, t, U: np.ndarray, V: np.ndarray) -> dict:
    """:func:`energy_terms` and the three powers of :func:`balance` (damping c v.Mv, voltage
    -(beta2/2) dV/dt int w'^2, load :func:`power_load`) at m states at once: t (m,), U, V (m, n);
    arrays of length m under the keys of ENERGY_KEYS, "_int_w1sq", "power_damping",
    "power_voltage" and "power_load". The one implementation of these formulas: :func:`energy_terms`
    and :func:`power_load` are it at one state."""
    s, ops, nd = system, system.ops, system.nd
    t = np.asarray(t, dtype=float)
    m = len(t)
    padded = np.zeros((m, s.n + 2))
    padded[:, 2:] = U
    ue = padded[:, ops._gidx]  # (m, ne, 4)
    w1q = ((ue * ops.sa) @ ops.R[1]) / ops.h[:, None]  # (m, ne, nq)
    w1sq = w1q * w1q
    int_w1sq = np.sum(ops.dx * w1sq, axis=(1, 2))
    MV = (s.M @ V.T).T
    volt = np.full(m, s._steady_V) if s._steady_V is not None else np.asarray(nd.voltage(t), dtype=float)
    out = {"kinetic": 0.5 * np.einsum("ij,ij->i", V, MV),
           "bending": 0.5 * np.einsum("ij,ij->i", U, (s.K_bend @ U.T).T),
           "stretching": s.beta1 / 12.0 * np.sum(ops.dx * w1sq * w1sq, axis=(1, 2)) if s.beta1 else np.zeros(m),
           "electric": -0.5 * s.beta2 * volt * int_w1sq, "_int_w1sq": int_w1sq,
           "power_damping": s.c * np.einsum("ij,ij->i", V, MV),
           "power_voltage": -0.5 * s.beta2 * np.asarray(nd.voltage_rate(t), dtype=float) * int_w1sq}
    pf = np.zeros(m)
    if s.has_loads:  # hooks: one call per state
        pf += np.array([float(s.external_force(ti) @ vi) for ti, vi in zip(t, V)])
    yb = s.Y * np.cos(s.Omega * t) if s.Y != 0.0 else 0.0
    if s.has_base:  # Omega^2 y_b (int v dx) . v
        pf += (s.Omega * s.Omega * yb) * (V @ s.base_vector)
    if s.has_tip:
        Zt = s.Z if s.Z_ramp is None else s.Z_ramp[0] + (s.Z_ramp[1] - s.Z_ramp[0]) * (t / s.Z_ramp[2])
        g = Zt - yb - U[:, s.tip]
        out["tip"] = np.asarray(nd.law.potential(g), dtype=float) * np.ones(m)
        rate = s.separation_rate() - (-s.Omega * s.Y * np.sin(s.Omega * t) if s.Y != 0.0 else 0.0)
        if np.any(rate != 0.0):
            pf += np.asarray(nd.law.force(g, 0), dtype=float) * rate
        if s.dissipative:  # Fv dissipates Fv dg/dt >= 0; the moving holder works Fv (Z' - y_b')
            gdot = rate - V[:, s.tip]
            Fv = nd.law.rate_force(g, gdot)[0]
            out["power_damping"] = out["power_damping"] + Fv * gdot
            pf += Fv * rate
    else:
        out["tip"] = np.zeros(m)
    out["power_load"] = pf
    return out


def power_load(system, u: np.ndarray, v: np.ndarray, t: float = 0.0) -> float:
    """dW_F/dt of the module docstring: hooks, base load and the moving holder/sample
    (:func:`energy_block` at one state)."""
    e = energy_block(system, [float(t)], np.asarray(u, dtype=float)[None], np.asarray(v, dtype=float)[None])
    return float(e["power_load"][0])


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
