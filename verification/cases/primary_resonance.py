"""Base-driven primary resonance in the nonlinear range: a bent peak with two folds, ROM (1, 2, 4
modes) against the FE (16 elements), both formulations (docs/reference.md#base-excitation).

The holder moves as y_b = y_base cos(Omega t) near the first bending frequency omega0, at the
paper's DC voltage (phi_dc = 100 V, phi_ac = 0) with the sample far (Z = 400 nm, so that the
orbits of 50 nm keep a gap of hundreds of nm and the multi-mode ROM's mass matrix stays far from
singular). The paper formulation softens, the variational one hardens (backbone-fe); c and
y_base are chosen per formulation so that the peak (~50 nm) leans by about ten half-widths c/2 and
the frequency response has two folds between ~20 and ~55 nm. Branches by harmonic balance
(H = 3) with pseudo-arclength continuation in Omega (``frequency_response``), folds located by
the branch tracer, stability by Floquet multipliers.

Three things are shown:

* ROM vs FE: fold Omegas and the peak amplitude, and their convergence in the number of modes
  (cross-model: the FE is the full PDE, Eq. 19-20).
* The drive -> 0 limit of Eq. 46 (corrected, docs/reference.md errata): as c and y_base go to zero
  together (the peak amplitude held at ~50 nm), the top of the peak -- the upper fold, where the
  peak and the jump merge as c -> 0 and which the tracer locates exactly -- tends to the backbone
  at its amplitude: the one-mode HB backbone (free undamped orbits), Eq. 39, and, for the main
  curves, the FE backbone.
* The linear limit (y_base = 1e-5 nm): the tip amplitude at the resonance peak against the exact
  base-excited clamped-free beam with the voltage load and the linearised tip spring
  (:func:`verification.references.base_excited_tip`, independent).
"""

from __future__ import annotations

import numpy as np

from ..checks import at_most, close, holds
from ..references import base_excited_tip, groups, lindstedt_backbone, single_mode_coefficients, tip_spring
from ._common import finish, paper

ID = "primary-resonance"
TITLE = "Base-driven primary resonance: bent peak and folds, ROM (1-4 modes) vs FE, drive -> 0 and linear limits"
ORDER = 157
COST = lambda quick: 3.2 if quick else 10.0  # rough run time (s), quick / full: long cases start first (registry.case_cost)
FORMS = ("paper", "variational")
H = 3  # harmonics: the response is dominated by the first; H = 3 carries the cubic's third
Z = 400e-9  # m: the sample far away (gap > 340 nm on every orbit)
#: (c, y_base in m) per formulation: peak ~50 nm, leaning ~10 half-widths c / 2
DRIVE = {"paper": (0.05, 4e-11), "variational": (0.1, 9e-11)}
Y_LIN = 1e-14  # m: the linear limit (tip ~13 pm at the peak; kappa a^2 / (c/2) ~ 1e-8)
N_FE = 16
STEP = dict(ds=0.02, ds_max=0.06)  # arclength steps of the continuation (folds are located by bisection)


def _modes(quick):
    return (1, 2) if quick else (1, 2, 4)


def _series(quick):
    """Factors on (c, y_base) of the drive -> 0 series (the peak amplitude stays ~fixed)."""
    return (1.0, 0.25) if quick else (1.0, 0.5, 0.25)


def _forms(quick):
    return ("paper",) if quick else FORMS


def CHECKS(quick):
    out = []
    top = _modes(quick)[-1]
    for f in FORMS:
        out += [f"bent peak with two folds (ROM {top} modes), {f}",
                (f"n_modes: ROM 1 vs 2 fold Omegas within a half-width, {f}" if quick else
                 f"n_modes convergence: ROM 1 -> {top} fold Omegas approach the FE, {f}"),
                f"linear limit: FE ({N_FE} el.) peak tip amplitude vs the exact base-excited beam, {f}",
                f"linear limit: ROM {top} modes peak tip amplitude vs the exact base-excited beam, {f}",
                f"linear limit: ROM error falls with the number of modes, {f}"]
        if not quick:
            out += [f"FE vs ROM (4 modes): fold Omegas, {f}",
                    f"FE vs ROM (4 modes): peak amplitude, {f}",
                    f"FE upper fold vs FE backbone at its amplitude (within a half-width), {f}"]
    for f in _forms(quick):
        out += [f"drive -> 0: upper-fold-to-backbone distance falls with c (one mode), {f}",
                f"drive -> 0: upper fold vs one-mode HB backbone at the smallest drive, {f}",
                f"drive -> 0: upper fold vs Eq. 39 (corrected) at the smallest drive, {f}"]
    return tuple(out)


