"""Fig. 2: free vibration at Phi_dc = 100 V, c = 0, W(0) = 1e-4 -- ROM numerical (BDF, Eq. 35) vs the
multiple-scales solution Eq. 38, and the FE when available.

References: Eq. 38/39 (the paper's analytic solution) for the waveform; the exact period of the
cubic oscillator Eq. 37 by quadrature (:func:`verification.references.cubic_oscillator_frequency`)
for the frequency; for the FE run, the ROM run's frequency with the exact beam's linear frequency in
place of the single-mode one and the trapezoidal rule's period elongation at the FE's time step
(:func:`._common.fe_run_frequency`).
"""

from __future__ import annotations

import numpy as np

from .. import measure
from ..checks import close
from ..references import cubic_oscillator_frequency, single_mode_coefficients
from ._common import fe_run_frequency, finish, paper, sci

ID = "fig02"
TITLE = "Fig. 2: free vibration, ROM (BDF) vs multiple scales (Eq. 38), FE"
ORDER = 20

A0 = 1e-4
CHECKS = ("status: reached t_end", "max |W_BDF - W_Eq38| / a0",
          "frequency from BDF run vs exact cubic-oscillator frequency",
          "Eq. 39 frequency vs exact cubic-oscillator frequency",
          "FE run frequency vs ROM run corrected to the exact omega1 and the FE time step")


