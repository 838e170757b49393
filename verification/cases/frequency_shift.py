"""FM-AFM frequency shift: Delta f against Z at tip amplitudes of 5 and 10 nm from the FE (16
elements) and the ROM (1 and 4 modes), against the first-order perturbation formula
(Giessibl 1997; derivation in :mod:`deafm.periodic.fmshift`), and where and why the formula fails
as the gap closes. The paper's parameters with its van der Waals law (c = 0, phi_ac = 0: the
undamped, unforced orbit of FM-AFM).

References: the first-order formula, a closed form for F = eta3 / g^2 evaluated in
:mod:`verification.references` (derivation 6) with the exact beam's tip-referred modal stiffness k1
(first mode and adjoint mode of the loaded beam), frequency and static deflection q0, all from the
Params fields (independent: nothing of deafm.periodic.fmshift or of the models' k1, q0 is used);
its second-order remainder against the exact linear-law result, the first-order shift -k / (2 k1)
of the linearised tip spring against the exact frequency of the beam with that spring (all modes;
the single-mode remainder k / (4 k1) misses the higher modes' 13 %; independent); the ROM with 4
modes against the FE (cross-model). Where the formula fails (1 % and 10 %) is measured on the ROM with 4 modes
and H = 9 (converged to 1e-4 there) and reported with the force-gradient ratio at the closest
approach.
"""

from __future__ import annotations

import numpy as np

from ..checks import at_most, close, holds
from ..references import fm_first_order_shift_hz, fm_linear_law_error
from ._common import finish, paper

ID = "frequency-shift"
TITLE = "FM-AFM frequency shift against Z: FE, ROM and the first-order formula, where the formula fails"
ORDER = 160
COST = lambda quick: 2.5 if quick else 15.0  # rough run time (s), quick / full: long cases start first (registry.case_cost)
AMPS = (5e-9, 10e-9)
LEVELS = (0.01, 0.1)


def _grid(quick):
    return np.array([12e-9, 40e-9]) if quick else np.array([12e-9, 14e-9, 17e-9, 20e-9, 25e-9, 30e-9, 40e-9, 60e-9])


def _small(quick):
    """Who measures the second-order remainder at A = 1 nm: the ROM (4 modes) in the quick run,
    the FE (16 elements) in the full one; the Z values."""
    return ("ROM (4 modes)", np.array([20e-9, 40e-9, 200e-9])) if quick else \
        ("FE", np.array([20e-9, 28e-9, 40e-9, 200e-9]))


#: closest gaps Z - A of the near-contact scan (m), from far to near
SCAN_GAPS = {True: np.array([4.0, 2.0, 1.2, 0.9]) * 1e-9,
             False: np.array([8.0, 5.0, 3.5, 2.5, 2.0, 1.6, 1.4, 1.2, 1.1, 1.0, 0.9, 0.8, 0.7, 0.6, 0.5]) * 1e-9}


def CHECKS(quick):
    out = []
    for a in AMPS:
        n = f"A = {a * 1e9:.0f} nm"
        out += [f"FE vs the first-order formula at Z >= 40 nm, {n}",
                f"ROM (4 modes) vs FE: Delta f over Z = 12..{'40' if quick else '60'} nm, {n}",
                f"the formula's error passes 1 % and 10 % before the orbit is lost, {n}"]
    out.append(f"{_small(quick)[0]} formula error less its large-gap limit vs the exact linear-law error, A = 1 nm")
    if not quick:
        out.append("ROM (4 modes) vs FE near contact (H = 9): Delta f at Z = 11 and 12 nm, A = 10 nm")
    return tuple(out)


def _scan(rom4, a, quick):
    """Z from far to the loss of the orbit, denser near the sample (H = 9)."""
    return rom4.frequency_shift(a + SCAN_GAPS[quick], a, harmonics=9, on_failure="stop")


