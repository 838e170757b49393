"""``deafm fe modes|static|simulate|critical-voltage|convergence``: the FE model from the shell."""

from __future__ import annotations

import numpy as np

from deafm.cli_common import add_params_args, emit, params_from_args
from deafm.constants import CONTACT_GAP

from .beam import BeamFE
from .system import FORMULATIONS

__all__ = ["register"]


def _common(p):
    add_params_args(p)
    p.add_argument("--formulation", default="paper", choices=FORMULATIONS,
                   help="tip condition: as printed (Eq. 20) or from Hamilton's principle (docs/reference.md#weak-forms)")
    p.add_argument("--n-elements", type=int, default=32, help="number of Hermite elements (default 32)")


def _fe(args, n=None):
    return BeamFE(params_from_args(args), args.n_elements if n is None else n, args.formulation)


def _modes(args) -> int:
    fe = _fe(args)
    md = fe.modes(args.k)
    p = fe.params
    om = md.omega
    hz = [float(p.to_hz(np.real(o))) for o in om]
    lines = [f"{fe!r}: linearised about the static equilibrium", f"{'j':>3} {'omega (-)':>26} {'f (Hz)':>14}"]
    for j, (o, f) in enumerate(zip(om, hz), 1):
        lines.append(f"{j:>3} {str(np.round(o, 9)):>26} {f:>14.6g}")
    emit(args, {"omega": [complex(o) if np.iscomplexobj(om) else float(o) for o in om], "hz": hz,
                "formulation": fe.formulation, "n_elements": fe.n_elements}, "\n".join(lines))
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
        zmin, zmax = (z * 1e-9 for z in args.curve)
        c = fe.static_curve(np.array([zmin, zmax]), contact_gap=args.contact_gap)
        text = [f"{fe!r}: Delta(Z) traced over {len(c.Z)} points, ended by {c.info.get('reason')}"]
        text += [f"fold: Z* = {z * 1e9:.9g} nm, Delta* = {d * 1e9:.9g} nm" for z, d in c.folds]
        emit(args, {"Z": c.Z, "delta": c.delta, "stable": c.stable, "folds": c.folds}, "\n".join(text))
        if args.plot:
            from deafm.plots import new_figure, plot_static_curve, save_figure

            fig, ax = new_figure()
            plot_static_curve(ax, c)
            save_figure(fig, args.plot)
        return 0
    eq = fe.equilibrium()
    text = (f"{fe!r}: tip deflection {eq.tip:.6e} m, gap {eq.gap:.6e} m, "
            f"{'stable' if eq.stable else 'unstable (' + eq.info['stability'] + ')'}, "
            f"{eq.info['iterations']} Newton iterations")
    emit(args, {"tip": eq.tip, "gap": eq.gap, "stable": eq.stable, "u": eq.u,
                "residual_norms": eq.info["residual_norms"]}, text)
    return 0


def _simulate(args) -> int:
    fe = _fe(args)
    tr = fe.simulate(args.t_end, dt=args.dt, W0=args.W0, scheme=args.scheme, rho_inf=args.rho_inf,
                     contact_gap=args.contact_gap, energy=not args.no_energy)
    text = [f"{fe!r}, {args.scheme}: status {tr.status} ({tr.message}), {tr.info.get('n_steps')} steps",
            f"t_end reached {tr.t[-1]:.6g}; W in [{tr.W.min():.6e}, {tr.W.max():.6e}]; "
            f"min gap {tr.gap.min():.6e} m"]
    if tr.energy is not None:
        text.append(f"energy balance defect max {np.max(np.abs(tr.energy['defect'])):.3e} "
                    f"(H0 = {tr.energy['total'][0]:.6e})")
    payload = {"t": tr.t, "W": tr.W, "Wdot": tr.Wdot, "tip": tr.tip, "gap": tr.gap, "status": tr.status,
               "message": tr.message, "info": tr.info,
               "event": None if tr.event is None else tr.event.__dict__}
    if tr.energy is not None:
        payload["energy"] = tr.energy
    emit(args, payload, "\n".join(text))
    if args.plot:
        from deafm.plots import new_figure, plot_time_history, save_figure

        fig, ax = new_figure()
        plot_time_history(ax, tr)
        save_figure(fig, args.plot)
    return 0 if tr.success else 1


def _critical(args) -> int:
    fe = _fe(args)
    cv = fe.critical_voltage(rtol=args.rtol)
    text = (f"{fe!r}: stability lost by {cv.kind} at phi_dc = {cv.phi_dc:.9g} V "
            f"(V = {cv.V:.6e}, P/eta = {cv.P_over_eta:.9g})")
    emit(args, {"phi_dc": cv.phi_dc, "kind": cv.kind, "V": cv.V, "P_over_eta": cv.P_over_eta,
                "bracket": cv.bracket}, text)
    return 0


