"""``deafm rom ...``: the reduced-order model from the command line.

Subcommands (all take --preset, --params FILE, --set KEY=VALUE, --json, --csv FILE, --plot FILE; the
model keys are set like the Params fields: ``--set n_modes=2``, ``--set formulation=variational``):

* ``coefficients`` -- Y1..Y11 (Eq. 28) and the groups of Eq. 31-45 (omega0, alpha_q, alpha_c, F1..F3).
* ``simulate``     -- time integration (Eq. 27/35/42, or the cubic Eq. 37/45); contact event.
* ``static``       -- equilibrium, linearised frequencies and the Delta(Z) curve with its folds.
* ``backbone``     -- Eq. 39, frequency versus amplitude.
* ``frc``          -- Eq. 46 frequency response (corrected, or ``--printed``), jumps.
* ``frequency-shift`` -- FM-AFM Delta f against Z at fixed tip amplitudes, with the first-order formula.


* ``approach``     -- AM approach curve: amplitude, phase, min gap against Z, folds, approach/retract.

``--json`` prints SI values (metres, seconds, Hz: the unit ends the key, ``tip_m``, ``t_s``,
``f_hz``) beside the nondimensional ones (keys without a unit suffix: ``t``, ``W``, ``omega``), and
the resolved parameters (``params``: ``--params`` of the output replays the run); ``--csv FILE``
writes the result table. ``simulate`` samples its output from the highest linearised frequency
(and 2 Omega under AC voltage) so the reported frequency is never an alias, and checks an explicit
``--n-points`` against that Nyquist limit. ``--plot FILE``
works on every subcommand: the mode shapes phi_n and g of Eq. 23 (coefficients), the four-panel
response of Fig. 9-11 -- time history, phase plane, stroboscopic Poincare map when phi_ac != 0, FFT
(simulate), Delta(Z) (static, Fig. 12), Eq. 39 (backbone, Fig. 5), Eq. 46 (frc, Fig. 6-8).
``simulate`` also reports the dominant frequency of W (:mod:`deafm.signals`) and, for a forced
run, the stroboscopic section at 2 pi / Omega (Eq. 41). When omega0^2 <= 0 ``coefficients`` reports
omega0 as null with the reason, and backbone/frc fail with it.
"""

from __future__ import annotations

import dataclasses
import sys

import numpy as np

from deafm import signals
from deafm import validate
from deafm.cli_common import (add_params_args, dominant_frequency_report, emit, fmt, highest_frequency, int_at_least,
                              model_options, output_points, params_from_args)
from deafm.progress import run_progress
from deafm.constants import CONTACT_GAP
from deafm.shapes import lifting_function

from .integrate import MAX_STEPS
from .rom import ROM

__all__ = ["register"]


def _rom(args) -> ROM:
    return ROM(params_from_args(args), **model_options(args))


def _header(rom: ROM) -> dict:
    nd = rom.nd
    return {"params": dataclasses.asdict(rom.params),
            "nondim": {k: getattr(nd, k) for k in ("eta1", "eta2", "beta1", "beta2", "eta3", "V", "Z",
                                                    "c", "Omega", "V_DC", "V_AC")},
            "n_modes": rom.n_modes, "formulation": rom.formulation,
            "time_scale_s": rom.params.time_scale}


def _plot(args, draw) -> None:
    if not args.plot:
        return
    from deafm.plots import new_figure, save_figure

    fig, ax = new_figure()
    draw(ax)
    save_figure(fig, args.plot)


def _emit(args, rom, payload, text, table=None):
    emit(args, payload, text, table=table, params=rom.params)


# -- subcommands ------------------------------------------------------------------------------

