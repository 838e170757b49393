"""Transient response of the FE beam, M u_tt + c M u_t + f(u, t) = F(t) (Eq. 19-20, 40).

Two integrators:

* ``scheme="generalized-alpha"`` (Chung & Hulbert 1993, J. Appl. Mech. 60:371): fixed step dt,
  spectral radius at infinity ``rho_inf`` in [0, 1],
  alpha_m = (2 rho_inf - 1)/(rho_inf + 1), alpha_f = rho_inf/(rho_inf + 1),
  gamma = 1/2 - alpha_m + alpha_f, beta = (1 - alpha_m + alpha_f)^2 / 4, balance
  M a_{n+1-alpha_m} + c M v_{n+1-alpha_f} + f(u_{n+1-alpha_f}, t_{n+1-alpha_f}) = F(t_{n+1-alpha_f}),
  solved for u_{n+1} by Newton with the exact tangent
  (1 - alpha_m)/(beta dt^2) M + c gamma (1 - alpha_f)/(beta dt) M + (1 - alpha_f) K_t
  in band storage (LAPACK dgbsv); the step itself is :class:`deafm_fe.alpha.GeneralizedAlpha`.
  rho_inf = 1 is the average-acceleration (midpoint) rule: no numerical damping, energy-conserving
  for the linear conservative beam; rho_inf < 1 damps the unresolved high modes. Second-order
  accurate for every rho_inf. The default dt is 1/100 of the first linearised period. Use it for
  long runs and for the undamped beam.

  The step asked for is the step taken: output at t = k dt. Only when Newton fails in a step (or
  the step ends past the contact distance) is that step cut in halves, locally, and the sub-steps
  grow back to dt; ``traj.info`` reports ``dt`` (asked), ``dt_min`` (the smallest sub-step used,
  equal to dt when nothing was cut) and ``n_step_cuts``. A Newton failure that persists down to
  dt / 2^30, or a step that cannot be covered in 2000 sub-steps, or a non-finite load ends the run
  with status -1 and a message saying which.

  Where the compiled step covers the system (:func:`deafm_fe.compiled.supports`) and no load hooks
  are set, runs of uncut steps are taken in blocks of up to 1024 in one compiled call
  (:func:`deafm_fe.compiled.ga_run`), giving the same states bit for bit as step by step. The step
  that fails, reaches the contact distance or diverges leaves the block and is handled as above.
  The energies of a block are computed at once (:func:`deafm_fe.energy.energy_block`). Measured
  at 32 elements, 200 steps: 1.9 ms without energies and 2.6 ms with them, against 3.8 ms and
  11.9 ms step by step.
* ``scheme="Radau"`` / ``"BDF"`` / any scipy ``solve_ivp`` method: the method of lines on
  y = (u, v), with the exact Jacobian [[0, I], [-M^{-1} K_t, -c I]] (the K_t part analytic and
  sparse; M^{-1} K_t is dense because the consistent mass is, so this path suits meshes of up to a
  few hundred DOFs). Error-controlled (``rtol``, ``atol``). An undamped beam has its high modes on
  the imaginary axis: Radau (A-stable, L-stable) handles them; BDF of order > 2 is not A-stable
  there and may need tiny steps or go unstable -- prefer Radau, or generalized-alpha.

Contact (docs/reference.md#e10): the run stops when the gap Z - w(1) falls to ``contact_gap`` (m)
and reports an Event with status 1. Generalized-alpha cuts the step that crosses it until the
crossing sub-step is at most dt / 2^12 and locates the crossing in it by cubic Hermite
interpolation of the tip motion; Newton iterates never cross the sample (their increments are
limited to 75 % of the mid-step gap), so reaching contact is never a solver failure. Measured on
Fig. 11 (8 elements, default dt = 1.52e-3): contact time within 1.4e-3 relative of dt = 1e-4.
The method of lines locates it on the solver's dense output.

Base drive and tip laws (docs/reference.md#base-excitation, #tip-sample-laws): the holder moves as
y_b(t) = Y cos(Omega t); the system carries its inertial load and the gap Z(t) - y_b(t) - w(1), at
the step's mid time in generalized-alpha. ``tip`` stays w(L), ``tip_abs`` = (y_b + w(1)) L and
``gap`` = Z(t) - ``tip_abs``. Under ``force_law="dmt"`` there is no contact event: a step that ends
on the other side of the kink g = a0 is redone to end at the crossing (located as the contact
crossing is, cubic Hermite tip motion and Brent); ``info["kinks"]`` counts the crossings (the method
of lines counts them with a non-terminal event; its error control resolves them). Measured on a
tapping run (8 elements, T/200, DMT, E* = 1 GPa): energy-balance defect 2.0e-3 of the energies in
play, 5.0e-4 at T/400 (tests/fe/test_base_dmt.py). Within a step a bounce back across a0 that
ends on the same side is not seen.
"""

from __future__ import annotations

import copy
import functools
import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from deafm import validate
from deafm.budget import StepBudget
from deafm.model import lift_f
from deafm.constants import BETA_1, CONTACT_GAP
from deafm.results import Event, Trajectory
from deafm.shapes import Modes, lifting_function as g_lift
from deafm.threads import single_threaded_call

