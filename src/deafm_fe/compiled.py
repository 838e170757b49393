"""The generalized-alpha step (Eq. 19-20, 40) as one compiled call: numba, optional.

:meth:`deafm_fe.alpha.GeneralizedAlpha.step` runs :func:`ga_step` when numba is importable and the
system is one it covers (:func:`supports`): the same algorithm as the numpy fast path of
:mod:`deafm_fe.alpha` (predictor, Newton with the exact band tangent, gap guard, convergence test),
written as loops over the elements and the band, so that a step is one pass over the element data
per residual and tangent, whatever the mesh size, and costs one Python call. The band solve is
banded LU with partial pivoting written out (:func:`_band_solve`, the algorithm of LAPACK's
``dgbtf2``/``dgbtrs`` that the Python paths call through ``dgbsv``), so that the compiled code
has no external call and numba can cache it on disk. :func:`ga_run` takes a run of such steps
(fixed step, no load hooks) in one call, recording the scalar outputs (and the states when the
recorder needs them): :func:`deafm_fe.transient.simulate` leaves it for the step that fails, reaches
the contact distance or diverges, which its Python driver handles as before.

The element tangent is the sum over the Gauss points of two scaled (16,) tables of pair products
(:func:`tables`), and the multipliers are scaled by the pivot's reciprocal (as dgbtf2 does):
measured at 32 elements, about 8.5 us per step against 11 us with per-point 4 x 4 products and
division by the pivot. Tried and left out: a copy of the linear part kept between steps (as fast
at 32 elements, twice the band's memory traffic at 8192 and more), and factorising the band a few
columns behind its assembly in one streaming pass (1.1x slower at 32 elements, no gain measured
at 65536).

Stretching term per element (docs/reference.md#weak-forms, :mod:`deafm_fe.kernels`), with
w' = sum_b s_b u_b R1_b / h, w'' = sum_b s_b u_b R2_b / h^2 at the 5 Gauss points, s = (1, h, 1, h):

* ``"paper"``:       N_a = -beta1 int w'^2 w'' v_a,  dN_a/du_b = -beta1 int (2 w' w'' B1_b + w'^2 B2_b) v_a
* ``"variational"``: N_a = (beta1/3) int w'^3 v_a', dN_a/du_b = beta1 int w'^2 B1_b v_a'

The van der Waals tip force -eta3 / gap^2 (Eq. 9) with a fixed base is the only tip law here;
other laws and a moving base take the numpy path (:func:`supports`).
"""

from __future__ import annotations

import signal
import threading

import numpy as np

from deafm.laws import VanDerWaals

__all__ = ["AVAILABLE", "supports", "ga_step", "ga_run", "tables", "STATUS"]

try:  # optional: without numba the numpy fast path runs
    from numba import njit
except ImportError:  # pragma: no cover - exercised only without numba
    AVAILABLE = False
else:
    AVAILABLE = True

#: ga_step's status codes (0: converged).
STATUS = {1: "non-finite state or load", 2: "Newton iterate at the sample", 3: "singular effective matrix",
          4: "Newton increment is not finite", 5: "no convergence"}
_EPS = float(np.finfo(float).eps)


_loaded = set()


def loaded(fun) -> bool:
    """True once :func:`first_call` has run the kernel ``fun`` in this process."""
    return fun in _loaded


def first_call(fun, *args):
    """``fun(*args)`` with SIGINT held back while numba loads (or compiles) the kernels, on the
    first call in a process: numba does that under its compiler lock, and a KeyboardInterrupt
    raised inside leaves the lock released twice ("RuntimeError: release unlocked lock"), which
    callers would take for a solver failure. A signal that came meanwhile is handed to the
    previous handler when the call returns (a KeyboardInterrupt under Python's default one)."""
    if fun in _loaded or threading.current_thread() is not threading.main_thread():
        return fun(*args)
    got = []
    old = signal.signal(signal.SIGINT, lambda signum, frame: got.append((signum, frame)))
    try:
        out = fun(*args)
        _loaded.add(fun)
    finally:
        signal.signal(signal.SIGINT, old)
    if got:
        if callable(old):
            old(*got[0])
        elif old == signal.SIG_DFL:
            signal.raise_signal(signal.SIGINT)
    return out