def run(ctx):
    res = ctx.result
    ROM = ctx.rom_class()
    p = paper(ctx)
    rom = ROM(p)
    c = rom.coefficients
    t_end = 2.0 if ctx.quick else 10.0  # the paper's figure spans 10 time units
    t = np.linspace(0.0, t_end, 601 if ctx.quick else 4001)
    rtol = 1e-8 if ctx.quick else 1e-10
    with ctx.timer("ROM full model BDF"):
        tr = rom.simulate(t_end, W0=A0, Wdot0=0.0, method="BDF", rtol=rtol, atol=1e-14, t_eval=t)
    W_ms = np.asarray(rom.free_vibration(tr.t, A0))
    err = float(np.max(np.abs(tr.W - W_ms)) / A0)
    om_num = measure.crossing_frequency(tr.t, tr.W)
    # the exact period of Eq. 37 with omega0, alpha_q, alpha_c from our own quadrature of Eq. 28 and
    # Eq. 31-37 (verification.references), not the ROM's coefficients
    own = single_mode_coefficients(p)
    om_exact = cubic_oscillator_frequency(own["omega0"], own["alpha_q"], own["alpha_c"], A0)
    om_39 = float(rom.backbone(A0))
    res.add(
        close("status: reached t_end", tr.status, 0, atol=0, basis="consistency", source="solver contract (Trajectory.status)",
              note="no contact is expected: the tip moves 12 nm of the 60 nm gap"),
        close("max |W_BDF - W_Eq38| / a0", err, 0.0, atol=6e-4, basis="cross-model",
              source="Eq. 38 with Eq. 39 frequency (paper, Section 4.1), the package's ROM.free_vibration",
              note="Eq. 38 drops the Taylor remainder of f (Eq. 30) and the constants of erratum 3 "
                   "(2.5e-5 a0); measured 1.0e-4 a0 over 2 (quick), ~2e-4 a0 over 10 time units; 6e-4 is 3x that "
                   "(was 1e-3)"),
        close("frequency from BDF run vs exact cubic-oscillator frequency", om_num, om_exact, rtol=1.5e-6,
              basis="independent",
              source="exact period of Eq. 37 by quadrature (references.cubic_oscillator_frequency) with "
                     "omega0, alpha_q, alpha_c of our own quadrature (references.single_mode_coefficients)",
              note="full model vs its cubic Taylor model differ by the f remainder: measured 3.3e-7 at "
                   "a0 = 1e-4; crossing-time interpolation error < 1e-7; 1.5e-6 is 4.5x that (was 1e-5)"),
        close("Eq. 39 frequency vs exact cubic-oscillator frequency", om_39, om_exact, rtol=2e-7, basis="independent",
              source="exact period of Eq. 37 by quadrature, own coefficients; Eq. 39 from ROM.backbone",
              note="Eq. 39 is second order in a0; the next term is O((kappa a0^2/omega0)^2): measured 5.2e-8, "
                   "2e-7 is 4x that (was 1e-6)"),
    )
    BeamFE = ctx.fe_class()
    fe = BeamFE(p, n_elements=8 if ctx.quick else 16)
    with ctx.timer("FE generalized-alpha"):
        tf = fe.simulate(t_end, W0=A0)
    om_fe = measure.crossing_frequency(tf.t, tf.W)
    # single-mode truncation 1.5e-4 removed, trapezoidal period elongation (omega dt)^2/12 = 3.3e-4 added
    om_pred = fe_run_frequency(p.nondim, om_num, c.omega0, tf.info["dt"])
    shift = abs(om_num / c.omega0 - 1)
    res.add(close("FE run frequency vs ROM run corrected to the exact omega1 and the FE time step", om_fe,
                  om_pred, rtol=1e-5 + 0.05 * shift, basis="cross-model",
                  source="the other model (ROM BDF run), exact characteristic equation, trapezoidal-rule "
                         "period error (references)",
                  note=f"left: the single-mode error of the nonlinear shift ({shift:.1e}); allowed 5% of it "
                       "(measured 2.5%, fig05) + 1e-5 for the FE mesh and the crossing fit"))
    import matplotlib.pyplot as plt
    from scipy.interpolate import CubicSpline

    fig, ax = plt.subplots(1, 2, figsize=(10, 3.4))
    zoom = tr.t >= t_end - 0.5  # the last three periods: the curves stay distinguishable
    ax[0].plot(tr.t[zoom], tr.W[zoom], label="ROM, BDF (Eq. 35)")
    ax[0].plot(tr.t[zoom], W_ms[zoom], "--", label="multiple scales (Eq. 38)")
    # magnitudes on a log axis: the two differences are 3 decades apart
    ax[1].semilogy(tr.t, np.maximum(np.abs(tr.W - W_ms) / A0, 1e-9), lw=0.6, label="|ROM BDF - Eq. 38|")
    zf = tf.t >= t_end - 0.5
    ax[0].plot(tf.t[zf], tf.W[zf], ":", label="FE (generalized-alpha)")
    ax[1].semilogy(tf.t, np.maximum(np.abs(tf.W - CubicSpline(tr.t, tr.W)(tf.t)) / A0, 1e-9), lw=0.6,
                   label=f"|FE - ROM BDF| (frequencies {abs(om_fe / om_num - 1):.1e} apart)")
    ax[0].set_title(f"W(t), last 0.5 of {t_end:g} time units", fontsize=8)
    ax[0].set_ylabel("W (modal amplitude)")
    ax[1].set_title("differences over the whole run, in units of a0", fontsize=8)
    ax[1].set_ylabel("|difference| / a0")
    ax[1].set_ylim(1e-7, 1.0)
    ax[0].set_ylim(-1.2 * A0, 2.1 * A0)  # room for the legend above the curves
    ax[0].legend(loc="upper center", fontsize=7, ncol=2)
    ax[1].legend(loc="lower right", fontsize=7)
    for a_ in ax:
        a_.set_xlabel("t (nondimensional, Eq. 18)")
    sci(ax[0])
    finish(ctx, fig, "time-history", "Fig. 2: free vibration, Phi_dc = 100 V, c = 0, W(0) = 1e-4")
    res.text.append(
        f"Over {t_end:g} time units the BDF solution of the full single-mode model and Eq. 38 differ by at most "
        f"{err:.2e} a0, confirming the paper's 'perfect agreement'. Measured frequency {om_num:.7f}, exact "
        f"cubic-model frequency {om_exact:.7f}, Eq. 39 {om_39:.7f}, linear omega0 {c.omega0:.7f}.")
    return res
