"""Stability flags and bifurcation labels against criteria of their own
(:mod:`verification.references_labels`), and every label's index against the point it names.

What the report draws carries ``stable`` arrays and fold / period-doubling / branch-point /
Neimark-Sacker labels: the static curves (fig12, static-dmt: ``StaticCurve.stable``, ``folds``,
``info['fold_kinds']``), the Eq. 46 curves (fig06-09: ``FrequencyResponse.stable`` and its jumps)
and the HB branches (primary-resonance, parametric-resonance, periodic-solvers: ``Branch.stable``
and ``Branch.bifurcations``), and the stability chart's ``unstable`` and boundary kinds. Each is
checked here against a criterion that does not use the code's stability logic, and every label's
index i must bracket the point it names: the flag (or the number of multipliers outside the unit
circle) changes between points i and i + 1, and the located point lies between them in the
continuation parameter (a fold: beyond both, where the parameter turns).

Bases (the rule: independent only if the reference would not move when any single function in
``src/`` were wrong):

* independent -- the exact beam's closed form (dZ/dD > 0 with the tip law written from Eq. 17 and
  the DMT law from Params fields) applied at the curve's gaps; Eq. 46's slow flow and vertical
  tangents derived here, on coefficients chosen here; Eq. 45 with coefficients chosen here
  (:class:`~verification.references_labels.Eq45System`) traced by the engine (HB, Hill,
  continuation, bifurcation location, branch switching, the stability chart), against shooting of
  Eq. 45 by our own Runge-Kutta integration with the variational equations;
* cross-model -- a separate stability test fed the model's residual: the finite-difference tangent
  of a ROM's static residual, the finite-difference monodromy along a ROM's HB orbit (the model's
  residual, differenced, and RK4: another Floquet solver than Hill's method); the Eq. 46 curves of
  fig06-09, whose coefficients are the ROM's;
* consistency -- the slope criterion on a curve's own points (the flag changes where Z turns).
"""

from __future__ import annotations

import numpy as np

from deafm import presets

from .. import references_labels as RL
from ..checks import at_most, close, holds
from ._common import finish

ID = "stability-labels"
TITLE = "Stability flags and bifurcation labels vs independent criteria; label indices bracket their points"
ORDER = 158
# rough run time (s): quick 1.2-1.3 s of CPU (measured under load, imports excluded), full ~40
COST = lambda quick: 1.5 if quick else 40.0

# -- Eq. 45 systems chosen here (nondimensional, omega0 = 1) ------------------------------------
#: primary resonance: hardening cubic, the peak (~0.7) leaning ~5 half-widths: two folds
EQ45_PRIMARY = dict(omega0=1.0, C=0.04, alpha_q=0.0, alpha_c=0.5, F1=0.03, F23=0.0)
PRIMARY_RANGE = (0.8, 1.4)
#: principal parametric tongue: depth F23 = 0.3 against the damped threshold 2 C omega0 = 0.08,
#: a quadratic term so that the period-doubled branch is not symmetric
EQ45_PARAMETRIC = dict(omega0=1.0, C=0.04, alpha_q=0.1, alpha_c=0.5, F1=0.0, F23=0.3)
PARAMETRIC_RANGE = (1.75, 2.25)
#: Eq. 46 with jumps both corrected and as printed (kappa a_max^2 / mu = 35 and 2.9; jumps need ~0.8)
EQ46 = dict(omega0=1.0, alpha_q=0.3, alpha_c=0.4, C=0.04, F1=0.1)
NEAR = 1e-4  # relative offset in Omega of the orbits either side of a period doubling
HB_H = 7  # harmonics of the Eq. 45 branches (the 7th harmonic of a 0.7 orbit is ~1e-7 of it)
RK4_STEPS = 400  # per forcing period: our shooting's multipliers to ~6e-7 (measured vs 800 steps)
#: a point whose reference |mu|max lies within this of 1 is too near a crossing to judge
MU_MARGIN = 3e-6
MARGIN_NOTE = ("points with ||mu|max - 1| < 3e-6 (5x our RK4's multiplier error, 6e-7 at 400 steps per period) "
               "are not judged")


def _static_names(quick):
    out = ["exact beam, DMT (ROM 4 modes): stability flags vs closed form dZ/dD > 0, away from the fold",
           "exact beam, DMT (ROM 4 modes): pull-off index on the contact onset D = a0, flags either side",
           "exact beam, DMT (ROM 4 modes): jump-in fold index brackets the turn of Z and the closed-form D*",
           "exact beam, DMT (ROM 4 modes): stability flags vs FD tangent of the static residual",
           "exact beam, DMT (ROM 4 modes): fold index brackets the sign change of the FD tangent"]
    if not quick:
        out += ["exact beam, DMT (FE 4 el.): stability flags vs closed form dZ/dD > 0",
                "exact beam, DMT (FE 4 el.): jump-in fold index brackets the closed-form D*",
                "exact beam, DMT (FE 4 el.): pull-off index on the contact onset D = a0, flags either side",
                "ref42 (FE 8 el.): stability flags vs closed form dZ/dD > 0",
                "ref42 (FE 8 el.): fold index brackets the closed-form D*"]
        for n in (1, 2, 4):
            out += [f"ref42 (ROM {n} mode(s)): stability flags vs FD tangent of the static residual",
                    f"ref42 (ROM {n} mode(s)): fold index brackets the turn of Z and the FD tangent's sign change"]
        out += ["paper lever, DMT (ROM 4 modes): stability flags vs FD tangent of the static residual",
                "paper lever, DMT (ROM 4 modes): fold indices bracket the turns of Z",
                "paper lever, DMT (FE 16 el.): stability flags vs the slope of its own curve",
                "paper lever, DMT (FE 16 el.): fold indices bracket the turns of Z"]
    return out