def _params(ctx, form, factor=1.0, record=True, **changes):
    c, y = DRIVE[form]
    kw = dict(phi_ac=0.0, Z=Z, c=c * factor, y_base=y * factor)
    kw.update(changes)
    if record:
        return paper(ctx, f"primary resonance, {form} (c = {c * factor:g}, y_base = {y * factor * 1e9:g} nm)", **kw)
    from deafm import presets

    return presets.paper(**kw)


def _range(rom1, A_design, c):
    """Omega range around the bent peak: the Eq. 39 shift at the design amplitude, with margins."""
    om0 = rom1.coefficients.omega0
    s = float(rom1.backbone(A_design / (abs(float(rom1.p[0])) * rom1.params.L))) - om0
    return om0 + min(1.4 * s, 0.0) - 3 * c, om0 + max(1.4 * s, 0.0) + 3 * c


def _peak(br):
    """(Omega, amplitude) of the largest amplitude on the branch: the three points around the largest
    sampled amplitude, quadratics in the scaled arclength for Omega(s) and A(s), A's vertex."""
    A, Om = np.asarray(br.amplitude), np.asarray(br.Omega)
    i = int(np.clip(np.argmax(A), 1, len(A) - 2))
    idx = [i - 1, i, i + 1]
    dO, dA = np.diff(Om[idx]), np.diff(A[idx])
    sO, sA = max(np.ptp(Om), 1e-300), max(np.ptp(A), 1e-300)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(dO / sO, dA / sA))])
    pa, po = np.polyfit(s, A[idx], 2), np.polyfit(s, Om[idx], 2)
    s_star = -pa[1] / (2 * pa[0]) if pa[0] < 0 else s[1]
    s_star = float(np.clip(s_star, s[0], s[-1]))
    return float(np.polyval(po, s_star)), float(np.polyval(pa, s_star))


def _folds(br):
    """The branch's folds sorted by amplitude: [(Omega, amplitude m), ...]."""
    return sorted(((float(b.Omega), float(b.amplitude)) for b in br.bifurcations if b.kind == "fold"),
                  key=lambda x: x[1])


def _hb_backbone(ROM, p, A, n_modes=1, form="paper"):
    from deafm.periodic.backbone import backbone_orbits
    from deafm_rom.periodic import ROMSystem

    free = p.replace(c=0.0, y_base=0.0, phi_ac=0.0)
    w, _ = backbone_orbits(ROMSystem(ROM(free, n_modes=n_modes, formulation=form)),
                           np.atleast_1d(A) / p.L, harmonics=H)
    return w


