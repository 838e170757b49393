"""The periodic verbs, written once for any system of the protocol (:mod:`.protocol`).

* ``periodic_orbit`` -- one orbit by harmonic balance (:mod:`.hb`) or shooting (:mod:`.shooting`),
  with Floquet multipliers from Hill's method (:mod:`.hill`) or the monodromy matrix;
* ``frequency_response`` -- the branch over an Omega range (:mod:`.branches`), with switching at
  the first period doubling and branch point;
* ``continuation`` -- the branch in a Params field (:func:`.branches.check_parameter`) at fixed Omega.

A model's verbs (:class:`.verbs.PeriodicVerbs`) call these on its ``periodic_system()``.
"""

from __future__ import annotations

import numpy as np

from deafm.threads import single_threaded_call

from deafm.errors import SolverError

from .branches import branch_options, check_parameter, switch_branch, trace_orbits
from .hb import check_subharmonic, embed_static, solve_hb
from .orbits import (check_omega, check_start, coefficients_from_orbit, hb_basis, orbit_from_hb,
                     orbit_from_shooting, state0_hb)
from .protocol import check_system
from .results import PeriodicOrbit
from .shooting import solve_shooting

__all__ = ["periodic_orbit", "frequency_response", "continuation", "METHODS"]

METHODS = ("hb", "shooting")


def _check_method(method):
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")


@single_threaded_call  # small dense LU/eig: BLAS threads cost 5-50x here (deafm.threads)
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
    basis = hb_basis(system, harmonics, n_samples)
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
        return orbit_from_hb(sysO, basis, nu, x, stability=stability, info=info, n_steps=n_steps)
    y0 = state0_hb(np.reshape(x0, (2 * basis.H + 1, n)), Omega / nu)
    y, Phi, info = solve_shooting(sysO, nu, y0, n_steps=n_steps, stages=stages, tol=tol)
    return orbit_from_shooting(sysO, nu, y, Phi, info)


# -- branches ---------------------------------------------------------------------------------

