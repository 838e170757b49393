"""Time integration of the ROM: the full model (Eq. 27/35/42) and the cubic model (Eq. 37/45).

``model="full"`` integrates, as a first-order system y = (W, W'),

    W'' = -c W' - M(W)^{-1} [ Y1 f''(w1) (p . W')^2 + R(W, V(t)) ]

(:mod:`deafm_rom.equations`), with f of Eq. 22 exact and V(t) of Eq. 40 exact (V_AC^2 kept,
docs/reference.md#e8). M(W) = I + f' Y1 p^T is inverted by the Sherman-Morrison formula, and the
Jacobian handed to BDF/Radau/LSODA is the exact derivative of this right-hand side.

``model="cubic"`` (one mode) integrates the Taylor-expanded Eq. 45 (Eq. 37 when phi_ac = 0):

    W'' + C_bar W' + omega0^2 W + alpha_q W^2 + alpha_c W^3 = F1 cos(Omega t) + (F2 + F3) cos(Omega t) W,

i.e. f = A + B W (Eq. 30) in every term, constant mass M, and by default exactly what Eq. 44-45
keep: V = V_DC (1 + 2 V_AC cos(Omega t)) (the V_AC^2 term of Eq. 43 dropped) and no constant term
(Y3 A + Y4 A^3 + A V_DC Y11 dropped, erratum 3). ``keep_vac2=True`` uses the exact V(t) of Eq. 40
in Gamma and in the forcing; ``keep_constant=True`` keeps the constant (static) load.

Contact (docs/reference.md#e10): a terminal event stops the run when the gap Z - w(L) falls to
``contact_gap`` metres (default 0.165 nm); the Trajectory then has status 1 and an Event of kind
'contact'. Inside the right-hand side the gap is clipped at half the contact distance, so a trial
step of the implicit solver that overshoots the sample never evaluates the singular law (no NaN);
accepted steps are unaffected down to that distance, and the event ends the run before it.

Divergence: a second terminal event stops the run when the tip deflection |w(1)| reaches the
beam length (:data:`DIVERGENCE_TIP`, nondimensional 1): status 1 with an Event of kind
'divergence' and a message saying so, instead of a solver failure with values growing without bound.

Base excitation, a moving sample and the DMT law (docs/reference.md#base-excitation, #tip-sample-laws)
----------------------------------------------------------------------------------------------------
With the holder at y_b(t) = Y cos(Omega t) and the sample at Z(t) (constant, or the linear
``Z_ramp``), w stays the deflection relative to the holder and Eq. 19 gains the uniform inertial
load s(t) = -y_b''(t) = Omega^2 Y cos(Omega t) on its right-hand side. The natural condition at
the tip now carries F(g) with the gap g = Z(t) - y_b(t) - w1, so the lift of Eq. 22 is
f(t) = -F(g) / eta, a function of the holder-frame separation Z_e(t) = Z(t) - y_b(t) minus w1 (for a
fixed sample: of the absolute tip u = w1 + y_b). Writing f' = df/dw1 = F'(g)/eta, f'' = d^2f/dw1^2,
and with Z_e' = Z' - y_b', Z_e'' = -y_b'' (the ramp is linear),

    f_t  = f' (p.W' - Z_e') = f' (p.W' + v_e),                      v_e = y_b' - Z',
    f_tt = f' (p.W'' + a_e) + f'' (p.W' + v_e)^2,                   a_e = y_b''

(for a fixed sample u'' = p.W'' + y_b''). Substituting w = sum phi_m W_m + f g (Eq. 21, 26) into
Eq. 19 with the load and projecting on phi_n (Eq. 25-27) -- the inertia int phi_n w_tt =
W_n'' + Y1_n f_tt and the damping c int phi_n w_t = c (W_n' + Y1_n f_t), on the velocity relative
to the holder as in Eq. 19 -- gives, with Y0_n = int_0^1 phi_n dx (:attr:`ROM.base_load`),

    M(W) (W'' + c W') + Y1 [ f' (a_e + c v_e) + f'' (p.W' + v_e)^2 ] + R(W, V(t)) = s(t) Y0,

f, f', f'' evaluated at g = Z_e(t) - w1. Both formulations project the inertia the same way, so this
holds for "paper" and "variational" alike; the voltage V(t) of Eq. 40 acts at the same time. The
Jacobian gains f'' (a_e + c v_e) Y1 p^T in dr/dW, and (p.W' + v_e) replaces p.W' in the
velocity-squared terms. Without base drive and ramp (v_e = a_e = s = 0) this is Eq. 27 as before.

The law is the object ``nd.law`` (:mod:`deafm.laws`): a law without a contact event (e.g. "dmt")
has no contact stop (``contact_gap`` must stay the default), a law that is not singular no clipping.
At each kink of the law (:attr:`deafm.laws.TipLaw.kinks`; "dmt": g = a0, where the slope jumps and
the second derivative is unbounded just inside) a terminal event ends the BDF segment and the
integration restarts there from the event state in the next interval between kinks; no step
straddles a kink. ``info["kinks"]`` counts the restarts. The equations are :mod:`.equations`.
"""

