"""Fig. 10: forced response at Phi_dc = 100 V, Phi_ac = 20 V (erratum 7), Omega = 5, c = 0,
W(0) = 1e-4 -- time history, phase plane, Poincare map, FFT; ROM (Eq. 42, full model) and FE.

The quasi-periodicity is shown by numbers. Reference (derived here): W'' + omega^2 W = (F2 + F3)
cos(Omega t) W + F1 cos(Omega t) with W = a cos(omega t) to first order has the response lines
omega (free, amplitude a), omega +- Omega (parametric sidebands) with amplitude ratios
b+-/a = (F2 + F3) / (2 (omega^2 - (omega +- Omega)^2)), and the forced line Omega of amplitude
F1 / (omega^2 - Omega^2) ~ 1e-12 (invisible beside a = 1e-4). omega itself is the linear
frequency with the mean voltage V_DC (1 + V_AC^2 / 2) (Eq. 42 keeps V_AC^2, erratum 8), lowered by
the backbone shift kappa a^2 of Eq. 39. Two incommensurate base frequencies omega and Omega make
the stroboscopic (period 2 pi / Omega) points lie on a closed curve -- an ellipse to first order.
At the strobe times t_k = k T, T = 2 pi / Omega, every line omega + j Omega takes the value of the
line omega (cos((omega + j Omega) k T) = cos(omega k T)), so W(t_k) = A cos(omega k T + phi) and
W'(t_k) = -B sin(omega k T + phi): in the plane (W / A, -W' / B) the points turn rigidly by omega T
(mod 2 pi) per forcing period -- the rotation number omega / Omega measured from the map itself.
"""

from __future__ import annotations

import math

import numpy as np

from .. import measure
from ..checks import at_least, at_most, close
from ..references import backbone_coefficient, groups, single_mode_coefficients
from ._common import fe_run_frequency, finish, paper, sci

ID = "fig10"
TITLE = "Fig. 10: forced response at Omega = 5 (quasi-periodic): spectral lines, Poincare points, ROM and FE"
ORDER = 100
COST = lambda quick: 3.4 if quick else 10.0  # rough run time (s), quick / full: long cases start first (registry.case_cost)
OMEGA = 5.0
A0 = 1e-4
CHECKS = (
    "free line omega vs linear frequency at mean voltage + kappa a0^2", "sideband (omega + Omega) / a",
    "sideband (omega - Omega) / a", "residual after fitting the lines omega + k Omega (|k| <= 2), / a0",
    "Poincare points: rms residual of an ellipse fit", "Poincare points: largest angular gap (rad)",
    "Poincare points: largest deviation of the turn per forcing period from omega T (rad)",
    "rotation number omega/Omega distance from a ratio p/q with q <= 6",
    "FE free line vs ROM line corrected to the exact omega1 and the FE time step",
    "FE sideband ratio (omega + Omega) vs ROM",
)


def _lines(w):
    return [w + OMEGA, w - OMEGA, w + 2 * OMEGA, w - 2 * OMEGA]


def analyse(t, W, Wdot, guess):
    w = measure.refine_frequency(t, W, guess, _lines)
    amps, rms = measure.harmonic_fit(t, W, [w] + _lines(w))
    T = 2 * math.pi / OMEGA
    from scipy.interpolate import CubicSpline

    tk = np.arange(1, int(t[-1] / T) + 1) * T
    tk = tk[tk <= t[-1]]
    x, v = CubicSpline(t, W)(tk), CubicSpline(t, Wdot)(tk)
    return w, amps, rms, x, v


