r"""Independent criteria for stability flags and bifurcation labels (the ``stability-labels`` case).

Nothing here calls ``src/``: the inputs are ``Params`` fields (dimensional, as given), numbers the
caller chooses, and -- where a criterion is applied to a model's output -- arrays the caller
passes in (the points of a curve, a residual function, HB coefficients). Each function says which.

1. Static curves of the exact beam (no stretching, no voltage: :func:`exact_beam_applies`).  The
   static beam of Eq. 16-17 under a tip point load F alone is the cubic of the linear cantilever,
   tip deflection F / k with the tip stiffness ``k = 3 (52 mu I + 2 mu A ell^2) / L^3`` (the
   bending stiffness of Eq. 16). With the gap D = Z - w(L) (Eq. 10): ``Z = D + F(D) / k``. The
   tangent of the discrete beam is K_b - k_t e e^T (K_b positive definite, k_t = dF/dw = -F'(D)),
   whose determinant is det K_b (1 + F'(D) / k) (matrix determinant lemma) and which is a rank-one
   change of a positive matrix: at most one eigenvalue can be negative, and it is exactly when
   ``dZ/dD = 1 + F'(D) / k < 0``. So a point is stable iff dZ/dD > 0, a fold (jump to contact) is
   where F'(D) = -k, i.e. ``D* = (H R / (3 k))^(1/3)`` under van der Waals, and under DMT the
   pull-off is the contact onset D = a0 (F' jumps from -H R / (3 a0^3) to 0 there).
   Forces: van der Waals ``F = H R / (6 D^2)`` (Eq. 17), DMT inside a0
   ``F = H R / (6 a0^2) - (4/3) E* sqrt(R) (a0 - D)^(3/2)`` (attraction positive).

2. The same 1-dof reduction on any static curve of a beam whose only Z-dependent load is the tip
   force (:func:`curve_slope_stability`): while the beam without the tip spring is stable,
   ``sign(det J) = sign(dZ/dD)``, so the flag must change exactly where Z turns along the branch.
   Applied to a model's own curve points this is a *consistency* criterion; the finite-difference
   tangent of a model's residual (:func:`fd_jacobian`) is a separate implementation of the
   stability test fed the model's residual (*cross-model*).

3. Eq. 46 (corrected, docs/reference.md errata 4, 5). Derivation for this module, independent of
   :mod:`deafm_rom.multiple_scales`: with W = a cos(Omega t - gamma) in
   W'' + C W' + omega0^2 W + alpha_q W^2 + alpha_c W^3 = F1 cos(Omega t), averaging over the fast
   phase with the quadratic term folded in at second order (Nayfeh & Mook 1979, Sec. 4.1) gives in
   Cartesian form p = a cos(gamma), q = a sin(gamma) the autonomous flow
   ``p' = -mu p - (sigma - kappa r2) q``, ``q' = -mu q + (sigma - kappa r2) p + G``
   (r2 = p^2 + q^2, mu = C/2, G = F1 / (2 omega0), kappa = (9 alpha_c omega0^2 -
   10 alpha_q^2) / (24 omega0^3)); its fixed points have (mu^2 + (sigma - kappa a^2)^2) a^2 = G^2.
   :func:`eq46_slow_jacobian` differentiates it here (trace -2 mu; det below); a steady state is
   stable iff det > 0 and trace < 0. The jump points are where sigma(a) has a vertical tangent in
   the (sigma, a) plane, d sigma / da = 0 on either branch (:func:`eq46_jumps`, Brent). As printed
   (``printed=True``): alpha_q for alpha_c in kappa, and mu = C.

4. Eq. 45 as a periodic system (:class:`Eq45System`), the engine's protocol written here with
   coefficients the caller chooses, and its steady states and Floquet multipliers by shooting
   (:func:`eq45_shoot`): Newton on the stroboscopic map over nu forcing periods, each map an
   explicit Runge-Kutta integration (``scipy.integrate.solve_ivp``, DOP853) of Eq. 45 with the
   variational equations, so the monodromy matrix comes out of the same run.

5. Floquet multipliers of an orbit given by HB coefficients of a second-order system R(u, u', u'',
   t) = 0 (:func:`fd_monodromy`): the tangents dR/du, dR/du', dR/du'' by central differences of
   the system's residual (not its exact tangents), the variational equation integrated by the
   classical Runge-Kutta method on a fixed grid. Fed the model's residual and the code's orbit:
   cross-model (another Floquet solver).

6. Label bookkeeping shared by the checks: :func:`crossing_kind_of` (which multiplier crossed the
   unit circle between two points, classified here: +1 fold / branch point, -1 period doubling,
   a complex pair Neimark-Sacker) and :func:`turns_between` (whether a parameter turns between two
   points, from their one-sided secants).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

__all__ = ["exact_beam_applies", "tip_stiffness", "tip_force", "exact_Z", "exact_dZdD", "exact_fold_gap",
           "curve_slope_stability", "fd_jacobian", "fd_stable", "eq46_kappa", "eq46_sigma",
           "eq46_slow_jacobian", "eq46_stable", "eq46_det_scale", "eq46_jumps", "Eq45System", "eq45_shoot",
           "eq45_shoot_many", "fd_monodromy",
           "outside", "crossing_kind_of", "turns_between"]


# --------------------------------------------------------------------------------------------
# 1. the exact beam (dimensional, SI)

def exact_beam_applies(p) -> bool:
    """True when the closed form of 1. holds: no stretching, no DC voltage, no base drive."""
    return (not p.stretching) and p.phi_dc == 0.0 and p.y_base == 0.0


def tip_stiffness(p) -> float:
    """k = 3 (52 mu I + 2 mu A ell^2) / L^3 (N/m), the linear cantilever under a tip load, with the
    bending stiffness of Eq. 16; I = b d^3 / 12, A = b d."""
    I, A = p.b * p.d**3 / 12.0, p.b * p.d
    return 3.0 * (52.0 * p.mu * I + 2.0 * p.mu * A * p.ell**2) / p.L**3


def tip_force(p, D, k: int = 0):
    """k-th derivative (k = 0, 1) in the gap D (m) of the tip force (N, towards the sample):
    van der Waals H R / (6 D^2) (Eq. 17), and under ``force_law == "dmt"`` inside a0 the DMT law
    H R / (6 a0^2) - (4/3) E* sqrt(R) (a0 - D)^(3/2)."""
    D = np.asarray(D, dtype=float)
    HR = p.H * p.R
    if p.force_law != "dmt":
        return HR / (6.0 * D**2) if k == 0 else -HR / (3.0 * D**3)
    s = np.maximum(p.a0 - D, 0.0)
    kd = (4.0 / 3.0) * p.E_star * math.sqrt(p.R)
    inside = HR / (6.0 * p.a0**2) - kd * s**1.5 if k == 0 else 1.5 * kd * np.sqrt(s)
    Dv = np.maximum(D, p.a0)  # keeps the unused vdW branch finite inside
    vdw = HR / (6.0 * Dv**2) if k == 0 else -HR / (3.0 * Dv**3)
    return np.where(D >= p.a0, vdw, inside)


def exact_Z(p, D):
    """Separation Z (m) of the exact beam's equilibrium with gap D (m): D + F(D) / k."""
    return np.asarray(D, dtype=float) + tip_force(p, D) / tip_stiffness(p)