from __future__ import annotations

import bisect
import math

import numpy as np
from scipy.integrate import solve_ivp

from deafm.budget import StepBudget
from deafm.constants import CONTACT_GAP
from deafm.results import Event, Trajectory

from .equations import CubicModel, FullModel, OneModeFullModel

__all__ = ["simulate", "METHODS", "MODELS", "OPTIONS"]

METHODS = ("BDF", "Radau", "LSODA")
MODELS = ("full", "cubic")
_RTOL_MIN = 100 * np.finfo(float).eps  # scipy's floor for rtol in BDF/Radau/LSODA
#: Nondimensional tip deflection |w(1)| at which a run is stopped as diverged (one beam length).
DIVERGENCE_TIP = 1.0
#: det M(W) = 1 + f'(w1) p . Y1 (Sherman-Morrison's denominator) at which a run is stopped with a
#: "singular-mass" event: 1 far from the sample, it falls as f' grows near it and reaches 0 at a
#: gap the extended-Galerkin lift cannot pass (with 2 modes under "vdw": 0.262 nm, above the
#: contact distance); at 1e-2 the accelerations are amplified 100-fold and the run is ended
#: cleanly instead of by a step-size failure of the integrator.
MASS_FLOOR = 1e-2


def _positive(name, value):
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not math.isfinite(value) or not value > 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return float(value)


def _state(name, value, n):
    try:
        arr = np.atleast_1d(np.asarray(value, dtype=float))
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite scalar or an array of {n} modal values, "
                         f"got {value!r}") from None
    if arr.shape == (1,) and n > 1:
        arr = np.concatenate([arr, np.zeros(n - 1)])  # a scalar sets the first mode
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be a finite scalar or an array of {n} modal values, got {value!r}")
    return arr


def _ode(eq):
    """(fun, jac) of y = (W, W') for solve_ivp from an equations object of :mod:`.equations`:
    W'' = ``eq.acceleration`` and the exact Jacobian [[0, I], [-M^-1 K, -M^-1 C]], (K, C, M) the
    residual's tangents at that W'' (``eq.first_order``), on the model's states (``eq.split``)."""
    n = eq.n
    eye = np.eye(n)

    def fun(t, y):
        a = eq.acceleration(*eq.split(y), t)
        return np.array([y[1], a]) if isinstance(a, float) else np.concatenate([y[n:], a[:, 0]])

    def jac(t, y):
        _, K, C = eq.first_order(*eq.split(y), t)
        J = np.zeros((2 * n, 2 * n))
        J[:n, n:] = eye
        J[n:, :n], J[n:, n:] = K, C
        return J

    return fun, jac


#: Solver steps of one run at most (the ``max_steps`` option): the paper's run takes about 1650
#: steps per unit of nondimensional time at rtol = 1e-10 (BDF, 0.1-0.4 ms each), so the default ends
#: a run that would take more than minutes -- t_end = 1e6 would take ~10^9 steps, days -- with status
#: -1 and a message naming the option, instead of running silently.
MAX_STEPS = 1_000_000
#: Output points (``t_eval`` given as a count) at most: each is a column of every output array.
MAX_OUTPUT_POINTS = 10_000_000

#: Options of :func:`simulate` beyond the shared W0, Wdot0, contact_gap, with their defaults.
OPTIONS = {"model": "full", "method": "BDF", "rtol": 1e-10, "atol": 1e-14, "t_eval": None,
           "max_step": np.inf, "keep_constant": False, "keep_vac2": False, "progress": None,
           "max_steps": MAX_STEPS}
