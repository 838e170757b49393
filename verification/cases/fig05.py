"""Fig. 5: the backbone omega(a0) of Eq. 39 (Phi_dc = 100 V, c = 0) against frequencies measured
from time histories -- the ROM's full model, its cubic model Eq. 37, and the FE.

References: the exact period of Eq. 37 by quadrature (independent of Eq. 39, which is the
package's ``ROM.backbone``, and of the ROM's integrator); for the FE runs, the ROM runs' frequencies corrected to the exact beam's linear
frequency and to the FE's trapezoidal time stepping (:func:`._common.fe_run_frequency`), which leaves
the single-mode error of the nonlinear shift; the softening verdict of the paper (frequency falls
with amplitude).
"""

from __future__ import annotations

import numpy as np

from .. import measure
from ..checks import at_most, close, holds
from ..references import cubic_oscillator_frequency, single_mode_coefficients
from ._common import fe_run_frequency, finish, kappa, paper, sci

ID = "fig05"
TITLE = "Fig. 5: backbone (Eq. 39) vs frequencies measured from ROM and FE time histories"
ORDER = 50


def _amps(quick):
    return [1e-4, 3e-4] if quick else [0.5e-4, 1e-4, 2e-4, 3e-4]


def CHECKS(quick):
    per = ("cubic-model run vs exact period, a0 = {:g}", "Eq. 39 error / frequency shift, a0 = {:g}",
           "full-model run vs cubic-model run, a0 = {:g}",
           "FE run vs ROM run corrected to the exact omega1 and the FE time step, a0 = {:g}")
    return tuple(f.format(a0) for a0 in _amps(quick) for f in per) + (
        "softening: ROM frequency decreases with a0", "softening: FE frequency decreases with a0")


def compute(ctx, rom, fe, amps, p):
    """Frequencies of ROM full/cubic runs and FE runs at each a0, with Eq. 39 (``ROM.backbone``) and
    the exact cubic-oscillator frequency (coefficients of ``p`` by our own quadrature): one dict per amplitude."""
    co = rom.coefficients
    own = single_mode_coefficients(p)
    t_end = 1.2 if ctx.quick else 2.0  # ~8 / 13 periods
    t = np.linspace(0.0, t_end, int(800 * t_end) + 1)
    rtol = 1e-9 if ctx.quick else 1e-11
    out = []
    for a0 in amps:
        with ctx.timer("ROM runs (full and cubic)"):
            tf = rom.simulate(t_end, W0=a0, Wdot0=0.0, rtol=rtol, atol=1e-15, t_eval=t)
            tc = rom.simulate(t_end, W0=a0, Wdot0=0.0, model="cubic", rtol=rtol, atol=1e-15, t_eval=t)
        with ctx.timer("FE runs"):
            tfe = fe.simulate(t_end, W0=a0)
        w_full = measure.crossing_frequency(tf.t, tf.W)
        out.append({"a0": a0, "full": w_full, "cubic": measure.crossing_frequency(tc.t, tc.W),
                    # own omega0, alpha_q, alpha_c (Eq. 28, 31-37 by our quadrature), not the ROM's
                    "exact": cubic_oscillator_frequency(own["omega0"], own["alpha_q"], own["alpha_c"], a0),
                    "eq39": float(rom.backbone(a0)), "fe": measure.crossing_frequency(tfe.t, tfe.W),
                    # single-mode truncation 1.5e-4 removed, trapezoidal period elongation 3.3e-4 added
                    "fe_pred": fe_run_frequency(rom.nd, w_full, co.omega0, tfe.info["dt"])})
    return out