def exact_dZdD(p, D):
    """dZ/dD = 1 + F'(D) / k: positive exactly on the stable equilibria (module docstring, 1.)."""
    return 1.0 + tip_force(p, D, 1) / tip_stiffness(p)


def exact_fold_gap(p) -> float:
    """The smooth fold (jump to contact) D* = (H R / (3 k))^(1/3) where F'(D*) = -k (van der Waals
    part of the law; under DMT it must lie above a0 to be a fold of the curve)."""
    return (p.H * p.R / (3.0 * tip_stiffness(p))) ** (1.0 / 3.0)


# --------------------------------------------------------------------------------------------
# 2. static curves: the slope criterion and a finite-difference tangent

def curve_slope_stability(Z, D):
    """(stable, known) per point of a static curve from its own points (module docstring, 2.):
    stable iff dZ/dD > 0, the slope's sign taken where the two one-sided secants at the point agree
    (``known``; False at the ends' missing side, next to a turn and where Z or D does not move)."""
    Z, D = np.asarray(Z, dtype=float), np.asarray(D, dtype=float)
    n = Z.size
    s = np.sign(np.diff(Z)) * np.sign(np.diff(D))  # sign of dZ/dD on each segment
    stable = np.zeros(n, bool)
    known = np.zeros(n, bool)
    for j in range(n):
        segs = [s[k] for k in (j - 1, j) if 0 <= k < n - 1]
        if len(segs) == 2 and segs[0] == segs[1] != 0:
            stable[j], known[j] = segs[0] > 0, True
    return stable, known


