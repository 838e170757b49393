"""Tip-sample force laws shared by the ROM and the FE, nondimensional (Eq. 9-11, 18, 20, 22).

w1 is the nondimensional tip deflection w(1, t) relative to the holder (positive towards the
sample). With the base (holder) at y_b(t) = Y cos(Omega t) the gap is

    g = Z - y_b(t) - w1                                     (Eq. 10 with a moving holder)

and ``Z`` below means the holder-frame separation Z - y_b(t) whenever a caller has a moving base.

Forces are nondimensional, F L^2 / (mu I) (so that the paper's tip force is eta3 / g^2, Eq. 20),
positive towards the sample (attractive). Two laws (``Params.force_law``, docs/reference.md#tip-sample-laws):

* ``"vdw"`` (the paper's, Eq. 9): F(g) = eta3 / g^2 -- singular at g = 0: these functions raise
  ``ValueError`` for g <= 0 instead of returning inf or NaN; solvers stop earlier, at a contact
  distance, and report it as an event.
* ``"dmt"``: van der Waals for g >= a0, and for g < a0 the DMT contact law

      F(g) = eta3 / a0^2 - kappa (a0 - g)^(3/2),   kappa = (4/3) E* sqrt(R) L^(7/2) / (mu I),

  i.e. the dimensional -H R / (6 a0^2) + (4/3) E* sqrt(R) (a0 - D)^(3/2) as a repulsion. F is
  continuous at a0, dF/dg is not (-2 eta3 / a0^3 outside, 0 inside): the law has a kink at
  g = a0, and d^2F/dg^2 ~ (a0 - g)^(-1/2) is unbounded just inside it. Defined for every real g.

The potential U(g) has F = dU/dg (F = -dU/dw1): U = -eta3/g outside, and inside
U = -eta3/a0 + eta3 (g - a0)/a0^2 + (2/5) kappa (a0 - g)^(5/2).
"""

from __future__ import annotations

import numpy as np

from .params import Nondim

__all__ = ["gap", "tip_force", "tip_force_derivative", "tip_potential", "lift_f", "check_gap",
           "law_force", "law_potential", "in_contact", "is_singular"]


def is_singular(nd: Nondim) -> bool:
    """True for the van der Waals law (singular at g = 0: runs end at a contact distance)."""
    return nd.force_law == "vdw"


def _check_positive_gap(nd: Nondim, z, w1=None):
    if np.any(~(z > 0)):
        where = "" if w1 is None else f"tip deflection w(1) = {np.max(w1)!r} reaches Z = {nd.Z!r}; "
        raise ValueError(f"tip-sample gap must be > 0 ({where}gap {np.min(z)!r}); "
                         "the van der Waals law (Eq. 9) is singular at contact")
    return z


def check_gap(nd: Nondim, w1, Z=None):
    """Z - w1 (``Z`` overrides nd.Z, e.g. Z - y_b(t)); ValueError where it is not positive under
    the singular "vdw" law, and where it is not finite under either law."""
    z = (nd.Z if Z is None else Z) - np.asarray(w1, dtype=float)
    if is_singular(nd):
        return _check_positive_gap(nd, z, w1)
    if not np.all(np.isfinite(z)):
        raise ValueError(f"tip-sample gap must be finite, got {z!r}")
    return z


def gap(nd: Nondim, w1, Z=None):
    """Nondimensional gap Z - w(1) (Eq. 10)."""
    return check_gap(nd, w1, Z)


def in_contact(nd: Nondim, g):
    """True where the DMT repulsion acts (g < a0); always False under "vdw"."""
    g = np.asarray(g, dtype=float)
    return (g < nd.a0) if nd.force_law == "dmt" else np.zeros(g.shape, dtype=bool)


