"""The ROM's equations of motion, written once: the full model (Eq. 27/35/42) and the cubic Eq. 45.

Both are residual forms r(W, W', W'', t) = 0 evaluated on a batch of N states, the modal vectors
as the columns of (n, N) arrays, with their exact tangents (K, C, M) = dr/d(W, W', W'') as
(N, n, n) arrays. :func:`deafm_rom.integrate.simulate` takes W'' = :meth:`acceleration` and the
Jacobian [[0, I], [-M^-1 K, -M^-1 C]] from them, the statics (:mod:`deafm_rom.static`) the
restoring force R and its tangents, and the periodic engine (:mod:`deafm_rom.periodic`) the
residual, the tangents and the derivatives in Omega and Z.

The full model (:class:`FullModel`; derivation in :mod:`deafm_rom.integrate`,
docs/reference.md#base-excitation), with the holder at y_b(t) = Y cos(Omega t) and the sample at
Z(t) = Z0 + Z' t:

    r = M(W) (W'' + c W') + Y1 [f' (a_e + c v_e) + f'' s^2] + R(W, V(t)) + a_e Y0,
    M(W) = I + f'(w1) Y1 p^T,   w1 = p . W,   s = p . W' + v_e,   v_e = y_b' - Z',   a_e = y_b'',
    R(W, V) = Y2 W + Y3 f + Y4 f^3 + f^2 Y56 W + f Y78(W, W) + Y9(W, W, W) + V (Y10 W + Y11 f),

f = -F(g) / eta (Eq. 22) and its w1-derivatives f', f'', f''' at the gap g = Z(t) - y_b(t) - w1,
F the tip force of the law object ``nd.law`` (:mod:`deafm.laws`), V(t) of Eq. 40 exact. Tangents:

    K = dr/dW   = [f'' (p . (W'' + c W') + a_e + c v_e) + f''' s^2] Y1 p^T + dR/dW|_f + (dR/df) f' p^T,
    C = dr/dW'  = c M(W) + 2 f'' s Y1 p^T,
    M = dr/dW'' = M(W),

and, at fixed (W, W', W''), dr/dZ = -[f'' (p . (W'' + c W') + a_e + c v_e) + f''' s^2] Y1 - f' dR/df
(each Z-derivative of f^(k) is -f^(k+1)) and dr/dOmega beyond the phase Omega t (the base terms
y_b' and y_b'' carry Omega and Omega^2). M(W)^-1 is the Sherman-Morrison formula.

A law with a gap-rate force Fv(g, dg/dt) (:attr:`deafm.laws.TipLaw.dissipative`, e.g. Kelvin-Voigt
inside contact) adds it as a point load at the tip, the projection -p Fv of a force at x = 1 on
the modes (the lift f carries the conservative F only: Fv in f would bring the third time
derivative of W into f_tt), with dg/dt = -s; then K gains dFv/dg p p^T, C gains
dFv/d(dg/dt) p p^T and dr/dZ gains -p dFv/dg.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

__all__ = ["FullModel", "OneModeFullModel", "CubicModel"]


#: the per-sample quantities of the full model at (W, W', t) (module docstring), the contractions
#: Y78 W, Y9 W W and the rate force (Fv, dFv/dg, dFv/dgdot) or None, shared by r and its tangents
_Sample = namedtuple("_Sample", "f f1 f2 f3 V s ve ae Y78W Y9WW rate")


class FullModel:
    """The full model of the module docstring for a ROM-like ``rom`` (``coefficients``, ``p``,
    ``n_modes``, ``base_load``) at the nondimensional groups ``nd`` (default ``rom.nd``).

    ``ramp`` = (Z0, dZ/dt) moves the sample linearly (nondimensional); default Z0 = nd.Z at rest.
    ``lift(w1, Ze)`` returns f, f', f'', f''' and may be replaced (the time integrator floors the
    gap of a singular law and picks one piece of a law with kinks); the default evaluates the law's
    checked arrays (ValueError at g <= 0 under a singular law).

    The formulas are written once on the modal algebra (``_tip``, ``_col``, ``_per_sample``,
    ``_outer_p``, ``mass_inverse`` and the Galerkin contractions); :class:`OneModeFullModel`
    specialises only that algebra to floats, for the one-mode integrator.
    """

    def __init__(self, rom, nd=None, ramp=None):
        self.coefficients = c = rom.coefficients
        self.nd = nd = rom.nd if nd is None else nd
        n = self.n = rom.n_modes
        self.p = rom.p
        self.Y1, self.Y0 = self._col(c.Y1), self._col(rom.base_load)
        self.Y1p, self.pY1, self.eye = np.outer(c.Y1, rom.p), float(rom.p @ c.Y1), np.eye(n)
        self._pc, self.ppT = self._col(rom.p), np.outer(rom.p, rom.p)
        self.damp, self.law, self._ie = nd.c, nd.law, 1.0 / nd.eta
        self.Z0, self.rate = (float(nd.Z), 0.0) if ramp is None else (float(ramp[0]), float(ramp[1]))
        self.Y, self.Om = float(nd.Y), float(nd.Omega)
        self.moving_base = not nd.steady_base
        self._vs, self._dc, self._ac = nd._v_scale, nd._phi_dc, nd._phi_ac
        self._V_const = float(nd.voltage(0.0)) if nd.steady_voltage else None
        self._Y3, self._Y4, self._Y11 = self._col(c.Y3), self._col(c.Y4), self._col(c.Y11)

    # -- the modal algebra: states are the columns of (n, N) arrays -----------------------------
    @staticmethod
    def _col(v):
        return np.asarray(v, dtype=float)[:, None]

    def split(self, y):
        """(W, W') of the first-order state y = (W, W') (2n,), as columns."""
        return y[:self.n, None], y[self.n:, None]

    def _tip(self, W):  # p . W per sample, (N,)
        return self.p @ W

    @staticmethod
    def _per_sample(x):
        """A per-sample factor (float or (N,)) shaped to scale (N, n, n) tangents."""
        return x[:, None, None] if isinstance(x, np.ndarray) and x.ndim else x

    @staticmethod
    def _one(X):  # the only sample of (1, n, n) tangents
        return X[0]

    def _outer_p(self, v, f1):
        """(N, n, n): the outer product of the columns v (n, N) with f1 p, per sample."""
        return v.T[:, :, None] * (self._per_sample(f1) * self.p)

    def mass_inverse(self, X, q):
        """M(W)^-1 X (Sherman-Morrison), X (n, m): column j at sample j of q, or all at its one."""
        return X - self.Y1 * (q.f1 * self._tip(X) / (1.0 + q.f1 * self.pY1))

    def contractions(self, W):
        """(Y78 W, Y9 W W) at the columns W, (n, n, N) each: (Y78 W)_abN = Y78s_abc W_cN."""
        c = self.coefficients
        return c.Y78s @ W, ((c.Y9s @ W) * W).sum(2)

    def restoring_terms(self, W, V, f, Y78W=None, Y9WW=None, split=True):
        """The terms summed in R(W, V) (module docstring), each (n, N): eight, or with ``split``
        False seven, (Y3 + V Y11) f as one (their cancellation is exact in the coefficient)."""
        c = self.coefficients
        if Y78W is None:
            Y78W, Y9WW = self.contractions(W)
        tip = (self._Y3 * f, self._Y11 * (V * f)) if split else ((self._Y3 + V * self._Y11) * f,)
        return (c.Y2 @ W, *tip, self._Y4 * f**3, f * f * (c.Y56 @ W), f * (Y78W * W).sum(1),
                (Y9WW * W).sum(1), V * (c.Y10 @ W))

    def restoring(self, W, V, f, Y78W=None, Y9WW=None):
        """R(W, V) at the columns W (n, N) for given V and f (floats or (N,))."""
        return sum(self.restoring_terms(W, V, f, Y78W, Y9WW, split=False))

    def restoring_tangents(self, W, V, f, Y78W=None, Y9WW=None):
        """(dR/dW at fixed f (N, n, n), dR/df (n, N)); the total derivative adds (dR/df) f' p^T."""
        c = self.coefficients
        if Y78W is None:
            Y78W, Y9WW = self.contractions(W)
        b = self._per_sample
        dRdW = (c.Y2 + b(f * f) * c.Y56 + 2.0 * b(f) * Y78W.transpose(2, 0, 1)
                + 3.0 * Y9WW.transpose(2, 0, 1) + b(V) * c.Y10)
        dRdf = (self._Y3 + self._Y11 * V + 3.0 * self._Y4 * (f * f) + 2.0 * f * (c.Y56 @ W)
                + (Y78W * W).sum(1))
        return dRdW, dRdf

    # -- time dependence -------------------------------------------------------------------------
    def voltage(self, t):
        """V(t) of Eq. 40 (nondimensional time; a float or an array like t)."""
        if self._V_const is not None:
            return self._V_const
        phi = self._dc + self._ac * (math.cos(self.Om * t) if isinstance(t, float) else np.cos(self.Om * t))
        return self._vs * phi * phi

    def base(self, t):
        """(y_b, y_b', y_b'') at t (zeros with a steady base)."""
        if not self.moving_base:
            return 0.0, 0.0, 0.0
        cos, sin = (math.cos, math.sin) if isinstance(t, float) else (np.cos, np.sin)
        Y, Om = self.Y, self.Om
        cs, sn = cos(Om * t), sin(Om * t)
        return Y * cs, -Y * Om * sn, -Y * Om * Om * cs

    def drive(self, t):
        """(Z_e, v_e, a_e) at t: the holder-frame separation Z(t) - y_b(t), y_b' - Z' and y_b''."""
        yb, ybd, ybdd = self.base(t)
        return self.Z0 + self.rate * t - yb, ybd - self.rate, ybdd

    def lift(self, w1, Ze):
        """f of Eq. 22 and its first three w1-derivatives at the gap Ze - w1 (checked arrays; floats
        from the law's fast path for one sample at a float time)."""
        if isinstance(Ze, float) and w1.shape == (1,):
            return OneModeFullModel.lift(self, float(w1[0]), Ze)
        g = self.law.check_gap(Ze - w1, "min Z - y_b - w(1) over the samples: ")
        ie, F = self._ie, self.law._force
        return -ie * F(g, 0), ie * F(g, 1), -ie * F(g, 2), ie * F(g, 3)

    # -- the residual form and its tangents, written once ----------------------------------------
    def sample(self, W, Wd, t) -> _Sample:
        """The per-sample quantities at the columns W, W' (n, N) and times t (float or (N,))."""
        Ze, ve, ae = self.drive(t)
        w1, s = self._tip(W), self._tip(Wd) + ve
        f, f1, f2, f3 = self.lift(w1, Ze)
        rate = None
        if self.law.dissipative:  # (Fv, dFv/dg, dFv/dgdot) at the gap and its rate -s
            g = Ze - w1
            rate = self.law.rate_scalar(g, -s) if isinstance(g, float) else self.law.rate_force(g, -s)
        return _Sample(f, f1, f2, f3, self.voltage(t), s, ve, ae, *self.contractions(W), rate)

    def _ace(self, q, p_acc):
        """p . (W'' + c W') + a_e + c v_e (p_acc the first term)."""
        return p_acc + q.ae + self.damp * q.ve

    def _r(self, W, q, acc, p_acc):
        """r with W'' + c W' = acc, p_acc = p . acc: acc + the lift's inertia Y1 [f' (p_acc + a_e +
        c v_e) + f'' s^2] + R(W, V) + the base load a_e Y0 (acc = p_acc = 0: r - M (W'' + c W'))."""
        r = (acc + self.Y1 * (q.f1 * self._ace(q, p_acc) + q.f2 * q.s * q.s)
             + self.restoring(W, q.V, q.f, q.Y78W, q.Y9WW) + self.Y0 * q.ae)
        return r if q.rate is None else r - self._pc * q.rate[0]

    def residual(self, W, Wd, Wdd, t, q=None):
        """r of the module docstring at the columns W, W', W'' (n, N) and times t; (n, N)."""
        q = self.sample(W, Wd, t) if q is None else q
        acc = Wdd + self.damp * Wd
        return self._r(W, q, acc, self._tip(acc))

    def acceleration(self, W, Wd, t, q=None):
        """W'' solving r = 0: W'' + c W' = -M(W)^-1 h, h = r at W'' + c W' = 0 (Sherman-Morrison)."""
        q = self.sample(W, Wd, t) if q is None else q
        return -self.damp * Wd - self.mass_inverse(self._r(W, q, 0.0, 0.0), q)

    def tangents(self, W, Wd, Wdd, t, q=None, p_acc=None):
        """(K, C, M) = dr/d(W, W', W''), each (N, n, n); ``p_acc`` = p . (W'' + c W') if known."""
        q = self.sample(W, Wd, t) if q is None else q
        p_acc = self._tip(Wdd + self.damp * Wd) if p_acc is None else p_acc
        b = self._per_sample
        dRdW, dRdf = self.restoring_tangents(W, q.V, q.f, q.Y78W, q.Y9WW)
        Mm = self.eye + b(q.f1) * self.Y1p
        Mm = Mm[None] if np.ndim(Mm) == 2 else Mm  # one sample with float f' (the integrator)
        K = b(q.f2 * self._ace(q, p_acc) + q.f3 * q.s * q.s) * self.Y1p + dRdW + self._outer_p(dRdf, q.f1)
        C = self.damp * Mm + b(2.0 * q.f2 * q.s) * self.Y1p
        if q.rate is not None:  # -p Fv(g, gdot), g = Z_e - p.W, gdot = -s
            K, C = K + b(q.rate[1]) * self.ppT, C + b(q.rate[2]) * self.ppT
        return K, C, Mm

    def first_order(self, W, Wd, t):
        """(W'', -M^-1 K, -M^-1 C) at one state where r = 0: the acceleration and the lower
        blocks of the Jacobian of (W, W')' for the time integrator (K, C of :meth:`tangents`)."""
        q = self.sample(W, Wd, t)
        a = self.mass_inverse(self._r(W, q, 0.0, 0.0), q)  # W'' + c W' = -a
        K, C, _ = self.tangents(W, Wd, None, t, q, p_acc=-self._tip(a))
        return -self.damp * Wd - a, -self.mass_inverse(self._one(K), q), -self.mass_inverse(self._one(C), q)

    def static_tangent(self, W, V, f, f1, Y78W=None, Y9WW=None):
        """K_t = dR/dW + (dR/df) f' p^T (N, n, n): the Jacobian of R(W, V) with f = f(p . W)."""
        dRdW, dRdf = self.restoring_tangents(W, V, f, Y78W, Y9WW)
        return dRdW + self._outer_p(dRdf, f1)

    def residual_dZ(self, W, Wd, Wdd, t):
        """dr/dZ (Z nondimensional) at fixed (W, W', W''), (n, N) (module docstring)."""
        q = self.sample(W, Wd, t)
        _, dRdf = self.restoring_tangents(W, q.V, q.f, q.Y78W, q.Y9WW)
        r = (-self.Y1 * (q.f2 * self._ace(q, self._tip(Wdd + self.damp * Wd)) + q.f3 * q.s * q.s)
             - q.f1 * dRdf)
        return r if q.rate is None else r - self._pc * q.rate[1]

    def residual_Omega(self, W, Wd, Wdd, t):
        """dr/dOmega at fixed (W, W', W'') and phase Omega t, (n, N): the base terms y_b' and y_b''
        depend on Omega beyond the phase (d/dOmega: y_b'/Omega and 2 y_b''/Omega); V(t) does not."""
        if not self.moving_base:
            return np.zeros(np.shape(W))
        q = self.sample(W, Wd, t)
        _, ybd, ybdd = self.base(t)
        d_ybd, d_ybdd = ybd / self.Om, 2.0 * ybdd / self.Om
        r = self.Y1 * (q.f1 * (d_ybdd + self.damp * d_ybd) + 2.0 * q.f2 * q.s * d_ybd) + self.Y0 * d_ybdd
        return r if q.rate is None else r + self._pc * (q.rate[2] * d_ybd)


