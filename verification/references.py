r"""Independent references, derived here (not taken from the code under test).

All quantities are nondimensional (Eq. 18): x in [0, 1], eta = eta1 + eta2, P = beta2 V the
compressive voltage load, k the linearised tip spring.

1. Linear frequencies of the clamped-free beam (:func:`characteristic_determinant`,
   :func:`beam_frequencies`) and its critical loads (:func:`euler_critical_load`,
   :func:`beck_flutter_load`).
2. The ref42 static curve (:func:`ref42_Z`, :func:`ref42_fold`).
3. The exact period of the single-mode cubic oscillator (:func:`cubic_oscillator_frequency`) and the
   second-order Lindstedt backbone (:func:`lindstedt_backbone`), Eq. 37 and 39.

Derivation of 1.  Linearising Eq. 19 about w = 0 (the cubic beta1 term drops) gives
``w_tt + eta w'''' + P w'' = 0``. The tip force F(w1) = eta3 / (Z - w1)^2 (towards the sample, +w)
is F0 + k w1 + O(w1^2) with ``k = dF/dw1 = 2 eta3 / Z^3 > 0``: an attraction that grows as the tip
approaches, i.e. a *negative* spring. The end conditions follow from the weak forms of docs/reference.md#weak-forms by
integrating by parts (``eta int w'' v'' = eta [w'' v' - w''' v]_0^1 + eta int w'''' v`` and
``-P int w' v' = -P [w' v]_0^1 + P int w'' v``):

* "paper" (Eq. 20): ``w''(1) = 0`` and ``eta w'''(1) = -F`` -- the voltage term appears only in the
  field equation, so at the free end it acts along the deformed tangent: a follower load (Beck's
  column, non-conservative);
* "variational": ``w''(1) = 0`` and ``eta w'''(1) + P w'(1) = -F`` -- the end shear balances the
  transverse component of a load of fixed direction (Euler's column, conservative).

With the dynamic part ``F - F0 = k w(1)``, separating ``w = X(x) e^{i omega t}`` and writing
``lam = omega^2``: ``eta X'''' + P X'' - lam X = 0``, ``X(0) = X'(0) = 0``, ``X''(1) = 0`` and
``eta X'''(1) + k X(1) = 0`` (paper) or ``eta X'''(1) + P X'(1) + k X(1) = 0`` (variational).
The clamped end leaves y(0) = (X, X', X'', X''')(0) = (0, 0, a, b); the transfer matrix
y(1) = T y(0) is written in closed form in :func:`_transfer` (cosh/sinh of the two roots of the
characteristic quadratic, entire in lam, so valid for lam < 0 and complex lam alike). The two end
conditions are a 2x2 linear system in (a, b); its determinant ``D(lam; P)`` is the exact
characteristic function. At P = k = 0 its roots are
``lam = eta b_n^4`` with cos b_n cosh b_n = -1 (tested against the classical values).

Divergence (static buckling) is ``D(0; P) = 0``. With k = 0, p = P/eta and theta = X', the static
equation integrates once to ``X''' + p X' = const``. Variational: the end condition makes the
constant zero, so ``theta'' + p theta = 0``, theta(0) = 0 gives ``theta = C sin(sqrt(p) x)``, and
``X''(1) = theta'(1) = 0`` requires ``cos(sqrt(p)) = 0``: Euler's ``P/eta = pi^2/4``. Paper:
X'''(1) = 0 makes the constant p theta(1), so ``theta = theta(1) + a cos(sqrt(p) x) + b sin(sqrt(p) x)``;
theta(0) = 0, theta'(1) = 0 and consistency at x = 1 give ``[[cos, sin], [-sin, cos]] (a, b) = 0``
(argument sqrt(p)), whose determinant is 1: only the trivial solution, for every P. The cantilever
under a follower load has no divergence; it loses stability by flutter, where the first two
eigenvalues lam_1 < lam_2 meet (a double root of D) and become a complex pair. Beck (1952,
Z. angew. Math. Phys. 3:225) and Timoshenko & Gere (Theory of Elastic Stability, 2nd ed., 1961,
Sec. 2.18) print ``P/eta = 20.05`` (2.031 pi^2) for k = 0; :func:`beck_flutter_load` computes it.

Derivation of 2 (Section 7, Fig. 12).  No voltage, no stretching: the static beam
``eta w'''' = 0`` with w(0) = w'(0) = w''(1) = 0, ``eta w'''(1) = -F`` is the cubic
``w = F (3 x^2 - x^3) / (6 eta)``, tip ``w(1) = F / (3 eta)``. With F = eta3 / Delta^2 and
Delta = Z - w(1): ``Z = Delta + eta3 / (3 eta Delta^2)``. dZ/dDelta = 1 - 2 eta3 / (3 eta Delta^3)
vanishes at ``Delta* = (2 eta3 / (3 eta))^(1/3)`` where ``Z* = Delta* + Delta*/2 = 1.5 Delta*``; for
Delta < Delta* the equilibrium is unstable (jump to contact). Both formulations agree here (P = 0,
beta1 = 0).

Derivation of 3.  ``W'' + omega0^2 W + alpha_q W^2 + alpha_c W^3 = 0`` (Eq. 37, C = 0) conserves
``E = W'^2/2 + U(W)``, ``U = omega0^2 W^2/2 + alpha_q W^3/3 + alpha_c W^4/4``. Released from rest
at W0 it oscillates between the turning points W0 and W1 (the other root of U(W) = U(W0) next to
0) with period ``T = 2 int_{W1}^{W0} dW / sqrt(2 (E - U))``. Writing ``E - U(W) = (W0 - W)(W - W1) Q(W)``
(Q a quadratic, positive on the interval) and ``W = c - h cos(theta)``, c = (W0 + W1)/2,
h = (W0 - W1)/2, the singularities cancel: ``T = 2 int_0^pi dtheta / sqrt(2 Q(W(theta)))``, a
smooth periodic integrand for which the trapezoidal rule converges exponentially. The second-order
Lindstedt-Poincare expansion of the same frequency is Eq. 39,
``omega = omega0 + (9 alpha_c omega0^2 - 10 alpha_q^2) a^2 / (24 omega0^3)`` (Nayfeh & Mook,
Nonlinear Oscillations, 1979, Sec. 4.1), with a the amplitude of the first harmonic.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy.linalg import expm
from scipy.optimize import brentq, fsolve

__all__ = [
    "FORMULATIONS", "tip_spring", "characteristic_determinant", "beam_frequencies", "euler_critical_load",
    "beck_flutter_load", "BECK_PRINTED", "ref42_Z", "ref42_fold", "cubic_oscillator_frequency",
    "lindstedt_backbone", "cantilever_tip_deflection", "static_tip_deflection", "trapezoidal_frequency",
]

FORMULATIONS = ("paper", "variational")

#: Beck's flutter load of the cantilever under a tangential follower load, P/eta, as printed by
#: Beck (1952) and Timoshenko & Gere (1961, Sec. 2.18).
BECK_PRINTED = 20.05


def _check_formulation(formulation):
    if formulation not in FORMULATIONS:
        raise ValueError(f"formulation must be one of {FORMULATIONS}, got {formulation!r}")


def tip_spring(eta3: float, Z: float) -> float:
    """Linearised van der Waals tip stiffness k = dF/dw1 at w1 = 0: 2 eta3 / Z^3 (a negative spring)."""
    return 2.0 * eta3 / Z**3


def _transfer(lam, P, eta):
    """Columns y(1) = (X, X', X'', X''')(1) of the solutions with y(0) = (0, 0, 1, 0) and (0, 0, 0, 1).

    Closed form: eta X'''' + P X'' - lam X = 0 factorises as (D^2 - m1)(D^2 - m2) X = 0 with
    m1,2 = (-p +- sqrt(p^2 + 4 q)) / 2, p = P/eta, q = lam/eta. With c_i = cosh(sqrt(m_i) x) and
    s_i = sinh(sqrt(m_i) x) / sqrt(m_i) (entire in m_i), the two solutions are
    (c1 - c2)/(m1 - m2) and (s1 - s2)/(m1 - m2); their derivatives follow from c' = m s, s' = c.
    Where m1 ~= m2 (a double root, lam = -P^2/(4 eta)) the matrix exponential is used instead.
    Returns an array (n, 4, 2).
    """
    lam = np.asarray(lam).reshape(-1)
    cplx = np.iscomplexobj(lam)
    p, q = P / eta, lam.astype(complex) / eta
    disc = np.sqrt(p * p + 4 * q)
    m1, m2 = (-p + disc) / 2, (-p - disc) / 2
    out = np.empty((lam.size, 4, 2), dtype=complex)
    d = m1 - m2
    bad = np.abs(d) <= 1e-6 * (np.abs(m1) + np.abs(m2) + 1.0)
    good = ~bad
    if np.any(good):
        a1, a2, dd = m1[good], m2[good], d[good]
        z1, z2 = np.sqrt(a1), np.sqrt(a2)
        c1, c2 = np.cosh(z1), np.cosh(z2)
        sz = lambda z: np.where(np.abs(z) < 1e-8, 1.0 + z * z / 6.0, np.sinh(z) / np.where(z == 0, 1, z))
        s1, s2 = sz(z1), sz(z2)
        out[good, :, 0] = np.stack([(c1 - c2), (a1 * s1 - a2 * s2), (a1 * c1 - a2 * c2),
                                    (a1 * a1 * s1 - a2 * a2 * s2)], axis=1) / dd[:, None]
        out[good, :, 1] = np.stack([(s1 - s2), (c1 - c2), (a1 * s1 - a2 * s2), (a1 * c1 - a2 * c2)],
                                   axis=1) / dd[:, None]
    for i in np.flatnonzero(bad):
        A = np.array([[0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [lam[i] / eta, 0, -P / eta, 0]], dtype=complex)
        out[i] = expm(A)[:, 2:]
    return out if cplx else out.real


def characteristic_determinant(lam, P: float, eta: float, k: float = 0.0, formulation: str = "paper"):
    """Exact characteristic function D(lam; P) of the linear clamped-free beam (module docstring, 1).

    ``lam = omega^2`` (real or complex, scalar or array); roots of D are the eigenvalues. Scaled to
    be O(1) near the roots (divided by the squared norm of the transfer block) so that sign-change
    bracketing and double-root location work over a wide range of lam.
    """
    _check_formulation(formulation)
    lam_arr = np.asarray(lam)
    T = _transfer(lam_arr, P, eta)
    row1 = T[:, 2]  # X''(1)
    row2 = eta * T[:, 3] + k * T[:, 0]  # eta X'''(1) + k X(1)
    if formulation == "variational":
        row2 = row2 + P * T[:, 1]
    scale = np.abs(T).max(axis=(1, 2))
    D = (row1[:, 0] * row2[:, 1] - row1[:, 1] * row2[:, 0]) / (scale * scale)
    return D.reshape(lam_arr.shape) if lam_arr.ndim else D[0]