def law_force(nd: Nondim, g, k: int = 0):
    """k-th derivative in the gap g of the tip force F(g) (k = 0..3), positive towards the sample.

    "vdw": d^k/dg^k eta3 g^-2 = eta3 (-1)^k (k+1)! g^-(k+2).
    "dmt": the same for g >= a0; inside, with s = a0 - g > 0,
    F = eta3/a0^2 - kappa s^(3/2), F' = (3/2) kappa s^(1/2), F'' = -(3/4) kappa s^(-1/2),
    F''' = -(3/8) kappa s^(-3/2).
    """
    if k not in (0, 1, 2, 3):
        raise ValueError(f"k must be 0, 1, 2 or 3, got {k!r}")
    g = np.asarray(g, dtype=float)
    if is_singular(nd):
        _check_positive_gap(nd, g)
        return _vdw(nd.eta3, g, k)
    if not np.all(np.isfinite(g)):
        raise ValueError(f"tip-sample gap must be finite, got {g!r}")
    a0, kap = nd.a0, nd.kappa
    out = np.where(g >= a0, _vdw(nd.eta3, np.maximum(g, a0), k), 0.0)
    s = np.maximum(a0 - g, 0.0)
    inside = g < a0
    if np.any(inside):
        si = s[inside] if s.ndim else s
        if k == 0:
            val = nd.eta3 / a0**2 - kap * si**1.5
        elif k == 1:
            val = 1.5 * kap * np.sqrt(si)
        elif k == 2:
            val = -0.75 * kap / np.sqrt(si)
        else:
            val = -0.375 * kap / si**1.5
        if out.ndim:
            out = out.copy()
            out[inside] = val
        else:
            out = np.asarray(val, dtype=float)
    return out if out.ndim else float(out)


def _vdw(eta3, g, k):
    c = (1.0, -2.0, 6.0, -24.0)[k]
    return c * eta3 / g ** (k + 2)


def law_potential(nd: Nondim, g):
    """U(g) with dU/dg = F(g) (module docstring); -eta3/g for "vdw"."""
    g = np.asarray(g, dtype=float)
    if is_singular(nd):
        _check_positive_gap(nd, g)
        return -nd.eta3 / g
    a0 = nd.a0
    s = np.maximum(a0 - g, 0.0)
    inside = -nd.eta3 / a0 + nd.eta3 * (g - a0) / a0**2 + 0.4 * nd.kappa * s**2.5
    out = np.where(g >= a0, -nd.eta3 / np.maximum(g, a0), inside)
    return out if out.ndim else float(out)


def tip_force(nd: Nondim, w1, Z=None):
    """Tip force F(Z - w1), towards the sample (Eq. 9, 20: eta3 / (Z - w1)^2 under "vdw")."""
    return law_force(nd, check_gap(nd, w1, Z), 0)


def tip_force_derivative(nd: Nondim, w1, Z=None):
    """d/dw1 of :func:`tip_force`: -F'(g) (2 eta3 / (Z - w1)^3 under "vdw")."""
    return -law_force(nd, check_gap(nd, w1, Z), 1)


def tip_potential(nd: Nondim, w1, Z=None):
    """Tip-sample potential U(Z - w1) (-eta3 / (Z - w1) under "vdw", Eq. 11); its w1-derivative is
    -tip_force, so the attractive force is minus its gradient."""
    return law_potential(nd, check_gap(nd, w1, Z))


def lift_f(nd: Nondim, w1, derivative: int = 0, Z=None):
    """f of Eq. 22, f = -F(Z - w1) / (eta1 + eta2) (-eta3 / (eta (Z - w1)^2) under "vdw"), or its
    1st/2nd/3rd derivative in w1: d^k f / dw1^k = -(-1)^k F^(k)(g) / eta."""
    if derivative not in (0, 1, 2, 3):
        raise ValueError(f"derivative must be 0, 1, 2 or 3, got {derivative!r}")
    g = check_gap(nd, w1, Z)
    sign = -1.0 if derivative % 2 == 0 else 1.0
    return sign * law_force(nd, g, derivative) / nd.eta