def _coefficients(args) -> int:
    rom = _rom(args)
    c = rom.coefficients
    s = c.summary()
    payload = _header(rom)
    payload["Y"] = c.Y
    payload["groups"] = s
    payload["omega0_hz"] = float(rom.params.to_hz(c.omega0)) if c.omega0_defined else None
    lines = [f"ROM coefficients ({rom.formulation}, {rom.n_modes} mode(s), {c.n_quad} Gauss points)"]
    if rom.n_modes == 1:
        lines += [f"  {k:4s} = {v: .8g}" for k, v in c.Y.items()]
    else:
        lines += [f"  {k:4s} shape {np.shape(v)}" for k, v in c.Y.items()]
    lines += ["Eq. 31-45 (first mode):"]
    lines += [f"  {k:14s} = {v: .8g}" for k, v in s.items() if isinstance(v, float)]
    if c.omega0_defined:
        lines.append(f"  omega0 = {c.omega0:.8g} (nondimensional) = {payload['omega0_hz']:.6g} Hz")
    else:
        payload["note"] = s["note"]
        lines.append("  omega0 = undefined")
        lines.append(f"  note: {s['note']}")
    _emit(args, rom, payload, "\n".join(lines),
          table={"name": list(c.Y) + [k for k, v in s.items() if isinstance(v, float)],
                 "value": [float(np.ravel(v)[0]) if np.ndim(v) else float(v) for v in c.Y.values()]
                 + [v for v in s.values() if isinstance(v, float)]})

    def draw(ax):
        x = np.linspace(0.0, 1.0, 201)
        for n, phi in enumerate(rom.modes(x), start=1):
            ax.plot(x, phi, label=f"phi_{n}")
        gx = lifting_function(x)
        ax.plot(x, gx / np.max(np.abs(gx)), "k--", label="g / max|g| (Eq. 23)")
        ax.set_xlabel("x / L (-)")
        ax.set_ylabel("mode shape (-)")
        ax.legend(fontsize=8)

    _plot(args, draw)
    return 0


def _forcing_period(rom: ROM):
    """2 pi / Omega (Eq. 41) when the voltage has an AC part, else None."""
    p = rom.params
    return 2.0 * np.pi / p.Omega if p.phi_ac != 0 and p.Omega > 0 else None


def _analysis(rom: ROM, traj, t_min, period, omega_max) -> dict:
    """Dominant frequency (:func:`deafm.cli_common.dominant_frequency_report`: None with a reason when
    the sampling cannot resolve ``omega_max``, fewer than 3 periods of it fit in the record, or it lies
    beyond the frequencies the run can hold) and, for a forced run, the stroboscopic Poincare section of the
    trajectory; each entry None with a reason when the run is too short."""
    out = {"t_min": t_min, "dominant_omega": None, "dominant_hz": None, "poincare": None,
           "omega_max": omega_max}
    om, why = dominant_frequency_report(traj.t, traj.W, t_min=t_min, omega_max=omega_max)
    if om is not None:
        out.update(dominant_omega=om, dominant_hz=float(rom.params.to_hz(om)))
    else:
        out["dominant_reason"] = why
    if period is not None:
        try:
            tk, yk, vk = signals.poincare_stroboscopic(traj.t, traj.W, traj.Wdot, period, t_min=t_min)
            out["poincare"] = {"period": period, "t": tk, "W": yk, "Wdot": vk}
        except ValueError as exc:
            out["poincare_reason"] = str(exc)
    return out