#: Options of the FE's simulate that the ROM cannot honour (named in the ValueError).
_FE_ONLY = ("dt", "scheme", "rho_inf", "w0", "w0dot", "state0", "energy", "snapshots", "store_states",
            "newton_tol", "max_newton")


def simulate(rom, t_end, *, W0=None, Wdot0=0.0, contact_gap=CONTACT_GAP, Z_ramp=None,
             **options) -> Trajectory:
    """Integrate the ROM from W(0) = W0, W'(0) = Wdot0 to nondimensional time ``t_end``.

    Parameters
    ----------
    W0, Wdot0 : float or array (n_modes,)
        Initial modal amplitude and velocity (the paper's coordinates; a scalar sets mode 1).
        ``W0=None``: at rest (Wdot0 must be 0) at the static equilibrium (:meth:`ROM.equilibrium`).
    contact_gap : float
        Contact distance in metres at which the run stops (terminal event); must be in (0, Z).
        Under a law without a contact event (e.g. "dmt") only the default is accepted.
    Z_ramp : None or (Z_start, Z_end)
        Separations in metres: Z(t) moves linearly from Z_start at t = 0 to Z_end at t_end (an
        approach or retract ramp); the gap and the lift use Z(t) (``info["Z_ramp"]``). With
        ``W0=None`` the run starts at the static equilibrium at Z_start.
    model : {"full", "cubic"}
        Eq. 27/35/42 with f exact, or the Taylor-expanded Eq. 37/45 (one mode only).
    method : {"BDF", "Radau", "LSODA"}
        scipy solver; the exact Jacobian is supplied.
    rtol, atol : float
        Tolerances (W is about 1e-4 in the paper's runs, hence atol = 1e-14).
    t_eval : None, int or array
        Output times: the solver's steps (None), that many uniform points, or the given times.
    max_step : float
        Largest solver step (default unbounded).
    max_steps : int
        Budget of solver steps (default :data:`MAX_STEPS`): a run that uses it up before t_end
        stops there with status -1, its samples so far, and a message naming ``max_steps``, the
        time reached and the steps the whole run would take at that rate (``info["max_steps"]``).
    keep_constant, keep_vac2 : bool
        Cubic model only: keep the constant load / the V_AC^2 term (module docstring). The full
        model always keeps both; passing True with ``model="full"`` raises ValueError.
    progress : None or callable
        Called as ``progress(t / t_end)`` from the right-hand side (:class:`deafm.progress.Progress`
        throttles its output); None (default) adds no cost.

    Every argument is checked before anything is computed: a bad value raises ValueError naming it
    and what is allowed (e.g. ``rtol`` below scipy's floor 100 eps, which scipy would silently raise;
    an FE option such as ``dt`` or ``w0``; any unknown option).

    Returns
    -------
    Trajectory
        ``status`` 0 (reached t_end), 1 (contact event) or -1 (solver failure); ``Q``/``Qdot``
        all modes; ``info`` with nfev, njev, nlu, n_steps and the settings used.
    """
    t_end, contact_gap, opt = _check_options(rom, t_end, contact_gap, options)
    ramp = _check_ramp(rom, Z_ramp, contact_gap, opt)
    L = rom.params.L
    full = FullModel(rom, ramp=None if ramp is None else (ramp[0] / L, (ramp[1] / L - ramp[0] / L) / t_end))
    y0 = _initial_state(rom, W0, Wdot0, contact_gap, opt, full, ramp)
    lift = _Lift(rom.nd, 0.5 * contact_gap / L if rom.nd.law.singular else None)
    if opt["model"] == "full":
        eq = OneModeFullModel(rom, ramp=(full.Z0, full.rate)) if rom.n_modes == 1 else full
        full.lift = eq.lift = lift
    else:
        eq = CubicModel(rom.coefficients, rom.nd, opt["keep_constant"], opt["keep_vac2"])
    fun, jac = _ode(eq)
    events, kinds = _events(rom, opt, contact_gap, full)
    budget = StepBudget(opt["max_steps"], t_end)
    if opt["progress"] is not None:
        fun = _reporting(fun, opt["progress"], t_end)
    sol = _integrate(fun, jac, events, budget, y0, t_end, opt, full, lift)
    opt["Z_ramp"] = ramp
    return _result(rom, sol, kinds, opt, contact_gap, lift, full)


