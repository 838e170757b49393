"""Section 5: the single-mode coefficients alpha_q, alpha_c (Eq. 28, 31, 33, 37) against the paper.

References: the printed values alpha_q = 0.0441058, alpha_c = -1.34858e8 (Section 5); and an
independent evaluation of Eq. 28 here -- the first clamped-free mode written out in cos/cosh
form (docs/reference.md#mode-shapes sign, phi_1(1) = -2), integrated by adaptive quadrature (scipy.integrate.quad),
then Eq. 31, 33 and 37 -- against the ROM's fixed Gauss-Legendre coefficients.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq

from ..checks import close
from ._common import paper

ID = "sec5-coefficients"
TITLE = "Section 5 coefficients alpha_q, alpha_c (Eq. 28-37) vs the printed values"
ORDER = 10

ALPHA_Q_PRINTED = 0.0441058
ALPHA_C_PRINTED = -1.34858e8
CHECKS = (("alpha_q vs printed", "alpha_c vs printed") + tuple(f"Y{i} (paper)" for i in range(1, 12))
          + tuple(f"{g} ({f})" for g in ("omega0", "alpha_q", "alpha_c") for f in ("paper", "variational")))


def _mode1():
    """phi_1 and its derivatives as plain closures (independent of deafm.shapes)."""
    b = brentq(lambda x: math.cos(x) * math.cosh(x) + 1.0, 1.0, 3.0, xtol=1e-15)
    s = (math.cosh(b) + math.cos(b)) / (math.sinh(b) + math.sin(b))

    def d(x, k):
        c = [math.cos, lambda y: -math.sin(y), lambda y: -math.cos(y), math.sin, math.cos][k]
        sn = [math.sin, math.cos, lambda y: -math.sin(y), lambda y: -math.cos(y), math.sin][k]
        hc = [math.cosh, math.sinh][k % 2]
        hs = [math.sinh, math.cosh][k % 2]
        bx = b * x
        return b**k * (c(bx) - hc(bx) + s * (hs(bx) - sn(bx)))

    norm = math.sqrt(quad(lambda x: d(x, 0) ** 2, 0, 1, epsabs=0, epsrel=1e-13)[0])
    return lambda x, k=0: d(x, k) / norm


def _g(x, k=0):
    coef = np.polynomial.Polynomial([0.0, 0.0, -1 / 6, 0.5, -0.5, 1 / 6]).deriv(k) if k else \
        np.polynomial.Polynomial([0.0, 0.0, -1 / 6, 0.5, -0.5, 1 / 6])
    return float(coef(x))


def independent_coefficients(p, formulation="paper"):
    """Y1..Y11 (Eq. 28) by adaptive quadrature and the groups of Eq. 31, 33, 37."""
    nd = p.nondim
    eta, b1, b2 = nd.eta, nd.beta1, nd.beta2
    ph = _mode1()
    # 1e-12: the tightest request quad meets without a round-off warning on these integrands (at
    # 1e-13 it warns); the values agree with 1e-11 to 3e-16
    I = lambda f: quad(f, 0.0, 1.0, epsabs=0.0, epsrel=1e-12, limit=200)[0]
    Y = {
        "Y1": I(lambda x: _g(x) * ph(x)),
        "Y2": I(lambda x: eta * ph(x) * ph(x, 4)),
        "Y3": I(lambda x: eta * _g(x, 4) * ph(x)),
        "Y4": -I(lambda x: b1 * ph(x) * _g(x, 1) ** 2 * _g(x, 2)),
        "Y5": -I(lambda x: 2 * b1 * ph(x) * _g(x, 1) * _g(x, 2) * ph(x, 1)),
        "Y6": -I(lambda x: b1 * ph(x) * _g(x, 1) ** 2 * ph(x, 2)),
        "Y7": -I(lambda x: b1 * ph(x) * _g(x, 2) * ph(x, 1) ** 2),
        "Y8": -I(lambda x: 2 * b1 * ph(x) * _g(x, 1) * ph(x, 1) * ph(x, 2)),
        "Y9": I(lambda x: -b1 * ph(x) * ph(x, 1) ** 2 * ph(x, 2)),
        "Y10": I(lambda x: b2 * ph(x) * ph(x, 2)),
        "Y11": I(lambda x: b2 * ph(x) * _g(x, 2)),
    }
    if formulation == "variational":
        # Hamilton's weak form: (beta1/3) int phi'^4 and -beta2 int phi'^2 (docs/reference.md#variational)
        Y["Y9"] = I(lambda x: b1 / 3 * ph(x, 1) ** 4)
        Y["Y10"] = -I(lambda x: b2 * ph(x, 1) ** 2)
    Z, e3, V = nd.Z, nd.eta3, nd.V_DC
    A = -e3 / (Z**2 * eta)  # Eq. 31
    B = -2 * e3 * ph(1.0) / (Z**3 * eta)
    M = 1 + B * Y["Y1"]  # Eq. 33
    K = Y["Y2"] + B * Y["Y3"] + 3 * A**2 * B * Y["Y4"] + A**2 * (Y["Y5"] + Y["Y6"])
    Knq = 3 * A * B**2 * Y["Y4"] + 2 * A * B * (Y["Y5"] + Y["Y6"]) + A * (Y["Y7"] + Y["Y8"])
    Knc = B**3 * Y["Y4"] + B**2 * (Y["Y5"] + Y["Y6"]) + B * (Y["Y7"] + Y["Y8"]) + Y["Y9"]
    Gamma1 = V * Y["Y10"] + B * V * Y["Y11"]
    return Y, {"A": A, "B": B, "omega0": math.sqrt((K + Gamma1) / M), "alpha_q": Knq / M, "alpha_c": Knc / M}


def run(ctx):
    res = ctx.result
    ROM = ctx.rom_class()
    p = paper(ctx)
    with ctx.timer("ROM coefficients"):
        c = ROM(p).coefficients
        cv = ROM(p, formulation="variational").coefficients
    with ctx.timer("independent quadrature"):
        Y, grp = independent_coefficients(p)
        Yv, grpv = independent_coefficients(p, "variational")
    src = "printed in the paper, Section 5"
    res.add(
        close("alpha_q vs printed", c.alpha_q, ALPHA_Q_PRINTED, rtol=2e-5, basis="independent", source=src,
              note="printed to 6 digits (half a unit of the last is 1.1e-6); the computed 0.04410618 is "
                   "8.6e-6 off, i.e. the paper's rounded constants move the 6th digit by ~4 units; 2e-5 allows that"),
        close("alpha_c vs printed", c.alpha_c, ALPHA_C_PRINTED, rtol=1e-5, basis="independent", source=src,
              note="printed to 6 digits: half a unit of the last is 3.7e-6 relative, and the computed "
                   "-1.3485852e8 (3.9e-6 off) would round to ...859, so the paper truncated or used constants "
                   "rounded differently; 1e-5 allows about one unit of the 6th digit"),
    )
    # Measured (quick = full: no variant dependence): Y1..Y11 2.8e-16..5.8e-15 (Y5), the groups
    # 0 (omega0) .. 7.6e-15 (alpha_q variational). 1e-13, 13x the worst measured, is kept as a
    # round-off floor (two quadratures of 15-digit integrands, combined in Eq. 31-37: a BLAS or
    # scipy version may move the last digits); was 1e-9, 1.3e5 times the measured error
    note_q = ("fixed Gauss-Legendre vs adaptive quadrature (epsrel 1e-12) of an independent mode shape: measured "
              "<= 5.8e-15 (Y), <= 7.6e-15 (groups); 1e-13 is a round-off floor of the sums (was 1e-9)")
    for name in [f"Y{i}" for i in range(1, 12)]:
        res.add(close(f"{name} (paper)", c.Y[name], Y[name], rtol=1e-13, basis="independent",
                      source="Eq. 28 by adaptive quadrature with an independent mode-shape code", note=note_q))
    for name in ("omega0", "alpha_q", "alpha_c"):
        res.add(close(f"{name} (paper)", getattr(c, name), grp[name], rtol=1e-13, basis="independent",
                      source="Eq. 31, 33, 37 from the independent Y", note=note_q))
        res.add(close(f"{name} (variational)", getattr(cv, name), grpv[name], rtol=1e-13, basis="independent",
                      source="Hamilton weak form integrals by adaptive quadrature", note=note_q))
    res.tables.append({
        "title": "Single-mode groups (paper formulation | variational formulation | printed)",
        "columns": ["quantity", "paper", "variational", "printed"],
        "rows": [["omega0", c.omega0, cv.omega0, "-"],
                 ["alpha_q", c.alpha_q, cv.alpha_q, ALPHA_Q_PRINTED],
                 ["alpha_c", c.alpha_c, cv.alpha_c, ALPHA_C_PRINTED],
                 ["K0_vdw = Y3 A + Y4 A^3 (dropped)", c.K0_vdw, cv.K0_vdw, "-"],
                 ["K1 = A V Y11 (dropped)", c.K1, cv.K1, "-"]],
    })
    res.text.append(
        f"The printed alpha_q = {ALPHA_Q_PRINTED} and alpha_c = {ALPHA_C_PRINTED:.6g} are reproduced: "
        f"{c.alpha_q:.7g} ({abs(c.alpha_q / ALPHA_Q_PRINTED - 1):.1e} rel.) and {c.alpha_c:.7g} "
        f"({abs(c.alpha_c / ALPHA_C_PRINTED - 1):.1e} rel.), with phi_1(1) = -2 (docs/reference.md#mode-shapes).")
    res.departures["E3"] = (
        f"Dropped constants: Y3 A + Y4 A^3 = {c.K0_vdw:.3e} and K1 = A V Y11 = {c.K1:.3e}, against "
        f"omega0^2 a0 = {c.omega0**2 * 1e-4:.3e} at a0 = 1e-4: the static offset they cause, "
        f"~{(c.K0_vdw + c.K1) / c.omega0**2:.1e} in W, is {abs(c.K0_vdw + c.K1) / c.omega0**2 / 1e-4:.1e} of a0.")
    nd = p.nondim
    res.departures["E1"] = (
        f"eta2 = 2 A ell^2 / I = {nd.eta2:.6g} (Eq. 7 and 18, with the area A) enters the bending stiffness "
        f"eta = {nd.eta:.6g}; the alpha values above, which match the printed ones, are computed with it, "
        "so the paper's numbers were computed with Eq. 7, not with Eq. 4 as printed.")
    res.departures["E2"] = "Eq. 33 naming used (Knq quadratic, Knc cubic): the printed values are matched that way."
    res.departures["BC"] = (
        f"Single mode: the variational boundary terms change Y9 from {c.Y['Y9']:.5g} to {cv.Y['Y9']:.5g} and "
        f"Y10 from {c.Y['Y10']:.5g} to {cv.Y['Y10']:.5g}; alpha_c changes sign ({c.alpha_c:.4g} -> "
        f"{cv.alpha_c:.4g}) and omega0 goes from {c.omega0:.5f} to {cv.omega0:.5f}.")
    return res
