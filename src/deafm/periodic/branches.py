"""Pseudo-arclength continuation of harmonic-balance orbits, with Floquet stability, bifurcation
location and branch switching.

The HB equations Rhat(x, lam) = 0 (:mod:`.hb`) are traced by the core's tracer
:func:`deafm.continuation.trace_branch` (Keller's bordered corrector, step control, fold
location), with the exact dRhat/dx and, for lam = Omega, the exact dRhat/dOmega; for lam = Z the
exact dRhat/dZ when the system has the optional ``residual_dZ`` (:func:`hb_residual_dZ`); for the
other parameters (phi_ac, phi_dc, c, and Z otherwise) dRhat/dlam is a central difference (step 1e-6
relative).

Along the branch the multipliers of every point are computed (Hill or variational monodromy).
A change in the number of multipliers outside the unit circle between two points marks a
bifurcation, classified by the crossing multiplier: +1 a fold (if the parameter turns there,
located by the tracer) or a branch point, -1 a period doubling, a complex pair a Neimark-Sacker
point; the latter three are located by Brent's method on |mu_c(lam)| - 1 (fixed-lam HB solves).

Branch switching (:func:`switch_branch`) at a period doubling -- onto the doubled-period orbit
(sub-harmonic 2 nu, 2H harmonics), along the critical direction in the odd harmonics of the
doubled basis -- and at a branch point -- along the second null vector of [dR/dx, dR/dlam]: the
amplitude along that direction is fixed by a constraint row while (x, lam) are corrected, then
the new branch is traced like any other.
"""

from __future__ import annotations

import dataclasses
import math
import sys

import numpy as np
from scipy.optimize import brentq

from deafm.constants import CONTACT_GAP
from deafm.continuation import ContinuationError, TraceOptions, trace_branch
from deafm.errors import SolverError
from deafm.params import Params

from .floquet import crossing_kind, is_stable
from .fourier import real_basis
from .hb import hb_residual, samples, solve_hb
from .orbits import check_max_points, hb_multipliers, orbit_from_hb
from .protocol import gaps_at, length_scale, singular_law
from .results import Bifurcation, Branch

__all__ = ["PARAMETERS", "check_parameter", "HB_TRACE", "branch_options", "trace_orbits", "switch_branch"]

#: what a branch can be continued in: the real-valued fields of :class:`deafm.params.Params`
#: (a system may allow fewer: its ``continuation_parameters``, see :func:`check_parameter`)
PARAMETERS = tuple(f.name for f in dataclasses.fields(Params) if f.type in ("float", float))
_REASONS = {"lam_bounds": "range done", "stop": "contact", "max_steps": "point limit"}

#: The tracer's options for HB branches (:class:`deafm.continuation.TraceOptions`, which documents
#: each): the parameter is scaled by the range width, so ds_max = 0.02 gives at least 50 points over
#: the range; 400 points at most (max_steps = max_points - 1); the HB corrector's tol 1e-10.
HB_TRACE = TraceOptions(ds=0.01, ds_max=0.02, tol=1e-10, max_steps=399, direction=1)


def check_parameter(system, parameter) -> str:
    """``parameter`` if ``system`` can be continued in it: one of its ``continuation_parameters``
    (the Params fields its ``at`` changes without rebuilding what depends on the others), or of
    :data:`PARAMETERS` when it lists none; ValueError naming the allowed ones otherwise."""
    allowed = tuple(getattr(system, "continuation_parameters", None) or PARAMETERS)
    if parameter not in allowed:
        raise ValueError(f"parameter must be one of {allowed}, got {parameter!r}")
    return parameter


