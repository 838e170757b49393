"""AM-AFM approach curves: the tip's first-harmonic amplitude and phase against the separation Z,
continued by harmonic balance (``approach_curve``), at ``presets.tapping()``: the paper's lever
driven at the holder at its first resonance (free amplitude 10 nm, Q = 100), DMT contact.

The paper's lever is soft (static tip stiffness ~0.17 N/m): k A = 1.7 nN at A = 10 nm is far
below the DMT adhesion H R / (6 a0^2) = 18 nN, so it does not tap. Approaching, the attraction
softens the resonance and the amplitude falls smoothly from 10 nm to ~0.2 nm at Z ~ 2 nm; there the
period-1 orbit loses stability (a period doubling, then a fold: the dynamic jump to contact) and
the tip is stuck on the sample (gap below a0, a ~0.06 nm oscillation) -- a second stable branch,
traced up from Z_near. On retract the stuck state survives to the pull-off, tens of nm away: the
window between the jump-in and the pull-off is bistable. Under "vdw" the same branch ends at the
fold: past it the tip reaches the contact distance, where Eq. 9 is singular (stated, not an error).

References: the exact linear clamped-free beam's base transmissibility at the preset's drive,
computed from the Params fields in :mod:`verification.references` (independent; the preset's own
10 nm calibration uses the same modal formula as the one-mode ROM and is not a reference); the FE (16 elements) against the ROM with 1 and 2 modes (cross-model);
a time-domain approach ramp (BDF, ``ROM.simulate(Z_ramp=...)``) against the continued fold
(cross-model: another solver of the same model).
"""

from __future__ import annotations

import math

import numpy as np

from ..checks import close, holds, within
from ..references import base_excited_tip, groups, tip_spring
from ._common import finish

ID = "approach-curve"
TITLE = ("AM approach curves: amplitude and phase vs Z, jump into contact and bistability (ROM 1-2 modes, FE), "
         "ramp vs fold")
ORDER = 158
COST = lambda quick: 2.0 if quick else 9.0  # rough run time (s), quick / full (measured 1.7 and 8.5 s)
WINDOW = (3e-9, 1.5e-9)  # the jump into contact lies near 1.95 nm
Z_FREE = 60e-9  # the preset's Z: far from the sample
N_FE = 16
FE_WINDOW = (2.6e-9, 1.9e-9)  # the FE only around the fold and Z = 2.5 nm (its cost: ~0.4 s a point)
RAMP_PERIODS = 60
RTOL_FREE = 1.5e-3  # measured 3.6e-4 (see the check's note)


def CHECKS(quick):
    out = ["ROM (4 modes) free amplitude at Z = 60 nm vs the exact beam's linear transmissibility",
           "ROM free phase lag at resonance within 5 degrees of 90",
           "ROM dmt: the approach jumps once, into the stuck state (gap < a0), at or above the fold",
           "ROM dmt: bistable window -- the retract stays stuck up to the window's top (pull-off beyond)",
           "ROM vdw: the approach ends at the fold (jump to contact, the law singular past it)"]
    if not quick:
        out += ["ROM (2 modes) vs FE: jump-in fold location",
                "ROM (1 mode) vs FE: jump-in fold location",
                "ROM (2 modes) vs FE: amplitude and phase at Z = 2.5 nm",
                "ROM vdw: a slow approach ramp reaches contact just past the continued fold"]
    return tuple(out)


def _fold(c):
    return c.folds[0] if c.folds else (float("nan"), float("nan"))