def fd_jacobian(residual, u, rel=1e-6):
    """dR/du of ``residual(u)`` by central differences, step rel * max(|u|_inf, tiny) in every
    component (the residual's own value, never its Jacobian)."""
    u = np.asarray(u, dtype=float)
    h = rel * max(float(np.max(np.abs(u))), 1e-300)
    cols = []
    for j in range(u.size):
        e = np.zeros_like(u)
        e[j] = h
        cols.append((np.asarray(residual(u + e), float) - np.asarray(residual(u - e), float)) / (2.0 * h))
    return np.array(cols).T


def fd_stable(J):
    """(stable, margin) of a static tangent J: stable iff every eigenvalue has a positive real
    part; ``margin`` the smallest real part over the largest modulus (its distance from the
    boundary, for telling a clear verdict from a point at a fold)."""
    mu = np.linalg.eigvals(np.atleast_2d(J))
    m = float(np.min(mu.real)) / float(np.max(np.abs(mu)))
    return m > 0, m


# --------------------------------------------------------------------------------------------
# 3. Eq. 46

def eq46_kappa(omega0, alpha_q, alpha_c, printed=False):
    """kappa of Eq. 39/46: (9 alpha_c omega0^2 - 10 alpha_q^2) / (24 omega0^3) (printed: alpha_q
    in place of alpha_c, erratum 4)."""
    ac = alpha_q if printed else alpha_c
    return (9.0 * ac * omega0**2 - 10.0 * alpha_q**2) / (24.0 * omega0**3)


def _eq46_groups(omega0, alpha_q, alpha_c, C, F1, printed):
    return eq46_kappa(omega0, alpha_q, alpha_c, printed), (C if printed else 0.5 * C), abs(F1) / (2.0 * omega0)


def eq46_sigma(a, omega0, alpha_q, alpha_c, C, F1, printed=False):
    """(2, n) detunings sigma(a) of Eq. 46 (lower, upper): kappa a^2 -+ sqrt(G^2 / a^2 - mu^2)."""
    kap, mu, G = _eq46_groups(omega0, alpha_q, alpha_c, C, F1, printed)
    a = np.asarray(a, dtype=float)
    r = np.sqrt(np.maximum(G * G / (a * a) - mu * mu, 0.0))
    return np.vstack([kap * a * a - r, kap * a * a + r])


def eq46_slow_jacobian(a, sigma, omega0, alpha_q, alpha_c, C, F1, printed=False):
    """(trace, det) of the Jacobian of the Cartesian slow flow (module docstring, 3.) at the steady
    state (a, sigma): with s = sigma - kappa a^2 and the fixed point's p, q,
    d(p', q')/d(p, q) = [[-mu + 2 kappa p q, -s + 2 kappa q^2], [s - 2 kappa p^2, -mu - 2 kappa p q]],
    trace -2 mu, det = mu^2 + s^2 - 2 kappa s a^2 (p^2 + q^2 = a^2, p q terms cancel)."""
    kap, mu, G = _eq46_groups(omega0, alpha_q, alpha_c, C, F1, printed)
    a, sigma = np.asarray(a, dtype=float), np.asarray(sigma, dtype=float)
    s = sigma - kap * a * a
    # the fixed point: -mu p - s q = 0 and s p - mu q + G = 0 give q = G mu / (mu^2 + s^2),
    # p = -G s / (mu^2 + s^2)
    den = mu * mu + s * s
    p_, q_ = -G * s / den, G * mu / den
    J11 = -mu + 2.0 * kap * p_ * q_
    J12 = -s + 2.0 * kap * q_ * q_
    J21 = s - 2.0 * kap * p_ * p_
    J22 = -mu - 2.0 * kap * p_ * q_
    return J11 + J22, J11 * J22 - J12 * J21


