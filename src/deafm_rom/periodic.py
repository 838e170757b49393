"""The ROM as a second-order system for the periodic engine (:mod:`deafm.periodic.protocol`).

``model="full"`` (default, as in :func:`deafm_rom.integrate.simulate`): Eq. 27 (Eq. 35/42 for one
mode) with f(W) of Eq. 22 exact and V(t) of Eq. 40 exact,

    R = M(W) (W'' + c W') + Y1 f''(w1) (p . W')^2 + R(W, V(t)),   M(W) = I + f'(w1) Y1 p^T,

whose exact tangents are

    dR/dW   = f''(w1) (p . (W'' + c W')) Y1 p^T + f'''(w1) (p . W')^2 Y1 p^T + dR/dW|_f + (dR/df) f'(w1) p^T,
    dR/dW'  = c M(W) + 2 f''(w1) (p . W') Y1 p^T,
    dR/dW'' = M(W).

Base excitation y_b = Y cos(Omega t) and either force law (:mod:`deafm_rom.integrate` derives it):

    R = M(W) (W'' + c W') + Y1 [f' (a_e + c v_e) + f'' (p.W' + v_e)^2] + R(W, V(t)) - s(t) Y0,

v_e = y_b', a_e = y_b'', s = -y_b'', f and its w1-derivatives at the gap Z - y_b(t) - w1, all
through Omega t only. Its tangents: dR/dW gains f'' (a_e + c v_e) Y1 p^T and p.W' + v_e replaces
p.W' in the velocity-squared terms. Under "dmt" f'' is unbounded at the kink g = a0 (the law is not
smooth there): Newton on an orbit that crosses a0 converges only as the time samples allow, not
quadratically.

``model="cubic"``: Eq. 45 (one mode), as :func:`deafm_rom.integrate.simulate` integrates it by
default (V_AC^2 term and constant load dropped):
W'' + C_bar W' + omega0^2 W + alpha_q W^2 + alpha_c W^3 = F1 cos(Omega t) + (F2 + F3) cos(Omega t) W.
"""

from __future__ import annotations

import math

import numpy as np

from deafm.params import Params

__all__ = ["ROMSystem", "MODELS"]

MODELS = ("full", "cubic")