def run(ctx):
    from deafm import presets

    res = ctx.result
    ROM = ctx.rom_class()
    p = presets.tapping()
    ctx.record_params("tapping", p)
    H = 7 if ctx.quick else 9
    step = 0.1 if ctx.quick else 0.05  # ds_max: the arclength step as a fraction of the window
    with ctx.timer("ROM free orbit"):
        free = ROM(p.replace(Z=Z_FREE)).periodic_orbit(p.Omega, harmonics=5).observables()
    # the reference: the exact beam's base transmissibility at the preset's drive, from the Params
    # fields (verification.references), not the preset's own calibration formula
    G = groups(p.replace(Z=Z_FREE))
    a_lin = p.y_base * abs(base_excited_tip(p.Omega, G.beta2 * G.V_DC, G.eta, G.c, tip_spring(G.eta3, G.Z), "paper"))
    with ctx.timer("ROM free orbit"):
        free4 = ROM(p.replace(Z=Z_FREE), n_modes=4).periodic_orbit(p.Omega, harmonics=5).observables()
    res.add(close("ROM (4 modes) free amplitude at Z = 60 nm vs the exact beam's linear transmissibility",
                  free4.amplitude_m, a_lin, rtol=RTOL_FREE, units="m", basis="independent",
                  source="y_base |W(1) / Y| of the exact clamped-free beam with the voltage load and the linearised "
                         "tip spring at the preset's Omega and c (verification.references.base_excited_tip, groups)",
                  note=f"reference {a_lin * 1e9:.5f} nm; what is left: the 10 nm backbone softening (1.6e-4 of "
                       "omega1 in a half-power width of 5e-3) and the 4-mode truncation (3.7e-5 in the linear limit); "
                       f"measured 3.6e-4; the bound is 4x that. One mode: {free.amplitude_m * 1e9:.5f} nm "
                       f"({free.amplitude_m / a_lin - 1:+.1e}, its modal truncation of the voltage-loaded mode shape; "
                       "2 modes +1.1e-3). The old check compared the one-mode ROM with the preset's 10 nm, which "
                       "presets.tapping sizes with the same one-mode modal formula (not a reference)"))
    res.add(within("ROM free phase lag at resonance within 5 degrees of 90", free.phase_deg, 85.0, 95.0,
                   units="deg", basis="consistency", source="linear resonance: lag 90 degrees at Omega = omega1",
                   note="the softening backbone puts the drive slightly above the 10 nm resonance: a lag a few "
                        "degrees above 90 (atan(2 Q delta omega / omega))"))
    curves = {}
    for law in ("dmt", "vdw"):
        with ctx.timer(f"ROM approach curves ({law})"):
            curves[("ROM 1 mode", law)] = ROM(p.replace(force_law=law)).approach_curve(WINDOW, harmonics=H, ds_max=step)
    c, a0 = curves[("ROM 1 mode", "dmt")], p.a0
    zA, aA = _fold(c)
    app, ret = c.approach, c.retract
    landed = np.nonzero(app.jump)[0]
    ok = (len(app.jumps) == 1 and app.end == "range done" and app.jumps[0].Z >= zA
          and bool(np.all(app.min_gap[landed[0]:] < a0)))
    res.add(holds("ROM dmt: the approach jumps once, into the stuck state (gap < a0), at or above the fold", ok,
                  basis="consistency", source="the approach path of the continued branches",
                  note=f"jump at Z = {app.jumps[0].Z * 1e9:.4f} nm ({app.jumps[0].cause}) from "
                       f"{app.jumps[0].amplitude_from * 1e9:.3f} to {app.jumps[0].amplitude_to * 1e9:.3f} nm; "
                       f"fold at {zA * 1e9:.4f} nm" if app.jumps else "no jump found"))
    top = WINDOW[0]
    a_app = float(np.interp(2.5e-9, app.Z[::-1], app.amplitude[::-1]))
    a_ret = float(np.interp(2.5e-9, ret.Z, ret.amplitude))
    res.add(holds("ROM dmt: bistable window -- the retract stays stuck up to the window's top (pull-off beyond)",
                  ret.end == "range done" and not ret.jumps and bool(np.all(ret.min_gap < a0))
                  and abs(ret.Z[-1] - top) < 1e-15 and a_app > 5 * a_ret,
                  basis="consistency", source="the retract path from Z_near on the stuck branch",
                  note=f"at Z = 2.5 nm: {a_app * 1e9:.3f} nm approaching, {a_ret * 1e9:.4f} nm retracting; "
                       "the pull-off (adhesion 18 nN against the 0.17 N/m lever) lies beyond the window's top"))
    v = curves[("ROM 1 mode", "vdw")]
    zv = _fold(v)[0]
    res.add(holds("ROM vdw: the approach ends at the fold (jump to contact, the law singular past it)",
                  v.approach.end == "no stable state" and len(v.folds) == 1 and v.info["n_branches"] == 1,
                  basis="consistency", source="approach_curve under the singular law (no contact branch)",
                  note=f"the period-1 orbit loses stability at Z = {v.bifurcations[0][1] * 1e9:.4f} nm "
                       f"({v.bifurcations[0][0]}); fold at {zv * 1e9:.4f} nm; branch end: {v.end_reason}"))
    res.text.append(f"ROM (1 mode, H = {H}) dmt: jump-in fold at Z = {zA * 1e9:.4f} nm (amplitude "
                    f"{aA * 1e9:.4f} nm); {len(c)} points on {c.info['n_branches']} branches; free amplitude "
                    f"{free.amplitude_m * 1e9:.4f} nm, lag {free.phase_deg:.2f} deg.")
    if not ctx.quick:
        BeamFE = ctx.fe_class()
        with ctx.timer("ROM 2 modes approach curve"):
            curves[("ROM 2 modes", "dmt")] = ROM(p, n_modes=2).approach_curve(WINDOW, harmonics=H, ds_max=0.05)
        with ctx.timer(f"FE approach curve ({N_FE} elements)"):
            curves[("FE", "vdw")] = BeamFE(p.replace(force_law="vdw"), N_FE).approach_curve(
                FE_WINDOW, harmonics=5, ds_max=0.1)  # H = 7 moves the fold by < 1e-12
        fe = curves[("FE", "vdw")]
        zF = _fold(fe)[0]
        for label, key, tol in (("2 modes", ("ROM 2 modes", "dmt"), 2e-3), ("1 mode", ("ROM 1 mode", "dmt"), 2e-2)):
            res.add(close(f"ROM ({label}) vs FE: jump-in fold location", _fold(curves[key])[0], zF, rtol=tol,
                          units="m", basis="cross-model", source=f"FE, {N_FE} elements, H = 5 ('vdw': the same "
                          "orbit out of contact)",
                          note="the ROM's modal truncation of the static lift and the tip stiffness; 2 modes "
                               "resolve it to ~4e-4, 1 mode to ~1e-2"))
        r2 = curves[("ROM 2 modes", "dmt")]
        b0 = (r2.branch == 0) & r2.stable
        f0 = fe.stable & (np.arange(len(fe)) < np.argmin(fe.Z))
        za = 2.5e-9
        def at(c, m, y):  # a stable, Z-monotone part of a branch interpolated to za
            return float(np.interp(za, c.Z[m][::-1], y[m][::-1]))

        amp = (at(r2, b0, r2.amplitude), at(fe, f0, fe.amplitude))
        ph = (at(r2, b0, r2.phase), at(fe, f0, fe.phase))
        err = max(abs(amp[0] / amp[1] - 1), abs(ph[0] - ph[1]) / 90.0)
        res.add(close("ROM (2 modes) vs FE: amplitude and phase at Z = 2.5 nm", err, 0.0, atol=6e-3,
                      basis="cross-model", source=f"FE, {N_FE} elements, branch points interpolated to Z",
                      note=f"amplitude {amp[0] * 1e9:.4f} vs {amp[1] * 1e9:.4f} nm, phase {ph[0]:.3f} vs {ph[1]:.3f} "
                           "deg (the larger of the relative amplitude and phase/90 differences; the amplitude "
                           "falls steeply here, so the ~4e-4 fold offset moves it; measured 2.0e-3, bound 6e-3, was "
                           "2e-2)"))
        with ctx.timer("ROM vdw approach ramp (BDF)"):
            z_c, relax = _ramp(ROM, p.replace(force_law="vdw"), v)
        res.add(within("ROM vdw: a slow approach ramp reaches contact just past the continued fold", z_c,
                       zv - relax, zv, units="m", basis="cross-model",
                       source=f"ROM.simulate (BDF) with Z_ramp over {RAMP_PERIODS} drive periods from the stable "
                              "orbit at 2.4 nm",
                       note=f"contact at Z = {z_c * 1e9:.4f} nm, fold at {zv * 1e9:.4f} nm: the lag "
                            f"{(zv - z_c) * 1e9:.4f} nm must be below one amplitude relaxation time 2 / c of the ramp "
                            f"({relax * 1e9:.3f} nm); a jump before the fold would fail"))
        res.text.append(f"FE ({N_FE} elements) fold at {zF * 1e9:.4f} nm; ROM 2 modes "
                        f"{_fold(curves[('ROM 2 modes', 'dmt')])[0] * 1e9:.4f} nm, 1 mode {zA * 1e9:.4f} nm.")
    res.tables.append({"title": "Jump-in folds and jumps (nm)",
                       "columns": ["model", "law", "fold Z", "fold amplitude", "approach jumps", "branches", "end"],
                       "rows": [[m, law, _fold(cv)[0] * 1e9, _fold(cv)[1] * 1e9,
                                 "; ".join(f"{j.Z * 1e9:.4f} ({j.cause})" for j in cv.approach.jumps) or "-",
                                 cv.info["n_branches"], cv.approach.end] for (m, law), cv in curves.items()]})
    _figure(ctx, curves)
    return res