def eq46_stable(a, sigma, omega0, alpha_q, alpha_c, C, F1, printed=False):
    """(stable, det) of Eq. 46 steady states: det > 0 and trace <= 0 of :func:`eq46_slow_jacobian`
    (trace = -2 mu: with C = 0 the slow flow is conservative, its det > 0 points are centres,
    neutrally stable, and det < 0 points saddles)."""
    tr, det = eq46_slow_jacobian(a, sigma, omega0, alpha_q, alpha_c, C, F1, printed)
    return (det > 0) & (tr <= 0), det


def eq46_det_scale(a, sigma, omega0, alpha_q, alpha_c, C, F1, printed=False):
    """The size of the terms of det (mu^2 + s^2 + 2 |kappa| a^2 |s|): a |det| within ~1e-9 of it
    is a point on a jump itself, whose sign is rounding."""
    kap, mu, _ = _eq46_groups(omega0, alpha_q, alpha_c, C, F1, printed)
    a, sigma = np.asarray(a, dtype=float), np.asarray(sigma, dtype=float)
    s = sigma - kap * a * a
    return mu * mu + s * s + 2.0 * abs(kap) * a * a * np.abs(s)


def eq46_jumps(omega0, alpha_q, alpha_c, C, F1, printed=False, n=4000):
    """The vertical tangents of Eq. 46 in the (sigma, a) plane: amplitudes where d sigma / da = 0
    on either branch, bracketed on a geometric grid up to the peak G / mu and refined by Brent
    (derivative by hand: 2 kappa a -+ (-G^2 / a^3) / sqrt(G^2 / a^2 - mu^2)). Returns
    [(sigma, a)] ascending in a."""
    kap, mu, G = _eq46_groups(omega0, alpha_q, alpha_c, C, F1, printed)
    if kap == 0.0:
        return []
    a_top = G / mu if mu > 0 else 10.0 * (G / abs(kap)) ** (1.0 / 3.0)
    grid = np.geomspace(1e-6 * a_top, a_top * (1 - 1e-12), n)

    def dsig(a, b):
        r = np.sqrt(np.maximum(G * G / (a * a) - mu * mu, 1e-300))
        dr = -G * G / (a**3 * r)
        return 2.0 * kap * a - dr if b == 0 else 2.0 * kap * a + dr

    out = []
    for b in (0, 1):
        d = dsig(grid, b)
        for i in np.nonzero(d[:-1] * d[1:] < 0)[0]:
            ar = brentq(lambda x, b=b: float(dsig(x, b)), grid[i], grid[i + 1], xtol=1e-15 * grid[i], rtol=1e-15)
            out.append((float(eq46_sigma([ar], omega0, alpha_q, alpha_c, C, F1, printed)[b, 0]), float(ar)))
    return sorted(out, key=lambda x: x[1])


# --------------------------------------------------------------------------------------------
# 4. Eq. 45 as a periodic system, and its shooting

