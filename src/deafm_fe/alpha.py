"""One generalized-alpha step of M u_tt + c M u_t + f(u, t) = F(t) (Eq. 19-20, 40) with exact Newton.

Chung & Hulbert (1993), J. Appl. Mech. 60:371: spectral radius at infinity rho_inf in [0, 1],
alpha_m = (2 rho_inf - 1)/(rho_inf + 1), alpha_f = rho_inf/(rho_inf + 1),
gamma = 1/2 - alpha_m + alpha_f, beta = (1 - alpha_m + alpha_f)^2 / 4, and the balance

    M a_{n+1-alpha_m} + c M v_{n+1-alpha_f} + f(u_{n+1-alpha_f}, t_{n+1-alpha_f}) = F(t_{n+1-alpha_f}),

solved for u_{n+1}. With a_{n+1} = c1 u_{n+1} + base and v_{n+1} = vbase + dt gamma a_{n+1}
(Newmark) the residual is

    R(u_{n+1}) = J_lin u_{n+1} + b + N(u_mid) - F(g_mid) e_tip,   g_mid = Z(t_mid) - y_b(t_mid) - w_mid(1),

J_lin = [(1 - alpha_m) c1 + c gamma (1 - alpha_f)/(beta dt)] M + (1 - alpha_f)(eta K_b + beta2 V K_V)
(constant while dt and V are), b fixed within the step (it carries the hooks and the inertial base
load at t_mid = t_{n+1-alpha_f}), N the stretching term (:mod:`deafm_fe.kernels`), F the tip-sample
law (:meth:`BeamSystem.tip_terms`; eta3 / g^2 under "vdw"), all at the step's mid time.
The exact tangent is J_lin + (1 - alpha_f)(dN/du - dF/dw1 e_tip e_tip^T), a band matrix
(kl = ku = 3) factorised by LAPACK ``dgbsv`` in place.

:meth:`GeneralizedAlpha.step` is the fast path: one compiled call (:mod:`deafm_fe.compiled`, numba)
where numba is installed and covers the system, else the numpy fast path (band matrix-vector products
by BLAS ``dgbmv``, fused kernels, preallocated Fortran-ordered band buffers; ``ga.compiled = False``
selects it); :meth:`GeneralizedAlpha.step_reference` is the same step written with the element
routines of :class:`~deafm_fe.system.BeamSystem`, for reading and for the tests, which check that
every path gives the same iterates to round-off.

Newton details shared by both:

* predictor u + dt v (unchanged velocity, see ``_PREDICTOR_NOTE``);
* guard: an increment that would shrink the mid-step gap by more than 75 % is scaled back to that
  (fraction-to-the-boundary rule); near the root increments are small and the guard is inactive,
  so the iteration is exact Newton with quadratic convergence (tests/fe);
* convergence: ||R||_inf <= newton_tol * (physical size of the balance at the predictor) + the
  round-off floor 64 eps (|J_lin| |u_{n+1}|)_inf, or an increment below newton_tol |u|_inf.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import blas, lapack

from deafm.threads import single_threaded_call
from deafm.errors import SolverError
from deafm import validate

from . import compiled
from .banded import KL, KU, BandMatVec
from .kernels import StretchKernel

__all__ = ["GeneralizedAlpha", "NewtonFailure", "NonFiniteForce"]

_EPS = np.finfo(float).eps
# A Newton increment (or the predictor) may shrink the mid-step gap by at most this fraction of
# itself: the van der Waals force eta3/gap^2 is singular at the sample, and its linearisation far
# from the root sends full Newton steps past it.
_GAP_SHRINK = 0.75
_PREDICTOR_NOTE = """Not the unchanged-acceleration predictor u + dt v + dt^2 a / 2: with rho_inf near 1
the accelerations a_n keep the undamped, unresolved high modes (e.g. of an initial shape that is not
in discrete balance), and extrapolating them puts the first iterate far out in the stiff stretching
term (beta1 ~ 3e7): measured on the MMS problem, 4 Newton iterations per step and spurious roots at
the sample, against 2 and none with u + dt v."""


class NewtonFailure(SolverError):
    """Newton did not converge in a generalized-alpha step (the caller may cut the step)."""


class NonFiniteForce(NewtonFailure):
    """The balance is not finite at the start of a step (a load hook or the state gave NaN/inf):
    no step size can cure it."""


def keep_gap(d, dgap, gap):
    """Scale the increment ``d`` (which lowers the gap by ``dgap``) so the gap keeps at least
    1 - _GAP_SHRINK of ``gap``; ``d`` unchanged if it does already."""
    if dgap > _GAP_SHRINK * gap:
        return d * (_GAP_SHRINK * gap / dgap)
    return d


def _band_T(ab):
    """Transposed (n, 10) C copy of a (10, n) band array: its ``.T`` is Fortran-ordered."""
    return np.ascontiguousarray(np.asarray(ab).T)


class GeneralizedAlpha:
    """One-step generalized-alpha integrator on a :class:`~deafm_fe.system.BeamSystem` (module
    docstring). ``step(t, u, v, a, dt)`` returns (u, v, a, newton_iterations)."""

    def __init__(self, system, rho_inf: float = 1.0, newton_tol: float = 1e-10, max_newton: int = 25):
        validate.number("rho_inf", rho_inf, "in [0, 1]", lo=0.0, hi=1.0)
        validate.positive("newton_tol", newton_tol, "> 0")
        if int(max_newton) != max_newton or max_newton < 0:
            raise ValueError(f"max_newton must be an integer >= 0, got {max_newton!r}")
        self.s = s = system
        r = float(rho_inf)
        self.am = (2.0 * r - 1.0) / (r + 1.0)
        self.af = r / (r + 1.0)
        self.gamma = 0.5 - self.am + self.af
        self.beta = 0.25 * (1.0 - self.am + self.af) ** 2
        self.newton_tol = float(newton_tol)
        self.max_newton = int(max_newton)
        self.newton_history = []
        self.last_residuals = []  # ||R||_inf per Newton iteration of the last step (for tests)
        self._key = None
        self._kernel = None
        self._numpy_ready = False  # the numpy path's band copies and kernel, built on its first step
        #: run :meth:`step` as one compiled call (:mod:`deafm_fe.compiled`) when numba is present
        #: and covers the system; False selects the numpy fast path (tests compare both)
        self.compiled = compiled.supports(s)
        self._cw = None

    def _setup_numpy(self):
        """Band copies, products and the stretching kernel of the numpy fast path (once)."""
        s = self.s
        lay = s.layout
        self._M_T, self._Kb_T, self._Kv_T = (_band_T(x) for x in (s.M_band, s.K_bend_band, s.K_volt_band))
        self._Mmv, self._Kbmv, self._Kvmv = (BandMatVec(x, lay) for x in (self._M_T, self._Kb_T, self._Kv_T))
        self._kernel = StretchKernel(s, 1.0 - self.af) if s.beta1 != 0.0 else None
        self._J_T = np.empty_like(self._M_T)  # work array of the effective matrix (dgbsv in place)
        self._tip_T = (s.tip, KL + KU)  # (tip, tip) entry in the transposed band
        self._numpy_ready = True

    def _coefficients(self, dt, V):
        """J_lin, K_lin and |J_lin| for this dt and V (cached while neither changes)."""
        if self._key == (dt, V):
            return
        s, b, g, af = self.s, self.beta, self.gamma, self.af
        self._key = (dt, V)
        cj = (1.0 - self.am) / (b * dt * dt) + s.c * g * (1.0 - af) / (b * dt)
        K = self._Kb_T + V * self._Kv_T if V != 0.0 else self._Kb_T
        J = cj * self._M_T
        J += (1.0 - af) * K
        self._Jlin_T, self._K_T = J, K
        # b's u-part: -mc c1 M + af K_lin, one product instead of two
        mc = (1.0 - self.am) + (s.c * (1.0 - af)) * dt * g
        Bu = (-mc / (b * dt * dt)) * self._M_T
        Bu += af * K
        self._Bu_T = Bu
        self._Bumv = BandMatVec(Bu, s.layout)
        self._Jmv = BandMatVec(J, s.layout)
        self._Kmv = BandMatVec(K, s.layout)
        self._Jabs_mv = BandMatVec(np.abs(J), s.layout)

    def step(self, t, u, v, a, dt):
        """Advance (u, v, a) from t by dt; returns (u, v, a, Newton iterations)."""
        if self.compiled:  # no BLAS inside: no thread limits to set (~10 us at the top level)
            return self._step_compiled(t, u, v, a, dt)
        return self._step_numpy(t, u, v, a, dt)

    def _compiled_work(self):
        """Constant arrays and work space of :func:`deafm_fe.compiled.ga_step` (built once)."""
        s, ops, n = self.s, self.s.ops, self.s.n
        par = np.array([self.am, self.af, self.gamma, self.beta, s.c, 0.0, s.eta3, s.Z, s.beta1,
                        self.newton_tol, _GAP_SHRINK, s.eta, 0.0])
        ipar = np.array([s.tip, self.max_newton, s.formulation == "paper", s.has_loads, s.beta1 != 0.0],
                        dtype=np.int64)
        key = ("compiled", s.formulation)
        if key not in ops._P:  # mesh constants, kept on the operators
            W = np.ascontiguousarray(np.stack([ops.M_ref_T.T, ops.Kb_ref_T.T, ops.KV_ref_T[s.formulation].T]))
            ops._P[key] = (compiled.tables(ops, s.formulation), W, np.ascontiguousarray(ops.wq),
                           np.ascontiguousarray(ops.h))
        T, W, wq, h = ops._P[key]
        return dict(par=par, ipar=ipar, T=T, W=W, wq=wq, h=h, work=np.empty((4, n)), J=np.empty((n, 2 * KL + KU + 1)),
                    piv=np.empty(n, dtype=np.int64), res=np.empty(self.max_newton + 1), zero=np.zeros(n))

    def _step_compiled(self, t, u, v, a, dt):
        """The step as one compiled call: the algorithm of :meth:`_step_numpy`, the linear part
        element by element (no band products; the floor from the element summands)."""
        s = self.s
        w = self._cw
        if w is None:
            w = self._cw = self._compiled_work()
        tm = t + (1.0 - self.af) * dt
        F = s.external_force(tm) if s.has_loads else w["zero"]
        par = w["par"]
        par[5] = dt
        par[12] = s.beta2 * s.voltage(tm)
        n = s.n
        u1, v1, a1 = np.empty(n), np.empty(n), np.empty(n)
        args = (u, v, a, F, w["h"], w["T"], w["wq"], w["W"], par, w["ipar"], u1, v1, a1, w["work"], w["J"],
                w["piv"], w["res"])
        if compiled.loaded(compiled.ga_step):
            status, it, nres, rn, tol = compiled.ga_step(*args)
        else:  # the first call loads the kernels: SIGINT is held back meanwhile (compiled.first_call)
            status, it, nres, rn, tol = compiled.first_call(compiled.ga_step, *args)
        self.last_residuals = w["res"][:nres].tolist()
        if status:
            if status == 1:
                raise NonFiniteForce(f"non-finite state or load at t = {t!r} (load hooks at t = {tm!r})")
            if status == 2:
                raise NewtonFailure(f"Newton iterate at the sample (mid-step gap {rn!r})")
            if status == 3:
                raise NewtonFailure(f"singular effective matrix (banded LU: zero pivot {int(rn)})")
            if status == 4:
                raise NewtonFailure("Newton increment is not finite")
            raise NewtonFailure(f"Newton did not converge in {self.max_newton} iterations "
                                f"(||R||_inf = {rn:.3e}, tolerance {tol:.3e})")
        self.newton_history.append(it)
        return u1, v1, a1, it

    def run_compiled(self, u, v, a, k0, k1, dt, t_end, bV, gc, p1, keep=False):
        """Steps k0 .. k1 - 1 of a fixed-step run (t_k = min(k dt, t_end)) from (u, v, a) at t_k0,
        in one compiled call (:func:`deafm_fe.compiled.ga_run`): the steps :meth:`step` takes, for a
        system with no load hooks, stopping before a step that fails or ends within ``gc`` of the
        sample and after one that diverges. ``bV``: beta2 V(t_mid) per step, or one value (steady).

        Returns (reason, m, (u, v, a), rec, states): ga_run's reason and accepted step count, the
        state after them, rec (m, 5) = (t, w(1), p1 . u, p1 . v, w_t(1)) per accepted step, and
        states (m, 2, n) = (u, v) per accepted step if ``keep`` (else None)."""
        if not (self.compiled and not self.s.has_loads):
            raise ValueError("run_compiled needs the compiled step (numba, compiled.supports) and no load hooks")
        w = self._cw
        if w is None:
            w = self._cw = self._compiled_work()
        n, count = self.s.n, k1 - k0
        S = np.empty((2, 3, n))
        S[0, 0], S[0, 1], S[0, 2] = u, v, a
        rec = np.empty((count, 5))
        its = np.zeros(count, dtype=np.int64)
        states = np.empty((count if keep else 1, 2, n))
        bV = np.ascontiguousarray(bV, dtype=float).reshape(-1)
        args = (S, k0, k1, float(dt), float(t_end), bV, w["zero"], w["h"], w["T"], w["wq"], w["W"], w["par"],
                w["ipar"], w["work"], w["J"], w["piv"], w["res"], float(gc),
                np.ascontiguousarray(p1, dtype=float), rec, its, bool(keep), states)
        if compiled.loaded(compiled.ga_run):
            reason, m, slot = compiled.ga_run(*args)
        else:
            reason, m, slot = compiled.first_call(compiled.ga_run, *args)
        self.newton_history.extend(its[:m].tolist())
        out = S[slot]
        return reason, m, (out[0].copy(), out[1].copy(), out[2].copy()), rec[:m], states[:m] if keep else None

    @single_threaded_call  # banded BLAS/LAPACK of this size lose to threads (deafm.threads)
    def _step_numpy(self, t, u, v, a, dt):
        """The fast step in numpy/BLAS calls (module docstring)."""
        if not self._numpy_ready:
            self._setup_numpy()
        bvec, F, c1, c2 = self._rhs(t, u, v, a, dt)
        w, u1, umid = self._predictor(u, v, dt)
        af, eta3, kern = self.af, self.s.eta3, self._kernel
        res = self.last_residuals = []
        phys = 0.0
        floor = None
        rn = np.inf
        for it in range(self.max_newton + 1):
            r, gap = self._residual(u1, umid, bvec)
            if it == 0:
                phys = self._physical_size(umid, F, gap)
            rn = abs(r[blas.idamax(r)])  # idamax skips NaN: b is checked finite, du below
            res.append(rn)
            if rn <= self.newton_tol * phys:
                return self._finish(u, v, a, w, u1, dt, c1, c2, it)
            if it:
                # round-off floor, only after a Newton correction: a predictor whose residual is
                # below it may still be O(dt^2 a) off (the floor bounds the residual, not the error)
                if floor is None:
                    ja = self._Jabs_mv(np.abs(u1))
                    floor = 64.0 * _EPS * ja[blas.idamax(ja)]
                if rn <= self.newton_tol * phys + floor:
                    return self._finish(u, v, a, w, u1, dt, c1, c2, it)
            if it == self.max_newton:
                break
            du, damped = self._increment(r, gap)
            blas.daxpy(du, u1, a=-1.0)
            blas.daxpy(du, umid, a=-(1.0 - af))
            if not damped and abs(du[blas.idamax(du)]) <= self.newton_tol * abs(u1[blas.idamax(u1)]):
                # converged by the increment: the residual left is O(|du|^2)
                return self._finish(u, v, a, w, u1, dt, c1, c2, it + 1)
        raise NewtonFailure(f"Newton did not converge in {self.max_newton} iterations "
                            f"(||R||_inf = {rn:.3e}, tolerance {self.newton_tol * phys:.3e})")

    def _rhs(self, t, u, v, a, dt):
        """The part b of the residual fixed within the step (and F, c1, c2); sets the step's J_lin.

        b = M (mc base + am a + c af v + c (1 - af) vbase) + af K_lin(V) u - F, with
        base = -c1 (u + dt v) - c2 a and vbase = v + dt (1 - g) a, as one combination of u, v, a.
        """
        s = self.s
        am, af, b, g, c = self.am, self.af, self.beta, self.gamma, s.c
        tm = self._tm = t + (1.0 - af) * dt
        self._coefficients(dt, s.voltage(tm))
        c1 = 1.0 / (b * dt * dt)
        c2 = (0.5 - b) / b
        mc = (1.0 - am) + (c * (1.0 - af)) * dt * g
        mva = blas.daxpy(a, (-mc * c1 * dt + c) * v, a=-mc * c2 + am + c * (1.0 - af) * dt * (1.0 - g))
        bvec = self._Mmv(mva)
        self._Bumv(u, 1.0, bvec)  # (-mc c1 M + af K_lin) u
        F = None
        if s.has_applied:
            F = s.applied_force(tm)
            bvec -= F
        if not math.isfinite(blas.dasum(bvec)):  # idamax below skips NaN: test the inputs here
            raise NonFiniteForce(f"non-finite state or load at t = {t!r} (load hooks at t = {tm!r})")
        self._start = (float(u[s.tip]), float(v[s.tip]), float(a[s.tip]), dt, c1, c2)
        return bvec, F, c1, c2

    def _vmid_tip(self, u1_tip):
        """v_mid(1) = (1 - af) v_{n+1}(1) + af v_n(1) of the iterate (Newmark, module docstring)."""
        u0, v0, a0, dt, c1, c2 = self._start
        a1 = c1 * (u1_tip - u0 - dt * v0) - c2 * a0
        return (1.0 - self.af) * (v0 + dt * ((1.0 - self.gamma) * a0 + self.gamma * a1)) + self.af * v0

    def _with_rate(self, gap, vmid_tip):
        """The tip terms (g, F, dF/dw1) with a dissipative law's rate part folded in: F + Fv and
        dF/dw1 + dFv/dw1 + (dv_mid/du_mid) dFv/dv1, where v_mid(1) moves by gamma / (beta dt) per
        unit of u_mid(1) (both carry the factor 1 - af of the iterate)."""
        s = self.s
        gdot = s.separation_rate() - s.base_rate(self._tm) - vmid_tip
        Fv, dg, dgd = s.law.rate_scalar(gap[0], gdot)
        gain = self.gamma / (self.beta * self._start[3])
        return gap[0], gap[1] + Fv, gap[2] - dg - gain * dgd

    def _predictor(self, u, v, dt):
        """(w, u1, u_mid): w = u + dt v (the Newmark update in _finish needs it as it is); the
        first iterate u1 = w (_PREDICTOR_NOTE), shortened to u + dpred v when it would close the
        mid-step gap by more than _GAP_SHRINK, and u_mid = (1 - af) u1 + af u (the kernel's
        evaluation point, when there is one)."""
        s, af, kern = self.s, self.af, self._kernel
        tip = s.tip
        dpred = dt
        g0 = s.tip_gap(u, self._tm) if s.singular and s.has_tip else None
        if g0 is not None and g0 > 0 and (1.0 - af) * dt * v[tip] > _GAP_SHRINK * g0:
            dpred = dt * _GAP_SHRINK * g0 / ((1.0 - af) * dt * v[tip])
        w = blas.daxpy(v, u.copy(), a=dt)
        u1 = w.copy() if dpred == dt else blas.daxpy(v, u.copy(), a=dpred)
        if kern is not None:
            umid = kern.mid  # updated in place by the Newton loop
            umid[...] = u
        else:
            umid = u.copy()
        blas.daxpy(v, umid, a=(1.0 - af) * dpred)
        return w, u1, umid

    def _residual(self, u1, umid, bvec):
        """(R(u1), mid-step tip terms (g, F, dF/dw1) or None): J_lin u1 + b + N(u_mid) - F(g) e_tip."""
        s, kern = self.s, self._kernel
        r = self._Jmv(u1, 1.0, bvec.copy())
        if kern is not None:
            kern.force_mid(r)
        if not s.has_tip:
            return r, None
        try:
            gap = s.tip_terms(umid, self._tm)
        except ValueError as exc:  # vdw: unreachable with the guard in _increment; kept against NaN
            raise NewtonFailure(f"Newton iterate at the sample ({exc})") from None
        if s.dissipative:
            gap = self._with_rate(gap, self._vmid_tip(float(u1[s.tip])))
        r[s.tip] -= gap[1]
        return r, gap

    def _increment(self, r, gap):
        """(du, damped): the Newton increment (u1 -= du) from the exact band tangent by ``dgbsv``,
        scaled back when it would shrink the mid-step gap by more than _GAP_SHRINK."""
        af, eta3, kern = self.af, self.s.eta3, self._kernel
        J = self._J_T
        if kern is not None:
            np.add(self._Jlin_T, kern.tangent_band_T(), out=J)
        else:
            J[...] = self._Jlin_T
        if gap is not None:
            J[self._tip_T] -= (1.0 - af) * gap[2]
        _, _, du, info = lapack.dgbsv(KL, KU, J.T, r, overwrite_ab=1, overwrite_b=1)
        if info != 0:
            raise NewtonFailure(f"singular effective matrix (dgbsv info = {info})")
        if not math.isfinite(blas.dasum(du)):
            raise NewtonFailure("Newton increment is not finite")
        if gap is not None and self.s.singular:
            step_tip = -(1.0 - af) * du[self.s.tip]  # decrease of the mid-step gap (u1 -= du)
            if step_tip > _GAP_SHRINK * gap[0]:
                du *= _GAP_SHRINK * gap[0] / step_tip
                return du, True
        return du, False

    def _physical_size(self, umid, F, gap):
        """Size of the forces the inertia balances, at the predictor: the largest of
        |K_lin u_mid|, |N|, the tip force and |F|."""
        kl = self._Kmv(umid)
        phys = abs(kl[blas.idamax(kl)])
        if self._kernel is not None:
            phys = max(phys, self._kernel.last_size())
        if gap is not None:
            phys = max(phys, abs(gap[1]))
        if F is not None:
            phys = max(phys, float(np.abs(F).max()))
        return phys

    def _finish(self, u, v, a, w, u1, dt, c1, c2, iters):
        """(u1, v1, a1, iters) from the converged u1 (Newmark: a1 = c1 (u1 - u - dt v) - c2 a,
        v1 = v + dt ((1 - gamma) a + gamma a1)); ``w`` is u + dt v."""
        g = self.gamma
        e = u1 - w
        a1 = blas.daxpy(a, c1 * e, a=-c2)
        v1 = blas.daxpy(a, v.copy(), a=dt * (1.0 - g) - dt * g * c2)
        blas.daxpy(e, v1, a=dt * g * c1)
        self.newton_history.append(iters)
        return u1, v1, a1, iters

    @single_threaded_call
    def step_reference(self, t, u, v, a, dt):
        """The same step as :meth:`step`, written with the element routines of the system
        (element forces, mass products, element tangents assembled into the band) and the
        convergence test of the first version; for reading and for the tests."""
        s = self.s
        ops = s.ops
        am, af, b, g = self.am, self.af, self.beta, self.gamma
        tm = self._tm = t + (1.0 - af) * dt
        V = s.voltage(tm)
        J_lin = np.ascontiguousarray(self._reference_J(dt, V))
        F = s.applied_force(tm) if s.has_applied else None
        c1 = 1.0 / (b * dt * dt)
        c2 = (0.5 - b) / b
        base = -c1 * (u + dt * v) - c2 * a  # a_{n+1} = c1 u_{n+1} + base
        vbase = v + dt * (1.0 - g) * a  # v_{n+1} = vbase + dt g a_{n+1}
        mconst = am * a + (s.c * af) * v
        tip = s.tip
        self._start = (float(u[tip]), float(v[tip]), float(a[tip]), dt, c1, c2)
        d = dt * v  # predictor (_PREDICTOR_NOTE)
        if s.singular and s.has_tip and s.tip_gap(u, tm) > 0:
            d = keep_gap(d, (1.0 - af) * d[tip], s.tip_gap(u, tm))
        u1 = u + d
        phys = roundoff = None
        mc = (1.0 - am) + (s.c * (1.0 - af)) * dt * g  # m = mc a_{n+1} + mconst2
        mconst2 = mconst + (s.c * (1.0 - af)) * vbase
        cache = {}
        res = self.last_residuals = []
        for it in range(self.max_newton + 1):
            a1 = c1 * u1 + base
            umid = (1.0 - af) * u1 + af * u
            r, ue, mloc, gap, size = self._reference_residual(umid, mc * a1 + mconst2, V, F, cache,
                                                               phys is None, float(u1[tip]))
            if phys is None:
                phys = size  # physical size of the balance (fixed at the predictor)
            rn = abs(r).max()
            res.append(rn)
            if rn <= self.newton_tol * phys:
                self.newton_history.append(it)
                return u1, vbase + (dt * g) * a1, a1, it
            if it > 0:
                if roundoff is None:
                    # the size of the summands that cancel (bending, mass): the round-off floor
                    roundoff = 64 * _EPS * (s.force_scale(ue, V) + ops.mass_apply(mloc, absolute=True).max())
                if rn <= self.newton_tol * phys + roundoff:
                    self.newton_history.append(it)
                    return u1, vbase + (dt * g) * a1, a1, it
            if it == self.max_newton:
                break
            du, damped = self._reference_increment(J_lin, ue, cache, r, gap)
            u1 = u1 + du
            if not damped and abs(du).max() <= self.newton_tol * abs(u1).max():
                # converged by the increment: the residual left is O(|du|^2)
                a1 = c1 * u1 + base
                self.newton_history.append(it + 1)
                return u1, vbase + (dt * g) * a1, a1, it + 1
        raise NewtonFailure(f"Newton did not converge in {self.max_newton} iterations "
                             f"(||R||_inf = {rn:.3e}, tolerance {self.newton_tol * phys:.3e})")

    def _reference_residual(self, umid, m, V, F, cache, sized, u1_tip=0.0):
        """(R, local u_mid, local m, mid-step gap, physical size) of the reference step: element
        forces at u_mid plus the mass term M m (m = the combination of accelerations and velocities
        of the balance), the tip force and -F; the size (largest summand) only if ``sized``."""
        s, ops = self.s, self.s.ops
        tip = s.tip
        ue = ops.local(umid)
        fe, _ = s.element_forces(ue, V, cache=cache)
        mloc = ops.local(m)
        rm = ops.scatter_vector(ops.mass_apply(mloc))
        r = ops.scatter_vector(fe)
        size = max(abs(r).max(), abs(rm).max()) if sized else None
        r += rm
        gap = None
        if s.has_tip:
            try:
                gap = s.tip_terms(umid, self._tm)
            except ValueError as exc:  # vdw: unreachable with the guard in the increment; kept against NaN
                raise NewtonFailure(f"Newton iterate at the sample ({exc})") from None
            if s.dissipative:
                gap = self._with_rate(gap, self._vmid_tip(u1_tip))
            r[tip] -= gap[1]
            if sized:
                size = max(size, abs(gap[1]))
        if F is not None:
            r -= F
            if sized:
                size = max(size, abs(F).max())
        return r, ue, mloc, gap, size

    def _reference_increment(self, J_lin, ue, cache, r, gap):
        """(du, damped) of the reference step: element tangents assembled into the band, ``dgbsv``,
        the gap guard."""
        s, af = self.s, self.af
        Ke = s.element_tangent(ue, cache)
        J = J_lin + (1.0 - af) * s.layout.from_elements(Ke) if Ke is not None else J_lin.copy()
        if gap is not None:
            J[s._tip_band] -= (1.0 - af) * gap[2]
        _, _, du, info = lapack.dgbsv(KL, KU, J, -r, overwrite_ab=True, overwrite_b=True)
        if info != 0:
            raise NewtonFailure(f"singular effective matrix (dgbsv info = {info})")
        if gap is not None and s.singular:
            step_tip = (1.0 - af) * du[s.tip]  # decrease of the mid-step gap
            if step_tip > _GAP_SHRINK * gap[0]:
                return keep_gap(du, step_tip, gap[0]), True
        return du, False

    def _reference_J(self, dt, V):
        s, b, g = self.s, self.beta, self.gamma
        ca = (1.0 - self.am) / (b * dt * dt)  # d(M-term)/du_{n+1}
        cv = s.c * g * (1.0 - self.af) / (b * dt)  # d(c M v-term)/du_{n+1}
        return (ca + cv) * s.M_band + (1.0 - self.af) * s.linear_band(V)
