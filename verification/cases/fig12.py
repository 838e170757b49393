"""Fig. 12 (Section 7): equilibrium gap Delta versus initial separation Z for the ref42 cantilever --
closed form, FE, ROM with 1, 2 and 4 modes.

Reference: the closed form of the same problem (a linear cantilever with the van der Waals tip
load; docs/reference.md#e9: bending stiffness E I), Z = Delta + eta3 / (3 eta Delta^2), fold at
Delta* = (2 eta3 / (3 eta))^(1/3), Z* = 1.5 Delta* (:func:`verification.references.ref42_Z`,
:func:`~verification.references.ref42_fold`). The paper's own Fig. 12 data are not available.
"""

from __future__ import annotations

import numpy as np

from deafm import presets

from ..checks import at_most, close, holds
from ..references import ref42_fold, ref42_Z
from ._common import finish

ID = "fig12"
TITLE = "Fig. 12: static Delta-Z for ref42, closed form vs FE and ROM (1, 2, 4 modes)"
ORDER = 60
MODES = (1, 2, 4)
CHECKS = ("ROM 1-mode fold Z* rel. error", "ROM fold error decreases with the number of modes (1, 2, 4)",
          "ROM 4-mode fold Z* rel. error", "FE fold Z*", "FE fold Delta*", "FE curve: max |Z - Z_exact(Delta)| / Z*",
          "FE stability flags wrong (away from the fold)")


def compute_rom(ctx, res, p, Zr, Zs):
    """Static curves of the ROM with 1, 2, 4 modes and the relative error of their fold Z*
    (NaN, which fails the checks, when a curve has not exactly one fold)."""
    ROM = ctx.rom_class()
    curves, fold_err = {}, []
    for n in MODES:
        with ctx.timer(f"ROM {n} mode(s)"):
            sc = ROM(p, n_modes=n).static_curve(Zr)
        curves[f"ROM, {n} mode(s)"] = sc
        if len(sc.folds) != 1:
            res.text.append(f"ROM {n} mode(s): {len(sc.folds)} folds found where the closed form has one.")
            fold_err.append(float("nan"))
            continue
        zf, df = sc.folds[0]
        fold_err.append(abs(zf / Zs - 1))
        res.tables.append({"title": f"ROM {n} mode(s) fold", "columns": ["Z* (m)", "Delta* (m)", "rel. error Z*"],
                           "rows": [[zf, df, fold_err[-1]]]})
    return curves, fold_err


def add_rom_checks(res, fold_err):
    res.add(
        at_most(CHECKS[0], fold_err[0], 2e-2, basis="independent", source="closed form Z* = 1.5 Delta*",
                note="single-mode Galerkin with the lifting g: the clamped-free mode is not the static "
                     "tip-load shape; measured 1.3e-2 -- the size of the 'good agreement' of Fig. 12"),
        holds(CHECKS[1], bool(np.all(np.diff(fold_err) < 0)), basis="consistency", source="closed form Z*",
              note="a trend: Galerkin convergence towards the exact static solution"),
        at_most(CHECKS[2], fold_err[-1], 2e-4, basis="independent", source="closed form Z*",
                note="measured 5.5e-5; modal convergence of a point-load static response is algebraic (~n^-3)"),
    )