def _eq46_names(quick):
    out = []
    for v in ("corrected", "as printed"):
        out += [f"Eq. 46 ({v}): sigma(a) vs the closed form",
                f"Eq. 46 ({v}): stability flags vs the slow flow (det > 0, trace <= 0)",
                f"Eq. 46 ({v}): jump points vs the vertical tangents",
                f"Eq. 46 ({v}): each jump brackets a flag change on its branch"]
    if not quick:
        out += ["Eq. 46 curves of fig06-09 (ROM coefficients): stability flags vs the slow flow"]
    return out


def _hb_names(quick):
    out = ["Eq. 45 primary resonance (HB): stability flags vs shooting multipliers",
           "Eq. 45 primary resonance (HB): fold indices bracket a +1 crossing and a turn in Omega",
           "Eq. 45 parametric (HB): stability flags vs shooting, trivial and period-doubled branches",
           "Eq. 45 parametric (HB): period-doubling indices bracket a -1 crossing",
           "Eq. 45 parametric (HB): located period doublings vs |mu| = 1 by shooting there",
           "Eq. 45 parametric (HB): flags of orbits just either side of each period doubling vs shooting",
           "Eq. 45 stability chart: unstable cells vs shooting multipliers",
           "Eq. 45 stability chart: boundary kinds and locations vs shooting multipliers"]
    if not quick:
        for label in _ROM_BRANCHES:
            out += [f"{label}: stability flags vs FD monodromy",
                    f"{label}: label indices bracket crossings of the FD monodromy"]
    return out


#: ROM HB branch sets of the full variant: what primary-resonance, parametric-resonance and
#: periodic-solvers draw (one mode; their multi-mode and FE branches cost minutes here)
_ROM_BRANCHES = ("ROM primary resonance (1 mode, paper)", "ROM primary resonance (1 mode, variational)",
                 "ROM parametric tongue (1 mode, paper) with its period-doubled branch",
                 "ROM parametric tongue (1 mode, variational) with its period-doubled branch",
                 "ROM periodic-solvers branch (1 mode, variational, c = 1, 40 V)")


def CHECKS(quick):
    return tuple(_static_names(quick) + _eq46_names(quick) + _hb_names(quick))


# ================================================================================================
# static curves

def exact_beam():
    """The static-dmt exact beam: the paper's lever without stretching or voltage, DMT, E* = 1 GPa."""
    return presets.paper(stretching=False, phi_dc=0.0, phi_ac=0.0, force_law="dmt", E_star=1e9, Z=60e-9)


def _fold_bracket(sc, i, D_ref=None):
    """Problems with the smooth fold in the interval (i, i+1) of static curve ``sc`` (empty if it
    brackets): Z turns between i and i+1, the located Z lies beyond both neighbours', the flag
    changes, and (``D_ref``) the closed-form gap lies between the neighbours' gaps."""
    Z, D, st = sc.Z, sc.delta, sc.stable
    if not 0 <= i < len(Z) - 1:
        return [f"fold interval {i} outside the curve (the located fold lies between no two points)"]
    zf = [z for (z, d), k in zip(sc.folds, sc.info["fold_kinds"]) if k != "kink"
          and min(D[i], D[i + 1]) <= d <= max(D[i], D[i + 1])][0]
    bad = []
    if RL.turns_between(Z, i) is False:
        bad.append(f"Z does not turn between {i} and {i + 1}")
    if min(Z[i], Z[i + 1]) < zf < max(Z[i], Z[i + 1]):
        bad.append(f"fold Z = {zf:.6g} between the neighbours' Z (not a turn)")
    if st[i] == st[i + 1]:
        bad.append(f"flag does not change between {i} and {i + 1}")
    if D_ref is not None and not min(D[i], D[i + 1]) <= D_ref <= max(D[i], D[i + 1]):
        bad.append(f"closed-form D* = {D_ref:.6g} not between D[{i}], D[{i + 1}] = {D[i]:.6g}, {D[i + 1]:.6g}")
    return bad


def _fold_indices(sc):
    """Branch positions of the folds of a StaticCurve, which does not return the tracer's
    FoldPoint.index: a kink fold's is its kink point (``info['kinks']``, the one on its gap); a
    smooth fold's the interval (i, i+1) whose gaps enclose its located gap (-1 if none or more
    than one does -- each fails the bracket checks)."""
    D = sc.delta
    kinks = [k["index"] for k in sc.info.get("kinks", [])]
    out = []
    for (zf, df), kind in zip(sc.folds, sc.info["fold_kinds"]):
        if kind == "kink":
            out.append(min(kinks, key=lambda j: abs(D[j] - df)) if kinks else -1)
        else:
            cand = [i for i in range(len(D) - 1) if min(D[i], D[i + 1]) <= df <= max(D[i], D[i + 1])]
            out.append(cand[0] if len(cand) == 1 else -1)
    return out


def _kink_bracket(sc, k, a0):
    """The pull-off at the kink point k: D[k] = a0, the neighbours on either side of a0, Z turns
    at k, free side unstable and contact side stable."""
    D, Z, st = sc.delta, sc.Z, sc.stable
    bad = []
    if not 0 < k < len(D) - 1:
        return [f"kink index {k} not interior"]
    if abs(D[k] / a0 - 1) > 1e-9:
        bad.append(f"D[{k}] = {D[k]:.9g} is not a0 = {a0:.9g}")
    if not D[k - 1] > a0 > D[k + 1]:
        bad.append(f"neighbours D = {D[k - 1]:.6g}, {D[k + 1]:.6g} not either side of a0")
    if not (Z[k] - Z[k - 1]) * (Z[k + 1] - Z[k]) < 0:
        bad.append("Z does not turn at the kink")
    if st[k - 1] or not st[k + 1]:
        bad.append(f"flags either side {bool(st[k - 1])}, {bool(st[k + 1])}: want unstable (free) then stable (contact)")
    return bad


def _closed_form_flags(p, sc, exclude):
    """(wrong, judged): the curve's flags against sign(dZ/dD) of the closed form at its gaps, the
    points where ``exclude`` is True left out."""
    slope = RL.exact_dZdD(p, sc.delta)
    keep = ~exclude & (np.abs(slope) > 1e-6)
    return int(np.sum(sc.stable[keep] != (slope[keep] > 0))), int(np.sum(keep))