def _simulate(args) -> int:
    rom = _rom(args)
    if args.t_min is not None and not (np.isfinite(args.t_min) and 0 <= args.t_min < args.t_end):
        raise ValueError(f"--t-min must be a finite time in [0, t_end = {fmt(args.t_end)}), got {fmt(args.t_min)}")
    omega_max = highest_frequency(rom, rom.n_modes)
    n_points = output_points(args.t_end, omega_max, args.n_points)
    with run_progress(args, "rom simulate") as prog:
        traj = rom.simulate(args.t_end, W0=args.W0, Wdot0=args.Wdot0, model=args.model, method=args.method,
                            rtol=args.rtol, atol=args.atol, t_eval=n_points,
                            contact_gap=args.contact_gap, keep_constant=args.keep_constant,
                            keep_vac2=args.keep_vac2, progress=prog, max_steps=args.max_steps)
    period = _forcing_period(rom)
    if traj.status == -1:  # no analysis of a failed run: its samples end where the solver gave up
        ana = {"t_min": args.t_min, "dominant_omega": None, "dominant_hz": None, "poincare": None,
               "omega_max": omega_max, "dominant_reason": f"the integrator failed: {traj.message}"}
    else:
        ana = _analysis(rom, traj, args.t_min, period, omega_max)
    payload = _header(rom)
    payload.update(status=traj.status, message=traj.message, info=traj.info,
                   event=dataclasses.asdict(traj.event) if traj.event else None,
                   t=traj.t, t_s=traj.t_seconds, W=traj.W, Wdot=traj.Wdot, tip_m=traj.tip,
                   gap_m=traj.gap, analysis=ana)
    ev = traj.event.message if traj.event else "none"
    dom = (f"{ana['dominant_omega']:.8g} (nondimensional) = {ana['dominant_hz']:.6g} Hz"
           if ana["dominant_omega"] is not None else "n/a")
    text = (f"simulate ({args.model}, {args.method}): t in [0, {traj.t[-1]:.6g}], status {traj.status}\n"
            f"  W in [{traj.W.min():.6g}, {traj.W.max():.6g}], min gap {traj.gap.min():.6g} m\n"
            f"  event: {ev}\n  dominant frequency: {dom}\n"
            f"  nfev {traj.info['nfev']}, njev {traj.info['njev']}, nlu {traj.info['nlu']}")
    if ana["poincare"] is not None:
        text += f"\n  Poincare section: {ana['poincare']['t'].size} points at period {period:.6g}"
    _emit(args, rom, payload, text, table={"t": traj.t, "t_s": traj.t_seconds, "W": traj.W, "Wdot": traj.Wdot,
                                           "tip_m": traj.tip, "gap_m": traj.gap})
    if args.plot:  # time history, phase plane, Poincare map (forced runs), FFT (Fig. 9-11)
        from deafm.plots import response_figure, save_figure

        use_period = period if ana["poincare"] is not None else None
        save_figure(response_figure(traj, period=use_period, t_min=args.t_min), args.plot)
    if traj.status == -1 and traj.info.get("budget_used_up"):
        rate = args.max_steps / traj.t[-1] if traj.t[-1] > 0 else float("inf")
        print(f"deafm: solver failure: rom simulate stopped at t = {traj.t[-1]:.6g} of --t-end {fmt(args.t_end)}: "
              f"the step budget --max-steps {args.max_steps} was used up (the whole run takes about "
              f"{rate * args.t_end:.3g} steps at this rate); give a larger --max-steps or a shorter --t-end. "
              "The output holds the samples computed; no frequency is reported for an unfinished run.",
              file=sys.stderr)
        return 1
    if traj.status == -1:
        print(_failure_paragraph(traj, args.t_end), file=sys.stderr)
        return 1
    if traj.event is not None and traj.event.kind == "divergence":  # unbounded: no usable numbers
        print(f"deafm: solver failure: rom simulate {traj.event.message}", file=sys.stderr)
        return 1
    return 0


def _failure_paragraph(traj, t_end) -> str:
    """The solver-failure paragraph of a run that stopped before t_end without an event."""
    w0, w1 = float(traj.W[0]), float(np.max(np.abs(traj.W)))
    cause = (f"the state diverged (|W| grew from {abs(w0):.3g} to {w1:.3g}): the initial amplitude is too large "
             "for this model, or the parameters admit no bounded motion"
             if w1 > 4 * max(abs(w0), 1e-300) else "the problem is too stiff for these tolerances; "
             "try --method Radau or a larger --rtol")
    return (f"deafm: solver failure: the integrator stopped at t = {traj.t[-1]:.6g} of t_end = {fmt(t_end)}: "
            f"{str(traj.message).rstrip('.')}. diagnostics: nfev = {traj.info['nfev']}, steps = {traj.info['n_steps']}. "
            f"likely cause: {cause}. No frequency is reported for a failed run.")


