"""Shared machinery of the frequency-response cases fig06-fig09 (not a case itself).

The curves are Eq. 46 (corrected: alpha_c in kappa, (C/2)^2; and as printed: alpha_q in kappa,
C^2) from the ROM's :meth:`~deafm_rom.rom.ROM.frequency_response`. They are checked against
steady states computed here from time integration, by shooting: the periodic orbit of period
2 pi / Omega of the single-mode Taylor model is found by Newton on the stroboscopic map (each
evaluation is a DOP853 integration over one forcing period), and its first-harmonic amplitude is
compared with the formula. Two models are shot:

* Eq. 45 itself, W'' + C W' + omega0^2 W + alpha_q W^2 + alpha_c W^3 = F1 cos(Omega t)
  + (F2 + F3) cos(Omega t) W -- the equation Eq. 46 claims to solve (errata 4, 5, 6);
* Eq. 42 in Taylor form, i.e. with the V_AC^2 cos^2 terms that Eq. 43 drops (erratum 8):
  + (V_DC V_AC^2 cos^2(Omega t) / M) [(Y10 + B Y11) W + A Y11] moved to the left-hand side.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from ..checks import at_most, close
from ._common import finish
from ._common import worst as _worst

N_HARM = 64  # samples per period for the first-harmonic amplitude


def eq46_amplitudes(sigma, omega0, alpha_q, alpha_c, C, F1, printed=False):
    """All positive amplitudes a with [(mu)^2 + (sigma - kappa a^2)^2] a^2 = G^2 (Eq. 46), where
    mu = C/2 (corrected) or C (printed), kappa with alpha_c (corrected) or alpha_q (printed)."""
    ac = alpha_q if printed else alpha_c
    kap = (9 * ac * omega0**2 - 10 * alpha_q**2) / (24 * omega0**3)
    mu = C if printed else C / 2
    G = F1 / (2 * omega0)
    # in u = a^2: kappa^2 u^3 - 2 sigma kappa u^2 + (mu^2 + sigma^2) u - G^2 = 0; scale u by G/|sigma|+mu
    us = (abs(G) / max(abs(sigma) + mu, 1e-300)) ** 2
    r = np.roots([kap**2 * us**3, -2 * sigma * kap * us**2, (mu**2 + sigma**2) * us, -G**2])
    u = np.sort(r[(np.abs(r.imag) <= 1e-8 * np.abs(r)) & (r.real > 0)].real) * us
    return np.sqrt(u)


def cubic_rhs(co, Omega, vac2=None, parametric=True):
    """Right-hand side of Eq. 45 (and, with ``vac2`` = (coefficient of W, constant), the V_AC^2
    terms); ``parametric=False`` drops (F2 + F3) cos(Omega t) W, as Eq. 46 does (erratum 6)."""
    om2, aq, ac, C, F1 = co.omega0**2, co.alpha_q, co.alpha_c, co.C_bar, co.F1
    F23 = co.F2 + co.F3 if parametric else 0.0

    def f(t, y):
        W, V = y
        cs = math.cos(Omega * t)
        acc = -C * V - om2 * W - aq * W * W - ac * W**3 + F1 * cs + F23 * cs * W
        if vac2 is not None:
            acc -= cs * cs * (vac2[0] * W + vac2[1])
        return [V, acc]

    return f


def vac2_terms(rom):
    """(k2, f2): Eq. 42's V_DC V_AC^2 cos^2 terms per unit mass, k2 W + f2 (from Eq. 32-33)."""
    c, nd = rom.coefficients, rom.nd
    y = c.Y
    s = nd.V_DC * nd.V_AC**2 / c.M
    return s * (y["Y10"] + c.B * y["Y11"]), s * c.A * y["Y11"]


