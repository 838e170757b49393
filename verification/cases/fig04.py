"""Fig. 4: free vibration with damping c = 0.1 (and c = 0 beside it), Phi_dc = 100 V, W(0) = 1e-4.

Reference: the envelope of W'' + C W' + omega^2 W = 0 decays as exp(-C t / 2), and for the ROM
C = C/M = c (Eq. 33: C = c M), so the slope of log(maxima) against time must be -c/2; the
weak nonlinearity at a0 = 1e-4 changes the frequency by 3e-4 relative and the decay not at first
order. The FE (uniform viscous damping, every mode decays at c/2) is compared when available.
"""

from __future__ import annotations

import numpy as np

from .. import measure
from ..checks import close
from ._common import free_run, paper, phase_figure

ID = "fig04"
TITLE = "Fig. 4: free vibration with damping c = 0.1: decay rate against c/2"
ORDER = 40
A0 = 1e-4
C = 0.1
CHECKS = ("envelope decay rate of the ROM run vs -c/2", "envelope decay rate of the FE run vs -c/2")


def run(ctx):
    res = ctx.result
    ROM = ctx.rom_class()
    p = paper(ctx, "paper c=0.1", c=C)
    rom = ROM(p)
    t_end = 3.0 if ctx.quick else 10.0  # the paper's figure spans 10 time units
    n = 801 if ctx.quick else 4001
    tr = free_run(ctx, rom, A0, t_end, n)
    runs = [("c = 0.1", tr.t, tr.W, tr.Wdot)]
    if not ctx.quick:  # drawn first, so that the damped run stays visible on top of it
        t0 = free_run(ctx, ROM(p.replace(c=0.0)), A0, t_end, n, label="ROM full model BDF, c = 0")
        runs.insert(0, ("c = 0", t0.t, t0.W, t0.Wdot))
    rate = measure.decay_rate(tr.t, tr.W)
    res.add(
        close("envelope decay rate of the ROM run vs -c/2", rate, -C / 2, rtol=1e-3, basis="independent",
              source="closed form exp(-c t/2) of the linear damped oscillator",
              note="the quadratic term's mean offset (~a0^2 alpha_q / omega0^2 = 3e-12) and the frequency's "
                   "amplitude dependence perturb the fitted slope at the 1e-4 level (measured 2.9e-4 quick, "
                   "1.9e-4 full); "
                   "integration error 1e-6"),
    )
    BeamFE = ctx.fe_class()
    with ctx.timer("FE generalized-alpha"):
        tf = BeamFE(p, n_elements=8 if ctx.quick else 16).simulate(t_end, W0=A0)
    rate_fe = measure.decay_rate(tf.t, tf.W)
    res.add(close("envelope decay rate of the FE run vs -c/2", rate_fe, -C / 2, rtol=2e-3, basis="independent",
                  source="closed form exp(-c t/2): uniform viscous damping decays every mode at c/2",
                  note="generalized-alpha numerical damping at rho_inf = 1 is zero (references."
                       "trapezoidal_frequency: unit-modulus step); left is the fit over 26-65 maxima with the "
                       "higher-mode content of w0 = phi W0 + f g, measured 7.6e-4 quick, 7.9e-4 full"))
    phase_figure(ctx, "history-phase", runs,
                 "Fig. 4: ROM free vibration (BDF, Eq. 35), Phi_dc = 100 V, W(0) = 1e-4, damped c = 0.1"
                 + (" and undamped c = 0" if not ctx.quick else ""))
    tp, yp = measure.peaks(tr.t, tr.W)
    res.text.append(
        f"With c = 0.1 the maxima fall from {yp[0]:.3e} to {yp[-1]:.3e} over {t_end:g} time units; the fitted "
        f"envelope exponent is {rate:.6f} against -c/2 = {-C / 2}. The paper's 'decreasing trend' is the "
        f"linear viscous decay exp(-c t/2) (factor {np.exp(-C * 5):.3f} over 10 time units).")
    return res