from .alpha import GeneralizedAlpha, NewtonFailure, NonFiniteForce
from .banded import BandedLU
from .energy import ENERGY_KEYS, balance, energy_block
from .static import solve_static

__all__ = ["simulate", "initial_state", "GeneralizedAlpha", "first_mode_projection", "OPTIONS"]


_MOL_METHODS = ("Radau", "BDF", "LSODA", "RK45", "DOP853", "RK23")
#: Nondimensional tip deflection |w(1)| at which a run is stopped as diverged (one beam length).
DIVERGENCE_TIP = 1.0


def initial_state(fe, W0=None, w0=None, w0dot=None, Wdot0=0.0, state0=None):
    """(u0, v0) from the ROM amplitude W0 (w0 = phi_1 W0 + f(phi_1(1) W0) g, Eq. 21-26), from a
    callable w0(x) (L2 projection with the consistent mass), or the static equilibrium (None);
    w0dot likewise (default 0). ``state0 = (u0, v0)`` gives the coefficient vectors directly.

    Note: a shape that does not satisfy the semi-discrete balance at t = 0 (the ROM shape does not
    meet the natural tip condition of every formulation, nor the compatibility w^(4)(0) = 0 at the
    clamp) excites the high FE modes; generalized-alpha with rho_inf < 1 damps them, the method of
    lines resolves them down to ``atol`` (with small steps).
    """
    s = fe.system
    ops = s.ops
    if state0 is not None:
        if W0 is not None or w0 is not None or w0dot is not None or np.any(np.asarray(Wdot0) != 0):
            raise ValueError("state0 excludes W0, Wdot0, w0 and w0dot")
        u0, v0 = (np.array(a, dtype=float) for a in state0)
        if u0.shape != (s.n,) or v0.shape != (s.n,) or not (np.all(np.isfinite(u0)) and np.all(np.isfinite(v0))):
            raise ValueError(f"state0 must be two finite vectors of length {s.n} (free DOFs)")
        return u0, v0
    for name, val in (("W0", W0), ("Wdot0", Wdot0)):
        if np.ndim(val) == 0 and (name == "Wdot0" or val is not None) and (isinstance(val, (bool, np.bool_)) or not isinstance(val, (int, float, np.integer, np.floating))):
            raise ValueError(f"{name} must be a finite real number (the first-mode amplitude; the FE takes "
                             f"no arrays: give w0 / w0dot or state0 for other shapes), got {val!r}")
    if W0 is not None and w0 is not None:
        raise ValueError("give either W0 (ROM amplitude) or w0 (shape callable), not both")
    if W0 is None and np.any(np.asarray(Wdot0) != 0):
        raise ValueError(f"Wdot0 = {Wdot0!r} goes with W0 (W0=None starts at rest at the equilibrium; "
                         "for a velocity field give w0dot)")
    if W0 is not None:
        if np.ndim(W0) or np.ndim(Wdot0):
            raise ValueError(f"W0 and Wdot0 must be scalars for the FE (the first-mode amplitude), "
                             f"got {W0!r}, {Wdot0!r}; for other shapes give w0 / w0dot or state0")
        W0 = float(W0)
        Wd = float(Wdot0)
        if not (math.isfinite(W0) and math.isfinite(Wd)):
            raise ValueError(f"W0 and Wdot0 must be finite, got {W0!r}, {Wd!r}")
        phi, dphi, gx, dgx, tip1 = _first_mode_nodes(s.ops)
        w1 = tip1 * W0
        if not abs(w1) < DIVERGENCE_TIP:
            raise ValueError(f"W0 = {W0!r} puts the tip {abs(w1):.6g} beam lengths away: |phi_1(1) W0| must be "
                             f"< {DIVERGENCE_TIP:g} (the divergence limit; the model is one of small deflections)")
        f0 = float(lift_f(s.nd, w1)) if s.eta3 else 0.0
        f1 = float(lift_f(s.nd, w1, 1)) if s.eta3 else 0.0
        u0 = ops.interpolate(lambda x: phi * W0 + f0 * gx, lambda x: dphi * W0 + f0 * dgx)
        fd = f1 * tip1 * Wd
        v0 = ops.interpolate(lambda x: phi * Wd + fd * gx, lambda x: dphi * Wd + fd * dgx)
        if w0dot is not None:
            raise ValueError("w0dot goes with w0; with W0 give Wdot0")
        return u0, v0
    lu = BandedLU(s.M_band)

    def project(fun, name):
        if not callable(fun):
            raise ValueError(f"{name} must be a callable of x in [0, 1], got {fun!r}")
        val = np.broadcast_to(np.asarray(fun(ops.xq), dtype=float), ops.xq.shape)
        if not np.all(np.isfinite(val)):
            raise ValueError(f"{name}(x) must be finite on [0, 1]")
        return lu.solve(ops.load_vector(val))

    u0 = fe.equilibrium().u if w0 is None else project(w0, "w0")
    v0 = np.zeros(s.n) if w0dot is None else project(w0dot, "w0dot")
    return u0, v0


@functools.lru_cache(maxsize=1)
def _mode1():
    return Modes(1)