def _frc(ctx, res, ROM, BeamFE, form, ax, branches):
    """Main curves of one formulation: ROM branches, the FE branch (full), checks, table, plot."""
    quick = ctx.quick
    p = _params(ctx, form)
    c = p.c
    rom1 = ROM(p, 1, form)
    om0 = rom1.coefficients.omega0
    rng = _range(rom1, 50e-9, c)
    out = {}
    for m in _modes(quick):
        with ctx.timer("ROM frequency responses"):
            out[f"ROM {m}"] = ROM(p, m, form).frequency_response(rng, harmonics=H, switch=False, **STEP)
    if not quick:
        with ctx.timer("FE frequency responses"):
            out["FE"] = BeamFE(p, N_FE, form).frequency_response(rng, harmonics=H, switch=False, **STEP)
    branches[form] = out
    info = {k: dict(folds=_folds(b), peak=_peak(b), end=b.end_reason, n=len(b)) for k, b in out.items()}
    top = f"ROM {_modes(quick)[-1]}"
    ft = info[top]["folds"]
    two = len(ft) == 2 and all(15e-9 <= a <= 60e-9 for _, a in ft) and info[top]["end"] == "range done"
    res.add(holds(f"bent peak with two folds ({top} modes), {form}", bool(two), basis="consistency",
                  source="the branch tracer's fold detection (a sign change of dOmega/ds)",
                  note=f"folds at " + ", ".join(f"Omega - omega0 = {o - om0:+.4f}, {a * 1e9:.2f} nm" for o, a in ft)
                       + f"; half-width c/2 = {c / 2:g}; the design asks for two folds in ~20-60 nm"))
    # n_modes convergence: the fold Omegas of ROM m against the finest available (FE in full)
    ref = info["FE" if "FE" in info else top]["folds"]

    def fold_err(k):
        f = info[k]["folds"]
        return max(abs(a[0] - b[0]) for a, b in zip(f, ref)) if len(f) == len(ref) == 2 else float("nan")

    errs = {m: fold_err(f"ROM {m}") for m in _modes(quick)}
    seq = [errs[m] for m in _modes(quick)]
    detail = ("largest |Omega_fold(ROM m) - Omega_fold(" + ("FE" if not quick else top) + ")|: "
              + ", ".join(f"{m} mode(s): {e:.2e}" for m, e in errs.items()) + f"; half-width c/2 = {c / 2:g}")
    if quick:
        res.add(at_most(f"n_modes: ROM 1 vs 2 fold Omegas within a half-width, {form}", errs[1] / (c / 2), 1.0,
                        basis="consistency", source="the 2-mode ROM's folds",
                        note=detail + " (the full run compares 1, 2 and 4 modes with the FE)"))
    else:
        res.add(holds(f"n_modes convergence: ROM 1 -> {_modes(quick)[-1]} fold Omegas approach the FE, {form}",
                      bool(np.all(np.isfinite(seq)) and all(a > b for a, b in zip(seq, seq[1:]))),
                      basis="cross-model", source=f"FE ({N_FE} elements) folds", note=detail))
    if not quick:
        ff, fr = info["FE"]["folds"], info["ROM 4"]["folds"]
        d = fold_err("ROM 4") / (c / 2)
        res.add(at_most(f"FE vs ROM (4 modes): fold Omegas, {form}", d, 0.02, basis="cross-model",
                        source=f"FE ({N_FE} elements, the full PDE) frequency response",
                        note="largest fold-Omega difference in half-widths c/2 (FE: "
                             + ", ".join(f"{o - om0:+.5f}" for o, _ in ff) + "; ROM 4: "
                             + ", ".join(f"{o - om0:+.5f}" for o, _ in fr) + "); 0.02 bounds the 4-mode truncation "
                             "(the 2-mode ROM is off by ~0.05 half-width, the 1-mode by 0.2-0.4)"))
        pf, pr = info["FE"]["folds"][-1][1], info["ROM 4"]["folds"][-1][1]
        res.add(close(f"FE vs ROM (4 modes): peak amplitude, {form}", pr, pf, rtol=2e-4, basis="cross-model",
                      units="m", source=f"FE ({N_FE} elements) frequency response: the amplitude at the upper fold",
                      note="the top of the bent peak is taken at the upper fold, which the tracer locates exactly "
                           "(the largest sampled amplitude is within ~1e-3 of it, a sampling error); the peak is set "
                           "by damping and drive (~ y_base T(omega0)), which the 4-mode truncation changes at the "
                           "level of the linear transmissibility error (4.5e-5 paper, 1.0e-4 variational); measured "
                           "4.6e-5 (paper), 5.4e-5 (variational), bound 2e-4 (was 5e-4)"))
        Om_fe, A_fe = info["FE"]["folds"][-1]
        with ctx.timer("FE backbone"):
            w_bb = float(BeamFE(p, N_FE, form).backbone(np.array([A_fe]), harmonics=H)[0])
        res.add(at_most(f"FE upper fold vs FE backbone at its amplitude (within a half-width), {form}",
                        abs(Om_fe - w_bb) / (c / 2), 0.2, basis="cross-model",
                        source="FE backbone (free undamped orbits, BeamFE.backbone) at the FE upper fold amplitude",
                        note=f"Omega_fold - omega_bb = {Om_fe - w_bb:+.3e} against the lean "
                             f"{Om_fe - om0:+.4f} (first-order multiple scales puts the peak on the backbone and the "
                             "upper fold next to it; the offset falls as c^2, see the drive -> 0 series); the lean is ~10 "
                             "half-widths, so a curve not bending along the backbone fails this; measured 0.055 "
                             "(paper), 0.041 (variational) half-widths, bound 0.2 (was 1.0)"))
        info["FE"]["backbone"] = w_bb
    rows = []
    for k, v in info.items():
        f = v["folds"]
        rows.append([f"FE {N_FE} el." if k == "FE" else f"{k} modes", len(f)]
                    + [x for o, a in f[:2] for x in (o - om0, a * 1e9)] + [v["peak"][0] - om0, v["peak"][1] * 1e9, v["n"]])
    res.tables.append({"title": f"Folds and peak, {form} (c = {c:g}, y_base = {p.y_base * 1e9:g} nm, omega0 = {om0:.6g})",
                       "columns": ["model", "folds", "fold 1 Omega - omega0", "fold 1 amplitude (nm)",
                                   "fold 2 Omega - omega0", "fold 2 amplitude (nm)", "largest sampled: Omega - omega0",
                                   "largest sampled amplitude (nm)", "points"], "rows": rows})
    for k, b in out.items():
        b.plot(ax, label=(f"FE {N_FE} el." if k == "FE" else k + " mode(s)"), lw=1.0)
    ax.axvline(om0, color="0.7", lw=0.6)
    ax.set_xlabel("Omega (nondimensional, Eq. 41)")
    ax.set_ylabel("tip amplitude (nm)")
    ax.set_title(f"{form} BC: c = {c:g}, y_base = {p.y_base * 1e9:g} nm (solid stable, dashed unstable)", fontsize=8)
    ax.legend(fontsize=7)
    return info, om0