def compute_rom(ctx, rom, p):
    """The ROM run (Eq. 42) and what is measured on it: lines, amplitudes, Poincare-map geometry."""
    co, nd = rom.coefficients, rom.nd
    own = single_mode_coefficients(p)  # Eq. 28, 31-45 by our own quadrature (verification.references)
    G = groups(p)
    t_end = 10.0 if ctx.quick else 40.0
    t = np.linspace(0.0, t_end, int(t_end * 200) + 1)
    with ctx.timer("ROM full model BDF"):
        tr = rom.simulate(t_end, W0=A0, Wdot0=0.0, rtol=1e-8, atol=1e-15, t_eval=t)
    # the references from our own coefficients, not the ROM's
    w_lin = math.sqrt((own["K"] + G.V_DC * (1 + G.V_AC**2 / 2) * (own["Y10"] + own["B"] * own["Y11"])) / own["M"])
    kap = backbone_coefficient(own["omega0"], own["alpha_q"], own["alpha_c"])
    w_ref = w_lin + kap * A0**2
    w, amps, rms, x, v = analyse(tr.t, tr.W, tr.Wdot, w_ref)
    F23 = own["F2"] + own["F3"]
    d = {"tr": tr, "t_end": t_end, "w_lin": w_lin, "kappa": kap, "w_ref": w_ref, "w": w, "amps": amps, "rms": rms,
         "x": x, "v": v, "rp": F23 / (2 * (w**2 - (w + OMEGA) ** 2)), "rm": F23 / (2 * (w**2 - (w - OMEGA) ** 2))}
    # Poincare points: ellipse fit and angular coverage
    A = np.column_stack([x * x, x * v, v * v, x, v])
    pc = np.linalg.lstsq(A, np.ones_like(x), rcond=None)[0]
    d["ell_res"] = float(np.sqrt(np.mean((A @ pc - 1) ** 2)))
    ia, ib = np.linalg.lstsq(np.column_stack([x * x, v * v]), np.ones_like(x), rcond=None)[0]  # 1/A^2, 1/B^2
    step = np.diff(np.arctan2(-v * math.sqrt(ib), x * math.sqrt(ia)))
    d["rot_dev"] = float(np.max(np.abs(np.remainder(step - w * 2 * math.pi / OMEGA + math.pi, 2 * math.pi) - math.pi)))
    ang = np.sort(np.mod(np.arctan2(-v / w, x), 2 * math.pi))
    d["gap"] = float(np.diff(np.concatenate([ang, [ang[0] + 2 * math.pi]])).max())
    return d


def add_rom_checks(res, d):
    w, amps = d["w"], d["amps"]
    res.add(
        close(CHECKS[0], w, d["w_ref"], rtol=3e-5, basis="independent",
              source="Eq. 33/37 with V = V_DC (1 + V_AC^2/2), Eq. 39 shift (derived in the docstring), with our "
                     "own quadrature of Eq. 28 (verification.references.single_mode_coefficients)",
              note="second-order parametric shift ~F23^2 / (8 omega Omega^2) ~ 1e-5 relative, not modelled; "
                   "measured 6.4e-6 (quick); 3e-5 is 4.7x that (was 1e-4)"),
        close(CHECKS[1], amps[1] / amps[0], abs(d["rp"]), rtol=3e-3, basis="independent",
              source="first-order parametric response b+/a = F23 / (2 (omega^2 - (omega+Omega)^2)), F23 from "
                     "our own quadrature",
              note="next order is (F23 / (4 omega Omega))^2 ~ 1e-3 relative; measured 7.7e-5 (quick); 3e-3 "
                   "bounds both sidebands (was 1e-2)"),
        close(CHECKS[2], amps[2] / amps[0], abs(d["rm"]), rtol=3e-3, basis="independent",
              source="first-order parametric response b-/a = F23 / (2 (omega^2 - (omega-Omega)^2)), F23 from "
                     "our own quadrature",
              note="next order ~1e-3 relative; measured 7.9e-4 (quick); 3e-3 is 3.8x that (was 1e-2)"),
        at_most(CHECKS[3], d["rms"] / A0, 1e-3, basis="consistency",
                source="two-frequency (quasi-periodic) motion: every line is a combination of omega and Omega",
                note="what is left are 3 omega harmonics of the quadratic/cubic terms, O(alpha_q a0 / omega0^2) "
                     "and O(alpha_c a0^2 / omega0^2) ~ 1e-4 of a0"),
        at_most(CHECKS[4], d["ell_res"], 1e-3, basis="consistency",
                source="invariant circle of a two-frequency motion (ellipse to first order)",
                note="same higher-harmonic content ~1e-4"),
        at_most(CHECKS[5], d["gap"], 2 * math.pi / 3, basis="consistency",
                source="irrational rotation number omega / Omega: the points spread round the curve",
                note=f"{len(d['x'])} points; a periodic orbit would repeat a few angles with gaps of 2 pi / q"),
        at_most(CHECKS[6], d["rot_dev"], 1e-3, basis="consistency",
                source="two-frequency motion: at t = k T all lines omega + j Omega alias onto omega "
                       "(derived in the module docstring), omega from the harmonic fit",
                note="what is left are the 2 omega, 3 omega harmonics (~1e-4 of a0, residual check) and the "
                     "axes of the fitted ellipse; measured 2e-4 rad"),
        at_least(CHECKS[7], min(abs(w / OMEGA - round(w / OMEGA * q) / q) for q in range(1, 7)), 1e-3,
                 basis="consistency", source="quasi-periodicity criterion (non-resonant frequency ratio)",
                 note="the ratio is 8.223...; a resonance p/q, q <= 6, would give a periodic orbit"),
    )