def _first_mode_nodes(ops):
    """phi_1, phi_1', g, g' at the free nodes and phi_1(1), computed once per mesh (kept on ops):
    the Hermite interpolation data of the ROM's initial shape (Eq. 21-26)."""
    out = getattr(ops, "_first_mode_nodes", None)
    if out is None:
        m, x = _mode1(), ops.nodes[1:]
        out = (m(x, 0)[0], m(x, 1)[0], g_lift(x, 0), g_lift(x, 1), float(m.tip(0)[0]))
        ops._first_mode_nodes = out
    return out


def first_mode_projection(fe):
    """(p1, Y1): W = p1 . u - f(w1) Y1 is int (w - f g) phi_1 dx (phi_1 orthonormal, Eq. 26);
    computed once per mesh (kept on the operators)."""
    ops = fe.system.ops
    out = getattr(ops, "_first_mode_projection", None)
    if out is None:
        phi = _mode1()(ops.xq.ravel(), 0)[0].reshape(ops.xq.shape)
        p1 = ops.load_vector(phi)
        p1.setflags(write=False)
        out = ops._first_mode_projection = (p1, float(np.sum(ops.dx * phi * g_lift(ops.xq, 0))))
    return out[0].copy(), out[1]


class _Recorder:
    """Collects the output series of a run (t, tip, W, Wdot, energies, snapshots)."""

    def __init__(self, fe, energy: bool, snapshots, store_states: bool):
        self.fe, self.s = fe, fe.system
        self.p1, self.Y1 = first_mode_projection(fe)
        self.energy = energy
        self.snap_every = snapshots
        self.store_states = store_states
        self.t, self.w1, self.pu, self.pvel, self.vtip = [], [], [], [], []
        self.terms = {k: [] for k in ENERGY_KEYS}
        self.pd, self.pv, self.pf = [], [], []
        self.Q, self.Qd, self.snaps_t, self.snaps_u = [], [], [], []
        self.count = 0

    @property
    def needs_states(self) -> bool:
        """Whether :meth:`add` needs every state (energy, snapshots, stored states), not only
        the scalar series of :meth:`extend`."""
        return bool(self.energy or self.snap_every or self.store_states)

    def extend(self, rows):
        """Append the scalar series of several outputs at once, rows (m, 5) = (t, w(1), p1 . u,
        p1 . v, w_t(1)) (only when :attr:`needs_states` is False)."""
        if self.needs_states:
            raise ValueError("this recorder needs every state (energy, snapshots or store_states): use add()")
        for lst, col in zip((self.t, self.w1, self.pu, self.pvel, self.vtip), rows.T):
            lst.extend(col.tolist())
        self.count += len(rows)

    def _add_energies(self, e):
        """Append the energies and powers of :func:`deafm_fe.energy.energy_block` (any number of states)."""
        for k in ENERGY_KEYS:
            self.terms[k].extend(e[k].tolist())
        self.pd.extend(e["power_damping"].tolist())
        self.pv.extend(e["power_voltage"].tolist())
        self.pf.extend(e["power_load"].tolist())

    def add_block(self, t, U, V):
        """:meth:`add` for m states at once, t (m,), U, V (m, n), with the energies of
        :func:`deafm_fe.energy.energy_block` (equal to add's to round-off)."""
        s = self.s
        m = len(t)
        self.t.extend(np.asarray(t, dtype=float).tolist())
        self.w1.extend(U[:, s.tip].tolist())
        self.pu.extend((U @ self.p1).tolist())
        self.pvel.extend((V @ self.p1).tolist())
        self.vtip.extend(V[:, s.tip].tolist())
        if self.energy:
            self._add_energies(energy_block(s, t, U, V))
        if self.store_states:
            self.Q.extend(U.copy())
            self.Qd.extend(V.copy())
        if self.snap_every:
            for i in range(m):
                if (self.count + i) % self.snap_every == 0:
                    self.snaps_t.append(float(t[i]))
                    self.snaps_u.append(U[i].copy())
        self.count += m

    def add(self, t, u, v):
        s = self.s
        self.t.append(t)
        self.w1.append(u[s.tip])
        # W = p1 . u - f(w1) Y1 and its rate: the lift f (Eq. 22) for all outputs at once in result()
        self.pu.append(self.p1 @ u)
        self.pvel.append(self.p1 @ v)
        self.vtip.append(v[s.tip])
        if self.energy:
            self._add_energies(energy_block(s, [t], u[None], v[None]))
        if self.store_states:
            self.Q.append(u.copy())
            self.Qd.append(v.copy())
        if self.snap_every and self.count % self.snap_every == 0:
            self.snaps_t.append(t)
            self.snaps_u.append(u.copy())
        self.count += 1

    def result(self, event, status, message, info):
        s, L = self.s, self.s.params.L
        t = np.asarray(self.t)
        w1 = np.asarray(self.w1)
        yb = s.nd.base(t) if s.Y != 0.0 else 0.0
        Zb = s.separation(t) - yb  # holder-frame separation Z(t) - y_b(t)
        f0 = lift_f(s.nd, w1, Z=Zb) if s.has_tip else 0.0
        f1 = lift_f(s.nd, w1, 1, Z=Zb) if s.has_tip else 0.0
        W = np.asarray(self.pu) - f0 * self.Y1
        Wd = np.asarray(self.pvel) - f1 * np.asarray(self.vtip) * self.Y1
        energy = None
        if self.energy:
            energy = balance(s, t, self.terms, self.pd, self.pv, self.pf)
        snaps = None
        if self.snap_every:
            snaps = {"t": np.asarray(self.snaps_t), "u": np.asarray(self.snaps_u), "x": s.nodes,
                     "w": np.asarray([np.concatenate(([0.0], q[0::2])) for q in self.snaps_u])}
        return Trajectory(
            t=t, W=W, Wdot=Wd, tip=w1 * L,
            gap=(s.separation(t) - yb - w1) * L, tip_abs=(w1 + yb) * L,
            event=event, params=s.params, status=status, message=message, info=info,
            Q=np.asarray(self.Q).T if self.store_states else None,
            Qdot=np.asarray(self.Qd).T if self.store_states else None, energy=energy, snapshots=snaps)