def _drive_to_zero(ctx, res, ROM, form, ax, first=None):
    """The one-mode response at c, y_base scaled down together (peak amplitude ~fixed): its upper
    fold -- the top of the bent peak, where a sweep jumps -- against the backbone at the fold's
    amplitude. ``first``: the branch at factor 1 if already computed (the main curves' one-mode)."""
    rows, dist, dist39 = [], [], []
    for fac in _series(ctx.quick):
        p = _params(ctx, form, fac, record=False)
        rom1 = ROM(p, 1, form)
        if fac == 1.0 and first is not None:
            br = first
        else:
            with ctx.timer("ROM frequency responses (drive -> 0)"):
                br = rom1.frequency_response(_range(rom1, 50e-9, p.c), harmonics=H, switch=False, **STEP)
        folds = _folds(br)
        if not folds:
            raise RuntimeError(f"no fold on the one-mode response at c = {p.c!r}, y_base = {p.y_base!r} m "
                               f"({form}): the series needs the bent peak ({br.end_reason})")
        Om_pk, A_pk = folds[-1]
        with ctx.timer("ROM HB backbone"):
            w_hb = float(_hb_backbone(ROM, p, A_pk, 1, form)[0])
        # Eq. 39 with our own quadrature's omega0, alpha_q, alpha_c and phi_1(1) (not ROM.backbone)
        own = single_mode_coefficients(p, form)
        w39 = float(lindstedt_backbone(own["omega0"], own["alpha_q"], own["alpha_c"],
                                       A_pk / (abs(own["phi_tip"]) * p.L)))
        dist.append(Om_pk - w_hb)
        dist39.append(Om_pk - w39)
        Om_s, A_s = _peak(br)
        rows.append([p.c, p.y_base * 1e9, A_pk * 1e9, Om_pk - rom1.coefficients.omega0, Om_pk - w_hb, Om_pk - w39,
                     (Om_pk - w_hb) / (p.c / 2), A_s * 1e9, Om_s - Om_pk])
    cs = np.array([r[0] for r in rows])
    d = np.abs(dist)
    order = float(np.polyfit(np.log(cs), np.log(d), 1)[0]) if np.all(d > 0) else float("nan")
    res.add(holds(f"drive -> 0: upper-fold-to-backbone distance falls with c (one mode), {form}",
                  bool(np.all(np.diff(d) < 0)), basis="consistency",
                  source="first-order multiple scales (Eq. 46 corrected): as c -> 0 the peak and the upper fold merge on the backbone",
                  note="|Omega_fold - omega_HB backbone(A_fold)| at c = " + ", ".join(f"{x:g}" for x in cs) + ": "
                       + ", ".join(f"{x:.2e}" for x in d) + f"; observed order in c: {order:.2f}"))
    c_min = float(cs[-1])
    res.add(at_most(f"drive -> 0: upper fold vs one-mode HB backbone at the smallest drive, {form}",
                    float(d[-1]) / (c_min / 2), 0.05, basis="cross-model",
                    source="one-mode HB backbone (free undamped orbits, backbone_orbits) at the fold amplitude",
                    note=f"in half-widths c/2 at c = {c_min:g}; Eq. 46: the upper fold sits O(c^2) (relative to the "
                         "lean) off the backbone, a vanishing fraction of the half-width"))
    lean = abs(rows[-1][3])
    res.add(at_most(f"drive -> 0: upper fold vs Eq. 39 (corrected) at the smallest drive, {form}",
                    abs(dist39[-1]) / lean, 0.02, basis="independent",
                    source="Eq. 39 / the backbone of Eq. 46 (corrected: alpha_c in kappa) with omega0, alpha_q, "
                           "alpha_c of our own quadrature (verification.references.single_mode_coefficients)",
                    note=f"relative to the lean Omega_fold - omega0 = {rows[-1][3]:+.4f}: Eq. 39 is the O(a^2) "
                         "term of the backbone; at ~50 nm the O(a^4) terms and the amplitude definitions (first-"
                         "harmonic modal a vs half peak-to-peak tip) leave ~1% (Omega_fold - omega_39 = "
                         + ", ".join(f"{x:+.2e}" for x in dist39) + ")"))
    res.tables.append({"title": f"Drive -> 0 (one mode, {form}): c and y_base scaled together",
                       "columns": ["c", "y_base (nm)", "upper fold amplitude (nm)", "fold Omega - omega0",
                                   "fold - HB backbone", "fold - Eq. 39", "(fold - HB backbone) / (c/2)",
                                   "sampled peak amplitude (nm)", "sampled peak Omega - fold Omega"],
                       "rows": rows})
    ax.loglog(cs, d, "o-", label=f"|upper fold - HB backbone|, {form}")
    ax.loglog(cs, np.abs(dist39), "s--", label=f"|upper fold - Eq. 39|, {form}")
    return order, d