def _strip_budget(sol, budget, t_end) -> bool:
    """Remove the step budget (the last event) from ``sol``'s events; when it ended the run, set
    status -1 and its message. Returns whether it did."""
    fired = sol.status == 1 and len(sol.t_events) > 0 and np.size(sol.t_events[-1]) > 0
    sol.t_events, sol.y_events = list(sol.t_events[:-1]), list(sol.y_events[:-1])
    if fired:
        sol.status, sol.message = -1, budget.message(float(budget.t_fire), t_end)
        sol.budget_used_up = True
    return fired


class _Solution:
    """solve_ivp's solution of one or several segments joined (restarts at the law's kinks);
    ``t_events``/``y_events`` those of the terminal events of :func:`_events`, in their order."""

    def __init__(self, ny, n_events):
        self.ny = ny
        self.t, self.y = np.empty(0), None
        self.nfev = self.njev = self.nlu = 0
        self.status, self.message, self.kinks = 0, "", 0
        self.t_events = [np.empty(0)] * n_events
        self.y_events = [np.empty((0,))] * n_events

    def add(self, sol, first):
        # a segment between two kinks may hold no t_eval point: scipy then gives empty lists
        t = np.asarray(sol.t, dtype=float)
        y = np.asarray(sol.y, dtype=float).reshape(self.ny, t.size)
        if not first and self.t.size and t.size and t[0] <= self.t[-1]:
            t, y = t[1:], y[:, 1:]  # the restart point is the previous segment's last
        self.t = np.concatenate([self.t, t])
        self.y = y if self.y is None else np.column_stack([self.y, y])
        self.nfev += sol.nfev
        self.njev += sol.njev
        self.nlu += sol.nlu


def _integrate(fun, jac, events, budget, y0, t_end, opt, full, lift):
    """solve_ivp to t_end; under a law with kinks segment by segment, each segment inside one
    interval between kinks (``lift.interval``) and ended by the event g = k of a kink bounding it."""
    kw = dict(method=opt["method"], jac=jac, rtol=opt["rtol"], atol=opt["atol"], max_step=opt["max_step"])
    t_eval = opt["t_eval"]
    kinks = lift.kinks
    if not kinks or opt["model"] != "full":
        # scipy's own step-size arithmetic may underflow harmlessly (nextafter at t = 0)
        with np.errstate(under="ignore"):
            sol = solve_ivp(fun, (0.0, t_end), y0, t_eval=t_eval, events=[*events, budget], **kw)
        _strip_budget(sol, budget, t_end)
        return sol
    n, p = full.n, full.p

    def crossing(k, direction):
        def event(t, y):
            return full.drive(t)[0] - p @ y[:n] - k

        event.terminal, event.direction = True, direction
        return event

    t0, y = 0.0, np.asarray(y0, dtype=float)
    out = _Solution(y.size, len(events))
    lift.interval = bisect.bisect_right(kinks, float(full.drive(t0)[0] - p @ y[:n]))
    first = True
    while True:
        j = lift.interval  # between kinks[j - 1] and kinks[j]: leaves up through kinks[j], down through kinks[j - 1]
        bounds = [(+1, crossing(kinks[j], +1))] if j < len(kinks) else []
        bounds += [(-1, crossing(kinks[j - 1], -1))] if j > 0 else []
        te_ = None if t_eval is None else (t_eval[t_eval >= t0] if first else t_eval[t_eval > t0])
        with np.errstate(under="ignore"):
            sol = solve_ivp(fun, (t0, t_end), y, t_eval=te_, events=[*(e for _, e in bounds), *events, budget], **kw)
        out.add(sol, first)
        first = False
        if _strip_budget(sol, budget, t_end):
            out.status, out.message, out.budget_used_up = sol.status, sol.message, True
            return out
        hit = [(float(sol.t_events[i][0]), i) for i in range(len(bounds)) if sol.t_events[i].size]
        if sol.status == 1 and hit and min(hit)[0] < t_end:
            te, i = min(hit)
            if not te > t0:  # a graze located at the restart point itself
                out.status, out.message = -1, (f"the kink event (g = {kinks[j - (bounds[i][0] < 0)]!r}, nondimensional) "
                                               f"stalled at t = {t0!r}: the tip grazes the kink; the run was stopped")
                return out
            out.kinks += 1
            t0, y = te, np.asarray(sol.y_events[i][0], dtype=float)
            lift.interval += bounds[i][0]
            continue
        out.status, out.message = sol.status, sol.message
        fired = [k for k in range(len(events)) if sol.t_events[len(bounds) + k].size]
        if sol.status == 1 and fired:  # divergence or singular mass
            out.t_events[fired[0]] = sol.t_events[len(bounds) + fired[0]]
            out.y_events[fired[0]] = sol.y_events[len(bounds) + fired[0]]
        elif sol.status == 1:
            out.status = 0
        return out


