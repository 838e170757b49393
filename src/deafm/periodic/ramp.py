"""Amplitude and phase per drive period of a time history under a slow Z ramp, and its jumps.

The time-domain counterpart of an approach curve (:mod:`.approach`): integrate the model while
Z moves linearly and slowly (``simulate(..., Z_ramp=(Z_start, Z_end))``), sampled uniformly with a
whole number of samples per drive period T = 2 pi / Omega (Eq. 41), then take over each period the
first harmonic of the tip signal (:func:`deafm.observables.first_harmonic`): the amplitude |X_1|,
the phase lag behind cos(Omega t) (degrees, in [0, 360)) and the mean. A jump of the slow sweep is a
run of periods over which the amplitude changes by more than a threshold per period (the slow drift
of the stable state changes it far less).
"""

from __future__ import annotations

import math

import numpy as np

from deafm.observables import first_harmonic
from deafm.periodic.approach_result import Jump

__all__ = ["per_period", "ramp_jumps"]


def per_period(t, tip, Omega, Z, *, t_min=0.0) -> dict:
    """Per full drive period from the first sample at or after ``t_min``: ``t`` (window centre),
    ``Z`` (mean over the window), ``amplitude``, ``phase`` (deg), ``mean`` -- ndarrays. ``t``
    nondimensional, uniform, with a whole number (>= 8) of samples per period 2 pi / Omega;
    ``tip`` the tip signal; ``Z`` an array like ``t`` or a callable Z(t)."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(tip, dtype=float)
    if t.ndim != 1 or y.shape != t.shape or t.size < 2 or not np.all(np.diff(t) > 0):
        raise ValueError(f"t must be increasing and tip of its shape, got shapes {t.shape}, {y.shape}")
    if not (math.isfinite(Omega) and Omega > 0):
        raise ValueError(f"Omega must be a finite number > 0, got {Omega!r}")
    z = np.asarray(Z(t) if callable(Z) else Z, dtype=float)
    if z.shape != t.shape:
        raise ValueError(f"Z must be a callable or an array of the shape of t {t.shape}, got {z.shape}")
    dt = float(t[-1] - t[0]) / (t.size - 1)
    if np.max(np.abs(np.diff(t) - dt)) > 1e-9 * max(dt, abs(t[-1])):
        raise ValueError("t must be uniformly spaced (e.g. simulate(..., t_eval=n) with n points)")
    T = 2.0 * math.pi / Omega
    m = T / dt
    if abs(m - round(m)) > 1e-6 * m or round(m) < 8:
        raise ValueError(f"the sampling must hold a whole number >= 8 of samples per drive period; "
                         f"T / dt = {m!r}")
    m = int(round(m))
    i0 = int(np.searchsorted(t, t_min - 1e-9 * dt))
    n_per = (t.size - i0) // m
    if n_per < 1:
        raise ValueError(f"the history from t_min = {t_min!r} to {t[-1]!r} holds no full drive period T = {T!r}")
    out = {k: np.empty(n_per) for k in ("t", "Z", "amplitude", "phase", "mean")}
    for k in range(n_per):
        sl = slice(i0 + k * m, i0 + (k + 1) * m)
        out["mean"][k], out["amplitude"][k], out["phase"][k] = first_harmonic(t[sl], y[sl], Omega)
        out["t"][k] = float(t[sl][0]) + 0.5 * T
        out["Z"][k] = float(np.mean(z[sl]))
    return out


def ramp_jumps(Z, amplitude, min_step, *, settle=10) -> list:
    """The jumps of a per-period amplitude record: runs of consecutive periods whose amplitude
    changes by more than ``min_step`` each, runs fewer than ``settle`` periods apart merged into one
    (the ringing of the transient after a jump). Each is a :class:`Jump` (cause "ramp") from the
    amplitude before it to the one ``settle`` periods after it (or at the record's end), located at
    the Z where the amplitude first crosses half-way between the two (linear between periods)."""
    Z = np.asarray(Z, dtype=float)
    A = np.asarray(amplitude, dtype=float)
    if Z.shape != A.shape or Z.ndim != 1:
        raise ValueError(f"Z and amplitude must be 1-D of one shape, got {Z.shape}, {A.shape}")
    if not (math.isfinite(min_step) and min_step > 0):
        raise ValueError(f"min_step must be a finite amplitude change > 0, got {min_step!r}")
    if isinstance(settle, bool) or not isinstance(settle, (int, np.integer)) or settle < 1:
        raise ValueError(f"settle must be an integer number of periods >= 1, got {settle!r}")
    dA = np.diff(A)
    big = np.nonzero(np.abs(dA) > min_step)[0]
    groups = []
    for k in big:
        if groups and k - groups[-1][-1] <= settle:
            groups[-1].append(k)
        else:
            groups.append([k])
    jumps = []
    for g in groups:
        a0, a1 = float(A[g[0]]), float(A[min(g[-1] + 1 + settle, A.size - 1)])
        half = 0.5 * (a0 + a1)
        s = np.sign(a1 - a0)
        k = g[0] + int(np.argmax((A[g[0]:] - half) * s >= 0))  # first period past half-way
        w = (half - A[k - 1]) / (A[k] - A[k - 1]) if A[k] != A[k - 1] else 1.0
        jumps.append(Jump(float(Z[k - 1] + w * (Z[k] - Z[k - 1])), a0, a1, "ramp"))
    return jumps