def _convergence(args) -> int:
    from .convergence import h_study

    def quantity(n):
        fe = _fe(args, n)
        if args.quantity == "omega1":
            return float(np.real(fe.frequencies(1)[0]))
        return fe.equilibrium().tip

    table = h_study(quantity, args.n_list)
    emit(args, dict(table.as_dict(), quantity=args.quantity), f"{args.quantity}\n{table.to_text()}")
    return 0


def register(subparsers) -> None:
    fe = subparsers.add_parser("fe", help="finite-element model (Eq. 19-20 on Hermite elements)",
                               description="The full nonlinear PDE on cubic Hermite beam elements.")
    sub = fe.add_subparsers(dest="fe_command", metavar="SUBCOMMAND")
    fe.set_defaults(func=lambda args: (fe.print_help(), 2)[1])

    p = sub.add_parser("modes", help="linearised frequencies and mode shapes about the equilibrium")
    _common(p)
    p.add_argument("--k", type=int, default=4, help="number of modes (default 4)")
    p.set_defaults(func=_modes)

    p = sub.add_parser("static", help="equilibrium under the DC voltage, or the Delta(Z) curve")
    _common(p)
    p.add_argument("--curve", nargs=2, type=float, metavar=("ZMIN_NM", "ZMAX_NM"), default=None,
                   help="trace Delta(Z) between these separations (nm) through the fold")
    p.add_argument("--contact-gap", type=float, default=CONTACT_GAP, help="contact distance, m")
    p.set_defaults(func=_static)

    p = sub.add_parser("simulate", help="transient response (generalized-alpha or method of lines)")
    _common(p)
    p.add_argument("--t-end", type=float, default=1.0, help="nondimensional end time (default 1)")
    p.add_argument("--dt", type=float, default=None, help="time step (default: T1/100)")
    p.add_argument("--W0", type=float, default=1e-4, help="initial ROM amplitude W (default 1e-4)")
    p.add_argument("--scheme", default="generalized-alpha",
                   choices=("generalized-alpha", "Radau", "BDF", "LSODA"))
    p.add_argument("--rho-inf", type=float, default=1.0, help="generalized-alpha spectral radius")
    p.add_argument("--contact-gap", type=float, default=CONTACT_GAP, help="contact distance, m")
    p.add_argument("--no-energy", action="store_true", help="skip the energy balance")
    p.set_defaults(func=_simulate)

    p = sub.add_parser("critical-voltage", help="DC voltage of divergence or flutter")
    _common(p)
    p.add_argument("--rtol", type=float, default=1e-6, help="relative bracket width (default 1e-6)")
    p.set_defaults(func=_critical)

    p = sub.add_parser("convergence", help="h-refinement table of omega1 or the static tip deflection")
    _common(p)
    p.add_argument("--quantity", default="omega1", choices=("omega1", "tip"))
    p.add_argument("--n-list", type=int, nargs="+", default=[4, 8, 16, 32])
    p.set_defaults(func=_convergence)

    from deafm.periodic.cli import add_branch_args, add_chart_args

    p = sub.add_parser("frc", help="periodic frequency response (harmonic balance, Floquet stability)")
    _common(p)
    add_branch_args(p)
    p.set_defaults(func=_frc)

    p = sub.add_parser("stability-chart", help="Floquet chart of the static equilibrium in (Omega, phi_ac)")
    _common(p)
    add_chart_args(p)
    p.set_defaults(func=_chart)

    p = sub.add_parser("backbone", help="free undamped orbits continued in amplitude (nonlinear normal mode)")
    _common(p)
    p.add_argument("--a-max", type=float, default=20e-9, help="largest tip amplitude, m (default 20 nm)")
    p.add_argument("--n", type=int, default=10)
    p.add_argument("--harmonics", type=int, default=5)
    p.add_argument("--csv", metavar="FILE", default=None)
    p.set_defaults(func=_backbone)


def _fe_header(fe):
    return {"params": fe.params.as_dict(), "formulation": fe.formulation, "n_elements": fe.n_elements}


def _omega1(fe):
    dc = BeamFE(fe.params.replace(phi_ac=0.0), fe.n_elements, fe.formulation)
    return float(np.real(dc.frequencies(1)[0]))


def _frc(args) -> int:
    from deafm.periodic.cli import run_frc

    fe = _fe(args)
    return run_frc(args, fe, _omega1(fe), _fe_header(fe))


def _chart(args) -> int:
    from deafm.periodic.cli import run_chart

    fe = _fe(args)
    return run_chart(args, fe, _omega1(fe), _fe_header(fe))


def _backbone(args) -> int:
    from deafm.periodic.cli import run_backbone

    fe = _fe(args)
    return run_backbone(args, fe, _fe_header(fe))