class ROMSystem:
    """Protocol adapter of a :class:`deafm_rom.ROM` at the parameters ``params`` (default the ROM's).

    The Galerkin tensors do not depend on Omega, the voltages, Z or c, so the full model reuses
    the ROM's; the cubic model's scalars of Eq. 37/45 are rebuilt when those parameters change.
    """

    def __init__(self, rom, model: str = "full", params: Params | None = None, _rom=None):
        if model not in MODELS:
            raise ValueError(f"model must be one of {MODELS}, got {model!r}")
        if model == "cubic" and rom.n_modes != 1:
            raise ValueError(f"model='cubic' (Eq. 37/45) is single-mode; this ROM has n_modes={rom.n_modes}")
        chk = rom.params if params is None else params
        if model == "cubic" and chk.y_base != 0:
            raise ValueError(f"model='cubic' (Eq. 45) has no base excitation: y_base = {chk.y_base!r} m; "
                             "use model='full'")
        if model == "cubic" and chk.force_law != "vdw":
            raise ValueError(f"model='cubic' (Eq. 45) expands the van der Waals lift about W = 0 and cannot "
                             f"represent contact: force_law = {chk.force_law!r}; use model='full'")
        self.base = rom
        self.model = model
        self.params = rom.params if params is None else params
        self.nd = nd = self.params.nondim
        self.n = rom.n_modes
        self.p = rom.p
        self.Omega = self.params.Omega
        # a ROM at these parameters, for static_state and the cubic scalars (neither depends on Omega)
        self._rom = _rom if _rom is not None else (rom if self.params == rom.params else None)
        prm = self.params
        self._vs, self._dc, self._ac = (prm.eps / prm.mu) / prm.d**2, prm.phi_dc, prm.phi_ac
        if model == "cubic":
            c = self.rom.coefficients
            y = c.Y
            self._cub = (c.M, c.C, c.K + c.Gamma, c.Knq, c.Knc, y["Y10"] + c.B * y["Y11"], c.A * y["Y11"])

    @property
    def rom(self):
        """A ROM at this adapter's parameters (built on first use)."""
        if self._rom is None:
            from .rom import ROM

            b = self.base
            self._rom = ROM(self.params, b.n_modes, b.formulation, b.coefficients.n_quad)
        return self._rom

    def at(self, **changes) -> "ROMSystem":
        """The adapter at ``params.replace(**changes)`` (Omega, phi_ac, phi_dc, Z, c, ...)."""
        other = ROMSystem(self.base, self.model, self.params.replace(**changes), _rom=self._rom
                          if set(changes) <= {"Omega"} else None)
        return other

    def voltage(self, t: float) -> float:
        """V(t) of Eq. 40 (nondimensional time)."""
        phi = self._dc + self._ac * math.cos(self.Omega * t)
        return self._vs * phi * phi

    def tip_value(self, W) -> float:
        return float(self.p @ np.asarray(W, dtype=float))

    def base_motion(self, t: float = 0.0):
        """(y_b, y_b', y_b'') at nondimensional time t (docs/reference.md#base-excitation)."""
        Y, Om = self.nd.Y, self.Omega
        if Y == 0.0:
            return 0.0, 0.0, 0.0
        cs, sn = math.cos(Om * t), math.sin(Om * t)
        return Y * cs, -Y * Om * sn, -Y * Om * Om * cs

    def gap(self, W, t: float = 0.0) -> float:
        """Z - y_b(t) - w1 (nondimensional); ValueError at g <= 0 only under "vdw"."""
        g = self.nd.Z - self.base_motion(t)[0] - self.tip_value(W)
        if self.nd.force_law == "vdw" and not g > 0:
            raise ValueError(f"tip-sample gap must be > 0, got Z - y_b - w(1) = {g!r} (nondimensional)")
        return g

    def static_state(self) -> np.ndarray:
        if self.model == "cubic":
            return np.zeros(1)  # Eq. 45 drops the constant load: W = 0 is the static state
        return np.asarray(self.rom.equilibrium().u, dtype=float)

    # -- the residual form ---------------------------------------------------------------------
    def _lift_at(self, W, W_t, t):
        """(y_b', y_b'', lift, s) at time t: the base motion's rate and acceleration, the lift f of
        Eq. 22 with its first three w1-derivatives at the gap Z - y_b(t) - w1, and the absolute tip
        rate s = p.W' + y_b' (module docstring)."""
        yb, ybd, ybdd = self.base_motion(t)
        return ybd, ybdd, self.base.lift(self.p @ W, self.nd.Z - yb), self.p @ W_t + ybd

    def residual(self, W, W_t, W_tt, t: float = 0.0):
        W, W_t, W_tt = (np.asarray(a, dtype=float) for a in (W, W_t, W_tt))
        if self.model == "cubic":
            M, C, k0, kq, kc, G, fA = self._cub
            dv = 2.0 * self._vs * self._dc * self._ac * math.cos(self.Omega * t)
            w = W[0]
            return np.array([W_tt[0] + (C * W_t[0] + (k0 + dv * G) * w + kq * w * w + kc * w**3
                                        + fA * dv) / M])
        rom, p, damp = self.base, self.p, self.nd.c
        Y1 = rom.coefficients.Y1
        ybd, ybdd, (f, f1, f2, _), s = self._lift_at(W, W_t, t)
        acc = W_tt + damp * W_t
        r = acc + Y1 * (f1 * (p @ acc + ybdd + damp * ybd) + f2 * s * s) + rom.force(W, self.voltage(t), f)
        return r + ybdd * rom.base_load if ybdd != 0.0 else r

    def residual_Omega(self, W, W_t, W_tt, t: float = 0.0):
        """dR/dOmega at fixed W, W', W'' and phase Omega t (protocol, optional): the base terms
        y_b' = -Y Omega sin(Omega t) and y_b'' = -Y Omega^2 cos(Omega t) depend on Omega beyond the
        phase (d/dOmega: y_b'/Omega and 2 y_b''/Omega); y_b itself, V(t) and the cubic model do not."""
        if self.model == "cubic" or self.nd.Y == 0.0:
            return np.zeros(self.n)
        W, W_t = np.asarray(W, dtype=float), np.asarray(W_t, dtype=float)
        rom, damp, Om = self.base, self.nd.c, self.Omega
        ybd, ybdd, (_, f1, f2, _), s = self._lift_at(W, W_t, t)
        d_ybd, d_ybdd = ybd / Om, 2.0 * ybdd / Om
        return (rom.coefficients.Y1 * (f1 * (d_ybdd + damp * d_ybd) + 2.0 * f2 * s * d_ybd)
                + d_ybdd * rom.base_load)

    def tangents(self, W, W_t, W_tt, t: float = 0.0):
        W, W_t, W_tt = (np.asarray(a, dtype=float) for a in (W, W_t, W_tt))
        if self.model == "cubic":
            M, C, k0, kq, kc, G, _ = self._cub
            dv = 2.0 * self._vs * self._dc * self._ac * math.cos(self.Omega * t)
            w = W[0]
            return (np.array([[(k0 + dv * G + 2.0 * kq * w + 3.0 * kc * w * w) / M]]),
                    np.array([[C / M]]), np.array([[1.0]]))
        rom, p, c = self.base, self.p, self.nd.c
        Y1 = rom.coefficients.Y1
        ybd, ybdd, (f, f1, f2, f3), s = self._lift_at(W, W_t, t)
        acc = W_tt + c * W_t
        V = self.voltage(t)
        dRdW, dRdf = rom.force_jacobian(W, V, f, f1)
        Y1p = np.outer(Y1, p)
        Mm = np.eye(self.n) + f1 * Y1p
        K = (f2 * (p @ acc + ybdd + c * ybd) + f3 * s * s) * Y1p + dRdW + np.outer(dRdf, f1 * p)
        return K, c * Mm + (2.0 * f2 * s) * Y1p, Mm