def tables(ops, formulation: str) -> np.ndarray:
    """The (nq, 44) quadrature table of the compiled kernels, one row per Gauss point q on [0, 1]:
    R0[a, q], R1[a, q], R2[a, q] (Hermite functions and derivatives, columns 0-11), then the pair
    products of the element tangent, R0[a] R1[b] and R0[a] R2[b] ("paper") or R1[a] R1[b] and
    zeros ("variational"), 16 columns each (a-major)."""
    R = [np.asarray(r) for r in ops.R]
    if formulation == "paper":
        P1, P2 = ops.pair_table(0, 1), ops.pair_table(0, 2)
    else:
        P1 = ops.pair_table(1, 1)
        P2 = np.zeros_like(P1)
    return np.ascontiguousarray(np.hstack([R[0].T, R[1].T, R[2].T, P1, P2]))


def supports(system) -> bool:
    """True when :func:`ga_step` covers ``system``: numba present, the van der Waals law (with
    eta3 = 0: no tip force; a "dmt" law acts in contact even then), no separation ramp (Z_ramp) and no base displacement at all (Y = 0: even a constant y_b = Y at Omega = 0 moves
    the gap, docs/reference.md#base-excitation, and ga_step's gap is Z - w(1))."""
    nd = system.nd
    return (AVAILABLE and isinstance(nd.law, VanDerWaals) and getattr(nd, "Y", 0.0) == 0.0
            and getattr(system, "Z_ramp", None) is None)  # a ramp moves Z(t): the numpy path has it