def _reporting(fun, progress, t_end):
    """``fun`` that also reports ``t / t_end`` to ``progress`` (one call per evaluation)."""

    def f(t, y):
        progress(t / t_end)
        return fun(t, y)

    return f


def _check_options(rom, t_end, contact_gap, options):
    """Checked (t_end, contact_gap, options with defaults filled in); ValueError naming what is wrong."""
    for name in options:
        if name in _FE_ONLY:
            raise ValueError(f"the ROM cannot honour {name}={options[name]!r}: it is an option of the FE "
                             f"model (BeamFE.simulate); ROM options are {sorted(OPTIONS)}")
        if name not in OPTIONS:
            raise ValueError(f"unknown ROM simulate option {name!r}; allowed: W0, Wdot0, contact_gap, "
                             f"{', '.join(sorted(OPTIONS))}")
    opt = dict(OPTIONS, **options)
    n, prm = rom.n_modes, rom.params
    t_end = _positive("t_end", t_end)
    model, method = opt["model"], opt["method"]
    if model not in MODELS:
        raise ValueError(f"model must be one of {MODELS}, got {model!r}")
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if model == "cubic" and n != 1:
        raise ValueError(f"model='cubic' (Eq. 37/45) is single-mode; this ROM has n_modes={n}")
    opt["rtol"], opt["atol"] = _positive("rtol", opt["rtol"]), _positive("atol", opt["atol"])
    if not _RTOL_MIN <= opt["rtol"] < 1.0:  # scipy would raise it silently (with a warning) to the floor
        raise ValueError(f"rtol must be in [100 * machine epsilon = {_RTOL_MIN:.3g}, 1) (a relative "
                         f"error), got {opt['rtol']!r}")
    for name in ("keep_constant", "keep_vac2"):
        if not isinstance(opt[name], (bool, np.bool_)):
            raise ValueError(f"{name} must be True or False, got {opt[name]!r}")
    if model == "full" and (opt["keep_constant"] or opt["keep_vac2"]):
        raise ValueError("keep_constant and keep_vac2 apply to model='cubic' only; the full model "
                         "always keeps the constant load and the exact V(t) of Eq. 40")
    max_step = opt["max_step"]
    if isinstance(max_step, bool) or not (isinstance(max_step, (int, float, np.integer, np.floating))
                                          and max_step > 0):
        raise ValueError(f"max_step must be > 0, got {max_step!r}")
    if model == "cubic" and not rom.nd.steady_base:
        raise ValueError(f"model='cubic' (Eq. 45) has no base excitation: y_base = {prm.y_base!r} m with "
                         f"Omega = {prm.Omega!r}; use model='full'")
    law = rom.nd.law
    if model == "cubic" and law.kinks:
        raise ValueError(f"model='cubic' (Eq. 45, a Taylor expansion of the lift about W = 0, Eq. 30) "
                         f"cannot represent contact: force_law = {rom.nd.force_law!r} has kinks at "
                         f"{law.kinks}; use model='full'")
    if not law.contact_event and contact_gap != CONTACT_GAP:
        raise ValueError(f"contact_gap = {contact_gap!r} m has no meaning with force_law={rom.nd.force_law!r} "
                         "(the run has no contact event); leave it at its default")
    contact_gap = _positive("contact_gap", contact_gap)
    if law.contact_event and contact_gap >= prm.Z:
        raise ValueError(f"contact_gap must be < Z = {prm.Z!r} m, got {contact_gap!r}")
    ms = opt["max_steps"]
    if isinstance(ms, (bool, np.bool_)) or not isinstance(ms, (int, np.integer)) or ms < 1:
        raise ValueError(f"max_steps must be an integer >= 1 (the budget of solver steps), got {ms!r}")
    opt["max_steps"] = int(ms)
    if opt["progress"] is not None and not callable(opt["progress"]):
        raise ValueError(f"progress must be None or a callable progress(fraction), got {opt['progress']!r}")
    opt["t_eval"] = _output_times(opt["t_eval"], t_end)
    return t_end, contact_gap, opt


