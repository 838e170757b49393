"""The periodic verbs, written once for any system of the protocol (:mod:`.protocol`).

``periodic_orbit`` -- one orbit by harmonic balance (:mod:`.hb`) or shooting (:mod:`.shooting`),
with Floquet multipliers from Hill's method or the monodromy matrix. The ROM's and the FE's
``periodic_orbit`` verbs delegate here with their adapters.
"""

from __future__ import annotations

import numpy as np

from deafm.errors import SolverError

from .floquet import half_peak_to_peak, is_stable, tip_harmonics
from .fourier import real_basis
from .gauss import linear_monodromy
from .hb import check_subharmonic, embed_static, hb_residual, samples, solve_hb
from .hill import hill_multipliers
from .protocol import check_system, length_scale
from .results import PeriodicOrbit
from .shooting import default_steps, solve_shooting

__all__ = ["periodic_orbit", "orbit_from_hb", "orbit_from_shooting", "hb_multipliers", "METHODS",
           "coefficients_from_orbit", "check_omega"]

METHODS = ("hb", "shooting")
STABILITY = ("auto", "hill", "monodromy", "none")
_HILL_MAX = 120  # n (2H + 1) above which "auto" uses the monodromy of the variational equation


def check_omega(Omega):
    if isinstance(Omega, bool) or not isinstance(Omega, (int, float, np.integer, np.floating)) \
            or not np.isfinite(Omega) or not Omega > 0:
        raise ValueError(f"Omega must be a finite number > 0 (nondimensional, Eq. 41), got {Omega!r}")
    return float(Omega)


def _check_method(method):
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")


def hb_multipliers(system, basis, nu, x, stability="auto", n_steps=None):
    """Floquet multipliers of the HB orbit x: Hill's method, or the monodromy of the linear
    variational equation along the HB orbit (Gauss, exact tangents at the stage times)."""
    if stability not in STABILITY:
        raise ValueError(f"stability must be one of {STABILITY}, got {stability!r}")
    n = system.n
    if stability == "none":
        return np.zeros(0, complex), "none"
    if stability == "auto":
        # Hill's truncated spectrum is unreliable for very few harmonics (with H = 1 the mean and
        # the first harmonic decouple for odd nonlinearities and a spurious exponent is the most
        # centred); large n (2H + 1) makes its eigenproblem slow
        stability = "hill" if basis.H >= 3 and n * (2 * basis.H + 1) <= _HILL_MAX else "monodromy"
    if stability == "hill":
        return hill_multipliers(system, basis, nu, x), "hill"
    w = float(system.Omega) / nu
    c = np.reshape(x, (2 * basis.H + 1, n))
    k = np.arange(1, basis.H + 1)

    def state(t):
        th = w * t
        cs, sn = np.cos(k * th), np.sin(k * th)
        u = c[0] + cs @ c[1::2] + sn @ c[2::2]
        ut = w * (k * cs) @ c[2::2] - w * (k * sn) @ c[1::2]
        utt = -w * w * ((k * k * cs) @ c[1::2] + (k * k * sn) @ c[2::2])
        return u, ut, utt

    def tangent_at(t):
        u, ut, utt = state(t)
        return system.tangents(u, ut, utt, t)

    steps = default_steps(nu) if n_steps is None else n_steps
    Phi = linear_monodromy(tangent_at, n, 2.0 * np.pi / w, steps)
    mu = np.linalg.eigvals(Phi)
    return mu[np.argsort(-np.abs(mu), kind="stable")], "monodromy"


def _tip_and_gap(system, U):
    L = length_scale(system)
    tip = np.array([system.tip_value(u) for u in U]) * L
    gap = np.array([system.gap(u) for u in U]) * L
    return tip, gap