def _default_dt(fe, u0):
    try:
        om = fe.frequencies(1, about=u0 if fe.system.has_loads else None)
    except Exception:  # noqa: BLE001 - fall back to the bare beam
        om = np.array([math.sqrt(fe.system.eta) * BETA_1**2])
    om1 = float(np.real(om[0]))
    if not om1 > 0:
        om1 = math.sqrt(fe.system.eta) * BETA_1**2
    return 2.0 * math.pi / om1 / 100.0


from .system import MAX_STEPS  # noqa: E402 -- the budget, defined where the CLI can read it without importing the integrators

#: Options of :func:`simulate` beyond the shared W0, Wdot0, contact_gap, with their defaults.
OPTIONS = {"dt": None, "w0": None, "w0dot": None, "state0": None, "scheme": "generalized-alpha",
           "rho_inf": 1.0, "rtol": 1e-8, "atol": 1e-14, "energy": True, "snapshots": None,
           "store_states": False, "newton_tol": 1e-10, "max_newton": 25, "max_step": np.inf,
           "progress": None, "Z_ramp": None, "max_steps": MAX_STEPS}
#: Options of the ROM's simulate that the FE cannot honour (named in the ValueError).
_ROM_ONLY = ("model", "method", "t_eval", "keep_constant", "keep_vac2")


def _options(options):
    """The FE options with defaults filled in; ValueError for a ROM-only or unknown option."""
    for name in options:
        if name in _ROM_ONLY:
            hint = " (the FE integrates the full PDE; its time integrator is chosen by scheme=)" \
                if name in ("model", "method") else ""
            raise ValueError(f"the FE cannot honour {name}={options[name]!r}: it is an option of the ROM "
                             f"(ROM.simulate){hint}; FE options are {sorted(OPTIONS)}")
        if name not in OPTIONS:
            raise ValueError(f"unknown FE simulate option {name!r}; allowed: W0, Wdot0, contact_gap, "
                             f"{', '.join(sorted(OPTIONS))}")
    return dict(OPTIONS, **options)


