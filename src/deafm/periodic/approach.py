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
from deafm.observables import first_harmonic
from deafm.threads import single_threaded_call

from .api import _start
from .branches import branch_options, trace_orbits
from .orbits import check_max_points, check_omega, check_start, hb_basis, hb_multipliers, orbit_from_hb
from .approach_result import ApproachCurve, ApproachPath, Jump
from .floquet import is_stable
from .hb import solve_hb
from .protocol import check_system, length_scale, singular_law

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
    """(first-harmonic amplitude |X_1|, phase lag behind cos(Omega t) in degrees in [0, 360), mean
    tip deflection, minimum gap) of a sub-harmonic-1 orbit, lengths in the orbit's units (m with
    Params): :func:`deafm.observables.first_harmonic` of its uniform tip samples over one period."""
    mean, amp, lag = first_harmonic(orbit.t, orbit.tip, orbit.Omega)
    return amp, lag, mean, float(orbit.min_gap)


@single_threaded_call  # small dense LU/eig: BLAS threads cost 5-50x here (deafm.threads)
def approach_curve(system, Z, *, harmonics=7, method="hb", n_samples=None, stability="auto",
                   start=None, contact_gap=None, progress=False, trace=None, **trace_options) -> ApproachCurve:
    """The AM approach curve of ``system`` (protocol of :mod:`.protocol`, with ``at(Z=...)``) at
    its drive and Omega, over ``Z`` = (Z_far, Z_near) or an array of separations (m, :func:`z_range`).

    ``method`` "hb" (harmonic balance with ``harmonics`` H and ``n_samples`` AFT phases; shooting
    gives single orbits, not branches); ``stability`` as in :func:`.api.periodic_orbit`; ``start``
    a PeriodicOrbit at Z_far (default: the orbit nearest the static state there). A branch stops
    where the minimum gap falls to ``contact_gap`` (m; default the contact distance
    :data:`deafm.constants.CONTACT_GAP` for "vdw", none for "dmt", whose law is defined through
    contact). The tracer's options as in :func:`.api.frequency_response` (``max_points`` per traced
    branch, at least 3; ``ds``, ``ds_max`` fractions of the Z range).

    The branch traced down from Z_far is branch 0. When the slow approach leaves it without
    reaching Z_near (a jump with no stable state of branch 0 to land on: with "dmt", typically the
    jump into contact of a soft cantilever), the orbit nearest the static state at Z_near (the
    contact state) is traced back up to Z_far as branch 1, and both sweeps use both branches.
    """
    check_system(system)
    if "max_points" in trace_options:
        check_max_points(trace_options["max_points"], 3)
    opts = branch_options(trace, **trace_options)
    if method != "hb":
        raise ValueError(f"method must be 'hb' for an approach curve (a continued branch; shooting "
                         f"gives single orbits), got {method!r}")
    Z_far, Z_near, cap = z_range(Z)
    Om = check_omega(system.Omega)
    check_start(start)
    law = _force_law(system)
    if contact_gap is None:
        contact_gap = CONTACT_GAP if law == "vdw" else -math.inf
    elif not isinstance(contact_gap, (int, float, np.floating)) or math.isnan(contact_gap):
        raise ValueError(f"contact_gap must be a number (m) or None, got {contact_gap!r}")
    if cap is not None:
        ds_max = min(opts.ds_max, cap)
        opts = opts.replace(ds_max=ds_max, ds=min(opts.ds, ds_max))
    if start is not None and int(start.info.get("subharmonic", 1)) != 1:
        raise ValueError("start must be a subharmonic-1 orbit (the AM response at the drive frequency)")
    basis = hb_basis(system, harmonics, n_samples)
    L = length_scale(system)

    def trace_z(z0, x0, direction):
        return trace_orbits(system, "Z", (Z_near, Z_far), x0, z0, basis, 1, Omega=Om,
                            options=opts.replace(direction=direction), stability=stability,
                            contact_gap=contact_gap, progress=progress)

    branches = [trace_z(Z_far, _start(system.at(Z=Z_far, Omega=Om), start, basis, 1, Om), -1)]
    ctx = _PathContext(system, Om, basis, stability, branches, L, (Z_near, Z_far))
    app, last = sweep_path(ctx, "approach")
    if app.end == "no stable state" and not singular_law(system.at(Z=Z_near, Omega=Om)):
        br1 = _near_branch(system, Om, basis, Z_near, ctx, trace_z)
        if br1 is not None:
            branches.append(br1)
            ctx = _PathContext(system, Om, basis, stability, branches, L, (Z_near, Z_far))
            app, last = sweep_path(ctx, "approach")
    ret, _ = sweep_path(ctx, "retract", start=last)
    info = {k: sum(b.info[k] for b in branches) for k in ("n_steps", "n_rejected", "newton_iterations")}
    info.update(harmonics=basis.H, n_samples=basis.N, force_law=law, Z_far_m=Z_far, Z_near_m=Z_near,
                contact_gap_m=float(contact_gap) if math.isfinite(contact_gap) else "none",
                n_branches=len(branches), branch_ends=", ".join(b.end_reason for b in branches))
    obs = ctx.obs
    return ApproachCurve(Omega=Om, Z=ctx.Z, amplitude=obs[:, 0], phase=obs[:, 1], min_gap=obs[:, 3],
                         mean_deflection=obs[:, 2], stable=ctx.stable, folds=ctx.folds,
                         bifurcations=ctx.bifurcations, approach=app, retract=ret,
                         end_reason=branches[0].end_reason, orbits=ctx.orbits, branch=ctx.branch, info=info)


