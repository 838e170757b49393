"""Built-in parameter sets.

* :func:`paper` -- Section 4 of the paper (used for Figs. 2-11).
* :func:`ref42` -- Section 7 (Fig. 12): the linear silicon cantilever of the paper's
  reference [42], E = 170 GPa, I = 3.57e-23 m^4, A = 7.2e-11 m^2, L = 225 um.

How ref42 is represented (docs/reference.md#e9): the paper says "voltage, length-scale and cubic
terms set to zero" and compares with a classical Euler-Bernoulli cantilever, so the bending
stiffness must be E I. Params carries the DE model, whose bending stiffness is 52 mu I (Eq. 7), so
ref42 sets mu = E / 52 (then 52 mu I = E I exactly), ell = 0, no voltage and ``stretching=False``.
The rectangular section with the printed I and A is d = sqrt(12 I / A), b = A / d. rho = 2330
kg/m^3 (silicon) is our assumption; the paper's static check does not depend on it.
"""

from __future__ import annotations

import math

from .params import Params

__all__ = ["paper", "ref42", "PRESETS", "get"]


def paper(**changes) -> Params:
    """Section 4 parameters: L = 60 um, b = 10 um, d = 0.65 um, mu = 1 GPa, ell = 0.02 L, ...

    rho = 1000 kg/m^3 is an assumption (the paper gives none); it only scales dimensional time.
    """
    L = 60e-6
    p = Params(
        L=L, b=10e-6, d=0.65e-6, mu=1e9, ell=0.02 * L, eps=17.7e-12, H=2.96e-19, R=10e-9,
        Z=60e-9, rho=1000.0, c=0.0, phi_dc=100.0, phi_ac=0.0, Omega=0.0, stretching=True,
    )
    return p.replace(**changes) if changes else p


#: Section 7 section properties, as printed.
REF42_E = 170e9
REF42_I = 3.57e-23
REF42_A = 7.2e-11


def ref42(**changes) -> Params:
    """Section 7 linear cantilever (Fig. 12): bending stiffness E I, no voltage, no ell, no stretching."""
    d = math.sqrt(12.0 * REF42_I / REF42_A)
    b = REF42_A / d
    p = Params(
        L=225e-6, b=b, d=d, mu=REF42_E / 52.0, ell=0.0, eps=0.0, H=2.96e-19, R=10e-9,
        Z=10e-9, rho=2330.0, c=0.0, phi_dc=0.0, phi_ac=0.0, Omega=0.0, stretching=False,
    )
    return p.replace(**changes) if changes else p


PRESETS = {"paper": paper, "ref42": ref42}


def get(name: str, **changes) -> Params:
    """Preset by name ('paper' or 'ref42'), with optional field changes."""
    try:
        factory = PRESETS[name]
    except KeyError:
        raise ValueError(f"preset must be one of {sorted(PRESETS)}, got {name!r}") from None
    return factory(**changes)
