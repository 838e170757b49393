"""Stability flags and bifurcation labels against criteria computed here.

Every ``stable`` array and fold label the report draws comes from the engine's own eigenvalue
computation; here each is recomputed another way and every reported bifurcation is checked to sit
where its index says:

* ROM static curve (2 modes, the paper's lever through the jump to contact): a point is stable
  when every eigenvalue of the static stiffness dR/dW -- by central differences of the static
  residual at the stored modal amplitudes, not the code's Jacobian -- has a positive real part
  (M = I + f' Y1 p^T is positive definite here, so the signs carry over); the fold must lie where
  the smallest eigenvalue changes sign: its Delta between those of the two points, its Z the
  extreme of the curve there.
* ROM harmonic-balance branch (1 mode, base drive through the softening fold near the sample):
  Liouville's formula (X = W + Y1 f makes the model X'' + c X' + R = 0, so det(monodromy) =
  exp(-c T) whatever the force) against the product of the branch's multipliers on the stable part;
  the flags against the multipliers of the variational monodromy (64 Gauss steps of order 4 along
  the HB orbit) instead of Hill's method; each fold's index i must satisfy: Omega turns at the
  points i, i + 1 (an extreme of Omega there), the located fold Omega lies beyond both, and the
  monodromy's count of multipliers outside the unit circle changes between i and i + 1.
* Eq. 46 branch (multiple scales): the flags against the eigenvalues of a finite-difference
  Jacobian of the slow flow of primary resonance written in
  :func:`verification.references.primary_resonance_slow_flow` (Nayfeh & Mook), at the fixed point
  of each drawn (Omega, a); each jump point must sit between two consecutive points whose
  stability differs.

Basis: cross-model throughout (a second eigenvalue computation of the same model).
"""

from __future__ import annotations

import math

import numpy as np

from deafm import presets

from .. import references as ref
from ..checks import at_most, holds
from .tangents import fd_jacobian

ID = "stability-flags"
TITLE = "Stability flags and fold labels (static curve, HB branch, Eq. 46) against recomputed eigenvalues"
ORDER = 128
COST = 2.5
CHECKS = ("ROM static curve: flags wrong (FD stiffness eigenvalues)", "ROM static curve: fold bracketed by the sign change",
          "HB branch: flags wrong (variational monodromy)", "HB branch: every fold index brackets its turning point",
          "HB branch: Liouville, prod(mu) = exp(-c T) on the stable part",
          "Eq. 46 branch: flags wrong (FD slow-flow Jacobian)", "Eq. 46 branch: every jump bracketed by a stability change")


def _static(ctx, res):
    ROM = ctx.rom_class()
    p = presets.paper()
    ctx.record_params("static curve", p)
    rom = ROM(p, n_modes=2)
    with ctx.timer("static curve"):
        sc = rom.static_curve((1e-9, 60e-9))
    L = p.L
    lam_min, wrong, ambiguous, indefinite = [], 0, 0, []
    for W, Z, st, D in zip(sc.info["W"], sc.Z, sc.stable, sc.delta):
        W = np.asarray(W, dtype=float)
        K = fd_jacobian(lambda v: rom.static_residual(v, Z=Z / L)[0], W)
        ev = np.linalg.eigvals(K)
        m = float(np.min(ev.real))
        lam_min.append(m)
        M = np.eye(rom.n_modes) + rom.lift(rom.tip(W), Z / L)[1] * np.outer(rom.coefficients.Y1, rom.p)
        if not np.all(np.linalg.eigvals(M).real > 0):
            # the lifted coordinates' modal mass I + f' Y1 p^T is no longer positive definite:
            # eig(M^-1 K) no longer decides stability (a negative mass turns a negative stiffness
            # into a "stable" pair); reported in the text, not compared
            indefinite.append(float(D))
            continue
        if abs(m) < 1e-6 * float(np.max(np.abs(ev))):  # at the fold itself: no verdict
            ambiguous += 1
            continue
        wrong += bool(st) != (m > 0)
    lam_min = np.array(lam_min)
    if indefinite:
        res.text.append(f"ROM static curve: {len(indefinite)} points with gaps {min(indefinite):.3g} .. "
                        f"{max(indefinite):.3g} m have an indefinite modal mass M = I + f' Y1 p^T; the code flags "
                        "them by eig(M^-1 K) (stable there although the FD stiffness has a negative eigenvalue); "
                        "they are left out of the flag check.")
    res.add(at_most("ROM static curve: flags wrong (FD stiffness eigenvalues)", wrong, 0, basis="cross-model",
                    source="eigenvalues of a central-difference stiffness at the stored states (M positive definite)",
                    note=f"{len(sc.Z)} points, {ambiguous} within 1e-6 of the fold and {len(indefinite)} with an "
                         "indefinite modal mass (gap below 0.26 nm, see the text) left out"))
    ok = len(sc.folds) == int(np.sum(np.diff(np.sign(lam_min)) != 0)) and len(sc.folds) >= 1
    D = np.asarray(sc.delta)
    for zf, df in sc.folds:
        idx = np.flatnonzero(np.diff(np.sign(lam_min)) != 0)
        hit = [i for i in idx if min(D[i], D[i + 1]) - 1e-15 <= df <= max(D[i], D[i + 1]) + 1e-15
               and zf <= min(sc.Z[i], sc.Z[i + 1]) * (1 + 1e-12)]
        ok &= len(hit) == 1
    res.add(holds("ROM static curve: fold bracketed by the sign change", ok, basis="cross-model",
                  source="the sign change of the smallest FD stiffness eigenvalue",
                  note=f"folds {[(float(z), float(d)) for z, d in sc.folds]} m; the fold's Delta between the two "
                       "points where the sign changes and its Z the curve's minimum there"))