def _static(args) -> int:
    rom = _rom(args)
    p = rom.params
    z_max = args.z_max if args.z_max is not None else p.Z
    for name, z in (("--z-min", args.z_min), ("--z-max", z_max)):
        validate.positive(name, z, "a finite separation > 0 in metres")
    if not args.z_min < z_max:
        raise ValueError(f"--z-min must be below --z-max (or the preset's Z), got {fmt(args.z_min)} >= {fmt(z_max)}")
    try:
        eq = rom.equilibrium()
        eq_error = None
    except RuntimeError as exc:  # no equilibrium near W = 0, e.g. Z below the jump-to-contact distance
        eq, eq_error = None, str(exc)
    if eq is not None:
        om = rom.frequencies(rom.n_modes, about=eq.u)
        om_list = [complex(w) if np.iscomplexobj(om) else float(w) for w in om]
        eq_json = {"W": eq.u, "tip_m": eq.tip, "gap_m": eq.gap, "stable": eq.stable,
                   "iterations": eq.info["iterations"]}
        om_hz = [float(p.to_hz(w)) for w in om_list] if not np.iscomplexobj(om) else None
        eq_text = (f"  equilibrium tip {eq.tip:.6g} m, gap {eq.gap:.6g} m, stable {eq.stable}\n"
                   f"  frequencies (nondimensional): {', '.join(f'{w:.8g}' for w in om_list)}\n")
    else:
        om_list, om_hz, eq_json = None, None, None
        eq_text = f"  no equilibrium at this Z: {eq_error}\n"
    with run_progress(args, "rom static: Delta(Z)"):
        curve = rom.static_curve(np.array([args.z_min, z_max]), contact_gap=args.contact_gap)
    payload = _header(rom)
    payload.update(equilibrium=eq_json, equilibrium_error=eq_error, frequencies=om_list,
                   frequencies_hz=om_hz,
                   curve={"Z_m": curve.Z, "delta_m": curve.delta, "stable": curve.stable,
                          "folds_m": curve.folds, "reason": curve.info["reason"],
                          "Z": curve.Z / p.L, "delta": curve.delta / p.L,
                          "folds": [(z / p.L, d / p.L) for z, d in curve.folds]})
    folds = ", ".join(f"Z = {z:.6g} m, Delta = {d:.6g} m" for z, d in curve.folds) or "none"
    text = (f"static ({rom.formulation}, {rom.n_modes} mode(s)) at Z = {p.Z:.6g} m:\n" + eq_text +
            f"  Delta(Z) on [{args.z_min:.3g}, {z_max:.3g}] m: {curve.Z.size} points, folds: {folds}")
    _emit(args, rom, payload, text, table={"Z_m": curve.Z, "delta_m": curve.delta, "stable": curve.stable})

    def draw(ax):
        from deafm.plots import plot_static_curve

        plot_static_curve(ax, curve)

    _plot(args, draw)
    return 0