class Eq45System:
    """Eq. 45 with chosen coefficients, as the second-order system of the periodic engine's
    protocol (``n = 1``): R = W'' + C W' + omega0^2 W + alpha_q W^2 + alpha_c W^3
    - F1 cos(Omega t) - F23 cos(Omega t) W. No params (length unit 1), the sample at ``Z``, a
    non-singular law (the gap never stops a branch)."""

    n = 1
    params = None
    singular = False

    def __init__(self, omega0, C, alpha_q, alpha_c, F1, F23, Omega=1.0, Z=1e6):
        self.omega0, self.C, self.alpha_q, self.alpha_c = float(omega0), float(C), float(alpha_q), float(alpha_c)
        self.F1, self.F23, self.Omega, self.Z = float(F1), float(F23), float(Omega), float(Z)

    def coefficients(self):
        return dict(omega0=self.omega0, C=self.C, alpha_q=self.alpha_q, alpha_c=self.alpha_c, F1=self.F1,
                    F23=self.F23)

    def at(self, **changes):
        kw = dict(self.coefficients(), Omega=self.Omega, Z=self.Z)
        kw.update(changes)
        return Eq45System(**kw)

    def residual_batch(self, U, Ut, Utt, t):
        w, cs = U[:, 0], np.cos(self.Omega * np.asarray(t, dtype=float))
        r = (Utt[:, 0] + self.C * Ut[:, 0] + self.omega0**2 * w + self.alpha_q * w * w + self.alpha_c * w**3
             - self.F1 * cs - self.F23 * cs * w)
        return r[:, None]

    def tangents_batch(self, U, Ut, Utt, t):
        w, cs = U[:, 0], np.cos(self.Omega * np.asarray(t, dtype=float))
        K = self.omega0**2 + 2.0 * self.alpha_q * w + 3.0 * self.alpha_c * w * w - self.F23 * cs
        N = w.size
        return K.reshape(N, 1, 1), np.full((N, 1, 1), self.C), np.ones((N, 1, 1))

    def residual(self, u, u_t, u_tt, t=0.0):
        return self.residual_batch(np.atleast_2d(u), np.atleast_2d(u_t), np.atleast_2d(u_tt), [t])[0]

    def tangents(self, u, u_t, u_tt, t=0.0):
        K, C, M = self.tangents_batch(np.atleast_2d(u), np.atleast_2d(u_t), np.atleast_2d(u_tt), [t])
        return K[0], C[0], M[0]

    def tip_value(self, u):
        return float(np.asarray(u, dtype=float)[0])

    def gap(self, u, t=0.0):
        return self.Z - self.tip_value(u)

    def static_state(self):
        return np.zeros(1)  # W = 0 solves omega0^2 W + alpha_q W^2 + alpha_c W^3 = 0


def _eq45_rhs(co, Omega):
    om2, C, aq, ac, F1, F23 = co["omega0"] ** 2, co["C"], co["alpha_q"], co["alpha_c"], co["F1"], co["F23"]
    cos = math.cos

    def f(t, y):
        W, V, a, b, c, d = y
        cs = cos(Omega * t)
        acc = -C * V - om2 * W - aq * W * W - ac * W * W * W + F1 * cs + F23 * cs * W
        k = -om2 - 2.0 * aq * W - 3.0 * ac * W * W + F23 * cs
        return [V, acc, c, d, k * a - C * c, k * b - C * d]

    return f


def eq45_shoot(co, Omega, y0, nu=1, tol=1e-11, max_iter=12):
    """Periodic orbit of Eq. 45 (coefficients ``co`` as :meth:`Eq45System.coefficients`) of period
    2 pi nu / Omega through (W, W') = y0 at t = 0, by Newton on the stroboscopic map with the exact
    monodromy from the variational equations. Returns (y, multipliers, residual): the state at
    t = 0, the eigenvalues of the monodromy matrix, max |P(y) - y| scaled by the orbit's size."""
    T = 2.0 * math.pi * nu / Omega
    f = _eq45_rhs(co, Omega)
    y = np.array(y0, dtype=float)
    scale = max(abs(y[0]), abs(y[1]) / Omega, 1e-12)
    atol = 1e-13 * np.array([scale, scale * Omega, 1.0, 1.0 / Omega, Omega, 1.0])

    def P(y):
        # the map from T to 2 T is the map from 0 to T (T-periodic forcing); starting at T keeps the
        # integrator's first-step logic away from denormals at t = 0
        s = solve_ivp(f, (T, 2.0 * T), [y[0], y[1], 1.0, 0.0, 0.0, 1.0], method="DOP853", rtol=tol, atol=atol)
        if not s.success:
            raise RuntimeError(f"Eq. 45 integration failed at Omega = {Omega!r}: {s.message}")
        return s.y[:2, -1], s.y[2:, -1].reshape(2, 2)

    for it in range(max_iter + 1):
        Py, M = P(y)
        r = Py - y
        s_ = max(abs(y[0]), abs(y[1]) / Omega, 1e-12)  # the residual in units of the orbit's size
        res = float(np.max(np.abs(r / np.array([s_, s_ * Omega]))))
        if res < 1e-10 or it == max_iter:
            break
        y = y - np.linalg.solve(M - np.eye(2), r)
    return y, np.linalg.eigvals(M), res


