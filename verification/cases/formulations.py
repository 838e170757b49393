"""Paper vs variational formulation (docs/reference.md#weak-forms): frequency,
backbone (hardening or softening) and static response, side by side, ROM and FE.

References: the exact linear static tip deflection of each formulation's beam under the
linearised van der Waals load (:func:`verification.references.static_tip_deflection`), the exact
first frequency (:func:`~verification.references.beam_frequencies`), and the other model: the
ROM's backbone verdict (sign of kappa in Eq. 39) against frequencies measured from FE runs.
"""

from __future__ import annotations

import numpy as np

from .. import measure
from ..checks import at_most, close, holds
from ..references import beam_frequencies, static_tip_deflection, trapezoidal_frequency
from ._common import finish, kappa, linear_loads, paper, sci

ID = "formulations"
TITLE = "Paper vs variational formulation: frequency, backbone, static response"
ORDER = 80
FORMS = ("paper", "variational")


def run(ctx):
    res = ctx.result
    ROM = ctx.rom_class()
    p = paper(ctx)
    nd = p.nondim
    P, k, F0 = linear_loads(nd)
    rows = []
    fe_cls = None
    with ctx.optional("FE comparison"):
        fe_cls = ctx.fe_class()
    amps = (1e-4, 3e-4)
    om_fe_h = {}
    for form in FORMS:
        rom = ROM(p, formulation=form)
        c = rom.coefficients
        kap = kappa(c)
        tip_ref = static_tip_deflection(F0, P, nd.eta, k, form) * p.L
        om_ex = beam_frequencies(1, P, nd.eta, k, form)[0]
        with ctx.timer("ROM equilibrium"):
            tip_rom = rom.equilibrium().tip
        res.add(at_most(f"ROM static tip at 100 V, rel. error ({form})", abs(tip_rom / tip_ref - 1), 0.06,
                        source="exact linear static solution with the linearised tip load (references)",
                        note="single-mode truncation of a point-load response: measured 3% (paper), 4.9% (variational)"))
        row = [form, om_ex, c.omega0, c.alpha_c, kap, "softening" if kap < 0 else "hardening", tip_ref, tip_rom]
        if fe_cls is not None:
            fe = fe_cls(p, n_elements=8 if ctx.quick else 16, formulation=form)
            with ctx.timer("FE equilibrium and frequency"):
                tip_fe = fe.equilibrium().tip
                om_fe = float(np.real(fe.frequencies(1)[0]))
            res.add(
                close(f"FE static tip at 100 V ({form})", tip_fe, tip_ref, rtol=1e-7, units="m",
                      source="exact linear static solution (references)",
                      note="O(h^4) discretisation of the axially loaded beam (measured 2e-9 at 16 el.) and the "
                           "(w1/Z)^2 ~ 1e-10 tip-force linearisation"),
                close(f"ROM omega0 vs FE first frequency ({form})", c.omega0, om_fe, rtol=1e-3,
                      source="the other model (FE linearised about its equilibrium)",
                      note="single-mode truncation: 1.5e-4 (paper), 5.6e-4 (variational)"),
            )
            om_runs = []
            for a0 in amps:
                with ctx.timer("FE runs"):
                    tr = fe.simulate(1.0 if ctx.quick else 2.0, W0=a0)
                om_runs.append(measure.crossing_frequency(tr.t, tr.W))
            # the FE's linear frequency as its trapezoidal time stepping reproduces it (for the figure)
            om_fe_h[form] = trapezoidal_frequency(om_fe, tr.info["dt"])
            fe_verdict = "softening" if om_runs[1] < om_runs[0] else "hardening"
            res.add(holds(f"FE backbone verdict equals the ROM's sign of kappa ({form}: {fe_verdict})",
                          fe_verdict == row[5], source="the other model (ROM, Eq. 39)",
                          note=f"FE run frequencies {om_runs[0]:.6f} (a0 = 1e-4), {om_runs[1]:.6f} (a0 = 3e-4)"))
            row += [tip_fe, om_fe, om_runs[0], om_runs[1]]
        rows.append(row)
    cols = ["formulation", "exact omega1", "ROM omega0", "ROM alpha_c", "kappa (Eq. 39)", "ROM verdict",
            "exact static tip (m)", "ROM static tip (m)"]
    if fe_cls is not None:
        cols += ["FE static tip (m)", "FE omega1", "FE run omega, a0=1e-4", "FE run omega, a0=3e-4"]
    res.tables.append({"title": "Phi_dc = 100 V, side by side", "columns": cols, "rows": rows})
    kp, kv = rows[0][4], rows[1][4]
    res.departures["BC"] = (
        f"The two end conditions give opposite backbones: kappa = {kp:.4g} (paper: softening) and {kv:.4g} "
        f"(variational: hardening); first frequency {rows[0][1]:.5f} vs {rows[1][1]:.5f}; static tip "
        f"{rows[0][6]:.4g} m vs {rows[1][6]:.4g} m. The paper's conclusion 'the resonance is softening' holds for "
        "the printed boundary condition only; with the condition Hamilton's principle gives, the stretching "
        "term makes the cantilever harden.")
    import matplotlib.pyplot as plt

    a = np.linspace(0, 3e-4, 50)
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    for r, style, mk in zip(rows, ("-", "--"), ("o", "s")):
        # relative to each model's own linear frequency, so that both backbones share one axis
        line = ax.plot(a, r[4] * a**2 / r[2], style, label=f"Eq. 39 (ROM), {r[0]}")
        if len(r) > 8:
            ax.plot(amps, np.array(r[10:12]) / om_fe_h[r[0]] - 1, mk, mfc="none", color=line[0].get_color(),
                    label=f"FE runs, {r[0]}")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("a0 = W(0)")
    ax.set_ylabel("omega / omega_linear - 1")
    ax.set_title("each relative to its model's linear frequency (FE: at its time step)", fontsize=8)
    ax.legend(fontsize=7)
    sci(ax)
    finish(ctx, fig, "backbones", "Backbones at Phi_dc = 100 V: paper BC softens, variational BC hardens")
    return res