# -- Eq. 46 as a branch (ROM.multiple_scales_branch) ---------------------------------------------

def multiple_scales_branch(rom, Omega_range, *, printed=False, n=400):
    """Eq. 46 as a :class:`deafm.periodic.Branch`: the lower and upper solutions sigma(a) joined at
    the peak, in Omega = omega0 + sigma, clipped to ``Omega_range``; tip amplitude |phi_1(1)| a L;
    the jump points of Eq. 46 as folds."""
    from deafm.periodic.api import _check_range
    from deafm.periodic.results import Bifurcation, Branch

    from .multiple_scales import frequency_response as eq46

    lo, hi = _check_range("Omega_range", Omega_range)
    c = rom.coefficients
    fr = eq46(c.omega0, c.alpha_q, c.alpha_c, c.C_bar, c.F1, n=n, printed=printed)
    Om = np.concatenate([fr.Omega[0], fr.Omega[1][::-1]])
    a = np.concatenate([fr.a, fr.a[::-1]])
    st = np.concatenate([fr.stable[0], fr.stable[1][::-1]])
    keep = (Om >= lo) & (Om <= hi)
    if not keep.any():
        raise ValueError(f"Omega_range {Omega_range!r} misses the Eq. 46 curve "
                         f"(omega0 = {c.omega0!r}, peak at a = {fr.a.max()!r})")
    scale = abs(float(rom.p[0])) * rom.params.L
    Ok, ak = Om[keep], a[keep]

    def bracket(Oj, aj):
        """The point i of the kept curve with the jump between i and i + 1: the curve is a
        function of a on each half, so a brackets aj there; of those, the one nearest in Omega."""
        i = np.flatnonzero((np.minimum(ak[:-1], ak[1:]) <= aj) & (aj <= np.maximum(ak[:-1], ak[1:])))
        if i.size == 0:
            return int(np.argmin(np.abs(ak - aj)))
        return int(i[np.argmin(np.abs(0.5 * (Ok[i] + Ok[i + 1]) - Oj))])

    bifs = [Bifurcation("fold", float(Oj), float(aj) * scale, float(Oj), 1.0 + 0j, bracket(Oj, aj))
            for Oj, aj in fr.jumps if lo <= Oj <= hi]
    return Branch(parameter="Omega", values=Om[keep], Omega=Om[keep], amplitude=a[keep] * scale,
                  stable=st[keep], bifurcations=bifs, end_reason="range done", orbits=[],
                  info={"method": "multiple-scales", "printed": printed, "omega0": c.omega0})