def branch_options(options: TraceOptions | None = None, **values) -> TraceOptions:
    """The options of an HB branch: ``options`` (default :data:`HB_TRACE`) changed by ``values``,
    the :class:`~deafm.continuation.TraceOptions` fields or ``max_points`` (points on the branch,
    its start included: max_steps + 1). ValueError naming an unknown or bad option."""
    opts = HB_TRACE if options is None else options
    if not isinstance(opts, TraceOptions):
        raise ValueError(f"trace must be a deafm.continuation.TraceOptions, got {type(opts).__name__}")
    if "max_points" in values:
        if "max_steps" in values:
            raise ValueError("give max_points or max_steps (= max_points - 1), not both")
        values["max_steps"] = check_max_points(values.pop("max_points")) - 1
    return opts.replace(**values) if values else opts


class _HBProblem:
    """Rhat(x, lam) and its derivatives for one continuation parameter, with caches."""

    def __init__(self, system, parameter, basis, nu, Omega_fixed):
        self.base, self.parameter, self.basis, self.nu = system, parameter, basis, nu
        self.Omega_fixed = Omega_fixed
        self._sys = {}
        self._last = None

    def system_at(self, lam):
        key = float(lam)
        s = self._sys.get(key)
        if s is None:
            if len(self._sys) > 64:
                self._sys.clear()
            ch = {self.parameter: key} if self.parameter == "Omega" else {self.parameter: key,
                                                                           "Omega": self.Omega_fixed}
            s = self._sys[key] = self.base.at(**ch)
        return s

    def _full(self, x, lam):
        key = (x.tobytes(), float(lam))
        if self._last is None or self._last[0] != key:
            self._last = (key, hb_residual(self.system_at(lam), self.basis, self.nu, x))
        return self._last[1]

    def residual(self, x, lam):
        return hb_residual(self.system_at(lam), self.basis, self.nu, x, jacobian=False)[0]

    def jac_u(self, x, lam):
        return self._full(x, lam)[1]

    def jac_lam(self, x, lam):
        if self.parameter == "Omega":
            return self._full(x, lam)[2]
        s = self.system_at(lam)
        if self.parameter == "Z" and hasattr(s, "residual_dZ"):
            return hb_residual_dZ(s, self.basis, self.nu, x)
        h = 1e-6 * max(abs(lam), 1e-6)
        return (self.residual(x, lam + h) - self.residual(x, lam - h)) / (2.0 * h)


def hb_residual_dZ(system, basis, nu, x):
    """Exact dRhat/dZ (Z in metres, ``Params.Z``) = P dR/dZ at the HB phases, from the system's
    optional ``residual_dZ(u, u_t, u_tt, t)`` (or ``residual_dZ_batch``): dR/d(nondimensional Z),
    divided here by the length scale."""
    n = system.n
    w = float(system.Omega) / nu
    U, Ut, Utt = samples(basis, x, n, w)
    t = basis.theta / w
    batch = getattr(system, "residual_dZ_batch", None)
    if batch is not None:
        Rz = np.asarray(batch(U, Ut, Utt, t), dtype=float)
    else:
        Rz = np.array([system.residual_dZ(U[j], Ut[j], Utt[j], t[j]) for j in range(len(t))])
    return (basis.P @ Rz).ravel() / length_scale(system)


def _tip_coeffs(system, x, basis):
    n = system.n
    c = np.reshape(x, (2 * basis.H + 1, n))
    return np.array([system.tip_value(ci) for ci in c])


def _amplitude(system, x, basis):
    from .floquet import half_peak_to_peak

    ct = _tip_coeffs(system, x, basis) * length_scale(system)
    X = np.empty(basis.H + 1, complex)
    X[0] = ct[0]
    X[1:] = ct[1::2] - 1j * ct[2::2]
    return half_peak_to_peak(X)


def _min_gap(system, x, basis, nu=1):
    """Minimum nondimensional gap Z - y_b(t) - w(1) over a fine phase grid, with the sample time
    of each phase (the holder may move: docs/reference.md#base-excitation)."""
    n = system.n
    c = np.reshape(x, (2 * basis.H + 1, n))
    th = np.linspace(0.0, 2.0 * np.pi, 8 * basis.N, endpoint=False)
    k = np.arange(1, basis.H + 1)
    U = c[0] + np.cos(np.outer(th, k)) @ c[1::2] + np.sin(np.outer(th, k)) @ c[2::2]
    w = float(system.Omega) / nu
    return float(np.min(gaps_at(system, U, th / w)))


