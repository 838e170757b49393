"""Command-line pieces of the periodic verbs, shared by ``deafm rom`` and ``deafm fe``:
``frc --method hb`` (continued frequency response), ``stability-chart``, ``backbone`` (FE),
``frequency-shift`` (FM-AFM Delta f against Z, :mod:`.fmshift`),
``approach`` (the AM approach curve, :mod:`deafm.periodic.approach`);
each with the shared ``--json``, ``--csv FILE`` and ``--plot FILE`` (:mod:`deafm.cli_common`).
Continuations report their progress on stderr (:mod:`deafm.progress`: off with ``--quiet`` and when
stderr is not a terminal, unless ``--progress``).
"""

from __future__ import annotations

import numpy as np

from deafm.cli_common import emit, int_at_least

from .chart import MAX_POINTS as CHART_MAX_POINTS
from deafm.progress import run_progress

__all__ = ["add_periodic_commands", "add_branch_args", "add_chart_args", "add_fmshift_args", "add_approach_args",
           "run_frc", "run_chart", "run_backbone", "run_fmshift", "run_approach"]

#: the periodic subcommands of every model (``add_periodic_commands``), in the order of ``--help``
COMMANDS = ("frc", "stability-chart", "approach", "backbone", "frequency-shift")


def add_periodic_commands(sub, common, load, *, header, omega1, rebuild, skip=()):
    """Register the periodic subcommands (:data:`COMMANDS` but ``skip``) of one model, once for all
    models. ``common(p)`` adds the model's construction arguments, ``load(args)`` builds the model (a
    :class:`deafm.periodic.verbs.PeriodicModel`), ``header(model)`` is the payload header,
    ``omega1(model)`` the linear frequency that centres the default ranges, ``rebuild(model, params)``
    the same model at other parameters (the approach curve's Z_far and Omega)."""
    unknown = sorted(set(skip) - set(COMMANDS))
    if unknown:
        raise ValueError(f"skip must name periodic subcommands {COMMANDS}, got {unknown}")

    def run(fn, *extra):
        def func(args):
            m = load(args)
            return fn(args, m, *(e(m) for e in extra))
        return func

    def approach(args, m):
        return run_approach(args, m, lambda prm: rebuild(m, prm),
                            lambda mm: float(np.real(mm.frequencies(1)[0])), header(m))

    specs = {
        "frc": ("periodic frequency response (harmonic balance, Floquet stability)", add_branch_args,
                run(run_frc, omega1, header)),
        "stability-chart": ("Floquet chart of the static equilibrium in (Omega, phi_ac)", add_chart_args,
                            run(run_chart, omega1, header)),
        "approach": ("AM approach curve: amplitude and phase against Z (continuation, folds)",
                     add_approach_args, run(approach)),
        "backbone": ("free undamped orbits continued in amplitude (nonlinear normal mode)", add_backbone_args,
                     run(run_backbone, header)),
        "frequency-shift": ("FM-AFM frequency shift against Z at fixed tip amplitudes, with the first-order "
                            "formula", add_fmshift_args, run(run_fmshift, header)),
    }
    for name in COMMANDS:
        if name in skip:
            continue
        text, add_args, func = specs[name]
        p = sub.add_parser(name, help=text)
        common(p)
        add_args(p)
        p.set_defaults(func=func)


def add_branch_args(p):
    p.add_argument("--omega-min", type=float, default=None,
                   help="lowest Omega (nondimensional; default 0.98 x 2 omega1 for --around 2, ...)")
    p.add_argument("--omega-max", type=float, default=None, help="highest Omega (nondimensional)")
    p.add_argument("--around", type=float, default=1.0,
                   help="default range centre in units of the linear frequency omega1 (2: principal tongue)")
    p.add_argument("--harmonics", type=int_at_least(1), default=7, help="harmonics H of the balance (default 7)")
    p.add_argument("--subharmonic", type=int, default=1, choices=(1, 2, 3),
                   help="base frequency Omega / nu of the response (default 1)")
    p.add_argument("--max-points", type=int_at_least(2), default=400,
                   help="continuation points at most (default 400)")
    p.add_argument("--no-switch", action="store_true", help="no branch switching at period doublings")


