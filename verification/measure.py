"""Measurements on time histories, written here so that the checks do not rely on the code under test.

* :func:`crossings` -- times where y - level changes sign upwards, from a cubic spline through the
  samples (error O(h^4) in the crossing time).
* :func:`crossing_frequency` -- circular frequency 2 pi (n - 1) / (t_n - t_1) from n upward crossings.
* :func:`peaks` -- local maxima located on the spline (times and values).
* :func:`decay_rate` -- least-squares slope of log(peak) against time (the envelope exponent).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import CubicSpline

__all__ = ["crossings", "crossing_frequency", "peaks", "decay_rate", "harmonic_fit", "refine_frequency"]


def _spline(t, y):
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or t.shape != y.shape or t.size < 8:
        raise ValueError(f"t and y must be 1-D of the same length >= 8, got {t.shape} and {y.shape}")
    return CubicSpline(t, y)


def crossings(t, y, level: float = 0.0, t_min: float | None = None) -> np.ndarray:
    """Upward crossing times of ``level`` (after ``t_min``)."""
    s = _spline(t, np.asarray(y, dtype=float) - level)
    r = s.roots(extrapolate=False)
    r = r[s(r, 1) > 0]
    if t_min is not None:
        r = r[r >= t_min]
    return np.unique(r)


def crossing_frequency(t, y, level: float | None = None, t_min: float | None = None) -> float:
    """Circular frequency from upward crossings of ``level`` (default: the mean of y)."""
    y = np.asarray(y, dtype=float)
    lev = float(np.mean(y)) if level is None else level
    r = crossings(t, y, lev, t_min)
    if r.size < 3:
        raise ValueError(f"need >= 3 upward crossings to measure a frequency, found {r.size}")
    return 2.0 * math.pi * (r.size - 1) / (r[-1] - r[0])


def peaks(t, y):
    """(times, values) of the local maxima of the spline through (t, y)."""
    s = _spline(t, y)
    tp = s.derivative().roots(extrapolate=False)
    tp = tp[s(tp, 2) < 0]
    return tp, s(tp)


def decay_rate(t, y) -> float:
    """Slope of log(peak value) versus peak time: -C/2 for W'' + C W' + omega^2 W = 0."""
    tp, yp = peaks(t, y)
    keep = yp > 0
    if keep.sum() < 3:
        raise ValueError("need >= 3 positive peaks to measure a decay rate")
    return float(np.polyfit(tp[keep], np.log(yp[keep]), 1)[0])


def harmonic_fit(t, y, freqs):
    """Least-squares fit y ~ c0 + sum_k (a_k cos f_k t + b_k sin f_k t); returns (amplitudes, rms residual)."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    cols = [np.ones_like(t)] + [f(x * t) for x in freqs for f in (np.cos, np.sin)]
    A = np.array(cols).T
    coef = np.linalg.lstsq(A, y, rcond=None)[0]
    r = y - A @ coef
    return np.hypot(coef[1::2], coef[2::2]), float(np.sqrt(np.mean(r * r)))


def refine_frequency(t, y, guess, extra=lambda w: [], span=0.1):
    """The frequency w near ``guess`` (within +-span) that minimises the residual of
    :func:`harmonic_fit` with the lines [w] + extra(w): grid search, then bounded Brent."""
    from scipy.optimize import minimize_scalar

    res = lambda w: harmonic_fit(t, y, [w] + list(extra(w)))[1]
    g = np.linspace(guess - span, guess + span, 81)
    v = [res(x) for x in g]
    i = int(np.clip(np.argmin(v), 1, len(g) - 2))
    m = minimize_scalar(res, bounds=(g[i - 1], g[i + 1]), method="bounded", options={"xatol": 1e-12})
    return float(m.x)