def orbit_from_hb(system, basis, nu, x, *, stability="auto", info=None, n_out=None) -> PeriodicOrbit:
    n, H = system.n, basis.H
    Om = float(system.Omega)
    w = Om / nu
    T = 2.0 * np.pi / w
    n_out = max(128, 8 * H) if n_out is None else n_out
    th = 2.0 * np.pi * np.arange(n_out) / n_out
    c = np.reshape(x, (2 * H + 1, n))
    k = np.arange(1, H + 1)
    U = c[0] + np.cos(np.outer(th, k)) @ c[1::2] + np.sin(np.outer(th, k)) @ c[2::2]
    tip, gap = _tip_and_gap(system, U)
    L = length_scale(system)
    ctip = np.array([system.tip_value(ci) for ci in c]) * L  # tip is linear in u
    if abs(system.tip_value(np.zeros(n))) > 0:
        raise ValueError("tip_value must be linear in u for HB harmonics")
    X = np.empty(H + 1, complex)
    X[0] = ctip[0]
    X[1:] = ctip[1::2] - 1j * ctip[2::2]
    R = hb_residual(system, basis, nu, x, jacobian=False)[0]
    mu, how = hb_multipliers(system, basis, nu, x, stability)
    inf = dict(info or {})
    inf.update(method="hb", harmonics=H, subharmonic=nu, n_samples=basis.N, stability_method=how,
               x=np.array(x), state0=_state0_hb(c, w))
    return PeriodicOrbit(Omega=Om, period=T, t=th / w, tip=tip, gap=gap, amplitude=half_peak_to_peak(X),
                         harmonics=X, multipliers=mu, stable=is_stable(mu) if mu.size else True,
                         residual=float(np.max(np.abs(R))), info=inf)


def _state0_hb(c, w):
    H = (c.shape[0] - 1) // 2
    k = np.arange(1, H + 1)
    return np.concatenate([c[0] + c[1::2].sum(axis=0), w * (k[:, None] * c[2::2]).sum(axis=0)])


def orbit_from_shooting(system, nu, y, Phi, info) -> PeriodicOrbit:
    Om = float(system.Omega)
    T = 2.0 * np.pi * nu / Om
    U = info["u_steps"][:-1]
    m = U.shape[0]
    tip, gap = _tip_and_gap(system, U)
    X = tip_harmonics(tip)
    mu = np.linalg.eigvals(Phi)
    mu = mu[np.argsort(-np.abs(mu), kind="stable")]
    inf = {k: v for k, v in info.items() if k != "u_steps"}
    inf.update(method="shooting", subharmonic=nu, state0=np.array(y), stability_method="monodromy",
               u_samples=U)
    return PeriodicOrbit(Omega=Om, period=T, t=np.arange(m) * T / m, tip=tip, gap=gap,
                         amplitude=half_peak_to_peak(X), harmonics=X, multipliers=mu,
                         stable=is_stable(mu), residual=float(info["residual_history"][-1]), info=inf)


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


def periodic_orbit(system, Omega, *, harmonics=7, subharmonic=1, method="hb", guess=None,
                   n_samples=None, stability="auto", n_steps=None, stages=3, tol=1e-11) -> PeriodicOrbit:
    """The periodic response at ``Omega`` (base frequency Omega / subharmonic) nearest ``guess``
    (default: the static equilibrium, i.e. the trivial response).

    ``method="hb"``: harmonic balance with ``harmonics`` H and ``n_samples`` AFT phases, multipliers by
    Hill's method (or the variational monodromy for large n (2H + 1): ``stability``).
    ``method="shooting"``: ``n_steps`` Gauss steps of ``stages`` stages per orbit, multipliers from
    the monodromy matrix. ``guess``: None, a PeriodicOrbit, or an HB coefficient array (L n,).
    """
    check_system(system)
    _check_method(method)
    Omega = check_omega(Omega)
    nu = check_subharmonic(subharmonic)
    sysO = system.at(Omega=Omega)
    n = system.n
    basis = real_basis(harmonics, n_samples)
    if guess is None:
        x0 = embed_static(sysO.static_state(), basis)
    elif isinstance(guess, PeriodicOrbit):
        x0 = coefficients_from_orbit(guess, n, basis, nu)
    else:
        x0 = np.asarray(guess, dtype=float)
        if x0.shape != ((2 * basis.H + 1) * n,) or not np.all(np.isfinite(x0)):
            raise ValueError(f"guess must be None, a PeriodicOrbit or a finite array of "
                             f"{(2 * basis.H + 1) * n} HB coefficients, got shape {x0.shape}")
    if method == "hb":
        x, info = solve_hb(sysO, basis, nu, x0, tol=tol)
        info.pop("jacobian")
        return orbit_from_hb(sysO, basis, nu, x, stability=stability, info=info)
    y0 = _state0_hb(np.reshape(x0, (2 * basis.H + 1, n)), Omega / nu)
    y, Phi, info = solve_shooting(sysO, nu, y0, n_steps=n_steps, stages=stages, tol=tol)
    return orbit_from_shooting(sysO, nu, y, Phi, info)
