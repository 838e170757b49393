"""Sweep tasks of the periodic engine (:mod:`deafm.periodic`): an orbit, a frequency-response row,
a stability-chart row and an AM approach curve at every point.

Each calls the models' shared verbs -- ``periodic_orbit(Omega)``, ``frequency_response((lo, hi))``,
``stability_chart(Omega=..., phi_ac=...)``, ``approach_curve((Z_far, Z_near))`` -- at the point's
parameters: the drive frequency is the point's ``Omega`` (nondimensional, Eq. 41), the drive its
``phi_ac`` and ``y_base``, so that a grid over ``phi_ac`` x ``Omega`` of ``periodic_orbit`` is a
response map and a grid over ``phi_ac`` of ``stability_chart`` rows is the chart, one row a point
(rows are independent: the chart's own rows, computed by the same code).

A branch has as many points as the continuation took. Its arrays are padded to a fixed length
(dimension ``branch_point``, ``max_points`` long; twice that for an approach curve, which may trace
a second branch) and ``n_points`` says how many are real: past it floats are NaN, flags False and
integers -1. Counts (``n_folds``, ``n_edges``, ``n_approach_jumps`` ...) flag the NaN of the
values that go with them.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["make_tasks", "PERIODIC_OUTPUTS", "PERIODIC_RUNNERS", "PERIODIC_COORDS", "PERIODIC_CHECKS"]

BRANCH = "branch_point"


def _harmonics(Option):
    return Option(7, int, lambda h: 1 <= h <= 64, "an integer in [1, 64]")  # deafm.periodic.api's default H


def _hb_options(Option, max_points):
    """harmonics and the continuation's step options (deafm.periodic.api's defaults)."""
    return {"harmonics": _harmonics(Option),
            "max_points": Option(max_points, int, lambda n: 3 <= n <= 100000, "an integer in [3, 100000]"),
            "ds": Option(0.01, float, lambda x: 0 < x < 1, "a step in (0, 1) (fraction of the range)"),
            "ds_max": Option(0.02, float, lambda x: 0 < x < 1, "a step in (0, 1) (fraction of the range)")}


def _padded(values, length, fill, dtype):
    out = np.full(length, fill, dtype=dtype)
    values = np.asarray(values, dtype=dtype)
    if values.size > length:
        raise RuntimeError(f"a branch of {values.size} points does not fit its {length} slots")
    out[:values.size] = values
    return out


def _range_check(task, lo_key, hi_key, opts, order="<"):
    lo, hi = opts[lo_key], opts[hi_key]
    if order == "<" and not lo < hi:
        raise ValueError(f"task {task} needs {lo_key} < {hi_key}, got {lo_key} = {lo!r}, {hi_key} = {hi!r}")
    if order == ">" and not lo > hi:
        raise ValueError(f"task {task} needs {lo_key} > {hi_key}, got {lo_key} = {lo!r}, {hi_key} = {hi!r}")


# ------------------------------------------------------------------------------------ periodic_orbit

def _outputs_orbit(opts):
    m = {"units": "m"}
    return {"amplitude": ((), (), "f8", dict(m, long_name="half the peak-to-peak tip deflection")),
            "first_harmonic": ((), (), "f8", dict(m, long_name="first-harmonic tip amplitude |X_1|")),
            "phase_deg": ((), (), "f8", {"units": "degree", "long_name": "phase lag of the tip behind the drive"}),
            "mean_deflection": ((), (), "f8", dict(m, long_name="mean tip deflection (zeroth harmonic)")),
            "min_gap": ((), (), "f8", dict(m, long_name="smallest gap over the period")),
            "stable": ((), (), "bool", {"long_name": "Floquet stable (all |mu| < 1)"}),
            "max_multiplier": ((), (), "f8", {"units": "1", "long_name": "largest Floquet multiplier |mu|"}),
            "residual": ((), (), "f8", {"units": "1", "long_name": "final solver residual (inf-norm)"}),
            "harmonic_amplitude": (("harmonic",), (opts["harmonics"] + 1,), "f8",
                                   dict(m, long_name="tip harmonic amplitudes |X_k|, k = 0..H")),
            }


def _run_orbit(model, opts):
    o = model.periodic_orbit(model.params.Omega, harmonics=opts["harmonics"], subharmonic=opts["subharmonic"],
                             method=opts["method"])
    ob = o.observables()
    mu = np.abs(np.asarray(o.multipliers))
    H = opts["harmonics"]
    amps = np.abs(np.asarray(o.harmonics))[:H + 1]  # shooting's orbit has its FFT's harmonics: k <= H kept
    if amps.shape != (H + 1,):
        raise RuntimeError(f"periodic_orbit returned {amps.shape[0]} harmonics, expected at least {H + 1}")
    return {"amplitude": np.float64(o.amplitude), "first_harmonic": np.float64(ob.amplitude_m),
            "phase_deg": np.float64(ob.phase_deg), "mean_deflection": np.float64(ob.mean_m),
            "min_gap": np.float64(ob.min_gap_m), "stable": np.bool_(o.stable),
            "max_multiplier": np.float64(mu.max() if mu.size else math.nan),
            "residual": np.float64(o.residual), "harmonic_amplitude": amps}


# -------------------------------------------------------------------------------- frequency_response

def _outputs_frc(opts):
    n = (opts["max_points"],)
    return {"n_points": ((), (), "i8", {"long_name": "points on the traced branch (the rest is padding)"}),
            "end_reason": ((), (), "str", {"long_name": "why the branch ended"}),
            "Omega_branch": ((BRANCH,), n, "f8", {"units": "1", "long_name": "drive frequency Omega (Eq. 41)"}),
            "amplitude": ((BRANCH,), n, "f8", {"units": "m", "long_name": "half the peak-to-peak tip deflection"}),
            "stable": ((BRANCH,), n, "bool", {"long_name": "Floquet stable"}),
            "peak_amplitude": ((), (), "f8", {"units": "m", "long_name": "largest amplitude on the branch"}),
            "peak_Omega": ((), (), "f8", {"units": "1", "long_name": "Omega of the largest amplitude"}),
            "n_folds": ((), (), "i8", {"long_name": "folds (saddle-node turns) on the branch"}),
            "fold_Omega": (("fold",), (2,), "f8", {"units": "1", "long_name": "Omega of the first two folds "
                                                   "(the hysteresis edges; NaN past n_folds)"}),
            "n_bifurcations": ((), (), "i8", {"long_name": "located bifurcations (folds included)"})}


def _run_frc(model, opts):
    n = opts["max_points"]
    br = model.frequency_response((opts["Omega_lo"], opts["Omega_hi"]), harmonics=opts["harmonics"],
                                  max_points=n, ds=opts["ds"], ds_max=opts["ds_max"], switch=False)
    amp = np.asarray(br.amplitude, float)
    k = int(np.argmax(amp))
    folds = [b.Omega for b in br.bifurcations if b.kind == "fold"]
    return {"n_points": np.int64(len(br)), "end_reason": np.str_(br.end_reason),
            "Omega_branch": _padded(br.Omega, n, np.nan, float), "amplitude": _padded(amp, n, np.nan, float),
            "stable": _padded(br.stable, n, False, bool), "peak_amplitude": np.float64(amp[k]),
            "peak_Omega": np.float64(br.Omega[k]), "n_folds": np.int64(len(folds)),
            "fold_Omega": _padded(folds[:2], 2, np.nan, float), "n_bifurcations": np.int64(len(br.bifurcations))}


# ----------------------------------------------------------------------------------- stability_chart

def _chart_axis(opts):
    return np.linspace(opts["Omega_lo"], opts["Omega_hi"], opts["n_Omega"])


def _outputs_chart(opts):
    n, e = (opts["n_Omega"],), (opts["n_Omega"] - 1,)
    return {"max_multiplier": (("chart_Omega",), n, "f8", {"units": "1", "long_name": "largest Floquet multiplier "
                                                           "|mu| of the static state"}),
            "unstable": (("chart_Omega",), n, "bool", {"long_name": "max |mu| > 1"}),
            "n_edges": ((), (), "i8", {"long_name": "stability boundaries crossed in the row"}),
            "edge_Omega": (("edge",), e, "f8", {"units": "1", "long_name": "Omega where max |mu| = 1 (bisection; "
                                                "NaN past n_edges)"}),
            "edge_kind": (("edge",), e, "str", {"long_name": "period-doubling (mu = -1) or fold (mu = +1)"})}


def _coords_chart(opts):
    return {"chart_Omega": (_chart_axis(opts), {"units": "1", "long_name": "drive frequency Omega of the row"})}


def _run_chart(model, opts):
    Om = _chart_axis(opts)
    ch = model.stability_chart(Omega=Om, phi_ac=[model.params.phi_ac], n_steps=opts["n_steps"])
    edges = sorted((float(pt[0]), kind) for b, kind in zip(ch.boundaries, ch.info["kinds"]) for pt in b)
    ne = opts["n_Omega"] - 1
    return {"max_multiplier": np.asarray(ch.max_multiplier[0], float), "unstable": np.asarray(ch.unstable[0], bool),
            "n_edges": np.int64(len(edges)), "edge_Omega": _padded([e[0] for e in edges], ne, np.nan, float),
            "edge_kind": _padded([e[1] for e in edges], ne, "", object).astype(str)}


# ------------------------------------------------------------------------------------ approach_curve

def _outputs_approach(opts):
    n = (2 * opts["max_points"],)
    m = {"units": "m"}
    out = {"n_points": ((), (), "i8", {"long_name": "points on the traced branches (the rest is padding)"}),
           "end_reason": ((), (), "str", {"long_name": "why the branch from Z_far ended"}),
           "Z_branch": ((BRANCH,), n, "f8", dict(m, long_name="separation Z")),
           "branch": ((BRANCH,), n, "i8", {"long_name": "traced branch: 0 down from Z_far, 1 up from Z_near"}),
           "amplitude": ((BRANCH,), n, "f8", dict(m, long_name="first-harmonic tip amplitude")),
           "phase_deg": ((BRANCH,), n, "f8", {"units": "degree", "long_name": "phase lag behind the drive"}),
           "min_gap": ((BRANCH,), n, "f8", dict(m, long_name="smallest gap over the period")),
           "stable": ((BRANCH,), n, "bool", {"long_name": "Floquet stable"}),
           "n_folds": ((), (), "i8", {"long_name": "turning points in Z"})}
    for path in ("approach", "retract"):
        out[f"n_{path}_jumps"] = ((), (), "i8", {"long_name": f"jumps of the slow {path}"})
        out[f"{path}_jump_Z"] = ((), (), "f8", dict(m, long_name=f"Z of the first {path} jump (NaN: none)"))
        out[f"{path}_jump_from"] = ((), (), "f8", dict(m, long_name=f"amplitude before the first {path} jump"))
        out[f"{path}_jump_to"] = ((), (), "f8", dict(m, long_name=f"amplitude after the first {path} jump"))
    return out


def _run_approach(model, opts):
    n = 2 * opts["max_points"]
    ac = model.approach_curve((opts["Z_far"], opts["Z_near"]), harmonics=opts["harmonics"],
                              max_points=opts["max_points"], ds=opts["ds"], ds_max=opts["ds_max"])
    out = {"n_points": np.int64(len(ac)), "end_reason": np.str_(ac.end_reason),
           "Z_branch": _padded(ac.Z, n, np.nan, float), "branch": _padded(ac.branch, n, -1, np.int64),
           "amplitude": _padded(ac.amplitude, n, np.nan, float), "phase_deg": _padded(ac.phase, n, np.nan, float),
           "min_gap": _padded(ac.min_gap, n, np.nan, float), "stable": _padded(ac.stable, n, False, bool),
           "n_folds": np.int64(len(ac.folds))}
    for name, path in (("approach", ac.approach), ("retract", ac.retract)):
        j = path.jumps[0] if path.jumps else None
        out[f"n_{name}_jumps"] = np.int64(len(path.jumps))
        out[f"{name}_jump_Z"] = np.float64(j.Z if j else math.nan)
        out[f"{name}_jump_from"] = np.float64(j.amplitude_from if j else math.nan)
        out[f"{name}_jump_to"] = np.float64(j.amplitude_to if j else math.nan)
    return out


def make_tasks(Task, Option):
    """The periodic tasks, built with the registry's Task and Option types (:mod:`.tasks`)."""
    pos = {"check": lambda x: x > 0}
    om = dict(pos, allowed="a frequency > 0 (nondimensional, Eq. 41)")
    zz = dict(pos, allowed="a separation > 0 (m)")
    orbit = Task("periodic_orbit", "periodic response at the point's Omega: amplitude, phase, Floquet stability",
                 "periodic_orbit",
                 {"harmonics": _harmonics(Option),
                  "subharmonic": Option(1, int, lambda s: s in (1, 2, 3), "1, 2 or 3"),
                  "method": Option("hb", str, lambda m: m in ("hb", "shooting"), "'hb' or 'shooting'")})
    frc = Task("frequency_response", "a frequency-response row: the branch over (Omega_lo, Omega_hi)",
               "frequency_response",
               {"Omega_lo": Option(None, float, **om), "Omega_hi": Option(None, float, **om),
                **_hb_options(Option, 200)})
    chart = Task("stability_chart", "a stability-chart row over Omega at the point's phi_ac", "stability_chart",
                 {"Omega_lo": Option(None, float, **om), "Omega_hi": Option(None, float, **om),
                  "n_Omega": Option(40, int, lambda n: 2 <= n <= 100000, "an integer in [2, 100000]"),
                  "n_steps": Option(64, int, lambda n: n >= 8, "an integer >= 8")})
    appr = Task("approach_curve", "AM approach curve over (Z_far, Z_near) at the point's drive and Omega",
                "approach_curve",
                {"Z_far": Option(None, float, **zz), "Z_near": Option(None, float, **zz),
                 **_hb_options(Option, 400)})
    return {t.name: t for t in (orbit, frc, chart, appr)}


PERIODIC_OUTPUTS = {"periodic_orbit": _outputs_orbit, "frequency_response": _outputs_frc,
                    "stability_chart": _outputs_chart, "approach_curve": _outputs_approach}
PERIODIC_RUNNERS = {"periodic_orbit": _run_orbit, "frequency_response": _run_frc,
                    "stability_chart": _run_chart, "approach_curve": _run_approach}
PERIODIC_COORDS = {"stability_chart": _coords_chart}
#: checks across options, run when the sweep is validated (a ValueError before any point runs)
PERIODIC_CHECKS = {"frequency_response": lambda o: _range_check("frequency_response", "Omega_lo", "Omega_hi", o),
                   "stability_chart": lambda o: _range_check("stability_chart", "Omega_lo", "Omega_hi", o),
                   "approach_curve": lambda o: _range_check("approach_curve", "Z_far", "Z_near", o, ">")}
