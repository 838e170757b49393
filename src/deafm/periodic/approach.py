"""Amplitude-modulation (AM-AFM) approach curves: the periodic orbit continued in the separation Z.

At a fixed drive (voltage, Eq. 40, and/or base motion, docs/reference.md#base-excitation) and a
fixed Omega (Eq. 41), the harmonic-balance orbit (:mod:`.hb`) at Z_far is continued by
pseudo-arclength (:mod:`.branches`) down to Z_near, through every fold, with Floquet stability at
each point. The tip-sample law (Eq. 9, or DMT: docs/reference.md#tip-sample-laws) enters only
through the gap Z - y_b - w(L), so the branch bends where the orbit starts to feel the sample:
with "dmt" it is S-shaped (an attractive, low-amplitude-loss branch and a repulsive branch joined
by an unstable one, two folds), with "vdw" it ends where an orbit reaches the contact distance
(``end_reason`` "contact": stated, not an error; Eq. 9 is singular at zero gap).

What a slow sweep does is read off the branch (:func:`sweep_path`): the approach follows the
stable state from Z_far while Z falls, and where that state ends -- at a fold (a turning point
in Z) or at a loss of stability -- it jumps at that Z to the other stable state of the branch at
the same Z, if there is one; the retract starts from the approach's end at Z_near and does the
same with Z rising. The jump locations are the folds' Z exactly (the fold states are kept by
the tracer); each landing state is a converged HB orbit at that Z. Jumps to states off the
computed branch (an isolated repulsive branch, contact) are not found: the path then ends with
"no stable state" -- the time-domain ramp (:mod:`.ramp`) is the independent check.
"""

from __future__ import annotations

import math

import numpy as np

from deafm.constants import CONTACT_GAP
from deafm.errors import SolverError
from deafm.threads import single_threaded_call

from .api import _start, check_omega, hb_multipliers, orbit_from_hb
from .approach_result import ApproachCurve, ApproachPath, Jump
from .floquet import is_stable
from .fourier import real_basis
from .hb import solve_hb
from .protocol import check_system, length_scale

__all__ = ["approach_curve", "sweep_path", "z_range", "orbit_observables"]


