"""Static Delta-Z through DMT contact: the jump-in fold, the pull-off point at the contact onset
and the contact branch (beyond the paper, whose Section 7 stops at the van der Waals law).

Under "dmt" the tip force is van der Waals for g >= a0 and the DMT contact law inside, so the tip
stiffness jumps at g = a0 (from -2 eta3 / a0^3 to 0). The static curve crosses that kink at a point
put on it (:func:`deafm.continuation.trace_branch`, ``kink``), and Z turns there: the onset is the
pull-off point of a retract.

References:

* independent -- an exact beam: no stretching, no voltage, only the tip point load F, which cubic
  Hermite elements represent exactly. The reference is written in dimensional form in
  :mod:`verification.references` (derivation 4) from the Params fields alone: the Hertz/DMT law
  F(D) = H R / (6 a0^2) - (4/3) E* sqrt(R) (a0 - D)^(3/2) inside a0, H R / (6 D^2) outside, and the
  cantilever's tip stiffness k = 3 EI / L^3 with EI = (52 + 2 A ell^2 / I) mu I, so every
  equilibrium has Z = D + F(D) / k, the pull-off is Z* = a0 + F(a0) / k, the contact branch's gap
  D(Z) is its inverse below a0, and a point is stable exactly when dZ/dD = 1 + F'(D) / k > 0
  (nothing of deafm.model is used);
* cross-model -- the paper's lever with the DE load and stretching (``presets.tapping()`` without its
  drive): the ROM with 4 modes against the FE (16 elements), jump-in fold and pull-off point.
"""

from __future__ import annotations

import numpy as np

from deafm import presets

from ..checks import at_most, close
from ..references import (exact_beam_contact_gap, exact_beam_pull_off, exact_beam_slope, exact_beam_Z)
from ._common import finish

ID = "static-dmt"
TITLE = "Static Delta-Z through DMT contact: pull-off at the contact onset, contact branch (FE exact beam, ROM vs FE)"
ORDER = 61
COST = 3.0  # rough run time (s), measured 2.2-3.0 s (the same work in both variants)
Z_RANGE = np.array([0.5e-9, 60e-9])
CHECKS = ("exact beam (FE): max |Z - Z_closed(Delta)| / Z over the curve, contact included",
          "exact beam (FE): contact-branch gap Delta(Z), max |Delta - Delta_exact(Z)| / a0",
          "exact beam (FE): pull-off Z* = a0 + F(a0) / (3 eta)",
          "exact beam (FE): stability flags wrong (closed form: stable iff dZ/dDelta > 0)",
          "paper lever: ROM (4 modes) vs FE jump-in fold Z",
          "paper lever: ROM (4 modes) vs FE pull-off Z")


def exact_beam():
    return presets.paper(stretching=False, phi_dc=0.0, phi_ac=0.0, force_law="dmt", E_star=1e9, Z=60e-9)


def _kink_fold(curve):
    """The (Z, Delta) fold at the branch's kink point, the pull-off (NaN pair when there is none)."""
    for (z, d), kind in zip(curve.folds, curve.info["fold_kinds"]):
        if kind == "kink":
            return z, d
    return float("nan"), float("nan")


