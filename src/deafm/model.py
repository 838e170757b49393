"""The tip-sample law in the deflection w1 = w(1, t), nondimensional (Eq. 9-11, 18, 20, 22).

w1 is the tip deflection relative to the holder (positive towards the sample). With the base
(holder) at y_b(t) = Y cos(Omega t) the gap is

    g = Z - y_b(t) - w1                                     (Eq. 10 with a moving holder)

and ``Z`` below means the holder-frame separation Z - y_b(t) whenever a caller has a moving base.
The law itself, F(g) towards the sample, its derivatives and potential, is the object
``nd.law`` of :mod:`deafm.laws` (chosen by ``Params.force_law``); these functions only change
variable from g to w1: F(Z - w1), dF/dw1 = -F'(g), U(Z - w1) and the lift f of Eq. 22.
"""

from __future__ import annotations

import numpy as np

from .params import Nondim

__all__ = ["gap", "check_gap", "tip_force", "tip_force_derivative", "tip_potential", "lift_f"]


def check_gap(nd: Nondim, w1, Z=None):
    """Z - w1 (``Z`` overrides nd.Z, e.g. Z - y_b(t)); ValueError where it is not positive under
    a singular law (:attr:`deafm.laws.TipLaw.singular`) and where it is not finite."""
    w1 = np.asarray(w1, dtype=float)
    z = (nd.Z if Z is None else Z) - w1
    what = f"tip deflection w(1) = {np.max(w1)!r} reaches Z = {nd.Z!r}; " if np.ndim(w1) else \
        f"tip deflection w(1) = {float(w1)!r}, Z = {nd.Z if Z is None else Z!r}; "
    return nd.law.check_gap(z, what)


def gap(nd: Nondim, w1, Z=None):
    """Nondimensional gap Z - w(1) (Eq. 10)."""
    return check_gap(nd, w1, Z)


def tip_force(nd: Nondim, w1, Z=None):
    """Tip force F(Z - w1), towards the sample (Eq. 9, 20: eta3 / (Z - w1)^2 under "vdw")."""
    return nd.law.force(check_gap(nd, w1, Z), 0)


def tip_force_derivative(nd: Nondim, w1, Z=None):
    """d/dw1 of :func:`tip_force`: -F'(g) (2 eta3 / (Z - w1)^3 under "vdw")."""
    return -nd.law.force(check_gap(nd, w1, Z), 1)


def tip_potential(nd: Nondim, w1, Z=None):
    """Tip-sample potential U(Z - w1) (-eta3 / (Z - w1) under "vdw", Eq. 11); its w1-derivative is
    -tip_force, so the attractive force is minus its gradient."""
    return nd.law.potential(check_gap(nd, w1, Z))


def lift_f(nd: Nondim, w1, derivative: int = 0, Z=None):
    """f of Eq. 22, f = -F(Z - w1) / (eta1 + eta2) (-eta3 / (eta (Z - w1)^2) under "vdw"), or its
    1st/2nd/3rd derivative in w1: d^k f / dw1^k = -(-1)^k F^(k)(g) / eta."""
    if isinstance(derivative, bool) or derivative not in (0, 1, 2, 3):
        raise ValueError(f"derivative must be 0, 1, 2 or 3, got {derivative!r}")
    sign = -1.0 if derivative % 2 == 0 else 1.0
    return sign * nd.law.force(check_gap(nd, w1, Z), derivative) / nd.eta
