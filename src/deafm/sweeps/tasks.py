"""What a sweep computes at each point: the tasks, their options and their outputs.

Each task calls a model only through the shared contract (``frequencies(k)``, ``equilibrium()``,
``static_curve(Z)``, ``simulate(t_end, W0=..., contact_gap=...)``, ``critical_voltage()`` and the
periodic verbs ``periodic_orbit``, ``frequency_response``, ``stability_chart``, ``approach_curve``)
and returns fixed-shape arrays, so that the points stack into one labelled N-d array.

==================  ======================================================================
task                outputs (beside the point's ``status`` and ``message``)
==================  ======================================================================
frequencies         omega_re, omega_im (dim ``mode``, k values): linearised circular
                    frequencies about the static equilibrium, nondimensional (Eq. 18, 37);
                    a complex pair is flutter, an imaginary value divergence
equilibrium         tip, gap (m) and stable of the static equilibrium under phi_dc (Eq. 34)
critical_voltage    phi_cr (V), V_cr (Eq. 34), P_over_eta, kind (FE only)
static_curve        n_folds, fold_Z, fold_delta (m): the first fold of Delta(Z) (the jump to
                    contact, Section 7, Fig. 12), n_points of the traced branch; under "dmt"
                    n_folds counts the pull-off at the contact onset too, and has_pulloff,
                    pulloff_Z, pulloff_delta (m) give it
simulate            run_status (0 t_end, 1 contact, -1 failure), t_last, contact,
                    contact_time (Eq. 18 time; NaN where ``contact`` is False), tip_min,
                    tip_max, gap_min (m), W_max (max |W|), n_out (output samples)
periodic_orbit      at the point's Omega: amplitude, first_harmonic, phase_deg, mean_deflection,
                    min_gap (m), stable, max_multiplier, residual, harmonic_amplitude
                     (dim ``harmonic``, k = 0..H)
frequency_response  a row: the branch over (Omega_lo, Omega_hi) padded along
                    ``branch_point`` (Omega_branch, amplitude, stable; n_points real),
                    peak_amplitude, peak_Omega, n_folds, fold_Omega (dim ``fold``, 2)
stability_chart     a row at the point's phi_ac: max_multiplier, unstable (dim
                    ``chart_Omega``, its coordinate the row's Omegas), n_edges,
                    edge_Omega, edge_kind (dim ``edge``)
approach_curve      over (Z_far, Z_near): Z_branch, branch, amplitude, phase_deg, min_gap,
                    stable (padded along ``branch_point``), n_folds and the first jump of
                    the slow approach and retract (Z, amplitudes from and to, counts)
==================  ======================================================================

The periodic tasks are those of :mod:`.periodic_tasks`.

A value with no meaning at a point is NaN only where a flag beside it says so (``contact``,
``n_folds`` = 0); at a failed point every float output is NaN, integers -1 and flags False, and
``status`` = "failed" with the message.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..constants import CONTACT_GAP
from . import periodic_tasks as _pt

__all__ = ["Task", "TASKS", "UNAVAILABLE", "FINITE", "get_task", "check_options"]


@dataclass(frozen=True)
class Option:
    default: object
    kind: type  # int, float, bool or str
    check: object = None  # callable(value) -> bool
    allowed: str = ""
    optional: bool = False  # None allowed (then not passed to the model)


@dataclass(frozen=True)
class Task:
    name: str
    summary: str
    method: str  # the model method it needs
    options: dict = field(default_factory=dict)

    def outputs(self, opts) -> dict:
        """name -> (extra dims, extra shape, dtype, attrs)."""
        return _OUTPUTS[self.name](opts)

    def run(self, model, opts) -> dict:
        return _RUNNERS[self.name](model, opts)

    def precheck(self, model, opts) -> None:
        """The checks of the task's options that need the model (ValueError naming the option):
        run on the models of the sweep before any point, and by the task at every point."""
        fun = _PRECHECKS.get(self.name)
        if fun is not None:
            fun(model, opts)

    def finite(self, opts) -> tuple:
        """The float outputs that are never NaN at an "ok" point (:data:`FINITE`): a NaN there is
        a failure of the point (:func:`deafm.sweeps.point.run_point`) and a damaged journal record."""
        return tuple(n for n in FINITE.get(self.name, ()) if n in self.outputs(opts))

    def coords(self, opts) -> dict:
        """Coordinate values of the task's own dimensions, {dim: (values, attrs)}, where they
        are not just 1, 2, ...: the Omegas of a stability-chart row."""
        fun = _pt.PERIODIC_COORDS.get(self.name)
        return {} if fun is None else fun(opts)


def _pos(x):
    return x > 0


def _outputs_frequencies(opts):
    k = opts["k"]
    at = {"units": "1", "long_name": "linearised circular frequency (nondimensional, Eq. 18)"}
    return {"omega_re": (("mode",), (k,), "f8", dict(at, long_name=at["long_name"] + ", real part")),
            "omega_im": (("mode",), (k,), "f8", dict(at, long_name=at["long_name"] + ", imaginary part"))}


def _check_frequencies(model, opts):
    n = int(model.n_dof)
    if opts["k"] > n:
        raise ValueError(f"option k of task frequencies must be an integer in [1, {n}] (the degrees of freedom of "
                         f"{type(model).__name__}: n_modes or n_elements), got {opts['k']}")


def _run_frequencies(model, opts):
    _check_frequencies(model, opts)
    om = np.asarray(model.frequencies(opts["k"]))
    om = np.atleast_1d(om)
    if om.shape != (opts["k"],):
        raise RuntimeError(f"frequencies({opts['k']}) returned {om.shape[0]} values")
    return {"omega_re": np.real(om).astype(float), "omega_im": np.imag(om).astype(float)}


def _outputs_equilibrium(opts):
    return {"tip": ((), (), "f8", {"units": "m", "long_name": "static tip deflection w(L)"}),
            "gap": ((), (), "f8", {"units": "m", "long_name": "static gap Z - w(L) (Eq. 10)"}),
            "stable": ((), (), "bool", {"long_name": "equilibrium linearly stable"})}


def _run_equilibrium(model, opts):
    eq = model.equilibrium()
    return {"tip": np.float64(eq.tip), "gap": np.float64(eq.gap), "stable": np.bool_(eq.stable)}


def _outputs_critical(opts):
    return {"phi_cr": ((), (), "f8", {"units": "V", "long_name": "critical DC voltage"}),
            "V_cr": ((), (), "f8", {"units": "1", "long_name": "critical nondimensional voltage (Eq. 34)"}),
            "P_over_eta": ((), (), "f8", {"units": "1", "long_name": "critical load ratio beta2 V / eta"}),
            "kind": ((), (), "str", {"long_name": "loss of stability: divergence or flutter"})}


def _run_critical(model, opts):
    kw = {k: v for k, v in opts.items() if v is not None}
    cv = model.critical_voltage(**kw)
    return {"phi_cr": np.float64(cv.phi_dc), "V_cr": np.float64(cv.V), "P_over_eta": np.float64(cv.P_over_eta),
            "kind": np.str_(cv.kind)}


def _outputs_static(opts):
    return {"n_folds": ((), (), "i8", {"long_name": "folds on the traced branch (jumps to contact; under dmt "
                                                  "the pull-off too)"}),
            "fold_Z": ((), (), "f8", {"units": "m", "long_name": "separation Z at the first fold (NaN: none)"}),
            "fold_delta": ((), (), "f8", {"units": "m", "long_name": "gap Delta at the first fold (NaN: none)"}),
            "n_points": ((), (), "i8", {"long_name": "points on the traced branch"}),
            "has_pulloff": ((), (), "bool", {"long_name": "the branch turns at the contact onset (DMT pull-off)"}),
            "pulloff_Z": ((), (), "f8", {"units": "m", "long_name": "separation Z at the pull-off (NaN: none)"}),
            "pulloff_delta": ((), (), "f8", {"units": "m", "long_name": "gap Delta at the pull-off (a0; NaN: none)"})}


def static_range(Z: float, opts) -> tuple:
    """(Z_min, Z_max) of task static_curve at separation ``Z`` (defaults: Z_max = Z, Z_min =
    Z_max / 10); ValueError unless Z_min < Z_max."""
    z_max = Z if opts["Z_max"] is None else opts["Z_max"]
    z_min = 0.1 * z_max if opts["Z_min"] is None else opts["Z_min"]
    if not z_min < z_max:
        raise ValueError(f"task static_curve needs Z_min < Z_max, got Z_min = {z_min!r}, Z_max = {z_max!r}"
                         + ("" if opts["Z_max"] is not None else f" (Z_max defaults to the point's Z = {Z!r})"))
    return z_min, z_max


def _run_static(model, opts):
    z_min, z_max = static_range(model.params.Z, opts)
    sc = model.static_curve(np.array([z_min, z_max]))
    nan = math.nan
    fz, fd = (sc.folds[0] if sc.folds else (nan, nan))
    kinds = sc.info.get("fold_kinds", ["fold"] * len(sc.folds))
    pull = [f for f, k in zip(sc.folds, kinds) if k == "kink"]
    pz, pd = pull[0] if pull else (nan, nan)
    return {"n_folds": np.int64(len(sc.folds)), "fold_Z": np.float64(fz), "fold_delta": np.float64(fd),
            "n_points": np.int64(len(sc.Z)), "has_pulloff": np.bool_(bool(pull)), "pulloff_Z": np.float64(pz),
            "pulloff_delta": np.float64(pd)}


def _outputs_simulate(opts):
    m = {"units": "m"}
    return {"run_status": ((), (), "i8", {"long_name": "trajectory status: 0 reached t_end, 1 contact, -1 failure"}),
            "t_last": ((), (), "f8", {"units": "1", "long_name": "last output time (nondimensional, Eq. 18)"}),
            "contact": ((), (), "bool", {"long_name": "the run ended in a contact event"}),
            "contact_time": ((), (), "f8", {"units": "1", "long_name": "contact time (nondimensional; NaN: no contact)"}),
            "tip_min": ((), (), "f8", dict(m, long_name="smallest tip deflection w(L)")),
            "tip_max": ((), (), "f8", dict(m, long_name="largest tip deflection w(L)")),
            "gap_min": ((), (), "f8", dict(m, long_name="smallest gap Z - w(L)")),
            "W_max": ((), (), "f8", {"units": "1", "long_name": "largest |W| (first-mode amplitude)"}),
            "n_out": ((), (), "i8", {"long_name": "output samples of the run"})}


def _fixed_step(model) -> bool:
    """The model's runs are fixed-step with the step grid as output (the FE's generalized-alpha):
    a model built on a mesh (construction key ``n_elements``)."""
    import inspect

    return "n_elements" in inspect.signature(type(model)).parameters


def _check_simulate(model, opts):
    """The checks of ``rom simulate`` / ``fe simulate`` on the same run (shared, not copied:
    :func:`deafm.cli_common.output_points`, :func:`deafm.cli_common.check_step_output`)."""
    from ..cli_common import check_step_output, highest_frequency, output_points

    if _fixed_step(model):
        omega_max = highest_frequency(model, 1)
        check_step_output(opts["t_end"], opts["dt"], omega_max, "option t_end", "option dt")
    else:
        if opts["dt"] is not None:
            raise ValueError(f"option dt of task simulate is the fixed step of a mesh model (fe); "
                             f"{type(model).__name__} chooses its own steps: leave dt out")
        output_points(opts["t_end"], highest_frequency(model, int(model.n_dof)), t_name="option t_end")


def _run_simulate(model, opts):
    _check_simulate(model, opts)
    kw = {k: v for k, v in opts.items() if k not in ("t_end",) and v is not None}
    tr = model.simulate(opts["t_end"], **kw)
    contact = tr.event is not None and tr.event.kind == "contact"
    tip, gap, W = (np.asarray(a, dtype=float) for a in (tr.tip, tr.gap, tr.W))
    if tip.size == 0:
        raise RuntimeError(f"simulate returned no samples (status {tr.status}: {tr.message})")
    return {"run_status": np.int64(tr.status), "t_last": np.float64(tr.t[-1]), "contact": np.bool_(contact),
            "contact_time": np.float64(tr.event.t if contact else math.nan),
            "tip_min": np.float64(tip.min()), "tip_max": np.float64(tip.max()), "gap_min": np.float64(gap.min()),
            "W_max": np.float64(np.max(np.abs(W))), "n_out": np.int64(tip.size)}


_OUTPUTS = {"frequencies": _outputs_frequencies, "equilibrium": _outputs_equilibrium,
            "critical_voltage": _outputs_critical, "static_curve": _outputs_static, "simulate": _outputs_simulate,
            **_pt.PERIODIC_OUTPUTS}
_RUNNERS = {"frequencies": _run_frequencies, "equilibrium": _run_equilibrium,
            "critical_voltage": _run_critical, "static_curve": _run_static, "simulate": _run_simulate,
            **_pt.PERIODIC_RUNNERS}

#: per task, the float outputs that have a value at every "ok" point (the others are NaN where a
#: flag beside them says so: no fold, no contact, padding of a branch)
FINITE = {"frequencies": ("omega_re", "omega_im"), "equilibrium": ("tip", "gap"),
          "critical_voltage": ("phi_cr", "V_cr", "P_over_eta"),
          "simulate": ("t_last", "tip_min", "tip_max", "gap_min", "W_max")}

TASKS = {
    "frequencies": Task("frequencies", "k lowest linearised frequencies about the equilibrium", "frequencies",
                        {"k": Option(1, int, lambda k: k >= 1, "an integer >= 1")}),
    "equilibrium": Task("equilibrium", "static equilibrium: tip, gap, stability", "equilibrium"),
    "critical_voltage": Task("critical_voltage", "DC voltage where the equilibrium loses stability",
                             "critical_voltage",
                             {"phi_max": Option(None, float, _pos, "a number > 0 (V)", optional=True),
                              "n_scan": Option(None, int, lambda n: n >= 2, "an integer >= 2", optional=True),
                              "rtol": Option(None, float, lambda r: 0 < r < 1e-2, "in (0, 1e-2)", optional=True)}),
    "static_curve": Task("static_curve", "Delta(Z) through the jump-to-contact fold: the first fold", "static_curve",
                         {"Z_min": Option(None, float, _pos, "a separation > 0 (m)", optional=True),
                          "Z_max": Option(None, float, _pos, "a separation > 0 (m)", optional=True)}),
    "simulate": Task("simulate", "time history from W0: contact and amplitude observables", "simulate",
                     {"t_end": Option(10.0, float, _pos, "a time > 0 (nondimensional)"),
                      "W0": Option(1e-4, float, math.isfinite, "a finite amplitude"),
                      "contact_gap": Option(CONTACT_GAP, float, _pos, "a distance > 0 (m)"),
                      "dt": Option(None, float, _pos, "a step > 0 (FE generalized-alpha)", optional=True),
                      "rtol": Option(None, float, _pos, "a tolerance > 0", optional=True),
                      "atol": Option(None, float, _pos, "a tolerance > 0", optional=True)}),
}

TASKS.update(_pt.make_tasks(Task, Option))

_PRECHECKS = {"frequencies": _check_frequencies, "simulate": _check_simulate}

#: names a user may try that are not sweep tasks, with the reason given to the user
UNAVAILABLE = {
    "verify": "verification cases run through `deafm verify` (on the same executors: --jobs, --dask, "
              "--scheduler), not as sweep points",
}


def get_task(name: str) -> Task:
    if name in TASKS:
        return TASKS[name]
    if name in UNAVAILABLE:
        raise ValueError(f"task {name!r} is not available: {UNAVAILABLE[name]}; available: {', '.join(TASKS)}")
    raise ValueError(f"task must be one of {', '.join(TASKS)}, got {name!r}")


def _convert(task, key, value, opt):
    if value is None:
        if opt.optional:
            return None
        raise ValueError(f"option {key} of task {task} must be {opt.allowed}, got None")
    if opt.kind is str:
        if not isinstance(value, str) or (opt.check is not None and not opt.check(value)):
            raise ValueError(f"option {key} of task {task} must be {opt.allowed}, got {value!r}")
        return value
    if opt.kind is bool:
        if isinstance(value, str) and value.lower() in ("true", "false", "1", "0"):
            return value.lower() in ("true", "1")
        if isinstance(value, (bool, np.bool_)):
            return bool(value)
        raise ValueError(f"option {key} of task {task} must be true or false, got {value!r}")
    try:
        if isinstance(value, bool):
            raise TypeError
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"option {key} of task {task} must be {opt.allowed}, got {value!r}") from None
    if opt.kind is int:
        if v != round(v):
            raise ValueError(f"option {key} of task {task} must be {opt.allowed}, got {value!r}")
        v = int(round(v))
    if not math.isfinite(v) or (opt.check is not None and not opt.check(v)):
        raise ValueError(f"option {key} of task {task} must be {opt.allowed}, got {value!r}")
    return v


def check_options(task: Task, options) -> dict:
    """The task's options with defaults filled in, typed and validated (ValueError naming the bad one)."""
    options = dict(options or {})
    unknown = sorted(set(options) - set(task.options))
    if unknown:
        allowed = ", ".join(task.options) or "none"
        raise ValueError(f"unknown option(s) {', '.join(map(repr, unknown))} for task {task.name}; allowed: {allowed}")
    out = {k: _convert(task.name, k, options.get(k, o.default), o) for k, o in task.options.items()}
    cross = _pt.PERIODIC_CHECKS.get(task.name)
    if cross is not None:
        cross(out)
    return out
