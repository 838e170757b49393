"""Signal analysis of time histories: phase portraits, Poincaré sections, spectra, frequencies.

Arrays in, numbers out; shared by the ROM and the FE (both return :class:`~deafm.results.Trajectory`)
and used by the verification suite for the paper's free vibration (Fig. 2-5, the amplitude-dependent
frequency of Eq. 39) and forced vibration (Fig. 9-11: periodic or quasi-periodic responses to the
voltage of Eq. 40, judged from time histories, phase planes, Poincaré maps and FFTs).

Samples may be non-uniform (adaptive integrators): where a uniform grid is needed the signal is
resampled by a cubic spline onto as many equally spaced points as there are samples.

Frequencies are circular (rad per unit of ``t``); with the paper's nondimensional time they compare
directly with omega0 of Eq. 37 and Omega of Eq. 41.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicHermiteSpline, CubicSpline
from scipy.optimize import minimize_scalar

from . import validate

__all__ = [
    "phase_portrait", "poincare_stroboscopic", "poincare_crossing", "spectrum", "dominant_frequency",
    "spectral_peaks", "fit_sinusoids", "zero_crossing_frequency", "closed_curve_residual", "integer_combination",
    "quasiperiodicity", "uniform_samples", "check_sampling", "samples_for",
]

_MIN_SAMPLES = 8


# --------------------------------------------------------------------------------------------
# input checks and resampling

def _series(t, *ys, names=("y", "ydot"), min_len=_MIN_SAMPLES):
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < min_len:
        raise ValueError(f"t must be a 1-d array with at least {min_len} samples, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError("t contains non-finite values")
    if not np.all(np.diff(t) > 0):
        raise ValueError("t must be strictly increasing")
    out = [t]
    for name, y in zip(names, ys):
        y = np.asarray(y, dtype=float)
        if y.shape != t.shape:
            raise ValueError(f"{name} must have the shape of t {t.shape}, got {y.shape}")
        if not np.all(np.isfinite(y)):
            raise ValueError(f"{name} contains non-finite values")
        out.append(y)
    return out


def _cut(t_min, t, *ys, min_len=_MIN_SAMPLES):
    if t_min is None:
        return (t, *ys)
    if isinstance(t_min, bool) or not np.isfinite(t_min):
        raise ValueError(f"t_min must be a finite time or None, got {t_min!r}")
    keep = t >= t_min
    if keep.sum() < min_len:
        raise ValueError(f"t_min = {t_min!r} leaves {int(keep.sum())} samples; at least {min_len} needed "
                         f"(t spans [{t[0]!r}, {t[-1]!r}])")
    return (t[keep], *(y[keep] for y in ys))


def uniform_samples(t, y, rtol: float = 1e-9):
    """(t_u, y_u, dt): ``t, y`` themselves when the spacing is uniform to ``rtol``, otherwise a
    cubic-spline resampling onto ``len(t)`` equally spaced points spanning the same interval."""
    t, y = _series(t, y)
    dt = np.diff(t)
    h = (t[-1] - t[0]) / (t.size - 1)
    if np.max(np.abs(dt - h)) <= rtol * h:
        return t, y, h
    tu = np.linspace(t[0], t[-1], t.size)
    return tu, CubicSpline(t, y)(tu), h


# --------------------------------------------------------------------------------------------
# sampling: a spectrum cannot tell a line from its alias, so the caller states the highest
# frequency the signal may hold and the sampling is checked against it

#: samples per period of the highest expected frequency chosen by :func:`samples_for` (Nyquist
#: needs > 2; 20 keeps the cubic-spline resampling of adaptive steps accurate to ~1e-5 as well)
SAMPLES_PER_PERIOD = 20


def samples_for(t_span: float, omega_max: float, per_period: int = SAMPLES_PER_PERIOD) -> int:
    """Number of uniform samples over ``t_span`` giving ``per_period`` samples per period of
    ``omega_max`` (plus one for the end point)."""
    validate.positive("t_span", t_span, "a finite time > 0")
    validate.positive("omega_max", omega_max, "a finite circular frequency > 0")
    return int(np.ceil(per_period * omega_max * t_span / (2 * np.pi))) + 1


def check_sampling(t, omega_max: float, t_min=None) -> float:
    """Raise ValueError when the samples ``t`` (after ``t_min``) cannot resolve ``omega_max``:
    the Nyquist limit pi / dt of their mean spacing must exceed it. Returns that limit."""
    t = np.asarray(t, dtype=float)
    if t_min is not None:
        t = t[t >= t_min]
    if t.size < 2:
        raise ValueError("check_sampling: fewer than 2 samples")
    validate.positive("omega_max", omega_max, "a finite circular frequency > 0")
    dt = (t[-1] - t[0]) / (t.size - 1)
    nyquist = float(np.pi / dt)
    if not nyquist > omega_max:
        need = samples_for(t[-1] - t[0], omega_max)
        raise ValueError(
            f"sampling too coarse: {t.size} samples over t in [{t[0]:.6g}, {t[-1]:.6g}] resolve circular "
            f"frequencies up to the Nyquist limit pi/dt = {nyquist:.6g}, but the signal may hold "
            f"omega = {omega_max:.6g}; a line above the limit would be reported at an aliased "
            f"frequency. Use at least {need} samples ({SAMPLES_PER_PERIOD} per period).")
    return nyquist


def _as_traj_arrays(traj):
    """(t, W, Wdot) from a Trajectory or a (t, y, ydot) tuple."""
    if hasattr(traj, "W") and hasattr(traj, "Wdot") and hasattr(traj, "t"):
        return traj.t, traj.W, traj.Wdot
    try:
        t, y, ydot = traj
    except (TypeError, ValueError):
        raise ValueError("traj must be a Trajectory or a tuple (t, y, ydot) of arrays") from None
    return t, y, ydot


# --------------------------------------------------------------------------------------------
# phase plane and Poincaré sections

def phase_portrait(traj, t_min=None):
    """The phase-plane curve (W, dW/dt) of a Trajectory, or of ``(t, y, ydot)``, for t >= t_min
    (Fig. 3b, 9-11 of the paper). Returns ``(y, ydot)``."""
    t, y, yd = _series(*_as_traj_arrays(traj), min_len=2)
    _, y, yd = _cut(t_min, t, y, yd, min_len=2)
    return y, yd


def poincare_stroboscopic(t, y, ydot, period, t_min=None, phase: float = 0.0):
    """Stroboscopic Poincaré map: (y, ydot) at t_k = phase + k * period inside [max(t0, t_min), t_end].

    For a response to the forcing of Eq. 40 take ``period = 2 pi / Omega``: a periodic response gives
    a few repeated points, a quasi-periodic one a closed curve. y is interpolated by cubic Hermite
    (it uses ydot, error O(h^4)); ydot by a cubic spline (O(h^4)).
    Returns ``(t_k, y_k, ydot_k)``.
    """
    t, y, yd = _series(t, y, ydot)
    validate.positive("period", period, "positive and finite")
    validate.finite("phase", phase, "finite")
    start = t[0] if t_min is None else max(t[0], float(t_min))
    k0 = np.ceil((start - phase) / period - 1e-12)
    k1 = np.floor((t[-1] - phase) / period + 1e-12)
    tk = phase + period * np.arange(k0, k1 + 1)
    tk = tk[(tk >= t[0]) & (tk <= t[-1])]
    if tk.size == 0:
        raise ValueError(f"no stroboscopic instant phase + k*period (period={period!r}) falls in "
                         f"[{start!r}, {t[-1]!r}]")
    yk = CubicHermiteSpline(t, y, yd)(tk)
    ydk = CubicSpline(t, yd)(tk)
    return tk, yk, ydk


def poincare_crossing(t, y, ydot, level: float = 0.0, direction: int = +1):
    """Crossing section y = level, taken in the sense ``direction`` (+1: ydot > 0, -1: ydot < 0).

    Crossings are the roots of the cubic Hermite interpolant of y (built with ydot, error O(h^4));
    ydot there comes from the cubic-spline interpolant of ydot (O(h^4)). For y = a cos(w t) and
    level 0 the section velocities are -/+ a w. Returns ``(t_c, ydot_c)``.
    """
    t, y, yd = _series(t, y, ydot)
    if direction not in (-1, 1):
        raise ValueError(f"direction must be +1 or -1, got {direction!r}")
    validate.finite("level", level, "finite")
    z = y - level
    s = np.sign(z)
    # sign changes between samples (a sample exactly on the level counts with the next interval)
    idx = np.nonzero((s[:-1] * s[1:] < 0) | ((s[:-1] == 0) & (s[1:] != 0)))[0]
    if direction > 0:
        idx = idx[z[idx + 1] > 0]
    else:
        idx = idx[z[idx + 1] < 0]
    herm = CubicHermiteSpline(t, z, yd)
    tc = np.empty(idx.size)
    for j, i in enumerate(idx):
        tc[j] = _bracketed_root(herm, t[i], t[i + 1], z[i], z[i + 1])
    ydc = CubicSpline(t, yd)(tc) if tc.size else np.empty(0)
    return tc, ydc


def _bracketed_root(f, a, b, fa, fb):
    """Root of f in [a, b] (fa, fb of opposite sign or fa == 0) by safeguarded secant/bisection."""
    if fa == 0:
        return a
    for _ in range(100):
        m = b - fb * (b - a) / (fb - fa)
        if not (a < m < b):
            m = 0.5 * (a + b)
        fm = float(f(m))
        if fm == 0 or (b - a) <= 4 * np.finfo(float).eps * max(abs(a), abs(b), 1.0):
            return m
        if np.sign(fm) == np.sign(fa):
            # Illinois modification keeps the secant from stalling on one side
            a, fa, fb = m, fm, 0.5 * fb
        else:
            b, fb, fa = m, fm, 0.5 * fa
    return 0.5 * (a + b)


# --------------------------------------------------------------------------------------------
# spectra

def _window(name, n):
    if name in (None, "boxcar", "rect", "none"):
        return np.ones(n)
    if name == "hann":
        return 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(n) / (n - 1))
    raise ValueError(f"window must be 'hann' or 'boxcar', got {name!r}")


def spectrum(t, y, window: str = "hann", t_min=None):
    """One-sided amplitude spectrum of y (mean removed): ``(omega, amplitude)``.

    Normalised by the window's coherent gain, so a component a cos(w t + p) on a bin shows
    amplitude a at omega = w. ``omega`` is circular frequency, spacing 2 pi / (N dt).
    """
    t, y = _series(t, y)
    t, y = _cut(t_min, t, y)
    tu, yu, dt = uniform_samples(t, y)
    w = _window(window, tu.size)
    yc = yu - np.sum(w * yu) / np.sum(w)
    amp = np.abs(np.fft.rfft(w * yc)) * 2.0 / np.sum(w)
    omega = 2 * np.pi * np.fft.rfftfreq(tu.size, dt)
    return omega, amp


def _dtft_amplitude(tu, yc, w, omega):
    """2 |sum w y e^{-i omega t}| / sum w at a continuous omega."""
    ph = omega * (tu - tu[0])
    return 2.0 * np.hypot(np.sum(w * yc * np.cos(ph)), np.sum(w * yc * np.sin(ph))) / np.sum(w)


def _refine(tu, yc, w, omega_k, d_omega):
    """Maximise the windowed DTFT amplitude within one bin of an FFT peak (sub-bin frequency)."""
    res = minimize_scalar(lambda om: -_dtft_amplitude(tu, yc, w, om),
                          bounds=(max(omega_k - d_omega, 0.0), omega_k + d_omega), method="bounded",
                          options={"xatol": 1e-13 * max(omega_k, d_omega), "maxiter": 200})
    return float(res.x), float(-res.fun)


def spectral_peaks(t, y, n: int = 5, t_min=None, min_rel_amplitude: float = 1e-4):
    """The ``n`` strongest spectral lines of y, ``(omega, amplitude)`` sorted by amplitude.

    Local maxima of the Hann spectrum at least 2 bins apart (the Hann main lobe half-width) and above
    ``min_rel_amplitude`` times the strongest, each refined to sub-bin accuracy by maximising the
    continuous windowed Fourier transform (error for lines many bins apart: far below a bin).
    """
    if int(n) != n or n < 1:
        raise ValueError(f"n must be a positive integer, got {n!r}")
    validate.number("min_rel_amplitude", min_rel_amplitude, "in [0, 1)", lo=0.0, hi=1.0, hi_open=True)
    t, y = _series(t, y)
    t, y = _cut(t_min, t, y)
    tu, yu, dt = uniform_samples(t, y)
    w = _window("hann", tu.size)
    yc = yu - np.sum(w * yu) / np.sum(w)
    amp = np.abs(np.fft.rfft(w * yc)) * 2.0 / np.sum(w)
    d_omega = 2 * np.pi / (tu.size * dt)
    if amp.size < 4 or not np.any(amp[1:] > 0):
        raise ValueError("signal is constant (no spectral line) or too short")
    a = amp.copy()
    a[0] = 0.0
    is_max = np.zeros(a.size, bool)
    is_max[1:-1] = (a[1:-1] >= a[:-2]) & (a[1:-1] > a[2:])
    cand = np.nonzero(is_max & (a >= min_rel_amplitude * a.max()))[0]
    cand = cand[np.argsort(a[cand])[::-1]]
    chosen = []
    for k in cand:
        if all(abs(int(k) - j) > 2 for j in chosen):
            chosen.append(int(k))
        if len(chosen) == n:
            break
    om, am = zip(*(_refine(tu, yc, w, k * d_omega, d_omega) for k in chosen))
    om, am = np.array(om), np.array(am)
    order = np.argsort(am)[::-1]
    return om[order], am[order]


def fit_sinusoids(t, y, omega0, t_min=None):
    """Least-squares fit y ~ c + sum_k [a_k cos(w_k t) + b_k sin(w_k t)], frequencies included.

    ``omega0``: starting frequencies (e.g. from :func:`spectral_peaks`), each within a fraction of a
    bin of a line. Levenberg-Marquardt with the exact Jacobian on the samples themselves (no window,
    no resampling), so lines closer than the window's main lobe are resolved without mutual leakage;
    for a signal that *is* a sum of sinusoids the frequencies come out to rounding.
    Returns ``(omega, amplitude, phase, rms_residual)``: y ~ c + sum amplitude cos(omega t + phase).
    """
    from scipy.optimize import least_squares

    t, y = _series(t, y)
    t, y = _cut(t_min, t, y)
    w0 = np.atleast_1d(np.asarray(omega0, dtype=float))
    if w0.ndim != 1 or w0.size == 0 or not np.all(np.isfinite(w0)) or np.any(w0 <= 0):
        raise ValueError(f"omega0 must be a non-empty 1-d array of positive frequencies, got {omega0!r}")
    if 2 * w0.size + 1 > t.size:
        raise ValueError(f"{w0.size} sinusoids need more than {t.size} samples")
    tm = 0.5 * (t[0] + t[-1])
    tc = t - tm  # centred time: better conditioned frequency derivatives
    k = w0.size

    def basis(w):
        ph = np.outer(tc, w)
        return np.cos(ph), np.sin(ph)

    C, S = basis(w0)
    lin, *_ = np.linalg.lstsq(np.column_stack([np.ones_like(tc), C, S]), y, rcond=None)
    x0 = np.concatenate([w0, lin])

    def model(x):
        w, c0, a, b = x[:k], x[k], x[k + 1:2 * k + 1], x[2 * k + 1:]
        C, S = basis(w)
        return c0 + C @ a + S @ b, C, S, a, b

    def fun(x):
        return model(x)[0] - y

    def jac(x):
        _, C, S, a, b = model(x)
        dw = tc[:, None] * (-S * a + C * b)
        return np.column_stack([dw, np.ones_like(tc), C, S])

    sol = least_squares(fun, x0, jac=jac, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15)
    w, a, b = sol.x[:k], sol.x[k + 1:2 * k + 1], sol.x[2 * k + 1:]
    amp = np.hypot(a, b)
    phase = np.arctan2(-b, a) - w * tm  # a cos + b sin about tm = amp cos(w (t - tm) + p)
    phase = (phase + np.pi) % (2 * np.pi) - np.pi
    return w, amp, phase, float(np.sqrt(np.mean(sol.fun**2)))


def dominant_frequency(t, y, t_min=None, omega_max=None) -> float:
    """Circular frequency of the strongest spectral line of y, to sub-bin accuracy
    (see :func:`spectral_peaks`); e.g. the nonlinear free-vibration frequency omega of Eq. 39.

    ``omega_max``: the highest frequency the signal may hold (e.g. the model's highest linearised
    frequency); when given, sampling that cannot resolve it raises ValueError
    (:func:`check_sampling`) instead of reporting an alias."""
    if omega_max is not None:
        check_sampling(t, omega_max, t_min)
    return float(spectral_peaks(t, y, n=1, t_min=t_min)[0][0])


def zero_crossing_frequency(t, y, level=None) -> float:
    """2 pi (number of upward crossings - 1) / (time between first and last) of y = level
    (default: mean of y). Crossings by roots of the cubic spline of y. Needs >= 2 crossings."""
    t, y = _series(t, y)
    lev = float(np.mean(y)) if level is None else float(level)
    if not np.isfinite(lev):
        raise ValueError(f"level must be None or finite, got {level!r}")
    cs = CubicSpline(t, y - lev)
    r = cs.roots(extrapolate=False)
    r = np.unique(r[np.isfinite(r)])
    up = r[cs(r, 1) > 0]
    if up.size < 2:
        raise ValueError(f"y crosses level {lev!r} upwards {up.size} time(s); at least 2 needed")
    return float(2 * np.pi * (up.size - 1) / (up[-1] - up[0]))


# --------------------------------------------------------------------------------------------
# quasi-periodicity metrics (numbers only; the verification suite decides)

def closed_curve_residual(x, v, n_harmonics: int | None = None):
    """How well the points (x_k, v_k) lie on one smooth closed curve around their centroid.

    Coordinates are normalised by their standard deviations, points ordered by polar angle about
    the centroid, and the radius r(theta) fitted by a Fourier series of ``n_harmonics`` (default
    min(8, N // 6)) harmonics by least squares. Returns ``(rms residual / mean radius, n_harmonics)``.
    An ellipse or a torus section gives a small value (shrinking with more harmonics), scattered
    (chaotic) points give O(0.1-1). Needs >= 12 points not all equal; a curve that is not star-shaped
    about the centroid would also give a large value.
    """
    x = np.asarray(x, dtype=float)
    v = np.asarray(v, dtype=float)
    if x.shape != v.shape or x.ndim != 1 or x.size < 12:
        raise ValueError(f"x and v must be 1-d arrays of equal length >= 12, got {x.shape} and {v.shape}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(v))):
        raise ValueError("x and v contain non-finite values")
    sx, sv = np.std(x), np.std(v)
    if not (sx > 0 and sv > 0):
        raise ValueError("points do not span two dimensions (zero spread): not a closed curve")
    X, Y = (x - x.mean()) / sx, (v - v.mean()) / sv
    th, r = np.arctan2(Y, X), np.hypot(X, Y)
    m = min(8, x.size // 6) if n_harmonics is None else int(n_harmonics)
    cols = [np.ones_like(th)]
    for k in range(1, m + 1):
        cols += [np.cos(k * th), np.sin(k * th)]
    A = np.column_stack(cols)
    coef, *_ = np.linalg.lstsq(A, r, rcond=None)
    res = r - A @ coef
    return float(np.sqrt(np.mean(res**2)) / np.mean(r)), m


def integer_combination(omega, omega1, omega2, max_order: int = 6):
    """Best integers (m1, m2), |m1|, |m2| <= max_order, with omega ~= m1 omega1 + m2 omega2.

    Returns ``(m1, m2, error)``, error = |omega - m1 omega1 - m2 omega2| (same units as omega). Ties are
    broken towards the smallest |m1| + |m2|.
    """
    for name, val in (("omega", omega), ("omega1", omega1), ("omega2", omega2)):
        validate.finite(name, val, "finite")
    if isinstance(max_order, bool) or int(max_order) != max_order or max_order < 1:
        raise ValueError(f"max_order must be a positive integer, got {max_order!r}")
    m = np.arange(-int(max_order), int(max_order) + 1)
    M1, M2 = np.meshgrid(m, m, indexing="ij")
    err = np.abs(omega - M1 * omega1 - M2 * omega2)
    cost = err + 1e-12 * max(abs(omega1), abs(omega2)) * (np.abs(M1) + np.abs(M2))
    i = np.unravel_index(np.argmin(cost), cost.shape)
    return int(M1[i]), int(M2[i]), float(err[i])


def quasiperiodicity(t, y, ydot, period, t_min=None, n_peaks: int = 8, max_order: int = 6):
    """Numbers that tell a periodic, quasi-periodic or irregular response to a forcing of ``period``.

    Returns a dict:
    - ``n_section``: number of stroboscopic points; ``section_spread``: their spread (std of y over
      std of the whole signal) -- ~0 for a response locked to the forcing period;
    - ``curve_residual``: :func:`closed_curve_residual` of the section (None when it is a point);
    - ``omega_forcing`` = 2 pi / period, ``omega_second``: the strongest line that is not an integer
      multiple of it (within one bin), ``peaks`` (omega, amplitude) of the ``n_peaks`` strongest lines;
    - ``combinations``: for each peak (m1, m2, error / bin width) against the two base frequencies;
      ``max_combination_error_bins``: the largest of those errors.
    """
    t, y, yd = _series(t, y, ydot)
    t, y, yd = _cut(t_min, t, y, yd)
    tk, yk, ydk = poincare_stroboscopic(t, y, yd, period)
    spread = float(np.std(yk) / np.std(y)) if np.std(y) > 0 else 0.0
    try:
        curve = closed_curve_residual(yk, ydk)[0] if spread > 1e-6 else None
    except ValueError:
        curve = None
    om, am = spectral_peaks(t, y, n=n_peaks)
    bin_w = 2 * np.pi / (t[-1] - t[0])
    w1 = 2 * np.pi / period
    second = None
    for o in om:
        k = round(o / w1)
        if abs(o - k * w1) > bin_w:
            second = float(o)
            break
    combos = []
    if second is not None:
        for o in om:
            m1, m2, e = integer_combination(o, w1, second, max_order)
            combos.append((m1, m2, e / bin_w))
    return {
        "n_section": int(tk.size), "section_spread": spread, "curve_residual": curve,
        "omega_forcing": w1, "omega_second": second, "peaks": (om, am), "bin_width": bin_w,
        "combinations": combos,
        "max_combination_error_bins": max((c[2] for c in combos), default=None),
    }