def add_chart_args(p):
    p.add_argument("--omega-min", type=float, default=None, help="default 0.9 omega1")
    p.add_argument("--omega-max", type=float, default=None, help="default 2.1 omega1")
    p.add_argument("--n-omega", type=int_at_least(2), default=40, help="grid points in Omega (default 40)")
    p.add_argument("--phi-min", type=float, default=0.0, help="lowest phi_ac (V)")
    p.add_argument("--phi-max", type=float, default=40.0, help="highest phi_ac (V)")
    p.add_argument("--n-phi", type=int_at_least(1), default=40, help="grid points in phi_ac (default 40)")
    p.add_argument("--n-steps", type=int_at_least(8), default=64, help="Gauss steps per forcing period (default 64)")
    p.add_argument("--max-points", type=int_at_least(1), default=CHART_MAX_POINTS,
                   help=f"grid points (n-omega x n-phi) at most, each one monodromy (default {CHART_MAX_POINTS})")


def _range(args, omega1):
    lo = args.omega_min if args.omega_min is not None else 0.98 * args.around * omega1
    hi = args.omega_max if args.omega_max is not None else 1.02 * args.around * omega1
    return lo, hi


def _branch_table(branches):
    """The branches as CSV columns: branch index, subharmonic, Omega, amplitude (m), stable."""
    cols = {"branch": [], "subharmonic": [], "Omega": [], "amplitude_m": [], "stable": []}
    for k, br in enumerate(branches):
        nu = br.info.get("subharmonic", 1)
        for om, a, st in zip(br.Omega, br.amplitude, br.stable):
            for key, v in zip(cols, (k, nu, float(om), float(a), int(bool(st)))):
                cols[key].append(v)
    return cols


def run_frc(args, obj, omega1, header, **verb_options) -> int:
    lo, hi = _range(args, omega1)
    with run_progress(args, "frequency response (continuation)"):
        br = obj.frequency_response((lo, hi), harmonics=args.harmonics, subharmonic=args.subharmonic,
                                      max_points=args.max_points, switch=not args.no_switch, **verb_options)
    branches = [br] + list(br.children)
    payload = dict(header, Omega_range=[lo, hi], branches=[b.to_dict() for b in branches])
    lines = [f"periodic frequency response by harmonic balance (H = {args.harmonics}), "
             f"Omega in [{lo:.8g}, {hi:.8g}]"]
    for k, b in enumerate(branches):
        lines.append(f"  branch {k} (subharmonic {b.info.get('subharmonic', 1)}): {len(b)} points, "
                     f"max amplitude {b.amplitude.max():.6g} m, {int(np.sum(~b.stable))} unstable, "
                     f"end: {b.end_reason}")
        for f in b.bifurcations:
            lines.append(f"    {f.kind} at Omega = {f.Omega:.10g}, amplitude {f.amplitude:.6g} m")
    emit(args, payload, "\n".join(lines), table=_branch_table(branches), params=obj.params)
    if args.plot:
        from deafm.plots import new_figure, save_figure

        fig, ax = new_figure()
        for k, b in enumerate(branches):
            b.plot(ax, label=f"branch {k} (nu = {b.info.get('subharmonic', 1)})")
        ax.legend()
        save_figure(fig, args.plot)
    return 0


def run_chart(args, model, omega1, header) -> int:
    lo = args.omega_min if args.omega_min is not None else 0.9 * omega1
    hi = args.omega_max if args.omega_max is not None else 2.1 * omega1
    points = args.n_omega * args.n_phi
    if points > args.max_points:  # before any grid is allocated
        raise ValueError(f"--n-omega {args.n_omega} x --n-phi {args.n_phi} = {points} grid points, more than "
                         f"--max-points {args.max_points} (each point is one monodromy); give a coarser grid or "
                         "raise --max-points")
    Om = np.linspace(lo, hi, args.n_omega)
    ph = np.linspace(args.phi_min, args.phi_max, args.n_phi)
    with run_progress(args, "stability chart"):
        ch = model.stability_chart(Omega=Om, phi_ac=ph, n_steps=args.n_steps, max_points=args.max_points)
    payload = dict(header, Omega=ch.Omega, phi_ac=ch.values, max_multiplier=ch.max_multiplier,
                   boundaries=[b for b in ch.boundaries], kinds=ch.info["kinds"])
    lines = [f"stability chart of the static equilibrium: {args.n_phi} x {args.n_omega} grid, "
             f"{int(ch.unstable.sum())} unstable points, {len(ch.boundaries)} boundary curve(s)"]
    for b, k in zip(ch.boundaries, ch.info["kinds"]):
        lines.append(f"  {k}: {len(b)} points, Omega {b[:, 0].min():.8g} .. {b[:, 0].max():.8g}, "
                     f"phi_ac {b[:, 1].min():.4g} .. {b[:, 1].max():.4g} V")
    P, O = np.meshgrid(ch.values, ch.Omega, indexing="ij")
    table = {"phi_ac_v": P.ravel(), "Omega": O.ravel(), "max_multiplier": ch.max_multiplier.ravel(),
             "unstable": ch.unstable.ravel().astype(int)}
    emit(args, payload, "\n".join(lines), table=table, params=model.params)
    if args.plot:
        from deafm.plots import new_figure, save_figure

        fig, ax = new_figure()
        ch.plot(ax)
        save_figure(fig, args.plot)
    return 0