class OneModeFullModel(FullModel):
    """:class:`FullModel` for one mode on float states, the integrator's fast path (numpy's cost
    per call dominates 1 x 1 arrays): the same formulas, with the modal algebra and the Galerkin
    contractions as products of floats; W, W' floats, K, C, M floats."""

    def __init__(self, rom, nd=None, ramp=None):
        if rom.n_modes != 1:
            raise ValueError(f"OneModeFullModel needs n_modes = 1, got {rom.n_modes}")
        super().__init__(rom, nd, ramp)
        c = self.coefficients
        self._y = tuple(float(np.ravel(getattr(c, k))[0]) for k in ("Y2", "Y3", "Y4", "Y10", "Y11", "Y56"))
        self._y78, self._y9 = float(c.Y78s[0, 0, 0]), float(c.Y9s[0, 0, 0, 0])
        self.p, self.Y1, self.Y0 = float(self.p[0]), float(self.Y1[0, 0]), float(self.Y0[0, 0])
        self.Y1p, self.eye, self._pc, self.ppT = self.Y1 * self.p, 1.0, self.p, self.p * self.p

    def _tip(self, W):
        return self.p * W

    @staticmethod
    def split(y):
        return float(y[0]), float(y[1])

    def lift(self, w1, Ze):
        g = float(Ze - w1)
        if not (g > 0 or not self.law.singular and math.isfinite(g)):
            self.law.check_gap(g, "Z - y_b - w(1): ")  # raises the law's ValueError
        ie = self._ie
        F, F1, F2, F3 = self.law.scalar(g)
        return -F * ie, F1 * ie, -F2 * ie, F3 * ie

    @staticmethod
    def _per_sample(x):
        return x

    @staticmethod
    def _one(X):
        return X

    def _outer_p(self, v, f1):
        return v * f1 * self.p

    def mass_inverse(self, X, q):
        return X / (1.0 + q.f1 * self.pY1)

    def contractions(self, W):
        return None, None

    def restoring(self, W, V, f, Y78W=None, Y9WW=None):
        Y2, Y3, Y4, Y10, Y11, Y56 = self._y
        return (Y2 * W + (Y3 + V * Y11) * f + Y4 * f**3 + f * f * Y56 * W + f * self._y78 * W * W
                + self._y9 * W**3 + V * Y10 * W)

    def restoring_tangents(self, W, V, f, Y78W=None, Y9WW=None):
        Y2, Y3, Y4, Y10, Y11, Y56 = self._y
        return (Y2 + f * f * Y56 + 2.0 * f * self._y78 * W + 3.0 * self._y9 * W * W + V * Y10,
                Y3 + V * Y11 + 3.0 * Y4 * f * f + 2.0 * f * Y56 * W + self._y78 * W * W)


