"""ROM convergence with the number of modes towards the exact beam: first frequency (linearised
about the equilibrium) and static tip at 100 V, both formulations, n_modes = 1, 2, 4, 8.

References: the exact characteristic equation and the exact linear static solution
(:mod:`verification.references`); the FE (32 elements) beside them.
"""

from __future__ import annotations

import numpy as np

from .. import gci
from ..checks import at_most, holds
from ..references import beam_frequencies, static_tip_deflection
from ._common import finish, linear_loads, paper

ID = "convergence-modes"
TITLE = "ROM convergence with the number of modes (frequency, static tip) towards the exact beam and the FE"
ORDER = 140


def _modes(quick):
    return [1, 2, 4] if quick else [1, 2, 4, 8]


def CHECKS(quick):
    n = _modes(quick)[-1]
    return tuple(c.format(f) for f in ("paper", "variational") for c in (
        "first-frequency error decreases with n_modes ({})", "static-tip error decreases with n_modes ({})",
        f"first-frequency error with {n} modes ({{}})", f"static-tip error with {n} modes ({{}})"))


def run(ctx):
    res = ctx.result
    ROM = ctx.rom_class()
    p = paper(ctx)
    nd = p.nondim
    P, k, F0 = linear_loads(nd)
    modes = _modes(ctx.quick)
    rows = []
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3.5))
    for form in ("paper", "variational"):
        om_ex = beam_frequencies(1, P, nd.eta, k, form)[0]
        tip_ex = static_tip_deflection(F0, P, nd.eta, k, form) * p.L
        e_om, e_tip = [], []
        for n in modes:
            rom = ROM(p, n_modes=n, formulation=form)
            with ctx.timer("ROM frequencies and equilibria"):
                om = float(np.real(rom.frequencies(1)[0]))
                tip = rom.equilibrium().tip
            e_om.append(abs(om / om_ex - 1))
            e_tip.append(abs(tip / tip_ex - 1))
            rows.append([form, n, om, om_ex, e_om[-1], tip, tip_ex, e_tip[-1]])
        res.add(holds(f"first-frequency error decreases with n_modes ({form})", bool(np.all(np.diff(e_om) < 0)),
                      basis="consistency", source="exact characteristic equation", note="a trend: Galerkin convergence"),
                holds(f"static-tip error decreases with n_modes ({form})", bool(np.all(np.diff(e_tip) < 0)),
                      basis="consistency", source="exact linear static solution", note="a trend: Galerkin convergence"),
                at_most(f"first-frequency error with {modes[-1]} modes ({form})", e_om[-1],
                        1.5e-5 if ctx.quick else 2e-6, basis="independent", source="exact characteristic equation",
                        note="measured 3.4e-6 / 7.0e-6 (4 modes) and 2.5e-7 / 9.6e-7 (8 modes), paper / "
                             "variational; the bound is twice the larger"),
                at_most(f"static-tip error with {modes[-1]} modes ({form})", e_tip[-1], 1e-4 if ctx.quick else 2e-5,
                        basis="independent", source="exact linear static solution",
                        note="a point load converges slowly in modes: measured 4.8e-5 / 5.1e-5 (4 modes), "
                             "1.0e-5 / 8.6e-6 (8 modes), paper / variational; the bound is twice the larger"))
        res.text.append(f"{form}: observed rate of the frequency error between the last two n_modes: "
                        f"{-gci.slope(modes[-2:], e_om[-2:]):.2f}; of the static tip: {-gci.slope(modes[-2:], e_tip[-2:]):.2f}.")
        ax.loglog(modes, e_om, "o-", label=f"frequency, {form}")
        ax.loglog(modes, e_tip, "s--", label=f"static tip, {form}")
    BeamFE = ctx.fe_class()
    fe_om = {f: float(np.real(BeamFE(p, n_elements=32, formulation=f).frequencies(1)[0])) for f in ("paper", "variational")}
    for r in rows:
        r.append(fe_om[r[0]])
    res.text.append("FE (32 elements) first frequency: " + ", ".join(f"{f} {v:.8f}" for f, v in fe_om.items()))
    res.tables.append({"title": "ROM vs number of modes (100 V)",
                       "columns": ["formulation", "n_modes", "omega1", "exact", "rel. error", "static tip (m)",
                                   "exact tip (m)", "rel. error", "FE omega1"],
                       "rows": rows})
    ax.set_xticks(modes, [str(m) for m in modes])
    ax.minorticks_off()
    ax.set_xlabel("n_modes (ROM Galerkin modes)")
    ax.set_ylabel("relative error vs exact beam")
    ax.legend(fontsize=7)
    finish(ctx, fig, "errors", "ROM convergence in modes at Phi_dc = 100 V: first frequency and static tip")
    return res
