"""Built-in parameter sets.

* :func:`paper` -- Section 4 of the paper (used for Figs. 2-11).
* :func:`ref42` -- Section 7 (Fig. 12): the linear silicon cantilever of the paper's
  reference [42], E = 170 GPa, I = 3.57e-23 m^4, A = 7.2e-11 m^2, L = 225 um.
* :func:`tapping` -- :func:`paper` driven at the holder at its first resonance (free tip amplitude
  about 10 nm, Q = 100) with the DMT contact law on a polymer sample (not in the paper).

How ref42 is represented (docs/reference.md#e9): the paper says "voltage, length-scale and cubic
terms set to zero" and compares with a classical Euler-Bernoulli cantilever, so the bending
stiffness must be E I. Params carries the DE model, whose bending stiffness is 52 mu I (Eq. 7), so
ref42 sets mu = E / 52 (then 52 mu I = E I exactly), ell = 0, no voltage and ``stretching=False``.
The rectangular section with the printed I and A is d = sqrt(12 I / A), b = A / d. rho = 2330
kg/m^3 (silicon) is our assumption; the paper's static check does not depend on it.
"""

from __future__ import annotations

import math

import numpy as np

from . import validate
from .params import Params
from .shapes import Modes, gauss_legendre

__all__ = ["paper", "ref42", "tapping", "PRESETS", "get", "reduced_modulus", "first_mode_frequency",
           "base_transmissibility"]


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


# -- tapping: base-driven at resonance, DMT on a polymer -------------------------------------------

#: Quality factor of the tapping preset's first mode: c = omega1 / Q.
TAPPING_Q = 100.0
#: Free tip amplitude (deflection relative to the holder, m) the base drive is calibrated to.
TAPPING_FREE_AMPLITUDE = 10e-9
#: Silicon tip: E along <110> (the axis of a standard cantilever and tip on a (100) wafer) and a
#: Poisson ratio inside the anisotropic range 0.064-0.36, from M. A. Hopcroft, W. D. Nix and
#: T. W. Kenny, "What is the Young's modulus of silicon?", J. Microelectromech. Syst. 19, 229 (2010).
SILICON_E, SILICON_NU = 169e9, 0.27
#: Polystyrene sample: E = 2.28-3.28 GPa and nu = 0.33 (W. D. Callister and D. G. Rethwisch,
#: Materials Science and Engineering: An Introduction, Appendix B, Tables B.2 and B.3).
POLYSTYRENE_E, POLYSTYRENE_NU = 3.0e9, 0.33


def reduced_modulus(E_t: float, nu_t: float, E_s: float, nu_s: float) -> float:
    """Reduced tip-sample modulus E* = [(1 - nu_t^2) / E_t + (1 - nu_s^2) / E_s]^-1 (Pa) of the
    Hertz/DMT contact (docs/reference.md#tip-sample-laws)."""
    for name, v in (("E_t", E_t), ("E_s", E_s)):
        validate.positive(name, v, "a finite modulus > 0 (Pa)")
    for name, v in (("nu_t", nu_t), ("nu_s", nu_s)):
        validate.number(name, v, "a Poisson ratio in (-1, 0.5)", lo=-1.0, hi=0.5, lo_open=True, hi_open=True)
    return 1.0 / ((1.0 - nu_t**2) / E_t + (1.0 - nu_s**2) / E_s)


def first_mode_frequency(params: Params) -> float:
    """Nondimensional first linear frequency of the one-mode Galerkin model (Eq. 27-28, the
    paper's formulation) at W = 0 without the tip force: omega1^2 = eta beta1^4 +
    beta2 V (phi1(1) phi1'(1) - int phi1'^2), i.e. Y2 + V Y10 (Eq. 28, Y10 = beta2 int phi phi'').
    The tip force shifts it by |d F / d g| / (2 k1) relative (5e-6 at presets.paper(), Z = 60 nm)."""
    nd = params.nondim
    m = Modes(1)
    x, w = gauss_legendre(64)
    int_d1sq = float(np.sum(w * m(x, 1)[0] ** 2))
    om2 = nd.eta * m.beta[0] ** 4 + nd.beta2 * nd.V * (m.tip(0)[0] * m.tip(1)[0] - int_d1sq)
    if not om2 > 0:
        raise ValueError(f"the first linear frequency is not real (omega1^2 = {om2!r}): the DC voltage "
                         "exceeds the critical one")
    return math.sqrt(om2)


def base_transmissibility() -> float:
    """|w(1)| / Y at resonance per unit Q for base excitation of the first mode: with the
    inertial load Omega^2 Y per unit length (docs/reference.md#base-excitation) the modal equation
    W'' + c W' + omega1^2 W = Omega^2 Y int phi1 gives at Omega = omega1 |W| = Q Y |int phi1|,
    Q = omega1 / c, and the tip |phi1(1)| |W| = |phi1(1) int phi1| Q Y = 1.566 Q Y."""
    m = Modes(1)
    x, w = gauss_legendre(64)
    return abs(float(m.tip(0)[0]) * float(np.sum(w * m(x, 0)[0])))


def tapping(**changes) -> Params:
    """Tapping-mode AFM on a polymer: :func:`paper` with a base (holder) drive at the first
    resonance and the DMT contact law (not in the paper; docs/reference.md#base-excitation,
    #tip-sample-laws).

    * Drive: Omega = omega1 (:func:`first_mode_frequency`, 41.12 at the paper's 100 V DC), damping
      c = omega1 / Q with Q = :data:`TAPPING_Q` = 100 (c = 0.4112, a polymer cantilever in air), and
      y_base = A_free / (1.566 Q) = 63.9 pm for the free tip amplitude A_free = 10 nm from the
      linear transmissibility (:func:`base_transmissibility`). The backbone's softening at 10 nm
      (1.6e-4 of omega1) is far inside the half-power width 1 / (2 Q) = 5e-3, so the nonlinear free
      amplitude stays about 10 nm.
    * Contact: ``force_law="dmt"``, a0 = 0.165 nm, E* = :func:`reduced_modulus` of a silicon tip
      (E_t = 169 GPa, nu_t = 0.27: Hopcroft, Nix and Kenny, J. Microelectromech. Syst. 19, 229
      (2010)) on polystyrene (E_s = 3.0 GPa, nu_s = 0.33: Callister and Rethwisch, Materials Science
      and Engineering, Appendix B): E* = 3.31 GPa. The tip term is 1.8 % of the compliance sum, so
      nu_t anywhere in silicon's 0.064-0.36 changes E* by under 0.3 %.

    ``changes`` are applied last (after the calibration, which uses the paper's voltage and Z).
    """
    p = paper()
    w1 = first_mode_frequency(p.replace(H=0.0))
    c = w1 / TAPPING_Q
    y_base = TAPPING_FREE_AMPLITUDE / (base_transmissibility() * TAPPING_Q)
    E_star = reduced_modulus(SILICON_E, SILICON_NU, POLYSTYRENE_E, POLYSTYRENE_NU)
    p = p.replace(c=c, Omega=w1, y_base=y_base, force_law="dmt", E_star=E_star)
    return p.replace(**changes) if changes else p


PRESETS = {"paper": paper, "ref42": ref42, "tapping": tapping}


def get(name: str, **changes) -> Params:
    """Preset by name ('paper', 'ref42' or 'tapping'), with optional field changes."""
    try:
        factory = PRESETS[name]
    except KeyError:
        raise ValueError(f"preset must be one of {sorted(PRESETS)}, got {name!r}") from None
    return factory(**changes)