class CubicModel:
    """Eq. 45 (Eq. 37 when phi_ac = 0), one mode, with the constant mass M of Eq. 33:

        r = W'' + [C W' + (K + Gamma + dV G) W + Knq W^2 + Knc W^3 + k_c + A Y11 dV] / M,

    G = Y10 + B Y11, dV = V(t) - V_DC linearised in V_AC (Eq. 43-44), or exact (Eq. 40) with
    ``keep_vac2``; k_c = K0_vdw + K1 with ``keep_constant``, else 0 (erratum 3). Arrays of any
    shape (the (1, N) columns of :class:`FullModel`) are evaluated elementwise."""

    n = 1
    split = staticmethod(OneModeFullModel.split)

    def __init__(self, coefficients, nd, keep_constant=False, keep_vac2=False):
        c = coefficients
        y = c.Y
        self.M, self.C, self.k0, self.kq, self.kc = c.M, c.C, c.K + c.Gamma, c.Knq, c.Knc
        self.G, self.fA = y["Y10"] + c.B * y["Y11"], c.A * y["Y11"]
        self.k_const = (c.K0_vdw + c.K1) if keep_constant else 0.0
        self.keep_vac2 = keep_vac2
        self._vs, self._dc, self._ac, self.Om = nd._v_scale, nd._phi_dc, nd._phi_ac, float(nd.Omega)

    def dV(self, t):
        """V(t) - V_DC (module docstring)."""
        cs = math.cos(self.Om * t) if np.ndim(t) == 0 else np.cos(self.Om * t)
        lin = 2.0 * self._vs * self._dc * self._ac * cs
        return lin + self._vs * (self._ac * cs) ** 2 if self.keep_vac2 else lin

    def force(self, W, t):
        """The bracket of r without C W' (the restoring force and the forcing)."""
        dv = self.dV(t)
        return (self.k0 + dv * self.G) * W + self.kq * W * W + self.kc * W**3 + self.k_const + self.fA * dv

    def stiffness(self, W, t):
        """d(force)/dW."""
        return self.k0 + self.dV(t) * self.G + 2.0 * self.kq * W + 3.0 * self.kc * W * W

    def residual(self, W, Wd, Wdd, t):
        return Wdd + (self.C * Wd + self.force(W, t)) / self.M

    def acceleration(self, W, Wd, t):
        return -(self.C * Wd + self.force(W, t)) / self.M

    def tangents(self, W, Wd, Wdd, t):
        K = np.reshape(self.stiffness(W, t) / self.M, (-1, 1, 1))
        return K, np.full(K.shape, self.C / self.M), np.ones(K.shape)

    def first_order(self, W, Wd, t):  # the residual is divided by M: its mass is 1
        K, C, _ = self.tangents(W, Wd, None, t)
        return self.acceleration(W, Wd, t), -K[0], -C[0]

    def rest_state(self, guess):
        """The root of force(W) = 0 at dV = 0 near ``guess`` (Newton; W = 0 without the constant
        load, about which Eq. 37 is written)."""
        if self.k_const == 0.0:
            return 0.0
        W = float(guess)
        for _ in range(50):
            r = self.k0 * W + self.kq * W * W + self.kc * W**3 + self.k_const
            dW = -r / (self.k0 + 2.0 * self.kq * W + 3.0 * self.kc * W * W)
            W += dW
            if abs(dW) <= 4 * np.finfo(float).eps * abs(W):
                return W
        raise RuntimeError(f"cubic model: no rest state found near W = {guess!r} (Newton did not converge)")
