"""The principal parametric tongue at the paper's voltages (phi_dc = 100 V, phi_ac = 20 V, c = 0.1),
both formulations: its edges from the ROM (1, 2, 4 modes, full model Eq. 27; one mode, cubic Eq. 45)
and the FE, the non-trivial (period-doubled) branches and their stability, and whether the
softening branch (paper BC) reaches the sample.

The AC voltage enters Eq. 45 mostly parametrically, (F2 + F3) cos(Omega t) W: the trivial
response loses stability near Omega = 2 omega0 when the relative depth eps = |F2 + F3| / omega0^2
exceeds about 2 c / omega0. The paper's Fig. 6-9 and Eq. 46 look only at the primary resonance.

References: the FE edges against the ROM's (cross-model); the edges of the trivial branch by HB
continuation with Hill's multipliers against those of the stability chart of the static state
(another solver, cross-model); the one-mode cubic model's tongue edges against the exact edges of
the damped Mathieu equation W'' + C W' + omega0^2 (1 + eps cos(Omega t)) W = 0, with omega0,
eps = -(F2 + F3) / omega0^2 and C from our own quadrature of Eq. 28 and Eq. 31-45, and its Floquet
edges by a Magnus integrator of our own (:mod:`verification.references`, derivation 5;
independent); and those eps, omega0 against the ROM's coefficients (independent). First-order
averaging, 2 sqrt((eps omega0 / 2)^2 - C^2), is reported beside the exact width.
"""

from __future__ import annotations

import math

import numpy as np

from ..checks import close, holds
from ..references import averaged_tongue_width, damped_mathieu_edges, single_mode_coefficients
from ._common import finish, paper
from ._periodic import pd_child

ID = "parametric-resonance"
TITLE = "Principal parametric tongue at the paper's voltages: ROM (1-4 modes, full/cubic) vs FE, branches"
ORDER = 156
COST = lambda quick: 5.0 if quick else 17.0  # rough run time (s), quick / full: long cases start first (registry.case_cost)
FORMS = ("paper", "variational")


def _models(quick):
    return [("full", 1), ("full", 4), ("cubic", 1)] if quick else [("full", 1), ("full", 2), ("full", 4), ("cubic", 1)]


def CHECKS(quick):
    out = []
    for f in FORMS:
        out += [f"FE vs ROM (4 modes) tongue edges at 20 V, {f}",
                f"ROM trivial-branch period doublings (HB, Hill) vs chart edges, {f}",
                f"tongue edges (cubic ROM) vs the exact damped-Mathieu edges, {f}",
                f"Mathieu depth eps = -(F2 + F3) / omega0^2: ROM coefficients vs own quadrature, {f}"]
    out += ["paper BC: the period-doubled branch is subcritical, unstable and ends at contact",
            "variational BC: the period-doubled branch is supercritical and stable up to a fold"]
    return tuple(out)


def _edges(ch):
    e = sorted(float(b[-1, 0]) for b, k in zip(ch.boundaries, ch.info["kinds"]) if k == "period-doubling")
    return e if len(e) == 2 else [float("nan"), float("nan")]