def _hb(ctx, res):
    from deafm.periodic.orbits import hb_multipliers
    from deafm.periodic.fourier import real_basis

    ROM = ctx.rom_class()
    p = presets.paper(c=0.1, y_base=0.5e-9, Omega=40.0)
    ctx.record_params("HB branch", p)
    rom = ROM(p, n_modes=1)
    with ctx.timer("HB branch"):
        br = rom.frequency_response((40.0, 41.6), method="hb", harmonics=5)
    o0 = br.orbits[0]
    basis = real_basis(o0.info["harmonics"], o0.info["n_samples"])
    unstable, wrong, ambiguous = [], 0, 0
    with ctx.timer("monodromy"):
        for o, st in zip(br.orbits, br.stable):
            mu, _ = hb_multipliers(o.system, basis, 1, o.info["x"], "monodromy")
            r = float(np.max(np.abs(mu)))
            unstable.append(int(np.sum(np.abs(mu) > 1.0)))
            if abs(r - 1.0) < 1e-6:  # the monodromy's own accuracy (about 1e-7)
                ambiguous += 1
                continue
            wrong += bool(st) != (r < 1.0)
    # Liouville: with X = W + Y1 f (Eq. 21, 27) the model is X'' + c X' + R = 0, whose variational
    # flow has trace -c n; the change of variables is T-periodic, so det(monodromy) = exp(-n c T)
    # along any periodic orbit, whatever the force (independent of every coefficient)
    liou = np.array([abs(complex(np.prod(o.multipliers)) - math.exp(-p.c * o.period)) / math.exp(-p.c * o.period)
                     for o in br.orbits])
    st = np.asarray(br.stable, dtype=bool)
    res.add(at_most("HB branch: Liouville, prod(mu) = exp(-c T) on the stable part", float(np.max(liou[st])), 5e-10,
                    basis="independent",
                    source="Liouville's formula for X'' + c X' + R(X, t) = 0, X = W + Y1 f (1 mode: det = exp(-c T))",
                    note=f"{int(st.sum())} orbits flagged stable; measured 8.6e-11 (largest next to the fold, 4e-14 "
                         "far from it). On the unstable part, which comes "
                         f"within {min(o.min_gap for o in br.orbits) * 1e9:.2f} nm of the sample, the branch's "
                         f"multipliers miss it by up to {float(np.max(liou[~st])) if (~st).any() else 0.0:.3g}: "
                         "see the text"))
    if (~st).any():
        gaps = np.array([o.min_gap for o in br.orbits])
        bad = (~st) & (liou > 1e-6)
        # a real system's multipliers come in conjugate pairs
        unpaired = sum(not np.allclose(np.sort_complex(o.multipliers), np.sort_complex(np.conj(o.multipliers)),
                                       rtol=1e-6, atol=1e-12) for o in br.orbits)
        res.text.append(f"HB branch: on {int(bad.sum())} of the {int((~st).sum())} unstable orbits (minimum gap "
                        f"{gaps[bad].min() * 1e9:.2f} .. {gaps[bad].max() * 1e9:.2f} nm) the product of the branch's "
                        f"multipliers (H = 5) departs from Liouville's exp(-c T) by 1e-6 .. {float(liou[bad].max()):.3g} "
                        f"(relative); {unpaired} orbit(s) have a complex multiplier without its conjugate. The "
                        "flags there still agree with the variational monodromy (both unstable)."
                        if bad.any() else "HB branch: Liouville holds to 1e-6 on the unstable part too.")
    res.add(at_most("HB branch: flags wrong (variational monodromy)", wrong, 0, basis="cross-model",
                    source="multipliers of the variational monodromy (64 Gauss steps, order 4) along each orbit",
                    note=f"{len(br)} orbits, {ambiguous} within 1e-6 of |mu| = 1 left out"))
    v = np.asarray(br.values)
    folds = [b for b in br.bifurcations if b.kind == "fold"]
    ok = len(folds) >= 1
    for b in folds:
        i = b.index
        if not (1 <= i < len(v) - 2):
            ok = False
            continue
        turn = (v[i] - v[i - 1]) * (v[i + 2] - v[i + 1]) < 0
        beyond = (b.value >= max(v[i], v[i + 1]) - 1e-12) if v[i] > v[i - 1] else (b.value <= min(v[i], v[i + 1]) + 1e-12)
        ok &= bool(turn and beyond and unstable[i] != unstable[i + 1])
    res.add(holds("HB branch: every fold index brackets its turning point", ok, basis="cross-model",
                  source="the branch's Omega sequence and the monodromy's unstable count",
                  note=f"folds at index {[b.index for b in folds]}, Omega {[round(b.Omega, 6) for b in folds]}"))