def add_backbone_args(p):
    p.add_argument("--a-max", type=float, default=20e-9, help="largest tip amplitude, m (default 20 nm)")
    p.add_argument("--n", type=int_at_least(1), default=10, help="amplitudes from a-max/n to a-max (default 10)")
    p.add_argument("--harmonics", type=int_at_least(1), default=5, help="harmonics H of the balance (default 5)")


def run_backbone(args, model, header) -> int:
    a = np.linspace(args.a_max / args.n, args.a_max, args.n)
    om = model.nnm_backbone(a, harmonics=args.harmonics)
    payload = dict(header, amplitude_m=a, omega=om)
    lines = [f"{model.periodic_label} backbone (free undamped orbits, H = {args.harmonics}):"]
    lines += [f"  tip amplitude {ai:.4g} m: omega = {oi:.10g}" for ai, oi in zip(a, om)]
    emit(args, payload, "\n".join(lines), table={"amplitude_m": a, "omega": om}, params=model.params)
    if args.plot:
        from deafm.plots import new_figure, plot_backbone, save_figure

        fig, ax = new_figure()
        plot_backbone(ax, a * 1e9, om, xlabel="tip amplitude (nm)")
        save_figure(fig, args.plot)
    return 0


def add_fmshift_args(p):
    p.add_argument("--amplitude", type=float, nargs="+", default=[5e-9, 10e-9],
                   help="tip amplitudes (half peak-to-peak), m (default 5e-9 10e-9)")
    p.add_argument("--z-min", type=float, default=None,
                   help="nearest separation Z, m (default: the largest amplitude + 2 nm)")
    p.add_argument("--z-max", type=float, default=60e-9, help="farthest separation Z, m (default 60e-9)")
    p.add_argument("--n-z", type=int_at_least(2), default=12,
                   help="separations, geometric in Z - z_min + 1 nm (default 12)")
    p.add_argument("--harmonics", type=int_at_least(1), default=5, help="harmonics H of the balance (default 5)")
    p.add_argument("--stop", action="store_true",
                   help="keep the separations done when the free orbit is lost near the sample "
                        "(default: fail there)")


def fmshift_grid(args):
    """The Z values of ``frequency-shift``: denser near the sample (geometric in Z - z_min + 1 nm)."""
    if args.n_z < 2:
        raise ValueError(f"--n-z must be >= 2, got {args.n_z}")
    lo = args.z_min if args.z_min is not None else max(args.amplitude) + 2e-9
    if not (np.isfinite(lo) and np.isfinite(args.z_max) and 0 < lo < args.z_max):
        raise ValueError(f"need 0 < --z-min < --z-max (m), got {lo!r} and {args.z_max!r}")
    return lo - 1e-9 + np.geomspace(1e-9, args.z_max - lo + 1e-9, args.n_z)


def run_fmshift(args, model, header) -> int:
    Z = fmshift_grid(args)
    r = model.frequency_shift(Z, args.amplitude, harmonics=args.harmonics,
                              on_failure="stop" if args.stop else "raise")
    payload = dict(header, **r.to_dict())
    lines = [f"FM-AFM frequency shift, {r.info['model']}, H = {args.harmonics}: k1 = {r.k1_n_per_m:.6g} N/m, "
             f"f0 = {float(model.params.to_hz(r.omega0)):.8g} Hz (rho = {model.params.rho:g} kg/m^3)"]
    for j, a in enumerate(r.amplitude):
        fails = {lv: r.formula_fails_at(lv)[j] for lv in (0.01, 0.1)}
        where = ", ".join(f"{lv:.0%} at Z = {z * 1e9:.4g} nm" if z is not None else f"{lv:.0%} not reached"
                          for lv, z in fails.items())
        lines.append(f"  A = {a * 1e9:.4g} nm (first-order formula error passes {where}):")
        for i, z in enumerate(r.Z):
            lines.append(f"    Z = {z * 1e9:8.4g} nm: delta f = {r.delta_f_hz[i, j]:.6g} Hz, relative "
                         f"{r.relative[i, j]:.4e}, first order {r.first_order_delta_f_hz[i, j]:.6g} Hz "
                         f"(error {r.formula_error[i, j]:+.2e}), min gap {r.min_gap[i, j] * 1e9:.4g} nm")
    if "stopped" in r.info:
        lines.append(f"  stopped: {r.info['stopped']}")
    emit(args, payload, "\n".join(lines), table=r.table(), params=model.params)
    if args.plot:
        from deafm.plots import new_figure, save_figure

        fig, ax = new_figure()
        r.plot(ax)
        ax.legend(fontsize=7)
        save_figure(fig, args.plot)
    return 0