if AVAILABLE:
    @njit(cache=True, nogil=True, error_model="numpy")
    def _band_solve(JT, x, piv):
        """Solve A y = x in place by banded LU with partial pivoting (the algorithm of LAPACK's
        dgbtf2 + dgbtrs, kl = ku = 3: the multipliers scaled by the pivot's reciprocal, as dgbtf2
        does), A in the transposed LAPACK band JT (n, 10): A[i, j] at JT[j, 6 + i - j], the first 3
        columns the fill-in workspace (any values on entry: zeroed at the first interchange, never
        read before it); JT is overwritten by the factors. Returns 0, or k + 1 when the k-th pivot
        is zero (singular)."""
        n = x.shape[0]
        ju = 0
        swapped = False
        for j in range(n):
            km = 3 if j + 3 < n else n - 1 - j
            p = 0
            big = abs(JT[j, 6])
            for i in range(1, km + 1):
                if abs(JT[j, 6 + i]) > big:
                    big = abs(JT[j, 6 + i])
                    p = i
            piv[j] = j + p
            if JT[j, 6 + p] == 0.0:
                return j + 1
            top = j + 3 + p  # last column the pivot row reaches (ku + p past j)
            if top > n - 1:
                top = n - 1
            if top > ju:
                ju = top
            if p:
                if not swapped:  # the first interchange: the fill-in columns come into use, zeroed now
                    swapped = True  # (never read or written before it: no clearing for each solve)
                    for c in range(n):
                        JT[c, 0] = 0.0
                        JT[c, 1] = 0.0
                        JT[c, 2] = 0.0
                for c in range(j, ju + 1):  # swap rows j and j + p on columns j..ju
                    t = JT[c, 6 + j - c]
                    JT[c, 6 + j - c] = JT[c, 6 + j + p - c]
                    JT[c, 6 + j + p - c] = t
            rd = 1.0 / JT[j, 6]
            if km == 3:  # the interior columns, written out: three multipliers, three updates each
                l1 = JT[j, 7] * rd
                l2 = JT[j, 8] * rd
                l3 = JT[j, 9] * rd
                JT[j, 7] = l1
                JT[j, 8] = l2
                JT[j, 9] = l3
                for c in range(j + 1, ju + 1):
                    o = 6 + j - c
                    ajc = JT[c, o]
                    JT[c, o + 1] -= l1 * ajc
                    JT[c, o + 2] -= l2 * ajc
                    JT[c, o + 3] -= l3 * ajc
            else:
                for i in range(1, km + 1):
                    JT[j, 6 + i] *= rd
                for c in range(j + 1, ju + 1):
                    ajc = JT[c, 6 + j - c]
                    for i in range(1, km + 1):
                        JT[c, 6 + j + i - c] -= JT[j, 6 + i] * ajc
            # L: step j of the forward substitution (the interchange, then the multipliers) while
            # column j is in cache; it needs steps < j only, so the order is dgbtrs' own
            if p:
                t = x[j]
                x[j] = x[j + p]
                x[j + p] = t
            xj = x[j]
            for i in range(1, km + 1):
                x[j + i] -= JT[j, 6 + i] * xj
        wu = 6 if swapped else 3  # U: bandwidth kl + ku = 6, or ku = 3 when no rows were swapped
        for j in range(n - 1, -1, -1):
            x[j] /= JT[j, 6]
            xj = x[j]
            lo = j - wu if j >= wu else 0
            for i in range(lo, j):
                x[i] -= JT[j, 6 + i - j] * xj
        return 0

    @njit(cache=True, nogil=True, error_model="numpy")
    def _linear(x, y, h, W, cM, cK, eta, bV, absolute):
        """y += sum_e (cM M_e + cK K_e) x_e (|.| |x_e| if ``absolute``), element by element:
        M_e = h (s s^T) W00, K_e = (s s^T) (eta / h^3 W22 + beta2 V / h WV) (Eq. 18's groups on
        the unit forms of :mod:`deafm_fe.operators`; W = (W00, W22, WV) on the reference element).
        The element matrix is rebuilt only where h changes (once on a uniform mesh)."""
        ne = h.shape[0]
        xe = np.empty(4)
        C = np.empty((4, 4))
        hprev = -1.0
        for e in range(ne):
            he = h[e]
            if he != hprev:
                _element_matrix(C, he, W, cM, cK, eta, bV, absolute)
                hprev = he
            g0 = 2 * e - 2
            for b in range(4):
                g = g0 + b
                xe[b] = (abs(x[g]) if absolute else x[g]) if g >= 0 else 0.0
            for a in range(4):
                ga = g0 + a
                if ga >= 0:
                    y[ga] += C[a, 0] * xe[0] + C[a, 1] * xe[1] + C[a, 2] * xe[2] + C[a, 3] * xe[3]

    @njit(cache=True, nogil=True, error_model="numpy")
    def _element_matrix(C, he, W, cM, cK, eta, bV, absolute):
        """C = (s s^T) (cM h W00 + cK (eta / h^3 W22 + beta2 V / h WV)), s = (1, h, 1, h)."""
        m = cM * he
        kb = cK * eta / (he * he * he)
        kv = cK * bV / he
        for a in range(4):
            sa_a = he if a % 2 else 1.0
            for b in range(4):
                sa_b = he if b % 2 else 1.0
                c = sa_a * sa_b * (m * W[0, a, b] + kb * W[1, a, b] + kv * W[2, a, b])
                C[a, b] = abs(c) if absolute else c

    @njit(cache=True, nogil=True, error_model="numpy")
    def _linear_band(J, h, W, cM, cK, eta, bV):
        """J = sum_e (cM M_e + cK K_e) in the transposed LAPACK band J (n, 10), fill-in columns zero
        (every entry is written: J needs no clearing before)."""
        ne = h.shape[0]
        C = np.empty((4, 4))
        hprev = -1.0
        for e in range(ne):
            he = h[e]
            if he != hprev:
                _element_matrix(C, he, W, cM, cK, eta, bV, False)
                hprev = he
            J[2 * e, :] = 0.0  # first reached here: zeroed while in cache
            J[2 * e + 1, :] = 0.0
            g0 = 2 * e - 2
            for a in range(4):
                ga = g0 + a
                if ga < 0:
                    continue
                for b in range(4):
                    gb = g0 + b
                    if gb >= 0:
                        J[gb, 6 + ga - gb] += C[a, b]

    @njit(cache=True, nogil=True, error_model="numpy")
    def _residual(u1, umid, b, r, h, T, wq, W, cM, cK, eta, bV, beta1, paper, has_st, want_k, k):
        """r = b + sum_e (cM M_e + cK K_e) u1_e + N(umid) in one pass over the elements (each entry
        of r starts from b when first reached), and if ``want_k`` k = K_lin umid (the stiffness
        part alone, for the physical size of the balance); returns max |element entry of N| (the
        size of N, for the tolerance), 0 without stretching."""
        ne = h.shape[0]
        nq = wq.shape[0]
        fe = np.empty(4)
        C = np.empty((4, 4))
        Ck = np.empty((4, 4))
        hprev = -1.0
        big = 0.0
        m1 = 0.0  # umid's rotation DOF of the element's left node (0 at the clamp), unscaled
        m0 = 0.0
        a0 = 0.0  # u1's DOFs of the element's left node
        a1 = 0.0
        for e in range(ne):
            he = h[e]
            if he != hprev:
                _element_matrix(C, he, W, cM, cK, eta, bV, False)
                if want_k:
                    _element_matrix(Ck, he, W, 0.0, 1.0, eta, bV, False)
                hprev = he
            g0 = 2 * e - 2
            r[g0 + 2] = b[g0 + 2]  # first reached here
            r[g0 + 3] = b[g0 + 3]
            if want_k:
                k[g0 + 2] = 0.0
                k[g0 + 3] = 0.0
            a2 = u1[g0 + 2]
            a3 = u1[g0 + 3]
            fe[0] = fe[1] = fe[2] = fe[3] = 0.0
            if has_st:
                w0_, w1_, w2_, w3_ = m0, m1 * he, umid[g0 + 2], umid[g0 + 3] * he  # s_b u_b, s = (1, h, 1, h)
                ih = 1.0 / he
                for q in range(nq):
                    d1 = (w0_ * T[q, 4] + w1_ * T[q, 5] + w2_ * T[q, 6] + w3_ * T[q, 7]) * ih
                    if paper:  # -beta1 int w'^2 w'' v_a: c R0[a]
                        d2 = (w0_ * T[q, 8] + w1_ * T[q, 9] + w2_ * T[q, 10] + w3_ * T[q, 11]) * (ih * ih)
                        c = -beta1 * wq[q] * he * d1 * d1 * d2
                        for a in range(4):
                            fe[a] += c * T[q, a]
                    else:  # (beta1 / 3) int w'^3 v_a': c R1[a]
                        c = (beta1 / 3.0) * wq[q] * d1 * d1 * d1
                        for a in range(4):
                            fe[a] += c * T[q, 4 + a]
            for a in range(4):
                ga = g0 + a
                if ga >= 0:
                    f = (he if a % 2 else 1.0) * fe[a]
                    r[ga] += (C[a, 0] * a0 + C[a, 1] * a1 + C[a, 2] * a2 + C[a, 3] * a3) + f
                    if abs(f) > big:
                        big = abs(f)
                    if want_k:
                        k[ga] += (Ck[a, 0] * m0 + Ck[a, 1] * m1 + Ck[a, 2] * umid[g0 + 2]
                                  + Ck[a, 3] * umid[g0 + 3])
            m0 = umid[g0 + 2]
            m1 = umid[g0 + 3]
            a0 = a2
            a1 = a3
        return big

    @njit(cache=True, nogil=True, error_model="numpy")
    def _rhs(u, v, a, F, has_F, bvec, h, W, ka, kv, cu, af, eta, bV):
        """bvec = sum_e [M_e (ka a + kv v)_e + (cu M_e + af K_e) u_e] - F in one pass over the
        elements (each entry starts from -F, or 0, when first reached)."""
        ne = h.shape[0]
        Cm = np.empty((4, 4))
        Cu = np.empty((4, 4))
        xm = np.empty(4)
        xu = np.empty(4)
        hprev = -1.0
        for e in range(ne):
            he = h[e]
            if he != hprev:
                _element_matrix(Cm, he, W, 1.0, 0.0, eta, bV, False)
                _element_matrix(Cu, he, W, cu, af, eta, bV, False)
                hprev = he
            g0 = 2 * e - 2
            for i in range(2, 4):  # first reached here
                bvec[g0 + i] = -F[g0 + i] if has_F else 0.0
            for i in range(4):
                gi = g0 + i
                if gi >= 0:
                    xm[i] = ka * a[gi] + kv * v[gi]
                    xu[i] = u[gi]
                else:
                    xm[i] = 0.0
                    xu[i] = 0.0
            for i in range(4):
                gi = g0 + i
                if gi >= 0:
                    bvec[gi] += ((Cm[i, 0] * xm[0] + Cm[i, 1] * xm[1] + Cm[i, 2] * xm[2] + Cm[i, 3] * xm[3])
                                 + (Cu[i, 0] * xu[0] + Cu[i, 1] * xu[1] + Cu[i, 2] * xu[2] + Cu[i, 3] * xu[3]))

    @njit(cache=True, nogil=True, error_model="numpy")
    def _stretch_tangent(x, h, T, wq, beta1, paper, tf, J, W, cM, cK, eta, bV):
        """J = sum_e (cM M_e + cK K_e) + tf dN/du(x) in the transposed band (:func:`_linear`), one
        pass over the elements and over J (no clearing before: each column is zeroed when first
        reached). The element tangent is sum_q of two scaled (16,) tables of T (R0[a] R1[b],
        R0[a] R2[b] for "paper"; R1[a] R1[b] for "variational")."""
        ne = h.shape[0]
        nq = wq.shape[0]
        Ke = np.empty(16)
        C = np.empty((4, 4))
        hprev = -1.0
        x1 = 0.0  # rotation DOF of the element's left node (0 at the clamp), unscaled
        x0 = 0.0
        for e in range(ne):
            he = h[e]
            if he != hprev:
                _element_matrix(C, he, W, cM, cK, eta, bV, False)
                hprev = he
            g0 = 2 * e - 2
            for k in range(3, 10):  # columns 2e, 2e + 1 are first reached here (fill-in: _band_solve)
                J[2 * e, k] = 0.0
                J[2 * e + 1, k] = 0.0
            u0, u1, u2, u3 = x0, x1 * he, x[g0 + 2], x[g0 + 3] * he  # s_b u_b, s = (1, h, 1, h)
            ih = 1.0 / he
            for k in range(16):
                Ke[k] = 0.0
            for q in range(nq):
                w1 = (u0 * T[q, 4] + u1 * T[q, 5] + u2 * T[q, 6] + u3 * T[q, 7]) * ih
                if paper:
                    w2 = (u0 * T[q, 8] + u1 * T[q, 9] + u2 * T[q, 10] + u3 * T[q, 11]) * (ih * ih)
                    c1 = -2.0 * beta1 * wq[q] * w1 * w2  # (v, du') term: h * h^-1
                    c2 = -beta1 * wq[q] * w1 * w1 * ih  # (v, du'') term: h * h^-2
                    for k in range(16):
                        Ke[k] += c1 * T[q, 12 + k] + c2 * T[q, 28 + k]
                else:
                    c = beta1 * wq[q] * w1 * w1 * ih  # (v', du'): h * h^-2
                    for k in range(16):
                        Ke[k] += c * T[q, 12 + k]
            for a in range(4):
                ga = g0 + a
                if ga < 0:
                    continue
                sa = tf * (he if a % 2 else 1.0)
                for b in range(4):
                    gb = g0 + b
                    if gb >= 0:
                        J[gb, 6 + ga - gb] += sa * (he if b % 2 else 1.0) * Ke[4 * a + b] + C[a, b]
            x0 = x[g0 + 2]
            x1 = x[g0 + 3]

    @njit(cache=True, nogil=True, error_model="numpy")
    def _absmax(x):
        m = 0.0
        for i in range(x.shape[0]):
            ax = abs(x[i])
            if ax > m or ax != ax:  # NaN propagates
                m = ax
                if ax != ax:
                    return ax
        return m

    @njit(cache=True, nogil=True, error_model="numpy")
    def ga_step(u, v, a, F, h, T, wq, W, par, ipar, u1, v1, a1, work, J, piv, res):
        """One generalized-alpha step; writes u1, v1, a1 and the residual history ``res``.

        h: element lengths; T (nq, 44): the quadrature table of :func:`tables`; wq: Gauss weights on [0, 1];
        W (3, 4, 4): the reference element matrices (W00, W22, WV) of :func:`_linear`;
        par = (am, af, gamma, beta, c, dt, eta3, Z, beta1, newton_tol, gap_shrink, eta, beta2 V);
        ipar = (tip, max_newton, paper, has_F, has_stretch).
        Returns (status, iterations, number of residuals, last ||R||_inf, tolerance)."""
        am, af, g, b, c, dt = par[0], par[1], par[2], par[3], par[4], par[5]
        eta3, Z, beta1, tol, shrink, eta, bV = par[6], par[7], par[8], par[9], par[10], par[11], par[12]
        tip, max_newton, paper, has_F, has_st = ipar[0], ipar[1], ipar[2] != 0, ipar[3] != 0, ipar[4] != 0
        n = u.shape[0]
        bvec, umid, r, du = work[0], work[1], work[2], work[3]
        tf = 1.0 - af
        c1 = 1.0 / (b * dt * dt)
        c2 = (0.5 - b) / b
        mc = (1.0 - am) + (c * tf) * dt * g
        cj = (1.0 - am) * c1 + c * g * tf / (b * dt)  # J_lin = cj M + (1 - af) K_lin
        # b = M (mc base + am a + c af v + c (1 - af) vbase) + (-mc c1 M + af K_lin) u - F
        ka = -mc * c2 + am + c * tf * dt * (1.0 - g)
        kv = -mc * c1 * dt + c
        _rhs(u, v, a, F, has_F, bvec, h, W, ka, kv, -mc * c1, af, eta, bV)
        s = 0.0
        for i in range(n):
            s += bvec[i]
        if not np.isfinite(s):
            return 1, 0, 0, 0.0, 0.0
        # predictor u + dt v, shortened when it would close the mid-step gap by more than `shrink`
        dpred = dt
        if eta3 != 0.0 and tf * dt * v[tip] > shrink * (Z - u[tip]):
            dpred = dt * shrink * (Z - u[tip]) / (tf * dt * v[tip])
        for i in range(n):
            u1[i] = u[i] + dpred * v[i]
            umid[i] = u[i] + tf * dpred * v[i]
        phys = 0.0
        floor = -1.0
        rn = np.inf
        nres = 0
        iters = 0
        for it in range(max_newton + 1):
            iters = it
            nsize = _residual(u1, umid, bvec, r, h, T, wq, W, cj, tf, eta, bV, beta1, paper, has_st, it == 0, du)
            gap = Z - umid[tip]
            if eta3 != 0.0:
                if not gap > 0.0:
                    return 2, it, nres, gap, 0.0
                r[tip] -= eta3 / (gap * gap)
            if it == 0:
                # physical size of the balance at the predictor: |K_lin u_mid| (in du), |N|, tip force, |F|
                phys = max(_absmax(du), nsize)
                if eta3 != 0.0:
                    phys = max(phys, eta3 / (gap * gap))
                if has_F:
                    phys = max(phys, _absmax(F))
            rn = _absmax(r)
            res[nres] = rn
            nres += 1
            done = rn <= tol * phys
            if not done and it > 0:
                # round-off floor 64 eps max_i sum_e |J_e| |u1_e|, the size of the summands that
                # cancel in the linear part (inertia against bending), only after a Newton correction
                if floor < 0.0:
                    du[:] = 0.0
                    _linear(u1, du, h, W, cj, tf, eta, bV, True)
                    floor = 64.0 * _EPS * _absmax(du)
                done = rn <= tol * phys + floor
            if done:
                break
            if it == max_newton:
                return 5, it, nres, rn, tol * phys
            if has_st:  # J_lin + (1 - af) dN/du, one pass
                _stretch_tangent(umid, h, T, wq, beta1, paper, tf, J, W, cj, tf, eta, bV)
            else:
                _linear_band(J, h, W, cj, tf, eta, bV)
            if eta3 != 0.0:
                J[tip, 6] -= tf * 2.0 * eta3 / (gap * gap * gap)
            info = _band_solve(J, r, piv)  # in place: r is the increment from here on
            if info != 0:
                return 3, it, nres, float(info), 0.0
            s = 0.0
            dmax = 0.0
            for i in range(n):
                ad = abs(r[i])
                s += ad
                if ad > dmax:
                    dmax = ad
            if not np.isfinite(s):
                return 4, it, nres, rn, 0.0
            damped = False
            if eta3 != 0.0:
                step_tip = -tf * r[tip]  # decrease of the mid-step gap (u1 -= increment)
                if step_tip > shrink * gap:
                    k = shrink * gap / step_tip
                    for i in range(n):
                        r[i] *= k
                    damped = True
            umax = 0.0
            for i in range(n):
                u1[i] -= r[i]
                umid[i] -= tf * r[i]
                au = abs(u1[i])
                if au > umax:
                    umax = au
            if not damped and dmax <= tol * umax:
                iters = it + 1  # converged by the increment: the residual left is O(|du|^2)
                break
        # Newmark: a1 = c1 (u1 - u - dt v) - c2 a, v1 = v + dt ((1 - g) a + g a1)
        for i in range(n):
            a1[i] = c1 * (u1[i] - u[i] - dt * v[i]) - c2 * a[i]
            v1[i] = v[i] + dt * ((1.0 - g) * a[i] + g * a1[i])
        return 0, iters, nres, rn, tol * phys

    @njit(cache=True, nogil=True, error_model="numpy")
    def ga_run(S, k0, k1, dt, t_end, bV, zero, h, T, wq, W, par, ipar, work, J, piv, res, gc, p1, rec, its,
               keep, states):
        """Steps k0 .. k1 - 1 of a fixed-step run, t_k = min(k dt, t_end), each by :func:`ga_step`
        exactly as :func:`deafm_fe.transient.simulate` takes them when no step is cut (no load hooks:
        F = ``zero``). S (2, 3, n): the state (u, v, a) at t_k0 in S[0], the other slot the next
        state. bV: beta2 V(t_mid) of each step (length k1 - k0), or one value for a steady voltage.
        After each accepted step m: rec[m] = (t, w(1), p1 . u, p1 . v, w_t(1)), its[m] the Newton
        iterations, and if ``keep`` states[m] = (u, v).

        Returns (reason, m, slot): m steps accepted, the state after them in S[slot]; reason 0: all
        taken; 1: step k0 + m failed (ga_step's status in its[m]: the caller cuts it); 2: step
        k0 + m would end within gc of the sample (not accepted: the caller locates the contact);
        3: step k0 + m - 1 left |w(1)| >= 1 (diverged: accepted and recorded, the caller stops)."""
        n = S.shape[2]
        tip = ipar[0]
        Z = par[7]
        c = 0
        t = k0 * dt if k0 * dt < t_end else t_end
        for m in range(k1 - k0):
            k = k0 + m
            t_next = (k + 1) * dt if (k + 1) * dt < t_end else t_end
            hk = t_next - t
            par[5] = hk
            par[12] = bV[m] if bV.shape[0] > 1 else bV[0]
            st = S[c]
            nx = S[1 - c]
            status, it, nres, rn, tol = ga_step(st[0], st[1], st[2], zero, h, T, wq, W, par, ipar, nx[0], nx[1],
                                                nx[2], work, J, piv, res)
            if status != 0:
                its[m] = status
                return 1, m, c
            if not (Z - 0.0) - nx[0, tip] > gc:  # tip_gap(u1) = (Z - y_b) - w(1) with y_b = 0
                return 2, m, c
            pu = 0.0
            pv = 0.0
            for i in range(n):
                pu += p1[i] * nx[0, i]
                pv += p1[i] * nx[1, i]
            rec[m, 0] = t_next
            rec[m, 1] = nx[0, tip]
            rec[m, 2] = pu
            rec[m, 3] = pv
            rec[m, 4] = nx[1, tip]
            its[m] = it
            if keep:
                for i in range(n):
                    states[m, 0, i] = nx[0, i]
                    states[m, 1, i] = nx[1, i]
            c = 1 - c
            t = t_next
            if not abs(nx[0, tip]) < 1.0:  # DIVERGENCE_TIP of deafm_fe.transient
                return 3, m + 1, c
        return 0, k1 - k0, c
