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
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["FullModel", "CubicModel"]


def _b3(x):
    """A per-sample value (float or (N,)) as (N, 1, 1), to scale (N, n, n) tangents."""
    return np.reshape(x, (-1, 1, 1))


class _Sample:
    """The per-sample quantities of the full model at (W, W', t) (module docstring)."""

    __slots__ = ("f", "f1", "f2", "f3", "V", "s", "ace", "ae")

    def __init__(self, f, f1, f2, f3, V, s, ace, ae):
        self.f, self.f1, self.f2, self.f3, self.V, self.s, self.ace, self.ae = f, f1, f2, f3, V, s, ace, ae


class FullModel:
    """The full model of the module docstring for a ROM-like ``rom`` (``coefficients``, ``p``,
    ``n_modes``, ``base_load``) at the nondimensional groups ``nd`` (default ``rom.nd``).

    ``ramp`` = (Z0, dZ/dt) moves the sample linearly (nondimensional); default Z0 = nd.Z at rest.
    ``lift(w1, Ze)`` -> (f, f', f'', f''') may be replaced (the time integrator floors the gap of a
    singular law and picks one piece of a law with kinks); the default evaluates the law's checked
    arrays (ValueError at g <= 0 under a singular law).
    """

    def __init__(self, rom, nd=None, ramp=None):
        self.coefficients = c = rom.coefficients
        self.nd = nd = rom.nd if nd is None else nd
        self.n, self.p, self.Y1, self.Y0 = rom.n_modes, rom.p, c.Y1, rom.base_load
        self.Y1p = np.outer(c.Y1, rom.p)
        self.pY1 = float(rom.p @ c.Y1)
        self.damp, self.law, self._ie = nd.c, nd.law, 1.0 / nd.eta
        self.Z0, self.rate = (float(nd.Z), 0.0) if ramp is None else (float(ramp[0]), float(ramp[1]))
        self.Y, self.Om = float(nd.Y), float(nd.Omega)
        self.moving_base = not nd.steady_base
        #: no explicit time dependence of the kinematics (no base drive, no ramp)
        self.steady = not self.moving_base and self.rate == 0.0
        self._vs, self._dc, self._ac = nd._v_scale, nd._phi_dc, nd._phi_ac
        self._V_const = None if not nd.steady_voltage else float(nd.voltage(0.0))

    # -- time dependence -------------------------------------------------------------------------
    def voltage(self, t):
        """V(t) of Eq. 40 (nondimensional time; a float or an array like t)."""
        if self._V_const is not None:
            return self._V_const
        phi = self._dc + self._ac * (math.cos(self.Om * t) if np.ndim(t) == 0 else np.cos(self.Om * t))
        return self._vs * phi * phi

    def base(self, t):
        """(y_b, y_b', y_b'') at t (zeros with a steady base)."""
        if not self.moving_base:
            return 0.0, 0.0, 0.0
        cos, sin = (math.cos, math.sin) if np.ndim(t) == 0 else (np.cos, np.sin)
        Y, Om = self.Y, self.Om
        cs, sn = cos(Om * t), sin(Om * t)
        return Y * cs, -Y * Om * sn, -Y * Om * Om * cs

    def drive(self, t):
        """(Z_e, v_e, a_e) at t: the holder-frame separation Z(t) - y_b(t), y_b' - Z' and y_b''."""
        yb, ybd, ybdd = self.base(t)
        return self.Z0 + self.rate * t - yb, ybd - self.rate, ybdd

    def lift(self, w1, Ze):
        """f of Eq. 22 and its first three w1-derivatives at the gap Ze - w1 (checked arrays)."""
        g = self.law.check_gap(Ze - w1, "min Z - y_b - w(1) over the samples: ")
        ie, F = self._ie, self.law._force
        return -ie * F(g, 0), ie * F(g, 1), -ie * F(g, 2), ie * F(g, 3)

    def sample(self, W, Wd, t) -> _Sample:
        """The per-sample quantities at the columns W, W' (n, N) and times t (float or (N,))."""
        Ze, ve, ae = self.drive(t)
        f, f1, f2, f3 = self.lift(self.p @ W, Ze)
        return _Sample(f, f1, f2, f3, self.voltage(t), self.p @ Wd + ve, ae + self.damp * ve, ae)

    # -- the restoring force R(W, V) for a given f (Eq. 27 without inertia and damping) ----------
    def restoring_terms(self, W, V, f):
        """The eight terms summed in R(W, V) (module docstring), each (n, N)."""
        c = self.coefficients
        return (c.Y2 @ W, c.Y3[:, None] * f, c.Y11[:, None] * (V * f), c.Y4[:, None] * f**3,
                f * f * (c.Y56 @ W), f * np.einsum("abc,bN,cN->aN", c.Y78s, W, W),
                np.einsum("abcd,bN,cN,dN->aN", c.Y9s, W, W, W), V * (c.Y10 @ W))

    def restoring(self, W, V, f):
        """R(W, V) at the columns W (n, N) for given V and f (floats or (N,))."""
        return sum(self.restoring_terms(W, V, f))

    def restoring_tangents(self, W, V, f):
        """(dR/dW at fixed f (N, n, n), dR/df (n, N)); the total derivative adds (dR/df) f' p^T."""
        c = self.coefficients
        Y78W = np.einsum("abc,cN->Nab", c.Y78s, W)
        dRdW = (c.Y2 + _b3(f * f) * c.Y56 + 2.0 * _b3(f) * Y78W
                + 3.0 * np.einsum("abcd,cN,dN->Nab", c.Y9s, W, W) + _b3(V) * c.Y10)
        dRdf = (c.Y3[:, None] + c.Y11[:, None] * V + 3.0 * c.Y4[:, None] * (f * f)
                + 2.0 * f * (c.Y56 @ W) + np.einsum("Nab,bN->aN", Y78W, W))
        return dRdW, dRdf

    def static_tangent(self, W, V, f, f1):
        """K_t = dR/dW + (dR/df) f' p^T (N, n, n): the Jacobian of R(W, V) with f = f(p . W)."""
        dRdW, dRdf = self.restoring_tangents(W, V, f)
        return dRdW + dRdf.T[:, :, None] * (np.reshape(f1, (-1, 1)) * self.p)[:, None, :]

    # -- the residual form and its tangents ------------------------------------------------------
    def _inertial(self, q, acc):
        """Y1 [f' (p . acc + a_e + c v_e) + f'' s^2] + a_e Y0: the lift's inertia and the base load."""
        return (self.Y1[:, None] * (q.f1 * (self.p @ acc + q.ace) + q.f2 * q.s * q.s)
                + self.Y0[:, None] * q.ae)

    def residual(self, W, Wd, Wdd, t, q=None):
        """r of the module docstring at the columns W, W', W'' (n, N) and times t; (n, N)."""
        q = self.sample(W, Wd, t) if q is None else q
        acc = Wdd + self.damp * Wd
        return acc + self._inertial(q, acc) + self.restoring(W, q.V, q.f)

    def acceleration(self, W, Wd, t, q=None):
        """W'' solving r = 0 (Sherman-Morrison for M(W)^-1), (n, N)."""
        q = self.sample(W, Wd, t) if q is None else q
        h = self._inertial(q, 0.0 * W) + self.restoring(W, q.V, q.f)  # r at W'' + c W' = 0
        a = h - self.Y1[:, None] * (q.f1 * (self.p @ h) / (1.0 + q.f1 * self.pY1))  # M^-1 h
        return -self.damp * Wd - a

    def tangents(self, W, Wd, Wdd, t, q=None):
        """(K, C, M) = dr/d(W, W', W''), each (N, n, n)."""
        q = self.sample(W, Wd, t) if q is None else q
        acc = Wdd + self.damp * Wd
        dRdW, dRdf = self.restoring_tangents(W, q.V, q.f)
        Mm = np.eye(self.n) + _b3(q.f1) * self.Y1p
        K = (_b3(q.f2 * (self.p @ acc + q.ace) + q.f3 * q.s * q.s) * self.Y1p + dRdW
             + dRdf.T[:, :, None] * (np.reshape(q.f1, (-1, 1)) * self.p)[:, None, :])
        return K, self.damp * Mm + _b3(2.0 * q.f2 * q.s) * self.Y1p, Mm

    def mass_inverse(self, X, q):
        """M(W)^-1 X for (N, n, m) X at the samples q (Sherman-Morrison)."""
        f1 = np.reshape(q.f1, (-1, 1, 1))
        return X - f1 * self.Y1[:, None] * (self.p @ X)[:, None, :] / (1.0 + f1 * self.pY1)

    def residual_dZ(self, W, Wd, Wdd, t):
        """dr/dZ (Z nondimensional) at fixed (W, W', W''), (n, N) (module docstring)."""
        q = self.sample(W, Wd, t)
        acc = Wdd + self.damp * Wd
        _, dRdf = self.restoring_tangents(W, q.V, q.f)
        return -self.Y1[:, None] * (q.f2 * (self.p @ acc + q.ace) + q.f3 * q.s * q.s) - q.f1 * dRdf

    def residual_Omega(self, W, Wd, Wdd, t):
        """dr/dOmega at fixed (W, W', W'') and phase Omega t, (n, N): the base terms y_b' and y_b''
        depend on Omega beyond the phase (d/dOmega: y_b'/Omega and 2 y_b''/Omega); V(t) does not."""
        if not self.moving_base:
            return np.zeros(np.shape(W))
        q = self.sample(W, Wd, t)
        _, ybd, ybdd = self.base(t)
        d_ybd, d_ybdd = ybd / self.Om, 2.0 * ybdd / self.Om
        return (self.Y1[:, None] * (q.f1 * (d_ybdd + self.damp * d_ybd) + 2.0 * q.f2 * q.s * d_ybd)
                + self.Y0[:, None] * d_ybdd)