def _critical(mu_a, mu_b):
    """The multiplier that crossed the unit circle between two points (taken on the side where
    more lie outside): the one outside closest to the circle."""
    na, nb = int(np.sum(np.abs(mu_a) > 1 + 1e-9)), int(np.sum(np.abs(mu_b) > 1 + 1e-9))
    mu = mu_a if na > nb else mu_b
    out = mu[np.abs(mu) > 1 + 1e-9]
    return complex(out[np.argmin(np.abs(out))])


def trace_orbits(system, parameter, bounds, x0, lam0, basis, nu, *, options: TraceOptions | None = None,
                 Omega=None, stability="auto", contact_gap=CONTACT_GAP, locate=True, progress=False,
                 **trace_options) -> Branch:
    """Continue the HB orbit x0 (at parameter value lam0) over ``bounds`` = (lo, hi), with the
    tracer's ``options`` changed by ``trace_options`` (:func:`branch_options`).

    The arclength is measured with the parameter scaled by the range width hi - lo (so ``ds_max``
    = 0.02 gives at least 50 points over the range) and the unknowns by their size (``scale_u``).
    """
    check_parameter(system, parameter)
    lo, hi = (float(b) for b in bounds)
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ValueError(f"bounds must be finite (lo, hi) with lo < hi, got {bounds!r}")
    opts = branch_options(options, **trace_options).replace(scale_lam=hi - lo)
    Om_fixed = float(system.Omega if Omega is None else Omega)
    prob = _HBProblem(system, parameter, basis, nu, Om_fixed)
    g_c = contact_gap / length_scale(system)
    mults = []

    def stab(x, lam, J):
        mu, _ = hb_multipliers(prob.system_at(lam), basis, nu, x, stability)
        mults.append((float(lam), x.copy(), mu))
        if progress:
            print(f"  {parameter} = {lam:.8g}  max|mu| = {np.max(np.abs(mu)) if mu.size else 0:.6f}",
                  file=sys.stderr)
        return is_stable(mu) if mu.size else True

    def stop(x, lam):
        s = prob.system_at(lam)
        if not singular_law(s):
            return False  # "dmt": the orbit may go through contact (docs/reference.md#tip-sample-laws)
        try:
            return _min_gap(s, x, basis, nu) <= g_c
        except ValueError:
            return True

    try:
        br = trace_branch(prob.residual, prob.jac_u, prob.jac_lam, x0, lam0, lam_bounds=(lo, hi),
                          options=opts, stop=stop, stability=stab)
    except ContinuationError as exc:
        raise SolverError(f"continuation in {parameter} could not start at {lam0!r}: {exc}") from exc
    reason = br.info["reason"]
    end = _REASONS.get(reason, "loss of convergence")
    # the stability callback ran once per kept point, in order
    lookup = {(m[0], m[1].tobytes()): m[2] for m in mults}
    orbits, amps, oms, stable = [], [], [], []
    for x, lam in zip(br.u, br.lam):
        s = prob.system_at(lam)
        mu = lookup.get((float(lam), x.tobytes()))
        o = orbit_from_hb(s, basis, nu, x, stability="none" if mu is not None else stability)
        if mu is not None:
            o.multipliers = mu
            o.stable = is_stable(mu) if mu.size else True
        orbits.append(o)
        amps.append(o.amplitude)
        oms.append(o.Omega)
        stable.append(o.stable)
    bifs = []
    fold_idx = set()
    for f in br.folds:
        fold_idx.add(f.index)
        s = prob.system_at(f.lam)
        bifs.append(Bifurcation("fold", float(s.Omega), _amplitude(s, f.u, basis), float(f.lam), 1.0 + 0j,
                                f.index))
    if stability != "none":
        for i in range(len(orbits) - 1):
            mu_a, mu_b = orbits[i].multipliers, orbits[i + 1].multipliers
            na, nb = (int(np.sum(np.abs(m) > 1 + 1e-9)) for m in (mu_a, mu_b))
            if na == nb:
                continue
            mc = _critical(mu_a, mu_b)
            kind = crossing_kind(mc)
            if kind == "fold":
                if i in fold_idx or (i - 1) in fold_idx or (i + 1) in fold_idx:
                    continue
                kind = "branch-point"
            b = _locate(prob, basis, nu, stability, kind, mc, br.u[i], br.lam[i], br.u[i + 1],
                        br.lam[i + 1], i) if locate else None
            if b is None:
                s = prob.system_at(br.lam[i])
                b = Bifurcation(kind, float(s.Omega), float(amps[i]), float(br.lam[i]), mc, i)
            bifs.append(b)
    bifs.sort(key=lambda b: b.index)
    info = {k: br.info[k] for k in ("n_steps", "n_rejected", "newton_iterations", "reason")}
    info.update(residual_history=br.info["residual_history"], harmonics=basis.H, subharmonic=nu,
                n_samples=basis.N, fold_states=[(float(f.lam), np.array(f.u)) for f in br.folds])
    return Branch(parameter=parameter, values=np.array(br.lam, float), Omega=np.array(oms),
                  amplitude=np.array(amps), stable=np.array(stable, bool), bifurcations=bifs,
                  end_reason=end, orbits=orbits, info=info)