def eq45_shoot_many(co, Omega, Y0, nu=1, steps=800, tol=1e-10, max_iter=8):
    """:func:`eq45_shoot` for many orbits at once (``co``'s values scalars or one per orbit): the
    stroboscopic maps of all of them by the
    classical fourth-order Runge-Kutta method in the phase tau = t / T (T = 2 pi nu / Omega; at
    least ``steps`` steps per forcing period), vectorised across the orbits;
    Newton on P(y) - y per orbit with the monodromy of the same integration. Returns (Y (m, 2),
    multipliers (m, 2), residuals (m,)): the states at t = 0, the monodromy's eigenvalues, max
    |P(y) - y| scaled by each orbit's size. RK4's error here is ~ steps (2 pi / steps)^5 / 120."""
    Om = np.atleast_1d(np.asarray(Omega, dtype=float))
    m = Om.size
    nu = np.broadcast_to(np.asarray(nu, dtype=int), (m,))
    Y = np.array(Y0, dtype=float).reshape(m, 2)
    T = 2.0 * math.pi * nu / Om
    om2, C, aq, ac, F1, F23 = (np.broadcast_to(np.asarray(co[k], dtype=float), (m,))
                               for k in ("omega0", "C", "alpha_q", "alpha_c", "F1", "F23"))
    om2 = om2**2
    n_steps = int(steps) * int(nu.max())
    h = 1.0 / n_steps  # in tau
    phase = 2.0 * math.pi * nu  # cos(Omega t) = cos(phase tau)

    def f(tau, y):
        W, V, a, b, c, d = y
        cs = np.cos(phase * tau)
        acc = -C * V - om2 * W - aq * W * W - ac * W * W * W + F1 * cs + F23 * cs * W
        k = -om2 - 2.0 * aq * W - 3.0 * ac * W * W + F23 * cs
        return T * np.array([V, acc, c, d, k * a - C * c, k * b - C * d])

    def P(Y):
        y = np.vstack([Y[:, 0], Y[:, 1], np.ones(m), np.zeros(m), np.zeros(m), np.ones(m)])
        for i in range(n_steps):
            tau = i * h
            k1 = f(tau, y)
            k2 = f(tau + 0.5 * h, y + 0.5 * h * k1)
            k3 = f(tau + 0.5 * h, y + 0.5 * h * k2)
            k4 = f(tau + h, y + h * k3)
            y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return y[:2].T, y[2:].T.reshape(m, 2, 2)

    for it in range(max_iter + 1):
        PY, M = P(Y)
        r = PY - Y
        scale = np.maximum(np.maximum(np.abs(Y[:, 0]), np.abs(Y[:, 1]) / Om), 1e-12)  # each orbit's size
        res = np.max(np.abs(r / np.stack([scale, scale * Om], axis=1)), axis=1)
        todo = res >= tol
        if not todo.any() or it == max_iter:
            break
        Y[todo] = Y[todo] - np.linalg.solve(M[todo] - np.eye(2), r[todo][..., None])[..., 0]
    return Y, np.linalg.eigvals(M), res


# --------------------------------------------------------------------------------------------
# 5. Floquet multipliers of an HB orbit from the residual alone

def _hb_samples(x, n, H, w, t):
    c = np.reshape(np.asarray(x, dtype=float), (2 * H + 1, n))
    k = np.arange(1, H + 1)
    cs, sn = np.cos(np.outer(w * t, k)), np.sin(np.outer(w * t, k))
    U = c[0] + cs @ c[1::2] + sn @ c[2::2]
    Ut = w * ((cs * k) @ c[2::2] - (sn * k) @ c[1::2])
    Utt = -w * w * ((cs * k * k) @ c[1::2] + (sn * k * k) @ c[2::2])
    return U, Ut, Utt


