"""``deafm fe modes|static|simulate|critical-voltage|convergence|frc|stability-chart|backbone|frequency-shift|approach``:
the FE model from the shell.

The JSON of every subcommand carries the resolved parameters (``params``; ``--params`` of the output
replays the run), the formulation, the mesh and the time scale, and uses the keys of ``deafm rom``:
SI values with the unit ending the key (``tip_m``, ``gap_m``, ``t_s``, ``f_hz``, ``Z_m``), the
nondimensional ones of Eq. 18 without a suffix (``t``, ``W``, ``omega``). All lengths given on the
command line are metres. ``--csv FILE`` writes the result table.

``modes`` prints the stability verdict of the equilibrium (:func:`deafm_fe.stability.classify`:
stable, divergence or flutter) with the frequencies. ``simulate`` reports the energy balance of
:mod:`deafm_fe.energy`: the ``paper`` formulation's defect is expected (the follower load does work,
docs/reference.md#natural-boundary-condition); a defect above :data:`UNRESOLVED_DEFECT` of the
largest energy in play means the time history is not resolved, and the command exits 1 (with the
output printed): a balance off by half the energy present cannot come from either formulation, only
from steps too coarse for the motion (a run driven into the sample, or far outside the linear range).
"""

from __future__ import annotations

import sys

import numpy as np

from deafm.cli_common import (add_params_args, check_step_output, dominant_frequency_report, emit, fmt,
                              highest_frequency, model_options, params_from_args, positive_int)
from deafm.constants import CONTACT_GAP
from deafm.progress import run_progress

from .beam import BeamFE
from .stability import classify
from .system import FORMULATIONS, MAX_STEPS  # not from .transient: the CLI must load without the integrators

__all__ = ["register", "UNRESOLVED_DEFECT", "EXPECTED_DEFECT_NOTE"]

#: Energy-balance defect, as a fraction of the largest energy term in the run, beyond which the run
#: is reported as unresolved (exit 1). The paper formulation's physical defect at presets.paper()
#: is 0.14 of it; the variational one closes to 1e-6.
UNRESOLVED_DEFECT = 0.5
#: Defect (fraction) above which the variational formulation's balance is flagged (dt too coarse).
VARIATIONAL_DEFECT_WARN = 1e-3
EXPECTED_DEFECT_NOTE = ("expected for the paper formulation: its follower voltage load and the stretching "
                        "term's missing boundary part do work that no energy accounts for "
                        "(docs/reference.md#natural-boundary-condition)")


#: the model keys (``--set KEY=VALUE``) and their defaults: the Hermite elements, and the tip
#: condition as printed (Eq. 20, "paper") or from Hamilton's principle ("variational",
#: docs/reference.md#weak-forms)
MODEL_KEYS = {"n_elements": 32, "formulation": FORMULATIONS[0]}


def _common(p, n_elements: bool = True):
    add_params_args(p, model_keys=MODEL_KEYS if n_elements else {"formulation": MODEL_KEYS["formulation"]})


def _fe(args, n=None):
    kw = model_options(args)
    if n is not None:
        kw["n_elements"] = n
    return BeamFE(params_from_args(args), **kw)


def _header(fe) -> dict:
    p = fe.params
    return {"formulation": fe.formulation, "n_elements": fe.n_elements, "n_dof": fe.n_dof,
            "time_scale_s": p.time_scale}


def _emit(args, fe, payload, text, table=None):
    emit(args, dict(_header(fe), **payload), text, table=table, params=fe.params)


def _omega_json(om):
    return [complex(o) if np.iscomplexobj(om) else float(o) for o in om]


def _modes(args) -> int:
    fe = _fe(args)
    eq = fe.equilibrium()
    md = fe.modes(args.k, about=eq.u)
    verdict, lam = classify(fe.system, eq.u, k=max(args.k, 8))
    p = fe.params
    om = md.omega
    hz = [float(p.to_hz(np.real(o))) for o in om]
    why = {"stable": "all lambda = omega^2 real and positive",
           "divergence": "a real lambda = omega^2 <= 0: the equilibrium buckles statically",
           "flutter": "a complex pair lambda = omega^2: an oscillation that grows"}[verdict]
    lines = [f"{fe!r}: linearised about the static equilibrium (tip {eq.tip:.6e} m)",
             f"verdict: {verdict} ({why})",
             f"{'j':>3} {'omega (-)':>30} {'f (Hz, of Re omega)':>20}"]
    for j, (o, f) in enumerate(zip(om, hz), 1):
        o_txt = fmt(complex(o)) if np.iscomplexobj(om) else f"{float(o):.9g}"
        lines.append(f"{j:>3} {o_txt:>30} {f:>20.6g}")
    _emit(args, fe, {"verdict": verdict, "omega": _omega_json(om), "f_hz": hz,
                     "equilibrium": {"tip_m": eq.tip, "gap_m": eq.gap}},
          "\n".join(lines), table={"j": list(range(1, len(om) + 1)), "omega": list(om), "f_hz": hz})
    if args.plot:
        from deafm.plots import new_figure, save_figure

        fig, ax = new_figure()
        for j in range(len(om)):
            ax.plot(md.x, np.real(md.shapes[j]), label=f"mode {j + 1}")
        ax.set_xlabel("x / L")
        ax.set_ylabel("w (normalised)")
        ax.legend()
        save_figure(fig, args.plot)
    return 0