def shoot(f, Omega, y0, scale):
    """Periodic orbit of period 2 pi / Omega by Newton on the stroboscopic map; returns the
    first-harmonic amplitude, the residual and the iterations. ``scale`` sets the size of W."""
    T = 2 * math.pi / Omega
    # the map from t = T to 2 T is the map from 0 to T (T-periodic forcing); starting at T keeps
    # scipy's first-step logic away from denormals at t = 0
    tt = T + np.linspace(0.0, T, N_HARM + 1)[:-1]

    def P(y):
        s = solve_ivp(f, (T, 2 * T), y, method="DOP853", rtol=1e-12, atol=1e-12 * scale, t_eval=tt)
        end = solve_ivp(f, (T, 2 * T), y, method="DOP853", rtol=1e-12, atol=1e-12 * scale)
        return end.y[:, -1], s.y[0]

    y = np.array(y0, dtype=float)
    sc = np.array([scale, scale * Omega])
    for it in range(12):
        Py, _ = P(y)
        r = Py - y
        if np.max(np.abs(r / sc)) < 1e-10:
            break
        J = np.empty((2, 2))
        for j in range(2):
            dy = np.zeros(2)
            dy[j] = 1e-6 * sc[j]
            J[:, j] = (P(y + dy)[0] - Py) / dy[j]
        y = y - np.linalg.solve(J - np.eye(2), r)
    Py, W = P(y)
    res = float(np.max(np.abs((Py - y) / sc)))
    a1 = 2.0 * abs(np.sum(W * np.exp(-1j * Omega * (tt - T)))) / N_HARM
    return a1, res, it


def trend(ctx, key, absolute=False):
    """The per-variant values ``key`` ('kappa', 'peak C=0.1', ...) of the last :func:`frc_case` run,
    in variant order (``absolute``: their magnitudes)."""
    vals = [v.get(key) for v in ctx.frc_trend.values()]
    return [abs(x) for x in vals] if absolute else vals


