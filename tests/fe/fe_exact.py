"""Exact solutions of the linear beam problems the FE tests compare with (derived here).

Linear beam, nondimensional (Eq. 19 without stretching, tip force linearised at w = 0 as a spring of
stiffness -kappa, kappa = 2 eta3 / Z^3, its constant part removed by an opposite tip load):

    eta w'''' + P w'' = lam w,   P = beta2 V,   lam = omega^2,
    w(0) = w'(0) = 0,  w''(1) = 0,
    "paper":        eta w'''(1)            + kappa w(1) = 0,
    "variational":  eta w'''(1) + P w'(1)  + kappa w(1) = 0.

For lam > 0 the roots of eta r^4 + P r^2 - lam = 0 are r = +-a, +-i b with
a^2 = (-P + sqrt(P^2 + 4 eta lam)) / (2 eta), b^2 = (P + sqrt(P^2 + 4 eta lam)) / (2 eta); the clamp
leaves w = A (cosh ax - cos bx) + B (sinh ax - (a/b) sin bx), and the two tip conditions give a 2x2
determinant whose zeros are the eigenvalues. At lam = 0, w = A (1 - cos bx) + B (x - sin(bx)/b),
b^2 = P/eta, whose determinant vanishes at the divergence load.
"""

import math

import numpy as np
from scipy.optimize import brentq


def det_lam(lam, eta, P, kappa, formulation):
    a = math.sqrt((-P + math.sqrt(P * P + 4 * eta * lam)) / (2 * eta))
    b = math.sqrt((P + math.sqrt(P * P + 4 * eta * lam)) / (2 * eta))
    ch, sh, c, s = math.cosh(a), math.sinh(a), math.cos(b), math.sin(b)
    # columns: A, B
    w = (ch - c, sh - a / b * s)
    w1 = (a * sh + b * s, a * ch - a * c)
    w2 = (a * a * ch + b * b * c, a * a * sh + a * b * s)
    w3 = (a**3 * sh - b**3 * s, a**3 * ch + a * b * b * c)
    pv = P if formulation == "variational" else 0.0
    r2 = [eta * w3[i] + pv * w1[i] + kappa * w[i] for i in range(2)]
    return (w2[0] * r2[1] - w2[1] * r2[0]) / ch**2  # scaled by cosh^2 a: no overflow, same zeros


def det_zero(P, eta, kappa, formulation):
    b = math.sqrt(P / eta)
    c, s = math.cos(b), math.sin(b)
    w = (1 - c, 1 - s / b)
    w1 = (b * s, 1 - c)
    w2 = (b * b * c, b * s)
    w3 = (-(b**3) * s, b * b * c)
    pv = P if formulation == "variational" else 0.0
    r2 = [eta * w3[i] + pv * w1[i] + kappa * w[i] for i in range(2)]
    return w2[0] * r2[1] - w2[1] * r2[0]


def eigenvalues(eta, P, kappa, formulation, lam_max, n_grid=4000):
    """All lam in (0, lam_max) where det_lam changes sign (fine grid, then Brent)."""
    grid = np.linspace(lam_max * 1e-6, lam_max, n_grid)
    d = np.array([det_lam(x, eta, P, kappa, formulation) for x in grid])
    roots = []
    for i in np.nonzero(np.sign(d[:-1]) != np.sign(d[1:]))[0]:
        roots.append(brentq(det_lam, grid[i], grid[i + 1], args=(eta, P, kappa, formulation), xtol=1e-14, rtol=1e-15))
    return np.array(roots)


def divergence_load(eta, kappa):
    """Smallest P > 0 with a zero eigenvalue, variational formulation (Euler with a tip spring)."""
    f = lambda P: det_zero(P, eta, kappa, "variational")
    grid = np.linspace(1e-3 * eta, 4 * eta, 2000)
    d = np.array([f(x) for x in grid])
    i = np.nonzero(np.sign(d[:-1]) != np.sign(d[1:]))[0][0]
    return brentq(f, grid[i], grid[i + 1], xtol=1e-14, rtol=1e-15)


def flutter_load(eta, kappa, P_lo, P_hi, lam_max, rtol=1e-10):
    """Load P where the two lowest eigenvalues of the paper formulation merge (Beck's column).

    Between two simple roots det(lam) has a hump of one sign s; the pair exists while
    max over lam of s det(lam) > 0, and merges where that maximum reaches 0. Bisection on P.
    """
    from scipy.optimize import minimize_scalar

    lam = eigenvalues(eta, P_lo, kappa, "paper", lam_max)
    assert len(lam) >= 2
    lo_b, hi_b = 0.5 * lam[0], 0.5 * (lam[1] + lam[2]) if len(lam) > 2 else 1.5 * lam[1]
    s = math.copysign(1.0, det_lam(0.5 * (lam[0] + lam[1]), eta, P_lo, kappa, "paper"))

    def hump(P):
        res = minimize_scalar(lambda x: -s * det_lam(x, eta, P, kappa, "paper"), bounds=(lo_b, hi_b),
                              method="bounded", options={"xatol": 1e-12 * hi_b})
        return -res.fun

    assert hump(P_lo) > 0 and hump(P_hi) < 0
    return brentq(hump, P_lo, P_hi, xtol=1e-14, rtol=rtol)