def add_checks(res, omega0, data, quick=True):
    for d in data:
        a0, w_ex = d["a0"], d["exact"]
        shift = abs(d["full"] / omega0 - 1)
        res.add(
            close(f"cubic-model run vs exact period, a0 = {a0:g}", d["cubic"], w_ex, rtol=1e-8 if quick else 3e-10,
                  basis="independent",
                  source="exact period of Eq. 37 by quadrature with own omega0, alpha_q, alpha_c "
                         "(references.single_mode_coefficients)",
                  note="BDF at rtol 1e-9 (quick) / 1e-11 (full) and O(h^4) crossing interpolation: measured "
                       "8e-10..1.8e-9 (quick), 6.5e-12..6.3e-11 (full); 1e-8 / 3e-10 are ~5x that (was 1e-7)"),
            at_most(f"Eq. 39 error / frequency shift, a0 = {a0:g}", abs(d["eq39"] - w_ex) / abs(omega0 - w_ex),
                    abs(omega0 - w_ex) / omega0, basis="independent",
                    source="ROM.backbone (Eq. 39) against the exact period of Eq. 37 by quadrature (own "
                           "coefficients); bound: the relative shift itself",
                    note="Eq. 39 is the O(a0^2) term; the next is O(a0^4), so error / shift = c (shift / omega0) "
                         "with c = O(1) (5/12 for the pure Duffing oscillator; measured 0.58 here); bound c <= 1"),
            close(f"full-model run vs cubic-model run, a0 = {a0:g}", d["full"], d["cubic"], rtol=2e-5,
                  basis="cross-model", source="the Taylor-expanded model Eq. 37 (Section 3)",
                  note="f of Eq. 22 exact vs its first-order Taylor expansion (Eq. 30): the tip swings "
                       "to 0.6 Z at a0 = 3e-4, so higher Taylor terms of f enter; measured 5e-6 there"),
            close(f"FE run vs ROM run corrected to the exact omega1 and the FE time step, a0 = {a0:g}",
                  d["fe"], d["fe_pred"], rtol=1e-5 + 0.05 * shift, basis="cross-model",
                  source="the other model (ROM full run), exact characteristic equation, "
                         "trapezoidal-rule period error (references)",
                  note=f"left: the single-mode error of the nonlinear shift ({shift:.1e} relative here); "
                       "allowed 5% of it (measured 2.5%) + 1e-5 for the FE mesh and the crossing fit"))
    for model, key, src in (("ROM", "full", "paper, Section 5 (softening, alpha_c < 0)"),
                            ("FE", "fe", "paper, Section 5; the PDE's own verdict, paper formulation")):
        res.add(holds(f"softening: {model} frequency decreases with a0",
                      bool(np.all(np.diff([d[key] for d in data]) < 0)), basis="consistency", source=src,
                      note="qualitative verdict (a trend); the shifts are 1e-5..3e-3 relative, far above the "
                           "1e-7 measurement error"))


def plot(ctx, rom, data):
    import matplotlib.pyplot as plt

    amps = [d["a0"] for d in data]
    a = np.linspace(0.0, max(amps) * 1.1, 100)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(a, rom.backbone(a), label="Eq. 39 (ROM.backbone)")
    ax.plot(amps, [d["full"] for d in data], "o", mfc="none", label="ROM full-model runs")
    ax.plot(amps, [d["fe"] for d in data], "x", label="FE runs (T/100 steps: period +3.3e-4)")
    ax.set_xlabel("a0 = W(0)")
    ax.set_ylabel("omega (nondimensional, Eq. 18)")
    ax.legend(fontsize=8)
    sci(ax, axis="x")
    finish(ctx, fig, "backbone", "Fig. 5: backbone omega(a0), Phi_dc = 100 V, c = 0: Eq. 39 and free runs")


def run(ctx):
    res = ctx.result
    p = paper(ctx)
    rom = ctx.rom_class()(p)
    co = rom.coefficients
    fe = ctx.fe_class()(p, n_elements=8 if ctx.quick else 16)
    data = compute(ctx, rom, fe, _amps(ctx.quick), p)
    add_checks(res, single_mode_coefficients(p)["omega0"], data, ctx.quick)
    res.tables.append({"title": "Frequency vs amplitude (nondimensional)",
                       "columns": ["a0", "Eq. 39 (ROM.backbone)", "exact Eq. 37", "ROM cubic run", "ROM full run",
                                   "FE run"],
                       "rows": [[d["a0"], d["eq39"], d["exact"], d["cubic"], d["full"], d["fe"]] for d in data]})
    plot(ctx, rom, data)
    res.text.append(f"omega0 = {co.omega0:.6f}, alpha_q = {co.alpha_q:.6g}, alpha_c = {co.alpha_c:.6g}: "
                    f"kappa = {kappa(co):.6g}; "
                    "the alpha_c term dominates (alpha_q^2 is 1e-11 of it), so the softening is the cubic "
                    "stretching term's sign in the paper formulation (see the 'formulations' case).")
    return res