def _ramp(ROM, p, curve):
    """(Z at the contact event, one relaxation time of the ramp in Z) of an approach ramp from the
    stable branch-0 orbit nearest 2.4 nm down to 1.8 nm over RAMP_PERIODS drive periods (the
    relaxation time 2 / c of the amplitude envelope, times the ramp rate)."""
    cut = int(np.nonzero(~curve.stable)[0][0])
    k = int(np.argmin(np.abs(curve.Z[:cut] - 2.4e-9)))
    z0, z1 = float(curve.Z[k]), 1.8e-9
    t_end = RAMP_PERIODS * 2.0 * math.pi / p.Omega
    y0 = curve.orbits[k].info["state0"]
    tr = ROM(p.replace(Z=z0)).simulate(t_end, W0=float(y0[0]), Wdot0=float(y0[1]), Z_ramp=(z0, z1),
                                       t_eval=32 * RAMP_PERIODS + 1, rtol=1e-7)
    if tr.event is None or tr.event.kind != "contact":
        return float("nan"), 0.0
    return z0 + (z1 - z0) * tr.event.t / t_end, abs(z1 - z0) / t_end * 2.0 / p.nondim.c


def _figure(ctx, curves):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for (m, law), c in curves.items():
        c.plot(axes, label=f"{m}, {law}")
    axes[0].legend(fontsize=7)
    axes[0].set_yscale("log")
    finish(ctx, fig, "approach", "presets.tapping(): amplitude and phase lag vs Z (solid stable, dashed "
                                 "unstable, arrows: slow-approach jumps)")