def fe_checks(ctx, res, p, Zr, Zs, Ds, exactZ):
    """The FE static curve against the closed form; returns the curve."""
    fe = ctx.fe_class()(p, n_elements=4 if ctx.quick else 8)
    with ctx.timer("FE static curve"):
        sc = fe.static_curve(Zr)
    zf, df = sc.folds[0] if len(sc.folds) == 1 else (float("nan"), float("nan"))
    dev = float(np.max(np.abs(sc.Z - exactZ(sc.delta))) / Zs)
    far = np.abs(sc.delta / Ds - 1) > 1e-6
    wrong = int(np.sum(sc.stable[far] != (sc.delta[far] > Ds)))
    res.add(
        # the fold is found by Brent on the tangent's lam-component, each evaluation a corrector
        # converged to tol = 1e-12 (deafm.continuation: lam to ~1e-12 relative); measured Z* 3.2e-15
        # (quick) / 2.0e-14 (full), Delta* 1.2e-15 / 1.6e-13, the curve 5.6e-14 / 4.7e-13 (the
        # stored run of the previous main had 2.6e-15, 6.5e-14, 2.8e-13 in the full variant: the
        # last digits move with the code's operation order)
        close(CHECKS[3], zf, Zs, rtol=1e-12, units="m", basis="independent", source="closed form Z* = 1.5 Delta*",
              note="Hermite cubics are exact for a tip point load; the fold is located to the corrector "
                   "tolerance 1e-12 (measured 3.2e-15 quick, 2.0e-14 full): 1e-12 is that floor (was 1e-9)"),
        close(CHECKS[4], df, Ds, rtol=1e-12, units="m", basis="independent",
              source="closed form (2 eta3/(3 eta))^(1/3)",
              note="located by root finding on the tangent (not as the extremum of sampled Z, which would allow "
                   "sqrt of the Z* error): measured 1.2e-15 quick, 1.6e-13 full; 1e-12 is the corrector "
                   "tolerance, 6x the larger (was 1e-6)"),
        at_most(CHECKS[5], dev, 3e-12, basis="independent", source="closed form Z(Delta)",
                note="exact discretisation, Newton tolerance 1e-12: measured 5.6e-14 (quick, 4 el.), 4.7e-13 "
                     "(full, 8 el.); 3e-12 is 6x the larger (was 1e-9)"),
        close(CHECKS[6], wrong, 0, atol=0, basis="independent",
              source="closed form: stable iff Delta > Delta*", note="qualitative, must be exact"),
    )
    return sc


def plot(ctx, curves, Zs, Ds, exactZ):
    import matplotlib.pyplot as plt

    d = np.linspace(0.6 * Ds, 10e-9, 400)
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 3.8))
    ax.plot(exactZ(d) * 1e9, d * 1e9, "k-", lw=2, label="closed form")
    for label, sc in curves.items():
        style = ":" if label == "FE" else "--"
        ax.plot(sc.Z * 1e9, sc.delta * 1e9, style, label=label)
        # the curves coincide at this scale: their distance from the closed form, at equal Delta
        err = np.abs(sc.Z - exactZ(sc.delta)) / Zs
        ax2.semilogy(sc.delta * 1e9, np.maximum(err, 1e-16), style, label=label)
    ax.plot([Zs * 1e9], [Ds * 1e9], "ko", mfc="none", label="fold (jump to contact)")
    ax.set_xlim(0, 10)
    ax.set_xlabel("Z, initial separation (nm)")
    ax.set_ylabel("Delta, equilibrium gap (nm)")
    ax.set_title("Delta-Z curve", fontsize=8)
    ax.legend(fontsize=7)
    ax2.axvline(Ds * 1e9, color="k", lw=0.5, ls="--")
    ax2.set_xlabel("Delta, equilibrium gap (nm)")
    ax2.set_ylabel("|Z - Z_closed form(Delta)| / Z*")
    ax2.set_title("distance from the closed form (FE at round-off)", fontsize=8)
    ax2.legend(fontsize=7)
    finish(ctx, fig, "delta-z", "Fig. 12: ref42 cantilever (E I bending stiffness, erratum 9), static equilibria")


def run(ctx):
    res = ctx.result
    p = presets.ref42()
    ctx.record_params("ref42", p)
    nd, L = p.nondim, p.L
    Zs, Ds = (v * L for v in ref42_fold(nd.eta, nd.eta3))
    Zr = np.array([0.8 * Zs, 10e-9])
    exactZ = lambda delta: ref42_Z(np.asarray(delta) / L, nd.eta, nd.eta3) * L
    curves, fold_err = compute_rom(ctx, res, p, Zr, Zs)
    add_rom_checks(res, fold_err)
    curves["FE"] = fe_checks(ctx, res, p, Zr, Zs, Ds, exactZ)
    plot(ctx, curves, Zs, Ds, exactZ)
    res.text.append(f"Closed-form fold (jump to contact): Z* = {Zs * 1e9:.6f} nm, Delta* = {Ds * 1e9:.6f} nm.")
    res.departures["E9"] = (
        f"With E I as bending stiffness the FE reproduces the closed form to round-off and the fold at "
        f"Z* = {Zs * 1e9:.4f} nm; with 52 mu I and mu = E/3 (17.3 E I) the fold would move to "
        f"{Zs * 1e9 * (3 / 52) ** (1 / 3):.4f} nm (Z* scales as the bending stiffness to the power -1/3), visibly off the paper's comparison.")
    return res