class CubicModel:
    """Eq. 45 (Eq. 37 when phi_ac = 0), one mode, with the constant mass M of Eq. 33:

        r = W'' + [C W' + (K + Gamma + dV G) W + Knq W^2 + Knc W^3 + k_c + A Y11 dV] / M,

    G = Y10 + B Y11, dV = V(t) - V_DC linearised in V_AC (Eq. 43-44), or exact (Eq. 40) with
    ``keep_vac2``; k_c = K0_vdw + K1 with ``keep_constant``, else 0 (erratum 3). Arrays of any
    shape (the (1, N) columns of :class:`FullModel`) are evaluated elementwise."""

    n = 1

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

    def sample(self, W, Wd, t):  # the interface of FullModel: nothing to share between calls
        return None

    def residual(self, W, Wd, Wdd, t, q=None):
        return Wdd + (self.C * Wd + self.force(W, t)) / self.M

    def acceleration(self, W, Wd, t, q=None):
        return -(self.C * Wd + self.force(W, t)) / self.M

    def tangents(self, W, Wd, Wdd, t, q=None):
        K = _b3(self.stiffness(W, t) / self.M)
        return K, np.full(K.shape, self.C / self.M), np.ones(K.shape)

    def mass_inverse(self, X, q=None):  # the residual is divided by M: its mass is 1
        return X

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
