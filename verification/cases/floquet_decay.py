"""A perturbed periodic orbit decays at its Floquet multipliers: time integration against Hill.

The one-mode ROM (full model, Eq. 35 with the base drive), damped (c = 0.8), driven by the holder
(y_base = 3 nm) at Omega = 38, on the primary-resonance branch below omega1 = 41.1 (tip amplitude
28 nm, closest approach 29 nm from the sample at Z = 60 nm: strongly modulated tangents): harmonic
balance (H = 7) gives the orbit and Hill's method its multipliers mu (:mod:`deafm.periodic.hill`).
Independently of both, the ROM's own time integrator (:func:`deafm_rom.integrate.simulate`, LSODA,
rtol 1e-10) is started on the orbit and on the orbit plus small perturbations of W and W'; the
central differences e_k of the runs from +-d at the stroboscopic times k T (k = 0..4) obey e_{k+1} = Phi e_k + O(|e|^2) with
Phi the monodromy matrix. Phi is fitted by least squares over every pair (e_k, e_{k+1}) of both
perturbations, and its eigenvalues lambda -- the decay and rotation per period measured in the
time domain -- are compared with Hill's mu: the modulus |lambda| = exp(-sigma T) (the decay rate
per period sigma T = -ln |lambda|), the argument, and the stability flag the engine reports.
For this one-degree-of-freedom Lagrangian system with linear damping |mu| = exp(-c T / 2) for both
members of the pair, so the modulus checks the damping; the rotation checks the orbit's tangents
(a Hill pencil with a wrong Fourier-derivative term is exact for constant coefficients and shows
only through the modulation, hence the large orbit).

Liouville's formula gives one closed form for the multipliers: with X = W + Y1 f (Eq. 21, 27) the
model is X'' + c X' + R(X, t) = 0, so the variational flow has trace -c and det(monodromy) = exp(-c T)
whatever the force (checked as an independent reference).

Basis of the rest: cross-model (a time integrator of the equations of motion against the frequency-domain
eigenproblem of their linearisation; both share the ROM's force, which the independent cases check).
"""

from __future__ import annotations

import math

import numpy as np

from deafm import presets

from ..checks import at_most, close, holds

ID = "floquet-decay"
TITLE = "Time-domain decay of a perturbed ROM orbit against its Hill multipliers"
ORDER = 124
COST = 1.5
PERIODS = 4
CHECKS = ("decay per period -ln|lambda| vs Hill", "rotation per period arg(lambda) vs Hill",
          "multiplier pair, largest distance", "stable flag agrees with the time-domain decay",
          "Liouville: |mu_1 mu_2| = exp(-c T)")


def run(ctx):
    res = ctx.result
    ROM = ctx.rom_class()
    p = presets.paper(c=0.8, Omega=38.0, y_base=3e-9)
    ctx.record_params("ROM", p)
    rom = ROM(p, n_modes=1)
    with ctx.timer("HB + Hill"):
        orb = rom.periodic_orbit(p.Omega, harmonics=7)
    mu = np.asarray(orb.multipliers)
    c = np.reshape(orb.info["x"], (-1, 1))
    H = (c.shape[0] - 1) // 2
    w = 2.0 * math.pi / orb.period
    k = np.arange(1, H + 1)[:, None]
    W0 = c[0] + c[1::2].sum(axis=0)  # the HB state at t = 0 (phase 0 of the drive)
    Wd0 = w * (k * c[2::2]).sum(axis=0)
    T = orb.period
    te = np.arange(PERIODS + 1) * T

    def run_from(dW, dWd):
        tr = rom.simulate(PERIODS * T, W0=W0 + dW, Wdot0=Wd0 + dWd, t_eval=te, method="LSODA", rtol=1e-10)
        if tr.status != 0 or len(tr.t) != PERIODS + 1:
            raise RuntimeError(f"time integration from the orbit ended early: {tr.message}")
        return np.column_stack([tr.W, tr.Wdot])

    amp = orb.amplitude / p.L / abs(float(rom.p[0]))  # modal amplitude of the orbit
    d = 1e-3 * amp  # small enough for O(d^2) below the fit, large against rtol 1e-10
    with ctx.timer("time integration"):
        # central differences: the O(d^2) nonlinear part cancels
        E = [0.5 * (run_from(np.array([d]), np.zeros(1)) - run_from(np.array([-d]), np.zeros(1))),
             0.5 * (run_from(np.zeros(1), np.array([d * w])) - run_from(np.zeros(1), np.array([-d * w])))]
    X0 = np.concatenate([e[:-1].T for e in E], axis=1)  # (2, 2 PERIODS)
    X1 = np.concatenate([e[1:].T for e in E], axis=1)
    Phi = X1 @ np.linalg.pinv(X0)
    lam = np.linalg.eigvals(Phi)
    lam = lam[np.argsort(-lam.imag)]
    mus = mu[np.argsort(-mu.imag)]
    s_td, s_hill = -math.log(abs(lam[0])), -math.log(abs(mus[0]))
    res.add(close("decay per period -ln|lambda| vs Hill", s_td, s_hill, rtol=6e-6, basis="cross-model",
                  source="Hill's method on the HB orbit (H = 7)",
                  note="stroboscopic least-squares monodromy from LSODA runs; measured 1.2e-6 relative "
                       "(central differences of +-1e-3 of the amplitude: O(d^2) left; rtol 1e-10 integration)"))
    res.add(close("rotation per period arg(lambda) vs Hill", float(np.angle(lam[0])), float(np.angle(mus[0])),
                  atol=2e-7, units="rad", basis="cross-model", source="Hill's method",
                  note="measured 3e-8 rad"))
    res.add(at_most("multiplier pair, largest distance", float(np.max(np.abs(lam - mus))), 5e-7,
                    basis="cross-model", source="Hill's method", note="measured 7.8e-8"))
    res.add(holds("stable flag agrees with the time-domain decay", bool(orb.stable) == bool(np.max(np.abs(lam)) < 1.0),
                  basis="cross-model", source="the engine's stable flag against |lambda| < 1 measured here",
                  note=f"|lambda| = {float(np.max(np.abs(lam))):.6f}, engine stable = {bool(orb.stable)}"))
    # X = W + Y1 f turns the model into X'' + c X' + R = 0: det(monodromy) = exp(-c T) (Liouville)
    res.add(close("Liouville: |mu_1 mu_2| = exp(-c T)", float(abs(np.prod(mu))), math.exp(-p.c * T), rtol=1e-12,
                  basis="independent", source="Liouville's formula; c and T = 2 pi / Omega from the Params",
                  note="measured 3e-16 (Hill at H = 7)"))
    res.tables.append({"title": "Floquet multipliers", "columns": ["", "Re", "Im", "|.|"],
                       "rows": [["time domain", float(lam[0].real), float(lam[0].imag), float(abs(lam[0]))],
                                ["Hill", float(mus[0].real), float(mus[0].imag), float(abs(mus[0]))]]})
    return res
