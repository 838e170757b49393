"""Helpers of the periodic-response cases (not a case): time-domain steady states of the ROM
(``ROM.simulate``) and the FE (generalized-alpha) for the brute-force sweeps, and HB coefficients from time samples."""

from __future__ import annotations

import math

import numpy as np

# the brute-force case: variational BC (hardening, a stable period-doubled branch ending at a fold
# near the sample), c = 1 so that transients decay at c/2 = 0.5 (about 25 forcing periods per
# e-fold: a steady state in a few hundred periods), phi_ac = 40 V so that the tongue stays open
# (relative parametric depth about 0.11 against the damped threshold 2 c / omega0 = 0.05)
BRUTE = {"c": 1.0, "phi_ac": 40.0}


def hb_coefficients(U, H):
    """Real HB coefficients (flat, harmonic-major as :mod:`deafm.periodic.hb`) of the uniform
    samples ``U`` (m, n) of one base period starting at phase 0; harmonics above H dropped."""
    U = np.asarray(U, dtype=float)
    m, n = U.shape
    F = np.fft.rfft(U, axis=0) / m
    c = np.zeros((2 * H + 1, n))
    c[0] = F[0].real
    k = min(H, F.shape[0] - 1)
    c[1:2 * k:2] = 2.0 * F[1:k + 1].real
    c[2:2 * k + 1:2] = -2.0 * F[1:k + 1].imag
    return c.ravel()


def _half_p2p(x):
    return 0.5 * float(np.max(x) - np.min(x))


def rom_station(rom_at, Omega, W, Wd, *, chunk=25, max_chunks=16, change=2e-4, rtol=1e-8, method="BDF", atol=1e-14):
    """Integrate the ROM built at ``Omega`` (``rom_at(Omega)``) from (W, Wd) in chunks of ``chunk``
    forcing periods (``rom.simulate`` with ``method``, BDF by default) until the tip amplitude over the last two periods
    changes by less than ``change`` (relative) from one chunk to the next, or contact.

    Returns a dict: amplitude (m), contact (bool), W, Wd (final state, phase 0), periods, history."""
    rom = rom_at(Omega)
    T = 2.0 * math.pi / Omega
    hist = []
    for k in range(max_chunks):
        t_end = chunk * T
        t_eval = np.concatenate([[0.0], np.linspace(t_end - 2 * T, t_end, 401)])
        tr = rom.simulate(t_end, W0=W, Wdot0=Wd, method=method, rtol=rtol, atol=atol, t_eval=t_eval)
        if tr.status == 1:
            return {"amplitude": float("nan"), "contact": True, "W": None, "Wd": None,
                    "periods": (k + 1) * chunk, "history": hist}
        if tr.status != 0:
            raise RuntimeError(f"ROM run at Omega = {Omega!r} failed: {tr.message}")
        W, Wd = tr.Q[:, -1].copy(), tr.Qdot[:, -1].copy()
        hist.append(_half_p2p(tr.tip[1:]))
        if len(hist) > 1 and abs(hist[-1] / hist[-2] - 1) < change:
            break
    return {"amplitude": hist[-1], "contact": False, "W": W, "Wd": Wd, "periods": len(hist) * chunk,
            "history": hist, "converged": len(hist) > 1 and abs(hist[-1] / hist[-2] - 1) < change}


def fe_station(fe_at, Omega, state, *, steps=100, chunk=25, max_chunks=16, change=2e-4):
    """As :func:`rom_station` for the FE (generalized-alpha, ``steps`` per forcing period); ``state``
    is (u, v), a ROM amplitude W0 (float) or None (at rest at the static state). Also returns ``U2``, the displacement
    samples of the last two periods (2 * steps, n) for an HB guess."""
    fe = fe_at(Omega)
    T = 2.0 * math.pi / Omega
    dt = T / steps
    hist = []
    U2 = None
    for k in range(max_chunks):
        kw = {} if state is None else {"W0": state} if isinstance(state, float) else {"state0": state}
        tr = fe.simulate(chunk * T, dt=dt, energy=False, store_states=True, **kw)
        if tr.status == 1:
            return {"amplitude": float("nan"), "contact": True, "state": None, "U2": None,
                    "periods": (k + 1) * chunk, "history": hist}
        if tr.status != 0:
            raise RuntimeError(f"FE run at Omega = {Omega!r} failed: {tr.message}")
        state = (tr.Q[:, -1].copy(), tr.Qdot[:, -1].copy())
        U2 = tr.Q[:, -2 * steps - 1:-1].T.copy()
        hist.append(_half_p2p(tr.tip[-2 * steps - 1:]))
        if len(hist) > 1 and abs(hist[-1] / hist[-2] - 1) < change:
            break
    return {"amplitude": hist[-1], "contact": False, "state": state, "U2": U2, "periods": len(hist) * chunk,
            "history": hist, "converged": len(hist) > 1 and abs(hist[-1] / hist[-2] - 1) < change}


def pd_child(branch):
    """The child branch switched onto at the first period doubling of ``branch`` (None if none)."""
    for ch in branch.children:
        b = ch.info.get("parent_bifurcation")
        if b is not None and b.kind == "period-doubling":
            return ch
    return None