def _exact_checks(ctx, res):
    p = exact_beam()
    ctx.record_params("exact beam (paper lever, no stretching, no voltage, DMT E* = 1 GPa)", p)
    L = p.L
    with ctx.timer("FE exact beam static curve"):
        sc = ctx.fe_class()(p, n_elements=4).static_curve(Z_RANGE)
    D = sc.delta
    dev = float(np.max(np.abs(sc.Z - exact_beam_Z(D, p)) / sc.Z))
    z_pull = exact_beam_pull_off(p)
    # the contact branch: the FE's gap at its own Z against the inverse of the closed form
    inside = (D < p.a0) & (sc.Z < z_pull)
    d_err = float(np.max(np.abs(D[inside] - exact_beam_contact_gap(sc.Z[inside], p))) / p.a0) if inside.any() \
        else float("nan")
    slope = exact_beam_slope(D, p)
    # away from the smooth fold, where the slope passes through 0, and from the kink point, the
    # boundary between the unstable free and the stable contact branch (the side its gap lands on
    # by round-off decides its flag)
    clear = np.abs(slope) > 1e-6
    clear[[k["index"] for k in sc.info["kinks"]]] = False
    wrong = int(np.sum(sc.stable[clear] != (slope[clear] > 0)))
    src = ("dimensional DMT law and k = 3 EI / L^3 from the Params fields (verification.references, derivation 4)")
    res.add(
        at_most(CHECKS[0], dev, 5e-12, basis="independent", source="closed form Z = D + F(D) / k; " + src,
                note="Hermite cubics are exact for a tip point load; corrector tolerance 1e-12 (scaled); "
                     "measured 5e-14..7.6e-13 (was 1e-11)"),
        at_most(CHECKS[1], d_err, 5e-12, basis="independent",
                source="Delta(Z) by Brent's method on Z = D + F(D) / k below a0; " + src,
                note=f"{int(inside.sum())} contact points; the same corrector tolerance seen through dZ/dD > 1 "
                     "(the gap error is at most the Z error); measured 4.6e-13 of a0"),
        close(CHECKS[2], _kink_fold(sc)[0], z_pull, rtol=1e-12, units="m", basis="independent",
              source="closed form a0 + F(a0) / k; " + src,
              note="the crossing is put on g = a0 by Newton on {R = 0, g - a0 = 0} (tolerance 1e-12); "
                   "measured 1.8e-15 (was 1e-10)"),
        close(CHECKS[3], wrong, 0, atol=0, basis="independent", source="closed form: stable iff k + F'(D) > 0; " + src,
              note="qualitative, must be exact"),
    )
    res.text.append(f"Exact beam: {len(sc.Z)} points, {int(np.sum(D < p.a0))} in contact (deepest gap "
                    f"{D.min() * 1e9:.3f} nm); pull-off at Z* = {z_pull * 1e9:.6f} nm (closed form).")
    return sc


def _cross_checks(ctx, res):
    p = presets.tapping(y_base=0.0, c=0.0, Omega=0.0)
    ctx.record_params("paper lever with DMT (tapping preset, no drive)", p)
    with ctx.timer("ROM 4 modes static curve"):
        rom = ctx.rom_class()(p, n_modes=4).static_curve(Z_RANGE)
    with ctx.timer("FE 16 elements static curve"):
        fe = ctx.fe_class()(p, n_elements=16).static_curve(Z_RANGE)
    jump = [c.folds[0][0] if c.folds else float("nan") for c in (rom, fe)]
    pull = [_kink_fold(c)[0] for c in (rom, fe)]
    res.add(
        close(CHECKS[4], jump[0], jump[1], rtol=1e-4, units="m", basis="cross-model", source="FE, 16 elements",
              note="modal truncation of a point-load static response (~n^-3; 4 modes, Fig. 12: 5.5e-5); "
                   "measured 1.6e-5 (was 5e-4)"),
        close(CHECKS[5], pull[0], pull[1], rtol=3e-4, units="m", basis="cross-model", source="FE, 16 elements",
              note="as the fold; measured 1.2e-4 (was 5e-4)"),
    )
    res.tables.append({"title": "paper lever, DMT: jump-in fold and pull-off (m)",
                       "columns": ["model", "jump-in Z", "pull-off Z"],
                       "rows": [["ROM, 4 modes", jump[0], pull[0]], ["FE, 16 elements", jump[1], pull[1]]]})
    return {"ROM, 4 modes": rom, "FE, 16 elements": fe}


def plot(ctx, exact, curves):
    import matplotlib.pyplot as plt

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 3.8))
    for a, cs, title in ((ax, {"FE, exact beam": exact}, "exact beam (no stretching, no voltage)"),
                         (ax2, curves, "paper lever (DE load, stretching)")):
        for label, sc in cs.items():
            a.plot(sc.Z * 1e9, sc.tip * 1e9, "-" if "FE" in label else "--", label=label)
            a.plot(sc.Z[~sc.stable] * 1e9, sc.tip[~sc.stable] * 1e9, "k.", ms=2)
            for z, d in sc.folds:
                a.plot([z * 1e9], [(z - d) * 1e9], "ko", mfc="none")
        a.set_xlabel("Z, initial separation (nm)")
        a.set_ylabel("tip deflection Z - Delta, towards the sample (nm)")
        a.set_xlim(0, 50)
        a.set_title(f"{title}; dots: unstable, circles: folds", fontsize=8)
        a.legend(fontsize=7)
    finish(ctx, fig, "static-dmt", "Static curves through DMT contact: tip deflection (the tip force over the stiffness) against Z; the pull-off at the contact onset g = a0")


def run(ctx):
    res = ctx.result
    exact = _exact_checks(ctx, res)
    curves = _cross_checks(ctx, res)
    plot(ctx, exact, curves)
    return res
