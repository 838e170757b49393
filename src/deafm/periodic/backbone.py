"""Backbone (nonlinear normal mode): free periodic orbits of the undamped, unforced system
continued in amplitude, by harmonic balance with the frequency w unknown.

The orbit family of a conservative autonomous system is one-parametric, and its HB equations
are degenerate by one (energy conservation); following the unfolding approach, an artificial
damping mu M u_t is added with mu unknown (it converges to 0 on a conservative family):

    Rhat(x; w) + mu P (M u_t) = 0,    s_1 . t = 0 (phase),    c_1 . t = a_1 (amplitude),

with t the tip functional, s_1 / c_1 the first sine / cosine coefficients. Newton's matrix is
exact at mu = 0 (the dropped mu-terms vanish there). The requested amplitude is the half
peak-to-peak tip deflection; a_1 is adjusted to it by a secant iteration.
"""

from __future__ import annotations

import numpy as np

from deafm.threads import single_threaded_call

from deafm.errors import SolverError

from .floquet import half_peak_to_peak
from .hb import embed_static, hb_residual, samples
from .protocol import base_at, dense, length_scale, tangents_at

__all__ = ["backbone_orbits", "linear_mode"]


def linear_mode(system, u_s):
    """(omega1, phi): lowest linear frequency and mode about u_s, tip value of phi = 1."""
    K, C, M = (dense(X) for X in system.tangents(u_s, np.zeros(system.n), np.zeros(system.n), 0.0))
    lam, V = np.linalg.eig(np.linalg.solve(M, K))
    lam_r = lam.real
    ok = (lam_r > 0) & (np.abs(lam.imag) <= 1e-8 * np.abs(lam))
    if not ok.any():
        raise SolverError("no real positive linear eigenvalue about the static state (diverged or flutter)")
    i = np.nonzero(ok)[0][np.argmin(lam_r[ok])]
    phi = V[:, i].real
    tv = system.tip_value(phi)
    if tv == 0:
        raise SolverError("the lowest linear mode has no tip motion")
    return float(np.sqrt(lam_r[i])), phi / tv


def _solve(system, basis, x, w, a1, tipvec, tol=1e-11, max_iter=40):
    n, L = system.n, 2 * basis.H + 1
    mu = 0.0
    hist = []
    for it in range(max_iter):
        s = system.at(Omega=w)
        R, J, dW = hb_residual(s, basis, 1, x)
        U, Ut, Utt = samples(basis, x, n, w)
        _, _, Ms = tangents_at(s, U, Ut, Utt, basis.theta / w)
        damp = (basis.P @ np.einsum("Nab,Nb->Na", Ms, Ut)).ravel()
        c = np.reshape(x, (L, n))
        F = np.concatenate([R + mu * damp, [tipvec @ c[2] , tipvec @ c[1] - a1]])
        hist.append(float(np.max(np.abs(F))))
        A = np.zeros((L * n + 2, L * n + 2))
        A[:L * n, :L * n] = J
        A[:L * n, L * n] = dW
        A[:L * n, L * n + 1] = damp
        A[L * n, 2 * n:3 * n] = tipvec
        A[L * n + 1, n:2 * n] = tipvec
        d = np.linalg.solve(A, -F)
        x = x + d[:L * n]
        w = w + d[L * n]
        mu = mu + d[L * n + 1]
        if np.max(np.abs(d[:L * n])) <= tol * np.max(np.abs(x)) and abs(d[L * n]) <= tol * w:
            return x, w, mu, hist
    raise SolverError(f"backbone Newton did not converge at a1 = {a1!r}", residual_history=hist)


@single_threaded_call  # small dense LU/eig: BLAS threads cost 5-50x here (deafm.threads)
def backbone_orbits(system, amplitudes, *, harmonics=5, n_samples=None):
    """Free orbits at tip amplitudes (half peak-to-peak, nondimensional) ``amplitudes``.

    Returns (omega (m,), orbits as dicts with x, omega, mu (the unfolding damping, ~0), amplitude).
    ``system`` must be conservative and unforced (the verbs set c = 0 and phi_ac = 0; a moving
    holder, y_base > 0, is refused with ValueError).
    """
    A = np.asarray(amplitudes, dtype=float).ravel()
    if A.size == 0 or not np.all(np.isfinite(A)) or np.any(A <= 0):
        raise ValueError(f"amplitudes must be finite and > 0, got {amplitudes!r}")
    if np.any(base_at(system.at(Omega=1.0), np.linspace(0.0, 2.0 * np.pi, 8)) != 0.0):
        raise ValueError("backbone_orbits needs an unforced system: the holder moves (y_base > 0); "
                         "set y_base = 0 (docs/reference.md#base-excitation)")
    from .orbits import hb_basis

    basis = hb_basis(system, harmonics, n_samples)
    n = system.n
    u_s = system.static_state()
    w, phi = linear_mode(system, u_s)
    tipvec = np.array([system.tip_value(e) for e in np.eye(n)])
    order = np.argsort(A)
    omega = np.empty(A.size)
    out = [None] * A.size
    x_prev, a_prev = None, None
    xs = embed_static(u_s, basis)
    for j in order:
        target = A[j]
        a1 = target
        if x_prev is None:
            x = xs.copy()
            x[n:2 * n] += target * phi
        else:
            x = xs + (x_prev - xs) * (target / a_prev)
        for _ in range(12):
            x, w, mu, hist = _solve(system, basis, x, w, a1, tipvec)
            ct = np.reshape(x, (2 * basis.H + 1, n)) @ tipvec
            X = np.empty(basis.H + 1, complex)
            X[0] = ct[0]
            X[1:] = ct[1::2] - 1j * ct[2::2]
            amp = half_peak_to_peak(X)
            if abs(amp - target) <= 1e-12 * target:
                break
            a1 *= target / amp
        else:
            raise SolverError(f"backbone: amplitude {target!r} not reached (got {amp!r})")
        x_prev, a_prev = x, target
        omega[j] = w
        out[j] = {"x": x, "omega": w, "mu": mu, "amplitude": amp * length_scale(system),
                  "harmonics": X * length_scale(system), "residual_history": hist}
    return omega, out