def _rom_fd(rom, sc, L):
    """(stable, margin) per point from our FD tangent of the ROM's static residual at its W."""
    W = sc.info["W"]
    out = [RL.fd_stable(RL.fd_jacobian(lambda u, z=z: rom.static_residual(u, Z=z)[0], w))
           for w, z in zip(W, sc.Z / L)]
    return np.array([o[0] for o in out]), np.array([o[1] for o in out])


def _fd_fold_bracket(fd_st, fd_m, i):
    """Problems with a fold at i against the FD tangent: its smallest eigenvalue's sign changes
    between i and i+1 (judged only where both margins are clear of 0)."""
    if not 0 <= i < len(fd_st) - 1:
        return [f"index {i} outside"]
    if fd_st[i] == fd_st[i + 1]:
        return [f"FD tangent stability does not change between {i} and {i + 1} (margins {fd_m[i]:.2e}, {fd_m[i + 1]:.2e})"]
    return []


def _static_quick(ctx, res, figs):
    p = exact_beam()
    ctx.record_params("exact beam (paper lever, no stretching, no voltage, DMT E* = 1 GPa)", p)
    L = p.L
    rom = ctx.rom_class()(p, n_modes=4)
    with ctx.timer("static curves"):
        # the step (ds, ds_max) of a coarse trace: 114 points instead of 130 at the defaults; the
        # folds and the kink are located on the curve whatever the step
        sc = rom.static_curve(np.array([0.5e-9, 60e-9]), ds=0.05, ds_max=0.3)
    Ds = RL.exact_fold_gap(p)
    # the 4-mode ROM's fold sits 5.5e-5 (relative) from the closed form's D*: between the two the
    # ROM's and the exact beam's flags differ; points within 3e-4 of D* (5.5x that) and the kink
    # point are not judged
    near = (np.abs(sc.delta / Ds - 1) < 3e-4) | (np.abs(sc.delta / p.a0 - 1) < 1e-9)
    wrong, judged = _closed_form_flags(p, sc, near)
    kinds = sc.info["fold_kinds"]
    idx = _fold_indices(sc)
    kbad = [m for i, k in zip(idx, kinds) if k == "kink" for m in _kink_bracket(sc, i, p.a0)]
    smooth = [i for i, k in zip(idx, kinds) if k != "kink"]
    fbad = [m for i in smooth for m in _fold_bracket(sc, i, Ds)]
    turns_ok, turns_note = _turn_labels(sc, p.a0)  # and no turn of Z without its label
    with ctx.timer("FD tangents (ours)"):
        fd_st, fd_m = _rom_fd(rom, sc, L)
    clear = (np.abs(fd_m) > 1e-8) & ~(np.abs(sc.delta / p.a0 - 1) < 1e-9)
    fd_wrong = int(np.sum(fd_st[clear] != sc.stable[clear]))
    fdb = [m for i in smooth for m in _fd_fold_bracket(fd_st, fd_m, i)]
    n = _static_names(True)
    res.add(
        close(n[0], wrong, 0, atol=0, basis="independent",
              source="closed form: stable iff dZ/dD = 1 + F'(D) / k > 0 (references_labels, 1.; our vdW/DMT law)",
              note=f"{judged} of {len(sc.Z)} points judged; within 3e-4 of D* (the 4-mode fold is 5.5e-5 off) "
                   "and at the kink point not judged; qualitative, must be exact"),
        holds(n[1], len([k for k in kinds if k == "kink"]) == 1 and not kbad, basis="independent",
              source="closed form: the pull-off is the contact onset D = a0 (F' jumps to 0 there)",
              note="; ".join(kbad) or f"kink point {idx[kinds.index('kink')] if 'kink' in kinds else None} on a0 to 1e-9"),
        holds(n[2], len(smooth) == 1 and not fbad and turns_ok, basis="independent",
              source="closed form D* = (H R / (3 k))^(1/3) and the curve's turns of Z",
              note="; ".join(fbad) or (f"fold index {smooth}: D* = {Ds:.6g} m between its neighbours, Z turns, flag "
                                       f"changes; {turns_note}")),
        close(n[3], fd_wrong, 0, atol=0, basis="cross-model",
              source="our central-difference tangent of ROM.static_residual (not its Jacobian), eigenvalues",
              note=f"{int(np.sum(clear))} of {len(sc.Z)} points judged (smallest Re(eig) / max|eig| beyond 1e-8, "
                   "kink point left out); the ROM's residual is shared, so cross-model"),
        holds(n[4], len(smooth) == 1 and not fdb, basis="cross-model",
              source="sign change of our FD tangent's smallest eigenvalue", note="; ".join(fdb) or "brackets"),
    )
    figs["exact beam, DMT (ROM 4 modes)"] = sc
    return sc


