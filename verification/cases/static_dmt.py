"""Static Delta-Z through DMT contact: the jump-in fold, the pull-off point at the contact onset
and the contact branch (beyond the paper, whose Section 7 stops at the van der Waals law).

Under "dmt" the tip force is van der Waals for g >= a0 and the DMT contact law inside, so the tip
stiffness jumps at g = a0 (from -2 eta3 / a0^3 to 0). The static curve crosses that kink at a point
put on it (:func:`deafm.continuation.trace_branch`, ``kink``), and Z turns there: the onset is the
pull-off point of a retract.

References:

* independent -- an exact beam: no stretching, no voltage, only the tip point load F, which cubic
  Hermite elements represent exactly, so every equilibrium has Z = Delta + F(Delta) / (3 eta), the
  pull-off is Z* = a0 + F(a0) / (3 eta), and a point is stable exactly when dZ/dDelta = 1 +
  F'(Delta) / (3 eta) > 0 (dR/dw = 3 eta + F' > 0);
* cross-model -- the paper's lever with the DE load and stretching (``presets.tapping()`` without its
  drive): the ROM with 4 modes against the FE (16 elements), jump-in fold and pull-off point.
"""

from __future__ import annotations

import numpy as np

from deafm import presets
from deafm.model import law_force

from ..checks import at_most, close
from ._common import finish

ID = "static-dmt"
TITLE = "Static Delta-Z through DMT contact: pull-off at the contact onset, contact branch (FE exact beam, ROM vs FE)"
ORDER = 61
COST = 3.0  # rough run time (s), measured 2.2-3.0 s (the same work in both variants)
Z_RANGE = np.array([0.5e-9, 60e-9])
CHECKS = ("exact beam (FE): max |Z - Z_closed(Delta)| / Z over the curve, contact included",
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
    nd, L = p.nondim, p.L
    with ctx.timer("FE exact beam static curve"):
        sc = ctx.fe_class()(p, n_elements=4).static_curve(Z_RANGE)
    D = sc.delta / L
    dev = float(np.max(np.abs(sc.Z - (D + np.asarray(law_force(nd, D)) / (3 * nd.eta)) * L) / sc.Z))
    z_pull = (nd.a0 + law_force(nd, nd.a0) / (3 * nd.eta)) * L
    slope = 1.0 + np.asarray(law_force(nd, D, 1)) / (3 * nd.eta)
    # away from the smooth fold, where the slope passes through 0, and from the kink point, the
    # boundary between the unstable free and the stable contact branch (the side its gap lands on
    # by round-off decides its flag)
    clear = np.abs(slope) > 1e-6
    clear[[k["index"] for k in sc.info["kinks"]]] = False
    wrong = int(np.sum(sc.stable[clear] != (slope[clear] > 0)))
    res.add(
        at_most(CHECKS[0], dev, 1e-11, basis="independent", source="closed form Z = Delta + F(Delta) / (3 eta)",
                note="Hermite cubics are exact for a tip point load; corrector tolerance 1e-12 (scaled)"),
        close(CHECKS[1], _kink_fold(sc)[0], z_pull, rtol=1e-10, units="m", basis="independent",
              source="closed form a0 + F(a0) / (3 eta)",
              note="the crossing is put on g = a0 by Newton on {R = 0, g - a0 = 0}"),
        close(CHECKS[2], wrong, 0, atol=0, basis="independent", source="closed form: dR/dw = 3 eta + F'(Delta)",
              note="qualitative, must be exact"),
    )
    res.text.append(f"Exact beam: {len(sc.Z)} points, {int(np.sum(D < nd.a0))} in contact (deepest gap "
                    f"{D.min() * L * 1e9:.3f} nm); pull-off at Z* = {z_pull * 1e9:.6f} nm (closed form).")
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
        close(CHECKS[3], jump[0], jump[1], rtol=5e-4, units="m", basis="cross-model", source="FE, 16 elements",
              note="modal truncation of a point-load static response (~n^-3; 4 modes, Fig. 12: 5.5e-5); "
                   "measured ~1e-4"),
        close(CHECKS[4], pull[0], pull[1], rtol=5e-4, units="m", basis="cross-model", source="FE, 16 elements",
              note="as the fold; measured ~1.2e-4"),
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