def compute_fe(ctx, p, nd, d):
    """The FE run beside the ROM: its free line and lines, and the ROM line it should show."""
    fe = ctx.fe_class()(p, n_elements=8)
    with ctx.timer("FE generalized-alpha"):
        tf = fe.simulate(2.5 if ctx.quick else 12.0, W0=A0)
    sel = np.isfinite(tf.W)
    wf, af, _, _, _ = analyse(tf.t[sel], tf.W[sel], tf.Wdot[sel], d["w"])
    # exact beam at the mean voltage V_DC (1 + V_AC^2/2) in place of the ROM's linear frequency
    w_pred = fe_run_frequency(nd, d["w"], d["w_lin"], tf.info["dt"], load_factor=1 + nd.V_AC**2 / 2)
    return {"tf": tf, "w": wf, "amps": af, "w_pred": w_pred}


def add_fe_checks(res, d, f):
    res.add(close(CHECKS[8], f["w"], f["w_pred"], rtol=3e-5, basis="cross-model",
                  source="the other model (ROM, Eq. 42), exact characteristic equation at the mean "
                         "voltage, trapezoidal-rule period error (references)",
                  note="left: the single-mode error of the backbone shift (2.5% of 3e-4, fig05), the "
                       "parametric second-order shift (~1e-5) and the line fit over a short FE run"),
            close(CHECKS[9], f["amps"][1] / f["amps"][0], d["amps"][1] / d["amps"][0], rtol=5e-2,
                  basis="cross-model", source="the other model (ROM)",
                  note="the ROM's parametric coefficient Y10 is a one-mode projection; the PDE's "
                       "follower-load modulation differs by the single-mode error of Y10 (~1e-2)"))


def plot(ctx, d, f):
    import matplotlib.pyplot as plt

    tr, w, x, v, t_end = d["tr"], d["w"], d["x"], d["v"], d["t_end"]
    fig, ax = plt.subplots(2, 2, figsize=(10, 6.5))
    t_zoom = 1.5  # ~10 periods: the ROM and FE curves stay distinguishable
    z = tr.t <= t_zoom
    ax[0, 0].plot(tr.t[z], tr.W[z], lw=0.9, label="ROM (Eq. 42, BDF)")
    zf = f["tf"].t <= t_zoom
    ax[0, 0].plot(f["tf"].t[zf], f["tf"].W[zf], lw=0.9, ls="--", label="FE (generalized-alpha)")
    ax[0, 0].set_title(f"time history, t in [0, {t_zoom:g}] of {t_end:g}", fontsize=8)
    ax[0, 0].set_xlabel("t (nondimensional, Eq. 18)")
    ax[0, 0].set_ylabel("W (modal amplitude)")
    ax[0, 0].set_ylim(-1.3 * A0, 1.8 * A0)  # room for the legend
    ax[0, 0].legend(fontsize=7, loc="upper center", ncol=2)
    ax[0, 1].plot(tr.W, tr.Wdot, lw=0.3)
    ax[0, 1].set_title(f"phase plane, ROM, t in [0, {t_end:g}]", fontsize=8)
    ax[0, 1].set_xlabel("W")
    ax[0, 1].set_ylabel("dW/dt")
    ax[1, 0].plot(x, v, "k.")
    ax[1, 0].set_title(f"Poincare map (stroboscopic, period 2 pi / Omega), ROM, {len(x)} points", fontsize=8)
    ax[1, 0].set_xlabel("W")
    ax[1, 0].set_ylabel("dW/dt")
    n = len(tr.t)
    win = np.hanning(n)
    spec = np.abs(np.fft.rfft((tr.W - tr.W.mean()) * win)) * 2 / win.sum()
    om_axis = 2 * math.pi * np.fft.rfftfreq(n, tr.t[1] - tr.t[0])
    ax[1, 1].semilogy(om_axis, spec, lw=0.8, label="ROM, Hann window")
    for i, fl in enumerate([w] + _lines(w)):
        ax[1, 1].axvline(fl, color="r", lw=0.5, ls="--", label="omega + k Omega, |k| <= 2" if i == 0 else None)
    ax[1, 1].set_xlim(0, 80)
    ax[1, 1].set_ylim(1e-13, 1e-3)
    ax[1, 1].set_title("amplitude spectrum of W", fontsize=8)
    ax[1, 1].set_xlabel("omega (nondimensional circular frequency)")
    ax[1, 1].set_ylabel("amplitude of W")
    ax[1, 1].legend(fontsize=7, loc="upper right")
    sci(ax[0, 0], ax[0, 1], ax[1, 0])
    finish(ctx, fig, "forced", f"Fig. 10: forced response, Phi_dc = 100 V, Phi_ac = 20 V, Omega = {OMEGA:g}, c = 0, "
                               f"W(0) = {A0:g} (quasi-periodic)")


