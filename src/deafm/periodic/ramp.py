"""Amplitude and phase per drive period of a time history under a slow Z ramp, and its jumps.

The time-domain counterpart of an approach curve (:mod:`.approach`): integrate the model while
Z moves linearly and slowly (``simulate(..., Z_ramp=(Z_start, Z_end))``), then fit, over each
drive period T = 2 pi / Omega (Eq. 41), the tip signal by least squares with
a_0 + a cos(Omega t) + b sin(Omega t): the first-harmonic amplitude hypot(a, b), the phase lag
atan2(b, a) behind cos(Omega t) (degrees, in [-90, 270) like :func:`.approach.orbit_observables`)
and the mean a_0. A jump of the slow sweep is a run of periods over which the amplitude changes by
more than a threshold per period (the slow drift of the stable state changes it far less).
"""

from __future__ import annotations

import math

import numpy as np

from deafm.periodic.approach_result import Jump

__all__ = ["per_period", "ramp_jumps"]


def per_period(t, tip, Omega, Z, *, t_min=0.0) -> dict:
    """Per full drive period from ``t_min``: ``t`` (window centre), ``Z`` (mean over the window),
    ``amplitude``, ``phase`` (deg), ``mean`` -- ndarrays. ``t`` nondimensional (increasing), ``tip``
    the tip signal, ``Z`` an array like ``t`` or a callable Z(t). At least 8 samples per period."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(tip, dtype=float)
    if t.ndim != 1 or y.shape != t.shape or t.size < 2 or not np.all(np.diff(t) > 0):
        raise ValueError(f"t must be increasing and tip of its shape, got shapes {t.shape}, {y.shape}")
    if not (math.isfinite(Omega) and Omega > 0):
        raise ValueError(f"Omega must be a finite number > 0, got {Omega!r}")
    z = np.asarray(Z(t) if callable(Z) else Z, dtype=float)
    if z.shape != t.shape:
        raise ValueError(f"Z must be a callable or an array of the shape of t {t.shape}, got {z.shape}")
    T = 2.0 * math.pi / Omega
    t0 = max(float(t_min), float(t[0]))
    n_per = int(math.floor((t[-1] - t0) / T + 1e-9))
    if n_per < 1:
        raise ValueError(f"the history from t_min = {t0!r} to {t[-1]!r} holds no full drive period T = {T!r}")
    out = {k: np.empty(n_per) for k in ("t", "Z", "amplitude", "phase", "mean")}
    edges = t0 + T * np.arange(n_per + 1)
    idx = np.searchsorted(t, edges)
    for k in range(n_per):
        sl = slice(idx[k], idx[k + 1])
        tk = t[sl]
        if tk.size < 8:
            raise ValueError(f"period {k} holds {tk.size} samples; at least 8 per drive period are needed")
        A = np.column_stack([np.ones_like(tk), np.cos(Omega * tk), np.sin(Omega * tk)])
        (a0, a, b), *_ = np.linalg.lstsq(A, y[sl], rcond=None)
        lag = math.degrees(math.atan2(b, a))
        out["t"][k] = 0.5 * (edges[k] + edges[k + 1])
        out["Z"][k] = float(np.mean(z[sl]))
        out["amplitude"][k] = math.hypot(a, b)
        out["phase"][k] = (lag + 90.0) % 360.0 - 90.0
        out["mean"][k] = a0
    return out


def ramp_jumps(Z, amplitude, min_step, *, settle=10) -> list:
    """The jumps of a per-period amplitude record: runs of consecutive periods whose amplitude
    changes by more than ``min_step`` each, runs fewer than ``settle`` periods apart merged into one
    (the ringing of the transient after a jump). Each is a :class:`Jump` at the Z of the largest
    change in it (the midpoint of its two periods), from the amplitude before it to the one after
    it (cause "ramp")."""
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
    jumps, groups = [], []
    for k in big:
        if groups and k - groups[-1][-1] <= settle:
            groups[-1].append(k)
        else:
            groups.append([k])
    for g in groups:
        m = g[int(np.argmax(np.abs(dA[g])))]
        jumps.append(Jump(0.5 * float(Z[m] + Z[m + 1]), float(A[g[0]]), float(A[g[-1] + 1]), "ramp"))
    return jumps