def _static_full(ctx, res, figs):
    n = _static_names(False)
    BeamFE, ROM = ctx.fe_class(), ctx.rom_class()
    # -- FE exact beam, DMT
    p = exact_beam()
    with ctx.timer("static curves"):
        sc = BeamFE(p, n_elements=4).static_curve(np.array([0.5e-9, 60e-9]))
    idx = _fold_indices(sc)
    kinds = sc.info["fold_kinds"]
    Ds = RL.exact_fold_gap(p)
    wrong, judged = _closed_form_flags(p, sc, np.abs(sc.delta / p.a0 - 1) < 1e-9)
    smooth = [i for i, k in zip(idx, kinds) if k != "kink"]
    fbad = [m for i in smooth for m in _fold_bracket(sc, i, Ds)]
    kbad = [m for i, k in zip(idx, kinds) if k == "kink" for m in _kink_bracket(sc, i, p.a0)]
    res.add(close(n[5], wrong, 0, atol=0, basis="independent", source="closed form dZ/dD > 0 (our law)",
                  note=f"{judged} of {len(sc.Z)} points judged (the kink point and |dZ/dD| < 1e-6 left out); "
                       "Hermite cubics are exact for a tip load: must be exact"),
            holds(n[6], len(smooth) == 1 and not fbad, basis="independent", source="closed form D*",
                  note="; ".join(fbad) or f"fold index {smooth} brackets D* = {Ds:.6g} m"),
            holds(n[7], kinds.count("kink") == 1 and not kbad, basis="independent", source="closed form: D = a0",
                  note="; ".join(kbad) or "on a0, unstable then stable"))
    figs["exact beam, DMT (FE 4 el.)"] = sc
    # -- FE ref42
    p = presets.ref42()
    ctx.record_params("ref42", p)
    Ds = RL.exact_fold_gap(p)
    Zr = np.array([0.8 * float(RL.exact_Z(p, Ds)), 10e-9])
    with ctx.timer("static curves"):
        sc = BeamFE(p, n_elements=8).static_curve(Zr)
    idx = _fold_indices(sc)
    wrong, judged = _closed_form_flags(p, sc, np.zeros(len(sc.Z), bool))
    fbad = [m for i in idx for m in _fold_bracket(sc, i, Ds)]
    res.add(close(n[8], wrong, 0, atol=0, basis="independent", source="closed form dZ/dD > 0 (our vdW law)",
                  note=f"{judged} of {len(sc.Z)} points judged; must be exact"),
            holds(n[9], len(idx) == 1 and not fbad, basis="independent", source="closed form D*",
                  note="; ".join(fbad) or f"fold index {idx} brackets D* = {Ds:.6g} m"))
    figs["ref42 (FE 8 el.)"] = sc
    k = 10
    for m in (1, 2, 4):
        rom = ROM(p, n_modes=m)
        with ctx.timer("static curves"):
            sc = rom.static_curve(Zr)
        idx = _fold_indices(sc)
        with ctx.timer("FD tangents (ours)"):
            fd_st, fd_m = _rom_fd(rom, sc, p.L)
        clear = np.abs(fd_m) > 1e-8
        bad = [b for i in idx for b in _fold_bracket(sc, i) + _fd_fold_bracket(fd_st, fd_m, i)]
        res.add(close(n[k], int(np.sum(fd_st[clear] != sc.stable[clear])), 0, atol=0, basis="cross-model",
                      source="our FD tangent of ROM.static_residual", note=f"{int(np.sum(clear))} of {len(sc.Z)} judged"),
                holds(n[k + 1], len(idx) == 1 and not bad, basis="cross-model",
                      source="the curve's turn of Z and our FD tangent's sign change", note="; ".join(bad) or "brackets"))
        k += 2
    # -- the paper lever with DMT (static-dmt's cross-model curves)
    p = presets.tapping(y_base=0.0, c=0.0, Omega=0.0)
    ctx.record_params("paper lever with DMT (tapping preset, no drive)", p)
    rom = ROM(p, n_modes=4)
    with ctx.timer("static curves"):
        sc = rom.static_curve(np.array([0.5e-9, 60e-9]))
        fe = BeamFE(p, n_elements=16).static_curve(np.array([0.5e-9, 60e-9]))
    on_kink = np.abs(sc.delta / p.a0 - 1) < 1e-9
    with ctx.timer("FD tangents (ours)"):
        fd_st, fd_m = _rom_fd(rom, sc, p.L)
    clear = (np.abs(fd_m) > 1e-8) & ~on_kink
    res.add(close(n[k], int(np.sum(fd_st[clear] != sc.stable[clear])), 0, atol=0, basis="cross-model",
                  source="our FD tangent of ROM.static_residual", note=f"{int(np.sum(clear))} of {len(sc.Z)} judged"))
    ok, note = _turn_labels(sc, p.a0)
    res.add(holds(n[k + 1], ok, basis="consistency", note=note,
                  source="the curve's own turns of Z (the tracer's sign change of dZ/ds)"))
    st, known = RL.curve_slope_stability(fe.Z, fe.delta)
    known &= ~(np.abs(fe.delta / p.a0 - 1) < 1e-9)
    res.add(close(n[k + 2], int(np.sum(st[known] != fe.stable[known])), 0, atol=0, basis="consistency",
                  source="1-dof reduction: stable iff dZ/dD > 0 while the beam alone is stable, slope from the curve's "
                         "own points (references_labels, 2.)",
                  note=f"{int(np.sum(known))} of {len(fe.Z)} judged (where the two secants at a point agree)"))
    ok, note = _turn_labels(fe, p.a0)
    res.add(holds(n[k + 3], ok, basis="consistency", note=note, source="the curve's own turns of Z"))
    figs["paper lever, DMT (ROM 4 modes)"] = sc
    figs["paper lever, DMT (FE 16 el.)"] = fe


def _turn_labels(sc, a0):
    """(ok, note=...) for ``holds``: the folds are exactly the turns of Z along the curve (smooth
    ones bracketed by their index, kink ones on their kink point) -- no turn without a label."""
    idx = _fold_indices(sc)
    Z = sc.Z
    turns = [i for i in range(1, len(Z) - 1) if (Z[i] - Z[i - 1]) * (Z[i + 1] - Z[i]) < 0]
    bad = []
    for i, kind in zip(idx, sc.info["fold_kinds"]):
        bad += _kink_bracket(sc, i, a0) if kind == "kink" else _fold_bracket(sc, i)
    labelled = {i for i, kd in zip(idx, sc.info["fold_kinds"]) if kd == "kink"} | \
        {j for i, kd in zip(idx, sc.info["fold_kinds"]) if kd != "kink" for j in (i, i + 1)}
    unl = [t for t in turns if t not in labelled]
    if unl:
        bad.append(f"turns of Z without a fold label at {unl}")
    return (not bad and bool(idx)), "; ".join(bad) or f"{len(idx)} folds at {idx}, {len(turns)} turns"


# ================================================================================================
# Eq. 46