def _linear_limit(ctx, res, ROM, BeamFE, form):
    from scipy.optimize import minimize_scalar

    p = _params(ctx, form, y_base=Y_LIN, record=False)
    # the loads from the Params fields (verification.references.groups), not from deafm's nondim
    G = groups(p)
    P, k = G.beta2 * G.V_DC, tip_spring(G.eta3, G.Z)
    om0 = single_mode_coefficients(p, form)["omega0"]  # where to search for the exact peak
    T = lambda Om: abs(base_excited_tip(Om, P, G.eta, G.c, k, form))
    grid = om0 + np.linspace(-0.5, 0.5, 1001)
    j = int(np.argmax([T(x) for x in grid]))
    r = minimize_scalar(lambda Om: -T(Om), bracket=(grid[j - 1], grid[j], grid[j + 1]), tol=1e-10)
    Om, Tpk = float(r.x), float(-r.fun)
    pa = p.replace(Omega=Om)
    # tol: Newton's update is scaled by max |x| (the static state); at the undamped-like peak the
    # HB Jacobian is ill-conditioned (c = 0.05) and the update's round-off floor is ~4e-11 with the
    # oldest supported numpy/scipy (measured in the floors environment; 1e-11 is met with newer
    # ones). 1e-9 still leaves the first harmonic converged far below the 1e-6 being checked.
    with ctx.timer("linear limit (FE, ROM orbits)"):
        fe = abs(BeamFE(pa, N_FE, form).periodic_orbit(Om, harmonics=H, tol=1e-9).harmonics[1]) / Y_LIN
        rom = {m: abs(ROM(pa, m, form).periodic_orbit(Om, harmonics=H, tol=1e-9).harmonics[1]) / Y_LIN
               for m in _modes(ctx.quick)}
    res.add(close(f"linear limit: FE ({N_FE} el.) peak tip amplitude vs the exact base-excited beam, {form}",
                  fe, Tpk, rtol=1e-6, basis="independent",
                  source="closed-form transmissibility of the clamped-free beam with the voltage load and the "
                         "linearised tip spring (verification.references.base_excited_tip)",
                  note=f"at the exact peak Omega = {Om:.8g} (T = {Tpk:.6g}); Hermite elements converge as h^4 "
                       "(tests/fe/test_base_dmt.py); the static deflection (~3 pm) is outside the linearisation"))
    top = _modes(ctx.quick)[-1]
    e = {m: abs(v / Tpk - 1) for m, v in rom.items()}
    res.add(close(f"linear limit: ROM {top} modes peak tip amplitude vs the exact base-excited beam, {form}",
                  rom[top], Tpk, rtol=4e-4 if top == 4 else 5e-3, basis="independent",
                  source="closed-form transmissibility (verification.references.base_excited_tip)",
                  note="modal truncation: a frequency error d omega moves a resonance of half-width c/2 by "
                       "(d omega / (c/2))^2 / 2 in amplitude; measured " + ", ".join(f"{m}: {x:.2e}" for m, x in e.items())
                       + "; bounds 4x the measured (2 modes 1.2e-3, was 2e-2; 4 modes 1.0e-4, was 5e-4)"))
    seq = [e[m] for m in _modes(ctx.quick)]
    res.add(holds(f"linear limit: ROM error falls with the number of modes, {form}",
                  all(a > b for a, b in zip(seq, seq[1:])), basis="consistency",
                  source="the extended-Galerkin ROM converges to the beam as modes are added",
                  note=", ".join(f"{m} mode(s): {x:.2e}" for m, x in e.items())))
    res.tables.append({"title": f"Linear limit (y_base = {Y_LIN * 1e9:g} nm), {form}: tip amplitude / y_base at the exact peak",
                       "columns": ["model", "|W(1)| / y_base", "relative error"],
                       "rows": [["exact beam", Tpk, 0.0], [f"FE {N_FE} el.", fe, fe / Tpk - 1]]
                       + [[f"ROM {m} mode(s)", v, v / Tpk - 1] for m, v in rom.items()]})
    return e, fe / Tpk - 1