def run(ctx):
    res = ctx.result
    ROM = ctx.rom_class()
    BeamFE = ctx.fe_class()
    p = paper(ctx, "paper voltages, c = 0.1, phi_ac = 20 V", c=0.1, phi_ac=20.0)
    n = 8 if ctx.quick else 16
    rows = np.array([19.9, 20.0])
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    table = []
    for ax, form in zip(axes, FORMS):
        w0 = ROM(p, n_modes=1, formulation=form).coefficients.omega0
        Om = np.linspace(0.97 * 2 * w0, 1.03 * 2 * w0, 9)
        edges = {}
        # halvings of the grid step (0.56): 24 (quick) put an edge within 3e-8, 30 within 5e-10 --
        # both far inside the 5e-6 omega0 = 2e-4 of the comparison with the HB period doublings
        bis = 24 if ctx.quick else 30
        with ctx.timer("charts at 20 V"):
            for model, m in _models(ctx.quick):
                ch = ROM(p, n_modes=m, formulation=form).stability_chart(Omega=Om, phi_ac=rows, model=model,
                                                                           bisection_iterations=bis)
                edges[f"ROM {m} mode(s), {model}"] = _edges(ch)
            edges[f"FE {n} elements"] = _edges(BeamFE(p, n_elements=n, formulation=form).stability_chart(
                Omega=Om, phi_ac=rows, bisection_iterations=bis))
        fe_e, r4 = edges[f"FE {n} elements"], edges["ROM 4 mode(s), full"]
        res.add(close(f"FE vs ROM (4 modes) tongue edges at 20 V, {form}",
                      max(abs(a - b) for a, b in zip(fe_e, r4)) / w0, 0.0, atol=1e-4, basis="cross-model",
                      source="ROM with 4 modes (Eq. 27), stability chart of the static state",
                      note="largest |Omega_FE - Omega_ROM| / omega0; the stability-chart case measures 1e-5..3e-5"))
        rom1 = ROM(p, n_modes=1, formulation=form)
        with ctx.timer("ROM continuation"):
            # from below 2 omega0 - 5 (paper BC: the subcritical branch runs down to contact near 78)
            # quick: twice the arclength step (about 40 % fewer points; the period doublings and the
            # child's fold are located by bisection and agree with the fine step's to 1e-9)
            br = rom1.frequency_response((2 * w0 - 5.0, Om[-1]), harmonics=9 if form == "variational" else 5,
                                         max_points=400, ds_max=0.04 if ctx.quick else 0.02)
        pd = sorted(b.Omega for b in br.bifurcations if b.kind == "period-doubling")
        e1 = edges["ROM 1 mode(s), full"]
        res.add(close(f"ROM trivial-branch period doublings (HB, Hill) vs chart edges, {form}",
                      max(abs(a - b) for a, b in zip(pd, e1)) / w0 if len(pd) == 2 else float("nan"), 0.0,
                      atol=5e-8, basis="cross-model",
                      source="stability chart: Gauss monodromy about the static state, bisection per row",
                      note="the trivial HB orbit carries the small forced response, which the chart's linearisation "
                           "about the static state leaves out: measured 1.6e-8 (quick and full, both formulations); "
                           "5e-8 is 3x that (was 5e-6)"))
        co = ROM(p, n_modes=1, formulation=form).coefficients
        own = single_mode_coefficients(p, form)  # Eq. 28, 31-45 from the Params fields (references)
        eps = abs(own["eps"])
        res.add(close(f"Mathieu depth eps = -(F2 + F3) / omega0^2: ROM coefficients vs own quadrature, {form}",
                      -(co.F2 + co.F3) / co.omega0**2, own["eps"], rtol=1e-12, basis="independent",
                      source="Eq. 28 (60-point Gauss of our own phi_1, g) and Eq. 31-45 (verification.references)",
                      note="two quadratures of the same entire integrands: measured 1.4e-14"))
        with ctx.timer("damped Mathieu edges (references)"):
            ex = damped_mathieu_edges(own["omega0"], own["eps"], own["C_bar"])
        width_avg = averaged_tongue_width(own["omega0"], own["eps"], own["C_bar"])
        ec = edges["ROM 1 mode(s), cubic"]
        e_err = max(abs(a - b) for a, b in zip(ec, ex)) / own["omega0"]
        res.add(close(f"tongue edges (cubic ROM) vs the exact damped-Mathieu edges, {form}", e_err, 0.0,
                      atol=5e-8, basis="independent",
                      source="Floquet edges |tr M| = 2 cosh(C T / 2) of the damped Mathieu equation with omega0, "
                             "eps, C of our own quadrature (4th-order Magnus, 400 steps: 1e-12)",
                      note=f"largest |Omega_chart - Omega_exact| / omega0; measured 1.6e-8 in both formulations "
                           "(both edges of the chart lie ~6.5e-7 below the exact ones: the chart's discretisation of "
                           f"the monodromy; its {bis} bisection halvings of the 0.6 grid step leave "
                           f"{0.62 / 2**bis / own['omega0']:.0e}); 5e-8 is 3x that. The old check (width vs "
                           "first-order averaging at rtol = eps) allowed 1000-6700x its error"))
        res.tables.append({"title": f"Principal tongue of the one-mode cubic model, {form}: edges (Omega)",
                           "columns": ["source", "lower", "upper", "width"],
                           "rows": [["chart (ROM, cubic, 1 mode)", ec[0], ec[1], ec[1] - ec[0]],
                                    ["damped Mathieu, exact (references)", ex[0], ex[1], ex[1] - ex[0]],
                                    ["first-order averaging", None, None, width_avg]]})
        child = pd_child(br)
        if form == "paper":
            ok = (child is not None and child.end_reason == "contact" and not child.stable[0]
                  and child.values[0] < pd[0])
            last = child.orbits[-1] if child is not None else None
            res.add(holds("paper BC: the period-doubled branch is subcritical, unstable and ends at contact", ok,
                          basis="consistency", source="Floquet multipliers (Hill) along the HB branch",
                          note=(f"unstable from the bifurcation ({int(np.sum(~child.stable))} of {len(child)} points "
                                f"unstable); ends at Omega = {last.Omega:.6g} with amplitude "
                                f"{last.amplitude * 1e9:.3g} nm, min gap {last.min_gap * 1e9:.3g} nm"
                                if last is not None else "no branch")))
            paper_end = last
        else:
            folds = [b for b in child.bifurcations if b.kind == "fold"] if child is not None else []
            i_f = int(np.argmin(np.abs(child.Omega - folds[0].Omega))) if folds else 0
            ok = bool(folds) and child.values[0] > pd[0] - 1e-6 and bool(np.all(child.stable[:max(i_f - 1, 1)]))
            res.add(holds("variational BC: the period-doubled branch is supercritical and stable up to a fold", ok,
                          basis="consistency", source="Floquet multipliers (Hill) along the HB branch",
                          note=(f"fold at Omega = {folds[0].Omega:.6g}, amplitude {folds[0].amplitude * 1e9:.3g} nm"
                                if folds else "no fold")))
            var_fold = folds[0] if folds else None
        br.plot(ax, label="trivial (HB)")
        if child is not None:
            child.plot(ax, label="period-doubled (HB)")
        ax.axhline(p.Z * 1e9, color="0.5", lw=0.6, ls=":")
        ax.set_title(f"{form} BC, phi_ac = 20 V, c = 0.1 (solid stable, dashed unstable)", fontsize=9)
        ax.legend(fontsize=7)
        for k, e in edges.items():
            table.append([form, k, e[0], e[1], e[1] - e[0]])
        triv = rom1.periodic_orbit(2 * w0 * 1.01, harmonics=5)
        res.text.append(f"{form}: eps = {eps:.4g} (threshold 2 c / omega0 = {2 * p.c / co.omega0:.4g}); the trivial "
                        f"response is unstable for Omega in [{pd[0]:.6g}, {pd[1]:.6g}] (ROM, one mode) and "
                        f"[{fe_e[0]:.6g}, {fe_e[1]:.6g}] (FE); ROM 1 mode - FE edges: "
                        f"{e1[0] - fe_e[0]:+.3g}, {e1[1] - fe_e[1]:+.3g} (the one-mode omega0 error); just outside the "
                        f"tongue the trivial response is {triv.amplitude * 1e12:.3g} pm.")
    res.tables.append({"title": "Principal tongue edges at phi_ac = 20 V (Omega, nondimensional)",
                       "columns": ["formulation", "model", "lower", "upper", "width"], "rows": table})
    res.text.append(
        "What Fig. 6-9 and Eq. 46 miss: they show only the primary resonance (Omega near omega0), where the response "
        "is linear and of picometres. At the same voltages the static state is unstable in a band near 2 omega0 "
        f"(above). With the paper's BC (softening) the period-doubled branch is "
        f"subcritical, unstable where it is born, and runs to the sample (amplitude {paper_end.amplitude * 1e9:.3g} nm at contact, "
        f"gap {paper_end.min_gap * 1e9:.2g} nm), so a drive in the tongue ends in contact. With the variational BC "
        f"(hardening) a stable orbit grows to {var_fold.amplitude * 1e9:.3g} nm at the fold (Omega = "
        f"{var_fold.Omega:.6g}), beyond which only contact remains.")
    finish(ctx, fig, "branches", "Principal tongue at the paper's voltages: trivial and period-doubled branches (ROM)")
    return res
