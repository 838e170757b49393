"""AFM observables of one steady periodic motion, from samples over whole drive periods and the Params.

What an AFM user reads off a tapping cantilever (amplitude modulation), in SI units beside the
nondimensional values of Eq. 18:

* ``amplitude`` -- the first-harmonic amplitude |X_1| of the tip deflection w(L, t) at the drive
  frequency Omega (relative to the holder: what the photodiode sees), with
  X_1 = (2 / N) sum_j w(L, t_j) exp(-i Omega t_j) over the N uniform samples of K whole periods
  2 pi / Omega (the other harmonics, and the sub-harmonics of a K-periodic orbit, are orthogonal
  to it over the window and do not leak in);
* ``phase_deg`` -- the phase lag of that harmonic behind the drive cos(Omega t), in degrees, lag
  positive, in [0, 360): w(L, t) ~ mean + amplitude cos(Omega t - phase). Both drives (the holder
  y_b = y_base cos(Omega t), docs/reference.md#base-excitation, and the AC voltage of Eq. 40) are
  ~ cos(Omega t), t = 0 at the drive's phase 0. A damped linear response lags by 0..180 degrees
  (90 at resonance), so [0, 360) does not wrap there;
* ``mean`` the mean deflection, ``min_gap`` the minimum gap Z - y_b - w(L) over the samples;
* ``f_peak_att`` / ``f_peak_rep`` -- the peak attractive (towards the sample, F > 0) and repulsive
  (F < 0) tip forces of the law ``nd.law`` over the gap range [min gap, max gap] of the
  samples: F(g) is unimodal in g (rising inside a0, falling outside: docs/reference.md#tip-sample-laws),
  so the attractive peak is at g = a0 when the range contains it ("dmt") and otherwise at the
  minimum gap, the repulsive peak at an end of the range (0 when F > 0 throughout);
* ``E_ts`` -- the energy the tip-sample force dissipates per drive cycle,
  E_ts = -(1/K) oint F_ts d(tip_abs), tip_abs = y_b + w(L): the trapezoid rule over the periodic
  window with the spectral time derivative of tip_abs (:func:`loop_work`). F_ts includes a
  dissipative law's gap-rate part Fv(g, dg/dt) (dg/dt the spectral derivative of the gap); for a
  conservative law (F = dU/dg) E_ts is 0 up to quadrature (a kink at a0 leaves an
  O(N^-2)-type remainder);
* ``E_damp`` -- the energy the structural damping dissipates per drive cycle,
  (1/K) int u_t^T C u_t dt with C = dR/du_t of the periodic protocol less the tip law's own rate
  tangent (its work is in E_ts), None when the caller has no C, e.g. a Trajectory; the work of the drives is not computed (in steady state it balances
  E_damp + E_ts);
* ``virial`` -- (1 / (K T)) int F_ts(t) w(L, t) dt.

Units: lengths times L give metres, forces times mu I / L^2 newtons (Params.force_to_newtons),
energies times mu I / L joules (:func:`energy_to_joules`; this presumes the system's residual is
the nondimensional equation of motion of Eq. 19 in its own coordinates, as the ROM's and the FE's are).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from deafm import validate
from deafm.errors import check_finite

__all__ = ["Observables", "observables_from_samples", "orbit_observables", "trajectory_observables",
           "loop_work", "first_harmonic", "energy_to_joules", "peak_forces"]


def energy_to_joules(params, E):
    """Nondimensional energy (force F L^2 / (mu I) times length w / L) -> joules: E mu I / L."""
    return np.asarray(E, dtype=float) * (params.mu * params.I / params.L)


@dataclass(frozen=True)
class Observables:
    """AFM observables of one steady periodic motion (module docstring for the definitions).

    Nondimensional values (Eq. 18 units) beside SI ones (suffix ``_m``, ``_N``, ``_J``, ``_Hz``).
    ``periods`` the number K of drive periods in the window; ``E_damp``/``E_damp_J`` None when
    unknown.
    """

    Omega: float
    frequency_Hz: float
    periods: int
    amplitude: float
    amplitude_m: float
    phase_deg: float
    mean: float
    mean_m: float
    min_gap: float
    min_gap_m: float
    f_peak_att: float
    f_peak_att_N: float
    f_peak_rep: float
    f_peak_rep_N: float
    E_ts: float
    E_ts_J: float
    virial: float
    virial_J: float
    E_damp: float | None = None
    E_damp_J: float | None = None

    def __post_init__(self):
        check_finite("Observables", **{k: v for k, v in asdict(self).items() if v is not None})

    def to_dict(self) -> dict:
        """Plain floats for JSON, the units in the keys (nondimensional keys without a suffix)."""
        return {k: (None if v is None else (int(v) if k == "periods" else float(v)))
                for k, v in asdict(self).items()}


def first_harmonic(t, w, Omega):
    """(mean, |X_1|, lag in degrees in [0, 360)) of samples w at uniform times t over whole
    periods: w ~ mean + |X_1| cos(Omega t - lag)."""
    t, w = np.asarray(t, dtype=float), np.asarray(w, dtype=float)
    X1 = 2.0 * np.mean(w * np.exp(-1j * Omega * t))
    lag = math.degrees(-math.atan2(X1.imag, X1.real)) % 360.0
    if lag >= 360.0:  # -tiny % 360 rounds to 360.0
        lag = 0.0
    return float(np.mean(w)), float(abs(X1)), lag


def _spectral_derivative(x, span):
    """d x / dt of periodic uniform samples x over a window of length ``span`` (the Nyquist
    coefficient of an even count is dropped: its derivative is not real)."""
    N = x.size
    k = np.fft.rfftfreq(N, d=1.0 / N)
    X = np.fft.rfft(x) * (2j * np.pi * k / span)
    if N % 2 == 0:
        X[-1] = 0.0
    return np.fft.irfft(X, n=N)


def loop_work(F, x, span):
    """-oint F dx over one closed window of uniform periodic samples (F(t_j), x(t_j)), window length
    ``span``: the trapezoid rule (spectrally exact for band-limited F x') on F(t) x'(t) with x'
    the spectral derivative. A hysteretic loop traversed with F higher on the way out (x falling)
    than on the way in gives its enclosed area."""
    F, x = np.asarray(F, dtype=float), np.asarray(x, dtype=float)
    if F.shape != x.shape or F.ndim != 1 or F.size < 4:
        raise ValueError(f"F and x must be 1-d arrays of the same length >= 4, got shapes "
                         f"{F.shape} and {x.shape}")
    return -float(np.mean(F * _spectral_derivative(x, span)) * span)


def peak_forces(nd, g_min, g_max):
    """(peak attractive F >= 0, peak repulsive -F >= 0) of the tip law ``nd.law`` over the gap
    range [g_min, g_max] (nondimensional; F unimodal in g, module docstring): the candidates are
    the ends and the law's critical gaps inside (kinks, roots of F' = 0)."""
    law = nd.law
    gs = [g_min, g_max] + [k for k in law.critical_gaps if g_min < k < g_max]
    F = [float(law.force(g)) for g in gs]
    return max(0.0, *F), max(0.0, -min(F))


def _check_window(t, Omega):
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 8:
        raise ValueError(f"t must be a 1-d array of >= 8 uniform samples, got shape {t.shape}")
    validate.positive("Omega", Omega, "a finite drive frequency > 0")
    dt = np.diff(t)
    h = (t[-1] - t[0]) / (t.size - 1)
    if not h > 0 or np.max(np.abs(dt - h)) > 1e-9 * h:
        raise ValueError("t must be uniformly spaced and increasing")
    span = h * t.size
    K = span * Omega / (2.0 * math.pi)
    if round(K) < 1 or abs(K - round(K)) > 1e-8 * K:
        raise ValueError(f"t must cover whole drive periods 2 pi / Omega (endpoint excluded): it covers "
                         f"{K!r} periods")
    return t, span, int(round(K))


def observables_from_samples(params, Omega, t, tip, gap, tip_abs=None, damping_power=None) -> Observables:
    """Observables from uniform samples over whole drive periods (endpoint excluded).

    ``t`` nondimensional times; ``tip`` (w(L)), ``gap`` and ``tip_abs`` in metres (``tip_abs``
    default: tip + y_b(t) L); ``damping_power`` the nondimensional u_t^T C u_t at t, or None.
    """
    if params is None:
        raise ValueError("params must be a deafm Params (the force law and the units), got None")
    t, span, K = _check_window(t, float(Omega))
    nd = params.nondim
    L = float(params.L)
    arrays = {"tip": tip, "gap": gap}
    if tip_abs is not None:
        arrays["tip_abs"] = tip_abs
    if damping_power is not None:
        arrays["damping_power"] = damping_power
    for name, a in arrays.items():
        a = np.asarray(a, dtype=float)
        if a.shape != t.shape or not np.all(np.isfinite(a)):
            raise ValueError(f"{name} must be a finite array of shape {t.shape}, got shape {a.shape}")
        arrays[name] = a
    w1, g = arrays["tip"] / L, arrays["gap"] / L
    xa = arrays["tip_abs"] / L if tip_abs is not None else w1 + np.asarray(nd.base(t), dtype=float)
    F = np.asarray(nd.law.force(g), dtype=float)  # ValueError at g <= 0 under a singular law
    if nd.law.dissipative:  # the gap-rate part, with dg/dt the spectral derivative of the samples
        F = F + nd.law.rate_force(g, _spectral_derivative(g, span))[0]
    mean, amp, lag = first_harmonic(t, w1, float(Omega))
    att, rep = peak_forces(nd, float(np.min(g)), float(np.max(g)))
    E_ts = loop_work(F, xa, span) / K
    vir = float(np.mean(F * w1))
    E_d = None
    if damping_power is not None:
        E_d = float(np.mean(arrays["damping_power"]) * span / K)
    EJ = lambda E: None if E is None else float(energy_to_joules(params, E))  # noqa: E731
    return Observables(
        Omega=float(Omega), frequency_Hz=float(params.to_hz(Omega)), periods=K,
        amplitude=amp, amplitude_m=amp * L, phase_deg=lag, mean=mean, mean_m=mean * L,
        min_gap=float(np.min(g)), min_gap_m=float(np.min(g)) * L,
        f_peak_att=att, f_peak_att_N=float(params.force_to_newtons(att)),
        f_peak_rep=rep, f_peak_rep_N=float(params.force_to_newtons(rep)),
        E_ts=E_ts, E_ts_J=EJ(E_ts), virial=vir, virial_J=EJ(vir), E_damp=E_d, E_damp_J=EJ(E_d))


def _orbit_states(orbit):
    """(U, U_t, U_tt) of the orbit at orbit.t: from its HB coefficients, or the spectral time
    derivatives of its shooting samples; None when neither is stored."""
    info = orbit.info
    n = orbit.system.n
    w = 2.0 * np.pi / orbit.period
    th = w * np.asarray(orbit.t, dtype=float)
    if "x" in info:
        c = np.reshape(info["x"], (-1, n))
        H = (c.shape[0] - 1) // 2
        k = np.arange(1, H + 1)
        cs, sn = np.cos(np.outer(th, k)), np.sin(np.outer(th, k))
        U = c[0] + cs @ c[1::2] + sn @ c[2::2]
        Ut = w * ((cs * k) @ c[2::2] - (sn * k) @ c[1::2])
        Utt = -w * w * ((cs * k * k) @ c[1::2] + (sn * k * k) @ c[2::2])
        return U, Ut, Utt
    if "u_samples" in info:
        U = np.asarray(info["u_samples"], dtype=float)
        Ut = np.column_stack([_spectral_derivative(U[:, j], orbit.period) for j in range(n)])
        Utt = np.column_stack([_spectral_derivative(Ut[:, j], orbit.period) for j in range(n)])
        return U, Ut, Utt
    return None


def orbit_observables(orbit, params=None) -> Observables:
    """Observables of a :class:`deafm.periodic.results.PeriodicOrbit` (its period covers
    ``subharmonic`` drive periods); E_damp from its system's C = dR/du_t when it has one.
    ``params`` overrides the orbit's Params; for an orbit of a system without Params (lengths
    nondimensional) it is required and its L turns the lengths into metres."""
    p = orbit.params if params is None else params
    if p is None:
        raise ValueError("params must be given: this orbit's system has no Params (needed for the "
                         "force law and the units)")
    # an orbit of a system without Params has nondimensional lengths (unit 1): params.L makes metres
    scale = float(p.L) if orbit.params is None else 1.0
    power = None
    if orbit.system is not None:
        st = _orbit_states(orbit)
        if st is not None:
            from deafm.periodic.protocol import tangents_at

            U, Ut, Utt = st
            _, C, _ = tangents_at(orbit.system, U, Ut, Utt, np.asarray(orbit.t, dtype=float))
            power = np.einsum("na,nab,nb->n", Ut, C, Ut)
            law = p.nondim.law
            if law.dissipative:
                # C holds the law's rate tangent dFv/d(dg/dt) at the tip (p p^T for the ROM,
                # e_tip e_tip^T for the FE): its work is E_ts's, not the structure's damping
                L_ = 1.0 if orbit.params is None else float(p.L)
                g, w1 = orbit.gap / L_, orbit.tip / L_
                dgd = law.rate_force(g, _spectral_derivative(g, orbit.period))[2]
                power = power - dgd * _spectral_derivative(w1, orbit.period) ** 2
    return observables_from_samples(p, orbit.Omega, orbit.t, orbit.tip * scale, orbit.gap * scale,
                                    orbit.tip_abs * scale, power)


def trajectory_observables(traj, periods=1, samples_per_period=256) -> Observables:
    """Observables of the last ``periods`` whole drive periods of a steady-state
    :class:`deafm.results.Trajectory`, its tip, gap and tip_abs interpolated (cubic spline) onto
    ``samples_per_period`` uniform points per period. ValueError when the run ended early, has no
    drive (Omega = 0, or neither phi_ac nor y_base), or is shorter than ``periods`` periods.
    E_damp is None (a Trajectory carries no damping matrix)."""
    from scipy.interpolate import CubicSpline

    validate.integer_at_least("periods", periods, 1)
    validate.integer_at_least("samples_per_period", samples_per_period, 16)
    p = traj.params
    Om = float(p.nondim.Omega)
    if not Om > 0:
        raise ValueError(f"the trajectory has no drive frequency: Omega = {p.Omega!r} (needs > 0)")
    if p.phi_ac == 0.0 and p.y_base == 0.0:
        raise ValueError("the trajectory has no drive: phi_ac = 0 and y_base = 0 (no phase reference)")
    if traj.status != 0:
        raise ValueError(f"the trajectory did not reach t_end (status {traj.status}): not a steady state")
    t = np.asarray(traj.t, dtype=float)
    T = 2.0 * np.pi / Om
    t0 = t[-1] - periods * T
    if t.size < 4 or t0 < t[0] - 1e-12 * abs(t[-1]):
        raise ValueError(f"periods = {periods} drive periods ({periods * T!r}) are longer than the "
                         f"trajectory ({t[-1] - t[0]!r}, nondimensional time)")
    t0 = max(t0, t[0])
    N = periods * samples_per_period
    tg = t0 + periods * T * np.arange(N) / N
    keep = t >= t0 - 4.0 * T / samples_per_period
    i0 = max(int(np.argmax(keep)) - 2, 0)
    ts = t[i0:]

    def interp(y):
        return CubicSpline(ts, np.asarray(y, dtype=float)[i0:])(tg)

    return observables_from_samples(p, Om, tg, interp(traj.tip), interp(traj.gap), interp(traj.tip_abs))