def _eq46(ctx, res, quick):
    from deafm_rom.multiple_scales import frequency_response as eq46

    n = _eq46_names(quick)
    k = 0
    co = dict(EQ46)
    for printed in (False, True):
        kap, mu, G = RL.eq46_kappa(co["omega0"], co["alpha_q"], co["alpha_c"], printed), \
            (co["C"] if printed else co["C"] / 2), co["F1"] / (2 * co["omega0"])
        a_max = G / mu
        a = a_max * np.sin(np.linspace(1e-3, 0.5 * np.pi, 800))
        fr = eq46(co["omega0"], co["alpha_q"], co["alpha_c"], co["C"], co["F1"], a=a, printed=printed)
        sig = RL.eq46_sigma(a, **co, printed=printed)
        err = float(np.max(np.abs(fr.sigma - sig)) / np.max(np.abs(sig)))
        st, det = RL.eq46_stable(np.vstack([a, a]), sig, **co, printed=printed)
        clear = np.abs(det) > 1e-9 * RL.eq46_det_scale(np.vstack([a, a]), sig, **co, printed=printed)
        wrong = int(np.sum(fr.stable[clear] != st[clear]))
        ref = RL.eq46_jumps(**co, printed=printed)
        got = sorted(((Om - co["omega0"], aj) for Om, aj in fr.jumps), key=lambda x: x[1])
        jerr = (max(max(abs(g[0] - r[0]) / abs(r[0]), abs(g[1] / r[1] - 1)) for g, r in zip(got, ref))
                if len(got) == len(ref) and ref else float("nan"))
        # bracketing: on the branch whose vertical tangent it is, the flag flips between the grid
        # points on either side of the jump's amplitude
        bbad = []
        for s_j, a_j in got:
            b = 0 if abs(np.interp(a_j, a, sig[0]) - s_j) < abs(np.interp(a_j, a, sig[1]) - s_j) else 1
            i = int(np.searchsorted(a, a_j)) - 1
            if not (0 <= i < a.size - 1 and fr.stable[b, i] != fr.stable[b, i + 1]):
                bbad.append(f"jump at a = {a_j:.6g} (branch {b}): flags {fr.stable[b, max(i, 0)]}, "
                            f"{fr.stable[b, min(i + 1, a.size - 1)]} either side")
        v = "as printed" if printed else "corrected"
        res.add(
            close(n[k], err, 0.0, atol=5e-11, basis="independent",
                  source="Eq. 46 solved by hand for sigma(a) (references_labels, 3.), coefficients chosen here",
                  note="relative to max|sigma|; measured 1.2e-11: the cancellation in sqrt(G^2 / a^2 - mu^2) at the "
                       "grid points next to the peak a_max, where the difference is ~4e-6 of G^2 / a^2"),
            close(n[k + 1], wrong, 0, atol=0, basis="independent",
                  source="det and trace of our Cartesian slow-flow Jacobian at the closed-form points",
                  note=f"{int(np.sum(clear))} of {clear.size} points judged (|det| beyond 1e-9 of its terms' size: "
                       "a grid point on a jump itself has a rounding sign); must be exact"),
            close(n[k + 2], jerr, 0.0, atol=1e-9, basis="independent",
                  source="d sigma / da = 0 on either branch, by Brent (references_labels.eq46_jumps)",
                  note=f"{len(ref)} vertical tangents; largest relative difference in sigma and a; the code "
                       "polishes a quartic, we bracket a derivative: both to ~1e-12"),
            holds(n[k + 3], len(got) == 2 and not bbad, basis="independent",
                  source="our closed-form curve's grid and the code's flags",
                  note="; ".join(bbad) or f"{len(got)} jumps, each between a flag change"),
        )
        k += 4
    if not quick:
        ROM = ctx.rom_class()
        wrong = judged = 0
        for kw in ({}, {"phi_dc": 50.0}, {"phi_dc": 150.0}, {"phi_ac": 10.0}, {"phi_ac": 30.0},
                   {"ell": 0.01 * 60e-6}, {"ell": 0.04 * 60e-6}):
            for c_val in (0.0, 0.1):
                c = ROM(presets.paper(phi_dc=kw.get("phi_dc", 100.0), phi_ac=kw.get("phi_ac", 20.0),
                                      **({"ell": kw["ell"]} if "ell" in kw else {}), c=c_val)).coefficients
                fr = eq46(c.omega0, c.alpha_q, c.alpha_c, c.C_bar, c.F1, n=400)
                args = dict(omega0=c.omega0, alpha_q=c.alpha_q, alpha_c=c.alpha_c, C=c.C_bar, F1=c.F1)
                st, det = RL.eq46_stable(np.vstack([fr.a, fr.a]), fr.sigma, **args)
                clear = np.abs(det) > 1e-9 * RL.eq46_det_scale(np.vstack([fr.a, fr.a]), fr.sigma, **args)
                wrong += int(np.sum(fr.stable[clear] != st[clear]))
                judged += int(np.sum(clear))
        res.add(close(n[k], wrong, 0, atol=0, basis="cross-model",
                      source="our slow-flow stability fed the ROM's coefficients (omega0, alpha_q, alpha_c, C, F1)",
                      note=f"{judged} points of the fig06-09 variants, C = 0 and 0.1, judged (2 grid points that land "
                           "on a jump, |det| ~ 1e-16 of its terms, left out); with C = 0 det > 0 points are centres "
                           "(neutral), counted stable as the code does"))


# ================================================================================================
# HB branches

def _orbit_states(br):
    return (np.array([o.info["state0"] for o in br.orbits]), np.array([o.info["subharmonic"] for o in br.orbits]))


def _shoot_branch(co, br):
    """Our multipliers at every point of ``br`` (its HB state at t = 0 as Newton's start)."""
    Y0, nus = _orbit_states(br)
    _, mu, r = RL.eq45_shoot_many(co, br.Omega, Y0, nus, steps=RK4_STEPS, tol=1e-7)
    return mu, r


def _flag_check(br, mus):
    """(wrong, judged, details) of the branch's flags against max|mu_ref| < 1."""
    mx = np.array([np.max(np.abs(m)) for m in mus])
    clear = np.abs(mx - 1) > MU_MARGIN
    bad = np.nonzero(clear & (br.stable != (mx < 1)))[0]
    return int(bad.size), int(np.sum(clear)), [int(i) for i in bad]