def _output_times(t_eval, t_end):
    """t_eval checked: None, a point count >= 2 (uniform grid on [0, t_end]) or an array of times."""
    if t_eval is None:
        return None
    if isinstance(t_eval, (int, np.integer)) and not isinstance(t_eval, bool):
        if t_eval < 2:
            raise ValueError(f"t_eval as a point count must be >= 2, got {t_eval!r}")
        if t_eval > MAX_OUTPUT_POINTS:  # before the grid is allocated
            raise ValueError(f"t_eval = {t_eval!r} output points is more than {MAX_OUTPUT_POINTS} (each a column "
                             "of every output array); give fewer, or an array of the times wanted")
        return np.linspace(0.0, t_end, int(t_eval))
    try:
        t_eval = np.asarray(t_eval, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"t_eval must be None, a point count >= 2 or an array of times, "
                         f"got {t_eval!r}") from None
    if (t_eval.ndim != 1 or t_eval.size == 0 or not np.all(np.isfinite(t_eval))
            or np.any(np.diff(t_eval) <= 0) or t_eval[0] < 0 or t_eval[-1] > t_end):
        raise ValueError(f"t_eval must be a non-empty, finite, strictly increasing 1-d array "
                         f"inside [0, t_end = {t_end!r}], got {t_eval!r}")
    return t_eval


def _check_ramp(rom, Z_ramp, contact_gap, opt):
    """(Z_start, Z_end) in metres, checked, or None."""
    if Z_ramp is None:
        return None
    try:
        zs = tuple(float(z) for z in Z_ramp)
    except (TypeError, ValueError):
        zs = ()
    if len(zs) != 2 or not all(math.isfinite(z) and z > 0 for z in zs):
        raise ValueError(f"Z_ramp must be None or (Z_start, Z_end), two finite separations > 0 (metres), "
                         f"got {Z_ramp!r}")
    if opt["model"] == "cubic":
        raise ValueError("Z_ramp needs model='full' (Eq. 45 is expanded about a fixed Z)")
    if rom.nd.law.contact_event and not zs[0] - rom.params.y_base > contact_gap:
        raise ValueError(f"Z_ramp starts at or inside contact: Z_start - y_base = {zs[0] - rom.params.y_base!r} m "
                         f"must be > contact_gap = {contact_gap!r} m under force_law={rom.nd.force_law!r}")
    return zs