def _backbone(args) -> int:
    rom = _rom(args)
    c = rom.coefficients
    validate.positive("--a-max", args.a_max, "a finite amplitude > 0")
    rom._check_amplitude("--a-max", args.a_max)  # inside the range of Eq. 39, named as the option
    validate.integer_at_least("--n", args.n, 2, ">= 2 (points on the backbone)")
    a = np.linspace(0.0, args.a_max, args.n)
    om = rom.backbone(a)
    payload = _header(rom)
    payload.update(a=a, omega=om, omega_hz=rom.params.to_hz(om), omega0=c.omega0,
                   omega0_hz=float(rom.params.to_hz(c.omega0)),
                   tip_amplitude_m=rom.params.to_metres(a * abs(rom.p[0])),
                   alpha_q=c.alpha_q, alpha_c=c.alpha_c,
                   kind="softening" if om[-1] < om[0] else "hardening")
    text = (f"backbone Eq. 39: omega0 = {c.omega0:.8g}, alpha_q = {c.alpha_q:.8g}, alpha_c = {c.alpha_c:.8g}\n"
            f"  omega({args.a_max:.3g}) = {om[-1]:.8g} ({payload['kind']})")
    _emit(args, rom, payload, text, table={"a": a, "omega": om, "f_hz": payload["omega_hz"],
                                           "tip_amplitude_m": payload["tip_amplitude_m"]})

    def draw(ax):
        from deafm.plots import plot_backbone

        plot_backbone(ax, a, om)

    _plot(args, draw)
    return 0


#: AC amplitude of Fig. 7-8 (Section 5: "Phi_ac = 20 Volt"), used by ``frc`` when none is given.
FRC_DEFAULT_PHI_AC = 20.0


def _frc(args) -> int:
    p = params_from_args(args)
    note = None
    if p.phi_ac == 0 and p.phi_dc != 0 and not _phi_ac_given(args):
        p = p.replace(phi_ac=FRC_DEFAULT_PHI_AC)
        note = (f"the parameters have no AC voltage (phi_ac = 0): using phi_ac = {FRC_DEFAULT_PHI_AC:g} V of "
                "Fig. 7-8; give --set phi_ac=... to choose")
    rom = ROM(p, **model_options(args))
    if args.method == "shooting":
        return _frc_shooting(args, rom)
    if args.method == "hb":  # continued periodic orbits (deafm.periodic)
        from deafm.periodic.cli import run_frc

        return run_frc(args, rom, rom.coefficients.omega0, _header(rom), model=args.model)
    fr = rom.multiple_scales_response(printed=args.printed, n=args.n)
    payload = _header(rom)
    payload.update(a=fr.a, sigma=fr.sigma, Omega=fr.Omega, Omega_hz=rom.params.to_hz(fr.Omega),
                   stable=fr.stable, jumps=fr.jumps,
                   jumps_hz=[(float(rom.params.to_hz(o)), a) for o, a in fr.jumps],
                   kappa=fr.kappa, mu=fr.mu, G=fr.G, printed=fr.printed, a_max=fr.info["a_max"],
                   tip_amplitude_m=rom.params.to_metres(fr.a * abs(rom.p[0])))
    jumps = ", ".join(f"Omega = {o:.10g} (a = {a:.4g})" for o, a in fr.jumps) or "none"
    peak = "none (C = 0)" if fr.info["a_max"] is None else f"{fr.info['a_max']:.6g}"
    text = (f"frequency response Eq. 46 ({'as printed' if fr.printed else 'corrected'}): "
            f"kappa = {fr.kappa:.6g}, mu = {fr.mu:.4g}, F1/(2 omega0) = {fr.G:.4g}\n"
            f"  peak amplitude {peak}; jumps: {jumps}")
    if note:
        payload["note"] = note
        text += f"\n  note: {note}"
    _emit(args, rom, payload, text, table={"a": fr.a, "sigma_lower": fr.sigma[0], "sigma_upper": fr.sigma[1],
                                           "Omega_lower": fr.Omega[0], "Omega_upper": fr.Omega[1],
                                           "tip_amplitude_m": payload["tip_amplitude_m"]})

    def draw(ax):
        from deafm.plots import plot_frc

        x = np.concatenate([fr.sigma[0], fr.sigma[1][::-1]])
        y = np.concatenate([fr.a, fr.a[::-1]])
        st = np.concatenate([fr.stable[0], fr.stable[1][::-1]])
        plot_frc(ax, x, y, st)

    _plot(args, draw)
    return 0


