"""Periodic orbits from solved coefficients: the HB and shooting orbit builders, the Floquet
multipliers of an HB orbit (Hill or the variational monodromy, checked against Liouville's
formula) and the checks of the verbs' common inputs. Used by the verbs (:mod:`.api`), the branch
tracer (:mod:`.branches`), the approach curves and the backbone, which import it and not each other.
"""

from __future__ import annotations

import numpy as np

from .floquet import half_peak_to_peak, is_stable, tip_harmonics
from .fourier import real_basis
from .gauss import monodromy_from_stages, stage_times
from .hb import hb_residual
from .hill import hill_multipliers, liouville_log_det
from .protocol import base_at, gaps_at, length_scale, singular_law, tangents_at, tip_vector
from .results import PeriodicOrbit

__all__ = ["orbit_from_hb", "orbit_from_shooting", "hb_multipliers", "liouville_defect", "LIOUVILLE_TOL",
           "coefficients_from_orbit", "state0_hb", "check_omega", "hb_basis", "check_max_points", "check_start",
           "MAX_HB_UNKNOWNS", "MAX_AFT_SAMPLES", "STABILITY"]

STABILITY = ("auto", "hill", "monodromy", "none")
_HILL_MAX = 64  # n (2H + 1) above which "auto" uses the monodromy of the variational equation


def check_omega(Omega):
    if isinstance(Omega, bool) or not isinstance(Omega, (int, float, np.integer, np.floating)) \
            or not np.isfinite(Omega) or not Omega > 0:
        raise ValueError(f"Omega must be a finite number > 0 (nondimensional, Eq. 41), got {Omega!r}")
    return float(Omega)


#: Largest HB system solved, (2H + 1) n unknowns: its dense Jacobian is 8 ((2H + 1) n)^2 bytes
#: (512 MiB here); the largest of the verification suite is 31 x 66 = 2046.
MAX_HB_UNKNOWNS = 8192
#: Most AFT phases per period (the default is max(16, 4H + 4); more resolve a tip near contact).
MAX_AFT_SAMPLES = 1 << 16


def hb_basis(system, harmonics, n_samples=None):
    """The HB basis of ``harmonics`` H >= 1 (a periodic orbit needs its first harmonic) and
    ``n_samples`` AFT phases, checked before anything is allocated: ValueError naming harmonics
    when H is not an integer >= 1 or (2H + 1) n exceeds :data:`MAX_HB_UNKNOWNS`."""
    if isinstance(harmonics, (bool, np.bool_)) or not isinstance(harmonics, (int, np.integer)) or harmonics < 1:
        raise ValueError(f"harmonics must be an integer >= 1 (the number H of harmonics of the balance; a "
                         f"periodic orbit needs at least its first), got {harmonics!r}")
    n = int(system.n)
    if (2 * int(harmonics) + 1) * n > MAX_HB_UNKNOWNS:
        raise ValueError(f"harmonics = {harmonics!r} gives (2 H + 1) n = {(2 * int(harmonics) + 1) * n} HB unknowns "
                         f"for this system of n = {n} coordinates, more than {MAX_HB_UNKNOWNS} (a dense Jacobian "
                         f"of {8 * MAX_HB_UNKNOWNS ** 2 / 2 ** 20:.0f} MiB); use at most H = "
                         f"{(MAX_HB_UNKNOWNS // n - 1) // 2}")
    if n_samples is not None and not isinstance(n_samples, (bool, np.bool_)) and \
            isinstance(n_samples, (int, np.integer)) and n_samples > MAX_AFT_SAMPLES:
        raise ValueError(f"n_samples must be an integer in (2 H = {2 * int(harmonics)}, {MAX_AFT_SAMPLES}] (AFT "
                         f"phases per period), got {n_samples!r}")
    return real_basis(int(harmonics), n_samples)


def check_max_points(max_points, least=2):
    """``max_points`` (points on a continued branch, the start included) as an int >= ``least``."""
    if isinstance(max_points, (bool, np.bool_)) or not isinstance(max_points, (int, np.integer)) \
            or max_points < least:
        raise ValueError(f"max_points must be an integer >= {least} (points on the branch, its start "
                         f"included), got {max_points!r}")
    return int(max_points)


def check_start(start):
    if start is not None and not isinstance(start, PeriodicOrbit):
        raise ValueError(f"start must be None or a PeriodicOrbit, got {type(start).__name__} {start!r}")
    return start


#: |sum log|mu| - log det Phi| above which "auto" does not trust Hill's multipliers: measured
#: 6e-16 (Duffing, H = 15) and 7e-16 (2-mode ROM in the principal tongue, H = 7) for Hill, 1e-13 for
#: the 256-step monodromy; a wrong selection misses it by O(1) (6.5 on the period-doubled branch
#: near contact). 1e-6 leaves Hill's truncation error room on orbits with slowly decaying spectra.
LIOUVILLE_TOL = 1e-6