_KIND = {"fold": "fold/branch-point", "branch-point": "fold/branch-point", "period-doubling": "period-doubling",
         "neimark-sacker": "neimark-sacker"}


def _label_check(br, mus):
    """Problems with the branch's labels against the reference multipliers ``mus`` per point:
    each label's index i brackets a crossing of its kind (and a turn for a fold, none for a branch
    point), its value lies between values[i] and values[i+1] (a fold: beyond both); every crossing
    between judged points carries a label."""
    v = np.asarray(br.values)
    bad = []
    for b in br.bifurcations:
        i = b.index
        if not 0 <= i < len(v) - 1:
            bad.append(f"{b.kind} index {i} outside the branch")
            continue
        kind = RL.crossing_kind_of(mus[i], mus[i + 1])
        if kind != _KIND[b.kind]:
            bad.append(f"{b.kind} at index {i}: reference crossing between {i} and {i + 1} is {kind}")
        turn = RL.turns_between(v, i)
        lo, hi = min(v[i], v[i + 1]), max(v[i], v[i + 1])
        if b.kind == "fold":
            if turn is False:
                bad.append(f"fold at index {i}: the parameter does not turn between {i} and {i + 1}")
            if lo < b.value < hi:
                bad.append(f"fold at index {i}: value {b.value:.9g} between the neighbours (not a turn)")
        else:
            if b.kind == "branch-point" and turn:
                bad.append(f"branch point at index {i}: the parameter turns there (a fold)")
            if not lo <= b.value <= hi:
                bad.append(f"{b.kind} at index {i}: value {b.value:.9g} outside [{lo:.9g}, {hi:.9g}]")
    labelled = {b.index for b in br.bifurcations}
    for i in range(len(v) - 1):
        mi, mj = (np.max(np.abs(mus[j])) for j in (i, i + 1))
        if abs(mi - 1) > MU_MARGIN and abs(mj - 1) > MU_MARGIN and RL.outside(mus[i]) != RL.outside(mus[i + 1]) \
                and not labelled & {i - 1, i, i + 1}:
            bad.append(f"unlabelled crossing ({RL.crossing_kind_of(mus[i], mus[i + 1])}) between {i} and {i + 1}")
    return bad