def describe(res, co, d):
    w, amps, rp, rm = d["w"], d["amps"], d["rp"], d["rm"]
    res.tables.append({"title": "Spectral lines (harmonic least-squares fit of the ROM run)",
                       "columns": ["line", "frequency", "amplitude", "amplitude / a", "first-order prediction"],
                       "rows": [["omega", w, amps[0], 1.0, "-"], ["omega + Omega", w + OMEGA, amps[1], amps[1] / amps[0], abs(rp)],
                                ["omega - Omega", w - OMEGA, amps[2], amps[2] / amps[0], abs(rm)],
                                ["omega + 2 Omega", w + 2 * OMEGA, amps[3], amps[3] / amps[0], "2nd order"],
                                ["omega - 2 Omega", w - 2 * OMEGA, amps[4], amps[4] / amps[0], "2nd order"]]})
    res.text.append(
        f"The response is a free oscillation at omega = {w:.6f} (it never decays, c = 0) modulated by the AC "
        f"voltage: sidebands at omega +- Omega with {amps[1] / amps[0]:.4f} and {amps[2] / amps[0]:.4f} of the main "
        f"line, weaker ones at omega +- 2 Omega; the line at Omega itself (the forced response to F1 = {co.F1:.2e}) "
        f"is ~{abs(co.F1 / (w**2 - OMEGA**2)):.0e}, invisible. omega / Omega = {w / OMEGA:.5f} is not a low-order "
        f"ratio, so the motion is quasi-periodic: the {len(d['x'])} stroboscopic points lie on an ellipse (fit residual "
        f"{d['ell_res']:.1e}) with no angular gap above {d['gap']:.2f} rad, and each forcing period turns them by "
        f"omega T mod 2 pi = {math.remainder(w * 2 * math.pi / OMEGA, 2 * math.pi):.5f} rad to {d['rot_dev']:.1e} rad "
        "-- the paper's closed loop, now with numbers.")
    res.departures["E7"] = "Fig. 10 run with Phi_dc = 100 V, Phi_ac = 20 V (V_AC = 0.2), as the caption means."
    res.departures["E8"] = (f"Eq. 42's V_AC^2 term raises the mean voltage by V_AC^2/2 = 2%: the free line sits at "
                            f"{w:.5f}, against {co.omega0 + d['kappa'] * A0**2:.5f} without it; the measured line "
                            f"agrees with the V_AC^2-corrected value to {abs(w / d['w_ref'] - 1):.1e}.")


def run(ctx):
    res = ctx.result
    p = paper(ctx, "paper, Fig. 10", phi_dc=100.0, phi_ac=20.0, Omega=OMEGA, c=0.0)
    rom = ctx.rom_class()(p)
    d = compute_rom(ctx, rom, p)
    add_rom_checks(res, d)
    f = compute_fe(ctx, p, rom.nd, d)
    add_fe_checks(res, d, f)
    plot(ctx, d, f)
    describe(res, rom.coefficients, d)
    return res