def liouville_defect(system, basis, nu, x, mu) -> float:
    """|sum log |mu| - log det Phi(T)|: how far the product of the multipliers ``mu`` is from
    Liouville's formula (:func:`deafm.periodic.hill.liouville_log_det`)."""
    mu = np.asarray(mu)
    if mu.size != 2 * system.n or not np.all(np.isfinite(mu)) or np.any(mu == 0):
        return float("inf")
    return abs(float(np.sum(np.log(np.abs(mu)))) - liouville_log_det(system, basis, nu, x))


def hb_multipliers(system, basis, nu, x, stability="auto", n_steps=None):
    """Floquet multipliers of the HB orbit x: Hill's method, or the monodromy of the linear
    variational equation along the HB orbit (Gauss, exact tangents at the stage times; by default
    64 steps per forcing period of the 2-stage method, order 4: the low modes to about 1e-7 --
    pass ``n_steps`` for the 3-stage method with that many steps)."""
    if stability not in STABILITY:
        raise ValueError(f"stability must be one of {STABILITY}, got {stability!r}")
    n = system.n
    if stability == "none":
        return np.zeros(0, complex), "none"
    if stability == "auto":
        # Hill's truncated spectrum is unreliable for very few harmonics (with H = 1 the mean and
        # the first harmonic decouple for odd nonlinearities and a spurious exponent is the most
        # centred); large n (2H + 1) makes its eigenproblem slow
        small = n * (2 * basis.H + 1) <= _HILL_MAX
        if not small:
            return _monodromy_multipliers(system, basis, nu, x, None)
        if basis.H >= 3:
            mu = hill_multipliers(system, basis, nu, x)
            # Hill's selection can pick the wrong exponents (period-doubled orbits within ~0.4 nm
            # of the sample: |mu| 0.04 flagged stable against 46-70 true, the product 1.4e-3
            # against Liouville's exp(-cT) = 0.983): its product must be Liouville's, or the
            # monodromy decides
            if liouville_defect(system, basis, nu, x, mu) <= LIOUVILLE_TOL:
                return mu, "hill"
        # the monodromy, refined until it meets Liouville too (64 steps of the 2-stage method missed
        # it by 2.7e-2 on unstable orbits within 0.4-5.8 nm of the sample): 3 stages, 128..1024
        # steps per period; the finest is returned whatever its defect (orbit info records it).
        # Small systems only: a large one (the FE) has stiff modes no step count resolves cheaply
        for steps in (None, 128, 256, 512, 1024):
            mu, how = _monodromy_multipliers(system, basis, nu, x, None if steps is None else steps * nu)
            if liouville_defect(system, basis, nu, x, mu) <= LIOUVILLE_TOL:
                break
        return mu, how
    if stability == "hill":
        return hill_multipliers(system, basis, nu, x), "hill"
    return _monodromy_multipliers(system, basis, nu, x, n_steps)


def _monodromy_multipliers(system, basis, nu, x, n_steps):
    """The monodromy of the variational equation along the HB orbit (see :func:`hb_multipliers`)."""
    n = system.n
    w = float(system.Omega) / nu
    c = np.reshape(x, (2 * basis.H + 1, n))
    k = np.arange(1, basis.H + 1)
    steps = 64 * nu if n_steps is None else n_steps
    stages = 2 if n_steps is None else 3
    T = 2.0 * np.pi / w
    ts = stage_times(T, steps, stages).ravel()
    cs, sn = np.cos(np.outer(w * ts, k)), np.sin(np.outer(w * ts, k))
    U = c[0] + cs @ c[1::2] + sn @ c[2::2]
    Ut = w * ((cs * k) @ c[2::2] - (sn * k) @ c[1::2])
    Utt = -w * w * ((cs * k * k) @ c[1::2] + (sn * k * k) @ c[2::2])
    K, C, M = (X.reshape(steps, stages, n, n) for X in tangents_at(system, U, Ut, Utt, ts))
    Phi = monodromy_from_stages(K, C, M, T)
    mu = np.linalg.eigvals(Phi)
    return mu[np.argsort(-np.abs(mu), kind="stable")], "monodromy"


def _tip_gap_abs(system, U, t):
    """tip w(1), gap Z - y_b(t) - w(1) and tip_abs = w(1) + y_b(t) at samples U (N, n), times t,
    in metres (docs/reference.md#base-excitation). Under a singular law ("vdw") an orbit that
    reaches the sample (gap <= 0 at a sample) is refused; under "dmt" the gap may be negative."""
    L = length_scale(system)
    tip = np.asarray(U, dtype=float) @ tip_vector(system) + system.tip_value(np.zeros(system.n))
    gap = gaps_at(system, U, t)
    if singular_law(system) and not np.all(gap > 0):
        raise ValueError(f"the orbit reaches the sample: min gap {float(np.min(gap)) * L!r} m "
                         f"(the tip law is singular at contact)")
    tip_abs = tip + base_at(system, t)
    return tip * L, gap * L, tip_abs * L


