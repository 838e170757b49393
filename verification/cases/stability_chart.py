"""Stability (Ince-Strutt) chart of the static equilibrium in the (Omega, phi_ac) plane, ROM and FE,
both formulations, at the paper's DC voltage with c = 0.1.

The chart is the Floquet stability of the DC equilibrium under the AC voltage (Eq. 40): max |mu|
of the monodromy matrix of the linearised system (Gauss collocation per row, boundaries bisected
per row and joined into curves). References: the FE chart against the ROM's (4 modes: the ROM's
truncation is then below the FE mesh error; cross-model), and, in the undamped limit, the cubic
single-mode model Eq. 45 about W = 0, which is a Mathieu equation
W'' + omega0^2 (1 + eps cos(Omega t)) W = 0 with eps = -(F2 + F3) / omega0^2 (omega0 and eps from
our own quadrature of Eq. 28, 31-45 in :mod:`verification.references`, not the ROM's coefficients),
against the transition curves of scipy.special.mathieu_a / mathieu_b (independent): the principal region (Omega near
2 omega0, a_1 / b_1, multiplier -1) and the first region (Omega near omega0, a_2 / b_2, +1).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq
from scipy.special import mathieu_a, mathieu_b

from ..checks import close
from ..references import single_mode_coefficients
from ._common import finish, paper

ID = "stability-chart"
TITLE = "Stability chart of the static equilibrium: ROM vs FE (both formulations), Mathieu limit"
ORDER = 152
COST = lambda quick: 3.0 if quick else 37.0  # rough run time (s), quick / full: long cases start first (registry.case_cost)
FORMS = ("paper", "variational")


def _rows(quick):
    return np.array([20.0, 40.0]) if quick else np.array([10.0, 20.0, 30.0, 40.0])


def CHECKS(quick):
    out = [f"FE vs ROM (4 modes) tongue edges, {f}" for f in FORMS]
    out += [f"undamped cubic ROM vs Mathieu a1/b1 (principal region), {f}" for f in FORMS]
    out += ["undamped cubic ROM vs Mathieu a2/b2 (first region), variational, phi_ac = 35 V"]
    return tuple(out)


def _edges(ch, kind="period-doubling"):
    """{row index: sorted boundary Omegas} of the curves of ``kind``."""
    out = {}
    for b, k in zip(ch.boundaries, ch.info["kinds"]):
        if k != kind:
            continue
        for Om, ph in b:
            r = int(np.argmin(np.abs(ch.values - ph)))
            out.setdefault(r, []).append(float(Om))
    return {r: sorted(v) for r, v in out.items()}


def _transition(eps, r, fn, lo, hi):
    """Omega / omega0 on the transition curve of order r for u'' + (1 + eps cos(W t)) u = 0
    (z = W t / 2: a = 4 / W^2, q = 2 eps / W^2)."""
    return brentq(lambda W: 4.0 / W**2 - fn(r, 2.0 * abs(eps) / W**2), lo, hi, xtol=1e-14)


def mathieu(ctx, res, ROM, p, form, rows, region):
    """Undamped cubic single-mode chart against the Mathieu transition curves."""
    r_order, kind = (1, "period-doubling") if region == "principal" else (2, "fold")
    # eps and omega0 from our own quadrature of Eq. 28 and Eq. 31-45 (verification.references),
    # not from the ROM's coefficients
    eps = [single_mode_coefficients(p.replace(phi_ac=float(ph)), form)["eps"] for ph in rows]
    w0 = single_mode_coefficients(p, form)["omega0"]
    lo_hi = (1.5, 2.5) if r_order == 1 else (0.7, 1.3)
    ref = [sorted([_transition(e, r_order, mathieu_a, *lo_hi), _transition(e, r_order, mathieu_b, *lo_hi)])
           for e in eps]
    lo = min(r[0] for r in ref) * w0
    hi = max(r[1] for r in ref) * w0
    pad = 0.3 * (hi - lo)
    Om = np.linspace(lo - pad, hi + pad, 9)
    rom = ROM(p.replace(c=1e-9), n_modes=1, formulation=form)
    with ctx.timer("undamped cubic charts"):
        ch = rom.stability_chart(Omega=Om, phi_ac=rows, model="cubic", n_steps=48, stages=3)
    got = _edges(ch, kind)
    errs = []
    for i, r in enumerate(ref):
        e = got.get(i, [])
        errs.append(max(abs(a - b * w0) for a, b in zip(e, r)) / w0 if len(e) == 2 else float("nan"))
    name = (f"undamped cubic ROM vs Mathieu a1/b1 (principal region), {form}" if region == "principal"
            else f"undamped cubic ROM vs Mathieu a2/b2 (first region), {form}, phi_ac = {rows[0]:g} V")
    # measured (quick and full): principal 1.6e-12 (paper), 2.1e-12 (variational); first region 5.4e-11
    atol = 1e-11 if region == "principal" else 2e-10
    res.add(close(name, max(errs) if all(np.isfinite(errs)) else float("nan"), 0.0, atol=atol,
                  basis="independent",
                  source="scipy.special.mathieu_a / mathieu_b transition curves (order "
                         f"{r_order}), eps = -(F2 + F3) / omega0^2 and omega0 from our own quadrature of Eq. 28 and "
                         "Eq. 31-45 (verification.references.single_mode_coefficients)",
                  note="largest |Omega_chart - Omega_Mathieu| / omega0 over the rows; c = 1e-9 moves the edges "
                       "by O(c^2); 3-stage Gauss with 48 steps per period: O(h^6). Measured 1.6e-12..2.1e-12 "
                       "(principal) and 5.4e-11 (first region); the bound is ~4-5x that (was 1e-7)"))
    res.tables.append({"title": f"Mathieu limit ({region} region, {form}): edges Omega / omega0",
                       "columns": ["phi_ac (V)", "eps", "chart lower", "Mathieu lower", "chart upper",
                                   "Mathieu upper"],
                       "rows": [[float(ph), float(e)] + ([got[i][0] / w0, r[0], got[i][1] / w0, r[1]]
                                                         if len(got.get(i, [])) == 2 else [None, r[0], None, r[1]])
                                for i, (ph, e, r) in enumerate(zip(rows, eps, ref))]})


def run(ctx):
    res = ctx.result
    ROM = ctx.rom_class()
    BeamFE = ctx.fe_class()
    p = paper(ctx, "stability chart (c = 0.1)", c=0.1, phi_ac=20.0)
    rows = _rows(ctx.quick)
    n = 8 if ctx.quick else 16
    n_om = 13 if ctx.quick else 25
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, form in zip(axes, FORMS):
        w1 = float(BeamFE(p.replace(phi_ac=0.0), n_elements=n, formulation=form).frequencies(1)[0].real)
        # a window about 2 omega1 fine enough for the narrowest open tongue (paper BC, 20 V: width 0.3,
        # i.e. 0.4% of Omega): the chart only sees a tongue wider than its grid spacing
        half = 0.015 if form == "paper" else 0.04
        Om = np.linspace((1 - half) * 2 * w1, (1 + half) * 2 * w1, n_om)
        # quick: 24 halvings put an edge within 2e-8 of Omega (grid step / 2^24), 5000 times finer
        # than the 1e-4 the comparison allows; the full run keeps the default 36
        bis = {"bisection_iterations": 24} if ctx.quick else {}
        with ctx.timer("ROM charts"):
            cr = ROM(p, n_modes=4, formulation=form).stability_chart(Omega=Om, phi_ac=rows, **bis)
        with ctx.timer("FE charts"):
            cf = BeamFE(p, n_elements=n, formulation=form).stability_chart(Omega=Om, phi_ac=rows, **bis)
        er, ef = _edges(cr), _edges(cf)
        diffs = [max(abs(a - b) for a, b in zip(er[r], ef[r])) / w1 for r in er if r in ef and len(er[r]) == len(ef[r])]
        same_rows = sorted(er) == sorted(ef)
        res.add(close(f"FE vs ROM (4 modes) tongue edges, {form}", max(diffs) if diffs and same_rows else float("nan"),
                      0.0, atol=1e-4, basis="cross-model",
                      source=f"the ROM with 4 modes (Eq. 27), the same chart solver; FE at {n} elements",
                      note="largest |Omega_FE - Omega_ROM| / omega1 over the rows where the tongue is open; "
                           "measured 1e-5..3e-5, growing with phi_ac: the ROM's 4-mode truncation of the parametric "
                           "(voltage) term (the FE moves by 4e-6 from 8 to 16 elements)"))
        cr.plot(ax, label="ROM (4 modes)", color="C0")
        for i, b in enumerate(cf.boundaries):
            ax.plot(b[:, 0], b[:, 1], "--", color="C3", label=f"FE ({n} elements)" if i == 0 else None)
        ax.set_title(f"{form} BC: principal tongue (shaded: ROM unstable)", fontsize=9)
        ax.legend(fontsize=7)
        res.tables.append({"title": f"Tongue edges (period doubling), {form}: Omega",
                           "columns": ["phi_ac (V)", "ROM lower", "FE lower", "ROM upper", "FE upper"],
                           "rows": [[float(rows[r]), er[r][0], ef.get(r, [None])[0], er[r][-1], ef.get(r, [None])[-1]]
                                    for r in sorted(er)]})
        mathieu(ctx, res, ROM, p, form, np.array([10.0, 20.0]) if ctx.quick else rows, "principal")
    mathieu(ctx, res, ROM, p, "variational", np.array([35.0, 40.0]), "first")
    finish(ctx, fig, "charts", "Stability of the static equilibrium, c = 0.1: ROM (solid, shaded) and FE (dashed)")
    res.text.append("The damped charts (c = 0.1) are drawn about 2 omega1, on a grid finer than the narrowest open "
                    "tongue (the chart sees only tongues wider than its spacing). The first region near omega1 is "
                    "O(eps^2) narrow (0.11 in Omega at 40 V, variational, undamped) and is checked in the undamped "
                    "limit only.")
    return res