def run(ctx):
    res = ctx.result
    ROM = ctx.rom_class()
    BeamFE = ctx.fe_class()
    p = paper(ctx, "frequency shift (paper, vdw; c = 0, phi_ac = 0 imposed)")
    Z = _grid(ctx.quick)
    n_el = 8 if ctx.quick else 16
    fe = BeamFE(p, n_elements=n_el)
    rom1, rom4 = ROM(p, n_modes=1), ROM(p, n_modes=4)
    with ctx.timer("FE frequency shifts"):
        rf = fe.frequency_shift(Z, AMPS)
    with ctx.timer("ROM frequency shifts"):
        r1 = rom1.frequency_shift(Z, AMPS)
        r4 = rom4.frequency_shift(Z, AMPS)
    far = Z >= 40e-9
    for j, a in enumerate(AMPS):
        n = f"A = {a * 1e9:.0f} nm"
        with ctx.timer("first-order formula (references)"):
            ref_hz = fm_first_order_shift_hz(p, Z[far], a)[0]
        e = float(np.max(np.abs(ref_hz / rf.delta_f_hz[far, j] - 1)))
        bound = 2e-5 * (a / 1e-9) ** 2
        res.add(at_most(f"FE vs the first-order formula at Z >= 40 nm, {n}", e, bound, basis="independent",
                        source="first-order formula -eta3 / (k1 (g0^2 - A^2)^(3/2)) with the exact beam's k1, "
                               "omega1 and static q0 from the Params fields (verification.references, derivation 6)",
                        note="largest |first order / computed - 1|; the floor that does not fall with the gap is "
                             "the beam's own nonlinearity at amplitude A, ~6e-6 (A / nm)^2 (measured 1.5e-4 at 5 nm, "
                             "5.4e-4 at 10 nm, quick and full); bound 2e-5 (A / nm)^2, 3.4-3.7x that: 5e-4 and 2e-3 (was 2e-3 at both)"))
        d = float(np.max(np.abs(r4.delta_f_hz[:, j] / rf.delta_f_hz[:, j] - 1)))
        res.add(at_most(f"ROM (4 modes) vs FE: Delta f over Z = 12..{Z.max() * 1e9:.0f} nm, {n}", d, 1e-3,
                        basis="cross-model", source=f"FE, {n_el} elements, H = 5",
                        note=f"largest relative difference (measured 2.2e-4); ROM 1 mode: "
                             f"{np.max(np.abs(r1.delta_f_hz[:, j] / rf.delta_f_hz[:, j] - 1)):.2e} (modal truncation)"))
    # the second-order remainder at a small amplitude (the beam's own nonlinearity ~ A^2 is then 7e-6)
    who, Zs = _small(ctx.quick)
    with ctx.timer("FE frequency shifts" if who == "FE" else "ROM frequency shifts"):
        rs = (fe if who == "FE" else rom4).frequency_shift(Zs, 1e-9)
    with ctx.timer("first-order formula (references)"):
        es = fm_first_order_shift_hz(p, Zs, 1e-9)[0] / rs.delta_f_hz[:, 0] - 1
        lin = fm_linear_law_error(p, Zs)
    gap_part, lin_part = es[:-1] - es[-1], lin[:-1] - lin[-1]
    slope = float(np.polyfit(np.log(Zs[:-1]), np.log(np.abs(gap_part)), 1)[0])
    res.add(close(f"{who} formula error less its large-gap limit vs the exact linear-law error, A = 1 nm",
                  float(np.max(np.abs(gap_part / lin_part - 1))), 0.0, atol=0.1, basis="independent",
                  source="the exact linear law: first-order shift -k / (2 k1) of the tip spring k = 2 eta3 / g0^3 "
                         "against the exact frequency of the loaded beam with that spring (characteristic "
                         "equation, all modes; verification.references.fm_linear_law_error)",
                  note=f"largest relative difference at Z = {', '.join(f'{z * 1e9:.0f}' for z in Zs[:-1])} nm "
                       f"(limit from 200 nm: {es[-1]:.2e}); log-log slope of the gap-dependent error {slope:.2f} "
                       "(Z^-3 expected). Measured 0.023-0.037: the orbit's mean shift ~9 (A/g)^2 at 20 nm and, at "
                       "40 nm, the solver's precision on a gap part 1e-5 of the shift; 0.1 is 3x that. The old "
                       "reference k_ts / (4 k1) (one mode) missed the higher modes' second-order term, 13 %, "
                       "and passed at atol 0.25 with 0.16 measured"))
    scans, grads = {}, {}
    for j, a in enumerate(AMPS):
        n = f"A = {a * 1e9:.0f} nm"
        with ctx.timer("ROM near-contact scans"):
            sc = _scan(rom4, a, ctx.quick)
        scans[a] = sc
        cross = {lv: sc.formula_fails_at(lv)[0] for lv in LEVELS}
        lost = sc.Z.min()
        res.add(holds(f"the formula's error passes 1 % and 10 % before the orbit is lost, {n}",
                      all(z is not None for z in cross.values()), basis="consistency",
                      source=f"ROM, 4 modes, H = 9, Z - A from {SCAN_GAPS[ctx.quick][0] * 1e9:.0f} nm down to "
                             f"{SCAN_GAPS[ctx.quick][-1] * 1e9:.1f} nm or the last orbit found",
                      note="; ".join(f"{lv:.0%} at Z = {z * 1e9:.3f} nm (closest gap ~ {(z - a) * 1e9:.2f} nm)"
                                     if z is not None else f"{lv:.0%} not reached" for lv, z in cross.items())
                           + f"; nearest orbit found at Z = {lost * 1e9:.3f} nm, gradient ratio |F'(g_min)| / k1 = "
                             f"{sc.gradient_ratio[0, 0]:.3g} there, error {sc.formula_error[0, 0]:+.3f}"))
        g10 = float(np.interp(cross[0.1], sc.Z, sc.gradient_ratio[:, 0])) if cross[0.1] is not None else None
        grads[a] = g10
        res.text.append(f"{n}: the first-order formula's error passes 1 % at Z = "
                        + ", 10 % at Z = ".join(f"{z * 1e9:.3f} nm" if z is not None else "(not reached)"
                                                for z in cross.values())
                        + f"; the nearest free orbit found is at Z = {lost * 1e9:.3f} nm (min gap "
                          f"{sc.min_gap[0, 0] * 1e9:.3f} nm, |F'| / k1 = {sc.gradient_ratio[0, 0]:.3g} at the closest "
                          f"approach, mean shift {sc.mean_shift[0, 0] * 1e12:.3g} pm).")
    if not ctx.quick:
        with ctx.timer("FE near contact (H = 9)"):
            rn = fe.frequency_shift([11e-9, 12e-9], 10e-9, harmonics=9)
            r4n = rom4.frequency_shift([11e-9, 12e-9], 10e-9, harmonics=9)
        res.add(at_most("ROM (4 modes) vs FE near contact (H = 9): Delta f at Z = 11 and 12 nm, A = 10 nm",
                        float(np.max(np.abs(r4n.delta_f_hz / rn.delta_f_hz - 1))), 1e-3, basis="cross-model",
                        source=f"FE, {n_el} elements, H = 9",
                        note=f"FE Delta f {rn.delta_f_hz[0, 0]:.1f} and {rn.delta_f_hz[1, 0]:.1f} Hz; the formula is "
                             f"off by {rn.formula_error[0, 0]:+.1%} and {rn.formula_error[1, 0]:+.1%} there"))
    # the ROM's linear frequency about the static state against the point-load value k_ts / (2 k1)
    Zl = 200e-9
    lin = []
    for m in (1, 4):
        near, nofar = ROM(p.replace(Z=Zl), n_modes=m), ROM(p.replace(Z=Zl, H=0.0), n_modes=m)
        q0 = near.tip(near.equilibrium().u)
        w0 = float(np.real(nofar.frequencies(1)[0]))
        kts = -2 * p.nondim.eta3 / (Zl / p.L - q0) ** 3
        k1 = (r1 if m == 1 else r4).k1
        lin.append((float(np.real(near.frequencies(1)[0])) / w0 - 1) / (kts / (2 * k1)) - 1)
    res.text.append(f"FE: k1 = {rf.k1_n_per_m:.5g} N/m, f0 = {float(p.to_hz(rf.omega0)):.7g} Hz (rho = {p.rho:g} kg/m^3); "
                    f"ROM 1 mode k1 = {r1.k1_n_per_m:.5g} N/m. At large gaps the ROM's formula error tends to "
                    f"{r1.formula_error[-1, 0]:+.2e} (1 mode) / {r4.formula_error[-1, 0]:+.2e} (4 modes) at 5 nm, "
                    f"the FE's to {rf.formula_error[-1, 0]:+.2e}: the extended-Galerkin lift carries the tip force "
                    f"through Y1 and Y3 (Eq. 27-28), not as a point load, so the ROM's linear frequency shift about "
                    f"the static state at Z = 200 nm differs from the point-load value k_ts / (2 k1) by "
                    f"{lin[0]:+.2e} (1 mode) and {lin[1]:+.2e} (4 modes).")
    gtxt = ", ".join(f"{g:.2g} (A = {a * 1e9:.0f} nm)" for a, g in grads.items() if g is not None)
    res.text.append("Why the formula fails as the gap closes: its error is second order in the force gradient "
                    "(k_ts / (4 k1) for a linear law), and the gradient that matters is the one at the closest "
                    "approach, growing as (Z - q0 - A)^-3; there the orbit is no longer a cosine (more harmonics "
                    "are needed: H = 9 here) and its mean moves towards the sample (the mean shifts above). "
                    f"At the 10 % crossing |F'(g_min)| / k1 is {gtxt}: the formula holds while the gradient at "
                    "the closest approach is of the order of k1, since the force acts over a short arc of the "
                    "orbit only.")
    f_max = float(p.force_to_newtons(p.nondim.eta3 / (p.a0 / p.L) ** 2))
    res.text.append("Stability (Giessibl, Rev. Mod. Phys. 75, 949 (2003): k A > max(-F_ts)): k1 A = "
                    + ", ".join(f"{rf.k1_n_per_m * a * 1e9:.3g} nN (A = {a * 1e9:.0f} nm)" for a in AMPS)
                    + f" against the attraction H R / (6 a0^2) = {f_max * 1e9:.3g} nN at a0 = {p.a0 * 1e9:.3g} nm: "
                      "the condition fails, and the free orbits found end (the balance stops converging, as "
                      "near the separatrix of the attractive well) with the closest gap still above a0 (the "
                      "min gaps above), where the DMT law of presets.tapping is the van der Waals one.")
    res.tables.append({"title": f"Delta f (Hz) against Z, FE ({n_el} elements), ROM and the first-order formula",
                       "columns": ["Z (nm)", "A (nm)", "FE", "ROM 4 modes", "ROM 1 mode", "first order (FE k1)",
                                   "formula error (FE)"],
                       "rows": [[z * 1e9, a * 1e9, rf.delta_f_hz[i, j], r4.delta_f_hz[i, j], r1.delta_f_hz[i, j],
                                 rf.first_order_delta_f_hz[i, j], rf.formula_error[i, j]]
                                for j, a in enumerate(AMPS) for i, z in enumerate(Z)]})
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 3.8))
    for j, a in enumerate(AMPS):
        ln, = ax1.loglog(Z * 1e9, -rf.delta_f_hz[:, j], "o", label=f"FE, A = {a * 1e9:.0f} nm")
        ax1.loglog(Z * 1e9, -r4.delta_f_hz[:, j], "-", color=ln.get_color(), lw=0.8, label="ROM 4 modes")
        ax1.loglog(Z * 1e9, -rf.first_order_delta_f_hz[:, j], "--", color=ln.get_color(), lw=0.8,
                   label="first order")
        sc = scans[a]
        ax2.loglog((sc.Z - a) * 1e9, np.abs(sc.formula_error[:, 0]), "o-", ms=3, label=f"A = {a * 1e9:.0f} nm")
    for lv in LEVELS:
        ax2.axhline(lv, color="0.6", lw=0.6, ls=":")
    ax1.set_xlabel("Z (nm)")
    ax1.set_ylabel("-Δf (Hz)")
    ax1.legend(fontsize=7)
    ax2.set_xlabel("Z - A (nm)")
    ax2.set_ylabel("|first order / computed - 1|")
    ax2.legend(fontsize=7)
    finish(ctx, fig, "frequency-shift", "FM-AFM frequency shift (van der Waals, paper parameters) and the "
                                        "first-order formula's error as the gap closes (ROM 4 modes, H = 9)")
    return res
