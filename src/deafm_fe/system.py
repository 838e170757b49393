"""The semi-discrete beam: residual and exact tangents of the weak forms of Eq. 19-20 (docs/reference.md#weak-forms).

For free Hermite coefficients u (see :mod:`deafm_fe.operators`), the residual is

    R(u, u_t, u_tt, t) = M u_tt + c M u_t + f(u, t) - F(t) - Omega^2 Y cos(Omega t) b,

    f(u, t) = eta K_b u + beta2 V(t) K_V u + N(u) - F_tip(g) e_tip,   g = Z(t) - y_b(t) - w(1),
    F(t)    = int s(x, t) v dx + P(t) e_tip,   b = int v dx,

F_tip the tip-sample law of ``force_law`` (eta3 / g^2 under "vdw", Eq. 20; DMT inside a0:
:mod:`deafm.laws`, docs/reference.md#tip-sample-laws), evaluated only by
:meth:`BeamSystem.tip_terms`; y_b(t) = Y cos(Omega t) the holder motion and Omega^2 Y cos(Omega t) b
its inertial load (docs/reference.md#base-excitation; u is the deflection relative to the holder,
so c M u_t damps the relative velocity); Z(t) = Z, or a linear ramp (``Z_ramp``, set by
:func:`deafm_fe.transient.simulate`).

with, per formulation (docs/reference.md#weak-forms),

* ``"paper"`` (Eq. 19-20 as printed): K_V = int v w'',  N(u) = -beta1 int w'^2 w'' v;
  natural condition (eta1 + eta2) w'''(1) = -eta3/(Z - w(1))^2 - P(t);
* ``"variational"`` (Hamilton's principle, Eq. 12-15): K_V = -int v' w',  N(u) = (beta1/3) int w'^3 v';
  natural condition (eta1 + eta2) w'''(1) = (beta1/3) w'(1)^3 - beta2 V w'(1) - eta3/(Z - w(1))^2 - P(t).

Both have w''(1) = 0. ``load`` s(x, t) (distributed, positive towards the sample) and ``tip_load``
P(t) (a point force at x = 1, positive towards the sample) are the hooks for manufactured
solutions: for a chosen w_m(x, t) take s from the strong form Eq. 19 and P from the natural
condition above, each solved for the unknown load. The exact tangent is
df/du = eta K_b + beta2 V K_V + dN/du - dF_tip/dw1 e_tip e_tip^T (dF_tip/dw1 = 2 eta3 / g^3 under "vdw").
"""

from __future__ import annotations

import copy
import math

import numpy as np
import scipy.sparse as sp

from deafm.params import Params

from .banded import KL, KU
from .operators import Operators, make_nodes

__all__ = ["BeamSystem", "FORMULATIONS"]

FORMULATIONS = ("paper", "variational")

#: Time steps of one transient run (deafm_fe.transient) at most, the ``max_steps`` option. Generalized-alpha knows its count up
#: front, ceil(t_end / dt), and refuses a larger one before it starts (dt = 1e-12 over t_end = 1 is
#: 10^12 steps); the method of lines stops at the budget with status -1 and a message naming it.
#: Each generalized-alpha step is an output sample: the default is the command line's limit of
#: automatic output points (deafm.cli_common.MAX_AUTO_POINTS), 2 x 10^6 steps -- tens of seconds
#: in compiled blocks at 32 elements, ~200 MB of output.
MAX_STEPS = 2_000_000


def _check_callable(name, value):
    if value is not None and not callable(value):
        raise ValueError(f"{name} must be a callable or None, got {value!r}")


