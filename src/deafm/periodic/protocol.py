"""The second-order system protocol the periodic engine is written against.

A system is a residual form of n second-order ODEs,

    R(u, u_t, u_tt, t) = 0,

with attributes and methods

* ``n`` -- number of unknowns;
* ``residual(u, u_t, u_tt, t) -> (n,)``;
* ``tangents(u, u_t, u_tt, t) -> (K, C, M)`` -- the exact dR/du, dR/du_t, dR/du_tt (dense ndarray
  or scipy.sparse);
* ``tip_value(u)`` -- nondimensional tip deflection w(1), relative to the holder;
  ``gap(u, t=0.0)`` -- nondimensional gap Z - y_b(t) - w(1) at time t (docs/reference.md#base-excitation;
  raises ValueError at or past contact only under a singular law, "vdw": under "dmt" it may be
  negative, docs/reference.md#tip-sample-laws);
* ``params`` -- a :class:`deafm.params.Params` (lengths are reported in metres with ``params.L``)
  or None (length unit 1);
* ``Omega`` -- the excitation frequency of the explicit time dependence; the residual must depend
  on t only through the phase Omega t (true of V(t) of Eq. 40), so that at fixed phases the only
  Omega-dependence of a harmonic-balance residual is through the time derivatives;
* ``at(**changes)`` -- the same system with parameters changed (at least ``Omega``);
* ``static_state()`` -- the static equilibrium under the DC loads (the trivial response's centre).

Optional: ``base_displacement(t)`` -- the nondimensional holder displacement y_b(t) (default
``params.nondim.base(t)``, or 0 without params) and ``singular`` -- whether the tip law is singular
at zero gap (default ``params.nondim.law.singular``, or True without params);
read through :func:`base_at` and :func:`singular_law`. A ``gap`` without the ``t`` keyword (the
older protocol) is called without it (:func:`gap_at`) and must then have a fixed base.

Optional, for exactness: ``residual_Omega(u, u_t, u_tt, t) -> (n,)``, the derivative of R in Omega
at fixed u, u_t, u_tt and phase Omega t, where the residual depends on Omega beyond the phase (a
base drive's load Omega^2 Y cos(Omega t)); harmonic balance adds it to dRhat/dOmega
(``residual_Omega_batch(U, U_t, U_tt, t) -> (N, n)``, when present, at all samples at once).

Optional, for continuation in Z: ``residual_dZ(u, u_t, u_tt, t) -> (n,)``, the exact dR/dZ at fixed
u with Z nondimensional (Eq. 18; and ``residual_dZ_batch(U, U_t, U_tt, t) -> (N, n)``); without it
the tracer differences the residual in Z.

Optional, for speed: ``residual_batch(U, U_t, U_tt, t)`` and ``tangents_batch(...)`` evaluating N
samples at once ((N, n) and three (N, n, n) arrays), used through :func:`residuals_at` /
:func:`tangents_at`.
"""

from __future__ import annotations

import inspect

import numpy as np
import scipy.sparse as sp

__all__ = ["dense", "length_scale", "check_system", "REQUIRED", "residuals_at", "tangents_at",
           "gap_at", "gaps_at", "base_at", "singular_law", "tip_vector"]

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


_TAKES_T: dict = {}


def _gap_takes_t(system) -> bool:
    """Whether ``system.gap`` accepts the keyword t (cached per class)."""
    key = type(system)
    if key not in _TAKES_T:
        try:
            _TAKES_T[key] = "t" in inspect.signature(system.gap).parameters
        except (TypeError, ValueError):
            _TAKES_T[key] = False
    return _TAKES_T[key]


def gap_at(system, u, t=0.0) -> float:
    """The nondimensional gap Z - y_b(t) - w(1) of state u at time t (``system.gap(u, t=t)``).

    A system whose ``gap`` takes no ``t`` is only accepted with a fixed base (ValueError otherwise:
    its gap would miss y_b(t))."""
    if _gap_takes_t(system):
        return float(system.gap(u, t=float(t)))
    if np.any(base_at(system, np.atleast_1d(t)) != 0.0):
        raise ValueError(f"system {type(system).__name__}.gap(u) takes no time t but the base moves "
                         "(y_base > 0): implement gap(u, t=0.0) = Z - y_b(t) - w(1)")
    return float(system.gap(u))


def tip_vector(system) -> np.ndarray:
    """The tip functional as a vector: w(1) = tip_vector . u (the tip is linear in u)."""
    return np.array([system.tip_value(e) - system.tip_value(np.zeros(system.n)) for e in np.eye(system.n)])


def gaps_at(system, U, t) -> np.ndarray:
    """The gap Z - y_b(t) - w(1) at N samples U (N, n), times t (N,), by the protocol's definition:
    Z is read once from ``gap`` (Z = gap(0, 0) + w(1)(0) + y_b(0)), then y_b(t) and the linear tip
    are subtracted sample by sample (vectorised; equal to :func:`gap_at` at each sample)."""
    U = np.asarray(U, dtype=float)
    t = np.broadcast_to(np.asarray(t, dtype=float), (len(U),))
    z0 = np.zeros(system.n)
    Z = gap_at(system, z0, 0.0) + system.tip_value(z0) + float(base_at(system, 0.0))
    tip = U @ tip_vector(system) + system.tip_value(z0)
    return Z - base_at(system, t) - tip


def base_at(system, t) -> np.ndarray:
    """y_b(t) (nondimensional) of the system: its ``base_displacement`` method, else params.nondim.base, else 0."""
    t = np.asarray(t, dtype=float)
    fn = getattr(system, "base_displacement", None)
    if callable(fn):
        return np.asarray(fn(t), dtype=float) * np.ones_like(t)
    p = getattr(system, "params", None)
    if p is not None:
        return np.asarray(p.nondim.base(t), dtype=float)
    return np.zeros_like(t)


def singular_law(system) -> bool:
    """True when the tip law is singular at zero gap ("vdw"): an orbit must keep gap > 0."""
    flag = getattr(system, "singular", None)
    if flag is not None:
        return bool(flag)
    p = getattr(system, "params", None)
    if p is None:
        return True
    return p.nondim.law.singular