def frc_case(ctx, variants, label_fmt, title, values=""):
    """Run one figure: ``variants`` = [(label, params), ...]; curves for C = 0 and C = 0.1 (the
    paper's two panels), shooting checks on the damped panel and two detunings of the undamped one.
    ``values``: a sentence saying which parameter values were chosen where the paper prints none."""
    res = ctx.result
    ROM = ctx.rom_class()
    sigmas = (-0.1, 0.0, 0.1) if ctx.quick else (-0.2, -0.1, -0.05, 0.0, 0.05, 0.1, 0.2)
    curves = []
    trend = {}
    if ctx.quick and len(variants) > 2:
        variants = [variants[0], variants[-1]]
    worst = {"corrected": 0.0, "printed_peak": [], "vac2_shift": []}
    table = []
    for label, p0 in variants:
        ctx.record_params(label, p0)
        for c_val in (0.0, 0.1):
            rom = ROM(p0.replace(c=c_val))
            co = rom.coefficients
            with ctx.timer("Eq. 46 curves"):
                fr = rom.frequency_response()
                frp = rom.frequency_response(printed=True)
            curves.append((label, c_val, fr, frp))
            trend.setdefault(label, {})["kappa"] = fr.kappa
            trend[label]["kappa printed"] = frp.kappa
            trend[label]["omega0"] = co.omega0
            trend[label][f"peak C={c_val:g}"] = float(eq46_amplitudes(0.0, co.omega0, co.alpha_q, co.alpha_c,
                                                                     co.C_bar, co.F1)[0]) if c_val > 0 else None
            sig_list = sigmas if c_val > 0 else (-0.1, 0.1)
            if ctx.quick and c_val == 0:
                sig_list = (0.1,)
            G = co.F1 / (2 * co.omega0)
            scale = abs(G) / (0.05 if c_val > 0 else 0.1)
            for s in sig_list:
                Om = co.omega0 + s
                a_corr = eq46_amplitudes(s, co.omega0, co.alpha_q, co.alpha_c, co.C_bar, co.F1)
                a_prt = eq46_amplitudes(s, co.omega0, co.alpha_q, co.alpha_c, co.C_bar, co.F1, printed=True)
                with ctx.timer("shooting (Eq. 45)"):
                    a_num, r, _ = shoot(cubic_rhs(co, Om), Om, [a_corr[0], 0.0], scale)
                    a_np, r2, _ = shoot(cubic_rhs(co, Om, parametric=False), Om, [a_corr[0], 0.0], scale)
                worst["residual"] = _worst(worst.get("residual", 0.0), r, r2)
                worst["corrected"] = _worst(worst["corrected"], abs(a_corr[0] / a_np - 1))
                worst["parametric"] = _worst(worst.get("parametric", 0.0), abs(a_corr[0] / a_num - 1))
                # the small-amplitude root: the branch a steady state near rest follows (with C = 0 the
                # formula also has roots near the backbone kappa a^2 = sigma, far from this forcing)
                table.append([label, c_val, s, a_np, a_num, a_corr[0], a_prt[0], max(r, r2)])
                if c_val == 0 and s == 0.1:
                    trend[label]["a(sigma=0.1) C=0"] = a_num
                if c_val > 0 and s == 0.0:
                    worst["printed_peak"].append(a_prt[0] / a_num)
                    with ctx.timer("shooting (Eq. 42 with V_AC^2)"):
                        a2, _, _ = shoot(cubic_rhs(co, Om, vac2_terms(rom)), Om, [a_num, 0.0], scale)
                    worst["vac2_shift"].append(a2 / a_num)
                    # the mean of cos^2 is 1/2: omega0^2 rises by k2/2, omega0 by ~k2 / (4 omega0)
                    worst.setdefault("vac2_domega", []).append(vac2_terms(rom)[0] / (4 * co.omega0))
    res.add(at_most("shooting: worst periodicity residual (scaled)", worst["residual"], 1e-8,
                    source="definition of a periodic orbit: P(y) = y", note="Newton stops at 1e-10; 1e-8 "
                    "rejects an unconverged orbit"))
    res.add(close("corrected Eq. 46 vs shooting of Eq. 45 without (F2+F3) cos W, worst rel. error",
                  worst["corrected"], 0.0, atol=5e-3,
                  source="periodic steady state of Eq. 45 (parametric term dropped, as Eq. 46 assumes) by shooting",
                  note="first-order multiple scales: at detuning sigma the neglected terms are O(sigma / (2 omega0)) "
                       "<= 3.6e-3 for |sigma| <= 0.2, omega0 >= 28 (ell = 0.01 L); the nonlinear terms are 1e-12 at a ~ 1e-9"))
    res.add(close("corrected Eq. 46 vs shooting of the full Eq. 45, worst rel. error", worst["parametric"], 0.0,
                  atol=5e-2, source="periodic steady state of Eq. 45 by shooting",
                  note="erratum 6: the parametric term (F2 + F3) cos W shifts the resonance at second order, "
                       "by ~F2^2 / omega0^3 ~ 5e-4 against a half-width C/2 = 0.05; measured <= 1.8e-2 for the "
                       "paper's parameter ranges, 5e-2 bounds 'a second-order correction'"))
    ratio = float(np.mean(worst["printed_peak"]))
    res.add(close("printed Eq. 46 peak / shooting peak (C = 0.1)", ratio, 0.5, rtol=2e-2,
                  source="periodic steady state of Eq. 45 by shooting",
                  note="erratum 5: C^2 in place of (C/2)^2 halves the peak amplitude G/mu; the parametric term moves "
                       "the peak by < 2e-4 (table), 2e-2 still tells 0.5 from 1 decisively"))
    ctx.frc_trend = trend
    bend = [abs(v["kappa"]) * v["peak C=0.1"] ** 2 / 0.05 for v in trend.values() if v.get("peak C=0.1")]
    res.text.append("How much the curves bend: at the damped peak, |kappa| a^2 / (C/2) = "
                    + ", ".join(f"{b:.1e}" for b in bend) + " -- the backbone shift is that fraction of the "
                    "half-width, so the computed curves are symmetric linear resonances; any visible softening or "
                    "jump in a figure drawn from Eq. 46 with these parameters would need a forcing F1 many orders "
                    "larger than Eq. 44 gives (F1 is proportional to the tip force A, erratum 6).")
    res.tables.append({"title": "Trends across the variants (kappa of Eq. 39/46, corrected)",
                       "columns": ["variant", "omega0", "kappa", "peak a, C = 0.1 (Eq. 46)",
                                   "a at sigma = 0.1, C = 0 (shooting)"],
                       "rows": [[k, v["omega0"], v["kappa"], v.get("peak C=0.1"), v.get("a(sigma=0.1) C=0")]
                                for k, v in trend.items()]})
    res.tables.append({"title": "First-harmonic amplitude: shooting of Eq. 45 vs Eq. 46",
                       "columns": ["variant", "C", "sigma", "shooting a (no F2+F3)", "shooting a (Eq. 45)",
                                   "Eq. 46 corrected", "Eq. 46 printed", "shooting residual"], "rows": table})
    v2 = worst["vac2_shift"]
    res.departures["E5"] = (f"{title}: at resonance (C = 0.1) the printed C^2 gives {ratio:.4f} x the steady-state "
                            f"amplitude of Eq. 45; the corrected (C/2)^2 is within {worst['corrected']:.1e} of the steady "
                            "state at every detuning checked.")
    k_c, k_p = [v["kappa"] for v in trend.values()], [v["kappa printed"] for v in trend.values()]
    res.departures["E4"] = (f"{title}: kappa corrected (alpha_c) = " + ", ".join(f"{x:.4g}" for x in k_c)
                            + "; as printed (alpha_q in place of alpha_c) = " + ", ".join(f"{x:.3g}" for x in k_p)
                            + f" -- the misprint {'reverses the sign of' if k_c[0] * k_p[0] < 0 else 'keeps the sign of'} "
                            f"the backbone and makes it {abs(k_p[0] / k_c[0]):.0e} times as strong. With "
                            "amplitudes ~1e-9, |kappa| a^2 / (C/2) = " + ", ".join(f"{b:.1e}" for b in bend)
                            + ": the curves are linear resonances either way and the misprint changes nothing "
                            "visible here; the corrected kappa is the one Eq. 39 and the backbone runs support (fig05).")
    res.departures["E6"] = (f"{title}: F1 = {co.F1:.3e} (proportional to the tip force A) against F2 + F3 = "
                            f"{co.F2 + co.F3:.4g}; with the parametric term included the steady state departs from the "
                            f"F1-only formula by up to {worst['parametric']:.1e} (without it: {worst['corrected']:.1e}): "
                            "at primary resonance it is a second-order effect, largest on the flanks.")
    res.departures["E8"] = (f"{title}: keeping the V_AC^2 terms of Eq. 42 changes the resonant amplitude by the factor "
                            + ", ".join(f"{x:.3f}" for x in v2) + " (the mean V_DC V_AC^2/2 stiffening moves the "
                            "resonance by " + ", ".join(f"{x:.4f}" for x in worst["vac2_domega"])
                            + " against a half-width C/2 = 0.05).")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    sg = np.linspace(-0.3, 0.3, 601)
    for label, c_val, fr, frp in curves:
        ax = axes[0 if c_val == 0 else 1]
        color = None
        for printed, style, src in ((False, ".", fr), (True, "+", frp)):
            pts = []
            for s_ in sg:
                k_, m_ = src.kappa, src.mu
                r = np.roots([k_**2, -2 * s_ * k_, m_**2 + s_**2, -src.G**2]) if k_ != 0 else \
                    np.array([src.G**2 / (m_**2 + s_**2)])
                u = r[(np.abs(r.imag) <= 1e-8 * np.abs(r)) & (r.real > 0)].real
                pts += [(s_, math.sqrt(x)) for x in u if 1e-12 < math.sqrt(x) < 1e-8]
            if pts:
                x_, y_ = np.array(pts).T
                ln = ax.semilogy(x_, y_, style, ms=1.5 if style == "." else 2.5, mew=0.5, color=color,
                                 label=f"{label}, {'printed' if printed else 'corrected'}")
                color = ln[0].get_color()
    for row in table:
        axes[0 if row[1] == 0 else 1].semilogy(row[2], row[4], "kx")
    for ax, cv in zip(axes, (0, 0.1)):
        ax.set_title(f"C = {cv}: Eq. 46 corrected (.) and as printed (+); x: shooting of Eq. 45", fontsize=8)
        ax.set_xlabel("sigma = Omega - omega0 (nondimensional detuning)")
        ax.set_ylabel("a, first-harmonic amplitude of W")
        ax.legend(fontsize=6, markerscale=4)
    finish(ctx, fig, "frc", f"{title}: frequency response (single-mode ROM, Eq. 45-46)")
    res.text.append(f"{title}. Variants: " + ", ".join(label for label, _ in variants) + ". '.': Eq. 46 corrected "
                    "(alpha_c, (C/2)^2); '+': Eq. 46 as printed (alpha_q, C^2). The FE is not run here: a steady "
                    "state at C = 0.1 needs ~200 time units (e^(-C t/2) to 1e-4), i.e. ~1e5 FE steps per frequency; "
                    "the PDE's side of the resonance (omega0, the parametric coefficient) is checked in "
                    "linear-frequencies, formulations and fig10.")
    if values:
        res.text.append(values)
    return res
