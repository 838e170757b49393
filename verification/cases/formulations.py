"""Paper vs variational formulation (docs/reference.md#weak-forms): frequency,
backbone (hardening or softening) and static response, side by side, ROM and FE.

References: the exact linear static tip deflection of each formulation's beam under the
linearised van der Waals load (:func:`verification.references.static_tip_deflection`), the exact
first frequency (:func:`~verification.references.beam_frequencies`), and the other model: the
ROM's backbone verdict (``ROM.backbone``, Eq. 39) against frequencies measured from FE runs.
"""

from __future__ import annotations

import numpy as np

from .. import measure
from ..checks import close, holds, within
from ..references import beam_frequencies, static_tip_deflection, trapezoidal_frequency
from ._common import finish, kappa, linear_loads, paper, sci

ID = "formulations"
TITLE = "Paper vs variational formulation: frequency, backbone, static response"
ORDER = 80
FORMS = ("paper", "variational")
AMPS = (1e-4, 3e-4)
CHECKS = tuple(c.format(f) for f in FORMS for c in (
    "ROM static tip at 100 V, rel. error ({})", "FE static tip at 100 V ({})", "ROM omega0 vs FE first frequency ({})",
    "FE backbone verdict equals the ROM's (ROM.backbone, Eq. 39) ({})"))


def compute(ctx, p, form):
    """One formulation: exact references, ROM and FE statics and frequency, FE run frequencies."""
    nd = p.nondim
    P, k, F0 = linear_loads(nd)
    rom = ctx.rom_class()(p, formulation=form)
    c = rom.coefficients
    d = {"form": form, "omega0": c.omega0, "alpha_c": c.alpha_c, "kappa": kappa(c),
         "tip_ref": static_tip_deflection(F0, P, nd.eta, k, form) * p.L,
         "om_ex": beam_frequencies(1, P, nd.eta, k, form)[0]}
    with ctx.timer("ROM equilibrium"):
        d["tip_rom"] = rom.equilibrium().tip
    fe = ctx.fe_class()(p, n_elements=8 if ctx.quick else 16, formulation=form)
    with ctx.timer("FE equilibrium and frequency"):
        d["tip_fe"] = fe.equilibrium().tip
        d["om_fe"] = float(np.real(fe.frequencies(1)[0]))
    d["om_runs"] = []
    for a0 in AMPS:
        with ctx.timer("FE runs"):
            tr = fe.simulate(1.0 if ctx.quick else 2.0, W0=a0)
        d["om_runs"].append(measure.crossing_frequency(tr.t, tr.W))
    # the FE's linear frequency as its trapezoidal time stepping reproduces it (for the figure)
    d["om_fe_h"] = trapezoidal_frequency(d["om_fe"], tr.info["dt"])
    # the package's verdict: its Eq. 39 backbone (ROM.backbone) at the larger amplitude
    d["rom_verdict"] = "softening" if float(rom.backbone(AMPS[1])) < c.omega0 else "hardening"
    d["fe_verdict"] = "softening" if d["om_runs"][1] < d["om_runs"][0] else "hardening"
    return d


# measured one-mode truncation errors of the static tip (3.0236e-2, 4.8673e-2) +- 3 %
_TRUNCATION_WINDOW = {"paper": (0.0293, 0.0312), "variational": (0.0472, 0.0501)}


def add_checks(res, d):
    form = d["form"]
    res.add(
        within(f"ROM static tip at 100 V, rel. error ({form})", abs(d["tip_rom"] / d["tip_ref"] - 1),
               *_TRUNCATION_WINDOW[form],
               basis="independent", source="exact linear static solution with the linearised tip load (references)",
               note="the one-mode truncation error of a point-load response, a fixed number of the model (measured "
                    "3.0236e-2 paper, 4.8673e-2 variational, the same in both variants): a window of +-3 % of it "
                    "(was a bound of 6 %, loose enough to hide a 3 % change of the ROM's static tip)"),
        close(f"FE static tip at 100 V ({form})", d["tip_fe"], d["tip_ref"], rtol=1e-7, units="m",
              basis="independent", source="exact linear static solution (references)",
              note="O(h^4) discretisation of the axially loaded beam (measured 3.4e-8 / 4.0e-8 at 8 el., quick; "
                   "2.1e-9 / 2.5e-9 at 16 el., full; paper / variational) and the (w1/Z)^2 ~ 1e-10 tip-force "
                   "linearisation"),
        close(f"ROM omega0 vs FE first frequency ({form})", d["omega0"], d["om_fe"], rtol=1e-3, basis="cross-model",
              source="the other model (FE linearised about its equilibrium)",
              note="single-mode truncation: 1.5e-4 (paper), 5.6e-4 (variational)"),
        holds(f"FE backbone verdict equals the ROM's (ROM.backbone, Eq. 39) ({form})", d["fe_verdict"] == d["rom_verdict"],
              basis="cross-model", source="the other model (ROM, Eq. 39)",
              note=f"FE: {d['fe_verdict']}, run frequencies {d['om_runs'][0]:.6f} (a0 = 1e-4), "
                   f"{d['om_runs'][1]:.6f} (a0 = 3e-4); ROM: {d['rom_verdict']}"),
    )


def plot(ctx, data):
    import matplotlib.pyplot as plt

    a = np.linspace(0, 3e-4, 50)
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    for d, style, mk in zip(data, ("-", "--"), ("o", "s")):
        # relative to each model's own linear frequency, so that both backbones share one axis
        line = ax.plot(a, d["kappa"] * a**2 / d["omega0"], style, label=f"Eq. 39 (ROM), {d['form']}")
        ax.plot(AMPS, np.array(d["om_runs"]) / d["om_fe_h"] - 1, mk, mfc="none", color=line[0].get_color(),
                label=f"FE runs, {d['form']}")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("a0 = W(0)")
    ax.set_ylabel("omega / omega_linear - 1")
    ax.set_title("each relative to its model's linear frequency (FE: at its time step)", fontsize=8)
    ax.legend(fontsize=7)
    sci(ax)
    finish(ctx, fig, "backbones", "Backbones at Phi_dc = 100 V: paper BC softens, variational BC hardens")


def run(ctx):
    res = ctx.result
    p = paper(ctx)
    data = [compute(ctx, p, form) for form in FORMS]
    for d in data:
        add_checks(res, d)
    keys = ["form", "om_ex", "omega0", "alpha_c", "kappa", "rom_verdict", "tip_ref", "tip_rom", "tip_fe", "om_fe"]
    res.tables.append({"title": "Phi_dc = 100 V, side by side",
                       "columns": ["formulation", "exact omega1", "ROM omega0", "ROM alpha_c", "kappa (Eq. 39)",
                                   "ROM verdict", "exact static tip (m)", "ROM static tip (m)", "FE static tip (m)",
                                   "FE omega1", "FE run omega, a0=1e-4", "FE run omega, a0=3e-4"],
                       "rows": [[d[k] for k in keys] + d["om_runs"] for d in data]})
    dp, dv = data
    res.departures["BC"] = (
        f"The two end conditions give opposite backbones: kappa = {dp['kappa']:.4g} (paper: softening) and "
        f"{dv['kappa']:.4g} (variational: hardening); first frequency {dp['om_ex']:.5f} vs {dv['om_ex']:.5f}; static "
        f"tip {dp['tip_ref']:.4g} m vs {dv['tip_ref']:.4g} m. The paper's conclusion 'the resonance is softening' "
        "holds for the printed boundary condition only; with the condition Hamilton's principle gives, the stretching "
        "term makes the cantilever harden.")
    plot(ctx, data)
    return res