@single_threaded_call  # the whole run with one-thread BLAS: banded kernels lose to threads
def simulate(fe, t_end, *, W0=None, Wdot0=0.0, contact_gap=CONTACT_GAP, **options):
    """Integrate from t = 0 to ``t_end`` (nondimensional); returns a Trajectory (module docstring).

    ``W0`` (+``Wdot0``): the ROM's initial amplitude; ``w0``/``w0dot``: callables of x; neither:
    at rest at the static equilibrium; ``state0``: coefficient vectors (u0, v0) (see
    :func:`initial_state`). ``energy``: record the balance of :mod:`deafm_fe.energy`.
    ``snapshots``: store u every that many outputs. ``store_states``: keep all u, v in Q, Qdot.
    ``dt`` fixed step (generalized-alpha; default T1/100) or initial step (method of lines).
    ``scheme``, ``rho_inf``, ``newton_tol``, ``max_newton`` (generalized-alpha), ``rtol``, ``atol``,
    ``max_step`` (method of lines). ``progress``: None or a callable ``progress(t / t_end)``, called
    once per step, or once per block of steps taken in one compiled call (at least every 1 % of
    the run; :class:`deafm.progress.Progress`). ``Z_ramp``: None or (Z_start, Z_end) in metres,
    the tip-sample separation moving linearly from Z_start at t = 0 to Z_end at ``t_end`` (approach
    or retract; the start is the equilibrium at Z_start unless an initial state is given).
    Under ``force_law="dmt"`` there is no contact event (``contact_gap`` must stay the default) and
    the steps are cut to end where the gap crosses a0 (:func:`_advance`; ``info["kinks"]``). A ROM option (model, method, t_eval, ...) or
    an unknown one raises ValueError. ``max_steps``: the budget of time steps (:data:`MAX_STEPS`):
    generalized-alpha refuses a run of more steps before it starts (ValueError naming it), the
    method of lines ends at the budget with status -1 and a message naming it.
    """
    o = _options(options)
    dt, w0, w0dot, state0, scheme = o["dt"], o["w0"], o["w0dot"], o["state0"], o["scheme"]
    rho_inf, rtol, atol, energy, snapshots = o["rho_inf"], o["rtol"], o["atol"], o["energy"], o["snapshots"]
    store_states, newton_tol, max_newton, max_step = (o["store_states"], o["newton_tol"], o["max_newton"],
                                                      o["max_step"])
    t_end = validate.positive("t_end", t_end)
    max_steps = validate.integer_at_least("max_steps", o["max_steps"], 1, "an integer >= 1 (the budget of time steps)")
    if dt is not None:
        dt = validate.positive("dt", dt, "a finite number > 0 or None (T1/100)")
        if scheme == "generalized-alpha":  # the step count is known: refused before anything runs
            _check_step_count(t_end, dt, max_steps)
    contact_event = fe.system.contact_event
    if not contact_event and contact_gap != CONTACT_GAP:
        raise ValueError(f"contact_gap = {contact_gap!r} has no meaning with force_law={fe.system.law.name!r} "
                         f"(runs go through contact, no contact event): leave it at the default {CONTACT_GAP!r} m")
    contact_gap = validate.positive("contact_gap", contact_gap, "a finite number > 0 (metres)")
    if snapshots is not None:
        validate.integer_at_least("snapshots", snapshots, 1, "a positive integer or None")
    rtol = validate.number("rtol", rtol, "a number in [100 eps, 1)", lo=100 * np.finfo(float).eps, hi=1.0, hi_open=True)
    atol = validate.positive("atol", atol)
    newton_tol = validate.number("newton_tol", newton_tol, "a number in (0, 1) (relative)", lo=0.0, hi=1.0,
                                 lo_open=True, hi_open=True)
    validate.number("max_step", max_step, "a number > 0 (inf: unbounded)", lo=0.0, lo_open=True, finite=False)
    validate.integer_at_least("max_newton", max_newton, 1, "an integer >= 1 (Newton iterations per step)")
    validate.number("rho_inf", rho_inf, "a number in [0, 1]", lo=0.0, hi=1.0)
    validate.flag("energy", energy)
    validate.flag("store_states", store_states)
    if not isinstance(scheme, str):
        raise ValueError(f"scheme must be 'generalized-alpha' or one of {sorted(_MOL_METHODS)}, got {scheme!r}")
    s = fe.system
    L = s.params.L
    gc = contact_gap / L
    Z_ramp = o["Z_ramp"]
    if Z_ramp is not None:
        s = _ramped(s, Z_ramp, t_end, gc)
        if W0 is None and w0 is None and state0 is None:  # at rest at the equilibrium at Z_start
            v_start = np.zeros(s.n) if w0dot is None else initial_state(fe, w0=np.zeros_like, w0dot=w0dot)[1]
            state0, w0dot = (solve_static(s, None, 0.0)[0], v_start), None
    u0, v0 = initial_state(fe, W0, w0, w0dot, Wdot0, state0)
    if contact_event and not s.tip_gap(u0, 0.0) > gc:
        raise ValueError(f"the initial state puts the tip within the contact distance: the initial gap must be "
                         f"> contact_gap = {contact_gap!r} m, got {float(s.tip_gap(u0, 0.0) * L)!r} m")
    if not abs(float(u0[s.tip])) < DIVERGENCE_TIP:
        raise ValueError(f"the initial state puts the tip {abs(float(u0[s.tip])):.6g} beam lengths away: "
                         f"|w(1)| must be < {DIVERGENCE_TIP:g} (the divergence limit; the model is one of small "
                         "deflections)")
    if scheme not in _MOL_METHODS and scheme != "generalized-alpha":
        raise ValueError(f"scheme must be 'generalized-alpha' or one of {sorted(_MOL_METHODS)}, got {scheme!r}")
    progress = validate.callable_or_none("progress", o["progress"], "None or a callable progress(fraction)")
    rec = _Recorder(fe, energy, snapshots, store_states)
    rec.s = s  # the system of this run (with the Z ramp, if any)
    if scheme == "generalized-alpha":
        if dt is None:
            dt = _default_dt(fe, u0)
            _check_step_count(t_end, dt, max_steps)
        tr = _run_alpha(fe, rec, u0, v0, t_end, dt, rho_inf, gc, newton_tol, max_newton, progress)
    else:
        tr = _run_mol(fe, rec, u0, v0, t_end, dt, scheme, rtol, atol, gc, max_step, progress, max_steps)
    tr.info["max_steps"] = max_steps
    tr.info.setdefault("budget_used_up", False)
    return tr


def _n_alpha_steps(t_end, dt):
    return max(1, int(math.ceil(t_end / dt - 1e-9)))  # dt > t_end: one step to t_end


def _check_step_count(t_end, dt, max_steps):
    """ValueError when generalized-alpha's ceil(t_end / dt) steps exceed the budget ``max_steps``."""
    n = t_end / dt  # a float: 1 / 1e-300 is no integer to build
    if n > max_steps and _n_alpha_steps(t_end, dt) > max_steps:
        raise ValueError(f"t_end = {t_end:.6g} takes {n:.3g} steps of dt = {dt:.3g}, more than the budget max_steps = "
                         f"{max_steps} (each step an output sample); pass a larger max_steps (CLI: --max-steps), a "
                         "larger dt or a shorter t_end")