def _static(args) -> int:
    fe = _fe(args)
    if args.curve:
        zmin, zmax = args.curve
        if not (np.isfinite(zmin) and np.isfinite(zmax) and 0 < zmin < zmax):
            raise ValueError(f"--curve ZMIN ZMAX must be two finite separations in metres with 0 < ZMIN < ZMAX, "
                             f"got {fmt(zmin)} {fmt(zmax)}")
        contact_gap = CONTACT_GAP if args.contact_gap is None else args.contact_gap
        with run_progress(args, "fe static: Delta(Z)"):
            c = fe.static_curve(np.array([zmin, zmax]), contact_gap=contact_gap)
        L = fe.params.L
        text = [f"{fe!r}: Delta(Z) traced over {len(c.Z)} points, ended by {c.info.get('reason')}"]
        text += [f"fold: Z* = {z:.9g} m, Delta* = {d:.9g} m" for z, d in c.folds]
        _emit(args, fe, {"curve": {"Z_m": c.Z, "delta_m": c.delta, "stable": c.stable, "folds_m": c.folds,
                                   "reason": c.info.get("reason"), "Z": c.Z / L, "delta": c.delta / L}},
              "\n".join(text), table={"Z_m": c.Z, "delta_m": c.delta, "stable": c.stable})
        if args.plot:
            from deafm.plots import new_figure, plot_static_curve, save_figure

            fig, ax = new_figure()
            plot_static_curve(ax, c)
            save_figure(fig, args.plot)
        return 0
    if args.contact_gap is not None:
        raise ValueError(f"--contact-gap {fmt(args.contact_gap)} applies to --curve only (where the traced "
                         "branch stops); a single equilibrium has no contact distance")
    if args.plot:
        raise ValueError(f"--plot {str(args.plot)!r}: fe static draws the Delta(Z) curve; give --curve ZMIN ZMAX")
    eq = fe.equilibrium()
    text = (f"{fe!r}: tip deflection {eq.tip:.6e} m, gap {eq.gap:.6e} m, "
            f"{'stable' if eq.stable else 'unstable (' + eq.info['stability'] + ')'}, "
            f"{eq.info['iterations']} Newton iterations")
    _emit(args, fe, {"equilibrium": {"tip_m": eq.tip, "gap_m": eq.gap, "stable": eq.stable, "u": eq.u,
                                     "iterations": eq.info["iterations"],
                                     "residual_norms": eq.info["residual_norms"]}}, text,
          table={"tip_m": [eq.tip], "gap_m": [eq.gap], "stable": [eq.stable],
                 "iterations": [eq.info["iterations"]]})
    return 0


def _energy_verdict(fe, energy) -> tuple[float, str, bool]:
    """(defect / largest energy term, sentence, unresolved?) for the balance of a run."""
    terms = ("kinetic", "bending", "stretching", "electric", "tip")
    scale = max(float(np.max(np.abs(energy[k]))) for k in terms)
    rel = float(np.max(np.abs(energy["defect"]))) / scale if scale > 0 else 0.0
    if rel > UNRESOLVED_DEFECT:
        return rel, (f"UNRESOLVED: the balance is off by {rel:.3g} of the largest energy in play (limit "
                     f"{UNRESOLVED_DEFECT:g}); the steps do not resolve this motion -- try a smaller --dt or "
                     "a smaller --W0"), True
    if fe.formulation == "paper":
        return rel, EXPECTED_DEFECT_NOTE, False
    if rel > VARIATIONAL_DEFECT_WARN:
        return rel, (f"warning: the variational balance should close to the integrator's accuracy; "
                     f"{rel:.3g} > {VARIATIONAL_DEFECT_WARN:g} means the steps are too coarse -- try a smaller --dt"), False
    return rel, "closes to the integrator's accuracy (variational formulation: H is conserved)", False