def run(ctx):
    import matplotlib.pyplot as plt

    res = ctx.result
    ROM, BeamFE = ctx.rom_class(), ctx.fe_class()
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    branches = {}
    for ax, form in zip(axes[:2], FORMS):
        info, om0 = _frc(ctx, res, ROM, BeamFE, form, ax, branches)
        top = "FE" if "FE" in info else f"ROM {_modes(ctx.quick)[-1]}"
        f = info[top]["folds"]
        res.text.append(f"{form}: omega0 = {om0:.6g}; {top}: folds at Omega - omega0 = "
                        + ", ".join(f"{o - om0:+.5f} ({a * 1e9:.3f} nm)" for o, a in f)
                        + f"; largest sampled amplitude {info[top]['peak'][1] * 1e9:.3f} nm at {info[top]['peak'][0] - om0:+.5f}"
                        + (f"; FE backbone at the upper fold amplitude {info['FE']['backbone'] - om0:+.5f}" if "FE" in info else ""))
    for form in _forms(ctx.quick):
        order, d = _drive_to_zero(ctx, res, ROM, form, axes[2], branches[form]["ROM 1"])
        res.text.append(f"drive -> 0 ({form}, one mode): |upper fold - HB backbone| = " + ", ".join(f"{x:.2e}" for x in d)
                        + f", falling as c^{order:.2f}")
    for form in FORMS:
        e, efe = _linear_limit(ctx, res, ROM, BeamFE, form)
        res.text.append(f"linear limit ({form}): FE {efe:+.2e}; ROM " + ", ".join(f"{m}: {x:.2e}" for m, x in e.items()))
    axes[2].set_xlabel("c (y_base scaled with it)")
    axes[2].set_ylabel("|Omega_fold - omega_backbone(A_fold)|")
    axes[2].set_title("drive -> 0: the top of the peak (upper fold) tends to the backbone", fontsize=8)
    axes[2].legend(fontsize=6, loc="lower right")
    res.text.append("Parameters: paper(), phi_ac = 0, Z = 400 nm; paper BC c = 0.05, y_base = 0.04 nm; "
                    "variational c = 0.1, y_base = 0.09 nm; HB with H = 3.")
    finish(ctx, fig, "frc", "Base-driven primary resonance: ROM and FE frequency responses; the drive -> 0 limit")
    return res