def _initial_state(rom, W0, Wdot0, contact_gap, opt, full, ramp=None):
    """y0 = (W0, Wdot0); W0 = None is the static equilibrium (of the model integrated) at rest,
    with y_b = 0 (at the DC state) and, with a ramp, at Z_start."""
    n = rom.n_modes
    if W0 is None:
        Wd0 = _state("Wdot0", Wdot0, n)
        if np.any(Wd0 != 0):
            raise ValueError(f"W0=None starts at rest at the static equilibrium: Wdot0 must be 0, "
                             f"got {Wdot0!r} (give W0 to start with a velocity)")
        if ramp is not None and ramp[0] != rom.params.Z:  # a ROM of the same class at Z_start
            start = type(rom)(rom.params.replace(Z=ramp[0]), n, rom.formulation, rom.coefficients.n_quad)
            W0 = start.equilibrium().u
        elif opt["model"] == "full":
            W0 = rom.equilibrium().u
        else:
            cubic = CubicModel(rom.coefficients, rom.nd, keep_constant=opt["keep_constant"])
            W0 = np.array([cubic.rest_state(rom.equilibrium().u[0] if opt["keep_constant"] else 0.0)])
    else:
        W0 = _state("W0", W0, n)
        Wd0 = _state("Wdot0", Wdot0, n)
    gap0 = float((full.drive(0.0)[0] - rom.p @ W0) * rom.params.L)
    event = rom.nd.law.contact_event
    if rom.nd.law.singular and not gap0 > 0:
        raise ValueError(f"W0 puts the tip at or beyond the sample: the initial gap must be > 0 under "
                         f"force_law={rom.nd.force_law!r} (singular at contact), got {gap0!r} m")
    if event and not gap0 > contact_gap:
        raise ValueError(f"W0 puts the tip within the contact distance: the initial gap must be > "
                         f"contact_gap = {contact_gap!r} m, got {gap0!r} m")
    if not abs(float(rom.p @ W0)) < DIVERGENCE_TIP:
        raise ValueError(f"W0 = {W0.tolist()!r} puts the tip {abs(float(rom.p @ W0)):.6g} beam lengths away "
                         f"(|w(1)| must be < {DIVERGENCE_TIP:g}, the divergence limit; the model is one of "
                         "small deflections)")
    v_tip = abs(float(rom.p @ Wd0)) * rom.params.L  # m per unit nondimensional time
    if event and v_tip > 0 and not (gap0 - contact_gap) / v_tip > MIN_CROSSING_TIME:
        raise ValueError(f"Wdot0 = {Wd0.tolist()!r} would carry the tip across the initial gap "
                         f"({gap0:.6g} m) in {(gap0 - contact_gap) / v_tip:.3g} time units, below "
                         f"{MIN_CROSSING_TIME:g}: the contact event cannot be located on that scale (scipy "
                         "locates events to an absolute time of 4 eps ~ 1e-15); give a smaller Wdot0")
    return np.concatenate([W0, Wd0])


#: Shortest time (nondimensional) in which the initial velocity may cross the initial gap: the
#: event root finder of solve_ivp works to an absolute time of 4 eps (~9e-16), so a crossing on a
#: much shorter scale is located with a gap error of the order of the gap itself.
MIN_CROSSING_TIME = 1e-12


#: Below a kink k of the law (the DMT onset a0) the law is evaluated at g <= k (1 - S_IN): there the
#: lift's f'' ~ (a0 - g)^(-1/2) multiplies the tip velocity squared (the Y1 f'' (p.W')^2 term), an
#: acceleration unbounded at the kink that BDF cannot start a segment on. The floor changes the
#: force by at most kappa (S_IN a0)^(3/2) (about 1e-19 of eta3 / a0^2 at the defaults), far below
#: the tolerances.
S_IN = 1e-8


class _Lift:
    """f of Eq. 22 and its first three w1-derivatives as the right-hand side evaluates them at one
    float gap g = Z_e - w1: under a singular law g floored at ``z_floor`` (derivatives 0; counted
    in ``clipped``; only trial steps get there, the contact event comes first); under a law with
    kinks k_1 < ... the law's piece of the present interval (``interval`` j, between k_j and
    k_j+1, set by :func:`_integrate`) whatever g is, floored at k (1 - S_IN) below a kink k: a
    restart state a hair on the wrong side of a kink gets the piece it moves into."""

    def __init__(self, nd, z_floor):
        self.law, self.ie, self.floor, self.clipped = nd.law, 1.0 / nd.eta, z_floor, 0
        self.kinks = tuple(sorted(nd.law.kinks))
        onset = nd.law.onset
        self.tops = tuple(k * (1.0 - S_IN) if k > 0 else k - S_IN * nd.Z for k in self.kinks)
        self.inside = tuple(onset is not None and k <= onset for k in self.kinks) + (False,)
        self.interval = len(self.kinks)

    def __call__(self, w1, Ze):
        g = float(Ze - (w1 if isinstance(w1, float) else w1[0]))
        if self.floor is not None and g < self.floor:
            self.clipped += 1
            return -self.law.scalar(self.floor)[0] * self.ie, 0.0, 0.0, 0.0
        inside = None
        if self.kinks:
            j = self.interval
            g, inside = (min(g, self.tops[j]) if j < len(self.tops) else g), self.inside[j]
        ie = self.ie
        F, F1, F2, F3 = self.law.scalar(g, inside)  # d^k f / dw1^k = -(-1)^k F^(k)(g) / eta (Eq. 22)
        return -F * ie, F1 * ie, -F2 * ie, F3 * ie