def _ramped(system, Z_ramp, t_end, gc):
    """A copy of ``system`` whose separation follows Z_ramp = (Z_start, Z_end) (metres) over [0, t_end]."""
    L = system.params.L
    ok = isinstance(Z_ramp, (tuple, list, np.ndarray)) and len(Z_ramp) == 2 and all(
        not isinstance(z, (bool, np.bool_)) and isinstance(z, (int, float, np.integer, np.floating))
        and math.isfinite(z) and z > 0 for z in Z_ramp)
    if not ok:
        raise ValueError(f"Z_ramp must be None or (Z_start, Z_end), two finite separations > 0 in metres, "
                         f"got {Z_ramp!r}")
    z0, z1 = (float(z) / L for z in Z_ramp)
    if system.contact_event and not z0 - system.Y > gc:
        raise ValueError(f"Z_ramp = {Z_ramp!r}: with force_law={system.law.name!r} the start Z_start - y_base must be > "
                         f"contact_gap = {gc * L!r} m (out of contact), got {(z0 - system.Y) * L!r} m")
    s = copy.copy(system)
    s.Z_ramp = (z0, z1, float(t_end))
    return s


def _divergence_event(s, t, u):
    L = s.params.L
    return Event("divergence", t, float(s.tip_gap(u, t) * L),
                 f"diverged: the tip deflection |w(L)| grew to {abs(float(u[s.tip])):.3g} beam lengths "
                 f"(L = {L:.6g} m) at t = {t:.10g}: the motion is unbounded from this initial state, far "
                 "outside the small-deflection model (Eq. 19); the run was stopped there")