def _lam_roots(P, eta, k, formulation, lam_max, n_grid=4000, positive_only=False):
    """All real roots of D(lam) in (-lam_max, lam_max): sign changes on a grid uniform in
    sign(lam) sqrt(|lam|) (the roots are roughly evenly spaced in sqrt(omega)), refined by Brent."""
    s = np.linspace(0.0 if positive_only else -math.sqrt(lam_max), math.sqrt(lam_max), 2 * n_grid + 1)
    lams = np.sign(s) * s * s
    d = characteristic_determinant(lams, P, eta, k, formulation)
    roots = []
    f = lambda x: float(characteristic_determinant(x, P, eta, k, formulation))
    for i in range(len(lams) - 1):
        if d[i] == 0.0:
            roots.append(lams[i])
        elif d[i] * d[i + 1] < 0:
            roots.append(brentq(f, lams[i], lams[i + 1], xtol=1e-14 * max(1.0, abs(lams[i])), rtol=1e-15))
    return np.array(roots)


def beam_frequencies(n: int, P: float, eta: float, k: float = 0.0, formulation: str = "paper") -> np.ndarray:
    """First ``n`` eigenvalues as circular frequencies omega = sqrt(lam), ascending (module docstring, 1).

    A negative eigenvalue (past divergence) is returned as ``sign(lam) sqrt(|lam|)``. Raises
    ValueError past the flutter load of the "paper" formulation (the first pair is complex there)
    and when fewer than ``n`` real eigenvalues exist below the search bound.
    """
    if int(n) != n or n < 1:
        raise ValueError(f"n must be an integer >= 1, got {n!r}")
    if not eta > 0:
        raise ValueError(f"eta must be > 0, got {eta!r}")
    # the bare beam's n-th eigenvalue is eta b_n^4, b_n < n pi; leave room for the load shifting them
    if formulation == "paper" and P > 0 and P >= beck_flutter_load(float(eta), float(k))[0]:
        raise ValueError(f"P = {P!r} is at or past the flutter load {beck_flutter_load(float(eta), float(k))[0]!r}: "
                         "the first two eigenvalues are a complex pair")
    lam_max = eta * ((n + 1.5) * math.pi) ** 4 + 4 * abs(P) ** 2 / eta + 10 * abs(k)
    roots = _lam_roots(P, eta, k, formulation, lam_max, n_grid=100 * (n + 2))
    if len(roots) < n:
        raise ValueError(f"only {len(roots)} real eigenvalues below lam = {lam_max:.3g} for P = {P!r} "
                         f"({formulation}); the others are complex (past flutter) or out of range")
    lam = roots[:n]
    return np.sign(lam) * np.sqrt(np.abs(lam))


def euler_critical_load(eta: float, k: float = 0.0) -> float:
    """Divergence load of the variational (conservative) cantilever: the smallest P > 0 with
    D(0; P) = 0. With k = 0 this is pi^2 eta / 4 (module docstring, 1)."""
    f = lambda P: characteristic_determinant(0.0, P, eta, k, "variational")
    lo, hi = 0.05 * eta, 0.05 * eta
    while f(lo) * f(hi + 0.05 * eta) > 0:
        hi += 0.05 * eta
        if hi > 10 * eta:
            raise ValueError(f"no divergence load below P = 10 eta for k = {k!r}")
    return brentq(f, hi, hi + 0.05 * eta, xtol=1e-14 * eta, rtol=1e-15)


@lru_cache(maxsize=32)
def beck_flutter_load(eta: float, k: float = 0.0) -> tuple[float, float]:
    """Flutter load of the paper-formulation (follower-load) cantilever and the frequency there.

    Returns ``(P_f, omega_f)``: the load where the first two eigenvalues merge, located as a double
    root of D (D = dD/dlam = 0, solved by Newton from a bisection estimate on the number of real
    eigenvalues, complex-step derivative). With k = 0, P_f / eta ~= 20.05 (Beck 1952). Module docstring, 1.
    """
    # above the second bare-beam eigenvalue eta b_2^4 (b_2 = 4.6941: the second root of
    # cos b cosh b + 1 = 0, found here, not taken from deafm.shapes)
    b2 = brentq(lambda b: math.cos(b) * math.cosh(b) + 1.0, 4.0, 5.0, xtol=1e-15, rtol=1e-15)
    lam_top = 1.5 * eta * b2 ** 4

    def n_low(P):  # number of real eigenvalues of the first pair (coarse grid)
        r = _lam_roots(P, eta, k, "paper", lam_top, n_grid=80, positive_only=True)
        return np.sum(r < lam_top / 1.25)

    lo, hi = 0.0, 40.0 * eta  # two real eigenvalues at lo, fewer at hi
    if n_low(hi) >= 2:
        raise ValueError("no flutter below P = 40 eta")
    for _ in range(16):  # to ~6e-4 eta; Newton on the double root does the rest
        mid = 0.5 * (lo + hi)
        if n_low(mid) >= 2:
            lo = mid
        else:
            hi = mid
    r = _lam_roots(lo, eta, k, "paper", lam_top, n_grid=400, positive_only=True)
    lam0 = 0.5 * (r[0] + r[1]) if len(r) >= 2 else r[0]
    h = 1e-20 * lam0  # complex-step derivative: D is real-analytic in lam

    def eqs(z):
        lam, P = z
        D = characteristic_determinant(complex(lam, h), P, eta, k, "paper")
        return [D.real, D.imag / h]

    sol, _, ier, msg = fsolve(eqs, [lam0, 0.5 * (lo + hi)], full_output=True, xtol=1e-13)
    # "xtol too small" (ier 2) means it stalled at round-off: accept when the bracket agrees
    if ier not in (1, 2) or not (lo - 0.01 * eta <= sol[1] <= hi + 0.01 * eta):
        raise ValueError(f"flutter load not located (Newton on the double root failed: {msg})")
    return float(sol[1]), float(math.sqrt(sol[0]))


def cantilever_tip_deflection(F: float, eta: float) -> float:
    """Tip deflection F / (3 eta) of the linear cantilever under a tip load F (module docstring, 2)."""
    return F / (3.0 * eta)


def ref42_Z(delta, eta: float, eta3: float):
    """Initial separation Z for an equilibrium gap Delta: Z = Delta + eta3 / (3 eta Delta^2)
    (nondimensional, or any consistent length unit with eta3 scaled accordingly). Module docstring, 2."""
    delta = np.asarray(delta, dtype=float)
    return delta + eta3 / (3.0 * eta * delta**2)


def ref42_fold(eta: float, eta3: float) -> tuple[float, float]:
    """Fold (jump to contact) of the ref42 curve: (Z*, Delta*) = (1.5 Delta*, (2 eta3 / (3 eta))^(1/3))."""
    d = (2.0 * eta3 / (3.0 * eta)) ** (1.0 / 3.0)
    return 1.5 * d, d


def cubic_oscillator_frequency(omega0: float, alpha_q: float, alpha_c: float, W0: float,
                               n: int = 256) -> float:
    """Exact circular frequency 2 pi / T of Eq. 37 (C = 0) released from rest at W = W0 (module
    docstring, 3). Raises ValueError when the motion is not a bounded oscillation about 0."""
    if W0 == 0:
        return float(omega0)
    U = np.polynomial.Polynomial([0.0, 0.0, omega0**2 / 2, alpha_q / 3, alpha_c / 4])
    E = U(W0)
    rest = E - U  # E - U(W) >= 0 inside the orbit, vanishes at W0
    r = rest.roots()
    real = np.sort(r[np.abs(r.imag) <= 1e-9 * abs(W0)].real)
    others = real[np.abs(real - W0) > 1e-9 * abs(W0)]
    side = others[np.sign(others) == -np.sign(W0)]
    if side.size == 0:
        raise ValueError(f"W0 = {W0!r} gives no bounded oscillation about 0")
    W1 = side[np.argmin(np.abs(side))]
    # any root between 0 and W0 other than W0 would mean escape over the potential barrier
    if np.any((others - 0) * (others - W0) < 0):
        raise ValueError(f"W0 = {W0!r} lies beyond the potential barrier")
    Q, remainder = divmod(rest, np.polynomial.Polynomial([-W0 * W1, W0 + W1, -1.0]))  # (W0 - W)(W - W1)
    c, h = 0.5 * (W0 + W1), 0.5 * (W0 - W1)
    theta = (np.arange(n) + 0.5) * math.pi / n  # midpoint rule = trapezoid on the periodic extension
    q = Q(c - h * np.cos(theta))
    if np.any(q <= 0):
        raise ValueError("inner factor not positive: W0 is not inside a potential well")
    T = 2.0 * np.sum(1.0 / np.sqrt(2.0 * q)) * math.pi / n
    return float(2.0 * math.pi / T)


def lindstedt_backbone(omega0: float, alpha_q: float, alpha_c: float, a):
    """Eq. 39: omega = omega0 [1 + (9 omega0^2 alpha_c - 10 alpha_q^2) a^2 / (24 omega0^4)]."""
    a = np.asarray(a, dtype=float)
    return omega0 * (1.0 + (9.0 * omega0**2 * alpha_c - 10.0 * alpha_q**2) * a**2 / (24.0 * omega0**4))