def add_approach_args(p):
    p.add_argument("--z-far", type=float, default=None,
                   help="separation where the approach starts, m (default: the parameters' Z)")
    p.add_argument("--z-near", type=float, default=None,
                   help="separation where it ends, m (default 0.1 x --z-far)")
    p.add_argument("--omega", type=float, default=None,
                   help="drive frequency Omega (nondimensional, Eq. 41; default: the parameters' Omega, "
                        "or the free linear frequency omega1 at --z-far when that is 0)")
    p.add_argument("--harmonics", type=int_at_least(1), default=9, help="harmonics H of the balance (default 9)")
    p.add_argument("--max-points", type=int_at_least(3), default=400,
                   help="continuation points at most (default 400)")


def run_approach(args, model, rebuild, omega1, header, **verb_options) -> int:
    """``approach``: the curve of ``rebuild(params)`` (a model at the resolved Z_far and Omega);
    ``omega1(model)`` the free linear frequency used when no drive frequency is set."""
    from deafm.cli_common import fmt

    p = model.params
    z_far = p.Z if args.z_far is None else args.z_far
    z_near = 0.1 * z_far if args.z_near is None else args.z_near
    for name, z in (("--z-far", z_far), ("--z-near", z_near)):
        if not (np.isfinite(z) and z > 0):
            raise ValueError(f"{name} must be a finite separation > 0 in metres, got {fmt(z)}")
    if not z_near < z_far:
        raise ValueError(f"--z-near must be below --z-far, got {fmt(z_near)} >= {fmt(z_far)}")
    at_far = rebuild(p.replace(Z=z_far))
    if args.omega is not None:
        om, om_source = args.omega, "--omega"
    elif p.Omega > 0:
        om, om_source = p.Omega, "parameters"
    else:
        om, om_source = omega1(at_far), "free linear frequency omega1 at Z_far"
    if not (np.isfinite(om) and om > 0):
        raise ValueError(f"--omega must be a finite drive frequency > 0 (nondimensional), got {fmt(om)}")
    m = rebuild(p.replace(Z=z_far, Omega=float(om)))
    with run_progress(args, "approach curve (continuation in Z)"):
        ac = m.approach_curve((z_far, z_near), harmonics=args.harmonics, max_points=args.max_points,
                              **verb_options)
    prm = m.params
    payload = dict(header, Omega=float(om), Omega_hz=float(prm.to_hz(om)), Omega_source=om_source,
                   curve=ac.to_dict())
    lines = [f"AM approach curve ({prm.force_law}, H = {args.harmonics}) at Omega = {om:.8g} "
             f"({prm.to_hz(om):.6g} Hz, {om_source}), y_base = {prm.y_base:.4g} m, "
             f"phi_ac = {prm.phi_ac:.4g} V",
             f"  Z from {z_far:.4g} m to {z_near:.4g} m: {len(ac)} points, end: {ac.end_reason}"
             + (" (an orbit reached the contact distance; Eq. 9 is singular at zero gap)"
                if ac.end_reason == "contact" else ""),
             f"  free amplitude {ac.amplitude[0]:.6g} m, phase {ac.phase[0]:.4g} deg"]
    for z, a in ac.folds:
        lines.append(f"  fold at Z = {z:.6g} m, amplitude {a:.6g} m")
    for path in (ac.approach, ac.retract):
        js = ", ".join(f"Z = {j.Z:.6g} m ({j.amplitude_from:.4g} -> {j.amplitude_to:.4g} m)"
                       for j in path.jumps) or "none"
        lines.append(f"  {path.direction}: {len(path)} states, jumps: {js}, end: {path.end}")
    emit(args, payload, "\n".join(lines), table=ac.table(), params=prm)
    if args.plot:
        from deafm.plots import new_figure, save_figure

        fig, axes = new_figure(2, 1, figsize=(6.0, 6.0), sharex=True)
        ac.plot(axes)
        save_figure(fig, args.plot)
    return 0