def orbit_from_hb(system, basis, nu, x, *, stability="auto", info=None, n_out=None,
                  n_steps=None) -> PeriodicOrbit:
    n, H = system.n, basis.H
    Om = float(system.Omega)
    w = Om / nu
    T = 2.0 * np.pi / w
    n_out = max(128, 8 * H) if n_out is None else n_out
    th = 2.0 * np.pi * np.arange(n_out) / n_out
    c = np.reshape(x, (2 * H + 1, n))
    k = np.arange(1, H + 1)
    L = length_scale(system)
    # the states at the output phases, then the gap with the sample time (the holder moves)
    U = c[0] + np.cos(np.outer(th, k)) @ c[1::2] + np.sin(np.outer(th, k)) @ c[2::2]
    tip, gap, tip_abs = _tip_gap_abs(system, U, th / w)
    ctip = np.array([system.tip_value(ci) for ci in c])
    X = np.empty(H + 1, complex)
    X[0] = ctip[0] * L
    X[1:] = (ctip[1::2] - 1j * ctip[2::2]) * L
    R = hb_residual(system, basis, nu, x, jacobian=False)[0]
    mu, how = hb_multipliers(system, basis, nu, x, stability, n_steps)
    inf = dict(info or {})
    if mu.size:  # how far the multipliers' product is from Liouville's (0 for exact ones)
        inf["liouville_defect"] = liouville_defect(system, basis, nu, x, mu)
    inf.update(method="hb", harmonics=H, subharmonic=nu, n_samples=basis.N, stability_method=how,
               x=np.array(x), state0=state0_hb(c, w))
    return PeriodicOrbit(Omega=Om, period=T, t=th / w, tip=tip, gap=gap,
                         amplitude=half_peak_to_peak(X), harmonics=X, multipliers=mu,
                         stable=is_stable(mu) if mu.size else True,
                         residual=float(np.max(np.abs(R))), info=inf, tip_abs=tip_abs,
                         params=getattr(system, "params", None), system=system)


def state0_hb(c, w):
    H = (c.shape[0] - 1) // 2
    k = np.arange(1, H + 1)
    return np.concatenate([c[0] + c[1::2].sum(axis=0), w * (k[:, None] * c[2::2]).sum(axis=0)])


def orbit_from_shooting(system, nu, y, Phi, info) -> PeriodicOrbit:
    Om = float(system.Omega)
    T = 2.0 * np.pi * nu / Om
    U = info["u_steps"][:-1]
    m = U.shape[0]
    tip, gap, tip_abs = _tip_gap_abs(system, U, np.arange(m) * T / m)
    X = tip_harmonics(tip)
    mu = np.linalg.eigvals(Phi)
    mu = mu[np.argsort(-np.abs(mu), kind="stable")]
    inf = {k: v for k, v in info.items() if k != "u_steps"}
    inf.update(method="shooting", subharmonic=nu, state0=np.array(y), stability_method="monodromy",
               u_samples=U)
    return PeriodicOrbit(Omega=Om, period=T, t=np.arange(m) * T / m, tip=tip, gap=gap,
                         amplitude=half_peak_to_peak(X), harmonics=X, multipliers=mu,
                         stable=is_stable(mu), residual=float(info["residual_history"][-1]), info=inf,
                         tip_abs=tip_abs, params=getattr(system, "params", None), system=system)


def coefficients_from_orbit(orbit: PeriodicOrbit, n, basis, nu):
    """HB coefficients (flat) for ``basis`` from a previous orbit: its own HB coefficients
    (re-sized, or re-indexed for another sub-harmonic) or the DFT of its shooting samples."""
    info = orbit.info
    nu0 = int(info.get("subharmonic", 1))
    if "x" in info:
        c0 = np.reshape(info["x"], (-1, n))
        H0 = (c0.shape[0] - 1) // 2
    else:
        U = info["u_samples"]
        F = np.fft.rfft(U, axis=0) / U.shape[0]
        H0 = (U.shape[0] - 1) // 2
        c0 = np.zeros((2 * H0 + 1, n))
        c0[0] = F[0].real
        c0[1::2] = 2.0 * F[1:H0 + 1].real
        c0[2::2] = -2.0 * F[1:H0 + 1].imag
    if nu % nu0:
        raise ValueError(f"cannot start a subharmonic={nu} orbit from a subharmonic={nu0} orbit")
    r = nu // nu0  # harmonic k of the old base frequency is harmonic r k of the new one
    c = np.zeros((2 * basis.H + 1, n))
    c[0] = c0[0]
    for k in range(1, H0 + 1):
        if r * k <= basis.H:
            c[2 * r * k - 1] = c0[2 * k - 1]
            c[2 * r * k] = c0[2 * k]
    return c.ravel()