def _events(rom, opt, contact_gap, full):
    """The terminal events of a run and their kinds: contact (a law with a contact event),
    divergence, and for the full model the singular mass det M(W) = 1 + f' p.Y1 = MASS_FLOOR."""
    n, L, p = rom.n_modes, rom.params.L, rom.p
    events, kinds = [], []

    def contact(t, y):
        return (full.drive(t)[0] - p @ y[:n]) * L - contact_gap

    def divergence(t, y):
        return DIVERGENCE_TIP - abs(p @ y[:n])

    def mass(t, y):  # det M(W) - MASS_FLOOR
        return 1.0 + full.lift(p @ y[:n], full.drive(t)[0])[1] * full.pY1 - MASS_FLOOR

    for kind, event, on in (("contact", contact, rom.nd.law.contact_event), ("divergence", divergence, True),
                            ("singular-mass", mass, opt["model"] == "full")):
        if on:
            event.terminal, event.direction = True, -1
            events.append(event)
            kinds.append(kind)
    return events, kinds


def _result(rom, sol, kinds, opt, contact_gap, lift, full):
    """The Trajectory of a solve_ivp solution (the event state appended on a t_eval grid)."""
    n, prm, p = rom.n_modes, rom.params, rom.p
    L = prm.L
    t, Y = sol.t, sol.y
    event = None
    status = {0: 0, 1: 1}.get(sol.status, -1)
    fired = [k for k in range(len(kinds)) if sol.t_events[k].size] if sol.status == 1 else []
    if fired:
        k = fired[0]
        te, ye = float(sol.t_events[k][0]), sol.y_events[k][0]
        if t.size == 0 or t[-1] < te:  # t_eval grid: append the event state
            t = np.append(t, te)
            Y = np.column_stack([Y, ye]) if Y.size else ye[:, None]
        gap_e = float((full.drive(te)[0] - p @ ye[:n]) * L)
        when = f"t = {te:.9g} (nondimensional; {prm.to_seconds(te):.6g} s)"
        text = {
            "contact": f"tip reached the contact distance {contact_gap:.6g} m at {when}, gap {gap_e:.6g} m",
            "divergence": f"diverged: the tip deflection |w(L)| grew to the beam length L = {L:.6g} m at "
                          f"{when}: the motion is unbounded from this initial state, far outside the "
                          "small-deflection model (Eq. 19); the run was stopped there",
            "singular-mass": f"the ROM's mass matrix I + f'(w1) Y1 p^T became singular (det = 1 + f' p.Y1 "
                             f"fell to {MASS_FLOOR:g}) at {when}, gap {gap_e:.6g} m: the extended-Galerkin "
                             f"lift (Eq. 21-26) with {n} mode(s) cannot be continued this close to the "
                             "sample; the run was stopped there (more modes move the singular gap towards "
                             "the sample; the FE has no such limit)"}[kinds[k]]
        event = Event(kinds[k], te, gap_e, text)
    Q, Qd = Y[:n], Y[n:]
    w1 = p @ Q
    yb = full.base(t)[0]
    info = dict(nfev=sol.nfev, njev=sol.njev, nlu=sol.nlu, n_steps=int(sol.t.size), method=opt["method"],
                model=opt["model"], formulation=rom.formulation, n_modes=n, rtol=opt["rtol"],
                atol=opt["atol"], contact_gap=contact_gap if rom.nd.law.contact_event else None,
                n_clipped_rhs=lift.clipped, keep_constant=opt["keep_constant"], keep_vac2=opt["keep_vac2"],
                force_law=rom.nd.force_law, Z_ramp=opt.get("Z_ramp"), kinks=int(getattr(sol, "kinks", 0)),
                max_steps=opt["max_steps"], budget_used_up=bool(getattr(sol, "budget_used_up", False)))
    return Trajectory(t=t, W=Q[0].copy(), Wdot=Qd[0].copy(), tip=w1 * L, gap=(full.Z0 + full.rate * t - yb - w1) * L,
                      tip_abs=(w1 + yb) * L,
                      event=event, params=prm, status=status,
                      message=sol.message if event is None else event.message, info=info,
                      Q=Q, Qdot=Qd)