def z_range(Z):
    """(Z_far, Z_near, ds_cap) from a pair (Z_far, Z_near) or an array of separations (m).

    A pair must have Z_far > Z_near > 0. An array (>= 2 values, strictly monotone) gives its
    range, and its smallest spacing caps the arclength step (``ds_cap``, as a fraction of the
    range) so the branch is at least as fine as the array; None for a pair."""
    try:
        z = np.asarray(Z, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ValueError(f"Z must be a pair (Z_far, Z_near) or an array of separations in metres, "
                         f"got {Z!r}") from None
    if z.size < 2 or not np.all(np.isfinite(z)) or not np.all(z > 0):
        raise ValueError(f"Z must hold at least two finite separations > 0 (m), got {Z!r}")
    if z.size == 2:
        if not z[0] > z[1]:
            raise ValueError(f"Z = (Z_far, Z_near) must have Z_far > Z_near (the approach goes down), "
                             f"got {Z!r}")
        return float(z[0]), float(z[1]), None
    dz = np.diff(z)
    if not (np.all(dz > 0) or np.all(dz < 0)):
        raise ValueError(f"an array Z of separations must be strictly monotone, got {Z!r}")
    width = float(z.max() - z.min())
    return float(z.max()), float(z.min()), float(np.min(np.abs(dz))) / width


def _force_law(system):
    return getattr(getattr(system, "params", None), "force_law", "vdw")


def orbit_observables(orbit, length=1.0):
    """(first-harmonic amplitude |X_1| (m), phase lag of X_1 behind cos(Omega t) in degrees in
    [-90, 270), mean tip deflection X_0 (m), minimum gap (m)) of a sub-harmonic-1 orbit."""
    X = np.asarray(orbit.harmonics)
    lag = -math.degrees(math.atan2(X[1].imag, X[1].real))
    return float(abs(X[1])), (lag + 90.0) % 360.0 - 90.0, float(X[0].real), float(orbit.min_gap)


def _orbit_at(prob_system, basis, x, stability):
    return orbit_from_hb(prob_system, basis, 1, x, stability=stability)


@single_threaded_call  # small dense LU/eig: BLAS threads cost 5-50x here (deafm.threads)
def approach_curve(system, Z, *, harmonics=7, method="hb", n_samples=None, stability="auto",
                   start=None, contact_gap=None, max_points=400, ds=0.01, ds_max=0.02,
                   progress=False, tol=1e-10) -> ApproachCurve:
    """The AM approach curve of ``system`` (protocol of :mod:`.protocol`, with ``at(Z=...)``) at
    its drive and Omega, over ``Z`` = (Z_far, Z_near) or an array of separations (m, :func:`z_range`).

    ``method`` "hb" (harmonic balance with ``harmonics`` H and ``n_samples`` AFT phases; shooting
    gives single orbits, not branches); ``stability`` as in :func:`.api.periodic_orbit`; ``start``
    a PeriodicOrbit at Z_far (default: the orbit nearest the static state there). The branch stops
    where the minimum gap falls to ``contact_gap`` (m; default the contact distance
    :data:`deafm.constants.CONTACT_GAP` for "vdw", none for "dmt", whose law is defined through
    contact). ``max_points``, ``ds``, ``ds_max`` (fraction of the Z range), ``tol``: the tracer's.
    """
    from .branches import trace_orbits

    check_system(system)
    if method != "hb":
        raise ValueError(f"method must be 'hb' for an approach curve (a continued branch; shooting "
                         f"gives single orbits), got {method!r}")
    Z_far, Z_near, cap = z_range(Z)
    Om = check_omega(system.Omega)
    if isinstance(max_points, bool) or not isinstance(max_points, (int, np.integer)) or max_points < 3:
        raise ValueError(f"max_points must be an integer >= 3, got {max_points!r}")
    law = _force_law(system)
    if contact_gap is None:
        contact_gap = CONTACT_GAP if law == "vdw" else -math.inf
    elif not isinstance(contact_gap, (int, float, np.floating)) or math.isnan(contact_gap):
        raise ValueError(f"contact_gap must be a number (m) or None, got {contact_gap!r}")
    if cap is not None:
        ds_max = min(ds_max, cap)
        ds = min(ds, ds_max)
    basis = real_basis(harmonics, n_samples)
    s_far = system.at(Z=Z_far, Omega=Om)
    if start is not None and int(start.info.get("subharmonic", 1)) != 1:
        raise ValueError("start must be a subharmonic-1 orbit (the AM response at the drive frequency)")
    x0 = _start(s_far, start, basis, 1, Om)
    br = trace_orbits(system, "Z", (Z_near, Z_far), x0, Z_far, basis, 1, Omega=Om, direction=-1,
                      ds=ds, ds_max=ds_max, max_points=max_points, stability=stability,
                      contact_gap=contact_gap, progress=progress, tol=tol)
    L = length_scale(system)
    obs = np.array([orbit_observables(o, L) for o in br.orbits]).reshape(-1, 4)
    obs[:, 1] = _unwrap(obs[:, 1])  # continuous along the branch (the first value in [-90, 270))
    folds, fold_obs = [], {}
    for (z, x), b in zip(br.info["fold_states"], [b for b in br.bifurcations if b.kind == "fold"]):
        o = _orbit_at(system.at(Z=z, Omega=Om), basis, x, "none")
        fold_obs[b.index] = (z, orbit_observables(o, L))
        folds.append((z, fold_obs[b.index][1][0]))
    bifs = [(b.kind, b.value, fold_obs[b.index][1][0] if b.kind == "fold" and b.index in fold_obs
             else float(np.interp(b.value, *_sorted_pair(br.values, obs[:, 0], b.index))))
            for b in br.bifurcations]
    ctx = _PathContext(system, Om, basis, stability, br, obs, fold_obs, L)
    app, last = sweep_path(ctx, "approach")
    ret, _ = sweep_path(ctx, "retract", start=last)
    info = {k: br.info[k] for k in ("n_steps", "n_rejected", "newton_iterations", "harmonics", "n_samples")}
    info.update(force_law=law, Z_far_m=Z_far, Z_near_m=Z_near, contact_gap_m=float(contact_gap)
                if math.isfinite(contact_gap) else "none")
    return ApproachCurve(Omega=Om, Z=br.values, amplitude=obs[:, 0], phase=obs[:, 1], min_gap=obs[:, 3],
                         mean_deflection=obs[:, 2], stable=br.stable, folds=folds, bifurcations=bifs,
                         approach=app, retract=ret, end_reason=br.end_reason, orbits=br.orbits, info=info)


def _sorted_pair(Z, y, i):
    """(Z, y) of the two branch points around index i, ordered in Z (for np.interp)."""
    j = min(i + 1, len(Z) - 1)
    pair = sorted([(Z[i], y[i]), (Z[j], y[j])])
    return [p[0] for p in pair], [p[1] for p in pair]


class _PathContext:
    """What :func:`sweep_path` needs of a traced branch."""

    def __init__(self, system, Omega, basis, stability, br, obs, fold_obs, L):
        self.system, self.Omega, self.basis, self.stability = system, Omega, basis, stability
        self.Z, self.stable, self.obs, self.L = np.asarray(br.values), np.asarray(br.stable), obs, L
        self.orbits, self.end_reason, self.fold_obs = br.orbits, br.end_reason, fold_obs
        self.bifs = br.bifurcations

    def landing(self, k, z):
        """The converged, stability-checked orbit at Z = z started between branch points k, k+1."""
        Z = self.Z
        w = (z - Z[k]) / (Z[k + 1] - Z[k])
        xa, xb = self.orbits[k].info["x"], self.orbits[k + 1].info["x"]
        s = self.system.at(Z=z, Omega=self.Omega)
        try:
            x, _ = solve_hb(s, self.basis, 1, (1.0 - w) * xa + w * xb)
            mu, _ = hb_multipliers(s, self.basis, 1, x, self.stability)
            o = orbit_from_hb(s, self.basis, 1, x, stability="none")
            return orbit_observables(o, self.L), (is_stable(mu) if mu.size else True)
        except (SolverError, ValueError):  # fall back on the interpolated observables
            return tuple((1.0 - w) * self.obs[k] + w * self.obs[k + 1]), True

    def departure(self, i, j, d):
        """(Z, observables, cause) where the stable state at i ends before j: a fold between them
        (its refined state), a located stability loss (observables interpolated to its Z), or an
        unrefined turn / unlocated loss (the point i itself)."""
        lo = min(i, j)
        if lo in self.fold_obs:
            z, ob = self.fold_obs[lo]
            return z, ob, "fold"
        for b in self.bifs:
            if b.index == lo and b.kind != "fold":
                dz = self.Z[j] - self.Z[i]
                w = min(max((b.value - self.Z[i]) / dz, 0.0), 1.0) if dz != 0 else 0.0
                return b.value, tuple((1 - w) * self.obs[i] + w * self.obs[j]), b.kind
        cause = "fold" if (self.Z[j] - self.Z[i]) * d <= 0 else "stability loss"
        return float(self.Z[i]), tuple(self.obs[i]), cause


def _landing_segment(ctx, z, i_dep, step, exclude):
    """The branch segment (k, k + 1) with both ends stable that brackets Z = z, nearest the
    departure index i_dep in the traversal direction ``step`` first, then the other way."""
    Z, st = ctx.Z, ctx.stable
    cands = [k for k in range(len(Z) - 1) if st[k] and st[k + 1] and k not in exclude
             and (Z[k] - z) * (Z[k + 1] - z) <= 0 and Z[k] != Z[k + 1]]
    if not cands:
        return None
    ahead = [k for k in cands if (k - i_dep) * step > 0]
    pool = ahead if ahead else cands
    return min(pool, key=lambda k: abs(k - i_dep))


def sweep_path(ctx, direction, start=None):
    """The states of a slow sweep along the branch in ``ctx`` (see the module docstring) and
    where it stopped: (ApproachPath, (index, step) of its last branch point or None).
    ``direction`` "approach": from the first branch point (Z_far) with Z falling; "retract": from
    ``start`` = (index, step) of the approach's end with Z rising (None: the approach did not
    reach Z_near, so there is no retract state: an empty path ending like the approach)."""
    Z, st, obs = ctx.Z, ctx.stable, ctx.obs
    n = len(Z)
    d = -1.0 if direction == "approach" else 1.0
    rows, jumps = [], []

    def add(z, ob, stable, jump=False):
        amp, phase, mean, gap = ob
        rows.append((float(z), amp, phase, gap, mean, bool(stable), bool(jump)))

    if direction == "approach":
        i, step = 0, 1
    elif start is None:
        return _path(direction, rows, jumps, "no stable state"), None
    else:
        i, step = start[0], -start[1]
    if not st[i]:
        return _path(direction, rows, jumps, "no stable state"), None
    add(Z[i], obs[i], True)
    end, used = "branch ended", set()
    for _ in range(4 * n):
        j = i + step
        if not 0 <= j < n:  # the branch ends here
            if direction == "retract" or ctx.end_reason == "range done":
                end = "range done"
            else:
                end = "contact" if ctx.end_reason == "contact" else "branch ended"
            break
        if min(i, j) not in ctx.fold_obs and st[j] and (Z[j] - Z[i]) * d > 0:
            add(Z[j], obs[j], True)
            i = j
            continue
        z, ob, cause = ctx.departure(i, j, d)
        add(z, ob, False)
        used.add(min(i, j))
        k = _landing_segment(ctx, z, i, step, used)
        if k is None:
            end = "no stable state"
            break
        ob2, ok = ctx.landing(k, z)
        add(z, ob2, ok, jump=True)
        jumps.append(Jump(float(z), float(ob[0]), float(ob2[0]), cause))
        step = 1 if (Z[k + 1] - Z[k]) * d > 0 else -1
        i = k if step == 1 else k + 1  # the next point visited is the far end of the segment
        used.add(k)
    return _path(direction, rows, jumps, end), ((i, step) if end == "range done" else None)


def _unwrap(deg):
    """Phases (deg) made continuous: each within 180 deg of its predecessor."""
    return np.degrees(np.unwrap(np.radians(np.asarray(deg, dtype=float))))


def _path(direction, rows, jumps, end) -> ApproachPath:
    cols = list(zip(*rows)) if rows else [()] * 7
    if rows:
        cols[2] = tuple(_unwrap(cols[2]))
    return ApproachPath(direction, *cols[:5], stable=cols[5], jump=cols[6], jumps=jumps, end=end)