def _frc_shooting(args, rom) -> int:
    """Stepped sweep of shooting orbits (monodromy stability) over --n values of Omega, each Newton
    solve started from the previous orbit; stops at the first non-converged orbit (e.g. past a fold)."""
    from deafm.errors import SolverError
    from deafm.periodic.cli import _range
    from deafm.progress import run_progress

    lo, hi = _range(args, rom.coefficients.omega0)
    Om = np.linspace(lo, hi, args.n)
    orbits, guess, end = [], None, "range done"
    with run_progress(args, "shooting sweep") as prog:
        for k, w in enumerate(Om):
            try:
                o = rom.periodic_orbit(float(w), method="shooting", subharmonic=args.subharmonic, guess=guess,
                                       model=args.model)
            except (SolverError, ValueError) as exc:
                end = f"no convergence at Omega = {w:.8g}: {exc}"
                break
            orbits.append(o)
            guess = o
            if prog is not None:
                prog((k + 1) / args.n, f"Omega = {w:.8g}, max|mu| = {np.max(np.abs(o.multipliers)):.6g}")
    om = [o.Omega for o in orbits]
    amp = [o.amplitude for o in orbits]
    st = [bool(o.stable) for o in orbits]
    payload = _header(rom)
    payload.update(method="shooting", Omega=om, amplitude_m=amp, stable=st, end_reason=end)
    lines = [f"periodic frequency response by shooting (stepped, {len(orbits)} of {args.n} orbits), "
             f"Omega in [{lo:.8g}, {hi:.8g}]: max amplitude {max(amp, default=float('nan')):.6g} m, "
             f"{st.count(False)} unstable; end: {end}"]
    table = {"branch": [0] * len(om), "subharmonic": [args.subharmonic] * len(om), "Omega": om,
             "amplitude_m": amp, "stable": [int(x) for x in st]}
    _emit(args, rom, payload, "\n".join(lines), table=table)
    if args.plot:
        from deafm.plots import _split_plot

        _plot(args, lambda ax: _split_plot(ax, np.array(om), np.array(amp) * 1e9, np.array(st)))
    return 0


def _phi_ac_given(args) -> bool:
    """phi_ac set by --set or by the --params file (then 0 is meant)."""
    from deafm.cli_common import parse_set, read_params_file

    if "phi_ac" in parse_set(args.set, MODEL_KEYS):
        return True
    return args.params is not None and "phi_ac" in read_params_file(args.params)


# -- registration -----------------------------------------------------------------------------

#: the model keys (``--set KEY=VALUE``) and their defaults: the modes of Eq. 21, and the Galerkin
#: projection of Eq. 19-20 as printed ("paper") or of Hamilton's weak form ("variational")
MODEL_KEYS = {"n_modes": 1, "formulation": "paper"}


def _common(p):
    add_params_args(p, model_keys=MODEL_KEYS)