def _simulate(args) -> int:
    fe = _fe(args)
    omega_max = highest_frequency(fe, 1)
    if args.scheme == "generalized-alpha":  # the output is the step grid (checks shared with the sweep task)
        check_step_output(args.t_end, args.dt, omega_max, max_steps=args.max_steps)
    with run_progress(args, "fe simulate") as prog:
        tr = fe.simulate(args.t_end, dt=args.dt, W0=args.W0, Wdot0=args.Wdot0, scheme=args.scheme,
                         rho_inf=args.rho_inf, contact_gap=args.contact_gap, energy=not args.no_energy,
                         progress=prog, max_steps=args.max_steps)
    ana = {"dominant_omega": None, "dominant_hz": None, "omega_max": omega_max}
    om, why = dominant_frequency_report(tr.t, tr.W, omega_max=omega_max)  # None with the reason when meaningless
    if om is not None:
        ana.update(dominant_omega=om, dominant_hz=float(fe.params.to_hz(om)))
    else:
        ana["dominant_reason"] = why
    text = [f"{fe!r}, {args.scheme}: status {tr.status} ({tr.message}), {tr.info.get('n_steps')} steps",
            f"t_end reached {tr.t[-1]:.6g}; W in [{tr.W.min():.6e}, {tr.W.max():.6e}]; "
            f"min gap {tr.gap.min():.6e} m",
            "dominant frequency: " + (f"{ana['dominant_omega']:.8g} (nondimensional) = {ana['dominant_hz']:.6g} Hz"
                                      if ana["dominant_omega"] is not None else "n/a")]
    payload = {"status": tr.status, "message": tr.message, "info": tr.info,
               "event": None if tr.event is None else tr.event.__dict__,
               "t": tr.t, "t_s": tr.t_seconds, "W": tr.W, "Wdot": tr.Wdot, "tip_m": tr.tip, "gap_m": tr.gap,
               "analysis": ana}
    unresolved = False
    if tr.energy is not None:
        rel, verdict, unresolved = _energy_verdict(fe, tr.energy)
        text.append(f"energy balance defect max {np.max(np.abs(tr.energy['defect'])):.3e} "
                    f"(H0 = {tr.energy['total'][0]:.6e}; {rel:.3g} of the largest energy): {verdict}")
        payload["energy"] = tr.energy
        payload["energy_defect_relative"] = rel
        payload["energy_verdict"] = verdict
    _emit(args, fe, payload, "\n".join(text),
          table={"t": tr.t, "t_s": tr.t_seconds, "W": tr.W, "Wdot": tr.Wdot, "tip_m": tr.tip, "gap_m": tr.gap})
    if args.plot:
        from deafm.plots import new_figure, plot_time_history, save_figure

        fig, ax = new_figure()
        plot_time_history(ax, tr)
        save_figure(fig, args.plot)
    if unresolved:
        print(f"deafm: solver failure: fe simulate: the time history is not resolved (energy balance defect "
              f"{rel:.3g} of the largest energy > {UNRESOLVED_DEFECT:g}); its numbers must not be used. likely "
              "cause: time steps too coarse for the motion; try a smaller --dt or --W0", file=sys.stderr)
        return 1
    if tr.info.get("budget_used_up"):
        print(f"deafm: solver failure: fe simulate stopped at t = {tr.t[-1]:.6g} of --t-end {fmt(args.t_end)}: the "
              f"step budget --max-steps {args.max_steps} was used up; give a larger --max-steps or a shorter --t-end",
              file=sys.stderr)
        return 1
    if not tr.success or (tr.event is not None and tr.event.kind == "divergence"):
        print(f"deafm: solver failure: fe simulate stopped at t = {tr.t[-1]:.6g}: {tr.message}", file=sys.stderr)
        return 1
    return 0


def _critical(args) -> int:
    fe = _fe(args)
    cv = fe.critical_voltage(rtol=args.rtol)
    text = (f"{fe!r}: stability lost by {cv.kind} at phi_dc = {cv.phi_dc:.9g} V "
            f"(V = {cv.V:.6e}, P/eta = {cv.P_over_eta:.9g})")
    _emit(args, fe, {"phi_dc_v": cv.phi_dc, "kind": cv.kind, "V": cv.V, "P_over_eta": cv.P_over_eta,
                     "bracket_v": cv.bracket}, text)
    return 0


def _convergence(args) -> int:
    from .convergence import h_study

    ns = list(args.n_list)
    work = np.cumsum(ns, dtype=float) / float(sum(ns))  # the cost grows with n

    with run_progress(args, "fe convergence") as prog:
        def quantity(n):
            fe = _fe(args, n)
            q = float(np.real(fe.frequencies(1)[0])) if args.quantity == "omega1" else fe.equilibrium().tip
            if prog is not None:
                prog(work[ns.index(n)], f"{n} elements")
            return q

        table = h_study(quantity, ns)
    name = "omega1" if args.quantity == "omega1" else "tip_m"
    d = table.as_dict()
    payload = dict(d, quantity=name, formulation=model_options(args)["formulation"])
    emit(args, payload, f"{name}\n{table.to_text()}",
         table={"n_elements": ns, name: [float(v) for v in table.value]}, params=params_from_args(args))
    return 0