def _locate(prob, basis, nu, stability, kind, mc, xa, la, xb, lb, index):
    """Brent on g(lam) = |mu_c(lam)| - 1, mu_c the multiplier nearest the crossing one."""
    ref = [mc]
    cache = {}

    def g(lam):
        if lam not in cache:
            w = (lam - la) / (lb - la)
            s = prob.system_at(lam)
            x, _ = solve_hb(s, basis, nu, (1 - w) * xa + w * xb)
            mu, _ = hb_multipliers(s, basis, nu, x, stability)
            m = mu[np.argmin(np.abs(mu - ref[0]))]
            cache[lam] = (abs(m) - 1.0, x, m)
        return cache[lam][0]

    try:
        ga, gb = g(la), g(lb)
        if ga * gb > 0:
            return None
        lam = brentq(g, la, lb, xtol=1e-12 * max(abs(la), 1.0), rtol=1e-12, maxiter=60)
    except (SolverError, ValueError):
        return None
    _, x, m = cache[lam]
    s = prob.system_at(lam)
    return Bifurcation(kind, float(s.Omega), _amplitude(s, x, basis), float(lam), complex(m), index)


def switch_branch(system, bif: Bifurcation, x_b, basis, nu, *, parameter="Omega", Omega=None,
                  tangent=None):
    """First point of the branch that bifurcates at ``bif`` (x_b: its HB coefficients).

    * period doubling: the doubled-period orbit (sub-harmonic 2 nu, 2H harmonics); the direction is
      the null vector of the Jacobian restricted to the odd harmonics of the doubled basis, where
      the old orbit has none;
    * branch point: the same basis; the direction is the null vector of [dR/dx, dR/dlam] (scaled)
      orthogonal to the old branch's ``tangent`` = (dx, dlam).

    The first point is corrected with the constraint phi . (X - X_b) = amp (X = (x, lam), scaled),
    amp growing threefold from 1 % of the orbit's size (1e-8 for u = 0) until lam lies measurably off
    the bifurcation (|lam - lam_b| > 1e-7 |lam_b|), where the tracer's fixed-lam start is well
    conditioned again. Returns (x, lam, basis, nu) of the new branch.
    """
    n = system.n
    lam0 = float(bif.value)
    Om_fixed = float(system.Omega if Omega is None else Omega)
    if bif.kind == "period-doubling":
        nu2 = 2 * nu
        if nu2 > 3:
            raise ValueError(f"switching at a period doubling of a subharmonic-{nu} orbit would need "
                             f"subharmonic {nu2}; 1, 2 and 3 are supported")
        basis2 = real_basis(2 * basis.H, None)
        c = np.reshape(x_b, (2 * basis.H + 1, n))
        c2 = np.zeros((2 * basis2.H + 1, n))
        c2[0] = c[0]
        for k in range(1, basis.H + 1):
            c2[4 * k - 1], c2[4 * k] = c[2 * k - 1], c[2 * k]
        x0 = c2.ravel()
        prob = _HBProblem(system, parameter, basis2, nu2, Om_fixed)
        J = prob.jac_u(x0, lam0)
        odd = np.zeros((2 * basis2.H + 1, n), bool)
        for k in range(1, basis2.H + 1, 2):
            odd[2 * k - 1] = odd[2 * k] = True
        idx = np.nonzero(odd.ravel())[0]
        _, _, Vt = np.linalg.svd(J[np.ix_(idx, idx)])
        phi = np.zeros(x0.size + 1)
        phi[idx] = Vt[-1]
    elif bif.kind == "branch-point":
        basis2, nu2, x0 = basis, nu, np.asarray(x_b, dtype=float)
        prob = _HBProblem(system, parameter, basis2, nu2, Om_fixed)
        su = max(float(np.max(np.abs(x0))), 1e-6)
        sl = max(abs(lam0), 1e-12)
        A = np.hstack([prob.jac_u(x0, lam0) * su, prob.jac_lam(x0, lam0)[:, None] * sl])
        _, _, Vt = np.linalg.svd(A)
        null = Vt[-2:]  # the two smallest: the old and the new tangent
        if tangent is None:
            raise ValueError("switching at a branch point needs the old branch's tangent")
        t = np.concatenate([np.asarray(tangent[0]) / su, [tangent[1] / sl]])
        t /= np.linalg.norm(t)
        cand = null - np.outer(null @ t, t)
        v = cand[np.argmax(np.linalg.norm(cand, axis=1))]
        phi = np.concatenate([v[:-1] * su, [v[-1] * sl]])  # back to unscaled (x, lam)
    else:
        raise ValueError(f"branch switching applies to period doublings and branch points, not {bif.kind!r}")
    phi /= np.max(np.abs(phi[:-1]))
    amp = 1e-2 * max(float(np.max(np.abs(x0))), 1e-6)
    x, lam = x0 + amp * phi[:-1], lam0 + amp * phi[-1]
    for _ in range(40):
        try:
            x, lam = _switch_corrector(prob, x0, lam0, phi, amp, x, lam)
        except (np.linalg.LinAlgError, ValueError):
            break
        if abs(lam - lam0) > 1e-7 * abs(lam0):
            return x, lam, basis2, nu2
        amp *= 3.0
        x, lam = x0 + (x - x0) * 3.0, lam0 + (lam - lam0) * 3.0
    raise SolverError(f"branch switching at the {bif.kind} did not converge", Omega=bif.Omega)


def _switch_corrector(prob, x0, lam0, phi, amp, x, lam):
    """Newton on Rhat(x, lam) = 0 with phi . (x - x0, lam - lam0) = amp."""
    for it in range(40):
        R, Jx, Jl = (prob.residual(x, lam), prob.jac_u(x, lam), prob.jac_lam(x, lam))
        A = np.zeros((x.size + 1, x.size + 1))
        A[:-1, :-1], A[:-1, -1], A[-1] = Jx, Jl, phi
        rhs = -np.concatenate([R, [phi[:-1] @ (x - x0) + phi[-1] * (lam - lam0) - amp]])
        d = np.linalg.solve(A, rhs)
        x, lam = x + d[:-1], lam + d[-1]
        if not np.all(np.isfinite(x)):
            raise ValueError("non-finite switching iterate")
        if np.max(np.abs(d[:-1])) <= 1e-11 * max(amp, float(np.max(np.abs(x)))):
            return x, lam
    raise ValueError("switching corrector did not converge")