def _near_branch(system, Om, basis, Z_near, ctx, trace_z):
    """Branch 1: the orbit nearest the static state at Z_near traced up to Z_far, or None when it
    cannot be found or is a state of branch 0 already (the same orbit at Z_near)."""
    try:
        x1 = _start(system.at(Z=Z_near, Omega=Om), None, basis, 1, Om)
    except (SolverError, ValueError):
        return None
    at_near = [k for k in range(len(ctx.Z)) if abs(ctx.Z[k] - Z_near) <= 1e-12 * abs(Z_near)]
    scale = max(float(np.max(np.abs(x1))), 1e-300)
    if any(np.max(np.abs(ctx.orbits[k].info["x"] - x1)) <= 1e-6 * scale for k in at_near):
        return None
    try:
        return trace_z(Z_near, x1, 1)
    except SolverError:
        return None


def _sorted_pair(Z, y, i):
    """(Z, y) of the two branch points around index i, ordered in Z (for np.interp)."""
    j = min(i + 1, len(Z) - 1)
    pair = sorted([(Z[i], y[i]), (Z[j], y[j])])
    return [p[0] for p in pair], [p[1] for p in pair]


class _PathContext:
    """The traced branches laid end to end (``branch`` the id per point; no segment joins the last
    point of one to the first of the next), their observables, folds and bifurcations."""

    def __init__(self, system, Omega, basis, stability, branches, L, bounds):
        self.system, self.Omega, self.basis, self.stability, self.L = system, Omega, basis, stability, L
        self.bounds = bounds
        self.Z = np.concatenate([b.values for b in branches])
        self.stable = np.concatenate([b.stable for b in branches])
        self.branch = np.concatenate([np.full(len(b), i) for i, b in enumerate(branches)])
        self.orbits = [o for b in branches for o in b.orbits]
        self.ends = [b.end_reason for b in branches]
        obs = [np.array([orbit_observables(o, L) for o in b.orbits]).reshape(-1, 4) for b in branches]
        for o in obs:
            o[:, 1] = _unwrap(o[:, 1])  # continuous along each branch (its first value in [0, 360))
        self.obs = np.concatenate(obs)
        self.fold_obs, self.folds, self.bifurcations, self.bifs = {}, [], [], []
        off = 0
        for b, ob in zip(branches, obs):
            for (z, x), f in zip(b.info["fold_states"], [f for f in b.bifurcations if f.kind == "fold"]):
                o = orbit_from_hb(system.at(Z=z, Omega=Omega), basis, 1, x, stability="none")
                self.fold_obs[off + f.index] = (z, orbit_observables(o, L))
            for f in b.bifurcations:
                i = off + f.index
                a = (self.fold_obs[i][1][0] if f.kind == "fold" and i in self.fold_obs
                     else float(np.interp(f.value, *_sorted_pair(b.values, ob[:, 0], f.index))))
                self.bifurcations.append((f.kind, f.value, a))
                self.bifs.append((f.kind, f.value, i))
                if f.kind == "fold":
                    self.folds.append((f.value, a))
            off += len(b)
        self.breaks = set(np.nonzero(np.diff(self.branch))[0])  # no segment (k, k + 1) there

    def landing(self, k, z):
        """The converged, stability-checked orbit at Z = z started between points k, k+1."""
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
        for kind, value, idx in self.bifs:
            if idx == lo and kind != "fold":
                dz = self.Z[j] - self.Z[i]
                w = min(max((value - self.Z[i]) / dz, 0.0), 1.0) if dz != 0 else 0.0
                return value, tuple((1 - w) * self.obs[i] + w * self.obs[j]), kind
        cause = "fold" if (self.Z[j] - self.Z[i]) * d <= 0 else "stability loss"
        return float(self.Z[i]), tuple(self.obs[i]), cause

    def end_at(self, i, d):
        """Why a sweep moving Z in direction d stops at the end point i of a branch."""
        target = self.bounds[0] if d < 0 else self.bounds[1]
        if abs(self.Z[i] - target) <= 1e-9 * (self.bounds[1] - self.bounds[0]):
            return "range done"
        reason = self.ends[int(self.branch[i])]
        return "contact" if reason == "contact" else "branch ended"


def _landing_segment(ctx, z, i_dep, step, exclude):
    """The segment (k, k + 1) with both ends stable that brackets Z = z, nearest the departure
    index i_dep in the traversal direction ``step`` first, then the other way."""
    Z, st = ctx.Z, ctx.stable
    cands = [k for k in range(len(Z) - 1) if st[k] and st[k + 1] and k not in exclude
             and k not in ctx.breaks and (Z[k] - z) * (Z[k + 1] - z) <= 0 and Z[k] != Z[k + 1]]
    if not cands:
        return None
    ahead = [k for k in cands if (k - i_dep) * step > 0]
    pool = ahead if ahead else cands
    return min(pool, key=lambda k: abs(k - i_dep))


def sweep_path(ctx, direction, start=None):
    """The states of a slow sweep over the branches of ``ctx`` (see the module docstring) and
    where it stopped: (ApproachPath, (index, step) of its last point or None).
    ``direction`` "approach": from the first point (Z_far) with Z falling; "retract": from
    ``start`` = (index, step) of the approach's end with Z rising (None: the approach did not
    reach Z_near, so there is no retract state: an empty path ending with "no stable state")."""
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
        if not 0 <= j < n or min(i, j) in ctx.breaks:  # this branch ends here
            end = ctx.end_at(i, d)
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