def static_tip_deflection(F0: float, P: float, eta: float, k: float = 0.0, formulation: str = "paper") -> float:
    """Tip deflection of the linear beam eta w'''' + P w'' = 0 under the linearised tip load
    F0 + k w(1) (module docstring, 1 with lam = 0 and the end force kept):
    w(0) = w'(0) = w''(1) = 0 and eta w'''(1) + k w(1) [+ P w'(1), variational] = -F0.
    With P = k = 0 this is F0 / (3 eta)."""
    _check_formulation(formulation)
    A = np.array([[0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [0, 0, -P / eta, 0]], dtype=float)
    T = expm(A)[:, 2:]
    row2 = eta * T[3] + k * T[0] + (P * T[1] if formulation == "variational" else 0.0)
    ab = np.linalg.solve(np.array([T[2], row2]), np.array([0.0, -F0]))
    return float(T[0] @ ab)


def trapezoidal_frequency(omega: float, dt: float) -> float:
    """Frequency with which the trapezoidal rule (Newmark average acceleration, i.e. generalized-alpha
    at rho_inf = 1) reproduces the oscillation x'' + omega^2 x = 0 at the fixed step ``dt``.

    The one-step map has eigenvalues (1 - (omega dt/2)^2 +- i omega dt) / (1 + (omega dt/2)^2), of unit
    modulus and argument theta with tan(theta/2) = omega dt / 2, so the discrete frequency is
    ``(2/dt) arctan(omega dt / 2) = omega (1 - (omega dt)^2 / 12 + ...)``: a pure period elongation."""
    if not (dt > 0 and omega >= 0):
        raise ValueError(f"need omega >= 0 and dt > 0, got omega = {omega!r}, dt = {dt!r}")
    return 2.0 / dt * math.atan(0.5 * omega * dt)


def base_excited_tip(Omega: float, P: float, eta: float, c: float, k: float = 0.0,
                     formulation: str = "paper") -> complex:
    """Tip transmissibility W(1) / Y of the linear clamped-free beam driven at the holder (exact).

    Derivation (docs/reference.md#base-excitation; the linearisation of derivation 1). The holder
    moves as y_b = Y cos(Omega t); in the relative coordinate the beam carries the inertial load
    Omega^2 Y cos(Omega t) per unit length, damping acts on the relative velocity, and the tip force
    F(Z - y_b - w1) linearised is F0 + k (w1 + y_b). With w = Re(W(x) e^{i Omega t}) and
    ``lam = Omega^2 - i c Omega``:

        eta W'''' + P W'' - lam W = Omega^2 Y,   W(0) = W'(0) = 0,   W''(1) = 0,
        eta W'''(1) [+ P W'(1), "variational"] + k (W(1) + Y) = 0.

    W = W_p + h with the constant particular solution W_p = -Omega^2 Y / lam; h solves the
    homogeneous equation with h(0) = -W_p, h'(0) = 0, h''(0) = a, h'''(0) = b, so
    (h, h', h'', h''')(1) = expm(A) (-W_p, 0, a, b) with the companion matrix A of
    h'''' = (lam h - P h'') / eta; the two tip conditions are a 2 x 2 linear system in (a, b).
    Returns W(1) / Y (complex: its modulus is the tip amplitude per unit base amplitude, its
    argument the phase against the holder)."""
    _check_formulation(formulation)
    if not (Omega > 0 and eta > 0 and c >= 0):
        raise ValueError(f"need Omega > 0, eta > 0 and c >= 0, got Omega={Omega!r}, eta={eta!r}, c={c!r}")
    lam = Omega * Omega - 1j * c * Omega
    Wp = -Omega * Omega / lam  # per unit Y
    A = np.array([[0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [lam / eta, 0, -P / eta, 0]], dtype=complex)
    E = expm(A)
    y_fixed = E[:, 0] * (-Wp)  # (h, h', h'', h''')(1) from h(0) = -W_p
    Ea, Eb = E[:, 2], E[:, 3]
    pv = P if formulation == "variational" else 0.0

    def tip_rows(col, const):
        return eta * col[3] + pv * col[1] + k * (col[0] + const)

    M = np.array([[Ea[2], Eb[2]], [tip_rows(Ea, 0.0), tip_rows(Eb, 0.0)]])
    rhs = -np.array([y_fixed[2], tip_rows(y_fixed, Wp + 1.0)])
    a, b = np.linalg.solve(M, rhs)
    return complex(Wp + y_fixed[0] + a * Ea[0] + b * Eb[0])


# ================================================================================================
# Issue 18 (honest independence): references from the Params fields alone
# ================================================================================================
r"""Independent references computed from the raw :class:`~deafm.params.Params` fields (L, b, d, mu,
ell, eps, H, R, Z, rho, c, phi_dc, phi_ac, y_base, a0, E_star, stretching) and nothing else in
``src/``: the groups of Eq. 18, the first clamped-free mode and the lift g (Eq. 23) written out
here, the single-mode Galerkin integrals Y1..Y11 (Eq. 28) by Gauss-Legendre quadrature of our own,
the groups of Eq. 31, 33, 37 and 44-45, the damped Mathieu tongue by a Magnus integrator of our
own, the dimensional Hertz/DMT tip law with the exact point-loaded cantilever, and the FM-AFM
first-order frequency shift with the exact beam's tip-referred modal stiffness.

Derivation 4 (exact beam with the DMT law).  With no voltage and no stretching the static beam is
``EI w'''' = 0`` with a tip point load F (positive towards the sample), so the tip deflection is
``F / k``, ``k = 3 EI / L^3`` (Euler-Bernoulli cantilever), and in the DE model the bending stiffness
is ``EI = (eta1 + eta2) mu I = 52 mu I + 2 mu A ell^2`` (Eq. 7, 16 and 18). With the gap D the
equilibrium is ``Z = D + F(D) / k``. The dimensional law (docs/reference.md#tip-sample-laws,
Derjaguin, Muller and Toporov, J. Colloid Interface Sci. 53, 314 (1975)):
``F(D) = H R / (6 D^2)`` for D >= a0 (van der Waals attraction, Eq. 9), and
``F(D) = H R / (6 a0^2) - (4/3) E* sqrt(R) (a0 - D)^(3/2)`` for D < a0 (the adhesion at a0 less the
Hertz repulsion). The energy ``k w^2 / 2 - int F dw`` has the second derivative ``k + F'(D)``
(dD/dw = -1), so a point is stable exactly when ``dZ/dD = 1 + F'(D) / k > 0``. The contact onset
D = a0 is the pull-off point ``Z* = a0 + F(a0) / k``; on the contact branch (D < a0) dZ/dD > 1, so
D(Z) is unique there and found by bracketing.

Derivation 5 (damped Mathieu equation).  Eq. 45 linearised about W = 0 (the drive F1 does not
enter the stability) is ``W'' + C W' + omega0^2 (1 + eps cos(Omega t)) W = 0`` with
``eps = -(F2 + F3) / omega0^2``. ``W = exp(-C t / 2) u`` gives the undamped Hill equation
``u'' + (omega0^2 (1 + eps cos(Omega t)) - C^2 / 4) u = 0`` whose monodromy has determinant 1; the
multipliers of W are those of u times exp(-C T / 2), T = 2 pi / Omega. W loses stability where
``|tr M_u| = 2 cosh(C T / 2)``: ``tr M_u = -2 cosh(C T / 2)`` bounds the principal region (Omega near
2 omega0, multiplier -1), ``+2 cosh(C T / 2)`` the first (Omega near omega0, +1). First-order
averaging gives the principal width ``2 sqrt((eps omega0 / 2)^2 - C^2)``
(Nayfeh & Mook 1979, Sec. 5.7). M_u is computed by the fourth-order Magnus integrator with two
Gauss points (Iserles & Norsett 1999), each step the exponential of a traceless 2 x 2 matrix in
closed form: ``exp(S) = cosh(s) I + sinh(s) / s S``, ``s^2 = -det S``.

Derivation 6 (FM-AFM first-order shift, Giessibl, Phys. Rev. B 56, 16010 (1997)).  The tip
coordinate q of the first mode, ``m1 q'' + k1 q = F(Z - q)``, orbits as ``q = q0 + A cos(theta)``;
balancing the first harmonic, ``Delta omega / omega1 = -(1 / (2 pi k1 A)) int_0^{2 pi}
F(g0 - A cos(theta)) cos(theta) dtheta`` with g0 = Z - q0, and for ``F = eta3 / g^2``
(``int cos / (g0 - A cos)^2 = 2 pi A / (g0^2 - A^2)^(3/2)``):
``Delta omega / omega1 = -eta3 / (k1 (g0^2 - A^2)^(3/2))`` (nondimensional). The modal mass referred
to the tip is ``m1 = int X Y / (X(1) Y(1))`` with X the first mode of the linear beam
``eta X'''' + P X'' = lam X`` (P = beta2 V_DC, derivation 1, k = 0) and Y its adjoint: Y = X for the
variational (self-adjoint) formulation; for the paper's follower load, integrating
``int (eta X'''' + P X'') Y`` by parts with the conditions of X leaves
``[X' (eta Y'' + P Y) - X (eta Y''' + P Y')]_{x=1}``, so Y(0) = Y'(0) = 0,
``eta Y''(1) + P Y(1) = 0`` and ``eta Y'''(1) + P Y'(1) = 0``. Then ``k1 = omega1^2 m1``. The static
q0 at Z solves ``q0 = s F(Z - q0)`` with s the linear tip compliance of the loaded beam
(:func:`static_tip_deflection`).
"""

from dataclasses import dataclass as _dataclass

from scipy.integrate import quad as _quad


@_dataclass(frozen=True)
class Groups:
    """The groups of Eq. 18 (and Eq. 41) computed here from the Params fields."""

    area: float  # A = b d (m^2)
    inertia: float  # I = b d^3 / 12 (m^4)
    eta: float  # eta1 + eta2 = 52 + 2 A ell^2 / I
    beta1: float  # 306 A L^2 / I (0 without stretching)
    beta2: float  # A L^2 / I
    eta3: float  # H R / (6 mu I)
    V_DC: float  # (eps / mu) (phi_dc / d)^2
    VdVa: float  # V_DC V_AC = (eps / mu) phi_dc phi_ac / d^2
    V_AC: float  # phi_ac / phi_dc
    Z: float  # Z / L
    c: float
    time_scale: float  # sqrt(rho A L^4 / (mu I)), s per unit nondimensional time
    EI: float  # (eta1 + eta2) mu I, N m^2


def groups(p) -> Groups:
    """Eq. 18 and 41 from the raw fields of ``p`` (nothing computed by deafm)."""
    A, I = p.b * p.d, p.b * p.d**3 / 12.0
    eta = 52.0 + 2.0 * A * p.ell**2 / I
    v = p.eps / p.mu / p.d**2
    return Groups(area=A, inertia=I, eta=eta, beta1=306.0 * A * p.L**2 / I if p.stretching else 0.0,
                  beta2=A * p.L**2 / I, eta3=p.H * p.R / (6.0 * p.mu * I), V_DC=v * p.phi_dc**2,
                  VdVa=v * p.phi_dc * p.phi_ac, V_AC=p.phi_ac / p.phi_dc if p.phi_dc else 0.0, Z=p.Z / p.L,
                  c=p.c, time_scale=math.sqrt(p.rho * A * p.L**4 / (p.mu * I)), EI=eta * p.mu * I)


@lru_cache(maxsize=1)
def _mode1_constants():
    """(b1, s1, norm) of phi_1 = cos(b x) - cosh(b x) + s (sinh(b x) - sin(b x)) (docs/reference.md#mode-shapes):
    cos b cosh b = -1 solved here; the norm makes int phi^2 = 1 (Gauss quadrature below)."""
    b = brentq(lambda x: math.cos(x) * math.cosh(x) + 1.0, 1.5, 2.5, xtol=1e-15, rtol=1e-15)
    s = (math.cosh(b) + math.cos(b)) / (math.sinh(b) + math.sin(b))
    x, w = _gauss()
    raw = np.cos(b * x) - np.cosh(b * x) + s * (np.sinh(b * x) - np.sin(b * x))
    return b, s, math.sqrt(float(w @ raw**2))


@lru_cache(maxsize=1)
def _gauss(n: int = 60):
    """Gauss-Legendre nodes and weights on [0, 1] (n = 60: exact for these entire integrands to
    round-off; checked against adaptive quadrature in tests/verification)."""
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


def mode1(x, k: int = 0):
    """k-th derivative (k = 0..4) of the first clamped-free mode, phi_1(1) = -2, int phi_1^2 = 1."""
    b, s, nrm = _mode1_constants()
    bx = b * np.asarray(x, dtype=float)
    c, sn, ch, sh = np.cos(bx), np.sin(bx), np.cosh(bx), np.sinh(bx)
    trig = [(c, sn), (-sn, c), (-c, -sn), (sn, -c), (c, sn)][k]  # (d^k cos, d^k sin) / b^k
    hyp = (ch, sh) if k % 2 == 0 else (sh, ch)  # (d^k cosh, d^k sinh) / b^k
    return b**k * (trig[0] - hyp[0] + s * (hyp[1] - trig[1])) / nrm


def lift_g(x, k: int = 0):
    """k-th derivative of the lift g(x) = -x^2/6 + x^3/2 - x^4/2 + x^5/6 (Eq. 23)."""
    poly = np.polynomial.Polynomial([0.0, 0.0, -1.0 / 6.0, 0.5, -0.5, 1.0 / 6.0])
    return (poly.deriv(k) if k else poly)(np.asarray(x, dtype=float))


def single_mode_coefficients(p, formulation: str = "paper") -> dict:
    """Y1..Y11 (Eq. 28) and the groups of Eq. 31, 33, 37, 44-45 for ``p``, computed here.

    The "variational" formulation replaces Y9 by (beta1 / 3) int phi'^4 and Y10 by
    -beta2 int phi'^2 (docs/reference.md#variational; the g terms are unchanged since g'(1) = 0).
    Returns a dict with the Y's and A, B, M, C, K, Knq, Knc, Gamma1, K1, omega0, alpha_q, alpha_c,
    C_bar, F1, F2, F3 (Eq. 44-45: F1 = -2 V_DC V_AC Y11 A / M, F2 = -2 V_DC V_AC Y10 / M,
    F3 = -2 V_DC V_AC Y11 B / M), phi_tip = phi_1(1), and eps = -(F2 + F3) / omega0^2."""
    _check_formulation(formulation)
    G = groups(p)
    eta, b1, b2 = G.eta, G.beta1, G.beta2
    x, w = _gauss()
    ph = [mode1(x, k) for k in range(5)]
    g = [lift_g(x, k) for k in range(5)]
    I = lambda f: float(w @ f)
    Y = {"Y1": I(g[0] * ph[0]), "Y2": I(eta * ph[0] * ph[4]), "Y3": I(eta * g[4] * ph[0]),
         "Y4": -I(b1 * ph[0] * g[1] ** 2 * g[2]), "Y5": -I(2 * b1 * ph[0] * g[1] * g[2] * ph[1]),
         "Y6": -I(b1 * ph[0] * g[1] ** 2 * ph[2]), "Y7": -I(b1 * ph[0] * g[2] * ph[1] ** 2),
         "Y8": -I(2 * b1 * ph[0] * g[1] * ph[1] * ph[2]), "Y9": I(-b1 * ph[0] * ph[1] ** 2 * ph[2]),
         "Y10": I(b2 * ph[0] * ph[2]), "Y11": I(b2 * ph[0] * g[2])}
    if formulation == "variational":
        Y["Y9"] = I(b1 / 3.0 * ph[1] ** 4)
        Y["Y10"] = -I(b2 * ph[1] ** 2)
    phi_tip = float(mode1(1.0))
    Z, e3, V = G.Z, G.eta3, G.V_DC
    A = -e3 / (Z**2 * eta)  # Eq. 31
    B = -2.0 * e3 * phi_tip / (Z**3 * eta)
    M = 1.0 + B * Y["Y1"]  # Eq. 33
    C = G.c * M
    K = Y["Y2"] + B * Y["Y3"] + 3 * A**2 * B * Y["Y4"] + A**2 * (Y["Y5"] + Y["Y6"])
    Knq = 3 * A * B**2 * Y["Y4"] + 2 * A * B * (Y["Y5"] + Y["Y6"]) + A * (Y["Y7"] + Y["Y8"])
    Knc = B**3 * Y["Y4"] + B**2 * (Y["Y5"] + Y["Y6"]) + B * (Y["Y7"] + Y["Y8"]) + Y["Y9"]
    Gamma1 = V * Y["Y10"] + B * V * Y["Y11"]
    om2 = (K + Gamma1) / M
    if not om2 > 0:
        raise ValueError(f"omega0^2 = (K + Gamma1) / M = {om2!r} is not positive (phi_dc = {p.phi_dc!r} V is past "
                         "the single-mode critical voltage)")
    F1b, F2b, F3b = -2 * G.VdVa * Y["Y11"] * A, -2 * G.VdVa * Y["Y10"], -2 * G.VdVa * Y["Y11"] * B
    out = dict(Y)
    out.update(A=A, B=B, M=M, C=C, K=K, Knq=Knq, Knc=Knc, Gamma1=Gamma1, K1=A * V * Y["Y11"],
               omega0=math.sqrt(om2), alpha_q=Knq / M, alpha_c=Knc / M, C_bar=C / M, F1=F1b / M, F2=F2b / M,
               F3=F3b / M, phi_tip=phi_tip)
    out["eps"] = -(out["F2"] + out["F3"]) / om2
    return out


def backbone_coefficient(omega0: float, alpha_q: float, alpha_c: float) -> float:
    """kappa of omega = omega0 + kappa a^2 (Eq. 39; Eq. 46 corrected, erratum E4):
    (9 alpha_c omega0^2 - 10 alpha_q^2) / (24 omega0^3)."""
    return (9.0 * alpha_c * omega0**2 - 10.0 * alpha_q**2) / (24.0 * omega0**3)


def _expm_traceless(S):
    """exp of traceless 2 x 2 matrices S (..., 2, 2) in closed form (derivation 5)."""
    s2 = -(S[..., 0, 0] * S[..., 1, 1] - S[..., 0, 1] * S[..., 1, 0])  # s^2 = -det S
    s = np.sqrt(s2.astype(complex))
    sh = np.where(np.abs(s) < 1e-8, 1.0 + s2 / 6.0, np.sinh(s) / np.where(s == 0, 1.0, s)).real
    ch = np.cosh(s).real
    out = S * sh[..., None, None]
    out[..., 0, 0] += ch
    out[..., 1, 1] += ch
    return out


def hill_monodromy_trace(Omega: float, omega0: float, eps: float, c: float, n_steps: int = 400) -> float:
    """tr M_u of ``u'' + (omega0^2 (1 + eps cos(Omega t)) - c^2 / 4) u = 0`` over T = 2 pi / Omega by the
    fourth-order Magnus method with ``n_steps`` steps (derivation 5)."""
    T = 2.0 * math.pi / Omega
    h = T / n_steps
    t0 = np.arange(n_steps) * h
    r = math.sqrt(3.0) / 6.0
    q = lambda t: omega0**2 * (1.0 + eps * np.cos(Omega * t)) - 0.25 * c * c
    q1, q2 = q(t0 + (0.5 - r) * h), q(t0 + (0.5 + r) * h)
    # A(t) = [[0, 1], [-q, 0]]; Omega4 = h/2 (A1 + A2) + sqrt(3) h^2 / 12 [A2, A1]
    # [A2, A1] = A2 A1 - A1 A2 = [[q2 - q1, 0], [0, q1 - q2]]
    S = np.zeros((n_steps, 2, 2))
    S[:, 0, 1] = h
    S[:, 1, 0] = -0.5 * h * (q1 + q2)
    d = math.sqrt(3.0) * h * h / 12.0 * (q2 - q1)
    S[:, 0, 0], S[:, 1, 1] = d, -d
    E = _expm_traceless(S)
    Mt = np.eye(2)
    for k in range(n_steps):
        Mt = E[k] @ Mt
    return float(Mt[0, 0] + Mt[1, 1])


def damped_mathieu_edges(omega0: float, eps: float, c: float, region: str = "principal",
                         n_steps: int = 400, xtol: float = 1e-12) -> tuple[float, float]:
    """The two edges (Omega_lower, Omega_upper) of the instability region of the damped Mathieu
    equation ``W'' + c W' + omega0^2 (1 + eps cos(Omega t)) W = 0`` (derivation 5): ``region`` =
    "principal" (Omega near 2 omega0, multiplier -1) or "first" (Omega near omega0, +1). Raises
    ValueError when the region is closed (the damping too large) at its centre."""
    if region not in ("principal", "first"):
        raise ValueError(f"region must be 'principal' or 'first', got {region!r}")
    sgn, centre = (-1.0, 2.0 * omega0) if region == "principal" else (1.0, omega0)

    def h(Om):  # > 0 inside the region
        return sgn * hill_monodromy_trace(Om, omega0, eps, c, n_steps) - 2.0 * math.cosh(math.pi * c / Om)

    # the centre of the region shifts by O(eps^2): search the few points about the nominal centre
    width = abs(eps) * omega0 / 2.0 if region == "principal" else eps * eps * omega0
    probes = centre + width * np.linspace(-0.5, 0.5, 11)
    vals = [h(x) for x in probes]
    i = int(np.argmax(vals))
    if vals[i] <= 0:
        raise ValueError(f"the {region} region is closed: eps = {eps!r}, c = {c!r}, omega0 = {omega0!r}")
    mid = float(probes[i])
    edges = []
    for direction in (-1.0, 1.0):
        step = width if width > 0 else 1e-3 * omega0
        a = mid
        b = mid + direction * step
        while h(b) > 0:
            a, b = b, b + direction * step
            if abs(b - mid) > 0.5 * centre:
                raise ValueError(f"no edge of the {region} region found within {0.5 * centre!r} of its centre")
        edges.append(brentq(h, min(a, b), max(a, b), xtol=xtol, rtol=4 * np.finfo(float).eps))
    return edges[0], edges[1]


def averaged_tongue_width(omega0: float, eps: float, c: float) -> float:
    """First-order averaging width of the principal region, 2 sqrt((eps omega0 / 2)^2 - c^2) (derivation 5)."""
    d = (eps * omega0 / 2.0) ** 2 - c * c
    if d < 0:
        raise ValueError(f"the principal region is closed at eps = {eps!r}, c = {c!r}")
    return 2.0 * math.sqrt(d)


# -- derivation 4: the exact beam under the dimensional DMT law -----------------------------------

def _check_exact_beam(p):
    if p.stretching or p.phi_dc != 0.0 or p.phi_ac != 0.0:
        raise ValueError("the exact beam needs stretching=False and phi_dc = phi_ac = 0 (a linear "
                         f"cantilever under a tip point load), got stretching={p.stretching!r}, "
                         f"phi_dc={p.phi_dc!r}, phi_ac={p.phi_ac!r}")
    if not p.E_star > 0:
        raise ValueError(f"E_star must be > 0 for the DMT law, got {p.E_star!r}")


def dmt_force_si(D, p, deriv: int = 0):
    """Dimensional DMT tip force (N, positive towards the sample) at the gap D (m), or its
    derivative dF/dD (``deriv`` = 1, N/m); derivation 4 and docs/reference.md#tip-sample-laws."""
    D = np.asarray(D, dtype=float)
    HR6, a0, kap = p.H * p.R / 6.0, p.a0, 4.0 / 3.0 * p.E_star * math.sqrt(p.R)
    inside = D < a0
    Dout = np.where(inside, a0, D)
    pen = np.where(inside, a0 - D, 0.0)
    if deriv == 0:
        return np.where(inside, HR6 / a0**2 - kap * pen**1.5, HR6 / Dout**2)
    if deriv == 1:
        return np.where(inside, 1.5 * kap * np.sqrt(pen), -2.0 * HR6 / Dout**3)
    raise ValueError(f"deriv must be 0 or 1, got {deriv!r}")


def exact_beam_stiffness_si(p) -> float:
    """Static tip stiffness 3 EI / L^3 (N/m) of the Euler-Bernoulli cantilever, EI = (52 + 2 A ell^2 / I) mu I."""
    return 3.0 * groups(p).EI / p.L**3


def exact_beam_Z(D, p):
    """Separation Z (m) of the equilibrium with gap D (m): Z = D + F(D) / k (derivation 4)."""
    _check_exact_beam(p)
    return np.asarray(D, dtype=float) + dmt_force_si(D, p) / exact_beam_stiffness_si(p)


def exact_beam_slope(D, p):
    """dZ/dD = 1 + F'(D) / k: the equilibrium at D is stable exactly where this is > 0."""
    _check_exact_beam(p)
    return 1.0 + dmt_force_si(D, p, 1) / exact_beam_stiffness_si(p)


def exact_beam_pull_off(p) -> float:
    """Pull-off separation Z* = a0 + F(a0) / k (m) at the contact onset D = a0 (derivation 4)."""
    return float(exact_beam_Z(p.a0, p))


def exact_beam_contact_gap(Z, p):
    """The gap D(Z) < a0 (m) of the contact-branch equilibrium at separation Z (m), Z < Z*
    (unique there: dZ/dD > 1); by Brent's method on Z(D) = Z (derivation 4)."""
    _check_exact_beam(p)
    z_star = exact_beam_pull_off(p)
    out = []
    for z in np.atleast_1d(np.asarray(Z, dtype=float)):
        if not z < z_star:
            raise ValueError(f"Z = {z!r} m is not below the pull-off Z* = {z_star!r} m: no contact branch there")
        lo = p.a0 - (z_star - z)  # dZ/dD > 1 below a0, so Z(lo) <= z
        out.append(brentq(lambda d: float(exact_beam_Z(d, p)) - z, lo, p.a0, xtol=1e-22, rtol=1e-15))
    return np.array(out) if np.ndim(Z) else out[0]


# -- derivation 6: the FM-AFM first-order shift with the exact beam -------------------------------

def _mode_from_transfer(lam, P, eta, x, ab):
    """X(x) for the initial data (X, X', X'', X''')(0) = (0, 0, a, b): exp(A x) applied to it, with the
    companion matrix A of eta X'''' + P X'' = lam X diagonalised once (its four roots are distinct
    for lam > 0: a real pair and an imaginary pair)."""
    Acomp = np.array([[0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [lam / eta, 0, -P / eta, 0]], dtype=float)
    r, V = np.linalg.eig(Acomp)
    coef = np.linalg.solve(V, np.array([0.0, 0.0, ab[0], ab[1]], dtype=complex))
    xs = np.atleast_1d(np.asarray(x, dtype=float))
    return (np.exp(np.outer(xs, r)) * coef) @ V[0]  # the first component, X(x)


def exact_tip_modal_stiffness(p, formulation: str = "paper") -> tuple[float, float]:
    """(k1, omega1): the tip-referred modal stiffness omega1^2 int X Y / (X(1) Y(1)) of the first mode
    of the linear beam with the voltage load (no tip force) and its frequency, nondimensional
    (derivation 6; X the mode, Y the adjoint mode)."""
    _check_formulation(formulation)
    G = groups(p)
    P, eta = G.beta2 * G.V_DC, G.eta
    # the first root of D(lam): below the bare beam's eta b1^4 for a compressive P >= 0 (the
    # load lowers it), searched on [0, 2 eta b1^4] (beam_frequencies would also locate the flutter
    # load first, which costs seconds)
    b1 = _mode1_constants()[0]
    roots = _lam_roots(P, eta, 0.0, formulation, 2.0 * eta * b1**4, n_grid=200, positive_only=True)
    if roots.size == 0:
        raise ValueError(f"no first eigenvalue found below 2 eta b1^4 at P = {P!r} ({formulation})")
    lam = float(roots[0])
    om1 = math.sqrt(lam)
    T = _transfer(lam, P, eta)[0]  # rows X, X', X'', X''' at 1; columns a, b
    # X: X''(1) = 0 (and the tip shear condition, singular at lam): null vector of the row X''(1)
    ab_x = np.array([-T[2, 1], T[2, 0]])
    if formulation == "variational":
        ab_y = ab_x
    else:
        r1 = eta * T[2] + P * T[0]  # eta Y''(1) + P Y(1)
        ab_y = np.array([-r1[1], r1[0]])
    x, w = _gauss()
    X = _mode_from_transfer(lam, P, eta, x, ab_x).real
    Y = _mode_from_transfer(lam, P, eta, x, ab_y).real
    m1 = float(w @ (X * Y)) / (float(T[0] @ ab_x) * float(T[0] @ ab_y))
    return lam * m1, om1


def exact_static_tip(p, Z: float | None = None, formulation: str = "paper") -> float:
    """Static tip deflection q0 (nondimensional, w/L) at the separation ``Z`` (m; default p.Z) of the
    linear beam with the voltage load under the van der Waals force eta3 / (Z - q0)^2 (fixed point)."""
    G = groups(p)
    s = static_tip_deflection(1.0, G.beta2 * G.V_DC, G.eta, 0.0, formulation)
    z = (p.Z if Z is None else Z) / p.L
    q = 0.0
    for _ in range(100):
        q_new = s * G.eta3 / (z - q) ** 2
        if abs(q_new - q) <= 1e-15 * abs(q_new):
            return q_new
        q = q_new
    raise ValueError(f"static tip deflection at Z = {z * p.L!r} m did not converge (past the snap-in)")


def fm_first_order_shift_hz(p, Z, A, formulation: str = "paper"):
    """First-order FM-AFM frequency shift Delta f (Hz) at separations ``Z`` (m) and tip amplitude ``A``
    (m), van der Waals law, with the exact beam's k1, omega1 and q0 (derivation 6):
    Delta omega / omega1 = -eta3 / (k1 (g0^2 - a^2)^(3/2)), g0 = Z/L - q0, a = A/L.
    Returns (delta_f_hz, k1, q0 per Z)."""
    G = groups(p)
    k1, om1 = exact_tip_modal_stiffness(p, formulation)
    f1 = om1 / (2.0 * math.pi * G.time_scale)
    Zs = np.atleast_1d(np.asarray(Z, dtype=float))
    q0 = np.array([exact_static_tip(p, z, formulation) for z in Zs])
    g0, a = Zs / p.L - q0, A / p.L
    rel = -G.eta3 / (k1 * (g0 * g0 - a * a) ** 1.5)
    return rel * f1, k1, q0


def exact_linear_frequency(p, k: float = 0.0, formulation: str = "paper") -> float:
    """First circular frequency (nondimensional) of the linear beam with the voltage load P = beta2 V_DC
    and a linearised tip spring k = dF/dw1 (derivation 1; k > 0 is the van der Waals attraction's
    negative spring), the first root of D(lam) searched on [0, 2 eta b1^4] (no flutter search)."""
    G = groups(p)
    P, eta = G.beta2 * G.V_DC, G.eta
    b1 = _mode1_constants()[0]
    roots = _lam_roots(P, eta, k, formulation, 2.0 * eta * b1**4, n_grid=200, positive_only=True)
    if roots.size == 0:
        raise ValueError(f"no first eigenvalue found below 2 eta b1^4 at P = {P!r}, k = {k!r} ({formulation})")
    return math.sqrt(float(roots[0]))


def fm_linear_law_error(p, Z, formulation: str = "paper"):
    """The first-order formula's relative error in the small-amplitude limit, exactly: the
    first-order shift -k / (2 k1) of the linearised tip spring k = 2 eta3 / g0^3 (g0 = Z/L - q0)
    against the exact frequency change of the beam with that spring (all its modes, not only the
    single-mode sqrt(1 - k / k1), whose remainder is k / (4 k1)); derivation 6. One value per Z."""
    G = groups(p)
    k1, om1 = exact_tip_modal_stiffness(p, formulation)
    out = []
    for z in np.atleast_1d(np.asarray(Z, dtype=float)):
        g0 = z / p.L - exact_static_tip(p, z, formulation)
        k = 2.0 * G.eta3 / g0**3
        out.append((-k / (2.0 * k1)) / (exact_linear_frequency(p, k, formulation) / om1 - 1.0) - 1.0)
    return np.array(out)
# =====================================================================================================
# Coverage references (issue 18, "cover what verify does not see"): generalized-alpha amplification,
# prescribed-loop observables, the tip-sample potentials, the Galerkin tensors. Written from the
# papers and textbooks cited in each docstring; they call nothing in src/ (not even Params methods).
# =====================================================================================================


def chung_hulbert_parameters(rho_inf: float) -> tuple[float, float, float, float]:
    """(alpha_m, alpha_f, gamma, beta) of the generalized-alpha method for the spectral radius at
    infinity ``rho_inf`` (Chung & Hulbert 1993, J. Appl. Mech. 60:371, Eq. 25 and 17):
    alpha_m = (2 rho_inf - 1)/(rho_inf + 1), alpha_f = rho_inf/(rho_inf + 1),
    gamma = 1/2 - alpha_m + alpha_f (second order), beta = (1 - alpha_m + alpha_f)^2 / 4."""
    if not (isinstance(rho_inf, (int, float)) and 0.0 <= rho_inf <= 1.0):
        raise ValueError(f"rho_inf must be a number in [0, 1], got {rho_inf!r}")
    r = float(rho_inf)
    am = (2.0 * r - 1.0) / (r + 1.0)
    af = r / (r + 1.0)
    return am, af, 0.5 - am + af, 0.25 * (1.0 - am + af) ** 2


def generalized_alpha_amplification(rho_inf: float, Omega_h: float, xi: float = 0.0) -> np.ndarray:
    """3 x 3 amplification matrix A of one generalized-alpha step on x'' + 2 xi w x' + w^2 x = 0,
    (x, h v, h^2 a)_{n+1} = A (x, h v, h^2 a)_n, as a function of Omega_h = w h alone.

    Derivation (Chung & Hulbert 1993, Sec. 3, here with w = 1 after scaling time by 1/w, so h =
    Omega_h and the scaled state (x, h v, h^2 a) makes A depend on Omega_h only). The balance at the
    intermediate times and the two Newmark updates,

        (1 - am) a1 + am a0 + 2 xi [(1 - af) v1 + af v0] + (1 - af) x1 + af x0 = 0,
        x1 = x0 + h v0 + h^2 [(1/2 - beta) a0 + beta a1],
        v1 = v0 + h [(1 - gamma) a0 + gamma a1],

    are L y1 = R y0 in y = (x, v, a); A = S L^{-1} R S^{-1} with S = diag(1, h, h^2). Its eigenvalues
    are the roots of the characteristic polynomial lambda^3 - 2 A1 lambda^2 + A2 lambda - A3 of the
    paper; the spectral radius tends to rho_inf as Omega_h -> infinity (a triple root at -rho_inf for
    these parameters, so the approach is slow: 1.7e-3 above rho_inf = 0.5 at Omega_h = 1e4)."""
    if not (Omega_h > 0 and math.isfinite(Omega_h)):
        raise ValueError(f"Omega_h must be a finite number > 0, got {Omega_h!r}")
    am, af, g, b = chung_hulbert_parameters(rho_inf)
    h = float(Omega_h)
    L = np.array([[1.0 - af, 2.0 * xi * (1.0 - af), 1.0 - am],
                  [1.0, 0.0, -h * h * b],
                  [0.0, 1.0, -h * g]])
    R = np.array([[-af, -2.0 * xi * af, -am],
                  [1.0, h, h * h * (0.5 - b)],
                  [0.0, 1.0, h * (1.0 - g)]])
    S = np.diag([1.0, h, h * h])
    return S @ np.linalg.solve(L, R) @ np.linalg.inv(S)


def amplification_invariants(A) -> np.ndarray:
    """(trace, sum of the principal 2 x 2 minors, determinant) of a 3 x 3 matrix: the coefficients
    2 A1, A2, A3 of its characteristic polynomial (basis-independent, so they compare amplification
    matrices written in different state variables)."""
    A = np.asarray(A, dtype=float)
    m2 = (A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0] + A[0, 0] * A[2, 2] - A[0, 2] * A[2, 0]
          + A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1])
    return np.array([np.trace(A), m2, np.linalg.det(A)])


# -- tip-sample laws in dimensional form (SI), from the Params fields alone ------------------------

def _second_moment(params) -> float:
    """I = b d^3 / 12 (m^4), from the fields b and d."""
    return params.b * params.d**3 / 12.0


def _vdw_or_dmt(params):
    """True for "vdw"; False for the DMT laws ("dmt", and "dmt_kv" whose conservative part is
    DMT's); ValueError for a law these references do not write (derivation 9 has the others)."""
    if params.force_law not in ("vdw", "dmt", "dmt_kv"):
        raise ValueError(f"these references write the vdw and DMT laws only, got force_law={params.force_law!r}")
    return params.force_law == "vdw"


def tip_force_SI(params, D):
    """Tip-sample force (N, positive towards the sample) at the gap D (m), from the fields H, R,
    force_law, a0 and E_star. Van der Waals sphere-plane (Eq. 9; Israelachvili, Intermolecular and
    Surface Forces, 3rd ed., 2011, Sec. 13.3): F = H R / (6 D^2). DMT (Derjaguin, Muller & Toporov
    1975; the form of docs/reference.md#tip-sample-laws): the same for D >= a0, and in contact the
    adhesion at a0 minus the Hertz repulsion of a sphere on a half-space (Johnson, Contact
    Mechanics, 1985, Eq. 4.23: P = (4/3) E* sqrt(R) delta^(3/2)),
    F = H R / (6 a0^2) - (4/3) E* sqrt(R) (a0 - D)^(3/2)."""
    D = np.asarray(D, dtype=float)
    H, R = params.H, params.R
    if _vdw_or_dmt(params):
        if not np.all(D > 0):
            raise ValueError(f"the van der Waals gap D must be > 0, got min {float(np.min(D))!r} m")
        return H * R / (6.0 * D * D)
    a0 = params.a0
    Dc = np.maximum(D, a0)
    delta = np.maximum(a0 - D, 0.0)
    return np.where(D >= a0, H * R / (6.0 * Dc * Dc),
                    H * R / (6.0 * a0 * a0) - (4.0 / 3.0) * params.E_star * math.sqrt(R) * delta**1.5)


def tip_potential_SI(params, D):
    """Potential U (J) of :func:`tip_force_SI` with dU/dD = F: -H R / (6 D) for D >= a0 (van der
    Waals, and DMT out of contact); in contact (DMT) U(a0) + int_a0^D F = -H R / (6 a0)
    + H R (D - a0) / (6 a0^2) + (8/15) E* sqrt(R) (a0 - D)^(5/2) (int (a0 - s)^(3/2) ds =
    -(2/5)(a0 - s)^(5/2)), continuous with its derivative at a0."""
    D = np.asarray(D, dtype=float)
    H, R = params.H, params.R
    if _vdw_or_dmt(params):
        if not np.all(D > 0):
            raise ValueError(f"the van der Waals gap D must be > 0, got min {float(np.min(D))!r} m")
        return -H * R / (6.0 * D)
    a0 = params.a0
    Dc = np.maximum(D, a0)
    delta = np.maximum(a0 - D, 0.0)
    return np.where(D >= a0, -H * R / (6.0 * Dc),
                    -H * R / (6.0 * a0) + H * R * (D - a0) / (6.0 * a0 * a0)
                    + (8.0 / 15.0) * params.E_star * math.sqrt(R) * delta**2.5)


def force_to_nondim(params, F_SI):
    """Newtons -> the force unit of Eq. 18, mu I / L^2 (the nondimensional F = F_SI L^2 / (mu I))."""
    return np.asarray(F_SI, dtype=float) * params.L**2 / (params.mu * _second_moment(params))


def joules_per_unit_energy(params) -> float:
    """Joules per nondimensional energy (force mu I / L^2 times length L): mu I / L."""
    return params.mu * _second_moment(params) / params.L


# -- prescribed loops: closed forms of per-cycle works, virial and peak forces ----------------------

def vdw_loop_integrals(D: float, a: float) -> tuple[float, float, float]:
    """(J0, J1, J2) = (1/2pi) int_0^2pi (1, cos th, ...) over the gap g = D - a cos th, 0 <= a < D:
    J0 = <1/g> = 1/sqrt(D^2 - a^2), J2 = <1/g^2> = D/(D^2 - a^2)^(3/2) and
    J1 = <cos th / g^2> = a/(D^2 - a^2)^(3/2) (Gradshteyn & Ryzhik 3.613.2 for int dth/(D - a cos th)
    = 2 pi / sqrt(D^2 - a^2); its derivatives in D and a give the other two)."""
    if not (0 <= a < D):
        raise ValueError(f"need 0 <= a < D, got a = {a!r}, D = {D!r}")
    q = D * D - a * a
    return 1.0 / math.sqrt(q), a / q**1.5, D / q**1.5


def vdw_loop_virial_SI(params, Z: float, m: float, a: float) -> float:
    """Cycle mean <F w> (J) for the tip w = m + a cos(th) (m) against a fixed sample at Z (no holder
    motion): g = D - a cos th, D = Z - m, w = Z - g, so <F w> = (H R / 6) (Z <1/g^2> - <1/g>)."""
    J0, _, J2 = vdw_loop_integrals(Z - m, a)
    return params.H * params.R / 6.0 * (Z * J2 - J0)


def vdw_phase_shifted_loop_work_SI(params, D: float, a: float, a_x: float, psi: float) -> float:
    """E = -oint F d x (J) per cycle for the gap g = D - a cos th and an absolute tip position
    x = a_x cos(th - psi) that lags it by psi (a loop in which the sample moves: g != Z - x):
    dx = -a_x sin(th - psi) dth and <F sin th> = 0 (F even in th) leave
    E = -2 pi a_x sin(psi) <F cos th> = -2 pi a_x sin(psi) (H R / 6) a / (D^2 - a^2)^(3/2).
    psi = 0 (the physical loop, g = Z - x) gives 0: the law is conservative."""
    _, J1, _ = vdw_loop_integrals(D, a)
    return -2.0 * math.pi * a_x * math.sin(psi) * params.H * params.R / 6.0 * J1


def viscous_loop_work(b: float, a: float, Omega: float) -> float:
    """-oint F dx per cycle of the viscous force F = -b x' on x = m + a cos(Omega t - phi):
    b int x'^2 dt = b a^2 Omega^2 (pi / Omega) = pi b a^2 Omega (> 0: dissipated)."""
    return math.pi * b * a * a * Omega


def hysteretic_loop_work(d: float, a: float) -> float:
    """-oint F dx per cycle of F = k x + d sin(Omega t - phi) on x = m + a cos(Omega t - phi): the
    elastic part closes, the quadrature part encloses the ellipse of area pi a d."""
    return math.pi * a * d


def tip_force_derivative_SI(params, D, k: int):
    """d^k F / dD^k (N / m^k) of :func:`tip_force_SI`, k = 0..3, by hand: van der Waals
    (H R / 6) (-1)^k (k+1)! D^-(k+2); in DMT contact, with s = a0 - D and C = (4/3) E* sqrt(R),
    (3/2) C s^(1/2), -(3/4) C s^(-1/2), -(3/8) C s^(-3/2) (ds/dD = -1). At D = a0 the outside
    (van der Waals) value is returned for every k."""
    if k not in (0, 1, 2, 3):
        raise ValueError(f"k must be 0, 1, 2 or 3, got {k!r}")
    D = np.asarray(D, dtype=float)
    hr6 = params.H * params.R / 6.0
    vdw = lambda x: hr6 * (-1) ** k * math.factorial(k + 1) / x ** (k + 2)  # noqa: E731
    if _vdw_or_dmt(params):
        if not np.all(D > 0):
            raise ValueError(f"the van der Waals gap D must be > 0, got min {float(np.min(D))!r} m")
        return vdw(D)
    if k == 0:
        return tip_force_SI(params, D)
    a0 = params.a0
    C = (4.0 / 3.0) * params.E_star * math.sqrt(params.R)
    out = np.array(vdw(np.maximum(D, a0)), dtype=float)
    inside = D < a0
    s = a0 - D[inside] if D.ndim else a0 - D
    if np.any(inside):
        val = {1: 1.5 * C * np.sqrt(s), 2: -0.75 * C / np.sqrt(s), 3: -0.375 * C / s**1.5}[k]
        if out.ndim:
            out[inside] = val
        else:
            out = np.asarray(val, dtype=float)
    return out if out.ndim else float(out)


# -- the n-mode Galerkin tensors of Eq. 28 and the forcing groups of Eq. 44 ------------------------

def nondim_groups(params) -> dict:
    """eta = eta1 + eta2, beta1, beta2, eta3, Z, V_DC, V_AC of Eq. 18, 40-41 from the Params fields:
    eta1 = 52, eta2 = 2 A ell^2 / I = 24 ell^2 / d^2, beta1 = 306 A L^2 / I (0 without stretching),
    beta2 = A L^2 / I = 12 L^2 / d^2, eta3 = H R / (6 mu I), Z / L, V_DC = (eps / mu)(phi_dc / d)^2,
    V_AC = phi_ac / phi_dc."""
    AI = 12.0 / params.d**2
    I = _second_moment(params)
    return dict(eta=52.0 + 2.0 * AI * params.ell**2, beta1=306.0 * AI * params.L**2 if params.stretching else 0.0,
                beta2=AI * params.L**2, eta3=params.H * params.R / (6.0 * params.mu * I), Z=params.Z / params.L,
                V_DC=params.eps / params.mu * (params.phi_dc / params.d) ** 2,
                V_AC=params.phi_ac / params.phi_dc if params.phi_dc != 0 else 0.0)


def _cantilever_root(n: int) -> float:
    """n-th root of cos b cosh b = -1 (written cos b + sech b = 0), bracketed in ((n - 1/2) pi - 1, n pi)."""
    return brentq(lambda b: math.cos(b) + 1.0 / math.cosh(b), (n - 0.5) * math.pi - 1.0 + (n == 1), n * math.pi,
                  xtol=1e-15, rtol=1e-15)


def cantilever_mode(n: int, x, k: int = 0):
    """k-th derivative (k = 0..4) of the n-th clamped-free mode in the sign of docs/reference.md#mode-shapes,
    phi = cos(b x) - cosh(b x) + s (sinh(b x) - sin(b x)), s = (cosh b + cos b) / (sinh b + sin b)
    (Timoshenko, Young & Weaver, Vibration Problems in Engineering, 4th ed., Sec. 5.3), for which
    int_0^1 phi^2 = 1. The hyperbolic part cosh - s sinh is evaluated as
    ((1 - s) e^{b x} + (1 + s) e^{-b x}) / 2 with 1 - s = (sin b - cos b - e^{-b}) / (sinh b + sin b),
    so that no cancellation of e^{b} terms occurs for the higher modes."""
    b = _cantilever_root(n)
    x = np.asarray(x, dtype=float)
    s = (math.cosh(b) + math.cos(b)) / (math.sinh(b) + math.sin(b))
    den_scaled = 0.5 * (1.0 - math.exp(-2.0 * b)) + math.sin(b) * math.exp(-b)  # (sinh b + sin b) e^{-b}
    one_minus_s_eb = (math.sin(b) - math.cos(b) - math.exp(-b)) / den_scaled  # (1 - s) e^{b}
    ph = k * math.pi / 2.0
    trig = np.cos(b * x + ph) - s * np.sin(b * x + ph)
    hyp = 0.5 * (one_minus_s_eb * np.exp(b * (x - 1.0)) + (-1) ** k * (1.0 + s) * np.exp(-b * x))
    return b**k * (trig - hyp)


def lifting_g(x, k: int = 0):
    """k-th derivative of g(x) = -x^2/6 + x^3/2 - x^4/2 + x^5/6 (Eq. 23), by hand."""
    x = np.asarray(x, dtype=float)
    c = {0: (0, 0, -1 / 6, 1 / 2, -1 / 2, 1 / 6), 1: (0, -1 / 3, 3 / 2, -2, 5 / 6), 2: (-1 / 3, 3, -6, 10 / 3),
         3: (3, -12, 10), 4: (-12, 20)}[k]
    return sum(ci * x**i for i, ci in enumerate(c))


def galerkin_tensors(params, n_modes: int, formulation: str = "paper", n_quad: int = 160) -> dict:
    """Y1..Y11 of Eq. 28 for ``n_modes`` modes by an n_quad-point Gauss-Legendre rule, with the
    modes of :func:`cantilever_mode` and g of :func:`lifting_g`. "paper": the strong-form projection
    of Eq. 28 with the mode indices of deafm_rom.coefficients (Y2_mn = eta int phi_m phi_n'''',
    Y5_mn = -2 beta1 int phi_m g' g'' phi_n', Y6_mn = -beta1 int phi_m g'^2 phi_n'',
    Y7_mnk = -beta1 int phi_m g'' phi_n' phi_k', Y8_mnk = -2 beta1 int phi_m g' phi_n' phi_k'',
    Y9_mnkl = -beta1 int phi_m phi_n' phi_k' phi_l'', Y10_mn = beta2 int phi_m phi_n'',
    Y11_m = beta2 int phi_m g''). "variational": the weak form eta int w'' v'' + (beta1/3) int w'^3 v'
    - beta2 V int w' v' - eta3 v(1)/(Z - w(1))^2 with w = phi_n W_n + f g, v = phi_m
    (docs/reference.md#weak-forms): Y2 = eta int phi_m'' phi_n'', Y3 = eta (int phi_m'' g'' + phi_m(1)),
    Y4 = (beta1/3) int phi_m' g'^3, Y5 = beta1 int phi_m' g'^2 phi_n', Y6 = 0,
    Y7 = beta1 int phi_m' g' phi_n' phi_k', Y8 = 0, Y9 = (beta1/3) int phi_m' phi_n' phi_k' phi_l',
    Y10 = -beta2 int phi_m' phi_n', Y11 = -beta2 int phi_m' g'. Y1 = int g phi_m in both.
    Also returned: "Y56" = Y5 + Y6, "Y78s" (Y7 + Y8 symmetrised in n, k), "Y9s" (symmetrised in
    n, k, l), the forms the equations of motion use."""
    if formulation not in FORMULATIONS:
        raise ValueError(f"formulation must be one of {FORMULATIONS}, got {formulation!r}")
    nd = nondim_groups(params)
    eta, b1, b2 = nd["eta"], nd["beta1"], nd["beta2"]
    t, w = np.polynomial.legendre.leggauss(n_quad)
    x, w = 0.5 * (t + 1.0), 0.5 * w
    P = np.array([[cantilever_mode(n, x, k) for n in range(1, n_modes + 1)] for k in range(5)])  # (5, n, q)
    G = [lifting_g(x, k) for k in range(5)]

    def I(*factors):  # noqa: E743 -- int_0^1 of a product of (array, "index letters + q") factors
        subs = [sub for _, sub in factors]
        out = "".join(sub.replace("q", "") for sub in subs)
        return np.einsum(",".join(["q", *subs]) + "->" + out, w, *[arr for arr, _ in factors])

    Y = {"Y1": I((P[0], "mq"), (G[0], "q"))}
    if formulation == "paper":
        Y.update(Y2=eta * I((P[0], "mq"), (P[4], "nq")), Y3=eta * I((P[0], "mq"), (G[4], "q")),
                 Y4=-b1 * I((P[0], "mq"), (G[1] ** 2 * G[2], "q")),
                 Y5=-2 * b1 * I((P[0], "mq"), (G[1] * G[2], "q"), (P[1], "nq")),
                 Y6=-b1 * I((P[0], "mq"), (G[1] ** 2, "q"), (P[2], "nq")),
                 Y7=-b1 * I((P[0], "mq"), (G[2], "q"), (P[1], "nq"), (P[1], "kq")),
                 Y8=-2 * b1 * I((P[0], "mq"), (G[1], "q"), (P[1], "nq"), (P[2], "kq")),
                 Y9=-b1 * I((P[0], "mq"), (P[1], "nq"), (P[1], "kq"), (P[2], "lq")),
                 Y10=b2 * I((P[0], "mq"), (P[2], "nq")), Y11=b2 * I((P[0], "mq"), (G[2], "q")))
    else:
        tip = np.array([cantilever_mode(n, 1.0) for n in range(1, n_modes + 1)])
        Y.update(Y2=eta * I((P[2], "mq"), (P[2], "nq")), Y3=eta * (I((P[2], "mq"), (G[2], "q")) + tip),
                 Y4=b1 / 3 * I((P[1], "mq"), (G[1] ** 3, "q")),
                 Y5=b1 * I((P[1], "mq"), (G[1] ** 2, "q"), (P[1], "nq")), Y6=np.zeros((n_modes, n_modes)),
                 Y7=b1 * I((P[1], "mq"), (G[1], "q"), (P[1], "nq"), (P[1], "kq")),
                 Y8=np.zeros((n_modes,) * 3),
                 Y9=b1 / 3 * I((P[1], "mq"), (P[1], "nq"), (P[1], "kq"), (P[1], "lq")),
                 Y10=-b2 * I((P[1], "mq"), (P[1], "nq")), Y11=-b2 * I((P[1], "mq"), (G[1], "q")))
    Y["Y56"] = Y["Y5"] + Y["Y6"]
    T = Y["Y7"] + Y["Y8"]
    Y["Y78s"] = 0.5 * (T + T.transpose(0, 2, 1))
    Y["Y9s"] = sum(Y["Y9"].transpose(p) for p in
                   ((0, 1, 2, 3), (0, 1, 3, 2), (0, 2, 1, 3), (0, 2, 3, 1), (0, 3, 1, 2), (0, 3, 2, 1))) / 6.0
    return Y


def forcing_groups(params, Y) -> dict:
    """F1, F2, F3 of Eq. 44-45 for the first mode (single-mode truncation): with
    A = -eta3 / (eta Z^2) and B = -2 eta3 phi_1(1) / (eta Z^3) (Eq. 30-31, f = A + B W),
    F1_bar = -2 V_DC V_AC Y11 A, F2_bar = -2 V_DC V_AC Y10, F3_bar = -2 V_DC V_AC Y11 B, and
    F_i = F_i_bar / M, M = 1 + B Y1 (Eq. 33, 45)."""
    nd = nondim_groups(params)
    eta, eta3, Z = nd["eta"], nd["eta3"], nd["Z"]
    A = -eta3 / (eta * Z**2)
    B = -2.0 * eta3 * float(cantilever_mode(1, 1.0)) / (eta * Z**3)
    y1, y10, y11 = (float(np.ravel(Y[k])[0]) for k in ("Y1", "Y10", "Y11"))
    VV = nd["V_DC"] * nd["V_AC"]
    M = 1.0 + B * y1
    return {"F1": -2.0 * VV * y11 * A / M, "F2": -2.0 * VV * y10 / M, "F3": -2.0 * VV * y11 * B / M}


# -- the slow flow of primary resonance (stability of the Eq. 46 points) ----------------------------

def primary_resonance_slow_flow(a, gamma, sigma, omega0, alpha_q, alpha_c, C_bar, F1):
    """(a', gamma') of the first-order multiple-scales slow flow of W'' + C_bar W' + omega0^2 W
    + alpha_q W^2 + alpha_c W^3 = F1 cos(Omega t), Omega = omega0 + sigma (Nayfeh & Mook, Nonlinear
    Oscillations, 1979, Sec. 4.1.4 with the quadratic term carried to second order, Sec. 4.2):
    W = a cos(Omega t - gamma), a' = -mu a + G sin(gamma), a gamma' = sigma a - kappa a^3 + G cos(gamma),
    mu = C_bar / 2, G = F1 / (2 omega0), kappa = (9 alpha_c omega0^2 - 10 alpha_q^2) / (24 omega0^3).
    Its fixed points are Eq. 46 with (C_bar/2)^2 (docs/reference.md#e4)."""
    mu, G = 0.5 * C_bar, F1 / (2.0 * omega0)
    kap = (9.0 * alpha_c * omega0**2 - 10.0 * alpha_q**2) / (24.0 * omega0**3)
    return np.array([-mu * a + G * math.sin(gamma), sigma - kap * a * a + G * math.cos(gamma) / a])


def primary_resonance_fixed_point_phase(a, sigma, omega0, alpha_q, alpha_c, C_bar, F1) -> float:
    """gamma of the slow-flow fixed point with amplitude a at detuning sigma: sin(gamma) = mu a / G,
    cos(gamma) = (kappa a^3 - sigma a) / G (both equations of :func:`primary_resonance_slow_flow`
    set to zero); G of either sign."""
    mu, G = 0.5 * C_bar, F1 / (2.0 * omega0)
    kap = (9.0 * alpha_c * omega0**2 - 10.0 * alpha_q**2) / (24.0 * omega0**3)
    return math.atan2(mu * a / G, (kap * a**3 - sigma * a) / G)


def one_mode_base_response(params, Omega: float) -> tuple[complex, complex]:
    """(W, w(1)) complex amplitudes (nondimensional, per e^{i Omega t}) of the single-mode linear
    beam (no tip force, stretching or voltage) driven at the holder, y_b = Y cos(Omega t): the
    projection of w_tt + c w_t + eta w'''' = -y_b'' on the first mode phi_1 (orthonormal) is
    W'' + c W' + eta b_1^4 W = Omega^2 Y Y0 cos(Omega t), Y0 = int_0^1 phi_1 dx, so
    W = Omega^2 Y Y0 / (eta b_1^4 - Omega^2 + i c Omega) and w(1) = phi_1(1) W."""
    eta = nondim_groups(params)["eta"]
    b = _cantilever_root(1)
    t, w = np.polynomial.legendre.leggauss(80)
    Y0 = float(np.sum(0.5 * w * cantilever_mode(1, 0.5 * (t + 1.0))))
    W = Omega**2 * (params.y_base / params.L) * Y0 / (eta * b**4 - Omega**2 + 1j * params.c * Omega)
    return complex(W), complex(float(cantilever_mode(1, 1.0)) * W)


# -- derivation 9: the other tip-sample laws on the exact beam (case tip-laws) --------------------
# Each law in SI from its source, written from the Params fields (docs/reference.md#tip-sample-laws):
# Hertz (Johnson, Contact Mechanics, 1985, Eq. 4.23), the Lennard-Jones sphere-plane force
# (Israelachvili, Intermolecular and Surface Forces, 3rd ed., 2011, Ch. 13) and the Kelvin-Voigt
# dissipation -eta_v sqrt(R delta) d(delta)/dt (Garcia et al., Phys. Rev. Lett. 97, 016103, 2006).
# The exact beam (derivation 4: no stretching, no voltage) carries F with the tip stiffness
# k = 3 EI / L^3, so an equilibrium at the gap D has Z = D + F(D) / k, stable iff 1 + F'(D) / k > 0.

def hertz_indentation(P: float, p) -> float:
    """Indentation delta (m) of a sphere of radius R pressed on a flat with the load P > 0 (N),
    Hertz: P = (4/3) E* sqrt(R) delta^(3/2), so delta = (3 P / (4 E* sqrt(R)))^(2/3)."""
    if not P > 0:
        raise ValueError(f"P must be a compressive load > 0, got {P!r}")
    return (3.0 * P / (4.0 * p.E_star * math.sqrt(p.R))) ** (2.0 / 3.0)


def lj_force_si(D, p, deriv: int = 0):
    """Lennard-Jones sphere-plane force (N, towards the sample) at the gap D (m), or dF/dD:
    F = H R / (6 D^2) - H R sigma^6 / (180 D^8) with sigma^6 = 30 a0^6 (the zero at D = a0)."""
    D = np.asarray(D, dtype=float)
    if not np.all(D > 0):
        raise ValueError(f"the Lennard-Jones gap D must be > 0, got min {float(np.min(D))!r} m")
    hr, s6 = p.H * p.R, 30.0 * p.a0**6
    if deriv == 0:
        return hr / (6.0 * D**2) - hr * s6 / (180.0 * D**8)
    if deriv == 1:
        return -hr / (3.0 * D**3) + 8.0 * hr * s6 / (180.0 * D**9)
    raise ValueError(f"deriv must be 0 or 1, got {deriv!r}")


def exact_beam_equilibria(Z: float, p, force, dforce, D_lo: float, n_grid: int = 4000):
    """All gaps D in [D_lo, Z + 1 um) of equilibria of the exact beam at the separation Z (m) under
    the law ``force(D)`` (N) with derivative ``dforce``: the roots of D + F(D) / k - Z, bracketed
    on a geometric grid and refined by Brent's method; with their stability (1 + F'(D) / k > 0)."""
    _check_exact_beam(p)
    k = exact_beam_stiffness_si(p)
    h = lambda d: d + float(force(d)) / k - Z  # noqa: E731
    off = np.geomspace(1e-15, 1e-6, n_grid)
    grid = np.concatenate([D_lo + (Z - D_lo) * (1 - off[::-1] / 1e-6), Z + off]) if Z > D_lo else Z + off
    vals = np.array([h(d) for d in grid])
    roots = [brentq(h, a, b, xtol=1e-22, rtol=1e-15)
             for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]) if fa * fb < 0]
    return [(r, 1.0 + float(dforce(r)) / k > 0) for r in roots]


