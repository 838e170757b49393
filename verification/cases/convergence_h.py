"""FE h-refinement: first frequency, static tip and transient tip at a fixed time, with observed
order, Richardson extrapolation and Roache's grid convergence index (:mod:`verification.gci`).

References: the exact characteristic equation and the exact linear static solution of the beam
with the linearised tip load (:mod:`verification.references`) for the first two; for the transient
tip (no closed form) the three-grid observed order and the GCI band. Paper parameters, 100 V,
paper formulation. Theory: cubic Hermite elements converge at order 4 in these quantities.
"""

from __future__ import annotations

import numpy as np

from .. import gci
from ..checks import at_most, within
from ..references import beam_frequencies, static_tip_deflection
from ._common import finish, linear_loads, paper

ID = "convergence-h"
TITLE = "FE h-refinement: frequency, static tip, transient tip -- observed order and GCI"
ORDER = 130
T_FIX = 0.2  # a fixed time where the tip is not near a turning point of the error
CHECKS = tuple(c.format(q) for q in ("first frequency", "static tip (m)") for c in (
    "{}: observed order against the exact value", "{}: exact error / GCI of the finest grid")) + (
    f"transient tip at t = {T_FIX}: three-grid observed order", f"transient tip at t = {T_FIX}: GCI of the finest grid")


def run(ctx):
    res = ctx.result
    BeamFE = ctx.fe_class()
    p = paper(ctx)
    nd = p.nondim
    P, k, F0 = linear_loads(nd)
    om_ex = beam_frequencies(1, P, nd.eta, k, "paper")[0]
    tip_ex = static_tip_deflection(F0, P, nd.eta, k, "paper") * p.L
    meshes = [4, 8, 16] if ctx.quick else [2, 4, 8, 16]
    t_fix, dt = T_FIX, 1e-4
    om, tip, ttip = [], [], []
    for n in meshes:
        fe = BeamFE(p, n_elements=n)
        with ctx.timer("FE modal and static"):
            om.append(float(np.real(fe.frequencies(1)[0])))
            tip.append(fe.equilibrium(tol=1e-15).tip)
        with ctx.timer("FE transient"):
            tr = fe.simulate(t_fix, dt=dt, W0=1e-4, energy=False)
        ttip.append(float(tr.tip[-1]))
    h = 1.0 / np.array(meshes, float)
    e_om = np.abs(np.array(om) / om_ex - 1)
    e_tip = np.abs(np.array(tip) / tip_ex - 1)
    rows = []
    for name, vals, e, ref in (("first frequency", om, e_om, om_ex), ("static tip (m)", tip, e_tip, tip_ex)):
        order = gci.slope(h[-2:], e[-2:])
        # measured 3.9937 (frequency), 3.9945 (static tip) in both variants (same two finest meshes):
        # +-0.04 is 6-7x the deficit (was +-0.3)
        res.add(within(f"{name}: observed order against the exact value", order, 3.96, 4.04, basis="independent",
                       source="exact reference (references); theory: order 4 for cubic Hermite",
                       note="slope between the two finest meshes (8, 16); measured 3.9937 (frequency), 3.9945 "
                            "(static tip), both variants: +-0.04 (was +-0.3)"))
        p3 = gci.observed_order(vals[-1], vals[-2], vals[-3])
        g = gci.gci_fine(vals[-1], vals[-2], p3)
        res.add(at_most(f"{name}: exact error / GCI of the finest grid", abs(vals[-1] / ref - 1) / g, 1.0,
                        basis="independent",
                        source="Roache's GCI (Fs = 1.25) must bracket the exact value",
                        note="an error band that failed to contain the exact value would make the GCI useless"))
        rows.append([name, *vals, ref, order, p3, g])
    p3 = gci.observed_order(ttip[-1], ttip[-2], ttip[-3])
    g = gci.gci_fine(ttip[-1], ttip[-2], p3)
    res.add(within(f"transient tip at t = {t_fix}: three-grid observed order", p3, 3.9, 4.1, basis="consistency",
                   source="theory: order 4 in space at fixed dt = 1e-4 (the time error is common to all meshes); "
                          "no exact value: the FE's own three grids",
                   note="three-grid order (4, 8, 16 el.) measured 4.024 in both variants: +-0.1 is 4x its "
                        "deviation (was +-0.5)"),
            at_most(f"transient tip at t = {t_fix}: GCI of the finest grid", g, 1e-5, basis="consistency",
                    source="Roache's GCI (Fs = 1.25) of the FE's own three grids",
                    note="measured ~1.6e-6 at 16 elements: the first-mode motion is well resolved"))
    rows.append([f"transient tip at t = {t_fix} (m)", *ttip, gci.richardson(ttip[-1], ttip[-2], p3), None, p3, g])
    res.tables.append({"title": "h-refinement (paper formulation, 100 V)",
                       "columns": ["quantity", *[f"n = {n}" for n in meshes], "exact / extrapolated",
                                   "error order (2 finest)", "3-grid order", "GCI fine"], "rows": rows})
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3.5))
    ax.loglog(h, e_om, "o-", label="first frequency")
    ax.loglog(h, e_tip, "s-", label="static tip")
    ax.loglog(h, e_om[0] * (h / h[0]) ** 4, "k:", label="slope 4")
    ax.set_xticks(h, [f"1/{n}" for n in meshes])
    ax.minorticks_off()
    ax.set_xlabel("h = 1 / n_elements (nondimensional element length)")
    ax.set_ylabel("relative error vs exact beam")
    ax.legend(fontsize=8)
    finish(ctx, fig, "orders", "FE h-refinement, paper formulation, Phi_dc = 100 V")
    return res
