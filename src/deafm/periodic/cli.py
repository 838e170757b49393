"""Command-line pieces of the periodic verbs, shared by ``deafm rom`` and ``deafm fe``:
``frc --method hb`` (continued frequency response), ``stability-chart``, ``backbone`` (FE);
each with ``--json``, ``--plot FILE`` and ``--csv FILE`` (written atomically). Continuations
report each point on stderr unless ``--quiet``.
"""

from __future__ import annotations

import csv
import io

import numpy as np

from deafm.cli_common import emit
from deafm.io import atomic_write_text

__all__ = ["add_branch_args", "add_chart_args", "run_frc", "run_chart", "run_backbone"]


def add_branch_args(p):
    p.add_argument("--omega-min", type=float, default=None,
                   help="lowest Omega (nondimensional; default 0.98 x 2 omega1 for --around 2, ...)")
    p.add_argument("--omega-max", type=float, default=None, help="highest Omega (nondimensional)")
    p.add_argument("--around", type=float, default=1.0,
                   help="default range centre in units of the linear frequency omega1 (2: principal tongue)")
    p.add_argument("--harmonics", type=int, default=7, help="harmonics H of the balance (default 7)")
    p.add_argument("--subharmonic", type=int, default=1, choices=(1, 2, 3))
    p.add_argument("--max-points", type=int, default=400)
    p.add_argument("--no-switch", action="store_true", help="no branch switching at period doublings")
    p.add_argument("--csv", metavar="FILE", default=None, help="write the branch(es) as CSV")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")


def add_chart_args(p):
    p.add_argument("--omega-min", type=float, default=None, help="default 0.9 omega1")
    p.add_argument("--omega-max", type=float, default=None, help="default 2.1 omega1")
    p.add_argument("--n-omega", type=int, default=40)
    p.add_argument("--phi-min", type=float, default=0.0, help="lowest phi_ac (V)")
    p.add_argument("--phi-max", type=float, default=40.0, help="highest phi_ac (V)")
    p.add_argument("--n-phi", type=int, default=40)
    p.add_argument("--n-steps", type=int, default=64, help="Gauss steps per forcing period")
    p.add_argument("--csv", metavar="FILE", default=None, help="write the grid as CSV")
    p.add_argument("--quiet", action="store_true")


def _range(args, omega1):
    lo = args.omega_min if args.omega_min is not None else 0.98 * args.around * omega1
    hi = args.omega_max if args.omega_max is not None else 1.02 * args.around * omega1
    return lo, hi


def _branch_csv(branches):
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["branch", "subharmonic", "Omega", "amplitude_m", "stable"])
    for k, br in enumerate(branches):
        nu = br.info.get("subharmonic", 1)
        for om, a, s in zip(br.Omega, br.amplitude, br.stable):
            w.writerow([k, nu, repr(float(om)), repr(float(a)), int(bool(s))])
    return buf.getvalue()


def run_frc(args, obj, omega1, header, **verb_options) -> int:
    lo, hi = _range(args, omega1)
    br = obj.frequency_response((lo, hi), harmonics=args.harmonics, subharmonic=args.subharmonic,
                                  max_points=args.max_points, switch=not args.no_switch,
                                  progress=not args.quiet, **verb_options)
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
    emit(args, payload, "\n".join(lines))
    if args.csv:
        atomic_write_text(args.csv, _branch_csv(branches))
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
    Om = np.linspace(lo, hi, args.n_omega)
    ph = np.linspace(args.phi_min, args.phi_max, args.n_phi)
    ch = model.stability_chart(Omega=Om, phi_ac=ph, n_steps=args.n_steps, progress=not args.quiet)
    payload = dict(header, Omega=ch.Omega, phi_ac=ch.phi_ac, max_multiplier=ch.max_multiplier,
                   boundaries=[b for b in ch.boundaries], kinds=ch.info["kinds"])
    lines = [f"stability chart of the static equilibrium: {args.n_phi} x {args.n_omega} grid, "
             f"{int(ch.unstable.sum())} unstable points, {len(ch.boundaries)} boundary curve(s)"]
    for b, k in zip(ch.boundaries, ch.info["kinds"]):
        lines.append(f"  {k}: {len(b)} points, Omega {b[:, 0].min():.8g} .. {b[:, 0].max():.8g}, "
                     f"phi_ac {b[:, 1].min():.4g} .. {b[:, 1].max():.4g} V")
    emit(args, payload, "\n".join(lines))
    if args.csv:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["phi_ac", "Omega", "max_multiplier", "unstable"])
        for i, p in enumerate(ch.phi_ac):
            for j, o in enumerate(ch.Omega):
                w.writerow([repr(float(p)), repr(float(o)), repr(float(ch.max_multiplier[i, j])),
                            int(ch.unstable[i, j])])
        atomic_write_text(args.csv, buf.getvalue())
    if args.plot:
        from deafm.plots import new_figure, save_figure

        fig, ax = new_figure()
        ch.plot(ax)
        save_figure(fig, args.plot)
    return 0


def run_backbone(args, fe, header) -> int:
    a = np.linspace(args.a_max / args.n, args.a_max, args.n)
    om = fe.backbone(a, harmonics=args.harmonics)
    payload = dict(header, amplitude_m=a, omega=om)
    lines = [f"FE backbone (free undamped orbits, H = {args.harmonics}):"]
    lines += [f"  tip amplitude {ai:.4g} m: omega = {oi:.10g}" for ai, oi in zip(a, om)]
    emit(args, payload, "\n".join(lines))
    if args.csv:
        atomic_write_text(args.csv, "amplitude_m,omega\n" + "".join(
            f"{float(ai)!r},{float(oi)!r}\n" for ai, oi in zip(a, om)))
    if args.plot:
        from deafm.plots import new_figure, plot_backbone, save_figure

        fig, ax = new_figure()
        plot_backbone(ax, a * 1e9, om, xlabel="tip amplitude (nm)")
        save_figure(fig, args.plot)
    return 0