def register(subparsers) -> None:
    rom = subparsers.add_parser("rom", help="reduced-order model (Sections 2-7)",
                                description="The paper's extended-Galerkin reduced-order model.")
    sub = rom.add_subparsers(dest="rom_command", metavar="SUBCOMMAND")
    rom.set_defaults(func=lambda args: (rom.print_help(), 2)[1])

    p = sub.add_parser("coefficients", help="Y1..Y11 and the groups of Eq. 31-45")
    _common(p)
    p.set_defaults(func=_coefficients)

    p = sub.add_parser("simulate", help="time integration with contact detection")
    _common(p)
    p.add_argument("--t-end", type=float, default=10.0, help="nondimensional end time (Eq. 18; default 10)")
    p.add_argument("--W0", type=float, default=1e-4,
                   help="initial first-mode amplitude W(0), nondimensional (default 1e-4, Fig. 2)")
    p.add_argument("--Wdot0", type=float, default=0.0,
                   help="initial velocity dW/dt(0), nondimensional (default 0)")
    p.add_argument("--model", default="full", choices=("full", "cubic"),
                   help="full: Eq. 27/35/42 with f exact; cubic: the Taylor-expanded Eq. 37/45 (default full)")
    p.add_argument("--method", default="BDF", choices=("BDF", "Radau", "LSODA"),
                   help="scipy integrator, with the exact Jacobian (default BDF)")
    p.add_argument("--rtol", type=float, default=1e-10, help="integrator relative tolerance (default 1e-10)")
    p.add_argument("--atol", type=float, default=1e-14,
                   help="integrator absolute tolerance on W, nondimensional (default 1e-14)")
    p.add_argument("--n-points", type=int, default=None,
                   help=f"uniform output points (default: {signals.SAMPLES_PER_PERIOD} per period of the highest "
                        "linearised frequency and of 2 Omega, at least 2001); checked against the Nyquist limit")
    p.add_argument("--contact-gap", type=float, default=CONTACT_GAP, help="contact distance, m")
    p.add_argument("--keep-constant", action="store_true",
                   help="cubic model: keep the constant load Eq. 45 drops (erratum 3)")
    p.add_argument("--keep-vac2", action="store_true",
                   help="cubic model: keep the V_AC^2 term Eq. 43 drops (erratum 8)")
    p.add_argument("--t-min", type=float, default=None,
                   help="drop t < T_MIN (transient) from the spectrum and the Poincare section")
    p.add_argument("--max-steps", type=int_at_least(1), default=MAX_STEPS,
                   help=f"budget of solver steps: the run stops there, exit 1 (default {MAX_STEPS}; the paper's "
                        "run takes about 1650 per unit of time)")
    p.set_defaults(func=_simulate)

    p = sub.add_parser("static", help="equilibrium, frequencies and the Delta(Z) curve")
    _common(p)
    p.add_argument("--z-min", type=float, default=0.5e-9, help="smallest Z, m (default 0.5 nm)")
    p.add_argument("--z-max", type=float, default=None, help="largest Z, m (default: the preset's Z)")
    p.add_argument("--contact-gap", type=float, default=CONTACT_GAP, help="contact distance, m")
    p.set_defaults(func=_static)

    p = sub.add_parser("backbone", help="Eq. 39 frequency versus amplitude")
    _common(p)
    p.add_argument("--a-max", type=float, default=2e-4, help="largest amplitude a0 (default 2e-4)")
    p.add_argument("--n", type=int, default=51, help="points on the backbone, a in [0, A_MAX] (default 51)")
    p.set_defaults(func=_backbone)

    p = sub.add_parser("frc", help="Eq. 46 frequency response with jumps",
                       description=f"Eq. 46 frequency response; without an AC voltage in the parameters it uses "
                                   f"phi_ac = {FRC_DEFAULT_PHI_AC:g} V (Fig. 7-8).")
    _common(p)
    p.add_argument("--printed", action="store_true", help="evaluate Eq. 46 exactly as printed")
    p.add_argument("--n", type=int, default=400,
                   help="amplitudes on the Eq. 46 curve, or Omega values of the shooting sweep (default 400)")
    p.add_argument("--method", default="multiple-scales", choices=("multiple-scales", "hb", "shooting"),
                   help="Eq. 46 (default), harmonic-balance continuation, or a stepped sweep of shooting "
                        "orbits over --n values (both with Floquet stability)")
    p.add_argument("--model", default="full", choices=("full", "cubic"), help="--method hb: Eq. 27 or Eq. 45")
    from deafm.periodic.cli import add_branch_args

    add_branch_args(p)
    p.set_defaults(func=_frc)

    from deafm.periodic.cli import add_periodic_commands

    # frc (Eq. 46 by default, --method hb|shooting) and backbone (Eq. 39) are the ROM's own, above
    add_periodic_commands(sub, _common, _rom, header=_header, omega1=lambda r: r.coefficients.omega0,
                          rebuild=lambda r, prm: ROM(prm, n_modes=r.n_modes, formulation=r.formulation),
                          skip=("frc", "backbone"))
