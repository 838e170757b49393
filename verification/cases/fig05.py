"""Fig. 5: the backbone omega(a0) of Eq. 39 (Phi_dc = 100 V, c = 0) against frequencies measured
from time histories -- the ROM's full model, its cubic model Eq. 37, and the FE.

References: the exact period of Eq. 37 by quadrature (independent of Eq. 39 and of the ROM's
integrator); the softening verdict of the paper (frequency falls with amplitude).
"""

from __future__ import annotations

import numpy as np

from deafm_rom import presets

from .. import measure
from ..checks import at_most, close, holds
from ..references import cubic_oscillator_frequency, lindstedt_backbone

ID = "fig05"
TITLE = "Fig. 5: backbone (Eq. 39) vs frequencies measured from ROM and FE time histories"
ORDER = 50


def run(ctx):
    res = ctx.result
    ROM = ctx.rom_class()
    p = presets.paper()
    ctx.record_params("paper", p)
    rom = ROM(p)
    co = rom.coefficients
    amps = [1e-4, 3e-4] if ctx.quick else [0.5e-4, 1e-4, 2e-4, 3e-4]
    t_end = 1.2 if ctx.quick else 2.0  # ~8 / 13 periods
    t = np.linspace(0.0, t_end, int(800 * t_end) + 1)
    rtol = 1e-9 if ctx.quick else 1e-11
    fe = None
    with ctx.optional("FE runs"):
        fe = ctx.fe_class()(p, n_elements=8 if ctx.quick else 16)
    rows, om_full, om_fe = [], [], []
    for a0 in amps:
        with ctx.timer("ROM runs (full and cubic)"):
            tf = rom.simulate(t_end, a0, 0.0, rtol=rtol, atol=1e-15, t_eval=t)
            tc = rom.simulate(t_end, a0, 0.0, model="cubic", rtol=rtol, atol=1e-15, t_eval=t)
        w_full = measure.crossing_frequency(tf.t, tf.W)
        w_cub = measure.crossing_frequency(tc.t, tc.W)
        w_ex = cubic_oscillator_frequency(co.omega0, co.alpha_q, co.alpha_c, a0)
        w_39 = float(lindstedt_backbone(co.omega0, co.alpha_q, co.alpha_c, a0))
        om_full.append(w_full)
        row = [a0, w_39, w_ex, w_cub, w_full]
        res.add(
            close(f"cubic-model run vs exact period, a0 = {a0:g}", w_cub, w_ex, rtol=1e-7,
                  source="exact period of Eq. 37 by quadrature (references)",
                  note="BDF at rtol 1e-9..1e-11 and O(h^4) crossing interpolation: < 1e-8 measured"),
            at_most(f"Eq. 39 error / frequency shift, a0 = {a0:g}", abs(w_39 - w_ex) / abs(co.omega0 - w_ex), 0.05,
                    source="exact period of Eq. 37 by quadrature",
                    note="Eq. 39 is the second-order term; the relative error of the shift is "
                         "O(kappa a0^2 / omega0) < 3e-3 here, 0.05 leaves margin"),
            close(f"full-model run vs cubic-model run, a0 = {a0:g}", w_full, w_cub, rtol=2e-5,
                  source="the Taylor-expanded model Eq. 37 (Section 3)",
                  note="f of Eq. 22 exact vs its first-order Taylor expansion (Eq. 30): the tip swings "
                       "to 0.6 Z at a0 = 3e-4, so higher Taylor terms of f enter; measured 5e-6 there"),
        )
        if fe is not None:
            with ctx.optional("FE runs"):
                with ctx.timer("FE runs"):
                    tfe = fe.simulate(t_end, W0=a0)
                w_fe = measure.crossing_frequency(tfe.t, tfe.W)
                om_fe.append(w_fe)
                row.append(w_fe)
                res.add(close(f"FE run vs ROM full-model run, a0 = {a0:g}", w_fe, w_full, rtol=1e-3,
                              source="the other model (FE of the PDE)",
                              note="single-mode truncation of omega0 (1.5e-4) plus the FE time-step error "
                                   "and the difference in the nonlinear shift (~10% of a 2.7e-3 shift)"))
        rows.append(row)
    res.add(holds("softening: ROM frequency decreases with a0", bool(np.all(np.diff(om_full) < 0)),
                  source="paper, Section 5 (softening, alpha_c < 0)",
                  note="qualitative verdict; the shifts are 1e-5..3e-3 relative, far above the 1e-7 "
                       "measurement error"))
    if len(om_fe) == len(amps):
        res.add(holds("softening: FE frequency decreases with a0", bool(np.all(np.diff(om_fe) < 0)),
                      source="paper, Section 5", note="the PDE's own verdict, paper formulation"))
    cols = ["a0", "Eq. 39", "exact Eq. 37", "ROM cubic run", "ROM full run"] + (["FE run"] if om_fe else [])
    res.tables.append({"title": "Frequency vs amplitude (nondimensional)", "columns": cols, "rows": rows})
    import matplotlib.pyplot as plt

    a = np.linspace(0.0, max(amps) * 1.1, 100)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(a, lindstedt_backbone(co.omega0, co.alpha_q, co.alpha_c, a), label="Eq. 39")
    ax.plot(amps, om_full, "o", mfc="none", label="ROM full-model runs")
    if om_fe:
        ax.plot(amps[:len(om_fe)], om_fe, "x", label="FE runs")
    ax.set_xlabel("a0")
    ax.set_ylabel("omega (nondimensional)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    ctx.save_figure(fig, "backbone")
    res.text.append(f"omega0 = {co.omega0:.6f}, alpha_q = {co.alpha_q:.6g}, alpha_c = {co.alpha_c:.6g}: "
                    f"kappa = {(9 * co.alpha_c * co.omega0**2 - 10 * co.alpha_q**2) / (24 * co.omega0**3):.6g}; "
                    "the alpha_c term dominates (alpha_q^2 is 1e-11 of it), so the softening is the cubic "
                    "stretching term's sign in the paper formulation (see the 'formulations' case).")
    return res