def _check_range(name, rng):
    try:
        lo, hi = (float(v) for v in rng)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pair (lo, hi) of numbers, got {rng!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
        raise ValueError(f"{name} must be finite with lo < hi, got {rng!r}")
    return lo, hi


def _start(system, start, basis, nu, Omega):
    """HB coefficients to start a branch: the trivial response (from the static state) or a given
    orbit (``start``, checked by :func:`.orbits.check_start`)."""
    s = system.at(Omega=Omega)
    x0 = embed_static(s.static_state(), basis) if check_start(start) is None else \
        coefficients_from_orbit(start, system.n, basis, nu)
    x, _ = solve_hb(s, basis, nu, x0)
    return x


@single_threaded_call  # small dense LU/eig: BLAS threads cost 5-50x here (deafm.threads)
def frequency_response(system, Omega_range, *, harmonics=7, subharmonic=1, method="hb", start=None,
                       switch=True, n_samples=None, stability="auto", progress=False, trace=None,
                       **trace_options):
    """Pseudo-arclength branch in Omega over ``Omega_range`` = (lo, hi) by harmonic balance.

    The tracer's options: ``trace`` (a :class:`deafm.continuation.TraceOptions`, default
    :data:`deafm.periodic.branches.HB_TRACE`) changed by ``trace_options`` (max_points, ds, ds_max,
    tol, ...; :func:`deafm.periodic.branches.branch_options`).

    ``start=None``: the trivial response (the orbit nearest the static equilibrium) at lo, traced
    upward; a PeriodicOrbit: traced from its Omega towards hi (or lo if it sits at hi). With
    ``switch`` the first period doubling found starts the doubled-period branch and the first
    branch point the bifurcating branch of the same period (``branch.children``), so a sweep over
    a parametric tongue lands on the bifurcating branch.
    """
    check_system(system)
    opts = branch_options(trace, **trace_options)
    if method != "hb":
        raise ValueError(f"method must be 'hb' for a continued frequency response (shooting gives single "
                         f"orbits: periodic_orbit(method='shooting')), got {method!r}")
    lo, hi = _check_range("Omega_range", Omega_range)
    check_omega(lo)
    nu = check_subharmonic(subharmonic)
    basis = hb_basis(system, harmonics, n_samples)
    check_start(start)
    Om0 = lo if start is None else float(start.Omega)
    if not lo <= Om0 <= hi:
        raise ValueError(f"start.Omega = {Om0!r} must lie in Omega_range {Omega_range!r}")
    x0 = _start(system, start, basis, nu, Om0)
    direction = 1 if Om0 < hi else -1
    br = trace_orbits(system, "Omega", (lo, hi), x0, Om0, basis, nu, options=opts.replace(direction=direction),
                      stability=stability, progress=progress)
    if switch:
        _switch_children(system, br, basis, nu, (lo, hi), opts, dict(stability=stability, progress=progress))
    return br


def _switch_children(system, br, basis, nu, bounds, opts, verb_options):
    """Switch at the first period doubling and the first branch point of ``br`` (each) and trace
    each new branch from its first corrected point onwards (on a symmetric pitchfork the other
    side is the same orbit shifted or mirrored); they go to ``br.children``."""
    done = set()
    for b in br.bifurcations:
        if b.kind not in ("period-doubling", "branch-point") or b.kind in done:
            continue
        if b.kind == "period-doubling" and 2 * nu > 3:
            continue
        done.add(b.kind)
        try:
            i = b.index
            s_b = system.at(Omega=b.Omega)
            w = (b.value - br.values[i]) / (br.values[i + 1] - br.values[i])
            x_guess = (1 - w) * br.orbits[i].info["x"] + w * br.orbits[i + 1].info["x"]
            x_b, _ = solve_hb(s_b, basis, nu, x_guess)
            tangent = (br.orbits[i + 1].info["x"] - br.orbits[i].info["x"], br.values[i + 1] - br.values[i])
            x2, lam2, basis2, nu2 = switch_branch(system, b, x_b, basis, nu, tangent=tangent)
            d2 = 1 if lam2 >= b.value else -1
            child = trace_orbits(system, "Omega", bounds, x2, lam2, basis2, nu2, options=opts.replace(direction=d2),
                                 **verb_options)
            child.info["parent_bifurcation"] = b
            br.children.append(child)
        except (SolverError, ValueError, np.linalg.LinAlgError) as exc:
            br.info.setdefault("switch_failures", []).append(f"{b.kind} at Omega = {b.Omega!r}: {exc}")


@single_threaded_call  # small dense LU/eig: BLAS threads cost 5-50x here (deafm.threads)
def continuation(system, parameter, value_range, *, start=None, harmonics=7, subharmonic=1,
                 n_samples=None, stability="auto", progress=False, trace=None, **trace_options):
    """Pseudo-arclength branch in ``parameter`` (Omega, phi_ac, phi_dc, Z, c) over ``value_range``
    at the system's Omega, from ``start`` (a PeriodicOrbit: its H, sub-harmonic and the system's
    parameter value; None: the trivial response at the system's parameter value). The tracer's
    options as in :func:`frequency_response`."""
    check_system(system)
    opts = branch_options(trace, **trace_options)
    check_parameter(system, parameter)
    lo, hi = _check_range("value_range", value_range)
    check_start(start)
    if parameter == "Omega":
        return frequency_response(system, (lo, hi), harmonics=harmonics, subharmonic=subharmonic,
                                  start=start, n_samples=n_samples, stability=stability, progress=progress,
                                  switch=False, trace=opts)
    if start is not None:
        harmonics = int(start.info.get("harmonics", harmonics))
        subharmonic = int(start.info.get("subharmonic", subharmonic))
        n_samples = int(start.info.get("n_samples", n_samples or 0)) or None
        Om = float(start.Omega)
    else:
        Om = check_omega(system.Omega)
    nu = check_subharmonic(subharmonic)
    basis = hb_basis(system, harmonics, n_samples)
    if getattr(system, "params", None) is None:
        raise ValueError(f"parameter {parameter!r} is read from the system's params, and "
                         f"{type(system).__name__} has none (params=None): only Omega can be continued")
    lam0 = float(getattr(system.params, parameter))
    if not lo <= lam0 <= hi:
        raise ValueError(f"the system's {parameter} = {lam0!r} must lie in value_range {value_range!r}")
    x0 = _start(system, start, basis, nu, Om)
    return trace_orbits(system, parameter, (lo, hi), x0, lam0, basis, nu, Omega=Om,
                        options=opts.replace(direction=1 if lam0 < hi else -1), stability=stability,
                        progress=progress)