def _run_alpha(fe, rec, u0, v0, t_end, dt, rho_inf, gc, newton_tol, max_newton, progress=None):
    s = rec.s
    dt = float(dt)
    ga = GeneralizedAlpha(s, rho_inf, newton_tol, max_newton)
    lu = BandedLU(s.M_band)
    u, v = u0, v0
    F0 = s.applied_force(0.0) if s.has_applied else 0.0
    a = lu.solve(F0 - s.c * (s.M @ v) - s.internal_force(u, 0.0))
    rec.add(0.0, u, v)
    n_steps = _n_alpha_steps(t_end, dt)  # checked against the budget by simulate
    event, status, message = None, 0, "reached t_end"
    cuts = {"n_cuts": 0, "dt_min": dt, "kinks": 0, "at_kink": False,
            "side": 1 if s.kink is None or s.tip_gap(u0, 0.0) >= s.kink else -1}
    t = 0.0
    fast = ga.compiled and not s.has_loads and _CHUNK_STEPS > 0  # uncut steps in compiled calls (_run_compiled)
    chunk = max(1, min(_CHUNK_STEPS, _CHUNK_VALUES // (2 * s.n)))
    if progress is not None:  # a report at least every 1 % of the run
        chunk = max(1, min(chunk, n_steps // 100))
    k = 0
    while k < n_steps:
        if fast:
            reason, m, state, t_fast = _run_compiled(ga, s, rec, u, v, a, k, min(n_steps, k + chunk), dt,
                                                     t_end, gc)
            if m:
                (u, v, a), t, k = state, t_fast, k + m
            if reason == 3:
                event = _divergence_event(s, t, u)
                status, message = 1, event.message
                break
            if m and progress is not None:
                progress(t / t_end)
            if reason == 0:
                continue
            # reason 1 or 2: step k failed or reaches contact; _advance takes it (cuts, contact)
        t_next = min((k + 1) * dt, t_end)
        out = _advance(ga, s, t, u, v, a, t_next, dt, gc, cuts)
        if isinstance(out, str):
            status, message = -1, out
            break
        if isinstance(out, Event):
            event = out
            status, message = 1, out.message
            rec.add(out.t, *cuts.pop("event_state"))
            break
        u, v, a = out
        t = t_next
        k += 1
        rec.add(t, u, v)
        if not abs(float(u[s.tip])) < DIVERGENCE_TIP:
            event = _divergence_event(s, t, u)
            status, message = 1, event.message
            break
        if progress is not None:
            progress(t / t_end)
    info = {"n_steps": len(rec.t) - 1, "dt": dt, "dt_min": cuts["dt_min"], "n_step_cuts": cuts["n_cuts"],
            "rho_inf": rho_inf, "scheme": "generalized-alpha",
            "newton_iterations": int(np.sum(ga.newton_history)),
            "max_newton_iterations": int(np.max(ga.newton_history)) if ga.newton_history else 0,
            "n_dof": int(s.n), "formulation": s.formulation}
    _law_info(s, info, cuts["kinks"])
    return rec.result(event, status, message, info)


#: steps per compiled call of the fast loop (a Ctrl-C waits for the call: ~10 ms at 32 elements;
#: 0: every step through _advance), and the state values kept per call when the recorder needs
#: every state (energy, snapshots)
_CHUNK_STEPS = 1024
_CHUNK_VALUES = 1 << 21


def _run_compiled(ga, s, rec, u, v, a, k0, k1, dt, t_end, gc):
    """Steps k0 .. k1 - 1 by :meth:`GeneralizedAlpha.run_compiled`, recorded: the steps
    :func:`_advance` takes when nothing is cut (same calls of the same compiled step, so the same
    states bit for bit). Returns (reason, accepted steps, (u, v, a), t) (compiled.ga_run's reasons)."""
    af = ga.af
    if s._steady_V is not None:
        bV = np.array([s.beta2 * s._steady_V])
    else:  # beta2 V(t_mid) per step, with the step times of _run_alpha and _advance
        bV = np.empty(k1 - k0)
        for m, k in enumerate(range(k0, k1)):
            t0, t1 = min(k * dt, t_end), min((k + 1) * dt, t_end)
            bV[m] = s.beta2 * s.voltage(t0 + (1.0 - af) * (t1 - t0))
    keep = rec.needs_states
    reason, m, state, rows, states = ga.run_compiled(u, v, a, k0, k1, dt, t_end, bV, gc, rec.p1, keep)
    if keep:
        rec.add_block(rows[:, 0], states[:, 0], states[:, 1])
    else:
        rec.extend(rows)
    t = float(rows[m - 1, 0]) if m else min(k0 * dt, t_end)
    return reason, m, state, t


def _law_info(s, info, kinks):
    """Add the tip law, the kink count (a law with a kink) and the Z ramp (metres) to a run's info."""
    info["force_law"] = s.nd.force_law
    if s.kink is not None:
        info["kinks"] = int(kinks)
    if s.Z_ramp is not None:
        info["Z_ramp"] = (s.Z_ramp[0] * s.params.L, s.Z_ramp[1] * s.params.L)


# step cutting: a failed Newton solve halves the sub-step down to dt / 2^_MAX_CUTS; a sub-step that
# ends at or past the contact distance is halved until it is at most dt / 2^_EVENT_CUTS long, and
# the crossing is then located inside it (cubic Hermite interpolation of the tip motion).
_MAX_CUTS = 30
_EVENT_CUTS = 12
_MAX_ATTEMPTS = 2000  # sub-step attempts per step of dt: a run that creeps ends as a failure


def _advance(ga, s, t, u, v, a, t_next, dt, gc, cuts):
    """Advance from t to t_next in sub-steps, halving on Newton failure or on a contact crossing.

    Returns (u, v, a) at t_next, an Event (state at the event in ``cuts['event_state']``), or a
    failure message (str) when Newton fails even at the smallest sub-step.
    """
    L = s.params.L
    h = t_next - t
    h_min, h_event = dt * 2.0**-_MAX_CUTS, dt * 2.0**-_EVENT_CUTS
    for _ in range(_MAX_ATTEMPTS):
        try:
            u1, v1, a1, _ = ga.step(t, u, v, a, h)
            failure = None
        except NonFiniteForce as exc:
            return f"step at t = {t:.10g} failed: {exc}"
        except (NewtonFailure, np.linalg.LinAlgError) as exc:
            failure = str(exc)
        crossed = failure is None and s.contact_event and not s.tip_gap(u1, t + h) > gc
        if failure is not None or (crossed and h > h_event):
            cuts["at_kink"] = False
            if 0.5 * h < h_min:
                return (f"step at t = {t:.10g} failed: Newton did not converge even at dt = {h:.3e} "
                        f"({_MAX_CUTS} halvings of dt = {dt:.3e}): {failure}")
            h *= 0.5
            cuts["n_cuts"] += 1
            cuts["dt_min"] = min(cuts["dt_min"], h)
            continue
        if crossed:
            te, ue, ve = _locate_contact(s, t, u, v, u1, v1, h, gc)
            cuts["event_state"] = (ue, ve)
            return Event("contact", te, gc * L, f"tip reached the contact distance {gc * L:.4g} m "
                         f"(gap = Z - w(L)) at t = {te:.10g}")
        if s.kink is not None and _kink_cut(s, t, u, v, u1, v1, h, h_event, cuts):
            h *= cuts.pop("kink_fraction")  # redo the step so that it ends at the crossing of g = a0
            continue
        t, u, v, a = t + h, u1, v1, a1
        remaining = t_next - t
        if remaining <= 1e-9 * dt:
            return u, v, a
        h = min(2.0 * h, remaining)  # grow back after a cut
        if remaining - h <= 1e-9 * dt:
            h = remaining
    return (f"step at t = {t:.10g} failed: {_MAX_ATTEMPTS} cut sub-steps did not cover the step "
            f"of dt = {dt:.3e} (smallest {cuts['dt_min']:.3e})")


def _hermite_gap(s, t, u, v, u1, v1, h, level):
    """gap(x) - level on [0, 1] over the step [t, t + h]: cubic Hermite tip motion, exact y_b, Z(t)."""
    w0_, w1_ = u[s.tip], u1[s.tip]
    d0, d1 = v[s.tip] * h, v1[s.tip] * h

    def gap_at(x):
        h00, h10 = 2 * x**3 - 3 * x**2 + 1, x**3 - 2 * x**2 + x
        h01, h11 = -2 * x**3 + 3 * x**2, x**3 - x**2
        tx = t + x * h
        return s.separation(tx) - s.base(tx) - (h00 * w0_ + h10 * d0 + h01 * w1_ + h11 * d1) - level

    return gap_at


def _kink_cut(s, t, u, v, u1, v1, h, h_event, cuts):
    """DMT step control at the kink g = a0 (docs/reference.md#tip-sample-laws): True (with
    ``cuts['kink_fraction']``) when the step from t to t + h crosses a0 and must be redone to end at
    the crossing, located like the contact event (cubic Hermite tip motion, Brent). A step that was
    cut so (``cuts['at_kink']``), or whose crossing lies within h_event of its start, is accepted
    and counted in ``cuts['kinks']``; the side of a0 the motion is on is carried in ``cuts['side']``."""
    side1 = 1 if s.tip_gap(u1, t + h) >= s.kink else -1
    if cuts["at_kink"]:
        cuts["at_kink"] = False
        cuts["side"] = -cuts["side"]
        cuts["kinks"] += 1
        return False
    if side1 == cuts["side"]:
        return False
    gap_at = _hermite_gap(s, t, u, v, u1, v1, h, s.kink)
    g0, g1 = gap_at(0.0), gap_at(1.0)
    if g0 * g1 < 0:
        x = brentq(gap_at, 0.0, 1.0, xtol=1e-14)
        if x * h > h_event and x < 1.0 - 1e-9:
            cuts["kink_fraction"] = x
            cuts["at_kink"] = True
            return True
    cuts["side"] = side1  # the crossing is at an end of the step (or not bracketed): accept it
    cuts["kinks"] += 1
    return False


def _locate_contact(s, t, u, v, u1, v1, h, gc):
    """Time and state where the gap reaches gc inside [t, t + h] (cubic Hermite tip motion)."""
    gap_at = _hermite_gap(s, t, u, v, u1, v1, h, gc)
    x = brentq(gap_at, 0.0, 1.0, xtol=1e-14) if gap_at(0.0) > 0 else 0.0
    ue = u + x * (u1 - u)
    te = t + x * h
    ue[s.tip] = s.separation(te) - s.base(te) - gc
    ve = v + x * (v1 - v)
    return te, ue, ve


def _run_mol(fe, rec, u0, v0, t_end, dt, method, rtol, atol, gc, max_step, progress=None, max_steps=MAX_STEPS):
    s = rec.s
    L = s.params.L
    n = s.n
    lu = BandedLU(s.M_band)
    nfe = {"f": 0, "j": 0}

    def fun(t, y):
        nfe["f"] += 1
        if progress is not None:
            progress(t / t_end)
        u, v = y[:n], y[n:]
        rhs = -s.internal_force(u, t) - s.c * (s.M @ v)
        if s.has_applied:
            rhs += s.applied_force(t)
        return np.concatenate((v, lu.solve(rhs)))

    def jac(t, y):
        nfe["j"] += 1
        Kt = s.stiffness_tangent(y[:n], t, fmt="dense")
        J = np.zeros((2 * n, 2 * n))
        J[:n, n:] = np.eye(n)
        J[n:, :n] = -lu.solve(Kt)
        J[n:, n:] = -s.c * np.eye(n)
        return J

    def contact(t, y):
        return s.tip_gap(y[:n], t) - gc if s.contact_event else 1.0

    def kink(t, y):  # the crossings of the law's kink, counted (the error control resolves them)
        return s.tip_gap(y[:n], t) - s.kink if s.kink is not None else 1.0

    kink.terminal = False

    contact.terminal = True
    contact.direction = -1

    def divergence(t, y):
        return DIVERGENCE_TIP - abs(y[s.tip])

    divergence.terminal = True
    divergence.direction = -1
    options = {} if method in ("RK45", "DOP853", "RK23") else {"jac": jac}
    budget = StepBudget(max_steps, t_end)
    with np.errstate(under="ignore"):  # scipy's step-size logic takes nextafter(0): harmless underflow
        sol = solve_ivp(fun, (0.0, t_end), np.concatenate((u0, v0)), method=method, rtol=rtol, atol=atol,
                        events=[contact, divergence, kink, budget], first_step=dt, max_step=max_step, **options)
    for t, y in zip(sol.t, sol.y.T):
        rec.add(float(t), y[:n], y[n:])
    event = None
    status = sol.status
    message = sol.message
    if sol.status == 1 and len(sol.t_events[0]):
        te = float(sol.t_events[0][0])
        event = Event("contact", te, gc * L, f"tip reached the contact distance {gc * L:.4g} m at t = {te:.8g}")
        message = event.message
    elif sol.status == 1 and len(sol.t_events[1]):
        event = _divergence_event(s, float(sol.t_events[1][0]), sol.y_events[1][0][:n])
        message = event.message
    elif sol.status == 1 and len(sol.t_events[3]):  # the step budget: not an event of the motion
        status = -1
        te = float(budget.t_fire)
        message = budget.message(te, t_end)
    info = {"n_steps": len(sol.t) - 1, "nfev": sol.nfev, "njev": sol.njev, "nlu": sol.nlu, "scheme": method,
            "rtol": rtol, "atol": atol, "n_dof": int(n), "formulation": s.formulation,
            "budget_used_up": status == -1 and sol.status == 1}
    _law_info(s, info, len(sol.t_events[2]))
    return rec.result(event, status, message, info)
