"""The second-order system protocol the periodic engine is written against.

A system is a residual form of n second-order ODEs,

    R(u, u_t, u_tt, t) = 0,

with attributes and methods

* ``n`` -- number of unknowns;
* ``residual(u, u_t, u_tt, t) -> (n,)``;
* ``tangents(u, u_t, u_tt, t) -> (K, C, M)`` -- the exact dR/du, dR/du_t, dR/du_tt (dense ndarray
  or scipy.sparse);
* ``tip_value(u)`` -- nondimensional tip deflection w(1); ``gap(u)`` -- nondimensional gap
  Z - w(1) (raises ValueError at or past contact);
* ``params`` -- a :class:`deafm.params.Params` (lengths are reported in metres with ``params.L``)
  or None (length unit 1);
* ``Omega`` -- the excitation frequency of the explicit time dependence; the residual must depend
  on t only through the phase Omega t (true of V(t) of Eq. 40), so that at fixed phases the only
  Omega-dependence of a harmonic-balance residual is through the time derivatives;
* ``at(**changes)`` -- the same system with parameters changed (at least ``Omega``);
* ``static_state()`` -- the static equilibrium under the DC loads (the trivial response's centre).

Optional, for continuation in Z: ``residual_dZ(u, u_t, u_tt, t) -> (n,)``, the exact dR/dZ at fixed
u with Z nondimensional (Eq. 18; and ``residual_dZ_batch(U, U_t, U_tt, t) -> (N, n)``); without it
the tracer differences the residual in Z.

Optional, for speed: ``residual_batch(U, U_t, U_tt, t)`` and ``tangents_batch(...)`` evaluating N
samples at once ((N, n) and three (N, n, n) arrays), used through :func:`residuals_at` /
:func:`tangents_at`.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

__all__ = ["dense", "length_scale", "check_system", "REQUIRED", "residuals_at", "tangents_at"]

REQUIRED = ("n", "residual", "tangents", "tip_value", "gap", "Omega", "at", "static_state")


def dense(A) -> np.ndarray:
    """A tangent as a dense float array."""
    return A.toarray() if sp.issparse(A) else np.asarray(A, dtype=float)


def length_scale(system) -> float:
    """Metres per nondimensional length: params.L, or 1 without params."""
    p = getattr(system, "params", None)
    return float(p.L) if p is not None else 1.0


def check_system(system):
    """ValueError naming the first missing protocol member."""
    missing = [name for name in REQUIRED if not hasattr(system, name)]
    if missing:
        raise ValueError(f"system {type(system).__name__} lacks the periodic protocol member(s) "
                         f"{missing}; see deafm.periodic.protocol")
    return system


def residuals_at(system, U, Ut, Utt, t) -> np.ndarray:
    """R at N samples (N, n): the system's optional ``residual_batch`` or a loop over samples."""
    batch = getattr(system, "residual_batch", None)
    if batch is not None:
        return np.asarray(batch(U, Ut, Utt, t), dtype=float)
    return np.array([system.residual(U[j], Ut[j], Utt[j], t[j]) for j in range(len(t))])


def tangents_at(system, U, Ut, Utt, t):
    """(K, C, M), each (N, n, n) dense, at N samples: ``tangents_batch`` or a loop."""
    batch = getattr(system, "tangents_batch", None)
    if batch is not None:
        return tuple(np.asarray(X, dtype=float) for X in batch(U, Ut, Utt, t))
    N, n = len(t), system.n
    out = (np.empty((N, n, n)), np.empty((N, n, n)), np.empty((N, n, n)))
    for j in range(N):
        for X, Y in zip(out, system.tangents(U[j], Ut[j], Utt[j], t[j])):
            X[j] = dense(Y)
    return out