# -- batched evaluation over time samples (used by the HB engine when present) --------------------

def _lift_batch(nd, w1, Z=None):
    """f and its w1-derivatives at N samples, gap Z - w1 (Z default nd.Z; an array Z - y_b(t))."""
    z = nd.law.check_gap((nd.Z if Z is None else Z) - w1, "min Z - w(1) over the samples: ")
    ie, F = 1.0 / nd.eta, nd.law._force
    return -ie * F(z, 0), ie * F(z, 1), -ie * F(z, 2), ie * F(z, 3)


def _base_batch(sys_, t):
    """(y_b, y_b', y_b'') at the samples t."""
    t = np.asarray(t, dtype=float)
    Y, Om = sys_.nd.Y, sys_.Omega
    cs, sn = np.cos(Om * t), np.sin(Om * t)
    return Y * cs, -Y * Om * sn, -Y * Om * Om * cs


def _voltage_batch(sys_, t):
    phi = sys_._dc + sys_._ac * np.cos(sys_.Omega * np.asarray(t, dtype=float))
    return sys_._vs * phi * phi


def residual_batch(sys_, W, Wt, Wtt, t):
    """R at N samples: W, Wt, Wtt (N, n), t (N,) -> (N, n) (the same equations as ROMSystem.residual)."""
    if sys_.model == "cubic":
        M, C, k0, kq, kc, G, fA = sys_._cub
        dv = 2.0 * sys_._vs * sys_._dc * sys_._ac * np.cos(sys_.Omega * np.asarray(t))
        w = W[:, 0]
        return (Wtt[:, 0] + (C * Wt[:, 0] + (k0 + dv * G) * w + kq * w * w + kc * w**3 + fA * dv) / M)[:, None]
    c, p, damp = sys_.base.coefficients, sys_.p, sys_.nd.c
    yb, ybd, ybdd = _base_batch(sys_, t)
    f, f1, f2, _ = _lift_batch(sys_.nd, W @ p, sys_.nd.Z - yb)
    V = _voltage_batch(sys_, t)
    s = Wt @ p + ybd
    acc = Wtt + damp * Wt
    R = (W @ c.Y2.T + np.outer(f, c.Y3) + np.outer(V * f, c.Y11) + np.outer(f**3, c.Y4)
         + (f * f)[:, None] * (W @ c.Y56.T) + f[:, None] * np.einsum("abc,Nb,Nc->Na", c.Y78s, W, W)
         + np.einsum("abcd,Nb,Nc,Nd->Na", c.Y9s, W, W, W) + V[:, None] * (W @ c.Y10.T))
    return (acc + np.outer(f1 * (acc @ p + ybdd + damp * ybd) + f2 * s * s, c.Y1) + R
            + np.outer(ybdd, sys_.base.base_load))


def tangents_batch(sys_, W, Wt, Wtt, t):
    """(K, C, M), each (N, n, n), at N samples (the same equations as ROMSystem.tangents)."""
    N, n = W.shape
    if sys_.model == "cubic":
        M, C, k0, kq, kc, G, _ = sys_._cub
        dv = 2.0 * sys_._vs * sys_._dc * sys_._ac * np.cos(sys_.Omega * np.asarray(t))
        w = W[:, 0]
        K = ((k0 + dv * G + 2.0 * kq * w + 3.0 * kc * w * w) / M)[:, None, None]
        return K, np.full((N, 1, 1), C / M), np.ones((N, 1, 1))
    c, p, damp = sys_.base.coefficients, sys_.p, sys_.nd.c
    yb, ybd, ybdd = _base_batch(sys_, t)
    f, f1, f2, f3 = _lift_batch(sys_.nd, W @ p, sys_.nd.Z - yb)
    V = _voltage_batch(sys_, t)
    s = Wt @ p + ybd
    acc = Wtt + damp * Wt
    Y78W = np.einsum("abc,Nc->Nab", c.Y78s, W)
    Y9WW = np.einsum("abcd,Nc,Nd->Nab", c.Y9s, W, W)
    dRdW = (c.Y2[None] + (f * f)[:, None, None] * c.Y56[None] + 2.0 * f[:, None, None] * Y78W
            + 3.0 * Y9WW + V[:, None, None] * c.Y10[None])
    dRdf = (c.Y3[None] + np.outer(V, c.Y11) + np.outer(3.0 * f * f, c.Y4)
            + 2.0 * f[:, None] * (W @ c.Y56.T) + np.einsum("Nab,Nb->Na", Y78W, W))
    Y1p = np.outer(c.Y1, p)
    Mm = np.eye(n)[None] + f1[:, None, None] * Y1p[None]
    K = ((f2 * (acc @ p + ybdd + damp * ybd) + f3 * s * s)[:, None, None] * Y1p[None] + dRdW
         + dRdf[:, :, None] * (f1[:, None] * p[None])[:, None, :])
    return K, damp * Mm + (2.0 * f2 * s)[:, None, None] * Y1p[None], Mm


