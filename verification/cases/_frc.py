"""Shared machinery of the frequency-response cases fig06-fig09 (not a case itself).

The curves are Eq. 46 (corrected: alpha_c in kappa, (C/2)^2; and as printed: alpha_q in kappa,
C^2) from the ROM's :meth:`~deafm_rom.rom.ROM.multiple_scales_response`. They are checked against
steady states computed here from time integration, by shooting: the periodic orbit of period
2 pi / Omega of the single-mode Taylor model is found by Newton on the stroboscopic map (each
evaluation is a DOP853 integration over one forcing period, with the variational equations for
the exact Jacobian), and its first-harmonic amplitude is compared with the formula. Two models are shot:

* Eq. 45 itself, W'' + C W' + omega0^2 W + alpha_q W^2 + alpha_c W^3 = F1 cos(Omega t)
  + (F2 + F3) cos(Omega t) W -- the equation Eq. 46 claims to solve (errata 4, 5, 6);
* Eq. 42 in Taylor form, i.e. with the V_AC^2 cos^2 terms that Eq. 43 drops (erratum 8):
  + (V_DC V_AC^2 cos^2(Omega t) / M) [(Y10 + B Y11) W + A Y11] moved to the left-hand side.

The right-hand sides take omega0, alpha_q, alpha_c, C_bar, F1, F2, F3 (and the V_AC^2 terms) from
our own quadrature of Eq. 28 and Eq. 31-45 in :mod:`verification.references`, not from the ROM's
``Coefficients``: the steady states are then a separate implementation of Eq. 45 (scipy's DOP853,
our coefficients), and the comparison with the package's Eq. 46 is independent. A shooting run
that does not converge raises (it is not a check: the shooter's own criterion verifies nothing).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from types import SimpleNamespace

from ..checks import close
from ..references import groups, single_mode_coefficients
from ._common import finish
from ._common import worst as _worst

N_HARM = 64  # samples per period for the first-harmonic amplitude


def package_amplitude(rom, sigma, printed=False):
    """The first-harmonic amplitude a at detuning ``sigma`` on the curve of
    :meth:`deafm_rom.rom.ROM.multiple_scales_response` (the package's Eq. 46, corrected or as printed).

    The package gives sigma(a) on two branches; this inverts it: the curve is sampled on a
    geometric grid of a about the linear-resonance amplitude G / sqrt(mu^2 + sigma^2), the first
    crossing of ``sigma`` (smallest a: the branch a steady state near rest follows) is bracketed on
    either branch and refined by Brent's method, each evaluation a call of the package's function.
    With damping the two branches join at the peak a_max = G / mu; a ``sigma`` between them there
    returns a_max."""
    from scipy.optimize import brentq

    probe = rom.multiple_scales_response(printed=printed, n=2)
    G, mu, a_max = probe.G, probe.mu, probe.info["a_max"]
    a_lin = G / math.hypot(mu, sigma)
    hi = a_max if a_max is not None else 100.0 * a_lin
    grid = np.geomspace(1e-3 * min(a_lin, hi), hi, 400)
    grid[-1] = hi
    fr = rom.multiple_scales_response(a=grid, printed=printed)
    roots = []
    for b in (0, 1):
        d = fr.sigma[b] - sigma
        idx = np.nonzero(d[:-1] * d[1:] <= 0)[0]
        if idx.size:
            i = int(idx[0])
            f = lambda a, b=b: float(rom.multiple_scales_response(a=np.array([a]), printed=printed).sigma[b, 0] - sigma)
            roots.append(grid[i] if d[i] == 0 else brentq(f, grid[i], grid[i + 1], xtol=1e-15 * a_lin, rtol=1e-14))
    if roots:
        return float(min(roots))
    if a_max is not None and fr.sigma[0, -1] <= sigma <= fr.sigma[1, -1]:
        return float(a_max)
    raise RuntimeError(f"ROM.multiple_scales_response has no amplitude at sigma = {sigma!r} (printed={printed})")


def cubic_rhs(co, Omega, vac2=None, parametric=True):
    """Right-hand side of Eq. 45 (and, with ``vac2`` = (coefficient of W, constant), the V_AC^2
    terms); ``parametric=False`` drops (F2 + F3) cos(Omega t) W, as Eq. 46 does (erratum 6).

    The state is (W, V) followed by the 2 x 2 variational matrix d(W, V)/d(W0, V0), row-major:
    the monodromy the shooting's Newton needs comes out of the same integration."""
    om2, aq, ac, C, F1 = co.omega0**2, co.alpha_q, co.alpha_c, co.C_bar, co.F1
    F23 = co.F2 + co.F3 if parametric else 0.0

    def f(t, y):
        W, V, a, b, c, d = y
        cs = math.cos(Omega * t)
        acc = -C * V - om2 * W - aq * W * W - ac * W**3 + F1 * cs + F23 * cs * W
        k = -om2 - 2.0 * aq * W - 3.0 * ac * W * W + F23 * cs  # d acc / dW
        if vac2 is not None:
            acc -= cs * cs * (vac2[0] * W + vac2[1])
            k -= cs * cs * vac2[0]
        # d/dt [[a, b], [c, d]] = [[0, 1], [k, -C]] [[a, b], [c, d]]
        return [V, acc, c, d, k * a - C * c, k * b - C * d]

    return f


def own_coefficients(p):
    """The single-mode groups of ``p`` (Eq. 28, 31-45) by our own quadrature
    (:func:`verification.references.single_mode_coefficients`), as attributes for :func:`cubic_rhs`."""
    return SimpleNamespace(**single_mode_coefficients(p))


def vac2_terms(p, co):
    """(k2, f2): Eq. 42's V_DC V_AC^2 cos^2 terms per unit mass, k2 W + f2 (from Eq. 32-33), with the
    groups of :func:`own_coefficients` ``co`` and V_DC, V_AC from the Params fields."""
    G = groups(p)
    s = G.V_DC * G.V_AC**2 / co.M
    return s * (co.Y10 + co.B * co.Y11), s * co.A * co.Y11


def shoot(f, Omega, y0, scale):
    """Periodic orbit of period 2 pi / Omega by Newton on the stroboscopic map P, with the exact
    Jacobian dP/dy0 from the variational equations integrated alongside (:func:`cubic_rhs`);
    returns the first-harmonic amplitude, the residual and the iterations. ``scale`` sets the
    size of W."""
    T = 2 * math.pi / Omega
    # the map from t = T to 2 T is the map from 0 to T (T-periodic forcing); starting at T keeps
    # scipy's first-step logic away from denormals at t = 0
    tt = T + np.linspace(0.0, T, N_HARM + 1)[:-1]
    # absolute tolerances: the state at 1e-12 of its size, the variational matrix (entries of
    # order 1, Omega and 1/Omega) at 1e-12 of each entry's size
    atol = 1e-12 * np.array([scale, scale * Omega, 1.0, 1.0 / Omega, Omega, 1.0])
    eye = [1.0, 0.0, 0.0, 1.0]

    def P(y, samples=False):
        # dense output changes nothing in the steps: the end state is the same, and the samples
        # of W over the period come from the same run
        s = solve_ivp(f, (T, 2 * T), [y[0], y[1], *eye], method="DOP853", rtol=1e-12, atol=atol,
                      dense_output=samples)
        return s.y[:2, -1], (s.sol(tt)[0] if samples else s.y[2:, -1].reshape(2, 2))

    y = np.array(y0, dtype=float)
    sc = np.array([scale, scale * Omega])
    for it in range(12):
        Py, M = P(y)
        r = Py - y
        if np.max(np.abs(r / sc)) < 1e-10:
            break
        y = y - np.linalg.solve(M - np.eye(2), r)
    Py, W = P(y, samples=True)
    res = float(np.max(np.abs((Py - y) / sc)))
    if not res < 1e-8:  # Newton stops at 1e-10; an unconverged orbit is an error, not a reference
        raise RuntimeError(f"shooting at Omega = {Omega!r} did not converge: scaled residual {res:.3g} after "
                           f"{it + 1} Newton steps")
    a1 = 2.0 * abs(np.sum(W * np.exp(-1j * Omega * (tt - T)))) / N_HARM
    return a1, res, it


def trend(ctx, key, absolute=False):
    """The per-variant values ``key`` ('kappa', 'peak C=0.1', ...) of the last :func:`frc_case` run,
    in variant order (``absolute``: their magnitudes)."""
    vals = [v.get(key) for v in ctx.frc_trend.values()]
    return [abs(x) for x in vals] if absolute else vals


#: The checks every frequency-response case makes (fig07-09 add their trend checks).
FRC_CHECKS = (
    "ROM.frequency_response (Eq. 46) vs shooting of Eq. 45 without (F2+F3) cos W, worst rel. error",
    "ROM.frequency_response (Eq. 46) vs shooting of the full Eq. 45, worst rel. error",
)


def _sigmas(ctx, c_val):
    if c_val > 0:
        return (-0.1, 0.0, 0.1) if ctx.quick else (-0.2, -0.1, -0.05, 0.0, 0.05, 0.1, 0.2)
    return (0.1,) if ctx.quick else (-0.1, 0.1)


def _plot_grid(rom, printed):
    """Amplitudes 1e-12..1e-8 (the figure's range); with damping up to the peak a_max, dense near it."""
    a_max = rom.multiple_scales_response(printed=printed, n=2).info["a_max"]
    g = np.geomspace(1e-12, 1e-8, 600)
    if a_max is None:
        return g
    near_peak = a_max * np.sin(np.linspace(0.05, 0.5 * np.pi, 600))  # dense where the curve is flat in a
    return np.unique(np.concatenate([g[g < a_max], near_peak]))


def compute(ctx, variants):
    """Curves (the package's Eq. 46) and steady states (shooting) for every variant and C = 0, 0.1.

    Returns ``(curves, trend, worst, table)``: ``curves`` = [(label, C, fr, fr_printed)], ``trend``
    per variant (kappa, omega0, peaks), ``worst`` the worst errors, ``table`` one row per point."""
    ROM = ctx.rom_class()
    curves, trend, table = [], {}, []
    worst = {"corrected": 0.0, "parametric": 0.0, "residual": 0.0, "printed_peak": [], "vac2_shift": [],
             "vac2_domega": []}
    for label, p0 in variants:
        ctx.record_params(label, p0)
        for c_val in (0.0, 0.1):
            rom = ROM(p0.replace(c=c_val))
            co = own_coefficients(p0.replace(c=c_val))  # the shooting's right-hand sides (not rom.coefficients)
            with ctx.timer("Eq. 46 curves (ROM.frequency_response)"):
                fr = rom.multiple_scales_response(a=_plot_grid(rom, False))
                frp = rom.multiple_scales_response(a=_plot_grid(rom, True), printed=True)
            curves.append((label, c_val, fr, frp))
            tr = trend.setdefault(label, {})
            tr.update({"kappa": fr.kappa, "kappa printed": frp.kappa, "omega0": co.omega0,
                       "F1": co.F1, "F23": co.F2 + co.F3})
            tr[f"peak C={c_val:g}"] = fr.info["a_max"]
            scale = abs(fr.G) / (0.05 if c_val > 0 else 0.1)
            for s in _sigmas(ctx, c_val):
                Om = co.omega0 + s
                with ctx.timer("Eq. 46 curves (ROM.frequency_response)"):
                    a_pkg = package_amplitude(rom, s)
                    a_prt = package_amplitude(rom, s, printed=True)
                with ctx.timer("shooting (Eq. 45)"):
                    a_num, r, _ = shoot(cubic_rhs(co, Om), Om, [a_pkg, 0.0], scale)
                    a_np, r2, _ = shoot(cubic_rhs(co, Om, parametric=False), Om, [a_pkg, 0.0], scale)
                worst["residual"] = _worst(worst["residual"], r, r2)
                worst["corrected"] = _worst(worst["corrected"], abs(a_pkg / a_np - 1))
                worst["parametric"] = _worst(worst["parametric"], abs(a_pkg / a_num - 1))
                table.append([label, c_val, s, a_np, a_num, a_pkg, a_prt, max(r, r2)])
                if c_val == 0 and s == 0.1:
                    tr["a(sigma=0.1) C=0"] = a_num
                if c_val > 0 and s == 0.0:
                    worst["printed_peak"].append(a_prt / a_num)
                    k2f2 = vac2_terms(p0, co)
                    with ctx.timer("shooting (Eq. 42 with V_AC^2)"):
                        a2, _, _ = shoot(cubic_rhs(co, Om, k2f2), Om, [a_num, 0.0], scale)
                    worst["vac2_shift"].append(a2 / a_num)
                    # the mean of cos^2 is 1/2: omega0^2 rises by k2/2, omega0 by ~k2 / (4 omega0)
                    worst["vac2_domega"].append(k2f2[0] / (4 * co.omega0))
    return curves, trend, worst, table


def add_checks(res, worst):
    """The checks of :data:`FRC_CHECKS`: the package's Eq. 46 against the shooting steady states."""
    res.add(close(FRC_CHECKS[0], worst["corrected"], 0.0, atol=5e-3, basis="independent",
                  source="periodic steady state of Eq. 45 (parametric term dropped, as Eq. 46 assumes) by "
                         "shooting (DOP853, Newton) with omega0, alpha_q, alpha_c, C, F1 of our own quadrature "
                         "(verification.references), against the package's multiple-scales curve "
                         "(deafm_rom.multiple_scales)",
                  note="first-order multiple scales: at detuning sigma the neglected terms are O(sigma / (2 omega0)) "
                       "<= 3.6e-3 for |sigma| <= 0.2, omega0 >= 28 (ell = 0.01 L); the nonlinear terms are 1e-12 at a ~ 1e-9; "
                       "measured 1.5e-3..2.0e-3 (quick)"))
    res.add(close(FRC_CHECKS[1], worst["parametric"], 0.0, atol=5e-2, basis="independent",
                  source="periodic steady state of the full Eq. 45 by shooting with the coefficients (F2 + F3 "
                         "included) of our own quadrature, against the package's multiple-scales curve",
                  note="erratum 6: the parametric term (F2 + F3) cos W shifts the resonance at second order, "
                       "by ~F2^2 / omega0^3 ~ 5e-4 against a half-width C/2 = 0.05; measured <= 1.8e-2 for the "
                       "paper's parameter ranges (quick: 7.7e-3..1.7e-2), 5e-2 bounds 'a second-order correction'"))


def describe(res, title, trend, worst, values=""):
    """Text, tables and the departures E4, E5, E6, E8 of a frequency-response case."""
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
    ratio = float(np.mean(worst["printed_peak"]))
    res.departures["E5"] = (f"{title}: at resonance (C = 0.1) the printed C^2 gives {ratio:.4f} x the steady-state "
                            f"amplitude of Eq. 45 (by algebra G/C against G/(C/2): one half); the corrected (C/2)^2 is "
                            f"within {worst['corrected']:.1e} of the steady state at every detuning checked.")
    k_c, k_p = [v["kappa"] for v in trend.values()], [v["kappa printed"] for v in trend.values()]
    res.departures["E4"] = (f"{title}: kappa corrected (alpha_c) = " + ", ".join(f"{x:.4g}" for x in k_c)
                            + "; as printed (alpha_q in place of alpha_c) = " + ", ".join(f"{x:.3g}" for x in k_p)
                            + f" -- the misprint {'reverses the sign of' if k_c[0] * k_p[0] < 0 else 'keeps the sign of'} "
                            f"the backbone and makes it {abs(k_p[0] / k_c[0]):.0e} times as strong. With "
                            "amplitudes ~1e-9, |kappa| a^2 / (C/2) = " + ", ".join(f"{b:.1e}" for b in bend)
                            + ": the curves are linear resonances either way and the misprint changes nothing "
                            "visible here; the corrected kappa is the one Eq. 39 and the backbone runs support (fig05).")
    last = list(trend.values())[-1]
    res.departures["E6"] = (f"{title}: F1 = {last['F1']:.3e} (proportional to the tip force A) against F2 + F3 = "
                            f"{last['F23']:.4g}; with the parametric term included the steady state departs from the "
                            f"F1-only formula by up to {worst['parametric']:.1e} (without it: {worst['corrected']:.1e}): "
                            "at primary resonance it is a second-order effect, largest on the flanks.")
    res.departures["E8"] = (f"{title}: keeping the V_AC^2 terms of Eq. 42 changes the resonant amplitude by the factor "
                            + ", ".join(f"{x:.3f}" for x in worst["vac2_shift"]) + " (the mean V_DC V_AC^2/2 stiffening "
                            "moves the resonance by " + ", ".join(f"{x:.4f}" for x in worst["vac2_domega"])
                            + " against a half-width C/2 = 0.05).")
    if values:
        res.text.append(values)


def plot(ctx, title, curves, table):
    """The two panels (C = 0, C = 0.1): the package's curves, corrected and printed, and the shooting points."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    for label, c_val, fr, frp in curves:
        ax = axes[0 if c_val == 0 else 1]
        color = None
        for printed, style, src in ((False, ".", fr), (True, "+", frp)):
            a_ = np.concatenate([src.a, src.a])
            x_ = np.concatenate([src.sigma[0], src.sigma[1]])
            keep = (np.abs(x_) <= 0.3) & (a_ > 1e-12) & (a_ < 1e-8)
            if keep.any():
                ln = ax.semilogy(x_[keep], a_[keep], style, ms=1.5 if style == "." else 2.5, mew=0.5, color=color,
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


def frc_case(ctx, variants, title, values=""):
    """Run one figure: ``variants`` = [(label, params), ...]; curves for C = 0 and C = 0.1 (the
    paper's two panels), shooting checks on the damped panel and on detunings of the undamped one.
    ``values``: a sentence saying which parameter values were chosen where the paper prints none."""
    res = ctx.result
    if ctx.quick and len(variants) > 2:
        variants = [variants[0], variants[-1]]
    curves, trend, worst, table = compute(ctx, variants)
    ctx.frc_trend = trend
    add_checks(res, worst)
    describe(res, title, trend, worst, values)
    res.tables.append({"title": "First-harmonic amplitude: shooting of Eq. 45 vs ROM.frequency_response (Eq. 46)",
                       "columns": ["variant", "C", "sigma", "shooting a (no F2+F3)", "shooting a (Eq. 45)",
                                   "Eq. 46 corrected", "Eq. 46 printed", "shooting residual"], "rows": table})
    plot(ctx, title, curves, table)
    res.text.append(f"{title}. Variants: " + ", ".join(label for label, _ in variants) + ". '.': Eq. 46 corrected "
                    "(alpha_c, (C/2)^2); '+': Eq. 46 as printed (alpha_q, C^2), both from ROM.frequency_response "
                    "(deafm_rom.multiple_scales); 'x': steady states by shooting. The FE is not run here: a steady "
                    "state at C = 0.1 needs ~200 time units (e^(-C t/2) to 1e-4), i.e. ~1e5 FE steps per frequency; "
                    "the PDE's side of the resonance (omega0, the parametric coefficient) is checked in "
                    "linear-frequencies, formulations and fig10.")
    return res
