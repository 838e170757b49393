"""Fig. 3: free vibration at Phi_dc = 100 V, c = 0, W(0) = 1e-4 over 10 time units: time history
and phase plane, with the periodicity the paper sees stated as numbers.

References: conservation (c = 0) -- successive maxima are equal and the orbit closes after one
period; the period itself against the exact period of the cubic oscillator Eq. 37
(:func:`verification.references.cubic_oscillator_frequency`).
"""

from __future__ import annotations

import math

import numpy as np

from .. import measure
from ..checks import at_most, close
from ..references import cubic_oscillator_frequency, single_mode_coefficients
from ._common import free_run, paper, phase_figure

ID = "fig03"
TITLE = "Fig. 3: free vibration, c = 0 (time history, phase plane, periodicity)"
ORDER = 30
A0 = 1e-4
CHECKS = ("spread of successive maxima / a0", "orbit closure after one period, |dW| / a0",
          "orbit closure after one period, |dW'| / (omega0 a0)",
          "period-averaged frequency vs exact cubic-oscillator frequency")


def run(ctx):
    res = ctx.result
    ROM = ctx.rom_class()
    p = paper(ctx, c=0.0)
    rom = ROM(p)
    co = rom.coefficients
    t_end = 2.5 if ctx.quick else 10.0  # the paper's figure spans 10 time units
    tr = free_run(ctx, rom, A0, t_end, 701 if ctx.quick else 4001)
    tp, yp = measure.peaks(tr.t, tr.W)
    spread = float((yp.max() - yp.min()) / A0)
    om = measure.crossing_frequency(tr.t, tr.W)
    T = 2 * math.pi / om
    # orbit closure: state one period after t = 1 against the state at t = 1 (spline interpolation)
    from scipy.interpolate import CubicSpline

    sW, sV = CubicSpline(tr.t, tr.W), CubicSpline(tr.t, tr.Wdot)
    t1 = np.linspace(1.0, t_end - T, 50)
    gapW = np.max(np.abs(sW(t1 + T) - sW(t1))) / A0
    gapV = np.max(np.abs(sV(t1 + T) - sV(t1))) / (co.omega0 * A0)
    own = single_mode_coefficients(p)  # Eq. 28, 31-37 by our own quadrature (not the ROM's coefficients)
    om_ex = cubic_oscillator_frequency(own["omega0"], own["alpha_q"], own["alpha_c"], A0)
    tol_int = 1e-4 if ctx.quick else 1e-5
    res.add(
        at_most("spread of successive maxima / a0", spread, tol_int, basis="consistency",
                source="energy conservation of the undamped model (c = 0)",
                note="time-integration error at rtol 1e-8 (quick) / 1e-10 (full), measured ~1e-6"),
        at_most("orbit closure after one period, |dW| / a0", gapW, tol_int, basis="consistency",
                source="periodic orbit of a conservative one-degree-of-freedom system",
                note="same integration error; spline interpolation error ~1e-8"),
        at_most("orbit closure after one period, |dW'| / (omega0 a0)", gapV, tol_int, basis="consistency",
                source="periodic orbit of a conservative one-degree-of-freedom system",
                note="same integration error"),
        close("period-averaged frequency vs exact cubic-oscillator frequency", om, om_ex, rtol=1.5e-6,
              basis="independent",
              source="exact period of Eq. 37 by quadrature with omega0, alpha_q, alpha_c of our own quadrature "
                     "(references.single_mode_coefficients)",
              note="the full model's f remainder beyond the cubic Taylor model: measured 3.3e-7 at a0 = 1e-4; "
                   "1.5e-6 is 4.5x that (was 1e-5)"),
    )
    phase_figure(ctx, "history-phase", [("ROM, BDF", tr.t, tr.W, tr.Wdot)],
                 "Fig. 3: ROM free vibration (BDF, Eq. 35), Phi_dc = 100 V, c = 0, W(0) = 1e-4")
    res.text.append(
        f"{len(yp)} maxima over {t_end:g} time units, equal to {spread:.1e} a0; the orbit closes to {gapW:.1e} a0 "
        f"after one period T = {T:.6f}: a periodic motion, as the paper says. Frequency {om:.6f} "
        f"(exact cubic model {om_ex:.6f}, linear omega0 {co.omega0:.6f}).")
    return res