def fd_monodromy(residual_batch, n, x, H, Omega, nu=1, steps=512, rel=1e-6):
    """Floquet multipliers of the orbit with real HB coefficients ``x`` (harmonic-major: the mean,
    then cos and sin of each harmonic k (Omega/nu) t, each a block of n) of the system
    ``residual_batch(U, U_t, U_tt, t) -> (N, n)``.

    The tangents K = dR/du, C = dR/du', M = dR/du'' at every Runge-Kutta node are central
    differences of the residual (step ``rel`` times each block's size); the variational equation
    M d'' + C d' + K d = 0 is integrated over the period 2 pi nu / Omega by the classical RK4 with
    ``steps`` steps, the monodromy's eigenvalues returned."""
    w = float(Omega) / nu
    T = 2.0 * math.pi / w
    h = T / steps
    t = np.arange(2 * steps + 1) * (h / 2.0)
    U, Ut, Utt = _hb_samples(x, n, H, w, t)
    mats = []
    for base, A in ((0, U), (1, Ut), (2, Utt)):
        d = rel * max(float(np.max(np.abs(A))), 1e-12)
        cols = []
        for j in range(n):
            args_p, args_m = [U.copy(), Ut.copy(), Utt.copy()], [U.copy(), Ut.copy(), Utt.copy()]
            args_p[base][:, j] += d
            args_m[base][:, j] -= d
            cols.append((np.asarray(residual_batch(*args_p, t), float)
                         - np.asarray(residual_batch(*args_m, t), float)) / (2.0 * d))
        mats.append(np.stack(cols, axis=2))  # (N, n_eq, n_var)
    K, C, M = mats
    Minv = np.linalg.inv(M)
    A = np.zeros((t.size, 2 * n, 2 * n))
    A[:, :n, n:] = np.eye(n)
    A[:, n:, :n] = -Minv @ K
    A[:, n:, n:] = -Minv @ C
    Phi = np.eye(2 * n)
    for i in range(steps):
        A0, A1, A2 = A[2 * i], A[2 * i + 1], A[2 * i + 2]
        k1 = A0 @ Phi
        k2 = A1 @ (Phi + 0.5 * h * k1)
        k3 = A1 @ (Phi + 0.5 * h * k2)
        k4 = A2 @ (Phi + h * k3)
        Phi = Phi + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return np.linalg.eigvals(Phi)


# --------------------------------------------------------------------------------------------
# 6. labels

def outside(mu, tol=0.0) -> int:
    """Number of multipliers with |mu| > 1 + tol."""
    return int(np.sum(np.abs(np.asarray(mu)) > 1.0 + tol))


def crossing_kind_of(mu_a, mu_b):
    """Kind of the crossing between two points from their multipliers: the side with more
    multipliers outside the unit circle gives the crossing one (outside, nearest the circle):
    "period-doubling" (real, negative), "neimark-sacker" (complex), "fold/branch-point" (real,
    positive); None when the counts outside agree."""
    na, nb = outside(mu_a), outside(mu_b)
    if na == nb:
        return None
    mu = np.asarray(mu_a if na > nb else mu_b)
    out = mu[np.abs(mu) > 1.0]
    m = complex(out[np.argmin(np.abs(out) - 1.0)])
    if abs(m.imag) > 1e-3 * abs(m):
        return "neimark-sacker"
    return "period-doubling" if m.real < 0 else "fold/branch-point"


def turns_between(values, i) -> bool | None:
    """Whether the parameter ``values`` turns between points i and i+1 of a branch: the secants
    (i-1, i) and (i+1, i+2) have opposite signs (None where one of them does not exist)."""
    v = np.asarray(values, dtype=float)
    if i < 1 or i + 2 >= v.size:
        return None
    return bool((v[i] - v[i - 1]) * (v[i + 2] - v[i + 1]) < 0)