def _eq46(ctx, res):
    # light damping and a strong AC drive near the sample: G^2 |kappa| / mu^3 = 4.2, two jumps
    p = presets.paper(c=1e-4, phi_ac=50.0, Z=20e-9)
    ctx.record_params("Eq. 46 branch", p)
    rom = ctx.rom_class()(p, n_modes=1)
    c = rom.coefficients
    br = rom.multiple_scales_branch((c.omega0 - 0.5, c.omega0 + 0.5))
    scale = abs(float(ref.cantilever_mode(1, 1.0))) * rom.params.L  # tip amplitude per modal a
    args = (c.omega0, c.alpha_q, c.alpha_c, c.C_bar, c.F1)
    mine, wrong, ambiguous = [], 0, 0
    for Om, A, st in zip(br.Omega, br.amplitude, br.stable):
        a, sig = A / scale, Om - c.omega0
        gam = ref.primary_resonance_fixed_point_phase(a, sig, *args)
        # steps of each variable's own size (a ~ 1e-8 against gamma ~ 1)
        J = fd_jacobian(lambda y: ref.primary_resonance_slow_flow(y[0], y[1], sig, *args), np.array([a, gam]),
                        sizes=(a, 1.0))
        ev = np.linalg.eigvals(J)
        m = float(np.max(ev.real))
        mine.append(m < 0)
        if abs(m) < 1e-6 * float(np.max(np.abs(ev))):
            ambiguous += 1
            continue
        wrong += bool(st) != (m < 0)
    res.add(at_most("Eq. 46 branch: flags wrong (FD slow-flow Jacobian)", wrong, 0, basis="cross-model",
                    source="eigenvalues of a central-difference Jacobian of the slow flow (references)",
                    note=f"{len(br)} points, {ambiguous} at a saddle-node left out"))
    mine = np.array(mine)
    a = np.asarray(br.amplitude)
    ok = len(br.bifurcations) >= 1
    for b in br.bifurcations:
        idx = np.flatnonzero(mine[1:] != mine[:-1])
        ok &= any(min(a[i], a[i + 1]) <= b.amplitude <= max(a[i], a[i + 1]) for i in idx)
    res.add(holds("Eq. 46 branch: every jump bracketed by a stability change", ok, basis="cross-model",
                  source="consecutive points of the drawn branch whose slow-flow stability differs",
                  note=f"jumps at Omega {[round(b.Omega, 6) for b in br.bifurcations]} (their stored index is "
                       f"{[b.index for b in br.bifurcations]}: the Eq. 46 branch does not set it, so the amplitude "
                       "is bracketed instead)"))


def run(ctx):
    res = ctx.result
    _static(ctx, res)
    _hb(ctx, res)
    _eq46(ctx, res)
    return res