class BeamSystem:
    """Semi-discrete system of the DE-AFM cantilever (module docstring for the equations).

    Parameters
    ----------
    params : deafm_rom.Params
    n_elements : int, uniform mesh size (ignored when ``mesh`` is given)
    formulation : "paper" or "variational"
    mesh : node coordinates in [0, 1] (optional, graded meshes allowed)
    load : callable s(x, t) -> array like x, or None
    tip_load : callable P(t) -> float, or None
    """

    def __init__(self, params: Params, n_elements=32, formulation="paper", mesh=None, load=None,
                 tip_load=None):
        if not isinstance(params, Params):
            raise ValueError(f"params must be a deafm_rom.Params, got {type(params).__name__}")
        if formulation not in FORMULATIONS:
            raise ValueError(f"formulation must be one of {FORMULATIONS}, got {formulation!r}")
        _check_callable("load", load)
        _check_callable("tip_load", tip_load)
        self.formulation = formulation
        self.ops = Operators(make_nodes(n_elements, mesh))
        self.load = load
        self.tip_load = tip_load
        self.n = self.ops.n
        self.tip = self.ops.tip
        self.layout = self.ops.layout
        self.M = self.ops.M
        self.M_band = self.ops.M_band
        self._tip_band = (KL + KU, self.tip)  # position of the (tip, tip) entry in band storage
        # int v dx over the free Hermite functions: the shape of the uniform inertial base load
        self.base_vector = self.ops.load_vector(np.ones_like(self.ops.xq))
        self.Z_ramp = None  # (Z_start, Z_end, t_end) nondimensional, set by transient.simulate
        self._set_params(params)

    def _set_params(self, params: Params) -> None:
        self.params = params
        self.nd = nd = params.nondim
        self.eta, self.beta1, self.beta2, self.eta3, self.Z, self.c = (
            nd.eta, nd.beta1, nd.beta2, nd.eta3, nd.Z, nd.c)
        ops = self.ops
        self.K_bend = (self.eta * ops.Kb).tocsr()
        self.K_bend_abs = abs(self.K_bend)
        self.K_volt = (self.beta2 * ops.KV[self.formulation]).tocsr()  # times V(t)
        self.K_bend_band = self.eta * ops.Kb_band
        self.K_volt_band = self.beta2 * ops.KV_band[self.formulation]
        self._steady_V = float(nd.voltage(0.0)) if nd.steady_voltage else None
        self._lin_cache = None
        self.Y, self.Omega = float(nd.Y), float(nd.Omega)
        self.law = nd.law
        self.singular = self.law.singular
        self.a0 = float(nd.a0)
        #: a tip force acts (:attr:`deafm.laws.TipLaw.active`)
        self.has_tip = self.law.active
        #: part of the tip force depends on the gap rate (:attr:`deafm.laws.TipLaw.dissipative`)
        self.dissipative = self.has_tip and self.law.dissipative
        #: runs stop at a contact distance (:attr:`deafm.laws.TipLaw.contact_event`): the sample is
        #: there even when the law exerts no force (H = 0 under "vdw")
        self.contact_event = self.law.contact_event
        if len(self.law.kinks) > 1:
            raise ValueError(f"force_law={self.law.name!r} has {len(self.law.kinks)} kinks; the FE's time "
                             "stepping splits steps at one kink only")
        #: the kink gap the time stepping splits steps at (None for a smooth law)
        self.kink = float(self.law.kinks[0]) if self.law.kinks else None
        #: the base load Omega^2 Y cos(Omega t) is not identically zero
        self.has_base = self.Y != 0.0 and self.Omega != 0.0

    def with_params(self, params: Params) -> "BeamSystem":
        """The same mesh, formulation and load hooks with other parameters (no reassembly)."""
        if not isinstance(params, Params):
            raise ValueError(f"params must be a deafm_rom.Params, got {type(params).__name__}")
        other = copy.copy(self)
        other._set_params(params)
        return other

    # -- pieces -------------------------------------------------------------------------------
    def voltage(self, t: float) -> float:
        """V(t) of Eq. 40 (nondimensional)."""
        return self._steady_V if self._steady_V is not None else float(self.nd.voltage(t))

    def tip_value(self, u: np.ndarray) -> float:
        return float(u[self.tip])

    def base(self, t: float = 0.0) -> float:
        """y_b(t) / L = Y cos(Omega t), the holder displacement (docs/reference.md#base-excitation)."""
        return self.Y * math.cos(self.Omega * t) if self.Y != 0.0 else 0.0

    def base_rate(self, t: float = 0.0) -> float:
        """d y_b / dt (nondimensional) = -Omega Y sin(Omega t)."""
        return -self.Omega * self.Y * math.sin(self.Omega * t) if self.Y != 0.0 else 0.0

    def separation(self, t: float = 0.0) -> float:
        """Z(t): the parameter Z, or the linear approach/retract ramp of ``Z_ramp`` (nondimensional)."""
        if self.Z_ramp is None:
            return self.Z
        z0, z1, te = self.Z_ramp
        return z0 + (z1 - z0) * (t / te)

    def separation_rate(self) -> float:
        """dZ/dt of the ramp (0 without one)."""
        if self.Z_ramp is None:
            return 0.0
        z0, z1, te = self.Z_ramp
        return (z1 - z0) / te

    def base_force(self, t: float = 0.0) -> np.ndarray:
        """The inertial base load int s v dx with s = -y_b'' = Omega^2 Y cos(Omega t) (uniform in x;
        docs/reference.md#base-excitation): the precomputed int v dx times that scalar."""
        return (self.Omega * self.Omega * self.base(t)) * self.base_vector

    def tip_gap(self, u: np.ndarray, t: float = 0.0, Z: float | None = None) -> float:
        """Gap g = Z - y_b(t) - w(1) (Eq. 10 with a moving holder; ``Z`` overrides Z(t)), no check."""
        return (self.separation(t) if Z is None else Z) - self.base(t) - float(u[self.tip])

    def tip_terms(self, u: np.ndarray, t: float = 0.0, Z: float | None = None):
        """(g, F, dF/dw1) of the tip-sample law at the state u and time t (Eq. 9, 20; ``force_law``):
        g = Z - y_b(t) - w(1), F = F(g) towards the sample (``nd.law``, :mod:`deafm.laws`), and
        dF/dw1 = -F'(g) (2 eta3 / g^3 under "vdw"). The only place the FE evaluates the tip force.
        ValueError at g <= 0 under a singular law; (g, 0, 0) without a tip force.
        """
        g = self.tip_gap(u, t, Z)
        if self.singular:
            if not g > 0:
                raise ValueError(
                    f"tip-sample gap must be > 0 (tip deflection w(1) = {float(u[self.tip])!r}, holder "
                    f"y_b = {self.base(t)!r}, Z = {(self.separation(t) if Z is None else Z)!r}: gap {g!r}); "
                    f"the {self.law.name!r} law is singular at contact")
        elif not math.isfinite(g):
            raise ValueError(f"tip-sample gap must be finite, got {g!r}")
        if not self.has_tip:
            return g, 0.0, 0.0
        F, F1 = self.law.scalar(g)[:2]
        return g, F, -F1

    def tip_rate_terms(self, u: np.ndarray, v: np.ndarray, t: float = 0.0):
        """(Fv, dFv/dw1, dFv/dv1) of a dissipative law: the gap-rate part of the tip force at the
        state (u, v = u_t) and time t, with g = Z(t) - y_b(t) - w(1) and dg/dt = Z' - y_b' - v(1);
        dFv/dw1 = -dFv/dg, dFv/dv1 = -dFv/d(dg/dt) (:meth:`deafm.laws.TipLaw.rate_scalar`).
        (0, 0, 0) for a conservative law."""
        if not self.dissipative:
            return 0.0, 0.0, 0.0
        g = self.tip_gap(u, t)
        gdot = self.separation_rate() - self.base_rate(t) - float(v[self.tip])
        Fv, dg, dgd = self.law.rate_scalar(g, gdot)
        return Fv, -dg, -dgd

    def tip_energy(self, u: np.ndarray, t: float = 0.0) -> float:
        """U(g) of the tip-sample law at the gap of :meth:`tip_terms` (``nd.law.potential``)."""
        if not self.has_tip:
            return 0.0
        g = self.tip_terms(u, t)[0]
        return float(self.law.potential(g))

    def gap(self, u: np.ndarray, t: float = 0.0, Z: float | None = None) -> float:
        """Nondimensional gap Z - y_b(t) - w(1) (``Z`` overrides Z(t)); ValueError at or past contact
        only under the singular "vdw" law."""
        if Z is None and not isinstance(t, (int, float, np.integer, np.floating)):
            raise ValueError(f"t must be a number (time), got {t!r}")
        return self.tip_terms(u, float(t), Z)[0] if self.singular else self.tip_gap(u, float(t), Z)

    def linear_band(self, V: float) -> np.ndarray:
        """Band array of eta K_b + beta2 V K_V (cached for the last V; do not modify)."""
        if self._lin_cache is None or self._lin_cache[0] != V:
            ab = self.K_bend_band + V * self.K_volt_band if V != 0.0 else self.K_bend_band
            self._lin_cache = (V, ab)
        return self._lin_cache[1]

    def element_forces(self, ue: np.ndarray, V: float, tangent: bool = False, cache: dict | None = None):
        """Element force vectors of bending + voltage + stretching, (n_el, 4), and (if ``tangent``)
        the element tangents of the stretching term alone (n_el, 4, 4) (None without stretching).

        ``ue``: element coefficients, ``ops.local(u)``. The tip force is not included. A ``cache``
        dict receives w', w'' at the points so that :meth:`element_tangent` can reuse them.
        """
        ops = self.ops
        us = ue * ops.sa
        h = ops.h
        fe = (self.eta / h**3)[:, None] * (us @ ops.Kb_ref_T)
        if V != 0.0:
            fe += (self.beta2 * V / h)[:, None] * (us @ ops.KV_ref_T[self.formulation])
        fe *= ops.sa
        if self.beta1 == 0.0:
            return fe, None
        w1 = ops.fields(ue, 1)
        if self.formulation == "paper":
            w2 = ops.fields(ue, 2)
            fe -= ops.element_vectors(self.beta1 * w1 * w1 * w2, 0)
        else:
            w2 = None
            fe += ops.element_vectors((self.beta1 / 3.0) * w1**3, 1)
        if cache is not None:
            cache["w1"], cache["w2"] = w1, w2
        return fe, (self.element_tangent(ue, {"w1": w1, "w2": w2}) if tangent else None)

    def force_scale(self, ue: np.ndarray, V: float) -> float:
        """Upper bound of |K_e| |u_e| (linear part) over the element entries: the size of the
        summands of the force, hence of its round-off (row sums times the element's largest |u|)."""
        ops = self.ops
        umax = np.max(np.abs(ue) * ops.sa, axis=1)
        b = (self.eta * ops.absrow["Kb"]) / ops.h**3
        if V != 0.0:
            b = b + (self.beta2 * abs(V) * ops.absrow[self.formulation]) / ops.h
        return float(np.max(b * umax * np.max(ops.sa, axis=1)))

    def element_tangent(self, ue: np.ndarray, cache: dict | None = None):
        """Element tangents (n_el, 4, 4) of the stretching term at ``ue`` (None without stretching)."""
        if self.beta1 == 0.0:
            return None
        ops = self.ops
        w1 = cache["w1"] if cache else ops.fields(ue, 1)
        if self.formulation == "paper":
            # d/du of -beta1 int w'^2 w'' v: -beta1 int (2 w' w'' du' + w'^2 du'') v
            w2 = cache["w2"] if cache else ops.fields(ue, 2)
            return ops.element_matrices_sum([(-2.0 * self.beta1 * w1 * w2, 0, 1),
                                             (-self.beta1 * w1 * w1, 0, 2)])
        # d/du of (beta1/3) int w'^3 v': beta1 int w'^2 du' v'
        return ops.element_matrices(self.beta1 * w1 * w1, 1, 1)

    def internal_force(self, u: np.ndarray, t: float = 0.0, Z: float | None = None) -> np.ndarray:
        """f(u, t): bending + voltage + stretching + van der Waals tip force (module docstring)."""
        u = np.asarray(u, dtype=float)
        fe, _ = self.element_forces(self.ops.local(u), self.voltage(t), tangent=False)
        f = self.ops.scatter_vector(fe)
        if self.has_tip:
            f[self.tip] -= self.tip_terms(u, t, Z)[1]
        return f

    def force_and_tangent_band(self, u: np.ndarray, t: float = 0.0, Z: float | None = None):
        """(f(u, t), df/du in band storage) -- the exact tangent, for Newton.

        ``Z`` (nondimensional) overrides the tip-sample separation, for continuation in Z.
        """
        u = np.asarray(u, dtype=float)
        V = self.voltage(t)
        fe, Ke = self.element_forces(self.ops.local(u), V, tangent=True)
        f = self.ops.scatter_vector(fe)
        ab = self.linear_band(V)
        ab = ab + self.layout.from_elements(Ke) if Ke is not None else ab.copy()
        if self.has_tip:
            _, F, dF = self.tip_terms(u, t, Z)
            f[self.tip] -= F
            ab[self._tip_band] -= dF
        return f, ab

    def stiffness_tangent(self, u: np.ndarray, t: float = 0.0, fmt: str = "csc"):
        """Exact df/du as scipy.sparse ("csc"), dense ("dense") or band array ("band")."""
        _, ab = self.force_and_tangent_band(u, t)
        if fmt == "band":
            return ab
        if fmt == "dense":
            return self.layout.to_dense(ab)
        if fmt == "csc":
            return self.layout.to_sparse(ab)
        raise ValueError(f"fmt must be 'csc', 'dense' or 'band', got {fmt!r}")

    def external_force(self, t: float = 0.0) -> np.ndarray:
        """F(t) = int s(x, t) v dx + P(t) e_tip (zero without hooks)."""
        F = np.zeros(self.n)
        if self.load is not None:
            ops = self.ops
            s = np.broadcast_to(np.asarray(self.load(ops.xq, t), dtype=float), ops.xq.shape)
            F += ops.load_vector(s)
        if self.tip_load is not None:
            F[self.tip] += float(self.tip_load(t))
        return F

    @property
    def has_loads(self) -> bool:
        return self.load is not None or self.tip_load is not None

    @property
    def has_applied(self) -> bool:
        """Hooks or a base load: F(t) + the base load is not identically zero."""
        return self.has_loads or self.has_base

    def applied_force(self, t: float = 0.0) -> np.ndarray:
        """F(t) of the hooks plus the inertial base load (:meth:`base_force`)."""
        F = self.external_force(t) if self.has_loads else np.zeros(self.n)
        if self.has_base:
            F += self.base_force(t)
        return F

    def static_residual(self, u: np.ndarray, t: float = 0.0) -> np.ndarray:
        """f(u, t) - F(t) - base load: the residual of an equilibrium at time t."""
        r = self.internal_force(u, t)
        if self.has_applied:
            r -= self.applied_force(t)
        return r

    # -- the semi-discrete system, public form --------------------------------------------------
    def residual(self, u, u_t, u_tt, t: float = 0.0) -> np.ndarray:
        """R(u, u_t, u_tt, t) = M u_tt + c M u_t + f(u, t) - F(t)."""
        r = self.M @ (np.asarray(u_tt, dtype=float) + self.c * np.asarray(u_t, dtype=float))
        r += self.static_residual(u, t)
        if self.dissipative:
            r[self.tip] -= self.tip_rate_terms(u, u_t, t)[0]
        return r

    def tangents(self, u, u_t=None, u_tt=None, t: float = 0.0):
        """Exact (dR/du, dR/du_t, dR/du_tt) = (df/du, c M, M) as scipy.sparse matrices (plus the
        tip entries -dFv/dw1, -dFv/dv1 of a dissipative law)."""
        K, C = self.stiffness_tangent(u, t), (self.c * self.M).tocsc()
        if self.dissipative:
            _, dw, dv = self.tip_rate_terms(u, u_t, t)
            e = sp.csc_matrix(([1.0], ([self.tip], [self.tip])), shape=K.shape)
            K, C = K - dw * e, C - dv * e
        return K, C, self.M.tocsc()

    # -- the same at N states at once (the periodic engine's samples) -----------------------------
    def _batch_terms(self, U, t, tangent: bool):
        """Element force vectors (N, ne, 4) of bending + voltage + stretching at the N states U
        (N, n) and times t (N,), the stretching tangents (N, ne, 4, 4) or None, the voltages (N,)
        and the tip terms (g, F, dF/dw1), each (N,): :meth:`element_forces` and :meth:`tip_terms`
        with a leading sample axis (the same formulas, summed in numpy's order)."""
        ops = self.ops
        N = len(t)
        padded = np.zeros((N, self.n + 2))
        padded[:, 2:] = U
        ue = padded[:, ops._gidx]  # (N, ne, 4)
        us = ue * ops.sa
        h = ops.h
        V = np.full(N, self._steady_V) if self._steady_V is not None else np.asarray(self.nd.voltage(t), dtype=float)
        fe = (self.eta / h**3)[:, None] * (us @ ops.Kb_ref_T)
        if np.any(V != 0.0):
            fe += (self.beta2 * V)[:, None, None] / h[:, None] * (us @ ops.KV_ref_T[self.formulation])
        fe *= ops.sa
        Ke = None
        if self.beta1 != 0.0:
            w1 = ops.fields(ue, 1)
            if self.formulation == "paper":
                w2 = ops.fields(ue, 2)
                fe -= ops.element_vectors(self.beta1 * w1 * w1 * w2, 0)
                terms = [(-2.0 * self.beta1 * w1 * w2, 0, 1), (-self.beta1 * w1 * w1, 0, 2)]
            else:
                fe += ops.element_vectors((self.beta1 / 3.0) * w1**3, 1)
                terms = [(self.beta1 * w1 * w1, 1, 1)]
            if tangent:
                Ke = sum((X * ops._pair_weights(k, l)) @ ops.pair_table(k, l) for X, k, l in terms)
                Ke = (Ke * ops._ss).reshape(N, -1, 4, 4)
        g = F = dF = np.zeros(N)
        if self.has_tip:
            yb = self.Y * np.cos(self.Omega * t) if self.Y != 0.0 else 0.0
            Zt = self.Z if self.Z_ramp is None else self.Z_ramp[0] + (self.Z_ramp[1] - self.Z_ramp[0]) * (t / self.Z_ramp[2])
            g = Zt - yb - U[:, self.tip]
            if self.singular and not np.all(g > 0):
                j = int(np.argmin(g))
                raise ValueError(f"tip-sample gap must be > 0 (at sample {j}: tip deflection w(1) = "
                                 f"{float(U[j, self.tip])!r}, gap {float(g[j])!r}); the {self.law.name!r} law "
                                 "is singular at contact")
            F = np.asarray(self.law.force(g, 0), dtype=float) * np.ones(N)
            dF = -np.asarray(self.law.force(g, 1), dtype=float) * np.ones(N)
        return fe, Ke, V, (g, F, dF)

    def residual_batch(self, U, Ut, Utt, t) -> np.ndarray:
        """:meth:`residual` at N states at once: U, Ut, Utt (N, n), t (N,) -> (N, n); equal to the
        state-by-state values to round-off."""
        U, Ut, Utt = (np.asarray(X, dtype=float) for X in (U, Ut, Utt))
        t = np.asarray(t, dtype=float)
        fe, _, _, (g, F, _) = self._batch_terms(U, t, tangent=False)
        N, n = len(t), self.n
        R = np.zeros((N, n + 2))  # padded DOFs [clamp w, clamp w', u]: element e at 2e .. 2e + 3
        R[:, :n] = fe[:, :, :2].reshape(N, n)
        R[:, 2:] += fe[:, :, 2:].reshape(N, n)
        R = R[:, 2:]
        R += (self.M @ (Utt + self.c * Ut).T).T
        if self.has_tip:
            R[:, self.tip] -= F
        if self.dissipative:
            R[:, self.tip] -= self.tip_rate_batch(U, Ut, t)[0]
        if self.has_loads:
            R -= np.array([self.external_force(tj) for tj in t])
        if self.has_base:
            R -= (self.Omega * self.Omega * self.Y * np.cos(self.Omega * t))[:, None] * self.base_vector
        return R

    def tip_rate_batch(self, U, Ut, t):
        """(Fv, dFv/dw1, dFv/dv1), each (N,), of :meth:`tip_rate_terms` at N states at once."""
        t = np.asarray(t, dtype=float)
        yb = self.Y * np.cos(self.Omega * t) if self.Y != 0.0 else 0.0
        ybd = -self.Omega * self.Y * np.sin(self.Omega * t) if self.Y != 0.0 else 0.0
        Zt = self.Z if self.Z_ramp is None else self.Z_ramp[0] + self.separation_rate() * t
        g = Zt - yb - np.asarray(U, dtype=float)[:, self.tip]
        gdot = self.separation_rate() - ybd - np.asarray(Ut, dtype=float)[:, self.tip]
        Fv, dg, dgd = self.law.rate_force(g, gdot)
        return Fv, -dg, -dgd

    def stiffness_tangent_batch(self, U, t) -> np.ndarray:
        """Dense df/du (:meth:`stiffness_tangent`) at N states at once: (N, n, n)."""
        U = np.asarray(U, dtype=float)
        t = np.asarray(t, dtype=float)
        _, Ke, V, (_, _, dF) = self._batch_terms(U, t, tangent=True)
        N, n = len(t), self.n
        dense = getattr(self, "_dense_lin", None)
        if dense is None:
            dense = self._dense_lin = (self.layout.to_dense(self.K_bend_band), self.layout.to_dense(self.K_volt_band))
        K = np.broadcast_to(dense[0], (N, n, n)).copy()
        if np.any(V != 0.0):
            K += V[:, None, None] * dense[1]
        if Ke is not None:
            # scatter-add the element matrices: even and odd elements each touch disjoint DOFs
            idx = self.ops._gidx  # into the padded DOFs [clamp w, clamp w', u]
            Kp = np.zeros((N, n + 2, n + 2))
            for par in (0, 1):
                sel = idx[par::2]
                Kp[:, sel[:, :, None], sel[:, None, :]] += Ke[:, par::2]
            K += Kp[:, 2:, 2:]
        if self.has_tip:
            K[:, self.tip, self.tip] -= dF  # f[tip] -= F(g): df/dw1 = -dF/dw1 (tip_terms)
        return K

    # -- fields ---------------------------------------------------------------------------------
    def field(self, u, x, k: int = 0) -> np.ndarray:
        """k-th x-derivative of w at points x (k = 0, 1, 2)."""
        return self.ops.evaluate(np.asarray(u, dtype=float), x, k)

    @property
    def nodes(self) -> np.ndarray:
        return self.ops.nodes