def kv_dmt_force_si(D, Ddot, p):
    """DMT with a Kelvin-Voigt term (N, towards the sample) at the gap D (m) and its rate Ddot
    (m/s): the DMT force (derivation 4) plus, inside contact (delta = a0 - D > 0),
    -eta_v sqrt(R delta) d(delta)/dt = eta_v sqrt(R delta) Ddot."""
    D, Ddot = np.broadcast_arrays(np.asarray(D, dtype=float), np.asarray(Ddot, dtype=float))
    delta = np.maximum(p.a0 - D, 0.0)
    return dmt_force_si(D, p) + p.eta_v * np.sqrt(p.R * delta) * Ddot


def periodic_loop_work(F, x):
    """-oint F dx (same units as F x) over one period sampled uniformly (endpoint excluded), with
    dx/dth from the discrete Fourier series of x: -(2 pi / N) sum_j F_j x'(th_j)."""
    F, x = np.asarray(F, dtype=float), np.asarray(x, dtype=float)
    N = x.size
    k = np.fft.rfftfreq(N, 1.0 / N)
    X = np.fft.rfft(x) * 1j * k
    if N % 2 == 0:
        X[-1] = 0.0  # the Nyquist term has no odd derivative
    dx = np.fft.irfft(X, N)
    return -2.0 * math.pi / N * float(np.sum(F * dx))


def exact_beam_Z_law(D, p, force):
    """Z = D + F(D) / k (m) of the exact beam under the SI law ``force(D)`` (N) (derivation 9)."""
    _check_exact_beam(p)
    D = np.asarray(D, dtype=float)
    return D + np.asarray(force(D), dtype=float) / exact_beam_stiffness_si(p)