def register(subparsers) -> None:
    fe = subparsers.add_parser("fe", help="finite-element model (Eq. 19-20 on Hermite elements)",
                               description="The full nonlinear PDE on cubic Hermite beam elements.")
    sub = fe.add_subparsers(dest="fe_command", metavar="SUBCOMMAND")
    fe.set_defaults(func=lambda args: (fe.print_help(), 2)[1])

    p = sub.add_parser("modes", help="linearised frequencies, mode shapes and the stability verdict")
    _common(p)
    p.add_argument("--k", type=positive_int, default=4, help="number of modes (default 4)")
    p.set_defaults(func=_modes)

    p = sub.add_parser("static", help="equilibrium under the DC voltage, or the Delta(Z) curve")
    _common(p)
    p.add_argument("--curve", nargs=2, type=float, metavar=("ZMIN_M", "ZMAX_M"), default=None,
                   help="trace Delta(Z) between these separations (metres, e.g. 5e-9 60e-9) through the fold")
    p.add_argument("--contact-gap", type=float, default=None,
                   help=f"with --curve: the gap (m) at which the traced branch stops (default {CONTACT_GAP:g})")
    p.set_defaults(func=_static)

    p = sub.add_parser("simulate", help="transient response (generalized-alpha or method of lines)")
    _common(p)
    p.add_argument("--t-end", type=float, default=1.0, help="nondimensional end time (Eq. 18; default 1)")
    p.add_argument("--dt", type=float, default=None,
                   help="time step, nondimensional (default: T1/100); also the output spacing, checked "
                        "against the Nyquist limit")
    p.add_argument("--W0", type=float, default=1e-4,
                   help="initial ROM amplitude W, w(x, 0) = phi_1 W0 + f g (Eq. 21-26; default 1e-4)")
    p.add_argument("--Wdot0", type=float, default=0.0, help="initial ROM velocity dW/dt (default 0)")
    p.add_argument("--scheme", default="generalized-alpha",
                   choices=("generalized-alpha", "Radau", "BDF", "LSODA"),
                   help="time integrator: generalized-alpha (fixed step) or a scipy method of lines "
                        "(default generalized-alpha)")
    p.add_argument("--rho-inf", type=float, default=1.0,
                   help="generalized-alpha spectral radius at infinite frequency, in [0, 1] (default 1)")
    p.add_argument("--contact-gap", type=float, default=CONTACT_GAP,
                   help=f"contact distance, m: the run stops there (default {CONTACT_GAP:g})")
    p.add_argument("--no-energy", action="store_true", help="skip the energy balance")
    p.add_argument("--max-steps", type=positive_int, default=MAX_STEPS,
                   help=f"budget of time steps (default {MAX_STEPS}): generalized-alpha refuses a longer run "
                        "before it starts, the method of lines stops there (exit 1)")
    p.set_defaults(func=_simulate)

    p = sub.add_parser("critical-voltage", help="DC voltage of divergence or flutter")
    _common(p)
    p.add_argument("--rtol", type=float, default=1e-6, help="relative bracket width (default 1e-6)")
    p.set_defaults(func=_critical)

    p = sub.add_parser("convergence", help="h-refinement table of omega1 or the static tip deflection")
    _common(p, n_elements=False)
    p.add_argument("--quantity", default="omega1", choices=("omega1", "tip"),
                   help="omega1: the first linearised frequency (nondimensional); tip: the static tip "
                        "deflection (m) (default omega1)")
    p.add_argument("--n-list", type=positive_int, nargs="+", default=[4, 8, 16, 32],
                   help="increasing element counts of the study (default 4 8 16 32)")
    p.set_defaults(func=_convergence)

    from deafm.periodic.cli import add_periodic_commands

    add_periodic_commands(sub, _common, _fe, header=_fe_header, omega1=_omega1,
                          rebuild=lambda fe, prm: BeamFE(prm, fe.n_elements, fe.formulation))


def _fe_header(fe):
    return {"params": fe.params.as_dict(), "formulation": fe.formulation, "n_elements": fe.n_elements}


def _omega1(fe):
    dc = BeamFE(fe.params.replace(phi_ac=0.0), fe.n_elements, fe.formulation)
    return float(np.real(dc.frequencies(1)[0]))
