"""Force laws shared by the ROM and the FE, nondimensional (Eq. 9-11, 18, 20, 22).

w1 is the nondimensional tip deflection w(1, t) (positive towards the sample), so the gap is
Z - w1 (Eq. 10). The van der Waals law is singular at zero gap: these functions raise
``ValueError`` for a gap <= 0 instead of returning inf or NaN; solvers stop earlier, at a contact
distance, and report it as an event.
"""

from __future__ import annotations

import numpy as np

from .params import Nondim

__all__ = ["gap", "tip_force", "tip_force_derivative", "tip_potential", "lift_f", "check_gap"]


def check_gap(nd: Nondim, w1):
    """Z - w1, raising ValueError where it is not positive."""
    z = nd.Z - np.asarray(w1, dtype=float)
    if np.any(~(z > 0)):
        raise ValueError(
            f"tip-sample gap must be > 0 (tip deflection w(1) = {np.max(w1)!r} reaches Z = {nd.Z!r}); "
            "the van der Waals law (Eq. 9) is singular at contact"
        )
    return z


def gap(nd: Nondim, w1):
    """Nondimensional gap Z - w(1) (Eq. 10)."""
    return check_gap(nd, w1)


def tip_force(nd: Nondim, w1):
    """Attractive tip force eta3 / (Z - w1)^2, acting in +w (towards the sample) (Eq. 9, 20)."""
    z = check_gap(nd, w1)
    return nd.eta3 / (z * z)


def tip_force_derivative(nd: Nondim, w1):
    """d/dw1 of :func:`tip_force`: 2 eta3 / (Z - w1)^3."""
    z = check_gap(nd, w1)
    return 2.0 * nd.eta3 / (z * z * z)


def tip_potential(nd: Nondim, w1):
    """Tip-sample potential -eta3 / (Z - w1) (Eq. 11); its w1-derivative is -tip_force, so the
    attractive force is minus its gradient."""
    z = check_gap(nd, w1)
    return -nd.eta3 / z


def lift_f(nd: Nondim, w1, derivative: int = 0):
    """f of Eq. 22, f = -eta3 / ((eta1 + eta2) (Z - w1)^2), or its 1st/2nd derivative in w1."""
    z = check_gap(nd, w1)
    k = -nd.eta3 / nd.eta
    if derivative == 0:
        return k / z**2
    if derivative == 1:
        return 2.0 * k / z**3
    if derivative == 2:
        return 6.0 * k / z**4
    raise ValueError(f"derivative must be 0, 1 or 2, got {derivative!r}")