def residual_Omega_batch(sys_, W, Wt, Wtt, t):
    """dR/dOmega at N samples, (N, n) (the same terms as ROMSystem.residual_Omega)."""
    N, n = W.shape
    if sys_.model == "cubic" or sys_.nd.Y == 0.0:
        return np.zeros((N, n))
    c, p, damp, Om = sys_.base.coefficients, sys_.p, sys_.nd.c, sys_.Omega
    yb, ybd, ybdd = _base_batch(sys_, t)
    _, f1, f2, _ = _lift_batch(sys_.nd, W @ p, sys_.nd.Z - yb)
    s = Wt @ p + ybd
    d_ybd, d_ybdd = ybd / Om, 2.0 * ybdd / Om
    return np.outer(f1 * (d_ybdd + damp * d_ybd) + 2.0 * f2 * s * d_ybd, c.Y1) + np.outer(d_ybdd, sys_.base.base_load)


ROMSystem.residual_batch = residual_batch
ROMSystem.tangents_batch = tangents_batch
ROMSystem.residual_Omega_batch = residual_Omega_batch


def residual_dZ_batch(sys_, W, Wt, Wtt, t):
    """dR/dZ (Z nondimensional) at N samples at fixed (W, W', W''): the full model depends on Z only
    through f(w1) of Eq. 22, a function of the gap Z - y_b(t) - w1, so each d/dZ of f, f', f'' is
    minus the next w1-derivative: dR/dZ = -[f'' (p . (W'' + c W') + y_b'' + c y_b') + f''' s^2] Y1
    - f' dR/df, s = p . W' + y_b' (the tracer's exact column for continuation in Z)."""
    if sys_.model == "cubic":
        raise ValueError("model='cubic' (Eq. 45) has Z inside its coefficients: continue the full model in Z")
    c, p, damp = sys_.base.coefficients, sys_.p, sys_.nd.c
    yb, ybd, ybdd = _base_batch(sys_, t)
    f, f1, f2, f3 = _lift_batch(sys_.nd, W @ p, sys_.nd.Z - yb)
    V = _voltage_batch(sys_, t)
    s = Wt @ p + ybd
    acc = Wtt + damp * Wt
    dRdf = (c.Y3[None] + np.outer(V, c.Y11) + np.outer(3.0 * f * f, c.Y4)
            + 2.0 * f[:, None] * (W @ c.Y56.T) + np.einsum("abc,Nb,Nc->Na", c.Y78s, W, W))
    return -np.outer(f2 * (acc @ p + ybdd + damp * ybd) + f3 * s * s, c.Y1) - f1[:, None] * dRdf


def residual_dZ(sys_, W, W_t, W_tt, t=0.0):
    """dR/dZ at one sample (:func:`residual_dZ_batch`)."""
    return residual_dZ_batch(sys_, np.atleast_2d(W), np.atleast_2d(W_t), np.atleast_2d(W_tt),
                             np.atleast_1d(float(t)))[0]


ROMSystem.residual_dZ_batch = residual_dZ_batch
ROMSystem.residual_dZ = residual_dZ