def _eq45_branches(ctx, res, figs):
    from deafm.periodic.api import frequency_response, periodic_orbit
    from deafm.periodic.chart import stability_chart

    n = _hb_names(True)
    quick = ctx.quick
    step = dict(ds=0.02, ds_max=0.12 if quick else 0.04)
    cp, cq = dict(EQ45_PRIMARY), dict(EQ45_PARAMETRIC)
    om = np.linspace(0.9, 2.3, 15)
    rows = np.array([0.15, 0.3])
    with ctx.timer("Eq. 45 HB branches and chart (engine)"):
        br1 = frequency_response(RL.Eq45System(**cp), PRIMARY_RANGE, harmonics=HB_H, switch=False, **step)
        br2 = frequency_response(RL.Eq45System(**cq), PARAMETRIC_RANGE, harmonics=5 if quick else HB_H,
                                 **dict(step, ds_max=0.2 if quick else 0.04))
        ch = stability_chart(RL.Eq45System(**cq), om, rows, parameter="F23", bisection_iterations=30)
        pds = [b for b in br2.bifurcations if b.kind == "period-doubling"]
        # the engine's orbits just either side of each period doubling (1e-4 of Omega): |mu| - 1 is
        # ~1e-4 there, so a flag decided with a loose tolerance shows
        near = [periodic_orbit(RL.Eq45System(**cq), b.value * (1 + side * NEAR), harmonics=5 if quick else HB_H)
                for b in pds for side in (-1, 1)]
    pts = [(float(b[j, 0]), float(b[j, 1]), kind) for b, kind in zip(ch.boundaries, ch.info["kinds"])
           for j in range(len(b))]
    cells = [(o, f) for f in rows for o in om]
    # one vectorised shooting for every orbit: the branches' points (from their HB states), the
    # located period doublings (from the point before), the chart's cells and boundary points
    # (W = 0, exactly periodic with F1 = 0)
    jobs = [(cp, o.Omega, o.info["state0"], o.info["subharmonic"]) for o in br1.orbits]
    for b in [br2] + list(br2.children):
        jobs += [(cq, o.Omega, o.info["state0"], o.info["subharmonic"]) for o in b.orbits]
    jobs += [(cq, b.value, br2.orbits[b.index].info["state0"], 1) for b in pds]
    jobs += [(cq, o.Omega, o.info["state0"], 1) for o in near]
    jobs += [(dict(cq, F23=f), o, (0.0, 0.0), 1) for o, f in cells]
    jobs += [(dict(cq, F23=f), o, (0.0, 0.0), 1) for o, f, _ in pts]
    co_all = {k: np.array([j[0][k] for j in jobs]) for k in cq}
    with ctx.timer("Eq. 45 shooting (ours)"):
        _, mu_all, r_all = RL.eq45_shoot_many(co_all, [j[1] for j in jobs], [j[2] for j in jobs],
                                              [j[3] for j in jobs], steps=RK4_STEPS, tol=1e-7)
    cut = np.cumsum([len(br1)] + [len(b) for b in [br2] + list(br2.children)] + [len(pds), len(near), len(cells)])
    parts_mu, parts_r = np.split(mu_all, cut), np.split(r_all, cut)
    mus1, r1 = parts_mu[0], parts_r[0]
    kids = [(b, parts_mu[1 + j], parts_r[1 + j]) for j, b in enumerate([br2] + list(br2.children))]
    mpd, mu_near, mu_cells, mu_pts = parts_mu[-4], parts_mu[-3], parts_mu[-2], parts_mu[-1]

    # -- primary resonance: two folds
    wrong, judged, where = _flag_check(br1, mus1)
    labels = _label_check(br1, mus1)
    folds = [b for b in br1.bifurcations if b.kind == "fold"]
    res.add(close(n[0], wrong if r1.max() < 1e-7 else float("nan"), 0, atol=0, basis="independent",
                  source="shooting of Eq. 45 (our RK4 with the variational equations, Newton on the period map) "
                         "from each HB state; coefficients chosen here",
                  note=f"{judged} of {len(br1)} points judged ({MARGIN_NOTE}); wrong at {where}; our periodicity "
                       f"residual <= {r1.max():.1e} (NaN above 1e-7)"),
            holds(n[1], len(folds) == 2 and not labels, basis="independent",
                  source="a multiplier of our monodromy crossing +1 between the label's neighbours",
                  note="; ".join(labels) or f"folds at indices {[b.index for b in folds]}"))
    figs["Eq. 45 primary resonance"] = (br1, mus1)
    # -- parametric tongue: period doublings, the period-doubled branch
    wrong, judged, where, labels, rmax = 0, 0, [], [], 0.0
    for j, (b, m, r) in enumerate(kids):
        w, jd, wh = _flag_check(b, m)
        wrong, judged, where = wrong + w, judged + jd, where + [(j, i) for i in wh]
        labels += [f"branch {j}: {x}" for x in _label_check(b, m)]
        rmax = max(rmax, float(r.max()))
    res.add(close(n[2], wrong if rmax < 1e-7 else float("nan"), 0, atol=0, basis="independent",
                  source="shooting of Eq. 45 (ours) over nu forcing periods",
                  note=f"{judged} points judged on the trivial branch (0) and {len(kids) - 1} period-doubled one(s) "
                       f"({MARGIN_NOTE}); wrong at {where}; periodicity residual <= {rmax:.1e}"),
            holds(n[3], len(pds) == 2 and len(kids) == 2 and not labels, basis="independent",
                  source="a real multiplier of our monodromy crossing -1 between the label's neighbours",
                  note="; ".join(labels) or f"period doublings at {[b.index for b in pds]}, period-doubled branch "
                                             f"of {len(kids[-1][0])} points"))
    dev = max((float(np.min(np.abs(np.abs(m[np.real(m) < 0]) - 1))) for m in mpd), default=float("nan"))
    # bound: ~5x the largest measured (2.8e-11 in the full variant, 2.7e-11 in the quick one)
    res.add(at_most(n[4], dev if len(pds) == 2 else float("nan"), 1.5e-10, basis="independent",
                    source="our shooting at the located Omega: the multiplier nearest -1 on the unit circle",
                    note=f"||mu| - 1| of the real negative multiplier, largest of {len(pds)}: {dev:.1e}; the engine "
                         "locates to 1e-12 in Omega, our RK4 is good to ~6e-7 at 400 steps on the nonlinear orbits"))
    mxn = np.array([np.max(np.abs(m)) for m in mu_near])
    flags = np.array([o.stable for o in near])
    sides = [bool(mxn[2 * j] < 1) != bool(mxn[2 * j + 1] < 1) for j in range(len(pds))]
    res.add(holds(n[5], len(near) == 4 and all(sides) and np.all(np.abs(mxn - 1) > MU_MARGIN)
                  and np.array_equal(flags, mxn < 1), basis="independent",
                  source="our shooting at Omega_PD (1 -+ 1e-4), the engine's HB orbits there",
                  note=f"engine flags {flags.astype(int).tolist()}, our |mu|max - 1 = "
                       + ", ".join(f"{x - 1:+.2e}" for x in mxn) + " (one side stable, the other not, at each label)"))
    figs["Eq. 45 parametric tongue"] = (br2, kids[0][1])
    # -- the stability chart of W = 0 (F1 = 0), rows in the parametric depth F23
    mx = np.max(np.abs(mu_cells), axis=1)
    ref_uns = (mx > 1).reshape(rows.size, om.size)
    clear = (np.abs(mx - 1) > MU_MARGIN).reshape(rows.size, om.size)
    wrong_c = int(np.sum(ch.unstable[clear] != ref_uns[clear]))
    bbad = []
    bdev = max((abs(float(np.max(np.abs(m))) - 1) for m in mu_pts), default=float("nan"))
    for (Om_b, f, kind), m in zip(pts, mu_pts):
        crit = m[np.argmax(np.abs(m))]
        if abs(np.max(np.abs(m)) - 1) > 5e-7:  # 4x the measured 1.2e-7 (the chart's 64-step monodromy)
            bbad.append(f"F23 = {f:g}, Omega = {Om_b:.9g}: our |mu|max = {np.max(np.abs(m)):.9g}")
        want = "period-doubling" if crit.real < 0 else "fold"
        if want != kind:
            bbad.append(f"F23 = {f:g}, Omega = {Om_b:.9g}: labelled {kind}, our critical multiplier {crit:.4g}")
    res.add(close(n[6], wrong_c, 0, atol=0, basis="independent",
                  source="our RK4 monodromy of Eq. 45 about W = 0 (F1 = 0: a damped Mathieu equation)",
                  note=f"{int(np.sum(clear))} of {clear.size} cells judged ({MARGIN_NOTE})"),
            holds(n[7], len(pts) >= 4 and not bbad, basis="independent",
                  source="our multipliers at each located boundary point: on the unit circle, -1 for period doubling, "
                         "+1 for fold", note="; ".join(bbad) or f"{len(pts)} boundary points, kinds "
                                                          f"{sorted(set(ch.info['kinds']))}; largest ||mu|max - 1| "
                                                          f"{bdev:.1e} (bound 5e-7)"))


def _fd_branch(br):
    """Our FD monodromy at every orbit of ``br`` (orbit.system's residual, HB coefficients)."""
    out = []
    for o in br.orbits:
        s = o.system
        rb = getattr(s, "residual_batch", None) or (
            lambda U, Ut, Utt, t, s=s: np.array([s.residual(U[j], Ut[j], Utt[j], t[j]) for j in range(len(t))]))
        nu = o.info["subharmonic"]
        out.append(RL.fd_monodromy(rb, s.n, o.info["x"], o.info["harmonics"], o.Omega, nu, steps=512 * nu))
    return out


def _rom_branches(ctx):
    """The ROM HB branches of the full variant, {label: [branch, children...]} (one mode)."""
    from deafm_rom import ROM

    out = {}
    for form, (c, y) in (("paper", (0.05, 4e-11)), ("variational", (0.1, 9e-11))):  # primary-resonance DRIVE
        p = presets.paper(phi_ac=0.0, Z=400e-9, c=c, y_base=y)
        rom = ROM(p, 1, form)
        om0 = rom.coefficients.omega0
        s = float(rom.backbone(50e-9 / (abs(float(rom.p[0])) * p.L))) - om0
        rng = (om0 + min(1.4 * s, 0.0) - 3 * c, om0 + max(1.4 * s, 0.0) + 3 * c)
        out[f"ROM primary resonance (1 mode, {form})"] = [
            rom.frequency_response(rng, harmonics=3, switch=False, ds=0.02, ds_max=0.06)]
    p = presets.paper(c=0.1, phi_ac=20.0)
    for form in ("paper", "variational"):
        rom = ROM(p, 1, form)
        w0 = rom.coefficients.omega0
        br = rom.frequency_response((2 * w0 - 5.0, 1.03 * 2 * w0), harmonics=9 if form == "variational" else 5,
                                    max_points=400, ds_max=0.02)
        out[f"ROM parametric tongue (1 mode, {form}) with its period-doubled branch"] = [br] + list(br.children)
    p = presets.paper(c=1.0, phi_ac=40.0)  # periodic-solvers' BRUTE case
    rom = ROM(p, 1, "variational")
    br = rom.frequency_response((73.0, 76.2), harmonics=9, max_points=400, ds_max=0.02)
    out["ROM periodic-solvers branch (1 mode, variational, c = 1, 40 V)"] = [br] + list(br.children)
    return out


def _rom_hb(ctx, res, figs):
    n = _hb_names(False)
    k = len(_hb_names(True))
    with ctx.timer("ROM HB branches"):
        sets = _rom_branches(ctx)
    for label in _ROM_BRANCHES:
        wrong = judged = 0
        where, bad, n_labels = [], [], 0
        for j, br in enumerate(sets[label]):
            with ctx.timer("FD monodromy (ours)"):
                mus = _fd_branch(br)
            w, jd, wh = _flag_check(br, mus)
            wrong, judged = wrong + w, judged + jd
            where += [(j, i) for i in wh]
            bad += [f"branch {j}: {m}" for m in _label_check(br, mus)]
            n_labels += len(br.bifurcations)
        res.add(close(n[k], wrong, 0, atol=0, basis="cross-model",
                      source="our monodromy: central differences of the system's residual along the HB orbit, RK4 "
                             "(512 steps per forcing period)",
                      note=f"{judged} points judged on {len(sets[label])} branch(es) ({MARGIN_NOTE}); wrong at {where}; "
                           "the model's residual and HB orbit are shared: cross-model (another Floquet solver)"),
                holds(n[k + 1], n_labels > 0 and not bad, basis="cross-model",
                      source="crossings of our FD monodromy between each label's neighbours",
                      note="; ".join(bad) or f"{n_labels} labels: " + ", ".join(
                          f"{b.kind} {b.index}" for br in sets[label] for b in br.bifurcations)))
        k += 2
        figs[label] = (sets[label][0], None)


# ================================================================================================

def _plot(ctx, static, hb):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    ax = axes[0]
    for label, sc in static.items():
        ax.plot(sc.Z * 1e9, sc.delta * 1e9, "-", lw=0.8, label=label)
        ax.plot(sc.Z[~sc.stable] * 1e9, sc.delta[~sc.stable] * 1e9, "k.", ms=2)
        for z, d in sc.folds:
            ax.plot([z * 1e9], [d * 1e9], "ko", mfc="none")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("Z (nm)")
    ax.set_ylabel("gap D (nm)")
    ax.set_title("static curves: dots unstable, circles folds", fontsize=8)
    ax.legend(fontsize=6)
    for ax, key in zip(axes[1:], ("Eq. 45 primary resonance", "Eq. 45 parametric tongue")):
        br, mus = hb[key]
        br.plot(ax, label="HB (engine)")
        for c in br.children:
            c.plot(ax, label="period-doubled (engine)")
        mx = np.array([np.max(np.abs(m)) for m in mus])
        ax.plot(br.values[mx > 1], br.amplitude[mx > 1] * 1e9, "rx", ms=4, label="our shooting: |mu| > 1")
        ax.set_title(f"{key} (solid stable, dashed unstable)", fontsize=8)
        ax.set_ylabel("amplitude of W, x 1e9 (Branch.plot's nm, length unit 1)", fontsize=7)
        ax.legend(fontsize=6)
    finish(ctx, fig, "labels", "Stability flags and labels against our criteria")


def run(ctx):
    res = ctx.result
    static, hb = {}, {}
    _static_quick(ctx, res, static)
    if not ctx.quick:
        _static_full(ctx, res, static)
    _eq46(ctx, res, ctx.quick)
    _eq45_branches(ctx, res, hb)
    if not ctx.quick:
        _rom_hb(ctx, res, hb)
    _plot(ctx, {k: v for k, v in static.items() if "DMT" in k and "lever" not in k}, hb)
    res.text.append(
        "Every stable flag and label drawn elsewhere in the report is judged here against a criterion of its own "
        "(verification/references_labels.py): the exact beam's closed form, Eq. 46's slow flow derived by hand, "
        "and shooting of Eq. 45 with coefficients chosen here (independent); our finite-difference tangents and "
        "monodromies of a model's own residual (cross-model); the turns of a curve's own points (consistency). "
        "A label at index i must bracket its point: the flag or the number of multipliers outside the unit "
        "circle changes between i and i + 1, the located value lies between them (a fold beyond both).")
    return res
